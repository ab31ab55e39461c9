"""One point of a stability map: the paper scenario with one controller, hand and delay.

`run_point(PointSpec(...))` runs the paper's teach in simulated time (zero the sensor, grip,
lower, TEACH, trace the outline, hold, release, watch the drift) through the cell's own wiring
and returns the loop figures of cs8c_client/report/loop_quality.py (the chatter and stability
figures on the sensed force and the tool's motion, the path figures), plus ``kept_points`` at
0.5 / 1 / 2 mm and ``protective_stops``.

Pure data in, plain dict out, so points run in any executor (process pool, Dask).
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from cs8c_client.cli.wiring import RunSettings
from cs8c_client.control import ConfigError, ControllerConfig, controller_config, with_gains
from cs8c_client.report.loop_quality import loop_figures
from cs8c_client.scenarios.paper import DP_TOLERANCES_MM, DRIFT_WINDOW_S
from cs8c_client.teach.douglas_peucker import simplify
from cs8c_client.teach.recording import load_recording
from cs8c_client.tuning.cell_run import CellRun, run_cell
from sim.operator import HandImpedance
from sim.workpiece import WORKPIECE

#: The paper's trace (cs8c_client/scenarios/paper.py) and its key times: F1 (zero) at 0.1 s,
#: F2 (teach) at 2.2 s; the run ends after the drift window.
PAPER_TRACE_S = 11.0
WALL_OFFSET_M = 0.006  # sim.operator.paper_task's stylus-ball stand-off from the wall
ZERO_AT_S = 0.1
TEACH_AT_S = 2.2
TRACE_START_S, RELEASE_AFTER_TRACE_S = 2.5, 0.5  # sim.operator.paper_task's timeline


@dataclass(frozen=True)
class PointSpec:
    """One run. controller: a registry name; gains: flat overrides (registry.with_gains);
    stiffness_npm, damping_nspm, hand_mass_kg: the hand (sim.hand.HandImpedance);
    extra_delay_ticks: sensor delay line (4 ms each); trace_s: the outline's duration (4..120 s,
    the paper's 11); seed: the plant's seed (tremor)."""

    controller: str
    stiffness_npm: float = 300.0
    damping_nspm: float = 10.0
    hand_mass_kg: float = 1.5
    extra_delay_ticks: int = 0
    trace_s: float = PAPER_TRACE_S
    seed: int = 0
    gains: tuple[tuple[str, float | bool], ...] = ()

    def controller_config(self) -> ControllerConfig:
        return with_gains(controller_config(self.controller), **dict(self.gains))

    def hand(self) -> HandImpedance:
        return HandImpedance(
            stiffness=self.stiffness_npm, damping=self.damping_nspm, mass=self.hand_mass_kg
        )

    def __post_init__(self) -> None:
        if not (isinstance(self.extra_delay_ticks, int) and 0 <= self.extra_delay_ticks <= 50):
            raise ConfigError("PointSpec.extra_delay_ticks", self.extra_delay_ticks, "0..50 ticks")
        if not 4.0 <= self.trace_s <= 120.0:
            raise ConfigError("PointSpec.trace_s", self.trace_s, "4..120 (s)")
        self.controller_config()  # names and gains are checked before anything runs
        self.hand()

    def settings(self, record_dir: Path) -> RunSettings:
        """The cell's settings of this point (the wiring of `cs8c-client run`)."""
        return RunSettings(
            record_dir=record_dir,
            sensor="plant",
            simulated_time=True,
            seed=self.seed,
            trace_s=self.trace_s,
            keys=f"{ZERO_AT_S}:F1,{TEACH_AT_S}:F2",
            controller=self.controller,
            gains=self.gains,
            hand_stiffness_npm=self.stiffness_npm,
            hand_damping_nspm=self.damping_nspm,
            hand_mass_kg=self.hand_mass_kg,
            sensor_delay_ms=self.extra_delay_ticks * 4.0,
            stats_window=1024,
        )


def run_point(spec: PointSpec) -> dict[str, Any]:
    """Run one point; its figures (see the module docstring) and its spec."""
    release_at = TRACE_START_S + spec.trace_s + RELEASE_AFTER_TRACE_S
    with tempfile.TemporaryDirectory(prefix="stability-point-") as tmp:
        run = run_cell(
            spec.settings(Path(tmp)), release_at + DRIFT_WINDOW_S + 0.1, until=_after_drift
        )
        kept = _kept_points(run)
    out: dict[str, Any] = {"spec": asdict(spec), "protective_stops": run.protective_stops}
    out.update(
        loop_figures(
            run.log,
            timeline=run.timeline,
            drift_window_s=DRIFT_WINDOW_S,
            wall=WORKPIECE,
            wall_offset_m=WALL_OFFSET_M,
        )
    )
    out["kept_points"] = kept
    return out


def _after_drift(facts: Mapping[str, Any]) -> float:
    """The end of the drift window after the release as it happened (a paced operator's
    release comes later than planned)."""
    timeline = facts.get("timeline")
    return 0.0 if timeline is None else float(timeline["release_at"]) + DRIFT_WINDOW_S + 0.1


def _kept_points(run: CellRun) -> dict[str, int] | None:
    if run.recording is None:
        return None
    rec = load_recording(run.recording)
    if len(rec) < 2:
        return None
    return {f"{tol:g}": len(simplify(rec.p_B, tol / 1000.0)) for tol in DP_TOLERANCES_MM}
