"""`SyncTask`: a VAL3 `taskCreateSync`-style periodic task on an asyncio loop.

Rules (tx90-cs8c.md §3.3):
- The period is rounded down to the 4 ms grid (1 ms with the research option).
- Deadlines are absolute, `t0 + k * period`, on a grid aligned to the clock (t0 a multiple of
  the period), so jitter never accumulates (no `sleep(period)`).
- Overrun: when a tick ends after the next deadline, it completes, the next cycle is skipped
  (every cycle whose deadline passed during it), the overrun flag is set and counted. The task
  resumes at the first deadline at or after the tick's end: there are never catch-up bursts.
- A wake-up that itself comes a period or more late (the machine stalled) runs the tick once, for
  the newest passed deadline; the deadlines passed over are counted as `missed`.
- `after_tick`: awaited after each tick, outside the tick's compute (its own figures); an
  overrun is still the tick's own, but what `after_tick` takes delays the next wake-up.
- `collect_between_ticks`: the garbage collector is switched off for the run and its
  collections run right after a tick, in the slack before the next deadline, with the
  collector's own thresholds (a young-generation collection when its count is reached, an
  older one every tenth): never inside a tick. Their durations are in the statistics (`gc`).
"""

from __future__ import annotations

import asyncio
import gc
import inspect
import logging
import math
import time
from collections.abc import Awaitable, Callable
from typing import Any, TypeVar

from cs8c_client.sched.clocks import SimClock, TickClock, make_clock
from cs8c_client.sched.period import validate_period
from cs8c_client.sched.stats import SchedSnapshot, SchedStats

__all__ = ["SimulatedSyncTask", "SyncTask", "TickFn"]

_log = logging.getLogger("cs8c_client.sched")

TickFn = Callable[[float, float], Awaitable[None] | None]
"""tick(now, period): `now` is the scheduled deadline (s, clock base), `period` in s."""

T = TypeVar("T")
LIVE_WINDOW = 1000  # ticks behind the live lateness figure (4 s at 4 ms)

_GRID_EPS = 1e-9  # in periods: absorbs float error when mapping a time onto the grid


class SyncTask:
    """Run `tick(now, period)` every `period` seconds on absolute deadlines.

    `clock` is a `TickClock` or a name for `make_clock` ("auto", "timerfd", "call_at",
    "call_at_plain", "sim"). `tick` may be a plain function or a coroutine function.
    `stats_window` bounds the percentile rings (ticks).
    """

    def __init__(
        self,
        period: float,
        tick: TickFn,
        *,
        clock: TickClock | str = "auto",
        allow_fine_period: bool = False,
        stats_window: int = 4096,
        name: str = "sync",
        collect_between_ticks: bool = False,
    ) -> None:
        self._period = validate_period(period, allow_fine_period=allow_fine_period)
        self._tick = tick
        self._clock: TickClock = make_clock(clock) if isinstance(clock, str) else clock
        self._stats = SchedStats(stats_window)
        self._name = name
        self._stopping = False
        self._running = False
        self._offloaded: set[asyncio.Future[Any]] = set()
        self.collect_between_ticks = collect_between_ticks
        # Called first in every offloaded job's worker thread (e.g. to leave a real-time
        # thread's CPU and priority behind: common.realtime.release_thread).
        self.worker_setup: Callable[[], None] | None = None
        # Awaited right after every tick, outside its compute (timed on its own: `after_tick`
        # in the statistics): work the tick hands on to the slack, e.g. the emulated arm's
        # plant steps (hardware/mujoco_arm.py). The next tick waits for it.
        self.after_tick: Callable[[], Awaitable[None]] | None = None

    def set_tick(self, tick: TickFn) -> None:
        """Replace the tick function (before `run`): the task can exist before what it runs,
        which needs its `offload`."""
        if self._running:
            raise RuntimeError(f"sync task {self._name!r}: set_tick while running")
        self._tick = tick

    @property
    def period(self) -> float:
        """The effective period (s), after VAL3 rounding."""
        return self._period

    @property
    def clock(self) -> TickClock:
        return self._clock

    @property
    def running(self) -> bool:
        return self._running

    @property
    def overrun_flag(self) -> bool:
        """Sticky like the VAL3 `bOverrun` global: set on overrun until `clear_overrun()`."""
        return self._stats.overrun_flag

    def clear_overrun(self) -> None:
        self._stats.overrun_flag = False

    def snapshot(self) -> SchedSnapshot:
        return self._stats.snapshot(period=self._period, backend=self._clock.name)

    def timing_window(self) -> tuple[list[float], list[float]]:
        """Lateness and compute (s) of the ticks in the statistics window, oldest first."""
        return self._stats.lateness.values(), self._stats.compute.values()

    def live_lateness_p99_ms(self) -> float | None:
        """p99 lateness of the last `LIVE_WINDOW` ticks (ms), for a live display."""
        p99 = self._stats.lateness.recent_percentile(0.99, LIVE_WINDOW)
        return None if p99 is None else p99 * 1e3

    def offload(self, fn: Callable[..., T], *args: Any) -> asyncio.Future[T]:
        """Run `fn(*args)` in a worker thread, off the tick (Douglas-Peucker, file work).

        On the wall clock the task goes on ticking and the caller looks at the future later.
        On simulated time the next tick starts only once every offloaded job is done
        (`_settle`): simulated time stands still for it, so a run repeats exactly.
        """
        setup = self.worker_setup
        job = (
            asyncio.to_thread(fn, *args)
            if setup is None
            else asyncio.to_thread(_after, setup, fn, *args)
        )
        fut: asyncio.Future[T] = asyncio.ensure_future(job)
        self._offloaded.add(fut)
        fut.add_done_callback(self._offloaded.discard)
        return fut

    async def _settle(self) -> None:
        """Before a tick: nothing to wait for on the wall clock."""

    def stop(self) -> None:
        """Ask `run()` to return after the current tick (or at once if it is waiting)."""
        self._stopping = True
        self._clock.interrupt()

    async def run(
        self,
        *,
        duration: float | None = None,
        max_ticks: int | None = None,
        start: float | None = None,
    ) -> SchedSnapshot:
        """Tick until `stop()`, until `duration` (s) of deadlines from the first one, or until
        `max_ticks` more ticks ran. `start` is the first deadline (default: the next grid point
        of the clock). A tick's exception ends the run and propagates. Returns the statistics.
        """
        if self._running:
            raise RuntimeError(f"sync task {self._name!r} is already running")
        if duration is not None and not duration >= 0.0:
            raise ValueError(f"duration={duration}: allowed >= 0 s")
        if max_ticks is not None and max_ticks < 0:
            raise ValueError(f"max_ticks={max_ticks}: allowed >= 0")
        self._running = True
        gc_was_enabled = gc.isenabled()
        if self.collect_between_ticks:
            gc.disable()  # collections run between ticks (_collect)
        try:
            await self._loop(duration, max_ticks, start)
        finally:
            if self.collect_between_ticks and gc_was_enabled:
                gc.enable()
            self._running = False
            self._stopping = False
            self._clock.close()
        return self.snapshot()

    async def _loop(
        self, duration: float | None, max_ticks: int | None, start: float | None
    ) -> None:
        clock, period, stats, tick = self._clock, self._period, self._stats, self._tick
        t0 = math.ceil(clock.now() / period - _GRID_EPS) * period if start is None else float(start)
        end_k = None if duration is None else math.ceil(duration / period - _GRID_EPS)
        tick_limit = None if max_ticks is None else stats.ticks + max_ticks
        last = stats.last_deadline
        if start is None and last is not None and t0 < last + period * (1 - _GRID_EPS):
            t0 = last + period  # a new run never repeats a deadline that already ticked
        if stats.first_deadline is None:
            stats.first_deadline = t0
        clock.start_grid(t0, period)
        k = 0
        late_wakes = 0
        collect = self.collect_between_ticks
        gc_threshold = gc.get_threshold()
        after_tick = self.after_tick
        while not self._stopping:
            if (end_k is not None and k >= end_k) or (
                tick_limit is not None and stats.ticks >= tick_limit
            ):
                return
            deadline = t0 + k * period
            if self._offloaded:
                await self._settle()
            wake = await clock.wait_until(deadline)
            if self._stopping:
                return
            stats.lateness.record(wake - deadline)
            if wake >= deadline + period:
                newest = math.floor((wake - t0) / period + _GRID_EPS)
                if newest > k:
                    stats.missed += newest - k
                    late_wakes += 1
                    if _is_log_count(late_wakes):
                        _log.warning(
                            "%s: late wake #%d, %.3f ms late, %d period(s) missed (%d in all)",
                            self._name,
                            late_wakes,
                            (wake - deadline) * 1e3,
                            newest - k,
                            stats.missed,
                        )
                    k = newest
                    deadline = t0 + k * period
                    if end_k is not None and k >= end_k:
                        return
            stats.last_deadline = deadline
            stats.last_wake = wake
            result = tick(deadline, period)
            if inspect.isawaitable(result):
                await result
            end = clock.now()
            stats.compute.record(end - wake)
            stats.ticks += 1
            if after_tick is not None:
                await after_tick()
                stats.after_tick.record(clock.now() - end)
            if collect:
                _collect(gc_threshold, stats)
            next_deadline = t0 + (k + 1) * period
            if end > next_deadline:
                # VAL3 overrun: this cycle completed; skip every cycle whose start passed.
                # Resume at the first deadline at or after the end (same rule as "not late").
                resume = max(k + 2, math.ceil((end - t0) / period - _GRID_EPS))
                stats.overruns += 1
                stats.skipped += resume - (k + 1)
                stats.overrun_flag = True
                if _is_log_count(stats.overruns):
                    _log.warning(
                        "%s: overrun #%d, tick took %.3f ms (period %.3f ms), %d cycle(s) skipped",
                        self._name,
                        stats.overruns,
                        (end - wake) * 1e3,
                        period * 1e3,
                        resume - (k + 1),
                    )
                k = resume
            else:
                k += 1


def _after(setup: Callable[[], None], fn: Callable[..., T], *args: Any) -> T:
    setup()
    return fn(*args)


def _collect(threshold: tuple[int, ...], stats: SchedStats) -> None:
    """The collector's own schedule, run by hand between ticks (the counts are the ones it
    keeps: tracked allocations minus deallocations, then collections of the younger
    generation)."""
    count0, count1, count2 = gc.get_count()
    if count0 < threshold[0]:
        return
    generation = 0
    if count1 >= threshold[1]:
        generation = 2 if count2 >= threshold[2] else 1
    t0 = time.perf_counter()
    gc.collect(generation)
    stats.gc.record(time.perf_counter() - t0)


def _is_log_count(n: int) -> bool:
    """1, 10, 100, ...: log overruns without flooding the log at 250 Hz."""
    while n >= 10 and n % 10 == 0:
        n //= 10
    return n == 1


class SimulatedSyncTask(SyncTask):
    """The same task on simulated time: no sleeping, `now` advances one period per tick.

    The tick may call `task.clock.advance(dt)` to model compute time (s); a tick that advances
    past the next deadline overruns exactly as on the wall clock. Compute statistics are in
    simulated time; lateness is 0 unless a tick overran.
    """

    def __init__(
        self,
        period: float,
        tick: TickFn,
        *,
        clock: SimClock | None = None,
        allow_fine_period: bool = False,
        stats_window: int = 4096,
        name: str = "sync-sim",
    ) -> None:
        self._sim_clock = clock if clock is not None else SimClock()
        super().__init__(
            period,
            tick,
            clock=self._sim_clock,
            allow_fine_period=allow_fine_period,
            stats_window=stats_window,
            name=name,
        )

    @property
    def clock(self) -> SimClock:
        return self._sim_clock

    async def _settle(self) -> None:
        """Simulated time waits for every offloaded job before the next tick."""
        pending = {f for f in self._offloaded if not f.done()}
        if pending:
            await asyncio.wait(pending)
