"""The plant: the MuJoCo TX90 cell stepped one control period at a time (SI, frame B).

Time is the plant's own simulated time (s since ``reset``), advanced only by ``step``. One
control period is an integer number of physics steps (default 4 ms = 4 x 1 ms); MuJoCo warnings
raise ``MujocoWarningError``. The only randomness (the operator's tremor) comes from ``seed``,
so the same seed gives bit-identical runs.

Per period ``step`` does: the operator's period update (grip, activation, steering, voluntary
target), the drives' torque feed-forward ``tau_ff`` (payload gravity, inertia of a planned move,
viscous friction; see ``sim/drive_feedforward.py``), for each physics step the servo target
``ctrl = q_sp(t_k) + (kv/kp) qd_ff + tau_ff / kp`` (a stiff PD servo tracking the set-point at
the start of that physics step, see ``sim/servo.py`` and the MJCF header) and the hand's
spring-damper force from the state at the start of that step (``mj_step1``, operator,
``mj_step2``), then a kinematics refresh (site poses are those of ``q`` at ``time``) and the
warning check. The sensor wrench is MuJoCo's value from the last physics step (state at the
start of that 1 ms step).

Accuracy (tests/sim/test_sim_servo_accuracy.py): at rest the tool tip sits on the forward
kinematics of the set-point to well under 1 µm; on a 50 mm/s movel it stays within ~0.06 mm
(the acceleration transients at the start and the end of the line).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from sim import tx90_data
from sim.drive_feedforward import DriveFeedForward
from sim.hand_body import model_with_hand
from sim.kinematics import DEFAULT_MODEL_PATH
from sim.operator import VirtualOperator
from sim.sensor import WristForceTorqueSensor
from sim.servo import JointServoSetpoints, Mode

FloatArray = npt.NDArray[np.float64]


class MujocoWarningError(RuntimeError):
    """MuJoCo raised a warning (bad state, full contact buffer, ...): the run is invalid."""


def substeps_for(control_period: float, timestep: float) -> int:
    """Physics steps per control period; ValueError unless it is a whole number >= 1."""
    if not (math.isfinite(control_period) and control_period > 0.0):
        raise ValueError(f"control_period={control_period}: allowed > 0 s")
    if not (math.isfinite(timestep) and 0.0 < timestep <= 0.01):
        raise ValueError(f"timestep={timestep}: allowed 0 < dt <= 0.01 s")
    ratio = control_period / timestep
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ValueError(
            f"control_period={control_period}: allowed an integer multiple (>= 1) of the "
            f"physics timestep {timestep} s"
        )
    return int(n)


class Plant:
    """The simulated cell; the controller owns it and steps it in lockstep with its ticks."""

    def __init__(
        self,
        *,
        control_period: float = 0.004,
        seed: int = 0,
        operator: VirtualOperator | None = None,
        timestep: float | None = None,
        model_path: str | Path | None = None,
    ) -> None:
        path = Path(model_path) if model_path is not None else DEFAULT_MODEL_PATH
        if operator is not None and operator.hand_mass > 0.0:
            self._model: Any = model_with_hand(path)  # the hand's mass on the handle
        else:
            self._model = mujoco.MjModel.from_xml_path(str(path))
        if timestep is not None:
            substeps_for(control_period, timestep)  # validate before touching the model
            self._model.opt.timestep = timestep
        self._substeps = substeps_for(control_period, float(self._model.opt.timestep))
        self._period = float(control_period)
        self._data: Any = mujoco.MjData(self._model)
        self._seed = int(seed)
        self._operator = operator
        self._sensor = WristForceTorqueSensor(self._model)
        gain = self._model.actuator_gainprm[:6, 0]
        self._ff_ratio = -self._model.actuator_biasprm[:6, 2] / gain  # kv / kp per joint
        self._inv_kp = 1.0 / gain
        self._inv_period = 1.0 / self._period
        self._zero6 = np.zeros(6)
        self._feed_forward = DriveFeedForward(self._model)
        q_min = self._model.jnt_range[:6, 0].copy()
        q_max = self._model.jnt_range[:6, 1].copy()
        self._servo = JointServoSetpoints(
            q_min=q_min,
            q_max=q_max,
            qd_max=tx90_data.QD_MAXIMUM,
            substeps=self._substeps,
            period=self._period,
        )
        self._site_ids = {
            name: mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_SITE, name)
            for name in ("flange", "ft_sensor", "tool_tip", "grip")
        }
        self._steps = 0
        self._wrench_S = np.zeros(6)
        self.reset()

    # --- configuration ------------------------------------------------------------------------
    @property
    def model(self) -> Any:
        """The MuJoCo model (read it; changing it changes the physics)."""
        return self._model

    @property
    def data(self) -> Any:
        """The MuJoCo data."""
        return self._data

    @property
    def control_period(self) -> float:
        return self._period

    @property
    def substeps(self) -> int:
        return self._substeps

    @property
    def operator(self) -> VirtualOperator | None:
        return self._operator

    @property
    def mode(self) -> Mode:
        return self._servo.mode

    # --- run ----------------------------------------------------------------------------------
    def reset(self, keyframe: str = "home") -> None:
        """Put the arm at ``keyframe`` at rest, time 0, position mode holding that pose.

        The set-point is the keyframe; the joints start in static equilibrium under gravity, so
        a reading taken right after reset is the tool's static weight (a valid sensor bias).
        """
        key = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
        if key < 0:
            raise ValueError(f"keyframe={keyframe!r}: allowed 'home'")
        m, d = self._model, self._data
        mujoco.mj_resetDataKeyframe(m, d, key)
        q_sp = d.qpos[:6].copy()
        self._servo.reset(q_sp)
        self._servo.set_mode("position")
        # start in static equilibrium: the drives hold the weight the feed-forward does not
        # cover (none, once it converges) by a deflection tau / kp, so nothing moves
        for _ in range(3):
            mujoco.mj_forward(m, d)
            d.ctrl[:6] = q_sp + self._inv_kp * self._feed_forward.payload_gravity(d)
            tau = d.qfrc_bias[:6] - d.qfrc_passive[:6]
            d.qpos[:6] = d.ctrl[:6] - self._inv_kp * tau
        mujoco.mj_forward(m, d)
        self._check_warnings()
        self._wrench_S = self._sensor.read(self._data)
        self._steps = 0
        self._qd_ff_prev = np.zeros(6)
        if self._operator is not None:
            self._operator.bind(self._model, np.random.default_rng(self._seed))

    def set_mode(self, mode: str) -> None:
        """``"position"`` (q_ref from the motion queue) or ``"velocity"`` (integrates qd_ref)."""
        self._servo.set_mode(mode)

    def command(self, q_ref: npt.ArrayLike | None, qd_ref: npt.ArrayLike | None = None) -> None:
        """Joint servo reference for the next control period (rad, rad/s); see sim/servo.py."""
        self._servo.command(q_ref, qd_ref)

    def step(self) -> None:
        """Advance one control period."""
        m, d = self._model, self._data
        op = self._operator
        t0 = self.time
        if op is not None:
            op.begin_period(m, d, t0, self._period)
            if not op.physics_rate:
                op.apply(m, d, t0)  # the original operator: held over the period
                op = None
        targets, qd_ff = self._servo.plan()
        # set-point acceleration (position mode: a planned move): the change of the mean
        # set-point speed from the last period; none for an external velocity stream, whose
        # derivative is the outer loop's noise (see sim/drive_feedforward.py)
        if self._servo.mode == "position":
            qdd_ff = (qd_ff - self._qd_ff_prev) * self._inv_period
        else:
            qdd_ff = self._zero6
        self._qd_ff_prev = qd_ff
        tau_ff = self._feed_forward.torque(d, qd_ff, qdd_ff)
        targets += self._ff_ratio * qd_ff + self._inv_kp * tau_ff
        ctrl = d.ctrl
        dt = self._period / self._substeps
        for k in range(self._substeps):
            ctrl[:] = targets[k]
            if op is None:
                mujoco.mj_step(m, d)
            else:
                # step1 makes the kinematics and velocities of this state current, so the hand's
                # spring-damper acts on where the grip is now, at the physics rate
                mujoco.mj_step1(m, d)
                op.apply(m, d, t0 + k * dt)
                mujoco.mj_step2(m, d)
        # mj_step leaves the poses of the state before its integration: refresh them so the
        # site poses are those of the joint angles ``q`` at ``time``
        mujoco.mj_kinematics(m, d)
        self._check_warnings()
        self._steps += 1
        self._wrench_S = self._sensor.read(d)

    def _check_warnings(self) -> None:
        counts = self._data.warning.number
        if np.count_nonzero(counts):  # a C call: ndarray.any() goes through Python
            names = [mujoco.mjtWarning(i).name for i in np.flatnonzero(counts)]
            raise MujocoWarningError(
                f"MuJoCo warning {', '.join(names)} at t={self._data.time:.4f} s"
            )

    # --- state --------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time since reset (s), an exact multiple of the control period."""
        return self._steps * self._period

    @property
    def q(self) -> FloatArray:
        """Measured joint angles (rad)."""
        return np.array(self._data.qpos[:6])

    @property
    def qd(self) -> FloatArray:
        """Measured joint speeds (rad/s)."""
        return np.array(self._data.qvel[:6])

    @property
    def q_setpoint(self) -> FloatArray:
        """The drives' set-point (rad): the commanded position, what ``herej()`` reports."""
        return self._servo.q_setpoint

    @property
    def qd_setpoint(self) -> FloatArray:
        """The drives' set-point velocity over the last period (rad/s)."""
        return self._servo.qd_setpoint

    @property
    def joint_torque(self) -> FloatArray:
        """Drive torques of the last physics step (N·m)."""
        return np.array(self._data.actuator_force[:6])

    @property
    def limit_hits(self) -> int:
        """Control periods whose reference was clamped to a joint range or speed."""
        return self._servo.limit_hits

    def sensor_wrench_S(self) -> FloatArray:
        """Wrench on the sensor's tool side, frame S (N, N·m): +Fx when the tool is pulled +x_S."""
        return self._wrench_S.copy()

    def site_id(self, site: str) -> int:
        """MuJoCo's id of ``flange``, ``ft_sensor``, ``tool_tip`` or ``grip`` (for
        ``data.site_xpos[id]`` on a hot path)."""
        sid = self._site_ids.get(site, -1)
        if sid < 0:
            raise ValueError(f"site={site!r}: allowed {', '.join(self._site_ids)}")
        return int(sid)

    def site_pose_B(self, site: str) -> FloatArray:
        """Pose T_B_site (4x4) of ``flange``, ``ft_sensor``, ``tool_tip`` or ``grip``."""
        sid = self._site_ids.get(site, -1)
        if sid < 0:
            raise ValueError(f"site={site!r}: allowed {', '.join(self._site_ids)}")
        T = np.eye(4)
        T[:3, :3] = self._data.site_xmat[sid].reshape(3, 3)
        T[:3, 3] = self._data.site_xpos[sid]
        return T

    def tool_pose_B(self) -> FloatArray:
        """Pose T_B_T (4x4) of the TCP (``tool_tip``) in the base frame."""
        return self.site_pose_B("tool_tip")
