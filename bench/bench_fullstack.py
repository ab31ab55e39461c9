"""Full stack on the wall clock: netbox-server + cs8c-client (the virtual operator teaching),
at a 4 ms period (the CS8C's) and at 1 ms (the research option), over RDT and TCP.

Prints, per run: sync-task lateness p50/p99/max, missed periods and overruns, compute per tick
p99 (target <= 0.5 ms), force-to-command latency p99 (reading received -> velocity command;
target <= 1 ms with RDT), the CPU of each process (% of one core), the per-stage breakdown of
the tick (p50/p99 µs: keys, sensor read, state, controller, motion, telemetry, arm write), the
emulated plant's steps and gauge send after each tick (`plant_after_p99_ms`: the sync task's
after-tick hook, outside the tick's compute; on the wall clock the tick only hands the arm its
command) and, with --realtime, what the OS granted.

--realtime on|off|both: the controller and the box with `--realtime` (as teach-demo runs them:
box on the first CPU, controller on the last); `both` interleaves the two per configuration.

    PYTHONPATH=. .venv/bin/python bench/bench_fullstack.py [--seconds 60] [--periods 0.004,0.001]
        [--transports rdt,tcp] [--realtime both] [--spin-us 150]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import psutil

from cs8c_client.cli.processes import (
    EPHEMERAL_PORT_ARGS,
    start_netbox,
    start_process,
    stop_process,
)

BOX_ARGS = [*EPHEMERAL_PORT_ARGS, "--source", "gauge", "--stats-interval", "0"]


def _cpu_s(pid: int) -> float:
    t = psutil.Process(pid).cpu_times()
    return float(t.user + t.system)


def _realtime_flags(realtime: bool) -> tuple[list[str], list[str]]:
    """(box, client) flags, as teach-demo passes them."""
    if not realtime:
        return [], []
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        return ["--realtime"], ["--realtime"]
    return ["--realtime", "--cpu", str(cpus[0])], ["--realtime", "--cpu", str(cpus[-1])]


async def one_run(
    period: float, transport: str, seconds: float, realtime: bool = False, spin_us: float = 0.0
) -> dict[str, Any]:
    # As teach-demo does: the box at nice 10, and RDT paced on a 250 µs timer.
    pacing = ["--pace-us", "250"] if transport == "rdt" else []
    box_rt, client_rt = _realtime_flags(realtime)
    box, addr = await start_netbox([*BOX_ARGS, *pacing, *box_rt], nice=10)
    out = Path(tempfile.mkdtemp(prefix="bench_fullstack_"))
    args = [
        "run", "--netbox", addr.host, "--transport", transport,
        "--rdt-port", str(addr.rdt_port), "--tcp-port", str(addr.tcp_port),
        "--http-port", str(addr.http_port), "--gauge-port", str(addr.gauge_port),
        "--period", str(period), "--keys", "0.1:F1,2.2:F2", "--max-seconds", str(seconds),
        "--record-dir", str(out), "--no-report", *client_rt,
    ]  # fmt: skip
    if spin_us:
        args += ["--spin-us", f"{spin_us:g}"]
    if period < 0.004:
        args.append("--fine-period")
    box_cpu0 = _cpu_s(box.pid)
    t0 = time.monotonic()
    client = await start_process("cs8c_client", args)
    client_cpu = 0.0
    try:
        while client.returncode is None:
            try:
                client_cpu = _cpu_s(client.pid)  # last reading before it exits
            except psutil.NoSuchProcess:
                break
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(client.wait(), 0.5)
    finally:
        await stop_process(client)
    wall = time.monotonic() - t0
    box_cpu = _cpu_s(box.pid) - box_cpu0
    await stop_process(box)
    run = json.loads((out / "run.json").read_text())
    loop = run["loop"]
    process = run["process"]
    stages = process.get("stages_us") or {}
    rt = process.get("realtime")
    return {
        "period_ms": period * 1e3,
        "transport": transport,
        "realtime": "off" if not rt else ("FIFO" if rt.get("realtime") else "refused"),
        "ticks": loop["ticks"],
        "late_p50_ms": loop["p50_ms"],
        "late_p99_ms": loop["p99_ms"],
        "late_max_ms": loop["max_ms"],
        "missed": loop["missed"],
        "overruns": loop["overruns"],
        "compute_p99_ms": loop["compute_p99_ms"],
        "f2c_p99_ms": (run["force_to_command_ms"] or {}).get("p99"),
        "client_cpu_pct": round(100.0 * run["process"]["cpu_s"] / run["process"]["wall_s"], 1),
        "client_cpu_total_pct": round(100.0 * client_cpu / wall, 1),
        "box_cpu_pct": round(100.0 * box_cpu / wall, 1),
        "stops": run["protective_stops"],
        "stages_p50_p99_us": {k: [v["p50_us"], v["p99_us"]] for k, v in stages.items()},
        # the emulated plant, stepped after each tick (outside its compute) on the wall clock
        "plant_after_p99_ms": None
        if loop.get("after_tick") is None
        else loop["after_tick"]["p99_ms"],
        "realtime_detail": rt,
    }


async def main_async(ns: argparse.Namespace) -> None:
    periods = [float(p) for p in ns.periods.split(",")]
    transports = ns.transports.split(",")
    modes = {"off": [False], "on": [True], "both": [False, True]}[ns.realtime]
    rows = []
    for period in periods:
        for transport in transports:
            for realtime in modes:
                row = await one_run(period, transport, ns.seconds, realtime, ns.spin_us)
                rows.append(row)
                print(json.dumps(row), flush=True)
    print("\nper-stage compute, p50 / p99 µs:")
    for r in rows:
        parts = [f"{k} {a:.0f}/{b:.0f}" for k, (a, b) in r["stages_p50_p99_us"].items()]
        print(
            f"{r['transport']} @ {r['period_ms']:g} ms, realtime {r['realtime']}: "
            + ", ".join(parts)
        )
    cols = [c for c in rows[0] if c not in ("stages_p50_p99_us", "realtime_detail")]
    print()
    print(" ".join(f"{c:>14}" for c in cols))
    for r in rows:
        print(" ".join(f"{r[c]!s:>14}" for c in cols))
    print("\ntargets: compute_p99_ms <= 0.5; f2c_p99_ms <= 1.0 with RDT; late_p99_ms <= 0.15")
    for r in rows:
        ratio = r["compute_p99_ms"] / 0.5
        f2c = "-" if r["f2c_p99_ms"] is None else f"{r['f2c_p99_ms'] / 1.0:.2f}"
        print(
            f"{r['transport']} @ {r['period_ms']:g} ms, realtime {r['realtime']}: "
            f"compute p99 / target = {ratio:.2f}, "
            f"f2c p99 / target = {f2c}, lateness p99 / target = {r['late_p99_ms'] / 0.15:.2f}"
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--periods", default="0.004,0.001")
    p.add_argument("--transports", default="rdt,tcp")
    p.add_argument("--realtime", choices=("off", "on", "both"), default="off")
    p.add_argument("--spin-us", type=float, default=0.0, help="the client's --spin-us")
    asyncio.run(main_async(p.parse_args()))


if __name__ == "__main__":
    main()
