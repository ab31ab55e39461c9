"""A/B cost of the whole 4 ms tick between two checkouts, interleaved on one machine.

Each round runs, in a child process per checkout, `--seconds` of the paper task in simulated
time (the in-process cell with the plant sensor) and times every `Cell.tick` with the thread's
CPU clock (`time.thread_time_ns`), which a shared machine disturbs far less than the wall clock.
Rounds alternate A, B, A, B, … so both see the same load; the table gives the median and the
minimum over the rounds of each checkout's per-tick p50 and p99, and the ratios B/A; and the
whole run's speed in simulated time (`x real`: cell seconds per wall second of `run`, the figure
a sweep of the in-process cell sees; the issue's bar is >= 50x).

    .venv/bin/python bench/bench_tick_ab.py --a /path/to/old/checkout --b . --rounds 6

A checkout is any tree with `tests/app/cell_harness.py` (or the older
`tests/cell/cell_harness.py`): the same script measures code before and after a change.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import asyncio, inspect, json, sys, tempfile, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
try:
    from tests.app.cell_harness import make_cell
except ImportError:
    from tests.cell.cell_harness import make_cell

async def main(seconds):
    with tempfile.TemporaryDirectory() as d:
        sim = make_cell(Path(d))
        if inspect.isawaitable(sim):
            sim = await sim
        inner = sim.cell.tick
        cpu = []
        async def timed(now, period):
            c0 = time.thread_time_ns()
            await inner(now, period)
            cpu.append(time.thread_time_ns() - c0)
        task = sim.runtime.task if hasattr(sim, "runtime") else sim.task
        if hasattr(task, "set_tick"):
            task.set_tick(timed)
        else:
            task._tick = timed
        w0 = time.perf_counter()
        await sim.run(seconds)
        wall = time.perf_counter() - w0
        cpu = sorted(cpu[50:])
        pick = lambda q: cpu[max(0, int(q * len(cpu)) - 1)] / 1e3
        print(json.dumps({"ticks": len(cpu), "p50_us": pick(0.5), "p99_us": pick(0.99),
                          "x_real": seconds / wall}))

asyncio.run(main(float(sys.argv[2])))
"""


def run_once(checkout: Path, seconds: float) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(checkout), str(seconds)],
        capture_output=True,
        text=True,
        check=True,
        cwd=checkout,
    ).stdout
    result: dict[str, float] = json.loads(out.strip().splitlines()[-1])
    return result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", type=Path, required=True, help="checkout A (before)")
    p.add_argument("--b", type=Path, default=Path("."), help="checkout B (after)")
    p.add_argument("--rounds", type=int, default=6)
    p.add_argument("--seconds", type=float, default=6.0, help="cell time per run (s)")
    args = p.parse_args()
    runs: dict[str, list[dict[str, float]]] = {"A": [], "B": []}
    for _ in range(args.rounds):
        runs["A"].append(run_once(args.a.resolve(), args.seconds))
        runs["B"].append(run_once(args.b.resolve(), args.seconds))
    print(
        f"{'':3s} {'p50 median':>11s} {'p50 min':>8s} {'p99 median':>11s} {'p99 min':>8s}  (µs CPU)"
        f" {'x real median':>14s} {'x real max':>11s}"
    )
    med: dict[str, dict[str, float]] = {}
    for name, rs in runs.items():
        keys = ("p50_us", "p99_us", "x_real")
        med[name] = {k: statistics.median(r[k] for r in rs) for k in keys}
        print(
            f"{name:3s} {med[name]['p50_us']:11.1f} {min(r['p50_us'] for r in rs):8.1f}"
            f" {med[name]['p99_us']:11.1f} {min(r['p99_us'] for r in rs):8.1f}"
            f"        {med[name]['x_real']:14.1f} {max(r['x_real'] for r in rs):11.1f}"
        )
    for k in ("p50_us", "p99_us", "x_real"):
        print(f"B/A {k.removesuffix('_us')}: {med['B'][k] / med['A'][k]:.3f}")


if __name__ == "__main__":
    main()
