"""Joint set-points for the CS8C drives, in both controller modes (rad, rad/s).

The CS8C position-servoes every joint; the controller hands the drives a new set-point every
control period (4 ms). This module turns the controller's reference into one servo target per
physics step:

* position mode: the set-point ramps linearly from where it was to ``q_ref`` over the period
  (the drive's interpolation), with ``qd_ref`` as the velocity feed-forward (default: the ramp
  rate). ``q_ref`` holds until the next command; ``qd_ref`` is for the commanded period only
  (a period without a command holds the set-point with zero feed-forward), and a clamped
  set-point uses its own ramp rate;
* velocity mode: the set-point integrates ``qd_ref`` over the period (what the VAL3 velocity
  add-on's ``$setVelCmd`` does); ``q_ref`` is ignored. A velocity command holds for one period
  only: a period without a command commands zero velocity.

Set-points are clamped to the joint ranges and set-point speed to the arm's maximum joint speeds,
so the plant never servoes past a limit whatever it is told; ``limit_hits`` counts clamped periods.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Mode = Literal["position", "velocity"]
MODES: tuple[str, ...] = ("position", "velocity")


class JointServoSetpoints:
    """Per-physics-step servo targets for six position-servoed joints."""

    def __init__(
        self,
        *,
        q_min: FloatArray,
        q_max: FloatArray,
        qd_max: FloatArray,
        substeps: int,
        period: float,
    ) -> None:
        if substeps < 1:
            raise ValueError(f"substeps={substeps}: allowed >= 1")
        self._q_min = np.asarray(q_min, dtype=np.float64)
        self._q_max = np.asarray(q_max, dtype=np.float64)
        self._qd_max = np.asarray(qd_max, dtype=np.float64)
        self._period = float(period)
        self._step_max = self._qd_max * self._period
        # substep k covers [t0 + k dt, t0 + (k+1) dt] and MuJoCo evaluates the servo on the state
        # at its start, so its target is the set-point at t0 + k dt; the last substep then lands
        # the joints on q_end at t0 + T (a target at the substep's end would lead by dt)
        self._fractions = (np.arange(substeps, dtype=np.float64) / substeps)[:, None]
        self._q_sp = np.zeros(6)
        self._qd_sp = np.zeros(6)
        self._mode: Mode = "position"
        self._q_ref: FloatArray = np.zeros(6)
        self._qd_ref: FloatArray | None = None
        self._qd_fresh = False
        self.limit_hits = 0

    @property
    def mode(self) -> Mode:
        return self._mode

    @property
    def q_setpoint(self) -> FloatArray:
        """Set-point at the end of the last period (rad): what ``herej()`` reports."""
        return self._q_sp.copy()

    @property
    def qd_setpoint(self) -> FloatArray:
        """Set-point velocity over the last period (rad/s)."""
        return self._qd_sp.copy()

    def reset(self, q: npt.ArrayLike) -> None:
        """Hold ``q`` (rad): set-point = q, zero velocity, position mode reference = q."""
        self._q_sp = np.clip(np.asarray(q, dtype=np.float64), self._q_min, self._q_max)
        self._qd_sp = np.zeros(6)
        self._q_ref = self._q_sp.copy()
        self._qd_ref = None
        self._qd_fresh = False

    def set_mode(self, mode: str) -> None:
        """Switch mode; the set-point stays where it is (bumpless)."""
        if mode not in MODES:
            raise ValueError(f"mode={mode!r}: allowed 'position', 'velocity'")
        self._mode = mode  # type: ignore[assignment]
        self._q_ref = self._q_sp.copy()
        self._qd_ref = None
        self._qd_fresh = False

    def command(self, q_ref: npt.ArrayLike | None, qd_ref: npt.ArrayLike | None) -> None:
        """Reference for the next period: ``q_ref`` (rad), ``qd_ref`` (rad/s), arrays of 6."""
        if q_ref is not None:
            q = np.asarray(q_ref, dtype=np.float64)
            if q.shape != (6,) or not all(map(math.isfinite, q.tolist())):
                raise ValueError(f"q_ref={q_ref!r}: allowed 6 finite joint angles (rad)")
            self._q_ref = q.copy()
        if qd_ref is not None:
            qd = np.asarray(qd_ref, dtype=np.float64)
            if qd.shape != (6,) or not all(map(math.isfinite, qd.tolist())):
                raise ValueError(f"qd_ref={qd_ref!r}: allowed 6 finite joint speeds (rad/s)")
            self._qd_ref = qd.copy()
            self._qd_fresh = True
        elif self._mode == "position":
            self._qd_ref = None

    def plan(self) -> tuple[FloatArray, FloatArray]:
        """Advance one period; return per-substep set-points (n, 6) and the feed-forward (6,)."""
        q0 = self._q_sp
        if self._mode == "velocity":
            qd = self._qd_ref if (self._qd_fresh and self._qd_ref is not None) else None
            qd_cmd = np.zeros(6) if qd is None else qd
            q_end_raw = q0 + qd_cmd * self._period
        else:
            q_end_raw = self._q_ref
            qd_cmd = None
        qd_fresh = self._qd_fresh
        self._qd_fresh = False
        step_max = self._step_max
        lo = np.maximum(q0 - step_max, self._q_min)
        hi = np.minimum(q0 + step_max, self._q_max)
        clamped = bool((q_end_raw < lo).any() or (q_end_raw > hi).any())
        if clamped:
            self.limit_hits += 1
            q_end = np.minimum(np.maximum(q_end_raw, lo), hi)
        else:
            q_end = q_end_raw
        ramp_rate = (q_end - q0) / self._period
        if qd_cmd is None and qd_fresh and not clamped and self._qd_ref is not None:
            # np.clip, without its Python-level dispatch (the same minimum of a maximum)
            qd_ff = np.minimum(np.maximum(self._qd_ref, -self._qd_max), self._qd_max)
        else:
            qd_ff = ramp_rate
        targets = q0 + self._fractions * (q_end - q0)
        self._q_sp = q_end
        self._qd_sp = ramp_rate
        return targets, qd_ff
