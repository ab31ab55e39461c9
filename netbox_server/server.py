"""NetBoxServer: the device model plus every listener, as one async context manager.

    async with NetBoxServer(config) as srv:
        host, port = srv.addresses["rdt"]

Used by the CLI, the tests and the demo (no subprocess needed). With the fault layer on
(``fault_layer=True``, a ``--faults`` scenario or a ``--control-port``) `injector` injects
faults (netbox_server/faults/), `reboot()` power-cycles the box on the same ports, and the
control endpoint (netbox_server/control_http.py) serves the same operations over HTTP on a
separate loopback port. `seen` logs what the box was asked (requests, biases, CGI writes).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Awaitable, Callable
from types import TracebackType
from typing import TYPE_CHECKING

from netbox_server.config import ConfigError, ServerConfig
from netbox_server.device import NetBoxDevice
from netbox_server.gauge_transport import GaugeReceiver
from netbox_server.http_transport import HttpServer
from netbox_server.rdt_transport import RdtServer
from netbox_server.seen import BoxLog
from netbox_server.sources import (
    GaugeSource,
    ProfileSource,
    StaticSource,
    WrenchSource,
    load_profile_csv,
)
from netbox_server.stats import ServerStats
from netbox_server.tcp_transport import TcpCommandServer

if TYPE_CHECKING:
    from netbox_server.control_http import ControlServer
    from netbox_server.faults.injector import FaultInjector

log = logging.getLogger("netbox_server")

LISTENERS = ("rdt", "tcp", "http", "gauge")
_FLAGS = {"rdt": "--rdt-port", "tcp": "--tcp-port", "http": "--http-port", "gauge": "--gauge-port"}


class BindError(OSError):
    """A listener could not bind; ``flag`` names the command-line flag of its port."""

    def __init__(self, flag: str, host: str, port: int, err: OSError) -> None:
        self.flag = flag
        super().__init__(err.errno, f"{flag} {port}: cannot bind {host}:{port} ({err.strerror})")


def make_source(config: ServerConfig) -> WrenchSource:
    """The wrench source chosen at start (raises ValueError for a bad profile file)."""
    if config.source == "profile":
        assert config.profile is not None
        try:
            profile = load_profile_csv(config.profile)
        except OSError as e:
            raise ConfigError(
                "profile", config.profile, f"a readable file ({e.strerror})"
            ) from None
        except ValueError as e:
            raise ConfigError("profile", config.profile, f"a wrench profile CSV ({e})") from None
        return ProfileSource(profile, loop=config.profile_loop)
    if config.source == "gauge":
        return GaugeSource()
    return StaticSource(config.load, config.noise, seed=config.seed)


class NetBoxServer:
    """An emulated Net F/T box bound to ``config``'s host and ports (0 = pick a free one).

    fault_layer: attach the fault injector even without a scenario or control port (the
    Python API does); default: on when ``config.faults`` or ``config.control_port`` is set.
    """

    def __init__(self, config: ServerConfig | None = None, *, fault_layer: bool = False) -> None:
        self.config = cfg = config or ServerConfig()
        self.source = make_source(cfg)
        self.stats = ServerStats()
        self.seen = BoxLog()
        self.addresses: dict[str, tuple[str, int]] = {}
        self.device: NetBoxDevice | None = None
        self.injector: FaultInjector | None = None
        if fault_layer or cfg.faults is not None or cfg.control_port is not None:
            from netbox_server.faults.injector import FaultInjector

            self.injector = FaultInjector(self, seed=cfg.seed)
        self._scenario = None
        if cfg.faults is not None:
            from netbox_server.faults.scenario import load_fault_scenario

            self._scenario = load_fault_scenario(cfg.faults)  # bad values fail before binding
        self._rdt: RdtServer | None = None
        self._tcp: TcpCommandServer | None = None
        self._http: HttpServer | None = None
        self._gauge: GaugeReceiver | None = None
        self._control: ControlServer | None = None
        self._stats_task: asyncio.Task[None] | None = None
        self._clock: Callable[[], float] | None = None
        self.up = False  # all listeners bound (False while rebooting)

    # --- the parts, for the fault layer --------------------------------------------------------
    @property
    def rdt(self) -> RdtServer | None:
        return self._rdt

    @property
    def tcp(self) -> TcpCommandServer | None:
        return self._tcp

    @property
    def http(self) -> HttpServer | None:
        return self._http

    @property
    def gauge(self) -> GaugeReceiver | None:
        return self._gauge

    def clock(self) -> float:
        """The box's clock (the event loop's, s)."""
        if self._clock is None:
            self._clock = asyncio.get_running_loop().time
        return self._clock()

    # --- life cycle ----------------------------------------------------------------------------
    async def start(self) -> None:
        loop = asyncio.get_running_loop()
        self._clock = loop.time
        cfg = self.config
        now = self.clock()
        self.seen.t0 = now
        self.device = NetBoxDevice(
            self.source,
            epoch=now,
            filter_code=cfg.filter_code,
            rdt_rate=cfg.rate,
            buffer_size=cfg.buffer_size,
        )
        ports = {"rdt": cfg.rdt_port, "tcp": cfg.tcp_port, "http": cfg.http_port}
        ports["gauge"] = cfg.gauge_port
        try:
            await self._open(ports)
            if self.injector is not None and self._scenario is not None:
                if self._scenario.seed is not None:
                    self.injector.seed = self._scenario.seed
                for fault in self._scenario.faults:
                    self.injector.inject(fault)
            if cfg.control_port is not None:
                from netbox_server.control_http import ControlServer

                self._control = ControlServer(self)
                self.addresses["control"] = await self._bind(
                    "--control-port", self._control.start, "127.0.0.1", cfg.control_port
                )
        except BaseException:
            await self.close()
            raise
        if cfg.stats_interval > 0:
            self._stats_task = loop.create_task(self._log_stats(cfg.stats_interval))

    async def _open(self, ports: dict[str, int]) -> None:
        """Build the transports around the current device and bind them to ``ports``."""
        dev = self.device
        assert dev is not None
        cfg, clock, stats, seen = self.config, self.clock, self.stats, self.seen
        gauge_src = self.source if isinstance(self.source, GaugeSource) else None
        self._rdt = RdtServer(
            dev, clock, stats, use_timerfd=cfg.timerfd, pace_us=cfg.pace_us, seen=seen
        )
        self._tcp = TcpCommandServer(dev, clock, stats, seen=seen)
        self._http = HttpServer(dev, clock, stats, seen=seen)
        self._gauge = GaugeReceiver(gauge_src, stats, device=dev, clock=clock)
        if self.injector is not None:
            self.injector.attach()
        host = cfg.host
        starts = {
            "rdt": self._rdt.start,
            "tcp": self._tcp.start,
            "http": self._http.start,
            "gauge": self._gauge.start,
        }
        for name in LISTENERS:
            self.addresses[name] = await self._bind(_FLAGS[name], starts[name], host, ports[name])
        self.up = True

    async def _bind(
        self,
        flag: str,
        start: Callable[[str, int], Awaitable[tuple[str, int]]],
        host: str,
        port: int,
    ) -> tuple[str, int]:
        try:
            return await start(host, port)
        except OSError as e:
            raise BindError(flag, host, port, e) from e

    async def _close_listeners(self) -> None:
        self.up = False
        for part in (self._rdt, self._tcp, self._http, self._gauge):
            if part is not None:
                with contextlib.suppress(Exception):
                    await part.close()

    async def reboot(self, down_s: float) -> None:
        """Power-cycle: every socket closed, ``down_s`` seconds later back on the same ports,
        with the box's counters reset (NetBoxDevice.rebooted says what survives). These
        statistics and the log of what the box saw carry on (``stats.reboots`` counts)."""
        dev = self.device
        if dev is None or not self.up:
            raise RuntimeError("reboot: the box is not running")
        ports = {name: self.addresses[name][1] for name in LISTENERS}
        log.warning("reboot: every socket closed for %.3f s", down_s)
        await self._close_listeners()
        await asyncio.sleep(down_s)
        self.device = dev.rebooted(epoch=self.clock())
        try:
            await self._open(ports)
        except OSError:
            log.error("reboot: cannot bind the box's ports again; the box stays down")
            await self._close_listeners()
            raise
        self.stats.reboots += 1
        log.warning("reboot: back on the same ports (ft_sequence from 0)")

    def set_source(self, source: WrenchSource) -> None:
        """Change what the gauges feel, from the next sample on."""
        self.source = source
        if self.device is not None:
            self.device.source = source
            self.device.source_changed()

    async def _log_stats(self, interval: float) -> None:
        while True:
            await asyncio.sleep(interval)
            log.info("stats %s", self.stats.line())

    async def close(self) -> None:
        if self._stats_task is not None:
            self._stats_task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._stats_task
        if self.injector is not None:
            await self.injector.close()
        if self._control is not None:
            with contextlib.suppress(Exception):
                await self._control.close()
        await self._close_listeners()

    def ready_line(self) -> str:
        """``netbox-server ready rdt=HOST:PORT tcp=HOST:PORT http=HOST:PORT gauge=HOST:PORT``
        (then ``control=HOST:PORT`` when the control endpoint is on)."""
        parts = " ".join(f"{n}={h}:{p}" for n, (h, p) in self.addresses.items())
        return f"netbox-server ready {parts}"

    async def __aenter__(self) -> NetBoxServer:
        await self.start()
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.close()
