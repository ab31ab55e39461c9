"""`teach-demo`: the paper's experiment end to end, as two processes on loopback.

Starts `netbox-server --source gauge` and `cs8c-client run --operator paper`, which zeroes the
sensor, lets the virtual operator teach by tracing the workpiece at constant Z (≈14 s of
teaching, ≈351 samples at 0.04 s), compresses the path with Douglas-Peucker and replays it with
`movel`. Prints a summary table and writes `OUT/summary.json`; the controller writes the run folder,
`run.mcap` and `OUT/report.html`. On a terminal the stages show as they go (samples recorded,
compression, replay, report). Exits non-zero if any stage fails. The teach is stored in the
trajectory library `OUT/library.sqlite` (`cs8c-client library list --library
OUT/library.sqlite`).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cs8c_client.cli.loop_flags import add_loop_arguments, loop_argv, loop_settings
from cs8c_client.cli.processes import (
    EPHEMERAL_PORT_ARGS,
    ProcessError,
    start_netbox,
    start_process,
    stop_process,
)
from cs8c_client.cli.progress import ProgressView, describe
from cs8c_client.report.loop_quality import CHATTER_BAR, CHATTER_GOAL
from cs8c_client.scenarios.paper import SCENARIO as PAPER

LIBRARY_FILE = "library.sqlite"  # teach-demo keeps its teaches in its own --out folder
TARGETS = PAPER.targets
PAPER_KEPT = PAPER.reference_kept
SUMMARY_KEYS = (
    "samples",
    "kept_points",
    "max_dp_error_mm",
    "peak_force_n",
    "rms_lag_mm",
    "drift_mm",
    "z_dev_mm",
    "replay_dev_mm",
    "loop",
    "transport",
)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="teach-demo", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out"), metavar="DIR")
    p.add_argument(
        "--transport",
        choices=("tcp", "rdt", "plant"),
        default="tcp",
        help="tcp / rdt: the controller reads the emulated box over loopback (two processes); "
        "plant: the simulated sensor in the controller's own process (no box)",
    )
    p.add_argument("--fast", action="store_true", help="simulated time (no loop-timing figures)")
    p.add_argument("--seed", type=int, default=0, help="the plant's seed (operator tremor)")
    p.add_argument(
        "--operator",
        choices=("paper", "paper-original"),
        default="paper",
        help="paper-original: this project's original virtual hand (to compare with earlier runs)",
    )
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE",
        help="a TOML file of cs8c-client run settings (e.g. controller, gains, hand_stiffness)",
    )
    add_loop_arguments(p)
    p.add_argument(
        "--realtime",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="real time where the OS allows it (default on; the wall clock only): SCHED_FIFO, "
        "locked memory and, with two CPUs or more, the box and the controller each on a CPU of "
        "its own; the table says which mode the controller ran in",
    )
    p.add_argument(
        "--video", action="store_true", help="the report also gets an MP4 of the teach and replay"
    )
    p.add_argument(
        "--no-report", action="store_true", help="no OUT/report.html (cs8c-client report OUT later)"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=300.0,
        metavar="S",
        help="give up if the controller has not finished by then (s)",
    )
    return p


def realtime_cpus() -> tuple[str, str] | None:
    """(box CPU, controller CPU) when this process may use two CPUs or more, else None."""
    getter = getattr(os, "sched_getaffinity", None)
    cpus = sorted(getter(0)) if getter is not None else []
    if len(cpus) < 2:
        return None
    return str(cpus[0]), str(cpus[-1])


def realtime_argv(args: argparse.Namespace) -> tuple[list[str], list[str]]:
    """The --realtime flags of (the box, the controller): none with --no-realtime or --fast."""
    if not args.realtime or args.fast:
        return [], []
    box, client = ["--realtime"], ["--realtime"]
    cpus = realtime_cpus()
    if cpus is not None:
        box += ["--cpu", cpus[0]]
        client += ["--cpu", cpus[1]]
    return box, client


def realtime_mode(run: dict[str, Any]) -> str:
    """Which mode the controller ran in, from run.json's process facts."""
    rt = (run.get("process") or {}).get("realtime")
    if not rt:
        return "off"
    if not rt.get("realtime"):
        return "refused: " + "; ".join(rt.get("refused") or ["?"])
    text = f"SCHED_FIFO {rt.get('priority')}, CPU {','.join(map(str, rt.get('cpus') or []))}"
    if rt.get("refused"):
        text += " (refused: " + "; ".join(rt["refused"]) + ")"
    return text


def box_pacing(args: argparse.Namespace) -> list[str]:
    """RDT: the box paces records on a 250 µs timer instead of asyncio's 1 ms one, so the newest
    record is at most ~0.25 ms old when the 4 ms tick reads it (force-to-command p99 0.45 ms
    against 1.5 ms), for about twice the box's CPU (47 % of a core against 23 % at 7 kHz)."""
    return ["--pace-us", "250"] if args.transport == "rdt" else []


#: The loop-quality figures summary.json carries (run.json's `loop_quality`), and the bars the
#: table judges them by: the > 20 Hz share of the sensed force (issue "Stable loop": <= 5 %,
#: goal 1 %) and no sustained oscillation.
QUALITY_KEYS = (
    "chatter_share",
    "chatter_peak_hz",
    "band_rms_n",
    "stability_index_peak",
    "energy_returned_j",
    "hf_velocity_p2p_mps",
    "sustained",
)


def summarize(run: dict[str, Any]) -> dict[str, Any]:
    summary = {key: run.get(key) for key in SUMMARY_KEYS}
    quality = run.get("loop_quality") or {}
    summary.update({key: quality.get(key) for key in QUALITY_KEYS})
    loop = run.get("loop") or {}
    summary["loop"] = {k: loop.get(k) for k in ("p50_ms", "p99_ms", "max_ms", "overruns")}
    summary["replay_points"] = run.get("replay_points")
    summary["replay_vs_recording_mm"] = run.get("replay_vs_recording_mm")
    summary["fast"] = run.get("fast")
    return summary


def format_table(summary: dict[str, Any]) -> list[str]:
    lines = [f"{'figure':<26}{'value':>14}  target / paper"]

    def row(name: str, value: object, note: str = "") -> None:
        if value is None:
            text = "-"
        elif isinstance(value, float):  # DP errors get 4 decimals: 0.4996 is not 0.500
            text = f"{value:.4f}" if name.startswith("max DP") else f"{value:.3f}"
        else:
            text = str(value)
        lines.append(f"{name:<26}{text:>14}  {note}")

    row("transport", summary["transport"])
    row("samples (0.04 s)", summary["samples"], "paper: 351")
    kept = summary.get("kept_points") or {}
    errs = summary.get("max_dp_error_mm") or {}
    for tol in ("0.5", "1", "2"):
        row(f"kept points at {tol} mm", kept.get(tol), f"paper: {PAPER_KEPT[tol]}")
        err = errs.get(tol)
        ok = "" if err is None else ("ok" if err < float(tol) else "ABOVE t")
        row(f"max DP error at {tol} mm", err, f"< {tol} mm {ok}")
    for key, (op, bound) in TARGETS.items():
        value = summary.get(key)
        verdict = "" if value is None else ("ok" if value <= bound else "MISSED")
        row(key, value, f"{op} {bound:g} {verdict}")
    share = summary.get("chatter_share")
    if share is None:
        note = "(no teaching)"
    elif share > CHATTER_BAR:
        note = f"<= {CHATTER_BAR:g} CHATTERS at {summary.get('chatter_peak_hz')} Hz"
    else:
        note = f"<= {CHATTER_BAR:g} ok" + (" (goal met)" if share <= CHATTER_GOAL else "")
    row("sensed force >20 Hz share", share, note)
    row("sensed force 2-20 Hz RMS N", summary.get("band_rms_n"))
    row("stability index peak", summary.get("stability_index_peak"))
    row("tool velocity >20 Hz p2p m/s", summary.get("hf_velocity_p2p_mps"))
    row("energy returned to hand J", summary.get("energy_returned_j"))
    sustained = summary.get("sustained")
    row("sustained oscillation", sustained, "none ok" if sustained is False else "")
    loop = summary.get("loop") or {}
    for key in ("p50_ms", "p99_ms", "max_ms", "overruns"):
        row(f"loop lateness {key}" if key != "overruns" else "loop overruns", loop.get(key))
    return lines


async def _relay_lines(stream: asyncio.StreamReader | None, view: ProgressView) -> None:
    """A child's stderr, line by line, above the progress display."""
    if stream is None:
        return
    while line := await stream.readline():
        view.log(line.decode(errors="replace").rstrip("\n"))


async def _follow_progress(
    stream: asyncio.StreamReader, view: ProgressView, timeout_s: float
) -> None:
    """The controller's progress lines (--progress-lines) → the display, until it exits."""
    async with asyncio.timeout(timeout_s):
        while line := await stream.readline():
            try:
                p = json.loads(line)
            except ValueError:
                view.log(line.decode(errors="replace").rstrip("\n"))
                continue
            stage = str(p.get("stage"))
            key = "compress" if stage == "REPLAY" and p.get("kept") is None else stage
            view.stage(key, describe(p))


def _library_entries(out: Path) -> list[str]:
    """The library IDs of this run's teaches (cell.json), as `library show` takes them."""
    try:
        facts = json.loads((out / "cell.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    lib = facts.get("library") or {}
    return sorted((lib.get("entries") or {}).values())


async def run_demo(args: argparse.Namespace) -> int:
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)  # noqa: ASYNC240 - once, before any process starts
    try:
        loop_settings(args, period_s=0.004)  # a bad knob is refused before anything starts
    except ValueError as exc:
        print(f"teach-demo: {exc}", file=sys.stderr)
        return 64
    view = ProgressView(sys.stderr)  # off unless stderr is a terminal
    try:
        return await _run_demo(args, out, view)
    finally:
        view.close()


async def _run_demo(args: argparse.Namespace, out: Path, view: ProgressView) -> int:
    pipe = asyncio.subprocess.PIPE if view.enabled else None
    relays: list[asyncio.Task[None]] = []
    client_args = ["run", "--transport", args.transport, "--operator", args.operator]
    box = None
    box_rt, client_rt = realtime_argv(args)
    if args.transport == "plant":
        client_rt = [f for f in client_rt if f == "--realtime"]  # one process: any CPU
    if args.transport != "plant":
        view.stage("box", "starting netbox-server (the emulated Net F/T box)")
        try:
            box, addr = await start_netbox(
                ["--host", "127.0.0.1", *EPHEMERAL_PORT_ARGS, "--source", "gauge",
                 *box_pacing(args), *box_rt],
                nice=10,
                stderr=pipe,
            )  # fmt: skip
        except ProcessError as exc:
            print(f"teach-demo: {exc}", file=sys.stderr)
            return 1
        relays.append(asyncio.create_task(_relay_lines(box.stderr, view)))
        view.log(
            f"teach-demo: netbox-server up (tcp {addr.tcp_port}, rdt {addr.rdt_port}, "
            f"http {addr.http_port}, gauge {addr.gauge_port})"
        )
        client_args += [
            "--netbox", addr.host, "--rdt-port", str(addr.rdt_port),
            "--tcp-port", str(addr.tcp_port), "--http-port", str(addr.http_port),
            "--gauge-port", str(addr.gauge_port),
        ]  # fmt: skip
    view.stage("client", "starting cs8c-client run (the emulated CS8C)")
    client_args += ["--record-dir", str(out), "--seed", str(args.seed), *loop_argv(args)]
    client_args += ["--library", str(out / LIBRARY_FILE), *client_rt]
    if args.config is not None:
        client_args += ["--config", str(args.config)]
    if args.fast:
        client_args.append("--fast")
    if args.video:
        client_args.append("--video")
    if args.no_report:
        client_args.append("--no-report")
    if view.enabled:
        client_args.append("--progress-lines")
    (out / "run.json").unlink(missing_ok=True)
    (out / "summary.json").unlink(missing_ok=True)  # a previous run's must not stand for this one
    client = await start_process("cs8c_client", client_args, stderr=pipe)
    relays.append(asyncio.create_task(_relay_lines(client.stderr, view)))
    try:
        assert client.stdout is not None
        if view.enabled:
            await _follow_progress(client.stdout, view, args.timeout)
        else:
            await asyncio.wait_for(client.stdout.read(), args.timeout)
        client_rc = await asyncio.wait_for(client.wait(), 10.0)
    except TimeoutError:
        await stop_process(client)
        if box is not None:
            await stop_process(box)
        print(f"teach-demo: cs8c-client did not finish within {args.timeout:g} s", file=sys.stderr)
        return 1
    box_rc = 0 if box is None else await stop_process(box)
    await asyncio.gather(*relays)
    view.close()
    failures = []
    if client_rc != 0:
        failures.append(f"cs8c-client exited with {client_rc}")
    if box_rc != 0:
        failures.append(f"netbox-server exited with {box_rc}")
    run_path = out / "run.json"
    if not run_path.exists():
        print(f"teach-demo: {'; '.join(failures) or 'no run.json'}", file=sys.stderr)
        return 1
    run = json.loads(run_path.read_text(encoding="utf-8"))
    if run.get("failed"):
        failures.append(str(run["failed"]))
    summary = summarize(run)
    summary["library_entries"] = _library_entries(out)
    summary["realtime"] = "off (--fast: simulated time)" if args.fast else realtime_mode(run)
    if not summary.get("samples"):
        failures.append("nothing was recorded")
    missing = [k for k in SUMMARY_KEYS if summary.get(k) is None]
    if missing:
        failures.append(f"no figure for {', '.join(missing)}")
    summary["failed"] = "; ".join(failures) if failures else None
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    print("\n".join(format_table(summary)))
    print(f"teach-demo: real time: {summary['realtime']}")
    for entry in summary["library_entries"]:
        print(f"teach-demo: the teach is {entry} in the library {out / LIBRARY_FILE}")
    print(f"teach-demo: wrote {out / 'summary.json'}")
    if failures:
        print(f"teach-demo: FAILED: {summary['failed']}", file=sys.stderr)
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return asyncio.run(run_demo(args))


if __name__ == "__main__":
    raise SystemExit(main())
