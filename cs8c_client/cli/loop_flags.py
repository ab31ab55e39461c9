"""The knobs for tuning the compliance loop, shared by `cs8c-client run` and `teach-demo`:
the controller's named configuration and gains, the virtual hand, an extra sensor delay.

    --controller adaptive-admittance|paper-pi
    --gains "mass_kg=3,damping_nspm=80"      (cs8c_client/control/registry.py names them)
    --hand-stiffness N/M  --hand-damping NS/M  --hand-mass KG
    --sensor-delay-ms MS                      (whole 4 ms ticks; the simulated sensor only)

In a TOML file (`--config`) they are the same names with `_` for `-`. Every bad value is
refused before anything runs, naming the flag and what it allows.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from cs8c_client.control import CONTROLLERS, ConfigError, controller_config, with_gains
from cs8c_client.control.registry import gain_names

__all__ = ["add_loop_arguments", "loop_argv", "loop_settings"]

# The virtual hand (sim.hand.HandImpedance), checked here to name the flag:
# argparse dest -> (flag, lower, upper, unit, lower bound excluded, RunSettings field).
HAND_RANGES = {
    "hand_stiffness": ("--hand-stiffness", 0.0, 5000.0, "N/m", True, "hand_stiffness_npm"),
    "hand_damping": ("--hand-damping", 0.0, 500.0, "N·s/m", False, "hand_damping_nspm"),
    "hand_mass": ("--hand-mass", 0.0, 3.0, "kg", False, "hand_mass_kg"),
}
MAX_SENSOR_DELAY_MS = 200.0


def add_loop_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--controller",
        choices=tuple(sorted(CONTROLLERS)),
        default=None,
        help="the compliance controller's named configuration (default: the scenario's, "
        "adaptive-admittance; paper-pi is the paper's PI as this cell tuned it)",
    )
    p.add_argument(
        "--gains",
        default=None,
        metavar="NAME=V,...",
        help="override the controller's gains by name, e.g. mass_kg=3,damping_nspm=80 "
        "(paper-pi: kp_force, ki_force, cutoff_hz, dead_band_n, ...)",
    )
    for dest, (flag, lo, hi, unit, _open, _field) in HAND_RANGES.items():
        p.add_argument(
            flag,
            dest=dest,
            type=float,
            default=None,
            metavar=unit.replace("·", "").upper(),
            help=f"the virtual hand's {dest.split('_', 1)[1]} ({lo:g}..{hi:g} {unit}; "
            "default: the scenario's nominal hand)",
        )
    p.add_argument(
        "--sensor-delay-ms",
        type=float,
        default=0.0,
        metavar="MS",
        help="an extra delay between the gauges and the reading, in whole ticks (the simulated "
        "sensor only: --transport plant)",
    )


def parse_gains(text: str | None) -> tuple[tuple[str, float | bool], ...]:
    """``"name=value,..."`` (numbers, or true/false/on/off/yes/no) as (name, value) pairs;
    ValueError names the bad entry. The names are checked by the controller (with_gains)."""
    if text is None or not text.strip():
        return ()
    out: list[tuple[str, float | bool]] = []
    for item in text.split(","):
        key, sep, raw = item.strip().partition("=")
        name, value = key.strip(), raw.strip()
        if not sep or not name:
            raise ValueError(f"--gains entry {item.strip()!r}: allowed NAME=VALUE")
        v = value.lower()
        parsed: float | bool
        if v in ("true", "on", "yes"):
            parsed = True
        elif v in ("false", "off", "no"):
            parsed = False
        else:
            try:
                parsed = float(v)
            except ValueError:
                raise ValueError(
                    f"--gains {name.strip()}={value.strip()}: allowed a number"
                ) from None
            if not math.isfinite(parsed):
                raise ValueError(f"--gains {name.strip()}={value.strip()}: allowed a finite number")
        out.append((name.strip(), parsed))
    return tuple(out)


def loop_settings(args: argparse.Namespace, *, period_s: float) -> dict[str, Any]:
    """RunSettings keyword arguments from the flags; ValueError names the flag and its range."""
    gains = parse_gains(args.gains)
    config = controller_config(args.controller or "adaptive-admittance")
    try:
        with_gains(config, **dict(gains))
    except ConfigError as exc:
        allowed = ", ".join(gain_names(config))
        raise ValueError(f"--gains: {exc} (the gains of this controller: {allowed})") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--gains: {exc}") from None
    out: dict[str, Any] = {"controller": args.controller, "gains": gains}
    for dest, (flag, lo, hi, unit, open_lo, field) in HAND_RANGES.items():
        value = getattr(args, dest)
        if value is not None:
            ok = math.isfinite(value) and (lo < value if open_lo else lo <= value) and value <= hi
            if not ok:
                low = f"> {lo:g}" if open_lo else f"{lo:g}"
                raise ValueError(f"{flag}={value}: allowed {low}..{hi:g} {unit}")
        out[field] = value
    delay = args.sensor_delay_ms
    period_ms = period_s * 1e3
    ticks = delay / period_ms if math.isfinite(delay) else math.nan
    if not (0.0 <= delay <= MAX_SENSOR_DELAY_MS and abs(ticks - round(ticks)) < 1e-6):
        raise ValueError(
            f"--sensor-delay-ms={delay}: allowed 0..{MAX_SENSOR_DELAY_MS:g} ms in whole "
            f"{period_ms:g} ms ticks"
        )
    if delay and args.transport != "plant":
        raise ValueError(
            f"--sensor-delay-ms={delay}: allowed only with --transport plant (the simulated "
            "sensor; a real link has its own delay)"
        )
    out["sensor_delay_ms"] = delay
    return out


def loop_argv(args: argparse.Namespace) -> list[str]:
    """The same knobs as flags for a child `cs8c-client run` (teach-demo passes them on)."""
    argv: list[str] = []
    if args.controller is not None:
        argv += ["--controller", args.controller]
    if args.gains:
        argv += ["--gains", args.gains]
    for dest, (flag, *_rest) in HAND_RANGES.items():
        if getattr(args, dest) is not None:
            argv += [flag, repr(getattr(args, dest))]
    if args.sensor_delay_ms:
        argv += ["--sensor-delay-ms", repr(args.sensor_delay_ms)]
    return argv
