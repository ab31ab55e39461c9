"""A fault handed to the box: its window on the box's clock, its seed, and what it did.

Pure bookkeeping (time is passed in): the fault paths ask `live(now)` and `hits(index)`, and
call `note(index)` for every item the fault acted on, so the box can say exactly what each
fault did (`effects`, and the first `MAX_NOTED` indices it hit, in order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from netbox_server.faults.select import salt_of, unit
from netbox_server.faults.spec import Fault, Selecting, fault_to_table

__all__ = ["MAX_NOTED", "ArmedFault"]

MAX_NOTED = 10_000


@dataclass(eq=False)
class ArmedFault:
    """One injected fault. start/end: its window on the box's clock (s; end may be inf)."""

    id: int
    spec: Fault
    start: float
    end: float
    seed: int
    effects: int = 0
    noted: list[int] = field(default_factory=list)
    #: Extra figures of the fault (records skipped by a stall, connections reset...).
    detail: dict[str, int] = field(default_factory=dict)
    cleared: bool = False
    _salt: int = 0
    _indices: frozenset[int] | None = None
    _rate: float = 1.0
    _count: int | None = None

    @classmethod
    def arm(cls, fault_id: int, spec: Fault, now: float, seed: int) -> ArmedFault:
        """Arm ``spec`` handed to the box at ``now``: its window starts ``spec.at`` later."""
        start = now + spec.at
        end = math.inf if spec.duration is None else start + spec.duration
        own = getattr(spec, "seed", None)  # Selecting and NoiseBurst faults may carry one
        if own is not None:
            seed = int(own)
        a = cls(id=fault_id, spec=spec, start=start, end=end, seed=seed)
        a._salt = salt_of(spec.KIND)
        if isinstance(spec, Selecting):
            a._indices = None if spec.indices is None else frozenset(spec.indices)
            a._rate = spec.probability
            a._count = spec.count
        return a

    @property
    def kind(self) -> str:
        return self.spec.KIND

    def live(self, now: float) -> bool:
        """In its window, not cleared, and not yet at its count."""
        if self.cleared or not self.start <= now < self.end:
            return False
        return self._count is None or self.effects < self._count

    def over(self, now: float) -> bool:
        """Will never act again (cleared, past its window, or at its count)."""
        if self.cleared or now >= self.end:
            return True
        return self._count is not None and self.effects >= self._count

    def hits(self, index: int) -> bool:
        """Is item ``index`` chosen (exact indices, else the seeded rate)?"""
        if self._indices is not None:
            return index in self._indices
        rate = self._rate
        if rate >= 1.0:
            return True
        return rate > 0.0 and unit(self.seed, self._salt, index) < rate

    def note(self, index: int, n: int = 1) -> None:
        """The fault acted on item ``index`` (n times)."""
        self.effects += n
        if len(self.noted) < MAX_NOTED:
            self.noted.append(index)

    def add(self, name: str, n: int = 1) -> None:
        self.detail[name] = self.detail.get(name, 0) + n

    def describe(self, epoch: float) -> dict[str, Any]:
        """JSON-ready: the fault's table, its window (s since ``epoch``) and what it did."""
        return {
            "id": self.id,
            "fault": fault_to_table(self.spec),
            "seed": self.seed,
            "start_s": round(self.start - epoch, 6),
            "end_s": None if math.isinf(self.end) else round(self.end - epoch, 6),
            "effects": self.effects,
            "indices": list(self.noted),
            "detail": dict(self.detail),
            "cleared": self.cleared,
        }
