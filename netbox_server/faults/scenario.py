"""A fault scenario file (``netbox-server --faults FILE``): a seed and a list of faults.

    seed = 7                 # default seed of every fault below (else the box's --seed)

    [[fault]]
    kind = "rdt_drop"        # see netbox_server/faults/spec.py for the kinds and fields
    at = 1.0                 # s after the box started
    duration = 2.0           # s
    rate = 0.05

    [[fault]]
    kind = "reboot"
    at = 5.0
    down = 0.5

Every bad value raises ConfigError naming it as ``fault[N].field`` (N from 1, in file order)
and what it allows.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from netbox_server.config import ConfigError
from netbox_server.faults.spec import Fault, fault_from_table

__all__ = ["FaultScenario", "load_fault_scenario", "scenario_from_mapping"]


@dataclass(frozen=True, slots=True)
class FaultScenario:
    """The faults of a scenario file, in file order; seed None: the box's seed."""

    faults: tuple[Fault, ...]
    seed: int | None = None


def scenario_from_mapping(data: Mapping[str, Any]) -> FaultScenario:
    """A scenario from a parsed TOML document (or the same shape in JSON)."""
    unknown = sorted(set(data) - {"seed", "fault"})
    if unknown:
        raise ConfigError(unknown[0], repr(data[unknown[0]]), "seed or [[fault]] tables")
    seed = data.get("seed")
    if seed is not None and (
        not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed < 2**63
    ):
        raise ConfigError("seed", repr(seed), f"an integer 0..{2**63 - 1}")
    tables = data.get("fault", [])
    if not isinstance(tables, list):
        raise ConfigError("fault", repr(tables), "an array of tables ([[fault]])")
    faults = []
    for n, table in enumerate(tables, start=1):
        try:
            faults.append(fault_from_table(table))
        except ConfigError as e:
            raise ConfigError(f"fault[{n}].{e.field}", e.value, e.allowed) from None
    return FaultScenario(tuple(faults), seed)


def load_fault_scenario(path: str | Path) -> FaultScenario:
    """Read a scenario file; ConfigError for an unreadable file, bad TOML or a bad value."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except OSError as e:
        raise ConfigError("faults", p, f"a readable file ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("faults", p, f"a TOML file ({e})") from None
    try:
        return scenario_from_mapping(data)
    except ConfigError as e:
        raise ConfigError(f"{p}: {e.field}", e.value, e.allowed) from None
