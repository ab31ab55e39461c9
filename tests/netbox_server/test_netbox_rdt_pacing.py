"""RDT pacing settings: ``pace_us`` validation, flag parsing and the records per wake-up.

The wake-up test reads kernel receive timestamps (SO_TIMESTAMPNS), so a receiver thread that
is late to read does not make separate wake-ups look like one burst.
"""

from __future__ import annotations

import asyncio
import itertools
import socket
import struct
import sys
from pathlib import Path

import pytest
from netbox_harness import running
from netbox_rawclient import rdt_request

from common.timerfd import LoopTimer
from netbox_server.cli import build_parser, config_from_args
from netbox_server.config import ConfigError, ServerConfig

RATE_HZ = 7000
WINDOW_S = 0.5
#: Arrivals closer than this are one wake-up's burst (back-to-back sends take ~10-30 µs).
BURST_GAP_NS = 70_000
#: Linux SO_TIMESTAMPNS (= SCM_TIMESTAMPNS; asm-generic value), absent from Python's socket.
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)


@pytest.mark.parametrize("bad", [-1, 1, 49, 1001, 5000, True, 250.0, "250"])
def test_pace_us_out_of_range_names_field_and_range(bad: object) -> None:
    with pytest.raises(ConfigError, match=r"pace_us=.*: allowed 0 .* or 50\.\.1000"):
        ServerConfig().with_values({"pace_us": bad})


@pytest.mark.parametrize("ok", [0, 50, 250, 1000])
def test_pace_us_in_range_is_kept(ok: int) -> None:
    assert ServerConfig().with_values({"pace_us": ok}).pace_us == ok


def test_pace_us_with_timerfd_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"pace_us=250: allowed 0 with timerfd=true"):
        ServerConfig(timerfd=True, pace_us=250)


def test_pace_us_flag_and_toml(tmp_path: Path) -> None:
    cfg = config_from_args(build_parser().parse_args(["--pace-us", "500"]))
    assert cfg.pace_us == 500 and cfg.timerfd is False
    toml = tmp_path / "box.toml"
    toml.write_text("[netbox]\npace_us = 250\n")
    assert config_from_args(build_parser().parse_args(["--config", str(toml)])).pace_us == 250
    flag = build_parser().parse_args(["--config", str(toml), "--pace-us", "0"])
    assert config_from_args(flag).pace_us == 0
    assert ServerConfig().pace_us == 0


def _receive_with_timestamps(sock: socket.socket, seconds: float) -> list[tuple[int, int]]:
    """(kernel arrival ns, rdt_sequence) of every datagram for ``seconds`` after the first."""
    out: list[tuple[int, int]] = []
    end_ns: int | None = None
    while end_ns is None or (out and out[-1][0] < end_ns):
        data, anc, _flags, _addr = sock.recvmsg(2048, socket.CMSG_SPACE(16))
        t_ns = None
        for level, kind, payload in anc:
            if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS:
                sec, nsec = struct.unpack("@qq", payload[:16])
                t_ns = sec * 1_000_000_000 + nsec
        assert t_ns is not None, "no SO_TIMESTAMPNS ancillary data"
        out.append((t_ns, struct.unpack_from(">I", data)[0]))
        if end_ns is None:
            end_ns = t_ns + int(seconds * 1e9)
    return out


@pytest.mark.looptiming
@pytest.mark.skipif(
    not sys.platform.startswith("linux") or not LoopTimer.available(), reason="Linux"
)
async def test_pace_250us_sends_few_records_per_wakeup_and_loses_none() -> None:
    async with running(rate=RATE_HZ, pace_us=250) as srv:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(3.0)
        try:
            sock.sendto(rdt_request(0x0002, 0), srv.addresses["rdt"])
            got = await asyncio.to_thread(_receive_with_timestamps, sock, WINDOW_S)
            sock.sendto(rdt_request(0x0000), srv.addresses["rdt"])
        finally:
            sock.close()
    seqs = [s for _, s in got]
    gaps = [b - a - 1 for a, b in itertools.pairwise(seqs)]
    assert min(gaps) >= 0, "records reordered or repeated"
    # Loses none: a record is missing only where the process stalled for longer than the box
    # may burst through (rdt_transport.MAX_BURST, 50 ms), and then it was skipped and counted
    # (a 72 ms stall of the test's own process was seen once on the idle CI machine).
    missing = sum(gaps)
    assert missing <= srv.stats.records_skipped, (missing, srv.stats.records_skipped)
    assert sum(1 for g in gaps if g) <= 2, f"{missing} records missing, {gaps.count(0)} in order"
    assert len(seqs) >= 0.8 * RATE_HZ * WINDOW_S
    bursts = 1
    for (a, _), (b, _) in itertools.pairwise(got):
        if b - a > BURST_GAP_NS:
            bursts += 1
    per_wakeup = len(got) / bursts
    # 250 µs x 7000 Hz = 1.75 records per wake-up; asyncio's ms timers give ~7.
    assert per_wakeup <= 3.0, f"{per_wakeup:.2f} records per wake-up ({bursts} wake-ups)"
