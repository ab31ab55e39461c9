"""The emulated CS8C running the paper's direct-teaching application: one 4 ms tick.

`Cell.tick(now, period)` is the body of the synchronous task, in ros2_control's order, on one
clock (`now` from the sync task; `t = now - t0` is the cell's elapsed time, used for keys,
events, recordings and telemetry):

1. read: the newest wrench from the `ForceTorqueSensor`, the measured state from the `Arm`;
2. update: pendant keys → mode machine → `ModeActions` (the enabling switch's keys go to the
   `EnablingDevice`); with a payload, its weight at the measured orientation is removed from
   the reading (gravity compensation); the reading judged once (`ReadingCheck`: use, hold or
   protective stop); WAIT/TEACH: the guiding mode's projection and the limits' repulsion, the
   compliance controller → tool twist → `$setVelCmd` (zero while the enabling switch is not
   held); FAULT: hold still until the cause has cleared; REPLAY: one instruction of the replay
   program; the motion layer's tick → the joint reference; TEACH: the recorder samples `here()`
   every 0.04 s; one telemetry row to the sinks;
3. write: the joint reference to the `Arm` (the simulated arm steps the plant and feeds the
   gauge link: emulation only).

The cell touches hardware only through those two interfaces (cs8c_client/hardware/).
"""

from __future__ import annotations

import collections
import dataclasses
import logging
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from cs8c_client.app.actions import ModeActions, Offload
from cs8c_client.app.config import CellConfig, with_axes
from cs8c_client.app.enabling import EnablingDevice
from cs8c_client.app.reading import Reading, ReadingCheck
from cs8c_client.control import (
    ComplianceConfig,
    Controller,
    WrenchSample,
    build_controller,
    wrench_adjoint,
)
from cs8c_client.control.gravity_compensation import GravityCompensation
from cs8c_client.control.guiding import (
    GuidingFrame,
    GuidingMode,
    controller_axes,
    projection_T,
)
from cs8c_client.control.guiding_limits import repulsion_T
from cs8c_client.control.speed_cap import SpeedCapConfig, TcpSpeedCap
from cs8c_client.hardware import (
    ForceTorqueSensor,
    FtSample,
    SensorError,
    SensorHealth,
    SensorState,
)
from cs8c_client.hardware.arm import Arm, ArmState, CommandMode
from cs8c_client.library.cell_jobs import interrupted_offers
from cs8c_client.motion import Cs8cMotion, MotionConfig, MotionMode
from cs8c_client.motion.arm_model import KinematicModel
from cs8c_client.pendant.keys import KEY_ENABLE, KEY_ENABLE_FULL
from cs8c_client.pendant.pendant import Pendant, render_user_page
from cs8c_client.sched.stages import StageTimes
from cs8c_client.teach.modes import Action, Mode, ModeMachine, guiding_hint, pendant_hint
from cs8c_client.teach.recording_dir import find_interrupted
from cs8c_client.telemetry.record import MODE_CODES
from cs8c_client.telemetry.sinks import SinkSet
from cs8c_client.telemetry.trace_log import TraceLog
from cs8c_client.val3 import Val3Application

FloatArray = NDArray[np.float64]
_log = logging.getLogger("cs8c_client.cell")

_NAN3 = (float("nan"),) * 3
_NAN6 = (float("nan"),) * 6
_ZERO6 = (0.0,) * 6
PENDANT_EVERY = 25  # ticks between pendant page refreshes (0.1 s at 4 ms)
# The tick's stages, timed separately (`Cell.stages`): pendant keys and mode actions, the
# sensor read, the arm's state and the reading's check, the controller (with the guiding
# projection and the speed cap), the motion layer (and replay), the recorder and telemetry
# row (and, on simulated time, the pendant page), and the arm write (on simulated time the
# emulated arm's plant step and gauge send; on the wall clock those follow the tick, see
# cli/wiring.py `_after_tick`).
STAGES = ("keys", "sensor", "state", "controller", "motion", "telemetry", "arm_write")
_KEYS, _SENSOR, _STATE, _CONTROLLER, _MOTION, _TELEMETRY, _ARM_WRITE = range(len(STAGES))
HEALTH_EVERY = 25  # ticks between sensor health snapshots to the sinks (0.1 s at 4 ms)


class Cell:
    """The CS8C application: modes, compliance, motion, recorder, replay, over an arm and a
    force/torque sensor.

    kinematics: the arm's kinematic model (`fk`, `jacobian`, `T_sensor_tool`); offload: runs
    work off the tick (`SyncTask.offload`); sinks: per-tick telemetry (the trace log is always
    one of them); latency_clock: a wall clock to measure force-to-command latency with (None on
    simulated time, where it means nothing); loop_p99_ms: the live loop figure for the pendant.
    """

    def __init__(
        self,
        config: CellConfig,
        *,
        sensor: ForceTorqueSensor,
        arm: Arm,
        kinematics: KinematicModel,
        T_S_T: FloatArray,
        pendant: Pendant,
        offload: Offload,
        sinks: SinkSet | None = None,
        on_quit: Callable[[], None] | None = None,
        latency_clock: Callable[[], float] | None = None,
        loop_p99_ms: Callable[[], float | None] | None = None,
        val3_app: Val3Application | None = None,
    ) -> None:
        self.config = config
        self.sensor = sensor
        self.arm = arm
        self.kin = kinematics
        self.pendant = pendant
        self.modes = ModeMachine()
        self.events: collections.deque[str] = collections.deque(maxlen=10_000)
        self._T_S_T = np.asarray(T_S_T, dtype=np.float64)
        self._R_T_S = self._T_S_T[:3, :3].T.copy()
        self._X_T_S = wrench_adjoint(self._T_S_T)
        self._X_S_T = np.linalg.inv(self._X_T_S)
        # One controller per guiding mode's axes (WAIT's and TEACH's, and those the pendant
        # switches to), built when first needed.
        self._controllers: dict[GuidingMode, Controller] = {}
        self.reading_check = ReadingCheck(
            self._X_T_S,
            hold_after_s=config.hold_after_s,
            stale_limit_s=config.stale_limit_s,
            stop=config.compliance.stop,
        )
        self.compensation = None if config.payload is None else GravityCompensation(config.payload)
        self._bias_pending = False
        self.enabling = None if config.enabling is None else EnablingDevice(config.enabling)
        self._enabled = config.enabling is None
        cap = min(config.velocity_mdesc.tvel_si, config.compliance.saturation.tvel_mps)
        cap_cfg = SpeedCapConfig(cap_mps=cap)
        if isinstance(config.compliance, ComplianceConfig):
            # the paper's PI is kept to reproduce the paper bit for bit: its 60-75 Hz chatter
            # reaches 200 mm/s, which the approach shaping would change; it keeps the twist
            # saturation alone (a knee at the cap shapes nothing)
            cap_cfg = SpeedCapConfig(cap_mps=cap, knee=1.0, margin=0.0)
        self.speed_cap = TcpSpeedCap(cap_cfg)
        self._q_min = np.asarray(kinematics.q_min, dtype=np.float64)
        self._q_max = np.asarray(kinematics.q_max, dtype=np.float64)
        self._q_min_f: list[float] = self._q_min.tolist()
        self._q_max_f: list[float] = self._q_max.tolist()
        self._state = arm.read(0.0)
        self.motion = Cs8cMotion(
            kinematics,
            self._state.q_setpoint,
            MotionConfig(movel_step_m=0.005, movel_step_rad=0.02),
        )
        self._command_mode: CommandMode | None = None
        self.actions = ModeActions(
            config,
            sensor=sensor,
            motion=self.motion,
            controller_for=self._controller_for,
            offload=offload,
            event=self._event,
            on_quit=on_quit,
            kinematics=kinematics,
            val3_app=val3_app,
            on_bias=self._on_bias,
        )
        self.trace = TraceLog()
        self.sinks = sinks if sinks is not None else SinkSet()
        self.sinks.add(self.trace)
        self._latency_clock = latency_clock
        self._loop_p99_ms = loop_p99_ms
        # The pendant page is the operator's display, not control: on the wall clock the wiring
        # draws it after the tick (`after_tick`, the sync task's hook), from the same state.
        self.pendant_after_tick = False
        self._pendant_due = False
        self.w_T_last = np.zeros(6)
        self._t0: float | None = None
        self.t = 0.0
        self.ticks = 0
        self.protective_stops = 0
        self.held_ticks = 0
        self.force_to_command_s: collections.deque[float] = collections.deque(maxlen=250_000)
        self._fault_clear_since: float | None = None
        self.stages = StageTimes(STAGES)
        # A recording a crash cut off is kept as it is; say so before anything is recorded.
        self.interrupted = find_interrupted(config.record_dir)
        for found in self.interrupted:
            self._event(0.0, f"found {found.describe()}", level=logging.WARNING)
        if config.library is not None:  # before the first tick: offer to import them
            for line in interrupted_offers(
                config.library.spec, config.record_dir, self.interrupted
            ):
                self._event(0.0, line, level=logging.WARNING)

    def _controller_for(self, guiding: GuidingMode) -> Controller:
        """The controller of one guiding mode (its tool-frame axes), built once."""
        axes = controller_axes(guiding)
        key = GuidingMode.of(axes, GuidingFrame.TOOL)
        ctl = self._controllers.get(key)
        if ctl is None:
            config = self.config
            cfg = with_axes(config.compliance, axes, config.velocity_mdesc)
            ctl = build_controller(
                cfg, T_S_T=self._T_S_T, axes=axes, saturation=cfg.saturation, stop=cfg.stop
            )
            self._controllers[key] = ctl
        return ctl

    def _on_bias(self) -> None:
        self._bias_pending = True  # the compensation takes this tick's measured orientation

    @property
    def on_quit(self) -> Callable[[], None] | None:
        return self.actions.on_quit

    @on_quit.setter
    def on_quit(self, fn: Callable[[], None] | None) -> None:
        self.actions.on_quit = fn

    @property
    def biased(self) -> bool:
        return self.actions.biased

    # -- the 4 ms tick ---------------------------------------------------------------------
    async def tick(self, now: float, period: float) -> None:
        stages = self.stages
        stages.start()
        if self._t0 is None:
            self._t0 = now
        t = self.t = now - self._t0
        self.ticks += 1
        # read: the pendant's keys first (F1 biases before this tick's reading is taken), then
        # the sensor and the arm
        self.pendant.poll(t)
        while (key := self.pendant.get_key()) != -1:
            if self.enabling is not None and key in (KEY_ENABLE, KEY_ENABLE_FULL):
                self._enabling_key(key, t)
                continue
            await self._do(self.modes.on_key(key, t), t, now)
        if self.ticks == 1 and self.actions.val3_app is not None:
            await self._do(self.modes.run_program(self.actions.val3_app.name, t), t, now)
        stages.lap(_KEYS)
        sample = await self._read_sensor(now, t)
        stages.lap(_SENSOR)
        state = self._state = self.arm.read(now)
        # update
        if self.enabling is not None:
            self._update_enabling(t)
        if self.compensation is not None:
            sample = self._compensate(sample, state)
        health = self.sensor.health(now)
        streaming = health.state is SensorState.STREAMING
        reading = self.reading_check.check(sample, now, streaming=streaming)
        if reading.w_T is not None:
            self.w_T_last = reading.w_T
        actions = self.actions
        actions.enter_velocity_mode_when_ready()
        stages.lap(_STATE)
        v_T = await self._update_force_control(reading, sample, now, period, t)
        stages.lap(_CONTROLLER)
        self.motion.observe(now, state.q)
        if self.modes.mode is Mode.REPLAY:
            actions.replay_tick(t, np.array(state.tip_B))
        actions.poll_library(t)
        q_ref, qd_ref = self.motion.tick(now, period)
        stages.lap(_MOTION)
        actions.record(t, self.w_T_last)
        self._telemetry(t, sample, reading, v_T, state, health=health)
        if self.ticks % PENDANT_EVERY == 0:
            if self.pendant_after_tick:
                self._pendant_due = True  # drawn by after_tick, in the slack
            else:
                self._refresh_pendant(t)
        stages.lap(_TELEMETRY)
        # write
        mode = CommandMode.VELOCITY
        if self.motion.mode is MotionMode.POSITION:
            mode = CommandMode.POSITION
        if mode is not self._command_mode:
            self.arm.set_command_mode(mode)
            self._command_mode = mode
        await self.arm.write(now, q_ref, qd_ref)
        stages.lap(_ARM_WRITE)
        stages.end()

    async def _update_force_control(
        self, reading: Reading, sample: FtSample | None, now: float, period: float, t: float
    ) -> tuple[float, ...]:
        """WAIT/TEACH: the compliance controller's twist to `$setVelCmd`; FAULT: watch the cause.
        Returns the twist commanded this tick (zeros when none)."""
        mode = self.modes.mode
        if mode is Mode.FAULT:
            await self._watch_fault(reading, t, now)
            return _ZERO6
        if mode not in (Mode.WAIT, Mode.TEACH):
            return _ZERO6
        if reading.hold:
            self.held_ticks += 1  # no fresh reading this tick: command nothing (zero velocity)
            return _ZERO6
        if reading.stop is not None:
            await self._fault(reading.stop, t, now)
            return _ZERO6
        if not self._enabled:  # the enabling switch is not held: no motion (the motion layer
            return _ZERO6  # decelerates to rest within its limit)
        guiding = self.actions.active_guiding
        T_B_T: FloatArray | None = None
        P: FloatArray | None = None
        wrench = reading.wrench
        if guiding.frame is GuidingFrame.BASE:
            T_B_T = self.motion.here()
            P = projection_T(guiding, T_B_T[:3, :3])
        w_rep = self._repulsion(T_B_T)
        if wrench is not None and (P is not None or w_rep is not None):
            wrench = self._controller_wrench(wrench, P, w_rep)
        cmd = self.actions.controller.update(now, period, wrench)
        if cmd.stopped:  # the controller's own check agrees with ReadingCheck; kept as a net
            await self._fault(cmd.stop_reason or "protective stop", t, now)
            return _ZERO6
        if not (self.actions.biased and self.motion.mode is MotionMode.VELOCITY):
            return _ZERO6
        v_cmd = cmd.v_T if P is None else P @ cmd.v_T
        v_cmd = self.speed_cap.limit(v_cmd, period)
        self.motion.set_vel_cmd_si(v_cmd)
        if sample is not None and self._latency_clock is not None:
            # Force-to-command latency: the reading's arrival to the command that used it.
            self.force_to_command_s.append(self._latency_clock() - sample.received_at)
        v: tuple[float, ...] = tuple(v_cmd.tolist())
        return v

    # -- what comes before the controller ---------------------------------------------------
    def _compensate(self, sample: FtSample | None, state: ArmState) -> FtSample | None:
        """The reading with the payload's weight at the measured orientation removed."""
        comp = self.compensation
        assert comp is not None
        T_B_T = self.kin.fk(state.q, self.motion.cfg.frame)
        R_B_S = T_B_T[:3, :3] @ self._R_T_S
        if self._bias_pending:
            comp.at_bias(R_B_S)
            self._bias_pending = False
        if sample is None:
            return None
        return dataclasses.replace(sample, w_S=comp.compensate(sample.w_S, R_B_S))

    def _repulsion(self, T_B_T: FloatArray | None) -> FloatArray | None:
        """The limits' repulsion at the commanded pose (tool frame), None when far from all."""
        limits = self.config.limits
        q = self.motion.herej()
        margin = limits.joint_margin_rad
        near = margin > 0.0 and any(
            v - lo < margin or hi - v < margin
            for v, lo, hi in zip(q.tolist(), self._q_min_f, self._q_max_f, strict=True)
        )
        if not near and limits.workspace is None:
            return None  # the common case: nothing to compute
        if T_B_T is None:
            T_B_T = self.motion.here()
        J = self.kin.jacobian(q, self.motion.cfg.frame, "local") if near else None
        return repulsion_T(q, T_B_T, J, q_min=self._q_min, q_max=self._q_max, cfg=limits)

    def _controller_wrench(
        self, wrench: WrenchSample, P: FloatArray | None, w_rep_T: FloatArray | None
    ) -> WrenchSample:
        """What the controller gets: the guiding mode's free axes of the reading, plus the
        repulsion, both as a sensor-frame wrench (the controller maps it to the tool frame)."""
        w_T = self._X_T_S @ np.asarray(wrench.w_S, dtype=np.float64)
        if P is not None:
            w_T = P @ w_T
        if w_rep_T is not None:
            w_T = w_T + w_rep_T
        return dataclasses.replace(wrench, w_S=self._X_S_T @ w_T)

    # -- the enabling switch ----------------------------------------------------------------
    def _enabling_key(self, key: int, t: float) -> None:
        assert self.enabling is not None
        if key == KEY_ENABLE_FULL:
            self.enabling.full_press(t)
        else:
            self.enabling.press(t)

    def _update_enabling(self, t: float) -> None:
        """Follow the switch; on release the controller restarts from rest."""
        dev = self.enabling
        assert dev is not None
        dev.hold(t, self.pendant.is_held(KEY_ENABLE))
        enabled = dev.enabled(t)
        if enabled != self._enabled:
            self._enabled = enabled
            self.actions.controller.reset()
            self._event(t, "enabling switch: " + ("enabled" if enabled else "released: stop"))

    async def _fault(self, reason: str, t: float, now: float) -> None:
        self.protective_stops += 1
        await self._do(self.modes.on_fault(reason, t), t, now)

    async def _read_sensor(self, now: float, t: float) -> FtSample | None:
        try:
            return await self.sensor.read(now)
        except SensorError as exc:
            self._event(t, f"sensor read failed: {exc}")
            return None

    async def _watch_fault(self, reading: Reading, t: float, now: float) -> None:
        """Back to WAIT once the reading has been usable for `fault_clear_s`."""
        if not reading.usable:
            self._fault_clear_since = None
            return
        since = self._fault_clear_since
        if since is None:
            self._fault_clear_since = since = t
        if t - since >= self.config.fault_clear_s:
            self._fault_clear_since = None
            await self._do(self.modes.on_fault_cleared(t), t, now)

    async def _do(self, actions: tuple[Action, ...], t: float, now: float) -> None:
        if actions and self.modes.log:
            tr = self.modes.log[-1]
            self._event(t, f"{tr.before.value} -> {tr.after.value}: {tr.cause}")
        for action in actions:
            await self.actions.run(action, t, now)

    # -- telemetry -------------------------------------------------------------------------
    def _event(self, t: float, text: str, level: int = logging.INFO) -> None:
        line = f"[{t:8.3f} s] {text}"
        self.events.append(line)
        _log.log(level, line)
        self.sinks.event(t, text, level)

    def _telemetry(
        self,
        t: float,
        sample: FtSample | None,
        reading: Reading,
        v_T: tuple[float, ...],
        state: ArmState,
        *,
        health: SensorHealth,
    ) -> None:
        op = state.operator
        if op is not None:
            hand, intended = op.hand_force_B, op.intended_tip_B
            gripping = 1.0 if op.gripping else 0.0
        else:
            hand, gripping, intended = _NAN3, 0.0, _NAN3
        w_S = _NAN6 if sample is None else tuple(sample.w_S.tolist())
        w_T = _NAN6 if reading.w_T is None else tuple(reading.w_T.tolist())
        x_cmd, y_cmd, z_cmd = self.motion.here_position()
        self.sinks.offer(
            (
                t,
                float(MODE_CODES[self.modes.mode]),
                1.0 if reading.hold else 0.0,
                *w_S,
                *w_T,
                *v_T,
                *state.tip_B,
                x_cmd,
                y_cmd,
                z_cmd,
                *state.q.tolist(),
                *state.qd.tolist(),
                *self.motion.herej().tolist(),
                *hand,
                gripping,
                *intended,
                1.0 if self.actions.biased else 0.0,
                *(_ZERO6 if self.compensation is None else self.compensation.removed_S.tolist()),
                float(self.actions.active_guiding.code),
                0.0 if self.actions.active_guiding.frame is GuidingFrame.TOOL else 1.0,
                1.0 if self._enabled else 0.0,
            )
        )
        if self.ticks % HEALTH_EVERY == 0:
            self.sinks.health(t, health)

    def after_tick(self) -> None:
        """After the tick, outside its compute: the pendant page when one is due."""
        if self._pendant_due:
            self._pendant_due = False
            self._refresh_pendant(self.t)

    def _refresh_pendant(self, t: float) -> None:
        rec = self.actions.recorder
        mode = self.modes.mode
        hint = pendant_hint(mode)
        guiding = None
        if mode in (Mode.WAIT, Mode.TEACH):
            enable = "" if self.enabling is None else ("  enabled" if self._enabled else "  ENABLE")
            guiding = f"guide {self.actions.active_guiding.label()}{enable}"
            hint = f"{hint}\n{guiding_hint(mode)}"
        self.pendant.show(
            render_user_page(
                mode=self.modes.mode.value,
                elapsed_s=t,
                wrench_T=self.w_T_last.tolist(),
                samples=0 if rec is None else rec.rows,
                fault=self.modes.fault_reason,
                loop_p99_ms=None if self._loop_p99_ms is None else self._loop_p99_ms(),
                hint=hint if self.actions.biased else "F1: zero the sensor first",
                guiding=guiding,
            )
        )

    async def close(self) -> None:
        """Close the recorder, wait for a compression still running, close the sinks."""
        await self.actions.close(self.t)
        self.sinks.close()
