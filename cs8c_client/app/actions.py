"""What the mode machine's actions do: bias, record, compress, replay, switch motion modes.

The cell's tick hands every `Action` of a transition to `ModeActions.run`, in order. Recording
samples `here()` every `record_period_s` of the cell's clock; compression (Douglas-Peucker and
the VAL3 export) runs off the tick through the sync task's `offload`, and so does storing the
teach in the trajectory library (one transaction; a failure is an event and the CSV journal
stays) and storing each replay of it; the replay program (the in-memory one, or a VAL3
application's start() with `--val3-app`) queues one move per tick.

Safety choice the paper leaves open, made here: the arm does not follow force until the sensor
has been zeroed (F1) since the controller started or since the sensor came back after a fault,
because an unbiased reading contains the tool's weight and would drive the arm down.
"""

from __future__ import annotations

import asyncio
import functools
import logging
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from cs8c_client.app.config import CellConfig
from cs8c_client.control import AdmittanceController, Controller
from cs8c_client.control.guiding import (
    GuidingFrame,
    GuidingMode,
    next_axis,
    next_mode,
    with_frame,
)
from cs8c_client.hardware import ForceTorqueSensor, SensorError, SensorState
from cs8c_client.library.cell_jobs import StoredTeach, store_replay, store_teach
from cs8c_client.library.locate import describe_spec
from cs8c_client.motion import Cs8cMotion, MotionMode
from cs8c_client.motion.arm_model import KinematicModel
from cs8c_client.teach.douglas_peucker import simplify
from cs8c_client.teach.modes import Action, Mode
from cs8c_client.teach.recording import Recorder, load_recording
from cs8c_client.teach.recording_dir import open_next_recording
from cs8c_client.teach.replay import PathProgram, ReplayProgram
from cs8c_client.teach.val3_export import matrix_from_quat, write_val3_csv
from cs8c_client.val3 import Val3Application, Val3Replay

FloatArray = NDArray[np.float64]
T = TypeVar("T")
Offload = Callable[..., Awaitable[Any]]
"""offload(fn, *args): run fn off the tick, the result as an awaitable future (SyncTask.offload)."""
EventLog = Callable[..., None]
"""event(t, text[, level]): log one event of the cell."""

__all__ = ["ControllerFor", "ModeActions", "TeachResult", "compress_recording"]

_GUIDING_STEPS = (
    Action.NEXT_GUIDING_MODE,
    Action.TOGGLE_GUIDING_FRAME,
    Action.NEXT_GUIDING_AXIS,
)


@dataclass
class TeachResult:
    """What one TEACH produced: the recording and its compression (indices into its rows)."""

    csv_path: Path
    rows: int
    kept: NDArray[np.intp] | None = None
    poses_B: list[FloatArray] = field(default_factory=list)


@dataclass
class _EndedReplay:
    """A replay that ended (done, failed, interrupted), waiting to be stored with its entry:
    source is the journal of the teach it replayed (None: a --val3-app run), compressed_B the
    path it followed (None: the library entry's own compression)."""

    replay: PathProgram
    state: str
    source: Path | None = None
    compressed_B: FloatArray | None = None


ControllerFor = Callable[[GuidingMode], Controller]
"""controller_for(guiding mode): the controller of that mode's axes (the cell caches them)."""


class ModeActions:
    """The cell's mode-dependent work; the tick calls `run`, `replay_tick` and `record`."""

    def __init__(
        self,
        config: CellConfig,
        *,
        sensor: ForceTorqueSensor,
        motion: Cs8cMotion,
        controller_for: ControllerFor,
        offload: Offload,
        event: EventLog,
        on_quit: Callable[[], None] | None = None,
        kinematics: KinematicModel | None = None,
        val3_app: Val3Application | None = None,
        on_bias: Callable[[], None] | None = None,
    ) -> None:
        if val3_app is not None and kinematics is None:
            raise ValueError("val3_app: needs the kinematics to place its points")
        self.config = config
        self.sensor = sensor
        self.motion = motion
        self._controller_for = controller_for
        # each velocity-mode application mode keeps its own guiding mode (F3/F4/F5 change it)
        self.guiding: dict[Mode, GuidingMode] = {
            Mode.WAIT: config.wait_guiding,
            Mode.TEACH: config.teach_guiding,
        }
        self._guided = Mode.WAIT  # whose guiding mode velocity control uses now
        self.controller = controller_for(self.guiding[Mode.WAIT])
        self._offload = offload
        self._event = event
        self.on_quit = on_quit
        self._on_bias = on_bias
        self._pending_guiding: GuidingMode | None = self.guiding[Mode.WAIT]
        self.biased = False
        self.recorder: Recorder | None = None
        self.teach: TeachResult | None = None
        self.teach_count = 0
        self.last_recording: Path | None = None  # the newest recording this run started
        self._stopped: Path | None = None  # the recording just stopped, not compressed yet
        self._compression: asyncio.Future[TeachResult] | None = None
        self.replay: PathProgram | None = None
        self.replays: list[PathProgram] = []
        self._replay_requested = False
        self.kinematics = kinematics
        self.val3_app = val3_app
        # The library: the store of the teach just stopped, the entries this run stored, the
        # replays waiting for their entry's ID, and the jobs still running.
        self._store: tuple[Path, asyncio.Future[StoredTeach]] | None = None
        self.library_entries: dict[Path, str] = {}
        self._replays_to_store: list[_EndedReplay] = []
        self._library_jobs: set[asyncio.Future[Any]] = set()
        self._last_t = 0.0

    # -- the actions of a transition -------------------------------------------------------
    async def run(self, action: Action, t: float, now: float) -> None:
        """Carry out one action; `t` is the cell's elapsed time (s), `now` the tick's time."""
        if action is Action.BIAS_SENSOR:
            try:
                await self.sensor.bias()
            except SensorError as exc:
                self._event(t, f"bias failed: {exc}")
                return
            self.biased = True
            self.controller.reset()  # the filter still holds the unbiased (tool weight) value
            if self._on_bias is not None:
                self._on_bias()
        elif action is Action.START_RECORDING:
            self._start_recording(t)
            self._switch_guiding(Mode.TEACH)
        elif action is Action.STOP_RECORDING:
            self._stop_recording(t)
        elif action is Action.COMPRESS:
            self._compress_stopped()
        elif action is Action.DISCARD_RECORDING:
            self._discard_recording(t)
            self._switch_guiding(Mode.WAIT)
        elif action is Action.ENTER_POSITION_MODE:
            self._pending_guiding = None
            self.motion.reset_motion()
            self.controller.reset()
        elif action is Action.START_REPLAY:
            self._replay_requested = True
        elif action is Action.ENTER_VELOCITY_MODE:
            if self.replay is not None and self.replay.running:
                self._event(t, "replay interrupted")
                self._replay_ended(t, self.replay, state="interrupted")
            self.replay = None
            self._replay_requested = False
            self._switch_guiding(Mode.WAIT)
        elif action is Action.HOLD_STILL:
            self._pending_guiding = None
            self._replay_requested = False
            self.motion.reset_motion()
            self.biased = self.biased and self.sensor.health(now).state is SensorState.STREAMING
        elif action is Action.QUIT and self.on_quit is not None:
            self.on_quit()
        elif action in _GUIDING_STEPS:
            self._change_guiding(action, t)

    @property
    def active_guiding(self) -> GuidingMode:
        """The guiding mode velocity control follows (or will, once the arm is at rest)."""
        return self.guiding[self._guided]

    def _change_guiding(self, action: Action, t: float) -> None:
        """F3/F4/F5 in WAIT or TEACH: the next mode, the other frame, the next axis."""
        mode = self._guided
        current = self.guiding[mode]
        if action is Action.NEXT_GUIDING_MODE:
            new = next_mode(current)
        elif action is Action.NEXT_GUIDING_AXIS:
            new = next_axis(current)
        else:
            other = GuidingFrame.BASE if current.frame is GuidingFrame.TOOL else GuidingFrame.TOOL
            new = with_frame(current, other)
        self.guiding[mode] = new
        self._event(t, f"guiding: {new.label()}")
        if self._pending_guiding is not None or self.motion.mode is not MotionMode.POSITION:
            self._switch_guiding(mode)

    def _switch_guiding(self, mode: Mode) -> None:
        """`resetMotion()` then `$velTool` with the locked axes of `mode`'s guiding mode once the
        arm is at rest."""
        if self.motion.mode is not MotionMode.POSITION:
            self.motion.reset_motion()
        self._guided = mode
        self._pending_guiding = self.guiding[mode]
        previous = self.controller
        self.controller = self._controller_for(self.guiding[mode])
        if isinstance(self.controller, AdmittanceController):
            # each mode has its own controller (its axes); the person's grip is the same: a
            # stiff grip that needed the monitor's damping in WAIT needs it in TEACH at once
            self.controller.adopt_adaptation(previous)
        self.controller.reset()

    def enter_velocity_mode_when_ready(self) -> None:
        guiding = self._pending_guiding
        if guiding is None or self.motion.mode is not MotionMode.POSITION:
            return
        if not self.motion.end_of_moves():
            return
        self.motion.vel_tool(
            self.config.velocity_mdesc, locked=guiding.locked(), lock_frame=guiding.frame.value
        )
        self._pending_guiding = None

    # -- recording and compression ---------------------------------------------------------
    def record(self, t: float, w_T: FloatArray) -> None:
        """TEACH: offer `here()` to the recorder (it keeps one row per record period)."""
        self._last_t = t
        rec = self.recorder
        if rec is not None and rec.due(t):  # one row per record period: the pose only then
            rec.offer(t, self.motion.here(), self.motion.herej(), w_T)

    def _start_recording(self, t: float) -> None:
        try:
            self.recorder = open_next_recording(self.config.record_dir, self.config.record_period_s)
        except OSError as exc:
            self._event(t, f"recording could not start: {exc}")
            return
        self.teach_count += 1
        self.last_recording = self.recorder.path
        self.teach = None
        self._event(t, f"recording to {self.recorder.path}")

    def _stop_recording(self, t: float) -> None:
        rec = self.recorder
        if rec is None:
            return
        rec.close()
        self.recorder = None
        self._stopped = rec.path
        self._event(t, f"recording stopped: {rec.rows} samples in {rec.path}")

    def _compress_stopped(self) -> None:
        """Compress the recording just stopped, off the 4 ms task (never inside a tick)."""
        path, self._stopped = self._stopped, None
        if path is None:
            return
        self._compression = asyncio.ensure_future(
            self._offload(
                compress_recording,
                path,
                self.config.dp_tolerance_m,
                self.config.dp_angle_tolerance_rad,
            )
        )
        lib = self.config.library
        if lib is not None:  # a job of its own: a library failure does not touch the replay
            self._store = (
                path,
                asyncio.ensure_future(
                    self._offload(
                        store_teach, lib.spec, path, lib.tolerances_m, lib.metadata, lib.timeout_s
                    )
                ),
            )

    def _discard_recording(self, t: float) -> None:
        rec = self.recorder
        if rec is None:
            return
        rec.discard()
        self.recorder = None
        self._event(t, "recording discarded")

    # -- replay ----------------------------------------------------------------------------
    def replay_tick(self, t: float, tip_B: FloatArray) -> None:
        """REPLAY: collect the compression, start the program when asked, step it."""
        if self._compression is not None and self._compression.done():
            try:
                self.teach = self._compression.result()
            except Exception as exc:  # a bad recording must not kill the control task
                self._event(t, f"compression failed: {exc}")
            else:
                kept = 0 if self.teach.kept is None else len(self.teach.kept)
                self._event(
                    t,
                    f"compressed {self.teach.rows} samples to {kept} points at "
                    f"{self.config.dp_tolerance_m * 1e3:g} mm",
                )
            self._compression = None
        if self._replay_requested and self.motion.mode is MotionMode.POSITION and self.val3_app:
            self._replay_requested = False
            assert self.kinematics is not None
            self.replay = Val3Replay(self.val3_app, self.motion, self.kinematics)
            self.replays.append(self.replay)
            self.replay.start(t)
            self._event(t, f"VAL3 application {self.val3_app.name}: start() running")
        if self._replay_requested and self.motion.mode is MotionMode.POSITION:
            if self.teach is None or not self.teach.poses_B:
                if self._compression is None:
                    self._event(t, "replay: nothing recorded")
                    self._replay_requested = False
                return
            self._replay_requested = False
            self.replay = ReplayProgram(
                self.motion,
                self.teach.poses_B,
                self.config.replay_mdesc,
                self.config.connect_mdesc,
            )
            self.replays.append(self.replay)
            self.replay.start(t)
            self._event(t, f"replay of {len(self.teach.poses_B)} points started")
        if self.replay is not None:
            before = self.replay.state
            self.replay.step(t, tip_B)
            if self.replay.state is not before:
                self._event(
                    t,
                    f"replay {self.replay.state.value}"
                    + (f": {self.replay.error}" if self.replay.error else ""),
                )
                if not self.replay.running:
                    self._replay_ended(t, self.replay)

    def _replay_ended(self, t: float, replay: PathProgram, state: str | None = None) -> None:
        if self.config.library is not None:
            ended = _EndedReplay(replay, state or replay.state.value)
            if self.teach is not None and self.val3_app is None:  # the in-memory replay
                ended.source = self.teach.csv_path
                ended.compressed_B = np.array([T[:3, 3] for T in self.teach.poses_B])
            self._replays_to_store.append(ended)
        if self.val3_app is not None and self.config.quit_after_program and self.on_quit:
            self._event(t, f"VAL3 application {self.val3_app.name} ended: quit")
            self.on_quit()

    # -- the library -------------------------------------------------------------------------
    def poll_library(self, t: float) -> None:
        """Every tick: report a finished store, and store the replays whose entry is known."""
        lib = self.config.library
        if lib is None:
            return
        if self._store is not None and self._store[1].done():
            path, job = self._store
            self._store = None
            self._report_store(t, path, job)
        waiting: list[_EndedReplay] = []
        for ended in self._replays_to_store:
            if ended.source is None:  # a --val3-app run: the entry it replays, if any
                entry = lib.replay_of
            else:
                entry = self.library_entries.get(ended.source)
                if entry is None and self._store is not None and self._store[0] == ended.source:
                    waiting.append(ended)  # its teach is still being stored
                    continue
            if entry is not None:  # else its teach was not stored: nothing to attach it to
                self._store_replay(entry, ended)
        self._replays_to_store = waiting

    def _report_store(self, t: float, path: Path, job: asyncio.Future[StoredTeach]) -> None:
        lib = self.config.library
        assert lib is not None
        try:
            stored = job.result()
        except Exception as exc:  # a full disk, a locked database: say so, lose nothing
            self._event(
                t,
                f"library: {path.name} NOT stored in {describe_spec(lib.spec)} ({exc}); the "
                f"journal {path} is kept: cs8c-client library import {path} --library "
                f"{describe_spec(lib.spec)}",
                logging.WARNING,
            )
            return
        self.library_entries[path] = stored.entry_id
        what = (
            f"stored as {stored.entry_id} ({stored.name})"
            if stored.created
            else (f"already stored as {stored.entry_id}")
        )
        self._event(t, f"library: {path.name} {what} in {describe_spec(lib.spec)}")

    def _store_replay(self, entry: str, ended: _EndedReplay) -> None:
        lib = self.config.library
        assert lib is not None
        replay = ended.replay
        tolerance = lib.replay_tolerance_m if ended.source is None else self.config.dp_tolerance_m
        job = asyncio.ensure_future(
            self._offload(
                functools.partial(
                    store_replay,
                    lib.spec,
                    entry,
                    replay.executed_path_B(),
                    ended.compressed_B,
                    via="val3" if isinstance(replay, Val3Replay) else "cell",
                    state=ended.state,
                    error=replay.error,
                    tolerance_m=tolerance,
                    timeout_s=lib.timeout_s,
                )
            )
        )
        self._library_jobs.add(job)

        def done(fut: asyncio.Future[Any]) -> None:
            self._library_jobs.discard(fut)
            if fut.cancelled():
                return
            exc = fut.exception()
            if exc is not None:
                self._event(
                    self._last_t, f"library: replay of {entry} NOT stored ({exc})", logging.WARNING
                )
            else:
                self._event(self._last_t, f"library: replay {fut.result()} of {entry} stored")

        job.add_done_callback(done)

    async def close(self, t: float) -> None:
        """Close the recorder and wait for a compression and library jobs still running."""
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None
        if self._compression is not None:
            try:
                self.teach = await self._compression
            except Exception as exc:
                self._event(t, f"compression failed: {exc}")
            self._compression = None
        if self._store is not None:
            await asyncio.wait([self._store[1]])
        self.poll_library(t)
        if self._library_jobs:
            await asyncio.wait(list(self._library_jobs))


def compress_recording(
    csv_path: Path, tolerance_m: float, angle_tolerance_rad: float | None = None
) -> TeachResult:
    """Load a recording, compress its tool path (and its orientation, with an angle tolerance),
    write the kept points in VAL3 units."""
    rec = load_recording(csv_path)
    if angle_tolerance_rad is None:
        kept = simplify(rec.p_B, tolerance_m)
    else:
        kept = simplify(
            rec.p_B, tolerance_m, orientations=rec.quat_B, angle_tolerance=angle_tolerance_rad
        )
    poses: list[FloatArray] = []
    for i in kept:
        T = np.eye(4)
        T[:3, :3] = matrix_from_quat(rec.quat_B[i])
        T[:3, 3] = rec.p_B[i]
        poses.append(T)
    write_val3_csv(csv_path.with_name(csv_path.stem + "_compressed_val3.csv"), rec, kept)
    return TeachResult(csv_path=csv_path, rows=len(rec), kept=kept, poses_B=poses)
