"""Start and stop `netbox-server` as a child process and read its ready line.

`python -m netbox_server` from the same interpreter, so a source checkout works without the
console script; the child's stdout carries exactly one line, ``netbox-server ready
name=HOST:PORT ...``, once every listener is bound (ports 0 = chosen by the OS).
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = [
    "EPHEMERAL_PORT_ARGS",
    "BoxProcessError",
    "parse_ready_line",
    "start_box_process",
    "stop_box_process",
]

READY = "netbox-server ready"
#: Flags that let the OS choose every listener's port (the ready line says which).
EPHEMERAL_PORT_ARGS = (
    "--rdt-port", "0", "--tcp-port", "0", "--http-port", "0", "--gauge-port", "0",
)  # fmt: skip
_ROOT = Path(__file__).resolve().parents[1]


class BoxProcessError(RuntimeError):
    """The box process did not start; the message says why."""


def parse_ready_line(line: str) -> dict[str, tuple[str, int]]:
    """``{name: (host, port)}`` from ``netbox-server ready rdt=127.0.0.1:5000 ...``."""
    text = line.strip()
    if not text.startswith(READY + " "):
        raise BoxProcessError(f"netbox-server printed an unexpected ready line: {text!r}")
    out: dict[str, tuple[str, int]] = {}
    for part in text[len(READY) :].split():
        name, sep, hostport = part.partition("=")
        host, colon, port = hostport.rpartition(":")
        if not sep or not colon or not port.isdigit():
            raise BoxProcessError(f"netbox-server ready line: bad part {part!r} in {text!r}")
        out[name] = (host, int(port))
    return out


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_ROOT), env.get("PYTHONPATH")) if p)
    env["PYTHONUNBUFFERED"] = "1"
    return env


async def start_box_process(
    args: Sequence[str], *, timeout_s: float = 20.0, stderr: int | None = None
) -> tuple[asyncio.subprocess.Process, dict[str, tuple[str, int]]]:
    """Start ``netbox-server args`` and wait (bounded) for its ready line."""
    proc = await asyncio.create_subprocess_exec(
        sys.executable,
        "-m",
        "netbox_server",
        *args,
        stdout=asyncio.subprocess.PIPE,
        stderr=stderr,
        env=_env(),
    )
    assert proc.stdout is not None
    try:
        raw = await asyncio.wait_for(proc.stdout.readline(), timeout_s)
    except TimeoutError:
        await stop_box_process(proc)
        raise BoxProcessError(
            f"netbox-server did not print its ready line within {timeout_s} s"
        ) from None
    if not raw:
        code = await proc.wait()
        raise BoxProcessError(f"netbox-server exited with code {code} before it was ready")
    try:
        return proc, parse_ready_line(raw.decode(errors="replace"))
    except BoxProcessError:
        await stop_box_process(proc)
        raise


async def stop_box_process(proc: asyncio.subprocess.Process, *, timeout_s: float = 5.0) -> int:
    """SIGTERM, then SIGKILL if it has not exited within ``timeout_s``; the exit code."""
    if proc.returncode is None:
        with contextlib.suppress(ProcessLookupError):
            proc.send_signal(signal.SIGTERM)
        try:
            await asyncio.wait_for(proc.wait(), timeout_s)
        except TimeoutError:
            with contextlib.suppress(ProcessLookupError):
                proc.kill()
            await proc.wait()
    assert proc.returncode is not None
    return proc.returncode
