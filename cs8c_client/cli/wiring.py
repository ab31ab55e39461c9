"""The one place a cell is assembled: settings → kinematics, scenario, arm, sensor, pendant,
sync task, cell. `cs8c-client run` and the tests both call `build_cell`, so what is tested is
what runs.

After the run, `CellRuntime.finish` writes the run folder's files and the run report
(`run.json`), which is computed from those files alone.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import gc
import json
import logging
import math
import os
import time
from collections.abc import Awaitable, Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from common.realtime import DEFAULT_PRIORITY, RealtimeRequest, RealtimeScope, release_thread
from cs8c_client.app.cell import Cell
from cs8c_client.app.config import CellConfig, LibrarySettings
from cs8c_client.app.enabling import EnablingConfig
from cs8c_client.app.run_files import write_run_files
from cs8c_client.app.tool_library import load_tool
from cs8c_client.cli.teach_metadata import teach_metadata
from cs8c_client.control import controller_config, with_gains
from cs8c_client.control.guiding import AXIS_NAMES, GuidingMode
from cs8c_client.control.guiding_limits import LimitsConfig, WorkspaceBox
from cs8c_client.control.payload import PayloadModel
from cs8c_client.hardware import ForceTorqueSensor, sensor_identity
from cs8c_client.hardware.arm import Arm
from cs8c_client.hardware.netbox.config import NetBoxAddress
from cs8c_client.hardware.plant_sensor import delay_ticks_from_ms
from cs8c_client.hardware.registry import HardwareSpec, open_arm, open_sensor
from cs8c_client.library import LibraryError, open_library
from cs8c_client.pendant.keys import parse_key_script
from cs8c_client.pendant.pendant import Pendant
from cs8c_client.report.run_folder import LOOP_TIMING_CSV, RUN_JSON, RUN_MCAP, write_loop_timing
from cs8c_client.report.run_report import build_report
from cs8c_client.scenarios import Scenario, get_scenario
from cs8c_client.sched import (
    SchedSnapshot,
    SimulatedSyncTask,
    SyncTask,
    TimerfdClock,
    timerfd_available,
)
from cs8c_client.teach.douglas_peucker import warm_up
from cs8c_client.telemetry.foxglove_sink import FoxgloveSink, LiveAddress
from cs8c_client.telemetry.sinks import SinkSet
from cs8c_client.val3 import load_application
from sim.hand import HandImpedance
from sim.kinematics import Tx90Kinematics
from sim.scene_geometry import CellGeometry, load_cell_geometry

__all__ = ["CellRuntime", "RunSettings", "build_cell", "kinematics"]

_log = logging.getLogger("cs8c_client.cli.wiring")


@functools.cache
def kinematics() -> Tx90Kinematics:
    """The TX90's kinematics (Pinocchio on the cell's MJCF), loaded once per process."""
    return Tx90Kinematics.from_model_file()


OPERATORS = ("paper", "paper-original", "none")


@functools.cache
def cell_geometry() -> CellGeometry:
    """The cell's frames and geoms from the MJCF (for Foxglove's 3-D panel), loaded once."""
    return load_cell_geometry()


@dataclass(frozen=True)
class RunSettings:
    """Everything a run is made of (SI; the flags of `cs8c-client run` map onto these).

    sensor / arm: backend names (cs8c_client/hardware/registry.py). operator: "paper" (the
    scenario's virtual operator), "paper-original" (this project's original operator: a
    massless spring-damper hand held over each period) or "none" (a person holds the sensor).
    controller: a registry name (cs8c_client/control/registry.py; None: the scenario's);
    gains: flat gain overrides, (name, value) pairs (registry.with_gains). hand_*: the virtual
    hand's stiffness (N/m), damping (N·s/m) and mass (kg) (None: the scenario's nominal hand).
    sensor_delay_ms: an extra sensor delay, whole ticks of the period (the plant sensor only).
    keys: the pendant key script, None for the scenario's (with the virtual operator) or none.
    simulated_time: tick as fast as the machine allows (`--fast`). stats_window: ticks behind
    the loop statistics.
    freeze_gc: after assembly, `gc.freeze()` everything allocated so far (the CLI does; a test
    process that builds many cells must not). mcap: write `record_dir/run.mcap`; foxglove: serve
    the same channels live on this address (both through one `FoxgloveSink` worker process).
    Guiding (cli/guiding_flags.py): tool / tool_library: gravity compensation with that
    identified payload, or payload given directly (None and no tool: no compensation);
    enabling: "auto" (on with operator "none"), "on", "off"; enable_timeout_s: how long one
    press enables; wait_guiding / teach_guiding: guiding modes (None: the scenario's);
    workspace_mm: the TCP's box "xmin,xmax,ymin,ymax,zmin,zmax" (mm); sensor_noise_S: the
    simulated sensor's noise (N ×3, N·m ×3).
    realtime: while the sync task runs on the wall clock, its thread gets SCHED_FIFO at
    rt_priority, memory is locked, the thread runs on the CPUs `cpus` (None: any) and the
    garbage collector runs only between ticks (common/realtime.py); what the OS refuses is said
    in one line and the run goes on without it. Not on simulated time.
    """

    record_dir: Path
    sensor: str = "tcp"
    arm: str = "mujoco"
    scenario: str = "paper"
    netbox: NetBoxAddress | None = None
    gauge_port: int = 0
    rdt_rate_hz: int | None = None
    timeout_s: float = 2.0
    period_s: float = 0.004
    fine_period: bool = False
    simulated_time: bool = False
    seed: int = 0
    operator: str = "paper"
    controller: str | None = None
    gains: tuple[tuple[str, float | bool], ...] = ()
    hand_stiffness_npm: float | None = None
    hand_damping_nspm: float | None = None
    hand_mass_kg: float | None = None
    sensor_delay_ms: float = 0.0
    trace_s: float | None = None
    keys: str | None = None
    dp_tolerance_mm: float = 0.5
    replay_tvel_mm_s: float = 100.0
    spin_us: float = 0.0
    max_seconds: float = 600.0
    stats_window: int | None = None
    freeze_gc: bool = False  # a process that runs one cell: keep the collector out of the loop
    transport: str = field(default="")  # a label for the report; the sensor name if empty
    mcap: bool = False
    foxglove: LiveAddress | None = None
    # The trajectory library each teach is stored in (a path or a postgresql:// URL; None:
    # none, only the CSV journal), and the entry a VAL3 replay belongs to (`library replay`).
    library: str | None = None
    library_timeout_s: float = 5.0  # how long a store waits for another writer
    library_replay_of: str | None = None
    library_replay_tolerance_mm: float | None = None
    # A VAL3 application folder whose start() the cell runs in REPLAY (`--val3-app`); the
    # cell quits when it has ended unless quit_after_program is False.
    val3_app: Path | None = None
    quit_after_program: bool = True
    tool: str | None = None
    tool_library: Path = Path("tools.toml")
    payload: PayloadModel | None = None
    enabling: str = "auto"
    enable_timeout_s: float = 0.7
    wait_guiding: str | None = None
    teach_guiding: str | None = None
    workspace_mm: str | None = None
    sensor_noise_S: tuple[float, ...] = (0.0,) * 6
    realtime: bool = False
    rt_priority: int = DEFAULT_PRIORITY
    cpus: frozenset[int] | None = None

    def __post_init__(self) -> None:
        if self.operator not in OPERATORS:
            raise ValueError(f"operator={self.operator!r}: allowed {', '.join(OPERATORS)}")
        if self.enabling not in ("auto", "on", "off"):
            raise ValueError(f"enabling={self.enabling!r}: allowed auto, on, off")
        if self.realtime:
            RealtimeRequest(self.rt_priority, self.cpus)  # names the bad field


def _hand(settings: RunSettings) -> Any:
    """The virtual hand the settings ask for (a sim.hand.HandImpedance), None for the nominal."""
    values = {
        "stiffness": settings.hand_stiffness_npm,
        "damping": settings.hand_damping_nspm,
        "mass": settings.hand_mass_kg,
    }
    if all(v is None for v in values.values()):
        return None
    return HandImpedance(**{k: v for k, v in values.items() if v is not None})


@dataclass
class CellRuntime:
    """An assembled cell and what it runs on."""

    settings: RunSettings
    scenario: Scenario
    cell: Cell
    task: SyncTask
    sensor: ForceTorqueSensor
    arm: Arm
    pendant: Pendant
    operator: Any
    foxglove: FoxgloveSink | None = None
    wall_s: float = 0.0
    cpu_s: float = 0.0
    realtime: dict[str, Any] | None = None  # what --realtime got from the OS (run facts)

    async def run(self, seconds: float | None = None) -> SchedSnapshot:
        """Run until the keys quit, `seconds` of the cell's clock, or `max_seconds`; with
        `realtime` on the wall clock, in a `RealtimeScope` (restored afterwards)."""
        limit = self.settings.max_seconds if seconds is None else seconds
        wall0, cpu0 = time.monotonic(), time.process_time()
        try:
            with self._realtime_scope():
                return await self.task.run(max_ticks=round(limit / self.task.period))
        finally:
            self.wall_s += time.monotonic() - wall0
            self.cpu_s += time.process_time() - cpu0

    @contextlib.contextmanager
    def _realtime_scope(self) -> Iterator[None]:
        s = self.settings
        if not s.realtime:
            yield
            return
        if s.simulated_time:
            line = "realtime: not used on simulated time (--fast ticks as fast as it can)"
            self.realtime = {"realtime": False, "refused": [line]}
            _log.info("%s", line)
            yield
            return
        cpus_before = (
            tuple(sorted(os.sched_getaffinity(0))) if hasattr(os, "sched_getaffinity") else None
        )
        scope = RealtimeScope(RealtimeRequest(s.rt_priority, s.cpus))
        with scope as outcome:
            self.realtime = outcome.as_dict()
            _log.log(logging.INFO if outcome.realtime else logging.WARNING, "%s", outcome.line())
            collect_before = self.task.collect_between_ticks
            self.task.collect_between_ticks = True
            self.task.worker_setup = functools.partial(release_thread, cpus_before)
            try:
                yield
            finally:
                self.task.worker_setup = None
                self.task.collect_between_ticks = collect_before

    def run_facts(self) -> dict[str, Any]:
        """What the wiring knows about the run, for cell.json."""
        s = self.settings
        timeline = getattr(self.operator, "timeline", None)
        return {
            "scenario": self.scenario.name,
            "transport": s.transport or s.sensor,
            "sensor_backend": s.sensor,
            "arm_backend": s.arm,
            "fast": s.simulated_time,
            "seed": s.seed,
            "operator": s.operator,
            "controller": type(self.cell.config.compliance).__name__,
            "controller_name": s.controller or "(scenario default)",
            "gains": dict(s.gains),
            "hand": None
            if self.operator is None
            else {
                "stiffness_npm": self.operator.impedance.stiffness,
                "damping_nspm": self.operator.impedance.damping,
                "mass_kg": self.operator.impedance.mass,
            },
            "sensor_delay_ms": s.sensor_delay_ms,
            "tool": s.tool,
            "payload": None
            if self.cell.config.payload is None
            else {
                "mass_kg": self.cell.config.payload.mass_kg,
                "com_S_m": list(self.cell.config.payload.com_S_m),
            },
            "enabling": self.cell.config.enabling is not None,
            "wait_guiding": self.cell.config.wait_guiding.label(),
            "teach_guiding": self.cell.config.teach_guiding.label(),
            "teach_locked": [
                a
                for a, locked in zip(
                    AXIS_NAMES, self.cell.config.teach_guiding.locked(), strict=True
                )
                if locked
            ],
            "teach_frame": self.cell.config.teach_guiding.frame.value,
            "timeline": None
            if timeline is None
            else {
                "grip_at": timeline.grip_at,
                "trace_start": timeline.trace_start,
                "trace_end": timeline.trace_end,
                "release_at": timeline.release_at,
            },
            "dp_tolerances_mm": list(self.scenario.dp_tolerances_mm),
            "drift_window_s": self.scenario.drift_window_s,
            "process": {
                "wall_s": round(self.wall_s, 3),
                "cpu_s": round(self.cpu_s, 3),
                "realtime": self.realtime,
                "stages_us": self.cell.stages.summary_us(),
            },
            "foxglove": None if self.foxglove is None else self.foxglove.facts(),
        }

    async def close(self) -> None:
        """Stop recording and compression, the sensor and the arm (idempotent)."""
        await self.cell.close()
        await self.sensor.stop()
        await self.arm.close()

    def finish(self, snapshot: SchedSnapshot) -> dict[str, Any]:
        """Write the run folder's files and `run.json`; return the report."""
        folder = self.settings.record_dir
        write_run_files(
            folder,
            self.cell,
            snapshot,
            health=self.sensor.health(self.task.clock.now()),
            run_facts=self.run_facts(),
        )
        write_loop_timing(folder / LOOP_TIMING_CSV, *self.task.timing_window())
        report = build_report(folder)
        (folder / RUN_JSON).write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
        return report


def _library_settings(
    settings: RunSettings,
    scenario: Scenario,
    sensor: ForceTorqueSensor,
    arm: Arm,
    config: CellConfig,
) -> LibrarySettings:
    assert settings.library is not None
    meta = teach_metadata(
        scenario=scenario.name,
        transport=settings.transport or settings.sensor,
        sensor_backend=settings.sensor,
        arm_backend=settings.arm,
        seed=settings.seed,
        simulated_time=settings.simulated_time,
        operator=settings.operator,
        identity=sensor_identity(sensor),
        kin=kinematics(),
        q_start=arm.read(0.0).q_setpoint,
        config=config,
    )
    tolerances = tuple(
        sorted({*(t / 1000.0 for t in scenario.dp_tolerances_mm), config.dp_tolerance_m})
    )
    tol_mm = settings.library_replay_tolerance_mm
    return LibrarySettings(
        spec=settings.library,
        tolerances_m=tolerances,
        metadata=meta,
        replay_of=settings.library_replay_of,
        replay_tolerance_m=None if tol_mm is None else tol_mm / 1000.0,
        timeout_s=settings.library_timeout_s,
    )


async def build_cell(settings: RunSettings, *, sinks: SinkSet | None = None) -> CellRuntime:
    """Assemble the cell the settings describe; the sensor is started, nothing has ticked yet.

    Raises ValueError (naming the setting) for bad settings, and the sensor backends' errors
    (SensorError, OSError) when the box cannot be reached.
    """
    kin = kinematics()
    # Everything that can be refused is checked before anything connects or moves.
    val3_app = None if settings.val3_app is None else load_application(settings.val3_app)
    if settings.library is not None:
        try:  # created, or checked (a damaged or newer library is refused), before any teach
            open_library(settings.library).close()
        except LibraryError as exc:
            raise ValueError(f"--library: {exc}") from exc
    scenario = get_scenario(settings.scenario)
    trace_s = scenario.trace_s if settings.trace_s is None else settings.trace_s
    virtual = settings.operator != "none"
    operator = None
    if virtual:
        operator = scenario.operator(
            kin,
            trace_s=trace_s,
            hand=_hand(settings),
            original=settings.operator == "paper-original",
        )
    keys_text = settings.keys
    if keys_text is None:
        keys_text = scenario.keys if virtual else ""
    keys = parse_key_script(keys_text)
    controller = scenario.compliance()
    if settings.controller is not None:
        controller = controller_config(settings.controller)
    if settings.gains:
        controller = with_gains(controller, **dict(settings.gains))
    delay_ticks = delay_ticks_from_ms(settings.sensor_delay_ms, settings.period_s)
    if delay_ticks and settings.sensor != "plant":
        raise ValueError(
            f"sensor_delay_ms={settings.sensor_delay_ms}: allowed only with the simulated "
            "sensor ('plant'); a real link has its own delay"
        )
    payload = settings.payload
    if settings.tool is not None:
        payload = load_tool(settings.tool_library, settings.tool)
    wait_g = GuidingMode.parse(settings.wait_guiding or scenario.wait_guiding)
    teach_g = GuidingMode.parse(settings.teach_guiding or scenario.teach_guiding)
    enabling_on = settings.enabling == "on" or (settings.enabling == "auto" and not virtual)
    limits = LimitsConfig()
    if settings.workspace_mm is not None:
        limits = LimitsConfig(workspace=WorkspaceBox.parse(settings.workspace_mm))
    angle_deg = scenario.dp_angle_tolerance_deg
    base = CellConfig(
        record_dir=settings.record_dir,
        period_s=settings.period_s,
        dp_tolerance_m=settings.dp_tolerance_mm / 1000.0,
        compliance=controller,
        wait_axes=wait_g.axes,
        wait_frame=wait_g.frame,
        teach_axes=teach_g.axes,
        teach_frame=teach_g.frame,
        payload=payload,
        enabling=EnablingConfig(settings.enable_timeout_s) if enabling_on else None,
        limits=limits,
        dp_angle_tolerance_rad=None if angle_deg is None else math.radians(angle_deg),
    )
    config = replace(
        base,
        replay_mdesc=replace(base.replay_mdesc, tvel=settings.replay_tvel_mm_s),
        quit_after_program=val3_app is not None and settings.quit_after_program,
    )
    await asyncio.to_thread(warm_up)  # compile Douglas-Peucker now, not after TEACH
    spec = HardwareSpec(
        period_s=settings.period_s,
        simulated_time=settings.simulated_time,
        netbox=settings.netbox,
        gauge_port=settings.gauge_port,
        rdt_rate_hz=settings.rdt_rate_hz,
        timeout_s=settings.timeout_s,
        seed=settings.seed,
        operator=operator,
        sensor_delay_ticks=delay_ticks,
        sensor_noise_S=settings.sensor_noise_S,
    )
    arm = await open_arm(settings.arm, spec)
    try:
        sensor = await open_sensor(settings.sensor, spec, arm)
        await sensor.start()
    except BaseException:
        await arm.close()
        raise
    foxglove = None
    if settings.mcap or settings.foxglove is not None:
        try:
            foxglove = await _start_foxglove(settings, scenario)
        except BaseException:
            await sensor.stop()
            await arm.close()
            raise
        sinks = sinks if sinks is not None else SinkSet()
        sinks.add(foxglove)
    if settings.library is not None:
        config = replace(config, library=_library_settings(settings, scenario, sensor, arm, config))
    window = settings.stats_window or min(round(settings.max_seconds / settings.period_s), 250_000)
    task: SyncTask
    if settings.simulated_time:
        task = SimulatedSyncTask(
            settings.period_s, lambda now, period: None, allow_fine_period=settings.fine_period,
            stats_window=window,
        )  # fmt: skip
    else:
        clock = TimerfdClock(spin=settings.spin_us * 1e-6) if timerfd_available() else "auto"
        task = SyncTask(
            settings.period_s, lambda now, period: None, clock=clock,
            allow_fine_period=settings.fine_period, stats_window=window,
        )  # fmt: skip
    pendant = Pendant(keys)
    cell = Cell(
        config,
        sensor=sensor,
        arm=arm,
        kinematics=kin,
        T_S_T=kin.T_sensor_tool,
        pendant=pendant,
        offload=task.offload,
        sinks=sinks,
        on_quit=task.stop,
        latency_clock=None if settings.simulated_time else time.monotonic,
        loop_p99_ms=None if settings.simulated_time else task.live_lateness_p99_ms,
        val3_app=val3_app,
    )
    task.set_tick(cell.tick)
    if not settings.simulated_time:
        task.after_tick = _after_tick(cell, arm)
    if settings.freeze_gc:
        # Everything allocated so far (models, kinematics, sockets) lives for the whole run:
        # out of the collector's reach, a full collection cannot stall the 4 ms loop for ~20 ms.
        gc.collect()
        gc.freeze()
    return CellRuntime(settings, scenario, cell, task, sensor, arm, pendant, operator, foxglove)


def _after_tick(cell: Cell, arm: Arm) -> Callable[[], Awaitable[None]]:
    """The wall clock's work after each tick, in the slack before the next deadline: the
    emulated arm's plant steps (a real arm moves by itself) and the pendant page (a display).
    On simulated time the tick does both itself, so a run repeats exactly."""
    arm_after: Callable[[], Awaitable[None]] | None = getattr(arm, "after_tick", None)
    if arm_after is not None and hasattr(arm, "step_after_tick"):
        arm.step_after_tick = True
    else:
        arm_after = None
    cell.pendant_after_tick = True

    async def after_tick() -> None:
        if arm_after is not None:
            await arm_after()
        cell.after_tick()

    return after_tick


async def _start_foxglove(settings: RunSettings, scenario: Scenario) -> FoxgloveSink:
    """The MCAP / live Foxglove sink's worker process, started and ready."""
    settings.record_dir.mkdir(parents=True, exist_ok=True)
    metadata = {
        "clock": "log and message times: the cell's clock, s since its first tick",
        "scenario": scenario.name,
        "sensor": settings.sensor,
        "fast": str(settings.simulated_time),
        "wall_clock_start_unix_s": f"{time.time():.3f}",
    }
    return await asyncio.to_thread(
        FoxgloveSink.start,
        cell_geometry(),
        mcap_path=settings.record_dir / RUN_MCAP if settings.mcap else None,
        live=settings.foxglove,
        metadata=metadata,
    )
