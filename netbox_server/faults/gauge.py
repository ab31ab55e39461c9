"""What the gauge-link faults do to an acknowledgement (pure): drop it or send it late.

Emulation only: the gauge link carries the simulated plant's wrench to the box, and each
sample's acknowledgement lets a controller on simulated time prove that a reading reflects
it (protocol/gauge.py). The sample itself is always applied; only its acknowledgement is
dropped or delayed, so a controller waiting for proof must give up and let its reading age.
The item's index is the gauge sample's sequence number.
"""

from __future__ import annotations

from netbox_server.faults.armed import ArmedFault
from netbox_server.faults.spec import GaugeAckDelay, GaugeAckDrop

__all__ = ["DROP", "GAUGE_KINDS", "GaugeFaultPath"]

GAUGE_KINDS = frozenset(k.KIND for k in (GaugeAckDrop, GaugeAckDelay))
DROP = -1.0


class GaugeFaultPath:
    """The acknowledgement faults of one box."""

    def __init__(self) -> None:
        self.faults: list[ArmedFault] = []

    def add(self, fault: ArmedFault) -> None:
        self.faults.append(fault)

    def remove(self, fault: ArmedFault) -> None:
        if fault in self.faults:
            self.faults.remove(fault)

    def ack_delay(self, sequence: int, now: float) -> float:
        """Seconds to hold the acknowledgement of gauge sample ``sequence``: 0 = send it now,
        DROP = never."""
        for f in self.faults:
            if f.live(now) and f.hits(sequence):
                f.note(sequence)
                spec = f.spec
                return spec.delay if isinstance(spec, GaugeAckDelay) else DROP
        return 0.0
