"""Pacing: the operator watches how far the stylus trails their hand and slows down to wait for it.

A person tracing with a soft grip sees the stylus lag well behind where they mean it to be; they
do not run on around the next corner with the tool 20 mm behind (that pulls it across the
corner and, with a heavy hand on a soft spring, makes it overshoot and swing back into the
wall). They slow down until the stylus catches up. Model: the task runs on its own clock τ
(the plan's time), which advances at the pace r in [min_rate, 1] per second; r's target falls
linearly from 1 at a seen lag ``lag_ok_m`` to ``min_rate`` at ``lag_slow_m`` (the distance from
the intended tip to the tool tip, seen ``delay_s`` ago, like the steering), and r follows it
with the time constant ``rate_tau_s`` (a person changes pace smoothly). Nor do they let go of
the handle while the stylus is still moving: at the release the clock waits (``hold``) until the
tool tip is slower than ``release_speed_mps``. The slip t - τ never exceeds ``max_slip_s``: a
person does not wait for ever for a tool that cannot follow.

Why it is needed, measured on the paper's trace (bench/bench_stability_map.py, K = 100 N/m):
the 15-20 mm lag of a 100 N/m grip ended in wall contacts (protective stops, > 20 Hz chatter
from the impacts) for 1.5-3 kg hands at 11 s per outline; the same hands tracing in 13 s made no
contact; and a 3 kg hand on a 100 N/m grip still trailed 14 mm at 40 mm/s when the plan let go,
so the "drift after release" measured the coast of a moving tool (1-2.6 mm), not the
controller. The thresholds sit above the lag of the paper's nominal hand (300 N/m: 4.9 mm RMS,
9.4 mm at most), which is at rest at the release, so that hand is never slowed. The slowest
pace is 0.4 of the plan's: at 0.7 a 3 kg hand on a 100 N/m grip with 8 ms of extra sensor delay
(whose inertial loop needs ~5 kg of virtual mass, cs8c_client/control/stability_monitor.py)
still trailed 34 mm and caught up at 150 mm/s into the first corner, overshot it by 8 mm and
swung back onto the wall (D 2 and D 5 N·s/m: protective stops on the stability map); at 0.4,
with the gentler visual steering (sim/steering.py), neither stops. The figures are modelling
choices, not taken from a source (speed-accuracy trade-offs are well known, e.g. Fitts 1954; no
figure of theirs is used here).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass


@dataclass(frozen=True)
class PacingParams:
    """lag_ok_m: seen lag up to which the person keeps the plan's pace, m (0..0.1); lag_slow_m:
    seen lag at which they slow to min_rate, m (> lag_ok_m, <= 0.2); min_rate: slowest pace
    (0.05..1); delay_s: visual delay, s (0..0.5); rate_tau_s: time constant of pace changes, s
    (0.01..5); release_speed_mps: tool-tip speed below which the person lets go, m/s (0..1);
    max_slip_s: the most the person falls behind the plan, s (0..10)."""

    lag_ok_m: float = 0.010
    lag_slow_m: float = 0.025
    min_rate: float = 0.4
    delay_s: float = 0.15
    rate_tau_s: float = 0.2
    release_speed_mps: float = 0.005
    max_slip_s: float = 2.0

    def __post_init__(self) -> None:
        for name, value, lo, hi, unit in (
            ("lag_ok_m", self.lag_ok_m, 0.0, 0.1, "m"),
            ("lag_slow_m", self.lag_slow_m, self.lag_ok_m, 0.2, "m"),
            ("min_rate", self.min_rate, 0.05, 1.0, ""),
            ("delay_s", self.delay_s, 0.0, 0.5, "s"),
            ("rate_tau_s", self.rate_tau_s, 0.01, 5.0, "s"),
            ("release_speed_mps", self.release_speed_mps, 0.0, 1.0, "m/s"),
            ("max_slip_s", self.max_slip_s, 0.0, 10.0, "s"),
        ):
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"PacingParams.{name}={value}: allowed {lo:g}..{hi:g} {unit}")
        if not self.lag_slow_m > self.lag_ok_m:
            raise ValueError(
                f"PacingParams.lag_slow_m={self.lag_slow_m}: allowed > lag_ok_m ({self.lag_ok_m})"
            )


class Pacing:
    """The task clock: ``slip_s`` = t - τ (s) and the current pace ``rate`` (τ per t)."""

    def __init__(self, params: PacingParams | None = None) -> None:
        self.params = params or PacingParams()
        self.slip_s = 0.0
        self.rate = 1.0
        self._seen: deque[float] = deque()
        self._dt = 0.0
        self._delay_steps = 0

    def reset(self) -> None:
        """Back to the plan's pace; the slip so far is kept (the task does not jump ahead)."""
        self.rate = 1.0
        self._seen.clear()

    def task_time(self, t: float) -> float:
        """τ at wall time ``t`` (s)."""
        return t - self.slip_s

    def hold(self, dt: float) -> None:
        """Wait one period ``dt`` (s): the task clock stands still (within ``max_slip_s``)."""
        self.slip_s = min(self.slip_s + dt, self.params.max_slip_s)

    def advance(self, dt: float, lag_m: float) -> None:
        """Record the lag seen now (m) and advance the clock by one period ``dt`` (s)."""
        p = self.params
        if dt != self._dt:
            self._dt = dt
            self._delay_steps = round(p.delay_s / dt)
        self._seen.append(lag_m)
        seen = self._seen.popleft() if len(self._seen) > self._delay_steps else 0.0
        x = min(max((seen - p.lag_ok_m) / (p.lag_slow_m - p.lag_ok_m), 0.0), 1.0)
        wanted = 1.0 - (1.0 - p.min_rate) * x
        if self.slip_s >= p.max_slip_s:
            wanted = 1.0  # waited long enough: back to the plan's pace
        self.rate += -math.expm1(-dt / p.rate_tau_s) * (wanted - self.rate)
        self.slip_s = min(self.slip_s + (1.0 - self.rate) * dt, p.max_slip_s)
