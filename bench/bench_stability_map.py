"""Stability map of the compliance loop: the paper scenario over hands, delays and controllers.

Sweeps hand stiffness K x damping D {2, 10, 0.05·K} x hand mass x extra sensor delay for each
controller (default: ``paper-pi`` and the default ``adaptive-admittance`` side by side), each
point a whole in-process simulated-time teach (cs8c_client/tuning/paper_point.py), on all cores
(or a Dask cluster: ``--scheduler tcp://host:8786``). Prints one row per point, a summary per
controller against the issue's bars, and writes a heat map (PNG) of the stable region: a point
is *stable* with no protective stop, a > 20 Hz share of the sensed force's energy <= 5 % and no
sustained oscillation.

    nice -n 10 .venv/bin/python bench/bench_stability_map.py                 # the full grid
    .venv/bin/python bench/bench_stability_map.py --stiffness 300 2000 --mass 1.5 \\
        --delay-ms 0 4 --trace-s 6                                           # a quick look
    .venv/bin/python bench/bench_stability_map.py --controllers adaptive-admittance \\
        --gains "damping_nspm=5"                                             # a gain swept

``--json FILE`` saves every point's figures.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cs8c_client.cli.loop_flags import parse_gains
from cs8c_client.control import ADAPTIVE_ADMITTANCE, PAPER_PI, ConfigError
from cs8c_client.tuning.paper_point import PAPER_TRACE_S
from cs8c_client.tuning.sweep import (
    EXTRA_DELAY_MS,
    HAND_MASS_KG,
    STIFFNESS_NPM,
    dask_executor,
    grid,
    local_pool,
    run_sweep,
)

CHATTER_BAR = 0.05
CHATTER_GOAL = 0.01
COLUMNS = (
    ("protective_stops", "stops", "{:d}"),
    ("chatter_share", ">20Hz%", "pct"),
    ("chatter_peak_hz", "pk Hz", "{:.0f}"),
    ("band_rms_n", "2-20Hz N", "{:.2f}"),
    ("stability_index_peak", "index", "{:.3f}"),
    ("energy_deficit_j", "deficit J", "{:.3f}"),
    ("hf_velocity_p2p_mps", "v p2p mm/s", "mm"),
    ("peak_force_n", "hand N", "{:.1f}"),
    ("rms_lag_mm", "lag mm", "{:.2f}"),
    ("drift_mm", "drift mm", "{:.3f}"),
    ("z_dev_mm", "z mm", "{:.3f}"),
    ("wall_dev_mm", "wall mm", "{:.2f}"),
    ("sustained_osc_n", "hold N", "{:.2f}"),
    ("release_osc_n", "rel N", "{:.2f}"),
)


def _cell(value: Any, fmt: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if fmt == "pct":
        return f"{100.0 * value:.2f}"
    if fmt == "mm":
        return f"{1e3 * value:.1f}"
    if fmt == "{:d}":
        return str(int(value))
    return fmt.format(value)


def stable(r: dict[str, Any]) -> bool:
    share = r.get("chatter_share")
    return (
        r["protective_stops"] == 0
        and share is not None
        and share <= CHATTER_BAR
        and not r["sustained"]
    )


def print_table(results: Sequence[dict[str, Any]]) -> None:
    head = f"{'controller':20s} {'K':>5s} {'D':>6s} {'m':>4s} {'+ms':>4s} "
    head += " ".join(f"{title:>9s}" for _, title, _ in COLUMNS) + "  kept(0.5/1/2)"
    print(head)
    for r in results:
        s = r["spec"]
        kept = r.get("kept_points")
        kept_text = "-" if not kept else "/".join(str(kept[k]) for k in ("0.5", "1", "2"))
        line = (
            f"{s['controller']:20s} {s['stiffness_npm']:5.0f} {s['damping_nspm']:6.1f} "
            f"{s['hand_mass_kg']:4.1f} {4 * s['extra_delay_ticks']:4d} "
        )
        line += " ".join(f"{_cell(r.get(k), fmt):>9s}" for k, _, fmt in COLUMNS)
        print(line + f"  {kept_text}" + ("" if stable(r) else "   UNSTABLE"))


def summary(results: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per controller: the bars of the issue over the points that were run."""
    out: dict[str, dict[str, Any]] = {}
    for ctrl in dict.fromkeys(r["spec"]["controller"] for r in results):
        rs = [r for r in results if r["spec"]["controller"] == ctrl]
        d04 = [r for r in rs if r["spec"]["extra_delay_ticks"] <= 1]
        d8 = [
            r
            for r in rs
            if r["spec"]["extra_delay_ticks"] == 2 and r["spec"]["stiffness_npm"] <= 2000
        ]
        shares = [r["chatter_share"] for r in d04 if r["chatter_share"] is not None]
        drifts = [r["drift_mm"] for r in rs if r["drift_mm"] is not None]
        out[ctrl] = {
            "points": len(rs),
            "stable": sum(stable(r) for r in rs),
            "stops_0_4ms": sum(r["protective_stops"] > 0 for r in d04),
            "points_0_4ms": len(d04),
            "max_chatter_0_4ms": max(shares) if shares else None,
            "over_bar_0_4ms": sum(s > CHATTER_BAR for s in shares),
            "over_goal_0_4ms": sum(s > CHATTER_GOAL for s in shares),
            "sustained_8ms_k2000": sum(r["sustained"] or r["protective_stops"] > 0 for r in d8),
            "points_8ms_k2000": len(d8),
            "max_drift_mm": max(drifts) if drifts else None,
        }
    return out


def heat_map(results: Sequence[dict[str, Any]], path: Path) -> None:
    """One panel per (controller, delay): K across, (hand mass, D) down; green = stable,
    orange = chatter above the bar or sustained oscillation, red = protective stop; the number is
    the > 20 Hz share in %."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    ctrls = list(dict.fromkeys(r["spec"]["controller"] for r in results))
    delays = sorted({r["spec"]["extra_delay_ticks"] for r in results})
    ks = sorted({r["spec"]["stiffness_npm"] for r in results})
    masses = sorted({r["spec"]["hand_mass_kg"] for r in results})
    rows = [(m, j) for m in masses for j in range(3)]  # D choice j: 2, 10, 0.05 K
    fig, axes = plt.subplots(
        len(ctrls),
        len(delays),
        figsize=(3.2 * len(delays) + 1.5, 0.42 * len(rows) * len(ctrls) + 1.6),
        squeeze=False,
    )
    cmap = ListedColormap(["#2e9d4f", "#f0a020", "#d62828", "#dddddd"])
    for ci, ctrl in enumerate(ctrls):
        for di, delay in enumerate(delays):
            ax = axes[ci][di]
            grid_v = np.full((len(rows), len(ks)), 3.0)
            labels: dict[tuple[int, int], str] = {}
            for r in results:
                s = r["spec"]
                if s["controller"] != ctrl or s["extra_delay_ticks"] != delay:
                    continue
                k = s["stiffness_npm"]
                choices = [2.0, 10.0, round(0.05 * k, 6)]
                j = min(range(3), key=lambda i: abs(choices[i] - s["damping_nspm"]))
                row = rows.index((s["hand_mass_kg"], j))
                col = ks.index(k)
                if r["protective_stops"] > 0:
                    grid_v[row, col] = 2.0
                else:
                    grid_v[row, col] = 0.0 if stable(r) else 1.0
                share = r.get("chatter_share")
                labels[(row, col)] = "-" if share is None else f"{100 * share:.1f}"
            ax.imshow(grid_v, cmap=cmap, vmin=0, vmax=3, aspect="auto")
            for (row, col), text in labels.items():
                ax.text(col, row, text, ha="center", va="center", fontsize=6)
            ax.set_xticks(range(len(ks)), [f"{k:g}" for k in ks], fontsize=7)
            ax.set_yticks(
                range(len(rows)),
                [f"{m:g} kg, D {('2', '10', '.05K')[j]}" for m, j in rows],
                fontsize=6,
            )
            ax.set_title(f"{ctrl}, +{4 * delay} ms", fontsize=8)
            if ci == len(ctrls) - 1:
                ax.set_xlabel("hand stiffness K (N/m)", fontsize=7)
    fig.suptitle(
        "Stable region (green: no stop, > 20 Hz share <= 5 %, no sustained oscillation; "
        "orange: chatter/oscillation; red: protective stop; numbers: > 20 Hz share %)",
        fontsize=8,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controllers", nargs="+", default=[PAPER_PI, ADAPTIVE_ADMITTANCE])
    p.add_argument("--stiffness", nargs="+", type=float, default=list(STIFFNESS_NPM))
    p.add_argument("--mass", nargs="+", type=float, default=list(HAND_MASS_KG))
    p.add_argument("--delay-ms", nargs="+", type=float, default=list(EXTRA_DELAY_MS))
    p.add_argument("--trace-s", type=float, default=PAPER_TRACE_S, help="outline duration (s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--gains",
        default=None,
        metavar="NAME=VALUE,...",
        help="override gains of every swept controller by name, as for teach-demo "
        "(e.g. --controllers adaptive-admittance --gains damping_nspm=5)",
    )
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:port)")
    p.add_argument("--png", type=Path, default=Path("stability_map.png"))
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)

    try:
        points = grid(
            args.controllers,
            stiffness_npm=args.stiffness,
            hand_mass_kg=args.mass,
            extra_delay_ms=args.delay_ms,
            trace_s=args.trace_s,
            seed=args.seed,
            gains=parse_gains(args.gains),
        )
    except (ConfigError, ValueError) as exc:
        p.error(f"--gains: {exc}" if args.gains else str(exc))
    t0 = time.perf_counter()
    pool = dask_executor(args.scheduler) if args.scheduler else local_pool(args.workers)
    with pool as executor:
        results = run_sweep(points, executor)
    wall = time.perf_counter() - t0
    if args.gains:
        print(f"gains of every point: {args.gains}")
    print_table(results)
    print(f"\n{len(results)} points in {wall:.0f} s")
    for ctrl, s in summary(results).items():
        print(
            f"{ctrl}: stable {s['stable']}/{s['points']}; 0 and +4 ms: stops "
            f"{s['stops_0_4ms']}/{s['points_0_4ms']}, > 20 Hz share max "
            f"{_cell(s['max_chatter_0_4ms'], 'pct')} % (over 5 %: {s['over_bar_0_4ms']}, "
            f"over 1 %: {s['over_goal_0_4ms']}); +8 ms at K <= 2000: stopped or sustained "
            f"{s['sustained_8ms_k2000']}/{s['points_8ms_k2000']}; drift max "
            f"{_cell(s['max_drift_mm'], '{:.3f}')} mm"
        )
    heat_map(results, args.png)
    print(f"heat map: {args.png}")
    if args.json:
        args.json.write_text(json.dumps({"wall_s": wall, "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
