"""Write what a finished run leaves in its folder (the names: cs8c_client/report/run_folder.py).

Called once after the sync task stopped, never inside a tick. The run report is then built from
these files alone (`cs8c_client.report.run_report.build_report`).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cs8c_client.app.cell import Cell
from cs8c_client.hardware import SensorHealth
from cs8c_client.library.locate import describe_spec
from cs8c_client.report.run_folder import (
    CELL_JSON,
    TICKS_CSV,
    TRACE_NPY,
    replay_path_name,
    write_replay_path,
    write_ticks,
)
from cs8c_client.sched import SchedSnapshot
from cs8c_client.telemetry.record import COLUMN_INDEX, TRACE_NPY_COLUMNS

__all__ = ["loop_figures", "write_run_files"]


def loop_figures(snapshot: SchedSnapshot) -> dict[str, Any]:
    lat, comp = snapshot.lateness, snapshot.compute
    return {
        "backend": snapshot.backend,
        "period_ms": snapshot.period * 1e3,
        "ticks": snapshot.ticks,
        "p50_ms": round(lat.p50_ms, 4),
        "p99_ms": round(lat.p99_ms, 4),
        "max_ms": round(lat.max_ms, 4),
        "compute_p50_ms": round(comp.p50_ms, 4),
        "compute_p99_ms": round(comp.p99_ms, 4),
        "overruns": snapshot.overruns,
        "skipped": snapshot.skipped,
        "missed": snapshot.missed,
        # the emulated arm's plant steps after each tick on the wall clock (outside the tick's
        # compute, before the next wake-up); None when the tick steps it itself
        "after_tick": None
        if snapshot.after_tick is None
        else {
            "p50_ms": round(snapshot.after_tick.p50_ms, 4),
            "p99_ms": round(snapshot.after_tick.p99_ms, 4),
            "max_ms": round(snapshot.after_tick.max_ms, 4),
        },
        # collections run between ticks (--realtime); None when the collector ran by itself
        "gc_between_ticks": None
        if snapshot.gc is None
        else {
            "count": snapshot.gc.count,
            "p99_ms": round(snapshot.gc.p99_ms, 4),
            "max_ms": round(snapshot.gc.max_ms, 4),
        },
    }


def _f2c(cell: Cell) -> dict[str, Any] | None:
    f2c = np.asarray(cell.force_to_command_s, dtype=np.float64)
    if not f2c.size:
        return None
    return {
        "count": int(f2c.size),
        "p50": round(float(np.percentile(f2c, 50)) * 1e3, 4),
        "p99": round(float(np.percentile(f2c, 99)) * 1e3, 4),
        "max": round(float(f2c.max()) * 1e3, 4),
    }


def write_run_files(
    folder: Path,
    cell: Cell,
    snapshot: SchedSnapshot,
    *,
    health: SensorHealth,
    run_facts: Mapping[str, Any],
) -> None:
    """ticks.csv, trace.npy, the replays' executed paths and cell.json. `run_facts`: what the
    caller knows (transport, fast, scenario, timeline, tolerances, process times)."""
    folder.mkdir(parents=True, exist_ok=True)
    rows = cell.trace.array()
    write_ticks(folder / TICKS_CSV, rows)
    np.save(folder / TRACE_NPY, rows[:, [COLUMN_INDEX[c] for c in TRACE_NPY_COLUMNS]])
    actions = cell.actions
    replays = []
    for k, replay in enumerate(actions.replays, start=1):
        name = None
        stem = actions.teach.csv_path if actions.teach is not None else None
        if actions.val3_app is not None:  # a --val3-app run: named after the application
            stem = folder / f"val3_{actions.val3_app.name}.csv"
        if stem is not None:
            name = replay_path_name(stem, k)
            write_replay_path(folder / name, replay.executed_path_B())
        replays.append(
            {
                "state": replay.state.value,
                "error": replay.error,
                "file": name,
                "started_at": replay.started_at,
                "traced_at": replay.traced_at,
                "finished_at": replay.finished_at,
            }
        )
    teach = actions.teach
    recording = teach.csv_path if teach is not None else actions.last_recording
    compressed = None
    if teach is not None and teach.kept is not None:
        compressed = teach.csv_path.with_name(teach.csv_path.stem + "_compressed_val3.csv")
    facts: dict[str, Any] = {
        **run_facts,
        "recording": None if recording is None else str(recording),
        "compressed": None if compressed is None else str(compressed),
        "replays": replays,
        "loop": loop_figures(snapshot),
        "force_to_command_ms": _f2c(cell),
        "sensor": {
            k: (v.value if hasattr(v, "value") else v)
            for k, v in dataclasses.asdict(health).items()
        },
        "protective_stops": cell.protective_stops,
        "held_ticks": cell.held_ticks,
        "trace_rows_dropped": cell.trace.dropped,
        "telemetry_dropped": {
            type(s).__name__: int(getattr(s, "dropped", 0)) for s in cell.sinks.sinks
        },
        "val3_app": None if actions.val3_app is None else str(actions.val3_app.folder),
        "library": None
        if cell.config.library is None
        else {
            "spec": describe_spec(cell.config.library.spec),
            "entries": {str(p): i for p, i in actions.library_entries.items()},
        },
        "interrupted_recordings": [
            {"path": str(r.path), "rows": r.rows, "torn_tail": r.torn_tail, "error": r.error}
            for r in cell.interrupted
        ],
        "events": list(cell.events),
    }
    (folder / CELL_JSON).write_text(json.dumps(facts, indent=2, default=_json_default) + "\n")


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
