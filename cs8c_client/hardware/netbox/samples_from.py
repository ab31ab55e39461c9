"""Build FtSample objects from wire records (the only place counts become SI for a sample)."""

from __future__ import annotations

import numpy as np

from cs8c_client.hardware.ft_sample import FtSample
from protocol.calibration import Calibration
from protocol.rdt import RdtRecord
from protocol.status import describe, is_healthy, status_from_tcp
from protocol.tcp import ReadFTResponse


def status_fault(status32: int) -> str | None:
    """None for a healthy 32-bit status word, else the set bits as text."""
    if is_healthy(status32):
        return None
    return ", ".join(describe(status32)) or f"status {status32:#010x}"


def sample_from_record(rec: RdtRecord, calibration: Calibration, received_at: float) -> FtSample:
    """An RDT record (32-bit counts) as a sample in N and N·m, sensor frame."""
    # the Calibration's list form: its array form's operations, without numpy temporaries
    w_S = np.array(Calibration.counts_to_si_f(rec.counts, calibration.si_factors_f()))
    w_S.setflags(write=False)
    return FtSample(
        w_S=w_S,
        counts=rec.counts,
        rdt_sequence=rec.rdt_sequence,
        ft_sequence=rec.ft_sequence,
        status=rec.status,
        received_at=received_at,
        fault=status_fault(rec.status),
    )


def sample_from_readft(
    resp: ReadFTResponse, calibration: Calibration, received_at: float
) -> FtSample:
    """A TCP READFT response (16-bit values, upper status half) as a sample in N and N·m."""
    w_S = np.array(Calibration.counts16_to_si_f(resp.counts, calibration.si_factors_f()))
    w_S.setflags(write=False)
    status32 = status_from_tcp(resp.status)
    counts = (
        resp.counts[0],
        resp.counts[1],
        resp.counts[2],
        resp.counts[3],
        resp.counts[4],
        resp.counts[5],
    )
    return FtSample(
        w_S=w_S,
        counts=counts,
        rdt_sequence=None,
        ft_sequence=None,
        status=status32,
        received_at=received_at,
        fault=status_fault(status32),
    )
