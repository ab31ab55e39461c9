"""Where a tick's compute goes: per-stage durations, each with its own percentiles.

The tick calls `start()` once, `lap(stage)` at the end of each stage (the time since the
previous lap goes to that stage; a stage may be lapped more than once per tick: its laps add
up) and `end()` last, which files the tick's per-stage sums. Timing is the process's
`time.perf_counter` (the machine's compute, also on simulated time).

Cheap enough to stay on in every run: a lap is a clock read and an add into this tick's row of
one preallocated flat buffer (`window` ticks × stages), `end()` moves to the next row; nothing
is allocated per tick. Percentiles and maxima are computed from the window when asked.
"""

from __future__ import annotations

import math
import time
from array import array
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["StageTimes"]


def _nearest_rank(sorted_values: list[float], q: float) -> float:
    return sorted_values[max(1, math.ceil(q * len(sorted_values))) - 1]


class StageTimes:
    """Per-stage compute of the last `window` ticks (s)."""

    def __init__(
        self,
        names: Sequence[str],
        window: int = 4096,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        if not names or len(set(names)) != len(names):
            raise ValueError(f"names={list(names)}: allowed distinct stage names, at least one")
        if window < 1:
            raise ValueError(f"window={window}: allowed 1 or more ticks")
        self.names = tuple(names)
        self._n = len(self.names)
        self._window = window
        # one row more than the window: the row being filled is never one of the window's
        self._buf = array("d", bytes(8 * (window + 1) * self._n))
        self._row = 0  # offset of this tick's row in _buf
        self._clock = clock
        self._t = 0.0
        self.ticks = 0

    def start(self) -> None:
        self._t = self._clock()

    def lap(self, stage: int) -> None:
        """The time since the previous lap (or `start`) goes to `stage` (an index of names)."""
        t = self._clock()
        self._buf[self._row + stage] += t - self._t
        self._t = t

    def end(self) -> None:
        """File this tick's per-stage sums; the next tick's row starts at zero."""
        self.ticks += 1
        row = self._row + self._n
        if row >= len(self._buf):
            row = 0
        self._row = row
        buf, n = self._buf, self._n
        for i in range(row, row + n):
            buf[i] = 0.0

    def summary_us(self) -> dict[str, dict[str, Any]]:
        """Per stage: p50, p99, mean and max (µs) over the ticks of the window."""
        n, rows = self._n, self._window + 1
        cur = self._row // n  # this tick's row: not filed yet
        filed = range(self.ticks) if self.ticks < rows else [r for r in range(rows) if r != cur]
        out: dict[str, dict[str, Any]] = {}
        if not filed:
            return out
        for i, name in enumerate(self.names):
            data = sorted(self._buf[r * n + i] for r in filed)
            out[name] = {
                "p50_us": round(_nearest_rank(data, 0.50) * 1e6, 1),
                "p99_us": round(_nearest_rank(data, 0.99) * 1e6, 1),
                "mean_us": round(math.fsum(data) / len(data) * 1e6, 1),
                "max_us": round(data[-1] * 1e6, 1),
            }
        return out
