"""The box's test-control operations: JSON-shaped arguments in, JSON-shaped results out.

One table of operations serves both the in-process Python API (netbox_server/emulator.py) and
the HTTP control endpoint (netbox_server/control_http.py, for tests in any language), so a
box in a subprocess behaves exactly like one in the test's own process. `ROUTES` maps each
operation to its HTTP method and path.

| operation | HTTP | arguments | result |
|---|---|---|---|
| addresses | GET /addresses | - | {name: [host, port]} |
| counters | GET /counters | - | the box's statistics, device counters, faults per kind |
| seen | GET /seen | - | requests, biases, latch resets, CGI writes (netbox_server/seen.py) |
| faults | GET /faults | - | every injected fault with its window and effects |
| inject | POST /faults | a fault table: {"kind": ..., fields} | the armed fault |
| clear | DELETE /faults | {"id": N} or nothing (all) | {"cleared": n} |
| set_wrench | PUT /wrench | {"w_S": [6 numbers, N and N·m]} | {} |
| ramp | POST /ramp | {"to_S": [6], "over_s": s} | {} |
| play_profile | POST /profile | {"t": [...], "w_S": [[6], ...], "loop": b} or {"csv": path} | {} |
| reboot | POST /reboot | {"down_s": s} | {} once the box is back |
"""

from __future__ import annotations

import math
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

import numpy as np

from netbox_server.config import ConfigError
from netbox_server.faults.spec import fault_from_table
from netbox_server.sources import (
    Profile,
    ProfileSource,
    RampSource,
    StartedLater,
    StaticSource,
    load_profile_csv,
)

if TYPE_CHECKING:
    from netbox_server.faults.injector import FaultInjector
    from netbox_server.server import NetBoxServer

__all__ = ["ROUTES", "BoxControl"]

ROUTES: dict[str, tuple[str, str]] = {
    "addresses": ("GET", "/addresses"),
    "counters": ("GET", "/counters"),
    "seen": ("GET", "/seen"),
    "faults": ("GET", "/faults"),
    "inject": ("POST", "/faults"),
    "clear": ("DELETE", "/faults"),
    "set_wrench": ("PUT", "/wrench"),
    "ramp": ("POST", "/ramp"),
    "play_profile": ("POST", "/profile"),
    "reboot": ("POST", "/reboot"),
}
MAX_RAMP_S = 3600.0


def _six(name: str, v: object) -> tuple[float, ...]:
    try:
        out = tuple(float(x) for x in v)  # type: ignore[attr-defined]
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(name, repr(v), "6 finite numbers Fx,Fy,Fz,Tx,Ty,Tz (N, N·m)") from None
    if len(out) != 6 or not all(math.isfinite(x) for x in out):
        raise ConfigError(name, repr(v), "6 finite numbers Fx,Fy,Fz,Tx,Ty,Tz (N, N·m)")
    return out


def _seconds(name: str, v: object, hi: float) -> float:
    if (
        not isinstance(v, int | float) or isinstance(v, bool) or not 0.0 <= v <= hi
    ):  # NaN fails it too
        raise ConfigError(name, repr(v), f"a number 0..{hi:g} (s)")
    return float(v)


def _profile(args: Mapping[str, Any]) -> Profile:
    if "csv" in args:
        try:
            return load_profile_csv(str(args["csv"]))
        except OSError as e:
            raise ConfigError("csv", args["csv"], f"a readable file ({e.strerror})") from None
        except ValueError as e:
            raise ConfigError("csv", args["csv"], f"a wrench profile CSV ({e})") from None
    t, w = args.get("t"), args.get("w_S")
    try:
        times = np.asarray(t, dtype=np.float64)
        rows = np.asarray(w, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError("t", repr(t), "n increasing times (s) with n rows w_S of 6") from None
    if (
        times.ndim != 1
        or times.size == 0
        or rows.shape != (times.size, 6)
        or not np.all(np.isfinite(times))
        or not np.all(np.isfinite(rows))
        or np.any(np.diff(times) <= 0)
    ):
        raise ConfigError("t", repr(t), "n strictly increasing times (s) with n rows w_S of 6")
    return Profile(t=times, w_S=rows)


class BoxControl:
    """The operations on one running NetBoxServer with its fault layer."""

    def __init__(self, server: NetBoxServer) -> None:
        self._server = server
        self._ops: dict[str, Callable[[Mapping[str, Any]], Awaitable[Any]]] = {
            "addresses": self._addresses,
            "counters": self._counters,
            "seen": self._seen,
            "faults": self._faults,
            "inject": self._inject,
            "clear": self._clear,
            "set_wrench": self._set_wrench,
            "ramp": self._ramp,
            "play_profile": self._play_profile,
            "reboot": self._reboot,
        }
        assert set(self._ops) == set(ROUTES)

    async def call(self, op: str, args: Mapping[str, Any] | None = None) -> Any:
        """Run operation ``op``; ConfigError for a bad argument, KeyError for an unknown id."""
        handler = self._ops.get(op)
        if handler is None:
            raise ConfigError("operation", repr(op), "|".join(self._ops))
        if args is not None and not isinstance(args, Mapping):
            raise ConfigError(op, repr(args), "a JSON object of arguments")
        return await handler(args or {})

    @property
    def _injector(self) -> FaultInjector:
        inj = self._server.injector
        if inj is None:
            raise ConfigError("faults", None, "a box started with its fault layer")
        return inj

    def _source_time(self) -> float:
        """The time the source is asked at for the current sample (s)."""
        dev = self._server.device
        assert dev is not None
        return dev.seq_at(self._server.clock()) / 7000.0 + dev.source_time_offset

    # --- reading -------------------------------------------------------------------------------
    async def _addresses(self, args: Mapping[str, Any]) -> dict[str, list[object]]:
        return {k: [h, p] for k, (h, p) in self._server.addresses.items()}

    async def _counters(self, args: Mapping[str, Any]) -> dict[str, Any]:
        srv = self._server
        dev = srv.device
        device: dict[str, Any] = {}
        if dev is not None:
            device = asdict(dev.counters)
            now = srv.clock()
            device.update(
                ft_sequence=dev.seq_at(now) % 2**32,
                latched=dev.monitor.latched,
                bias_S=[round(float(x), 9) for x in dev.bias_S],
                rdt_rate=dev.rdt_rate,
                buffer_size=dev.buffer_size,
            )
        stats = srv.stats.as_dict()
        faults = srv.injector.counts() if srv.injector is not None else {}
        return {"up": srv.up, "stats": stats, "device": device, "faults": faults}

    async def _seen(self, args: Mapping[str, Any]) -> dict[str, Any]:
        return self._server.seen.snapshot()

    async def _faults(self, args: Mapping[str, Any]) -> list[dict[str, Any]]:
        return self._injector.describe()

    # --- faults --------------------------------------------------------------------------------
    async def _inject(self, args: Mapping[str, Any]) -> dict[str, Any]:
        inj = self._injector
        fault = inj.inject(fault_from_table(args))
        return fault.describe(self._server.seen.t0)

    async def _clear(self, args: Mapping[str, Any]) -> dict[str, int]:
        fid = args.get("id")
        if fid is not None and (not isinstance(fid, int) or isinstance(fid, bool)):
            raise ConfigError("id", repr(fid), "the integer id of an injected fault")
        return {"cleared": self._injector.clear(fid)}

    async def _reboot(self, args: Mapping[str, Any]) -> dict[str, Any]:
        down = _seconds("down_s", args.get("down_s", 1.0), 60.0)
        await self._server.reboot(down)
        return {}

    # --- the load ------------------------------------------------------------------------------
    async def _set_wrench(self, args: Mapping[str, Any]) -> dict[str, Any]:
        w = _six("w_S", args.get("w_S"))
        cfg = self._server.config
        self._server.set_source(StaticSource(w, cfg.noise, seed=cfg.seed))
        return {}

    async def _ramp(self, args: Mapping[str, Any]) -> dict[str, Any]:
        end = _six("to_S", args.get("to_S"))
        over = _seconds("over_s", args.get("over_s", 1.0), MAX_RAMP_S)
        t0 = self._source_time()
        start = self._server.source.wrench_S(t0)
        self._server.set_source(RampSource(start, end, t0, t0 + over))
        return {}

    async def _play_profile(self, args: Mapping[str, Any]) -> dict[str, Any]:
        loop = args.get("loop", False)
        if not isinstance(loop, bool):
            raise ConfigError("loop", repr(loop), "true|false")
        source = ProfileSource(_profile(args), loop=loop)
        self._server.set_source(StartedLater(source, self._source_time()))
        return {}
