"""`cs8c-client run`: the emulated CS8C running the direct-teaching application.

Connects to a Net F/T box (the emulated one or a real one: `--netbox 192.168.1.1`), owns the
MuJoCo plant, runs the 4 ms synchronous task, presses the scripted pendant keys, and writes
into `--record-dir` the run folder's files (cs8c_client/report/run_folder.py): recordings,
compressed paths, the per-tick table, and `run.json` (figures and events).

Precedence of settings: flags > `CS8C_<NAME>` environment > `--config` TOML file > defaults
(cs8c_client/cli/settings.py). Every bad value is reported with the flag's name and its allowed
range, before anything connects; the exit code is 64 (usage) or 2 (box unreachable).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import logging
import signal
import sys
from pathlib import Path

from common.realtime import DEFAULT_PRIORITY, parse_cpus
from cs8c_client.cli.guiding_flags import add_guiding_arguments, guiding_settings
from cs8c_client.cli.loop_flags import add_loop_arguments, loop_settings
from cs8c_client.cli.progress import progress_lines
from cs8c_client.cli.wiring import OPERATORS, RunSettings, build_cell
from cs8c_client.hardware import SensorError
from cs8c_client.hardware.netbox.config import (
    DEFAULT_HTTP_PORT,
    DEFAULT_RDT_PORT,
    DEFAULT_TCP_PORT,
    NetBoxAddress,
)
from cs8c_client.hardware.registry import ARMS, SENSORS
from cs8c_client.library import default_library_path
from cs8c_client.pendant.keys import KeyScriptError, parse_key_script
from cs8c_client.pendant.terminal import TerminalPendant
from cs8c_client.report.build import write_report
from cs8c_client.scenarios.paper import KEYS as PAPER_KEYS
from cs8c_client.scenarios.paper import TRACE_S as PAPER_TRACE_S
from cs8c_client.sched import PeriodError, validate_period
from cs8c_client.telemetry.foxglove_sink import FoxgloveSinkError, LiveAddress

EXIT_UNREACHABLE = 2
EXIT_USAGE = 64
_log = logging.getLogger("cs8c_client.cli.run")


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--netbox",
        default=None,
        metavar="HOST",
        help="Net F/T box address (required by --transport tcp and rdt)",
    )
    p.add_argument(
        "--transport",
        choices=tuple(SENSORS),
        default="tcp",
        help="the force/torque sensor backend: tcp, one READFT per tick (the paper's); rdt, "
        "UDP streaming; plant, the simulated sensor read in process (no box)",
    )
    p.add_argument(
        "--arm",
        choices=tuple(ARMS),
        default="mujoco",
        help="the arm backend (mujoco: the simulated TX90, which feeds the box's gauge link)",
    )
    p.add_argument("--rdt-port", type=int, default=DEFAULT_RDT_PORT, metavar="P")
    p.add_argument("--tcp-port", type=int, default=DEFAULT_TCP_PORT, metavar="P")
    p.add_argument("--http-port", type=int, default=DEFAULT_HTTP_PORT, metavar="P")
    p.add_argument(
        "--gauge-port",
        type=int,
        default=0,
        metavar="P",
        help="emulation only: the box's gauge-link port (0: no gauge link)",
    )
    p.add_argument(
        "--rdt-rate",
        type=int,
        default=None,
        metavar="HZ",
        help="set the box's RDT rate first (one comm.cgi request)",
    )
    p.add_argument(
        "--period",
        type=float,
        default=0.004,
        metavar="S",
        help="sync task period (s): a multiple of 4 ms, like taskCreateSync",
    )
    p.add_argument(
        "--fine-period",
        action="store_true",
        help="research option: allow 1 ms periods (beyond what a CS8C does)",
    )
    p.add_argument(
        "--operator",
        choices=OPERATORS,
        default=None,
        help="paper: the virtual operator traces the workpiece; paper-original: the same with "
        "this project's original hand (massless, held spring-damper), to reproduce earlier runs; "
        "none: a person holds the real sensor (default paper; none with --val3-app)",
    )
    p.add_argument(
        "--keys",
        default=None,
        metavar="SCRIPT",
        help=f'pendant keys, "t:KEY,..." in s, "t:+KEY" / "t:-KEY" hold and release (default '
        f"with a virtual operator: the scenario's, the paper's \"{PAPER_KEYS}\"; with --operator "
        "none: none, run until F8 or Ctrl-C)",
    )
    p.add_argument("--record-dir", type=Path, default=Path("records"), metavar="DIR")
    p.add_argument(
        "--dp-tolerance-mm",
        type=float,
        default=0.5,
        metavar="MM",
        help="Douglas-Peucker tolerance of the replayed path (mm)",
    )
    p.add_argument(
        "--replay-tvel",
        type=float,
        default=100.0,
        metavar="MM_S",
        help="movel tvel of the replay (mm/s)",
    )
    p.add_argument(
        "--fast", action="store_true", help="simulated time: tick as fast as the machine allows"
    )
    p.add_argument(
        "--max-seconds",
        type=float,
        default=600.0,
        metavar="S",
        help="stop after this much plant time whatever the keys say",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=2.0,
        metavar="S",
        help="bound on discovery and connection waits (s)",
    )
    p.add_argument("--seed", type=int, default=0, help="plant seed (operator tremor)")
    p.add_argument(
        "--spin-us",
        type=float,
        default=0.0,
        metavar="US",
        help="wake the sync task this many µs early and spin to the deadline (timerfd clock): "
        "less lateness for more CPU (measured here at 4 ms: 150 µs -> p99 0.23 ms at 4.7 %% "
        "of a core, against 0.33 ms at 2.8 %% without)",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="real time where the OS allows it: SCHED_FIFO for the sync task's thread, memory "
        "locked, the garbage collector only between ticks; what is refused is said in one line "
        "and the run goes on without it (wall clock only, not with --fast)",
    )
    p.add_argument(
        "--rt-priority",
        type=int,
        default=DEFAULT_PRIORITY,
        metavar="N",
        help=f"--realtime: the SCHED_FIFO priority (1..99, default {DEFAULT_PRIORITY})",
    )
    p.add_argument(
        "--cpu",
        default=None,
        metavar="CPUS",
        help='--realtime: run the sync task on these CPUs ("1", "0,2", "2-3"; default any); '
        "teach-demo puts the box and the controller on different CPUs when there are two",
    )
    p.add_argument(
        "--pendant",
        choices=("auto", "tty", "lines", "none"),
        default="auto",
        help="auto: this terminal is the pendant (F1..F8 or 1..8, q quits) when stdin and "
        "stdout are terminals, --operator none and no --keys; tty: always; lines: key names "
        "one per line on stdin; none: the key script only",
    )
    p.add_argument(
        "--foxglove",
        default=None,
        metavar="[HOST:]PORT",
        help="serve the run live over the Foxglove WebSocket protocol (host 127.0.0.1 unless "
        "given; port 0: the OS chooses, the log says which); open it in Foxglove as "
        "ws://HOST:PORT",
    )
    p.add_argument(
        "--video",
        action="store_true",
        help="the report at the end also gets an MP4 of the teach and the replay",
    )
    p.add_argument(
        "--no-report",
        action="store_true",
        help="do not write DIR/report.html at the end (cs8c-client report DIR does it later)",
    )
    p.add_argument(
        "--progress-lines",
        action="store_true",
        help="print one JSON line of progress on stdout when it changes (for teach-demo)",
    )
    p.add_argument(
        "--library",
        default=None,
        metavar="PATH|URL",
        help="the trajectory library each teach is stored in when recording stops: an SQLite "
        f"file or a postgresql:// URL (default {default_library_path()}; 'none': only the "
        "CSV journals)",
    )
    p.add_argument(
        "--val3-app",
        type=Path,
        default=None,
        metavar="DIR",
        help="run this VAL3 application's start() (the cell in REPLAY, position mode) and quit "
        "when it has ended; it is checked before anything connects",
    )
    p.add_argument(
        "--trace-seconds",
        type=float,
        default=None,
        metavar="S",
        help="--operator paper: how long the virtual operator takes to trace the workpiece "
        f"(default: the scenario's, the paper's {PAPER_TRACE_S:g} s)",
    )
    add_loop_arguments(p)
    add_guiding_arguments(p)


def _use_terminal(args: argparse.Namespace) -> bool:
    """Whether this terminal is the teach pendant (see --pendant)."""
    if args.pendant == "none":
        return False
    if args.pendant in ("tty", "lines"):
        return True
    # auto: a person at a terminal, with no script and no virtual operator; never inside a
    # test runner or a pipe (that would switch the developer's terminal to cbreak mode).
    return (
        args.operator == "none"
        and args.val3_app is None
        and not args.keys
        and sys.stdin.isatty()
        and sys.stdout.isatty()
    )


def _usage(msg: str) -> int:
    print(f"cs8c-client run: {msg}", file=sys.stderr)
    return EXIT_USAGE


def run_main(args: argparse.Namespace) -> int:
    """Entry point used by cli/main.py."""
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    try:
        return asyncio.run(run_cell(args))
    except KeyboardInterrupt:
        return 130


def settings_from_args(args: argparse.Namespace) -> RunSettings:
    """The run's settings from the parsed flags; ValueError names the flag and its range."""
    checks = (
        (0 <= args.gauge_port <= 65535, f"--gauge-port={args.gauge_port}: allowed 0..65535"),
        (
            1.0 <= args.replay_tvel <= 2000.0,
            f"--replay-tvel={args.replay_tvel}: allowed 1..2000 mm/s",
        ),
        (
            0.001 <= args.dp_tolerance_mm <= 100.0,
            f"--dp-tolerance-mm={args.dp_tolerance_mm}: allowed 0.001..100 mm",
        ),
        (0.0 <= args.spin_us <= 1000.0, f"--spin-us={args.spin_us}: allowed 0..1000 µs"),
        (1 <= args.rt_priority <= 99, f"--rt-priority={args.rt_priority}: allowed 1..99"),
        (args.max_seconds > 0, f"--max-seconds={args.max_seconds}: allowed > 0"),
        (
            args.trace_seconds is None or 4.0 <= args.trace_seconds <= 120.0,
            f"--trace-seconds={args.trace_seconds}: allowed 4..120 s",
        ),
    )
    for ok, message in checks:
        if not ok:
            raise ValueError(message)
    live = None if args.foxglove is None else LiveAddress.parse(args.foxglove)
    try:  # VAL3 rounds a sync period down to the grid; so do we, openly
        period = validate_period(args.period, allow_fine_period=args.fine_period, field="--period")
    except PeriodError as exc:
        raise ValueError(str(exc)) from None
    if period != args.period:
        _log.info("--period %g s rounded down to %g s", args.period, period)
    operator = args.operator or ("none" if args.val3_app is not None else "paper")
    keys = args.keys if args.keys is not None else (None if operator != "none" else "")
    try:
        parse_key_script(keys or "")  # None: the scenario's own script
    except KeyScriptError as exc:
        raise ValueError(str(exc)) from None
    address = None
    if args.netbox is not None:
        address = NetBoxAddress(args.netbox, args.rdt_port, args.tcp_port, args.http_port)
    elif args.transport in ("tcp", "rdt"):
        raise ValueError(f"--netbox: required with --transport {args.transport} (a box address)")
    cpus = None if args.cpu is None else parse_cpus(args.cpu, field_name="--cpu")
    return RunSettings(
        record_dir=args.record_dir,
        sensor=args.transport,
        arm=args.arm,
        netbox=address,
        gauge_port=args.gauge_port,
        rdt_rate_hz=args.rdt_rate,
        timeout_s=args.timeout,
        period_s=period,
        fine_period=args.fine_period,
        simulated_time=args.fast,
        seed=args.seed,
        operator=operator,
        trace_s=args.trace_seconds,
        keys=keys,
        dp_tolerance_mm=args.dp_tolerance_mm,
        replay_tvel_mm_s=args.replay_tvel,
        spin_us=args.spin_us,
        max_seconds=args.max_seconds,
        freeze_gc=True,
        **loop_settings(args, period_s=period),
        mcap=True,
        foxglove=live,
        library=_library_spec(args.library),
        val3_app=args.val3_app,
        **guiding_settings(args),
        realtime=args.realtime,
        rt_priority=args.rt_priority,
        cpus=cpus,
    )


def _write_report(args: argparse.Namespace) -> None:
    """DIR/report.html, after the run (the loop has stopped)."""

    def step(line: str) -> None:
        if args.progress_lines:
            print(json.dumps({"stage": "report", "detail": line}), flush=True)

    try:
        result = write_report(args.record_dir, video=args.video, progress=step)
    except Exception as exc:  # the run's files are written; the page can be rebuilt later
        _log.warning(
            "report.html not written (%s: %s); cs8c-client report %s tries again",
            type(exc).__name__, exc, args.record_dir,
        )  # fmt: skip
        return
    if result.frames_note:
        _log.warning("report: %s", result.frames_note)
    _log.info("wrote %s (%.1f s)", result.path, result.seconds)


def _library_spec(flag: str | None) -> str | None:
    """--library: a path or URL; none (or empty) for no library; default the per-user one."""
    if flag is None:
        return str(default_library_path())
    if flag.strip().lower() in ("", "none"):
        return None
    return flag


async def run_cell(args: argparse.Namespace) -> int:
    try:
        settings = settings_from_args(args)
    except ValueError as exc:
        return _usage(str(exc))
    try:
        runtime = await build_cell(settings)
    except FoxgloveSinkError as exc:
        print(f"cs8c-client run: {exc}", file=sys.stderr)
        return 1
    except (SensorError, OSError) as exc:
        print(f"cs8c-client run: NetBox {args.netbox} unreachable: {exc}", file=sys.stderr)
        return EXIT_UNREACHABLE
    except ValueError as exc:
        return _usage(str(exc))
    if runtime.foxglove is not None and settings.foxglove is not None:
        _log.info("foxglove: live on %s", settings.foxglove.url(runtime.foxglove.port))
    task = runtime.task
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError):
            loop.add_signal_handler(sig, task.stop)
    terminal: TerminalPendant | None = None
    if _use_terminal(args):
        try:
            terminal = TerminalPendant(
                runtime.pendant,
                loop=loop,
                stdin_fd=sys.stdin.fileno(),
                out=sys.stdout if sys.stdout.isatty() else None,
                on_quit=task.stop,
                input_mode="lines" if args.pendant == "lines" else "auto",
            )
        except ValueError as exc:
            await runtime.close()
            return _usage(f"--pendant: {exc}")
        terminal.start()
        terminal.capture_logging()  # events in the page's log area, not over the page
    watcher = None
    if args.progress_lines:
        watcher = asyncio.create_task(progress_lines(runtime.cell))
    try:
        snapshot = await runtime.run()
    finally:
        if watcher is not None:
            watcher.cancel()
        if terminal is not None:
            terminal.close()  # first: give the terminal back before anything else can fail
        await runtime.close()
    report = runtime.finish(snapshot)
    _log.info("wrote %s", args.record_dir / "run.json")
    if runtime.foxglove is not None and runtime.foxglove.error:
        _log.warning("run.mcap: %s", runtime.foxglove.error)
    if not args.no_report:
        await asyncio.to_thread(_write_report, args)
    failed = report.get("failed")
    if failed:
        print(f"cs8c-client run: {failed}", file=sys.stderr)
        return 1
    return 0
