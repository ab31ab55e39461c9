"""Start an in-process NetBoxServer on OS-chosen loopback ports, or `netbox-server` as a child
process (imported by the tests)."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from netbox_server.config import ServerConfig
from netbox_server.server import NetBoxServer

FREE_PORTS = {"rdt_port": 0, "tcp_port": 0, "http_port": 0, "gauge_port": 0}
ROOT = Path(__file__).resolve().parents[2]
#: The same, as netbox-server flags.
FREE = ["--rdt-port", "0", "--tcp-port", "0", "--http-port", "0", "--gauge-port", "0"]


def spawn_box(*args: str) -> subprocess.Popen[str]:
    """`python -m netbox_server ARGS` from the checkout, its stdout and stderr piped (text)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", "netbox_server", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
    )


def config(**values: Any) -> ServerConfig:
    return ServerConfig().with_values({**FREE_PORTS, "stats_interval": 0.0, **values})


@asynccontextmanager
async def running(**values: Any) -> AsyncIterator[NetBoxServer]:
    """``async with running(load=...) as srv``: a box with the given settings."""
    async with NetBoxServer(config(**values)) as srv:
        yield srv
