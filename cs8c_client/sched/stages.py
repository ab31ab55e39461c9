"""Where a tick's compute goes: per-stage durations, each with its own percentiles.

The tick calls `start()` once, `lap(stage)` at the end of each stage (the time since the
previous lap goes to that stage; a stage may be lapped more than once per tick: its laps add
up) and `end()` last, which files the tick's per-stage sums. Timing is the process's
`time.perf_counter` (the machine's compute, also on simulated time). A lap costs a clock read
and an add, so the breakdown can stay on in every run.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from cs8c_client.sched.stats import TimingRing

__all__ = ["StageTimes"]


class StageTimes:
    """Per-stage compute of the ticks of the last `window` ticks (s)."""

    def __init__(
        self,
        names: Sequence[str],
        window: int = 4096,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        if not names or len(set(names)) != len(names):
            raise ValueError(f"names={list(names)}: allowed distinct stage names, at least one")
        self.names = tuple(names)
        self._rings = [TimingRing(window) for _ in names]
        self._acc = [0.0] * len(names)
        self._clock = clock
        self._t = 0.0
        self.ticks = 0

    def start(self) -> None:
        self._t = self._clock()

    def lap(self, stage: int) -> None:
        """The time since the previous lap (or `start`) goes to `stage` (an index of names)."""
        t = self._clock()
        self._acc[stage] += t - self._t
        self._t = t

    def end(self) -> None:
        """File this tick's per-stage sums."""
        acc = self._acc
        for i, ring in enumerate(self._rings):
            ring.record(acc[i])
            acc[i] = 0.0
        self.ticks += 1

    def summary_us(self) -> dict[str, dict[str, Any]]:
        """Per stage: p50, p99, mean and all-time max (µs) over the window."""
        out: dict[str, dict[str, Any]] = {}
        for name, ring in zip(self.names, self._rings, strict=True):
            s = ring.summary()
            if s.count == 0:
                continue
            out[name] = {
                "p50_us": round(s.p50 * 1e6, 1),
                "p99_us": round(s.p99 * 1e6, 1),
                "mean_us": round(s.mean * 1e6, 1),
                "max_us": round(s.max * 1e6, 1),
            }
        return out
