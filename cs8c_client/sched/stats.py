"""Live statistics of a sync task: bounded rings of lateness and compute time, counters.

Memory is fixed: the percentiles cover the last `window` ticks; the maxima and the counters
cover the whole run. All times are seconds in the task clock's base.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass

import numpy as np

__all__ = ["DurationSummary", "SchedSnapshot", "SchedStats", "TimingRing"]


@dataclass(frozen=True, slots=True)
class DurationSummary:
    """Percentiles (s) over the ring window and the all-time maximum (s)."""

    count: int  # samples in the window
    p50: float
    p90: float
    p99: float
    max_window: float
    max: float  # all-time
    mean: float  # over the window

    @property
    def p50_ms(self) -> float:
        return self.p50 * 1e3

    @property
    def p99_ms(self) -> float:
        return self.p99 * 1e3

    @property
    def max_ms(self) -> float:
        return self.max * 1e3


def _nearest_rank(sorted_values: list[float], q: float) -> float:
    """Nearest-rank percentile q in [0, 1] of an ascending, non-empty list."""
    rank = max(1, math.ceil(q * len(sorted_values)))
    return sorted_values[rank - 1]


class TimingRing:
    """Fixed-size ring of durations (s); O(1) record, snapshot sorts the window."""

    def __init__(self, window: int) -> None:
        if window < 1:
            raise ValueError(f"window={window}: allowed 1 or more samples")
        self._buf = array("d", bytes(8 * window))
        self._window = window
        self._next = 0
        self._filled = 0
        self._count = 0
        self._max = -math.inf

    def record(self, value: float) -> None:
        self._count += 1
        self._buf[self._next] = value
        self._next += 1
        if self._next == self._window:
            self._next = 0
        if self._filled < self._window:
            self._filled += 1
        self._max = max(self._max, value)

    @property
    def count(self) -> int:
        """Samples recorded (all time)."""
        return self._count

    def values(self) -> list[float]:
        """The window's samples, oldest first."""
        if self._filled < self._window:
            return list(self._buf[: self._filled])
        return list(self._buf[self._next :]) + list(self._buf[: self._next])

    def recent(self, n: int) -> list[float]:
        """The newest `n` samples (fewer if fewer were kept), oldest first; copies only those
        (the live display asks every 0.1 s, and a window may hold 250 000)."""
        n = min(max(n, 0), self._filled)
        if n == 0:
            return []
        start = self._next - n
        if start >= 0:
            return list(self._buf[start : self._next])
        return list(self._buf[self._window + start :]) + list(self._buf[: self._next])

    def recent_percentile(self, q: float, n: int) -> float | None:
        """Nearest-rank percentile q in [0, 1] of the newest `n` samples (None if empty).

        A partial sort (numpy's partition) on a view of the ring: the live pendant asks inside
        a tick every 0.1 s, and sorting a list of 1000 floats cost that tick ~90 µs."""
        n = min(max(n, 0), self._filled)
        if n == 0:
            return None
        buf = np.frombuffer(self._buf, dtype=np.float64)
        start = self._next - n
        if start >= 0:
            values = buf[start : self._next].copy()
        else:
            values = np.concatenate((buf[self._window + start :], buf[: self._next]))
        rank = max(1, math.ceil(q * n))  # the nearest rank, as `_nearest_rank`
        return float(np.partition(values, rank - 1)[rank - 1])

    def summary(self) -> DurationSummary:
        data = sorted(self._buf[: self._filled])
        if not data:
            nan = math.nan
            return DurationSummary(0, nan, nan, nan, nan, nan, nan)
        return DurationSummary(
            count=len(data),
            p50=_nearest_rank(data, 0.50),
            p90=_nearest_rank(data, 0.90),
            p99=_nearest_rank(data, 0.99),
            max_window=data[-1],
            max=self._max,
            mean=math.fsum(data) / len(data),
        )


@dataclass(frozen=True, slots=True)
class SchedSnapshot:
    """A consistent copy of a sync task's statistics.

    lateness: wake time minus the deadline aimed at (s). compute: tick end minus wake (s).
    overruns: ticks whose compute ended after the next deadline. skipped: cycles skipped after
    overruns (VAL3 rule). missed: deadlines lost because the wake-up itself came more than one
    period late. overrun_flag: sticky, like the VAL3 bOverrun global, until cleared.
    gc: the garbage collections run between ticks (s; none unless the task collects them).
    after_tick: the sync task's after-tick hook (s; none without one), e.g. the emulated plant.
    """

    period: float
    backend: str
    ticks: int
    overruns: int
    skipped: int
    missed: int
    overrun_flag: bool
    lateness: DurationSummary
    compute: DurationSummary
    first_deadline: float | None
    last_deadline: float | None
    last_wake: float | None
    gc: DurationSummary | None = None
    after_tick: DurationSummary | None = None


class SchedStats:
    """Mutable counters and rings owned by one sync task."""

    def __init__(self, window: int = 4096) -> None:
        self.lateness = TimingRing(window)
        self.compute = TimingRing(window)
        self.gc = TimingRing(min(window, 4096))
        self.after_tick = TimingRing(window)
        self.ticks = 0
        self.overruns = 0
        self.skipped = 0
        self.missed = 0
        self.overrun_flag = False
        self.first_deadline: float | None = None
        self.last_deadline: float | None = None
        self.last_wake: float | None = None

    def snapshot(self, *, period: float, backend: str) -> SchedSnapshot:
        return SchedSnapshot(
            period=period,
            backend=backend,
            ticks=self.ticks,
            overruns=self.overruns,
            skipped=self.skipped,
            missed=self.missed,
            overrun_flag=self.overrun_flag,
            lateness=self.lateness.summary(),
            compute=self.compute.summary(),
            first_deadline=self.first_deadline,
            last_deadline=self.last_deadline,
            last_wake=self.last_wake,
            gc=self.gc.summary() if self.gc.count else None,
            after_tick=self.after_tick.summary() if self.after_tick.count else None,
        )
