"""The emulated box as a test fixture: start it in one line, script its load, break it.

    async with NetBoxEmulator(load=(0, 0, 10, 0, 0, 0), seed=7) as box:
        client = MyClient("127.0.0.1", rdt_port=box.rdt_port)   # ports chosen by the OS
        await box.inject(RdtDrop(rate=0.1, duration=2.0))
        await box.ramp((0, 0, 20, 0, 0, 0), over_s=1.0)
        assert (await box.counters())["faults"]["effects"]["rdt_drop"] > 0

In process (default) the box shares the test's event loop; ``process=True`` runs it as a child
process (`python -m netbox_server`, driven through its control endpoint), so it keeps its own
clock while the test blocks or is busy. Both offer the same operations (netbox_server/control.py)
and return the same JSON-shaped results. `BlockingNetBox` is the same for tests that are not
async: the box runs on its own event loop in a background thread.
"""

from __future__ import annotations

import asyncio
import json
import os
import tempfile
import threading
from collections.abc import Awaitable, Callable, Coroutine, Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from types import TracebackType
from typing import Any, TypeVar

from netbox_server.config import ServerConfig
from netbox_server.control import BoxControl
from netbox_server.control_http import ControlClient
from netbox_server.faults.spec import Fault, fault_to_table
from netbox_server.process import EPHEMERAL_PORT_ARGS, start_box_process, stop_box_process
from netbox_server.server import NetBoxServer
from netbox_server.sources import Profile

__all__ = ["BlockingNetBox", "NetBoxEmulator"]

T = TypeVar("T")
FaultLike = Fault | Mapping[str, Any]
_FREE_PORTS = {"rdt_port": 0, "tcp_port": 0, "http_port": 0, "gauge_port": 0}
_DEFAULTS = ServerConfig()


def _fault_table(fault: FaultLike) -> dict[str, Any]:
    return fault_to_table(fault) if isinstance(fault, Fault) else dict(fault)


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML form for {v!r}")


def _config_toml(config: ServerConfig) -> str:
    """The settings that differ from the defaults, as a ``[netbox]`` table."""
    lines = ["[netbox]"]
    for f in fields(config):
        value = getattr(config, f.name)
        if value is not None and value != getattr(_DEFAULTS, f.name):
            lines.append(f"{f.name} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


class NetBoxEmulator:
    """An emulated ATI Net F/T box on 127.0.0.1 with OS-chosen ports and its fault layer on.

    load, noise (sigma: 1, 2 or 6 values), seed, source ("static", "profile", "gauge"),
    profile (CSV path), profile_loop, rate, buffer_size and any other ServerConfig setting as
    keywords. faults: faults injected at start (``at`` counts from then), or the path of a
    TOML scenario file. process: run the box as a child process. log_level: the child's
    stderr logging level.
    """

    def __init__(
        self,
        *,
        load: Sequence[float] = (0.0,) * 6,
        seed: int = 0,
        faults: Sequence[FaultLike] | str | Path = (),
        process: bool = False,
        log_level: str = "WARNING",
        start_timeout_s: float = 20.0,
        **settings: Any,
    ) -> None:
        values: dict[str, Any] = {**_FREE_PORTS, "stats_interval": 0.0, "load": load}
        values["seed"] = seed
        if isinstance(faults, str | Path):
            values["faults"] = str(faults)
            self._initial: list[dict[str, Any]] = []
        else:
            self._initial = [_fault_table(f) for f in faults]
        values.update(settings)
        self.config = ServerConfig().with_values(values)  # bad values raise here
        self.process = process
        self._log_level = log_level
        self._start_timeout = start_timeout_s
        self._server: NetBoxServer | None = None
        self._control: BoxControl | None = None
        self._proc: asyncio.subprocess.Process | None = None
        self._client: ControlClient | None = None
        self.addresses: dict[str, tuple[str, int]] = {}

    # --- life cycle ----------------------------------------------------------------------------
    async def start(self) -> None:
        if self.process:
            await self._start_process()
        else:
            srv = NetBoxServer(self.config, fault_layer=True)
            await srv.start()
            self._server, self._control = srv, BoxControl(srv)
            self.addresses = dict(srv.addresses)
        try:
            for table in self._initial:
                await self.call("inject", table)
        except BaseException:
            await self.close()
            raise

    async def _start_process(self) -> None:
        fd, path = tempfile.mkstemp(prefix="netbox-", suffix=".toml")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(_config_toml(self.config))
            args = [
                "--config", path, *EPHEMERAL_PORT_ARGS, "--control-port", "0",
                "--stats-interval", "0", "--log-level", self._log_level,
            ]  # fmt: skip
            self._proc, addrs = await start_box_process(args, timeout_s=self._start_timeout)
        finally:
            os.unlink(path)
        self.addresses = addrs
        self._client = ControlClient(*addrs["control"])

    async def close(self) -> None:
        """Stop the box (idempotent)."""
        if self._server is not None:
            srv, self._server, self._control = self._server, None, None
            await srv.close()
        if self._client is not None:
            await self._client.close()
            self._client = None
        if self._proc is not None:
            proc, self._proc = self._proc, None
            await stop_box_process(proc)

    async def __aenter__(self) -> NetBoxEmulator:
        await self.start()
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.close()

    # --- where it is ---------------------------------------------------------------------------
    def _port(self, name: str) -> int:
        if name not in self.addresses:
            raise RuntimeError(f"the box has no {name} address (not started?)")
        return self.addresses[name][1]

    @property
    def host(self) -> str:
        return self.addresses["tcp"][0] if "tcp" in self.addresses else self.config.host

    @property
    def rdt_port(self) -> int:
        return self._port("rdt")

    @property
    def tcp_port(self) -> int:
        return self._port("tcp")

    @property
    def http_port(self) -> int:
        return self._port("http")

    @property
    def gauge_port(self) -> int:
        return self._port("gauge")

    @property
    def server(self) -> NetBoxServer:
        """The NetBoxServer itself (in process only): device, stats, transports."""
        if self._server is None:
            raise RuntimeError("server: only a box started in process (process=False)")
        return self._server

    @property
    def pid(self) -> int | None:
        """The child's process id (process=True), else None."""
        return None if self._proc is None else self._proc.pid

    # --- operations ----------------------------------------------------------------------------
    async def call(self, op: str, args: Mapping[str, Any] | None = None) -> Any:
        """Run one operation of netbox_server/control.py (both modes return the same JSON)."""
        if self._control is not None:
            # Through JSON, as over HTTP: both modes give exactly the same results.
            result = await self._control.call(op, json.loads(json.dumps(dict(args or {}))))
            return json.loads(json.dumps(result))
        if self._client is not None:
            return await self._client.call(op, dict(args or {}))
        raise RuntimeError(f"{op}: the box is not running")

    async def set_wrench(self, w_S: Sequence[float]) -> None:
        """What the gauges feel from now on (N, N·m, sensor frame), plus the configured noise."""
        await self.call("set_wrench", {"w_S": [float(x) for x in w_S]})

    async def ramp(self, to_S: Sequence[float], over_s: float) -> None:
        """A straight line from the current load to ``to_S`` over ``over_s`` seconds."""
        await self.call("ramp", {"to_S": [float(x) for x in to_S], "over_s": over_s})

    async def play_profile(self, profile: Profile | str | Path, *, loop: bool = False) -> None:
        """Play a profile (a Profile, or a t,Fx..Tz CSV file) from now on."""
        if isinstance(profile, Profile):
            args: dict[str, Any] = {"t": profile.t.tolist(), "w_S": profile.w_S.tolist()}
        else:
            args = {"csv": str(profile)}  # a child process shares the test's directory
        await self.call("play_profile", {**args, "loop": loop})

    async def inject(self, fault: FaultLike) -> int:
        """Inject a fault now (its ``at`` counts from now); returns its id."""
        armed = await self.call("inject", _fault_table(fault))
        return int(armed["id"])

    async def clear(self, fault_id: int | None = None) -> int:
        """Clear one fault or all of them; returns how many were cleared."""
        args = {} if fault_id is None else {"id": fault_id}
        return int((await self.call("clear", args))["cleared"])

    async def faults(self) -> list[dict[str, Any]]:
        """Every fault injected so far: table, seed, window, effects, indices hit, detail."""
        result: list[dict[str, Any]] = await self.call("faults")
        return result

    async def fault(self, fault_id: int) -> dict[str, Any]:
        for f in await self.faults():
            if f["id"] == fault_id:
                return f
        raise KeyError(fault_id)

    async def counters(self) -> dict[str, Any]:
        """The box's statistics, device counters and faults (injected, effects) per kind."""
        result: dict[str, Any] = await self.call("counters")
        return result

    async def seen(self) -> dict[str, Any]:
        """What the box was asked: RDT requests, TCP commands, biases, latch resets, CGI
        writes (netbox_server/seen.py)."""
        result: dict[str, Any] = await self.call("seen")
        return result

    async def reboot(self, down_s: float = 1.0) -> None:
        """Power-cycle the box now; returns once it is back on the same ports."""
        await self.call("reboot", {"down_s": down_s})

    async def wait_for(
        self,
        condition: Callable[[dict[str, Any]], bool],
        *,
        timeout_s: float = 5.0,
        poll_s: float = 0.01,
    ) -> dict[str, Any]:
        """Poll the counters until ``condition(counters)`` holds; TimeoutError after
        ``timeout_s`` (the last counters in the message)."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        while True:
            c = await self.counters()
            if condition(c):
                return c
            if loop.time() >= deadline:
                raise TimeoutError(f"condition not met within {timeout_s} s; counters {c}")
            await asyncio.sleep(poll_s)


class BlockingNetBox:
    """`NetBoxEmulator` for tests that are not async: the box runs on its own event loop in a
    background thread (its clock never waits for the test), every call blocks until done
    (bounded by ``call_timeout_s``). Use as a context manager or start()/close()."""

    def __init__(self, *, call_timeout_s: float = 90.0, **kwargs: Any) -> None:
        self.box = NetBoxEmulator(**kwargs)
        self._timeout = call_timeout_s
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name="netbox-emulator", daemon=True
        )

    def _run(self, coro: Coroutine[Any, Any, T]) -> T:
        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(self._timeout)

    def start(self) -> None:
        self._thread.start()
        self._run(self.box.start())

    def close(self) -> None:
        if self._thread.is_alive():
            try:
                self._run(self.box.close())
            finally:
                self._loop.call_soon_threadsafe(self._loop.stop)
                self._thread.join(self._timeout)
        if not self._loop.is_running() and not self._loop.is_closed():
            self._loop.close()

    def __enter__(self) -> BlockingNetBox:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def host(self) -> str:
        return self.box.host

    @property
    def rdt_port(self) -> int:
        return self.box.rdt_port

    @property
    def tcp_port(self) -> int:
        return self.box.tcp_port

    @property
    def http_port(self) -> int:
        return self.box.http_port

    @property
    def gauge_port(self) -> int:
        return self.box.gauge_port

    def call(self, op: str, args: Mapping[str, Any] | None = None) -> Any:
        return self._run(self.box.call(op, args))

    def set_wrench(self, w_S: Sequence[float]) -> None:
        self._run(self.box.set_wrench(w_S))

    def ramp(self, to_S: Sequence[float], over_s: float) -> None:
        self._run(self.box.ramp(to_S, over_s))

    def play_profile(self, profile: Profile | str | Path, *, loop: bool = False) -> None:
        self._run(self.box.play_profile(profile, loop=loop))

    def inject(self, fault: FaultLike) -> int:
        return self._run(self.box.inject(fault))

    def clear(self, fault_id: int | None = None) -> int:
        return self._run(self.box.clear(fault_id))

    def faults(self) -> list[dict[str, Any]]:
        return self._run(self.box.faults())

    def fault(self, fault_id: int) -> dict[str, Any]:
        return self._run(self.box.fault(fault_id))

    def counters(self) -> dict[str, Any]:
        return self._run(self.box.counters())

    def seen(self) -> dict[str, Any]:
        return self._run(self.box.seen())

    def reboot(self, down_s: float = 1.0) -> None:
        self._run(self.box.reboot(down_s))

    def wait_for(
        self, condition: Callable[[dict[str, Any]], bool], *, timeout_s: float = 5.0
    ) -> dict[str, Any]:
        return self._run(self.box.wait_for(condition, timeout_s=timeout_s))

    def run(self, fn: Callable[[NetBoxEmulator], Awaitable[T]]) -> T:
        """Run ``await fn(box)`` on the box's loop (white-box access in process)."""

        async def go() -> T:
            return await fn(self.box)

        return self._run(go())
