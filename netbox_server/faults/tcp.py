"""What the TCP faults do to one answer (pure): write it late, or cut it short and close.

The TCP transport numbers the answers on each connection (1 = the answer to its first
command) and asks `TcpFaultPath.plan(index, now)` for each one. The first live fault that picks
the answer decides. Resets are not per answer: they are timed events (the injector resets
every open connection at the fault's time).
"""

from __future__ import annotations

from dataclasses import dataclass

from netbox_server.faults.armed import ArmedFault
from netbox_server.faults.spec import TcpCut, TcpLate, TcpReset

__all__ = ["TCP_KINDS", "AnswerPlan", "TcpFaultPath"]

TCP_KINDS = frozenset(k.KIND for k in (TcpLate, TcpCut, TcpReset))


@dataclass(frozen=True, slots=True)
class AnswerPlan:
    """delay: seconds to hold the answer; keep: bytes sent before the connection is closed
    (None: the whole answer, connection kept)."""

    delay: float = 0.0
    keep: int | None = None


class TcpFaultPath:
    """The per-answer TCP faults of one box."""

    def __init__(self) -> None:
        self.faults: list[ArmedFault] = []

    def add(self, fault: ArmedFault) -> None:
        if isinstance(fault.spec, TcpLate | TcpCut):
            self.faults.append(fault)

    def remove(self, fault: ArmedFault) -> None:
        if fault in self.faults:
            self.faults.remove(fault)

    def plan(self, index: int, now: float) -> AnswerPlan | None:
        """What to do with answer ``index`` of a connection (None: send it as it is)."""
        for f in self.faults:
            if not f.live(now) or not f.hits(index):
                continue
            spec = f.spec
            f.note(index)
            if isinstance(spec, TcpLate):
                return AnswerPlan(delay=spec.delay)
            if isinstance(spec, TcpCut):
                return AnswerPlan(keep=spec.keep)
        if self.faults and all(f.over(now) for f in self.faults):
            self.faults = []
        return None
