"""One in-process simulated-time run of the cell for the tuning tools, through the same wiring
as `cs8c-client run` (cs8c_client/cli/wiring.py, with the `plant` sensor), returned as the
per-tick signals the loop figures need (cs8c_client/report/loop_quality.TickLog).
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cs8c_client.cli.wiring import RunSettings, build_cell
from cs8c_client.report.loop_quality import TickLog
from cs8c_client.telemetry.record import TICK_COLUMNS
from sim.kinematics import Tx90Kinematics

PERIOD_S = 0.004

_local = threading.local()


def kinematics() -> Tx90Kinematics:
    """One Pinocchio model per thread (loading it costs ~0.1 s; a Tx90Kinematics owns one
    pinocchio.Data, so threads of one worker must not share it)."""
    kin: Tx90Kinematics | None = getattr(_local, "kin", None)
    if kin is None:
        kin = _local.kin = Tx90Kinematics.from_model_file()
    return kin


@dataclass(frozen=True)
class CellRun:
    """A run's signals, its protective stops, its TEACH recording (if any) and the virtual
    operator's timeline (s: grip_at, trace_start, trace_end, release_at; None without one)."""

    log: TickLog
    protective_stops: int
    recording: Path | None
    timeline: dict[str, float] | None


def run_cell(
    settings: RunSettings,
    seconds: float,
    *,
    until: Callable[[Mapping[str, Any]], float] | None = None,
) -> CellRun:
    """Run the cell the settings describe for ``seconds`` of its clock (simulated time); then,
    with ``until`` (the run's facts -> a clock time, s), on to that time if it is later: a
    virtual operator who paced the task to the stylus (sim/pacing.py) releases later than
    planned, and the figures need the whole window after the release."""

    async def main() -> CellRun:
        runtime = await build_cell(settings)
        try:
            await runtime.run(seconds)
            if until is not None:
                more = until(runtime.run_facts()) - seconds
                if more > 0.5 * PERIOD_S:
                    await runtime.run(more)
        finally:
            await runtime.close()
        cell = runtime.cell
        log = TickLog.from_table(TICK_COLUMNS, cell.trace.array(), kinematics())
        rec = cell.actions.last_recording
        recording = rec if rec is not None and rec.exists() else None
        timeline = runtime.run_facts()["timeline"]
        return CellRun(log, cell.protective_stops, recording, timeline)

    return asyncio.run(main())
