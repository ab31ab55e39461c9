"""Start and stop the cell's processes (used by `teach-demo` and the end-to-end tests).

Each process is started with `python -m <package>` from the same interpreter, so a checkout works
with or without the console scripts installed.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from netbox_server.process import EPHEMERAL_PORT_ARGS as BOX_EPHEMERAL_PORT_ARGS
from netbox_server.process import (
    BoxProcessError,
    start_box_process,
    stop_box_process,
)
from netbox_server.process import parse_ready_line as parse_box_ready_line

_ROOT = Path(__file__).resolve().parents[2]

# netbox-server flags that let the OS choose every port (the ready line says which).
EPHEMERAL_PORT_ARGS = BOX_EPHEMERAL_PORT_ARGS

ProcessError = BoxProcessError
"""A child process did not start, or failed; the message says which and why."""


@dataclass(frozen=True, slots=True)
class NetBoxAddresses:
    host: str
    rdt_port: int
    tcp_port: int
    http_port: int
    gauge_port: int


def parse_ready_line(line: str) -> NetBoxAddresses:
    """The box's listeners from its ready line (netbox_server/process.py owns the format)."""
    return _addresses(parse_box_ready_line(line))


def _addresses(parts: dict[str, tuple[str, int]]) -> NetBoxAddresses:
    missing = [name for name in ("rdt", "tcp", "http", "gauge") if name not in parts]
    if missing:
        raise ProcessError(f"netbox-server ready line without {', '.join(missing)}: {parts}")
    return NetBoxAddresses(
        host=parts["tcp"][0],
        rdt_port=parts["rdt"][1],
        tcp_port=parts["tcp"][1],
        http_port=parts["http"][1],
        gauge_port=parts["gauge"][1],
    )


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_ROOT), env.get("PYTHONPATH")) if p)
    env["PYTHONUNBUFFERED"] = "1"
    return env


async def start_process(
    module: str, args: Sequence[str], *, stderr: int | None = None
) -> asyncio.subprocess.Process:
    """stdout is a pipe; stderr is inherited unless `stderr` says otherwise (e.g. PIPE)."""
    return await asyncio.create_subprocess_exec(
        sys.executable,
        "-m",
        module,
        *args,
        stdout=asyncio.subprocess.PIPE,
        stderr=stderr,
        env=_child_env(),
    )


async def start_netbox(
    args: Sequence[str], *, timeout_s: float = 20.0, nice: int = 0, stderr: int | None = None
) -> tuple[asyncio.subprocess.Process, NetBoxAddresses]:
    """Start `netbox-server` with `args` and wait for its ready line.

    nice: scheduling niceness for the box (0..19). On the real cell the box is its own
    hardware; sharing two cores with the controller, a box woken by every gauge datagram would
    otherwise preempt the 4 ms task (measured: the gauge send took 130 µs instead of 57 µs, and
    the tick p99 fell from 1.47 to 1.06 ms at nice 10).
    """
    if not 0 <= nice <= 19:
        raise ValueError(f"nice={nice}: allowed 0..19")
    proc, listeners = await start_box_process(args, timeout_s=timeout_s, stderr=stderr)
    if nice:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.setpriority(os.PRIO_PROCESS, proc.pid, nice)
    try:
        return proc, _addresses(listeners)
    except ProcessError:
        await stop_process(proc)
        raise


async def stop_process(proc: asyncio.subprocess.Process, *, timeout_s: float = 5.0) -> int:
    """SIGTERM, then SIGKILL if it does not exit in time; returns the exit code."""
    return await stop_box_process(proc, timeout_s=timeout_s)
