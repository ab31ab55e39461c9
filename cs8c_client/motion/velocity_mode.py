"""`$velTool` / `$setVelCmd` emulation: tool-frame twist commands integrated into joint commands.

Per tick: the latest command (zero if it was not refreshed since the previous tick: the
watchdog the ROS-I/FAPS drivers rely on) -> saturation to the mdesc's tvel/rvel -> locked axes
replaced by a proportional pull toward the pose at mode entry -> damped least-squares inverse of
the tool Jacobian (tool frame) -> joint speed clamp (vel % of nominal) -> range margins ->
acceleration limit (accel/decel % of nominal) -> integration: herej is the commanded position.
The per-joint steps run on the six values as Python floats (joint_rates' `*_f` functions).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from cs8c_client.motion import val3_units as units
from cs8c_client.motion.arm_model import KinematicModel
from cs8c_client.motion.config import MotionConfig
from cs8c_client.motion.frame_kinematics import FrameKinematics
from cs8c_client.motion.joint_rates import (
    clamp_ratio_f,
    dls_inverse,
    limit_acceleration_f,
    range_margin_scale_f,
)
from cs8c_client.motion.mdesc import MDesc

FloatArray = npt.NDArray[np.float64]

NO_LOCK: tuple[bool, ...] = (False,) * 6


class VelocityMode:
    """Velocity control in the tool frame, from mode entry until the caller leaves the mode.

    `locked` is a mask over [x, y, z, rx, ry, rz] of the tool frame *at mode entry* (a fixed
    frame): those components of the command are ignored and instead held at their entry value.
    `lock_frame="base"` takes the mask in the axes of the base frame B instead (positions of the
    TCP, rotations about it): a guiding mode in the base frame.
    """

    def __init__(
        self,
        kin: KinematicModel,
        cfg: MotionConfig,
        mdesc: MDesc,
        q_start: FloatArray,
        *,
        qd_start: FloatArray | None = None,
        locked: Sequence[bool] = NO_LOCK,
        frame_kin: FrameKinematics | None = None,
        lock_frame: str = "tool",
    ) -> None:
        """frame_kin: the pose/Jacobian cache of cfg.frame to share (default: a new one)."""
        if len(locked) != 6:
            raise ValueError(f"locked: expected 6 flags [x y z rx ry rz], got {len(locked)}")
        if lock_frame not in ("tool", "base"):
            raise ValueError(f"lock_frame={lock_frame!r}: allowed 'tool', 'base'")
        self.lock_frame = lock_frame
        self._kin = kin
        self._cfg = cfg
        self.mdesc = mdesc
        self.locked = np.array([bool(b) for b in locked])
        self._any_locked = bool(np.any(self.locked))
        self.q = np.array(q_start, dtype=np.float64)
        self.qd = np.zeros(6) if qd_start is None else np.array(qd_start, dtype=np.float64)
        self._qd_mean = self.qd.copy()  # the mean speed of the last period (rad/s)
        self._frame_kin = frame_kin if frame_kin is not None else FrameKinematics(kin, cfg.frame)
        self.T_ref = kin.fk(self.q, cfg.frame)  # pose at mode entry (lock reference)
        self._R_E_inv = np.ascontiguousarray(self.T_ref[:3, :3].T)
        self._R_ref_T = self._R_E_inv  # R_ref^T, for the base frame's rotation error
        if lock_frame == "base":
            self._R_E_inv = np.eye(3)  # the lock axes are the base's, at the entry TCP
        self._p_ref = self.T_ref[:3, 3].copy()
        qd_nom = np.asarray(kin.qd_nominal, dtype=np.float64)
        self._qd_max = qd_nom * mdesc.vel_fraction
        qdd_nom = qd_nom / cfg.accel_time_s
        self._acc = qdd_nom * mdesc.accel_fraction
        self._dec = qdd_nom * mdesc.decel_fraction
        # The same limits as floats for the per-joint steps of the tick.
        self._qd_max_f: list[float] = self._qd_max.tolist()
        self._acc_f: list[float] = self._acc.tolist()
        self._dec_f: list[float] = self._dec.tolist()
        self._q_min_f: list[float] = np.asarray(kin.q_min, dtype=np.float64).tolist()
        self._q_max_f: list[float] = np.asarray(kin.q_max, dtype=np.float64).tolist()
        self._cmd = np.zeros(6)
        self._fresh = False
        self.stopping = False
        self.watchdog_drops = 0  # ticks where a nonzero command had expired

    # -- commands ------------------------------------------------------------------------
    def set_vel_cmd(self, cmd_val3: Sequence[float] | FloatArray) -> None:
        """`$setVelCmd`: [vx, vy, vz mm/s, wx, wy, wz °/s] in the tool frame, for the next tick."""
        self.set_vel_cmd_si(units.twist_val3_to_si(cmd_val3))

    def set_vel_cmd_si(self, v_T: FloatArray) -> None:
        """Same in SI: [m/s ×3, rad/s ×3] in the tool frame."""
        v = np.asarray(v_T, dtype=np.float64)
        if v.shape != (6,) or not all(map(math.isfinite, v.tolist())):
            raise ValueError(f"v_T: expected 6 finite values, got {v!r}")
        if self.stopping:
            return
        self._cmd = v.copy()
        self._fresh = True

    def stop(self) -> None:
        """Ignore further commands and decelerate to rest (resetMotion from velocity mode)."""
        self.stopping = True
        self._cmd = np.zeros(6)
        self._fresh = False

    @property
    def at_rest(self) -> bool:
        return not np.any(self.qd)

    # -- one period ----------------------------------------------------------------------
    def tick(self, period: float) -> tuple[FloatArray, FloatArray]:
        """Advance one period; returns (q at its end, mean qd over it), rad and rad/s."""
        if self._fresh:
            v_T = self._cmd
        else:
            if np.any(self._cmd):
                self.watchdog_drops += 1
            v_T = np.zeros(6)
            self._cmd = v_T
        self._fresh = False  # must be refreshed before the next tick

        v_T = self._saturate(v_T)
        T_cur, J = self._frame_kin.pose_jacobian(self.q)  # one kinematics pass per q
        if self._any_locked and not self.stopping:
            v_T = self._apply_locks(v_T, T_cur)
        cfg = self._cfg
        qd_t: list[float] = dls_inverse(J, v_T, cfg.dls_sigma_min, cfg.dls_lambda_max).tolist()
        ratio = clamp_ratio_f(qd_t, self._qd_max_f)
        if ratio > 1.0:
            qd_t = [v / ratio for v in qd_t]
        q: list[float] = self.q.tolist()
        scale = range_margin_scale_f(
            q,
            qd_t,
            q_min=self._q_min_f,
            q_max=self._q_max_f,
            margin=cfg.range_margin_rad,
            qd_max=self._qd_max_f,
            decel=self._dec_f,
        )
        if scale is not None:
            qd_t = [v * scale for v in qd_t]
        qd_old: list[float] = self.qd.tolist()
        qd_new = limit_acceleration_f(qd_old, qd_t, self._acc_f, self._dec_f, period)
        # Trapezoidal integration: the mean velocity over the period moves the joints.
        q_new: list[float] = []
        qd_mean: list[float] = []
        for j in range(6):
            qj = q[j]
            step = 0.5 * (qd_old[j] + qd_new[j]) * period
            qn = min(max(qj + step, self._q_min_f[j]), self._q_max_f[j])
            q_new.append(qn)
            qd_mean.append((qn - qj) / period)
        self.q = np.array(q_new)
        self.qd = np.array([0.0 if abs(v) < 1e-12 else v for v in qd_new])
        self._qd_mean = np.array(qd_mean)
        return np.array(q_new), np.array(qd_mean)

    def coast(self, seconds: float) -> None:
        """Periods that got no tick (the task was late): the drive went on along the last
        set-point at its mean speed (hardware/mujoco_arm.py), so the commanded joints go on
        with it; else every skipped cycle left the command a period behind the arm, and what
        herej() reports (the recording, the replay's path) drifted off the tool."""
        if seconds <= 0.0 or not np.any(self._qd_mean):
            return
        q = self.q + self._qd_mean * seconds
        self.q = np.minimum(np.maximum(q, self._q_min_f), self._q_max_f)

    def pose(self) -> FloatArray:
        """T_B_frame at the commanded joints q (4x4, m), from the shared pose cache."""
        return self._frame_kin.pose(self.q)

    def _saturate(self, v_T: FloatArray) -> FloatArray:
        """Scale the whole twist so |v| <= tvel and |w| <= rvel (direction kept)."""
        vx, vy, vz, wx, wy, wz = v_T.tolist()
        vn = math.sqrt(vx * vx + vy * vy + vz * vz)
        wn = math.sqrt(wx * wx + wy * wy + wz * wz)
        s = 1.0
        if vn > self.mdesc.tvel_si:
            s = min(s, self.mdesc.tvel_si / vn)
        if wn > self.mdesc.rvel_si:
            s = min(s, self.mdesc.rvel_si / wn)
        out: FloatArray = v_T * s
        return out

    def _apply_locks(self, v_T: FloatArray, T_cur: FloatArray) -> FloatArray:
        """Replace locked components (entry frame E) by a pull toward the entry pose."""
        R_ET = self._R_E_inv @ T_cur[:3, :3]  # current tool axes in the entry frame
        # Command and error, both expressed in the entry frame (rows: linear, angular).
        v_E = v_T.reshape(2, 3) @ R_ET.T
        err = np.empty((2, 3))
        err[0] = self._R_E_inv @ (T_cur[:3, 3] - self._p_ref)
        if self.lock_frame == "base":  # rotation from the entry orientation, in base axes
            err[1] = pin.log3(T_cur[:3, :3] @ self._R_ref_T)
        else:
            err[1] = pin.log3(R_ET)
        v_E = np.where(self.locked.reshape(2, 3), -self._cfg.lock_gain * err, v_E)
        out: FloatArray = (v_E @ R_ET).reshape(6)
        return out
