"""The emulated CS8C motion layer: one object, VAL3-named instructions, driven by `tick`.

Position mode is the default (as on the CS8C). `vel_tool(mdesc)` enters velocity mode
(`$velTool`); `reset_motion()` stops, flushes the queue and returns to position mode (the
paper's TEACH → REPLAY transition). `tick(now, period)` returns the joint servo reference for
the next period: q_ref (rad) is the commanded position at now + period, qd_ref (rad/s) the mean
commanded velocity over the period, so q_ref = herej_before + qd_ref · period.
SI at the core; the `*_val3` / `*_deg` / `*_point` variants take VAL3 units.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum

import numpy as np
import numpy.typing as npt

from cs8c_client.motion import val3_units as units
from cs8c_client.motion.arm_model import KinematicModel
from cs8c_client.motion.config import MotionConfig
from cs8c_client.motion.errors import MotionModeError, MotionQueueFull, UnreachableError
from cs8c_client.motion.frame_kinematics import FrameKinematics
from cs8c_client.motion.ik import solve_ik
from cs8c_client.motion.mdesc import DEFAULT_MDESC, MDesc
from cs8c_client.motion.paths import CartesianLinePath, JointLinePath, Path, check_in_range
from cs8c_client.motion.position_mode import Move, PositionMode
from cs8c_client.motion.velocity_mode import NO_LOCK, VelocityMode

FloatArray = npt.NDArray[np.float64]


class MotionMode(Enum):
    POSITION = "position"
    VELOCITY = "velocity"
    STOPPING_VELOCITY = "stopping_velocity"  # resetMotion() from velocity mode, decelerating


#: The longest gap between two ticks the command goes on along its last speed (s): as long as
#: the drive interpolates its set-point (the emulated one, hardware/mujoco_arm.py, takes this
#: value); after a longer silence its watchdog has stopped the arm.
COAST_MAX_S = 0.05


class Cs8cMotion:
    """VAL3 motion instructions over a kinematic model (e.g. sim.kinematics.Tx90Kinematics)."""

    def __init__(
        self,
        kin: KinematicModel,
        q_start: Sequence[float] | FloatArray,
        cfg: MotionConfig | None = None,
    ) -> None:
        self._kin = kin
        self.cfg = cfg or MotionConfig()
        q0 = np.array(q_start, dtype=np.float64)
        if q0.shape != (6,):
            raise ValueError(f"q_start: expected 6 joints (rad), got shape {q0.shape}")
        check_in_range(kin, q0, "q_start")
        self._frame_kin = FrameKinematics(kin, self.cfg.frame)  # shared with velocity mode
        self._pos = PositionMode(q0, self.cfg.queue_size)
        self._vel: VelocityMode | None = None
        self._mode = MotionMode.POSITION
        self._q_cmd = q0.copy()
        self._qd_cmd = np.zeros(6)
        self._tail_q = q0.copy()  # where the next queued move will start
        self._next_id = 1
        self._last_period = 0.004
        self._t_next = 0.0  # end of the last tick = `now` of the next one
        self._settled_since: float | None = None
        self._settled_now = False

    # -- state -----------------------------------------------------------------------------
    @property
    def mode(self) -> MotionMode:
        return self._mode

    def herej(self) -> FloatArray:
        """Commanded joints (rad), as sent to the amplifiers (not the encoders)."""
        return self._q_cmd.copy()

    def herej_deg(self) -> FloatArray:
        return units.joints_rad_to_deg(self._q_cmd)

    def here(self) -> FloatArray:
        """Commanded tool pose T_B_T (4x4, m) from herej()."""
        return self._frame_kin.pose(self._q_cmd)

    def here_position(self) -> tuple[float, float, float]:
        """The position of here() (m, frame B), without copying the pose."""
        x, y, z = self._frame_kin.pose_jacobian(self._q_cmd)[0][:3, 3].tolist()
        return x, y, z

    def here_point(self) -> units.Val3Trsf:
        """here() in VAL3 units (mm, degrees X-Y'-Z'')."""
        return units.Val3Trsf.from_matrix(self.here())

    def joint_speed_cmd(self) -> FloatArray:
        """Commanded joint speeds (rad/s), as `$getJntSpeedCmd`."""
        return self._qd_cmd.copy()

    # -- velocity mode ---------------------------------------------------------------------
    def vel_tool(
        self,
        mdesc: MDesc = DEFAULT_MDESC,
        locked: Sequence[bool] = NO_LOCK,
        lock_frame: str = "tool",
    ) -> None:
        """`$velTool(tool, mdesc)`: enter tool-frame velocity mode from rest.

        locked: mask over [x y z rx ry rz] of the tool frame at entry held at their entry value
        (lock_frame "base": of the base frame's axes at the entry TCP).
        """
        if self._mode is MotionMode.VELOCITY:
            raise MotionModeError("$velTool: already in velocity mode; call reset_motion() first")
        if self._mode is MotionMode.STOPPING_VELOCITY or not self._pos.end_of_moves():
            raise MotionModeError("$velTool: moves still running; call reset_motion() and wait")
        self._vel = VelocityMode(
            self._kin,
            self.cfg,
            mdesc,
            self._q_cmd,
            locked=locked,
            frame_kin=self._frame_kin,
            lock_frame=lock_frame,
        )
        self._mode = MotionMode.VELOCITY

    def set_vel_cmd(self, cmd: Sequence[float] | FloatArray) -> None:
        """`$setVelCmd`: [vx vy vz mm/s, wx wy wz °/s], tool frame; valid for the next tick only."""
        self._velocity_mode("$setVelCmd").set_vel_cmd(cmd)

    def set_vel_cmd_si(self, v_T: FloatArray) -> None:
        """`$setVelCmd` in SI: [m/s ×3, rad/s ×3], tool frame; valid for the next tick only."""
        self._velocity_mode("$setVelCmd").set_vel_cmd_si(v_T)

    def _velocity_mode(self, what: str) -> VelocityMode:
        if self._mode is not MotionMode.VELOCITY or self._vel is None:
            raise MotionModeError(f"{what}: not in velocity mode (call vel_tool first)")
        return self._vel

    @property
    def watchdog_drops(self) -> int:
        """Ticks in velocity mode where a nonzero command expired unrefreshed."""
        return 0 if self._vel is None else self._vel.watchdog_drops

    # -- position mode ---------------------------------------------------------------------
    def tail_joints(self) -> FloatArray:
        """Where the next queued move will start (rad): the last target, or herej() at rest."""
        return self._tail_q.copy()

    def queue_free(self) -> int:
        """Free slots in the motion memory (0: the next move raises MotionQueueFull)."""
        return self._pos.free()

    def movej(self, target: FloatArray | Sequence[float], mdesc: MDesc = DEFAULT_MDESC) -> int:
        """Queue a joint-interpolated move to joints (6, rad) or to a tool pose (4x4, m).

        A pose is solved by IK in the configuration of the previous target. Raises
        JointLimitError / UnreachableError / MotionQueueFull before anything moves. Returns the
        move id.
        """
        self._check_can_queue("movej")
        tgt = np.asarray(target, dtype=np.float64)
        if tgt.shape == (4, 4):
            q1, ok = solve_ik(self._kin, tgt, self._tail_q, self.cfg.frame, max_iter=200)
            if not ok:
                raise UnreachableError("movej: target pose out of reach (no IK solution)")
        elif tgt.shape == (6,):
            q1 = tgt
        else:
            raise ValueError(f"movej target: expected 6 joints or a 4x4 pose, got {tgt.shape}")
        check_in_range(self._kin, q1, "movej target")
        return self._queue(JointLinePath(self._kin, self.cfg, mdesc, self._tail_q, q1), mdesc)

    def movej_deg(self, q_deg: Sequence[float], mdesc: MDesc = DEFAULT_MDESC) -> int:
        """movej to a VAL3 `joint` (degrees)."""
        return self.movej(units.joints_deg_to_rad(q_deg), mdesc)

    def movel(self, T_target: FloatArray, mdesc: MDesc = DEFAULT_MDESC) -> int:
        """Queue a straight TCP line to T_target (4x4, m, base frame), orientation slerped.

        The whole line is checked (IK from the previous target's configuration, joint limits,
        no configuration change) before queuing; StraightLineError / JointLimitError otherwise.
        """
        self._check_can_queue("movel")
        T = np.asarray(T_target, dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"movel target: expected a 4x4 pose, got shape {T.shape}")
        return self._queue(CartesianLinePath(self._kin, self.cfg, mdesc, self._tail_q, T), mdesc)

    def movel_point(self, p: units.Val3Trsf, mdesc: MDesc = DEFAULT_MDESC) -> int:
        """movel to a VAL3 point (mm, degrees)."""
        return self.movel(p.to_matrix(), mdesc)

    def _check_can_queue(self, what: str) -> None:
        if self._mode is MotionMode.VELOCITY:
            raise MotionModeError(f"{what}: in velocity mode (call reset_motion() first)")
        if self._pos.free() <= 0:
            raise MotionQueueFull(f"{what}: motion queue full ({self.cfg.queue_size} moves)")

    def _queue(self, path: Path, mdesc: MDesc) -> int:
        move_id = self._next_id
        self._next_id += 1
        self._pos.push(Move(move_id, path, mdesc))
        self._tail_q = path.q_end.copy()
        return move_id

    def wait_end_move(self) -> None:
        """`waitEndMove()` (non-blocking part): cancel the blend of the last queued move.

        The caller then awaits `end_of_moves()` (commanded position at the end).
        """
        self._pos.cancel_last_blend()

    def end_of_moves(self) -> bool:
        """True in position mode once every queued move has been commanded to its end."""
        return self._mode is MotionMode.POSITION and self._pos.end_of_moves()

    is_empty = end_of_moves  # VAL3 isEmpty()

    def reset_motion(self, j_start: FloatArray | Sequence[float] | None = None) -> None:
        """`resetMotion([jStart])`: stop on the path, flush the queue, return to position mode.

        From velocity mode the arm decelerates (mdesc decel) before position mode takes over.
        With j_start, a joint move to it is queued (the connection move).
        """
        if self._mode is MotionMode.VELOCITY:
            assert self._vel is not None
            self._vel.stop()
            self._mode = MotionMode.STOPPING_VELOCITY
            self._tail_q = self._predict_velocity_stop(self._vel)
            self._pos = PositionMode(self._tail_q, self.cfg.queue_size)
        elif self._mode is MotionMode.POSITION:
            self._pos.reset()
            self._tail_q = self._predict_position_stop()
        if j_start is not None:
            self.movej(np.asarray(j_start, dtype=np.float64))

    def _predict_velocity_stop(self, vm: VelocityMode) -> FloatArray:
        """Where the decelerating velocity mode will come to rest (same deterministic ticks)."""
        twin = VelocityMode(
            self._kin, self.cfg, vm.mdesc, vm.q, qd_start=vm.qd, frame_kin=self._frame_kin
        )
        twin.stop()
        for _ in range(100_000):
            if twin.at_rest:
                break
            twin.tick(self._last_period)
        return twin.q.copy()

    def _predict_position_stop(self) -> FloatArray:
        """Where the active moves will stop: the stop is planned at the next tick, whose `now`
        is this tick's end (contiguous ticks), as u + u̇²/decel on each path."""
        t = self._t_next
        q = self._pos.q_rest.copy()
        for m in self._pos.active:
            if m.profile is None:
                continue
            v = m.udot(t)
            u_stop = min(m.u(t) + (v * v / m.path.limits.d if v > 0.0 else 0.0), 1.0)
            q = q + (m.path.q_at(u_stop) - m.q_origin)
        return q

    # -- settling --------------------------------------------------------------------------
    def observe(self, now: float, q_measured: FloatArray) -> None:
        """Feed measured joints (rad) for `is_settled` (every joint within tol for settle_time)."""
        err = float(np.abs(np.asarray(q_measured) - self._q_cmd).max())  # the method: no dispatch
        if err < self.cfg.settle_tol_rad:
            if self._settled_since is None:
                self._settled_since = now
            self._settled_now = now - self._settled_since >= self.cfg.settle_time_s
        else:
            self._settled_since = None
            self._settled_now = False

    def is_settled(self) -> bool:
        """`isSettled()`: moves finished and the measured joints settled on the command."""
        return self.end_of_moves() and self._settled_now

    # -- the 4 ms tick ---------------------------------------------------------------------
    def tick(self, now: float, period: float) -> tuple[FloatArray, FloatArray]:
        """Advance the command by one period from `now` (s); returns (q_ref rad, qd_ref rad/s)."""
        if period <= 0.0:
            raise ValueError(f"period={period}: allowed > 0 s")
        self._last_period = period
        late = now - self._t_next  # > 0: periods without a tick before this one
        self._t_next = now + period
        if self._mode is MotionMode.POSITION:
            q, qd = self._pos.tick(now, period)
        else:
            assert self._vel is not None
            if late > 1e-9:
                self._vel.coast(min(late, COAST_MAX_S))
            q, qd = self._vel.tick(period)
            if self._mode is MotionMode.STOPPING_VELOCITY and self._vel.at_rest:
                self._mode = MotionMode.POSITION
                self._pos.q_rest = self._vel.q.copy()
                self._pos.q_cmd = self._vel.q.copy()
                self._pos.t_cmd = now + period
        self._q_cmd = q
        self._qd_cmd = qd
        return q.copy(), qd.copy()
