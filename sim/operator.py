"""A virtual operator: a human hand holding the tool's handle (SI, frame B).

Three parts, kept apart because they run at different rates and mean different things:

* the voluntary intent: where the person means the tool tip to go (``intent``, a path of
  minimum-jerk segments, Flash & Hogan 1985), plus the grip offset, a small physiological tremor
  (8-12 Hz, ~0.1 mm, from the plant's seeded generator) and the visual steering offset
  (sim/steering.py: the person watches the stylus and pulls it back onto the path), on the
  task's own clock (sim/pacing.py: the person slows down while the stylus trails far behind,
  which only a very soft grip makes it do). The target is evaluated once per control period and
  extrapolated with its velocity inside it;
* the intrinsic spring-damper of the arm (sim/hand.py): ``F = K_eff (x0 - x) + D_eff (v0 - v)``,
  evaluated at every physics step from the grip's current position and velocity (the hand's
  passive impedance is a mechanical fact, not a neural command, so it must not be held over the
  4 ms period); its stiffness grows with force and with co-contraction at the corners, which
  stiffens it across the direction of motion only (``HandImpedance.cocontraction_along``);
* the hand's effective mass (sim/hand_body.py): a body welded to the handle, so the sensor feels
  its inertia, with its weight carried by the person, not the sensor or the drives. The person
  moves their own arm: the command also carries ``m_h a_int`` along the intended path
  (``HandImpedance.inertia_feedforward``; people learn and use a model of their own limb's
  dynamics, e.g. Shadmehr & Mussa-Ivaldi, J. Neurosci. 1994), so the spring answers deviations
  only. The sensor still feels the hand's inertia against any motion the person did not mean
  (a chatter, an overshoot): the post-sensor mass the loop's stability depends on.

The operator keeps what it *intended* for the tool tip, so metrics can compare intent with
result; ``last_force_B`` is the force of the last physics step (spring-damper plus the arm's
feed-forward: what the person exerts, the figure the "peak hand force" reports).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from sim.hand import GripActivation, HandImpedance
from sim.hand_body import HAND_BODY, HandBody
from sim.kinematics import Tx90Kinematics
from sim.min_jerk import Hold, Line, Segment, TimedPath, min_jerk
from sim.pacing import Pacing, PacingParams
from sim.steering import MOVING_MPS, SteeringParams, VisualSteering
from sim.workpiece import WORKPIECE, RoundedBlock

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "HandImpedance",
    "PacingParams",
    "SteeringParams",
    "TaskTimeline",
    "VirtualOperator",
    "paper_task",
]


@dataclass(frozen=True)
class TaskTimeline:
    """When things happen in a task (s since the plant's reset)."""

    grip_at: float
    trace_start: float
    trace_end: float
    release_at: float


@dataclass
class _Tremor:
    """Sum of three sines per axis; plain floats because it runs every control period."""

    amplitude: float
    freqs: tuple[float, ...] = ()
    phases: tuple[tuple[float, ...], ...] = ()

    def offset(self, t: float) -> FloatArray:
        if self.amplitude == 0.0 or not self.freqs:
            return np.zeros(3)
        scale = self.amplitude / math.sqrt(len(self.freqs))
        out = [0.0, 0.0, 0.0]
        for f, ph in zip(self.freqs, self.phases, strict=True):
            w = 2.0 * math.pi * f * t
            out[0] += math.sin(w + ph[0])
            out[1] += math.sin(w + ph[1])
            out[2] += math.sin(w + ph[2])
        offset: FloatArray = np.array(out) * scale
        return offset


class VirtualOperator:
    """A hand that grips the handle and pulls the tool along an intended tool-tip path.

    ``intent`` is the tool-tip path the operator wants (m, frame B); the hand target is the
    intended tip plus ``grip_offset_B`` (the grip point relative to the tip, frame B axes), i.e.
    the operator means to keep the tool's orientation. ``cocontraction_windows``: time spans
    (s) in which the person co-contracts (corners), ramped in and out by the activation lag.

    The plant calls ``begin_period`` once per control period and ``apply`` before every physics
    step (sim/plant.py); with ``physics_rate=False`` only once, at the period's start, and the
    force is held over the period (the original operator, see `original_paper_task`).
    """

    def __init__(
        self,
        intent: TimedPath,
        *,
        grip_offset_B: npt.ArrayLike,
        impedance: HandImpedance | None = None,
        timeline: TaskTimeline | None = None,
        tremor_amplitude: float = 1e-4,
        steering: SteeringParams | None = None,
        cocontraction_windows: tuple[tuple[float, float], ...] = (),
        physics_rate: bool = True,
        pacing: PacingParams | None = None,
    ) -> None:
        if not 0.0 <= tremor_amplitude <= 0.005:
            raise ValueError(f"tremor_amplitude={tremor_amplitude}: allowed 0..0.005 m")
        for a, b in cocontraction_windows:
            if not b >= a:
                raise ValueError(f"cocontraction_windows=({a}, {b}): allowed start <= end (s)")
        self.intent = intent
        # None: the plan's clock (task time = t); else the person's pace (sim/pacing.py)
        self._pacing = None if pacing is None else Pacing(pacing)
        # wall times at which the task clock passed trace_end and release_at (None: not yet)
        self._passed: dict[str, float] = {}
        self._intent_t = math.nan  # the intent sample's cache (`_intent_at`)
        self._intent_of: TimedPath | None = None
        self._intent_last: tuple[FloatArray, FloatArray] = (np.zeros(3), np.zeros(3))
        # False: the original operator of this project (before the stable-loop work): the force
        # is computed once per control period and held over its physics steps (Plant.step).
        self.physics_rate = physics_rate
        self.grip_offset_B: FloatArray = np.asarray(grip_offset_B, dtype=np.float64).copy()
        self.impedance = impedance or HandImpedance()
        self.plan_timeline = timeline
        self.cocontraction_windows = tuple(cocontraction_windows)
        self._tremor = _Tremor(tremor_amplitude)
        self._activation = GripActivation(self.impedance)
        self._steering = VisualSteering(steering)
        self._manual: bool | None = None
        self._gripping = False
        self._grip_site = -1
        self._tip_site = -1
        self._tool_body = -1
        self._hand: HandBody | None = None
        self.last_force_B: FloatArray = np.zeros(3)
        self._vel6 = np.zeros(6)
        self._t0 = 0.0
        self._p0_f = (0.0, 0.0, 0.0)
        self._v0_f = (0.0, 0.0, 0.0)
        self._support_f = (0.0, 0.0, 0.0)
        # the person's command for their own arm's inertia, m_h a_int (N, frame B), and the
        # intended velocity it is differenced from (None: first period of a grip)
        self._ff_f = (0.0, 0.0, 0.0)
        self._v_int_prev: tuple[float, float, float] | None = None
        # unit direction of the intended motion, the last while the intent rests (zero before
        # it first moves): co-contraction stiffens the hand across it (sim/hand.py)
        self._dir_f = (0.0, 0.0, 0.0)

    @property
    def timeline(self) -> TaskTimeline | None:
        """The task's times as they happen (s since the plant's reset): the plan's, shifted by
        how long the person has waited for the stylus (``slip_s``) when each mark was reached."""
        plan = self.plan_timeline
        if plan is None or self._pacing is None:
            return plan
        slip = self._pacing.slip_s
        passed = self._passed
        return TaskTimeline(
            grip_at=plan.grip_at,
            trace_start=passed.get("trace_start", plan.trace_start + slip),
            trace_end=passed.get("trace_end", plan.trace_end + slip),
            release_at=passed.get("release_at", plan.release_at + slip),
        )

    @property
    def slip_s(self) -> float:
        """How far the task runs behind its plan, s (0 without pacing)."""
        return 0.0 if self._pacing is None else self._pacing.slip_s

    def _task_time(self, t: float) -> float:
        return t if self._pacing is None else self._pacing.task_time(t)

    @property
    def hand_mass(self) -> float:
        """The hand's effective mass on the handle (kg); 0: no hand body in the physics."""
        return self.impedance.mass

    @property
    def stiffness(self) -> float:
        """The grip's current stiffness K_eff (N/m)."""
        return self._activation.stiffness

    @property
    def damping(self) -> float:
        """The grip's current damping D_eff (N·s/m)."""
        return self._activation.damping

    @property
    def steering_offset_B(self) -> FloatArray:
        """The visual steering offset of the hand's target (m, frame B)."""
        return self._steering.offset_B.copy()

    # --- wiring -------------------------------------------------------------------------------
    def bind(self, model: Any, rng: np.random.Generator) -> None:
        """Attach to a MuJoCo model (sites ``grip``/``tool_tip``, body ``tool``, and the ``hand``
        body when the hand has mass); draw the tremor from rng."""
        self._grip_site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "grip")
        self._tip_site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool_tip")
        self._tool_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "tool")
        if self._grip_site < 0 or self._tip_site < 0 or self._tool_body < 0:
            raise ValueError("model site=grip,tool_tip / body=tool: missing from the MJCF")
        self._hand = None
        if self.hand_mass > 0.0:
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, HAND_BODY) < 0:
                raise ValueError(
                    f"impedance.mass={self.hand_mass}: the model has no '{HAND_BODY}' body "
                    "(sim.hand_body.model_with_hand builds it; Plant does so by itself)"
                )
            self._hand = HandBody(model, self.hand_mass)
            sup = self._hand.support_B
            self._support_f = (float(sup[0]), float(sup[1]), float(sup[2]))
        self._vel6 = np.zeros(6)
        self._tremor.freqs = tuple(float(f) for f in rng.uniform(8.0, 12.0, size=3))
        self._tremor.phases = tuple(
            tuple(float(x) for x in row) for row in rng.uniform(0.0, 2.0 * math.pi, size=(3, 3))
        )
        self._manual = None
        self._gripping = False
        self._activation.reset()
        self._steering.reset()
        if self._pacing is not None:
            self._pacing = Pacing(self._pacing.params)
        self._passed = {}
        self.last_force_B = np.zeros(3)

    # --- grip state ---------------------------------------------------------------------------
    def grip(self) -> None:
        """Take hold of the handle now (overrides the timeline)."""
        self._manual = True

    def release(self) -> None:
        """Let go now (overrides the timeline)."""
        self._manual = False

    def is_gripping(self, t: float) -> bool:
        """Whether the hand holds the handle at time ``t`` (s)."""
        if self._manual is not None:
            return self._manual
        plan = self.plan_timeline
        if plan is None:
            return True
        return plan.grip_at <= t and self._task_time(t) < plan.release_at

    def cocontraction(self, t: float) -> float:
        """The co-contraction command at ``t``: 1 inside a window, else 0."""
        return 1.0 if any(a <= t <= b for a, b in self.cocontraction_windows) else 0.0

    # --- intent -------------------------------------------------------------------------------
    def intended_tip_B(self, t: float) -> tuple[FloatArray, FloatArray]:
        """Intended tool-tip position (m) and velocity (m/s) at time ``t`` (s), frame B."""
        if self._pacing is None:
            p, v = self._intent_at(t)
            return p.copy(), v.copy()
        p, v = self.intent.sample(self._pacing.task_time(t))
        return p, v * self._pacing.rate

    def _intent_at(self, t: float) -> tuple[FloatArray, FloatArray]:
        """``intent.sample(t)`` on the plan's clock, kept for the last ``t``: the arm's read after
        a period asks for the time the next period begins at (the arrays are shared: read, never
        write them). Not with pacing: its task clock moves on between two asks of one ``t``."""
        if t != self._intent_t or self.intent is not self._intent_of:
            self._intent_last = self.intent.sample(t)
            self._intent_t, self._intent_of = t, self.intent
        return self._intent_last

    def hand_target_B(self, t: float) -> tuple[FloatArray, FloatArray]:
        """Where the hand means to hold the grip point at ``t`` (m, m/s): intent, tremor and
        the current steering offset."""
        p, v = self.intended_tip_B(t)
        return p + self.grip_offset_B + self._tremor.offset(t) + self._steering.offset_B, v

    def intended_path(self, t_start: float, t_end: float, dt: float = 0.04) -> FloatArray:
        """Samples of the intended tip path: rows [t, x, y, z] (s, m) from t_start to t_end."""
        if not dt > 0.0:
            raise ValueError(f"dt={dt}: allowed > 0 s")
        n = math.floor((t_end - t_start) / dt + 1e-9) + 1
        rows = np.empty((max(n, 0), 4))
        for i in range(rows.shape[0]):
            t = t_start + i * dt
            rows[i, 0] = t
            rows[i, 1:] = self.intent.sample(t)[0]
        return rows

    # --- physics ------------------------------------------------------------------------------
    def begin_period(self, model: Any, data: Any, t: float, period: float) -> None:
        """Once per control period at time ``t`` (s): grip changes, activation, steering (from
        the tool tip seen now), and the voluntary target held for the period."""
        if self._tool_body < 0:
            raise RuntimeError("operator is not bound to a model: call bind() first")
        gripping = self.is_gripping(t)
        if gripping != self._gripping:
            self._gripping = gripping
            self._activation.reset()
            self._steering.reset()
            self._v_int_prev = None
            self._ff_f = (0.0, 0.0, 0.0)
            self._dir_f = (0.0, 0.0, 0.0)
            if self._hand is not None:
                if gripping:
                    self._hand.attach(model, data)
                else:
                    self._hand.detach(model, data)
            if not gripping:
                data.xfrc_applied[self._tool_body] = 0.0
                self.last_force_B = np.zeros(3)
        if not gripping:
            return
        tip_B = data.site_xpos[self._tip_site]
        mujoco.mj_objectVelocity(
            model, data, mujoco.mjtObj.mjOBJ_SITE, self._tip_site, self._vel6, 0
        )
        if self._pacing is None:
            p_int, v_int = self._intent_at(t)
        else:
            p_int, v_int = self.intended_tip_B(t)
        self._steering.advance(period, p_int - tip_B, v_int - self._vel6[3:], v_int)
        tau = t
        if self._pacing is not None:
            tau = self._pacing.task_time(t)
            self._mark_passed(t, tau)
            lag = p_int - tip_B
            plan = self.plan_timeline
            v_tip = self._vel6[3:]
            speed = math.sqrt(float(v_tip[0] ** 2 + v_tip[1] ** 2 + v_tip[2] ** 2))
            if (
                plan is not None
                and tau + period >= plan.release_at
                and speed > self._pacing.params.release_speed_mps
            ):
                self._pacing.hold(period)  # not while the stylus still moves
            else:
                lag_m = math.sqrt(float(lag[0] ** 2 + lag[1] ** 2 + lag[2] ** 2))
                self._pacing.advance(period, lag_m)
        f = self.last_force_B
        force_n = math.sqrt(float(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]))
        self._activation.advance(period, force_n, self.cocontraction(tau))
        self._t0 = t
        p0 = p_int + self.grip_offset_B + self._tremor.offset(t) + self._steering.offset_B
        self._p0_f = (float(p0[0]), float(p0[1]), float(p0[2]))
        self._v0_f = (float(v_int[0]), float(v_int[1]), float(v_int[2]))
        ux, uy, uz = self._v0_f
        speed = math.sqrt(ux * ux + uy * uy + uz * uz)
        if speed > MOVING_MPS:
            self._dir_f = (ux / speed, uy / speed, uz / speed)
        if self._hand is not None:
            # A person moves their own arm along the path they mean: the command carries the
            # force that accelerates the arm's mass there (an internal model of one's own limb),
            # so the spring only answers the deviation. Without it a heavy, soft hand (3 kg on
            # 100 N/m, ~0.7 Hz) overshot each corner's stop by its own momentum and swung back
            # into the wall. From the intended velocity over one period (a half-period late).
            prev = self._v_int_prev
            if prev is not None:
                m = self.impedance.mass * self.impedance.inertia_feedforward / period
                v0 = self._v0_f
                self._ff_f = (m * (v0[0] - prev[0]), m * (v0[1] - prev[1]), m * (v0[2] - prev[2]))
            self._v_int_prev = self._v0_f

    def _mark_passed(self, t: float, tau: float) -> None:
        plan = self.plan_timeline
        if plan is None:
            return
        for name in ("trace_start", "trace_end", "release_at"):
            if name not in self._passed and tau >= getattr(plan, name):
                self._passed[name] = t

    def apply(self, model: Any, data: Any, t: float) -> FloatArray:
        """Before one physics step at ``t`` (s), with ``data``'s kinematics and velocities
        current: write the hand's force into ``data.xfrc_applied``; return it (N, frame B).

        Four times per control period: the arithmetic is on Python floats (numpy's per-call
        cost dominates at this size)."""
        if not self._gripping:
            return self.last_force_B
        gx, gy, gz = data.site_xpos[self._grip_site].tolist()
        # [angular; linear] velocity of the grip point, world axes
        mujoco.mj_objectVelocity(
            model, data, mujoco.mjtObj.mjOBJ_SITE, self._grip_site, self._vel6, 0
        )
        _, _, _, vx, vy, vz = self._vel6.tolist()
        dt = t - self._t0
        act = self._activation
        k, d = act.stiffness, act.damping
        (px, py, pz), (ux, uy, uz) = self._p0_f, self._v0_f
        ex, ey, ez = px + dt * ux - gx, py + dt * uy - gy, pz + dt * uz - gz
        wx, wy, wz = ux - vx, uy - vy, uz - vz
        # along the direction of motion, the stiffness without the co-contraction's share
        nx, ny, nz = self._dir_f
        e_n = (act.stiffness_along - k) * (ex * nx + ey * ny + ez * nz)
        e_n += (act.damping_along - d) * (wx * nx + wy * ny + wz * nz)
        ax, ay, az = self._ff_f
        fx = k * ex + d * wx + e_n * nx + ax
        fy = k * ey + d * wy + e_n * ny + ay
        fz = k * ez + d * wz + e_n * nz + az
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        limit = self.impedance.max_force
        if norm > limit:
            s = limit / norm
            fx, fy, fz = fx * s, fy * s, fz * s
        if self._hand is not None:
            # on the hand's own mass, at its centre (the grip point), plus its weight held up
            sx, sy, sz = self._support_f
            xfrc = data.xfrc_applied[self._hand.body]
            xfrc[0] = fx + sx
            xfrc[1] = fy + sy
            xfrc[2] = fz + sz
        else:
            xfrc = data.xfrc_applied[self._tool_body]
            xfrc[0], xfrc[1], xfrc[2] = fx, fy, fz
            # moment of the force about the tool's centre of mass
            cx, cy, cz = data.xipos[self._tool_body].tolist()
            rx, ry, rz = gx - cx, gy - cy, gz - cz
            xfrc[3] = ry * fz - rz * fy
            xfrc[4] = rz * fx - rx * fz
            xfrc[5] = rx * fy - ry * fx
        force = np.array((fx, fy, fz))
        self.last_force_B = force
        return force


def _corner_windows(
    trace_start: float, trace: tuple[Segment, ...], lead_s: float
) -> tuple[tuple[float, float], ...]:
    """Time spans of the corner arcs (the last piece of each segment that has two), opened
    ``lead_s`` early: a person stiffens before the turn, not in it."""
    windows: list[tuple[float, float]] = []
    t = trace_start
    for seg in trace:
        if len(seg.pieces) >= 2:
            lengths = [p.length for p in seg.pieces]
            s_corner = sum(lengths[:-1]) / sum(lengths)
            lo, hi = 0.0, 1.0  # min-jerk progress is monotonic: invert by bisection
            for _ in range(50):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if min_jerk(mid)[0] < s_corner else (lo, mid)
            windows.append((t + hi * seg.duration - lead_s, t + seg.duration))
        t += seg.duration
    return tuple(windows)


def paper_task(
    kinematics: Tx90Kinematics | None = None,
    *,
    workpiece: RoundedBlock = WORKPIECE,
    wall_offset: float = 0.006,
    trace_z: float = 0.33,
    trace_duration: float = 14.0,
    impedance: HandImpedance | None = None,
    tremor_amplitude: float = 1e-4,
    steering: SteeringParams | None = None,
    corner_lead_s: float = 0.3,
    pacing: PacingParams | None = None,
    paced: bool = True,
) -> VirtualOperator:
    """The paper's teaching task, times in s since the plant's reset at ``home``.

    Grip the handle at the home pose (0.2 s), lower the stylus to the trace height beside the
    +x wall (0.5-2.0 s), trace the outline once counter-clockwise at constant ``trace_z`` with the
    stylus-ball centre ``wall_offset`` outside the wall (2.5 s to 2.5 + ``trace_duration``),
    hold, release 0.5 s later and stay still. The trace is five minimum-jerk moves that stop at
    the end of each corner (humans slow down in corners), durations proportional to length; the
    hand co-contracts through each corner arc, from ``corner_lead_s`` before it. The person
    paces the task to the stylus (sim/pacing.py: ``pacing``, default PacingParams(); ``paced=False``
    keeps the plan's clock), so the times of a very soft grip's run come later than planned.
    """
    if not 4.0 <= trace_duration <= 120.0:
        raise ValueError(f"trace_duration={trace_duration}: allowed 4..120 s")
    if not 0.0 <= corner_lead_s <= 2.0:
        raise ValueError(f"corner_lead_s={corner_lead_s}: allowed 0..2 s")
    kin = kinematics or Tx90Kinematics.from_model_file()
    T_home_tip = kin.fk(kin.q_home, "tool_tip")
    T_home_grip = kin.fk(kin.q_home, "grip")
    home_tip = tuple(float(x) for x in T_home_tip[:3, 3])
    grip_offset_B = T_home_grip[:3, 3] - T_home_tip[:3, 3]
    start = workpiece.start_point(wall_offset, trace_z)
    curves = workpiece.outline(wall_offset, trace_z)
    # five moves: half side + corner, (side + corner) x 3, final half side
    groups = [curves[0:2], curves[2:4], curves[4:6], curves[6:8], curves[8:9]]
    total = sum(c.length for c in curves)
    trace = tuple(
        Segment(pieces=tuple(g), duration=trace_duration * sum(c.length for c in g) / total)
        for g in groups
    )
    home = (home_tip[0], home_tip[1], home_tip[2])
    segments = (
        Segment(pieces=(Hold(home),), duration=0.5),
        Segment(pieces=(Line(start=home, end=start),), duration=1.5),
        Segment(pieces=(Hold(start),), duration=0.5),
        *trace,
        Segment(pieces=(Hold(start),), duration=0.5),
    )
    trace_start = 2.5
    trace_end = trace_start + trace_duration
    timeline = TaskTimeline(
        grip_at=0.2, trace_start=trace_start, trace_end=trace_end, release_at=trace_end + 0.5
    )
    return VirtualOperator(
        TimedPath(segments),
        grip_offset_B=grip_offset_B,
        impedance=impedance,
        timeline=timeline,
        tremor_amplitude=tremor_amplitude,
        steering=steering,
        cocontraction_windows=_corner_windows(trace_start, trace, corner_lead_s),
        pacing=(pacing or PacingParams()) if paced else None,
    )


def original_paper_task(
    kinematics: Tx90Kinematics | None = None, *, trace_duration: float = 14.0
) -> VirtualOperator:
    """The paper task with this project's original operator: a massless spring-damper hand
    (300 N/m, 10 N·s/m) that neither stiffens nor steers, its force held over each control
    period. Kept so that earlier runs (and the paper's PI as it was tuned) can be reproduced."""
    hand = HandImpedance(mass=0.0, force_stiffening=0.0, max_cocontraction=1.0)
    op = paper_task(
        kinematics,
        trace_duration=trace_duration,
        impedance=hand,
        steering=SteeringParams(gain=0.0),
        paced=False,
    )
    op.physics_rate = False
    op.cocontraction_windows = ()
    return op
