"""Configuration of the emulated box: one frozen dataclass, from defaults < TOML file < flags.

Every validation error is a ConfigError whose message names the field and the allowed range.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from common.errors import FieldRangeError

RDT_PORT_DEFAULT = 49152
TCP_PORT_DEFAULT = 49151
HTTP_PORT_DEFAULT = 80
#: Not an ATI port: the emulation-only gauge link from the plant (the strain-gauge cable).
GAUGE_PORT_DEFAULT = 49153
SOURCES = ("static", "profile", "gauge")
#: Allowed periodic RDT pacing ticks, µs (besides 0 = asyncio's millisecond timers).
PACE_US_MIN = 50
PACE_US_MAX = 1000


class ConfigError(FieldRangeError):
    """A configuration value is out of range: `ConfigError(field, value, allowed)`; the message
    names the field and what it allows (common.errors.FieldRangeError)."""


def _port(name: str, value: object) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= 65535:
        raise ConfigError(name, repr(value), "0..65535 (0 = pick a free port)")
    return value


def _six(name: str, value: object) -> tuple[float, ...]:
    if isinstance(value, str):
        parts: Sequence[object] = [p for p in value.split(",") if p.strip() != ""]
    elif isinstance(value, Sequence):
        parts = value
    else:
        raise ConfigError(name, repr(value), "6 numbers Fx,Fy,Fz,Tx,Ty,Tz")
    try:
        out = tuple(float(p) for p in parts)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(name, repr(value), "6 numbers Fx,Fy,Fz,Tx,Ty,Tz") from None
    if len(out) != 6 or not all(math.isfinite(x) for x in out):
        raise ConfigError(name, repr(value), "6 finite numbers Fx,Fy,Fz,Tx,Ty,Tz")
    return out


def parse_noise(value: object) -> tuple[float, ...]:
    """``--noise``: one value (sigma in N on forces, the same number of Mini45 resolution
    steps on torques), two values (sigma_F N, sigma_T N·m) or six (per axis)."""
    from netbox_server.sources import MINI45_RESOLUTION

    try:
        if isinstance(value, int | float) and not isinstance(value, bool):
            parts: list[float] = [float(value)]
        elif isinstance(value, str):
            parts = [float(p) for p in value.split(",")]
        elif isinstance(value, Sequence):
            parts = [float(p) for p in value]
        else:
            raise TypeError
    except (TypeError, ValueError, OverflowError):  # (an integer too large for a float)
        raise ConfigError("noise", repr(value), "1, 2 or 6 numbers >= 0") from None
    if len(parts) not in (1, 2, 6) or not all(math.isfinite(p) and p >= 0.0 for p in parts):
        raise ConfigError("noise", repr(value), "1, 2 or 6 numbers >= 0")
    if len(parts) == 1:
        steps = parts[0] / MINI45_RESOLUTION[0]
        return tuple([parts[0]] * 3 + [steps * r for r in MINI45_RESOLUTION[3:]])
    if len(parts) == 2:
        return (parts[0],) * 3 + (parts[1],) * 3
    return tuple(parts)


@dataclass(frozen=True, slots=True)
class ServerConfig:
    """Everything the box needs at start-up. Loads in N, N·m (sensor frame S)."""

    host: str = "127.0.0.1"
    rdt_port: int = RDT_PORT_DEFAULT
    tcp_port: int = TCP_PORT_DEFAULT
    http_port: int = HTTP_PORT_DEFAULT
    gauge_port: int = GAUGE_PORT_DEFAULT
    source: str = "static"
    load: tuple[float, ...] = (0.0,) * 6
    noise: tuple[float, ...] = (0.0,) * 6
    profile: str | None = None
    profile_loop: bool = False
    # initial comrdtrate, Hz (netft-protocol.md §7.5: disputed; 7000 per the ros2 driver)
    rate: int = 7000
    buffer_size: int = 1  # initial comrdtbsiz
    filter_code: int = 0  # initial setuserfilter
    seed: int = 0  # noise generator seed
    stats_interval: float = 10.0  # s between one-line statistics on stderr; 0 = off
    # Linux timerfd pacing at the record period: one wake-up per record (143 µs at 7000 Hz).
    # Off by default: it costs ~3x the CPU of asyncio's ms timers (measured 65 % vs 22 %).
    timerfd: bool = False
    # Periodic timerfd pacing tick, µs: 0 = asyncio's ms timers (~7 records per wake-up at
    # 7000 Hz, newest up to ~1 ms old); 50..1000 = wake every N µs, send the records due.
    pace_us: int = 0
    # Fault scenario file (TOML, netbox_server/faults/scenario.py); None: no scripted faults.
    faults: str | None = None
    # The control endpoint's loopback port (HTTP + JSON: faults, load, counters); None: off,
    # 0: pick a free one.
    control_port: int | None = None

    def __post_init__(self) -> None:
        for name in ("rdt_port", "tcp_port", "http_port", "gauge_port"):
            _port(name, getattr(self, name))
        if self.source not in SOURCES:
            raise ConfigError("source", repr(self.source), "|".join(SOURCES))
        _six("load", self.load)
        if len(self.noise) != 6 or any(not math.isfinite(x) or x < 0.0 for x in self.noise):
            raise ConfigError("noise", repr(self.noise), "6 numbers >= 0")
        if self.source == "profile" and not self.profile:
            raise ConfigError("profile", None, "a CSV file path (required by source=profile)")
        if not isinstance(self.rate, int) or not 1 <= self.rate <= 7000:
            raise ConfigError("rate", repr(self.rate), "1..7000")
        if not isinstance(self.buffer_size, int) or not 1 <= self.buffer_size <= 40:
            raise ConfigError("buffer_size", repr(self.buffer_size), "1..40")
        if not isinstance(self.filter_code, int) or not 0 <= self.filter_code <= 12:
            raise ConfigError("filter_code", repr(self.filter_code), "0..12")
        if (
            not isinstance(self.pace_us, int)
            or isinstance(self.pace_us, bool)
            or not (self.pace_us == 0 or PACE_US_MIN <= self.pace_us <= PACE_US_MAX)
        ):
            raise ConfigError(
                "pace_us",
                repr(self.pace_us),
                f"0 (asyncio ms timers) or {PACE_US_MIN}..{PACE_US_MAX} (µs timerfd tick)",
            )
        if not isinstance(self.timerfd, bool):
            raise ConfigError("timerfd", repr(self.timerfd), "true|false")
        if self.timerfd and self.pace_us:
            raise ConfigError(
                "pace_us",
                self.pace_us,
                "0 with timerfd=true (timerfd paces at the record period; choose one)",
            )
        if self.control_port is not None:
            _port("control_port", self.control_port)
        if self.faults is not None and (not isinstance(self.faults, str) or not self.faults):
            raise ConfigError("faults", repr(self.faults), "a TOML fault scenario file path")
        if not math.isfinite(self.stats_interval) or self.stats_interval < 0:
            raise ConfigError("stats_interval", repr(self.stats_interval), ">= 0 (s)")

    def with_values(self, values: Mapping[str, Any]) -> ServerConfig:
        """Overlay ``values`` (TOML or flags; names as the fields), converting load/noise."""
        known = {f.name for f in fields(self)}
        conv: dict[str, Any] = {}
        for key, raw in values.items():
            name = key.replace("-", "_")
            value = raw
            if name not in known:
                raise ConfigError(key, raw, f"one of the settings {', '.join(sorted(known))}")
            if name == "load":
                value = _six("load", value)
            elif name == "noise":
                value = parse_noise(value)
            elif name in ("profile", "faults") and value is not None:
                value = str(value)
            conv[name] = value
        return replace(self, **conv)


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML config file (flat keys named like the fields, or a [netbox] table)."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except OSError as e:
        raise ConfigError("config", p, f"a readable file ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("config", p, f"a TOML file ({e})") from None
    table = data.get("netbox", data)
    if not isinstance(table, dict):
        raise ConfigError("config", p, "a [netbox] table of settings")
    return dict(table)


DEFAULT_CONFIG = ServerConfig()
__all__ = [
    "DEFAULT_CONFIG",
    "GAUGE_PORT_DEFAULT",
    "PACE_US_MAX",
    "PACE_US_MIN",
    "ConfigError",
    "ServerConfig",
    "load_toml",
    "parse_noise",
]
