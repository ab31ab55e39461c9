"""Named controller configurations and the factory the cell builds its controllers with.

Names:
* ``paper-pi``: the paper's PI force controller exactly as this cell ran it before the stable
  loop (Kp 0.06 m/s per N, Ki 0.09 m/s per N·s, 10 Hz low-pass, 0.5 N dead band), kept so the
  paper's experiment can be reproduced; it chatters at 60-75 Hz (compliance.py, admittance.py);
* ``adaptive-admittance`` (the default): the mass-damper admittance with the online stability
  monitor (admittance.py, stability_monitor.py).

`with_gains` overrides a configuration's gains by flat names (``mass_kg=4``), each validated by
the configuration classes, so a bad value names its field and range.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import replace

import numpy.typing as npt

from cs8c_client.control.admittance import AdmittanceController
from cs8c_client.control.admittance_config import AdmittanceConfig
from cs8c_client.control.compliance import ComplianceController
from cs8c_client.control.config import (
    AxisMask,
    ComplianceConfig,
    ConfigError,
    SaturationConfig,
    StopConfig,
)

ControllerConfig = ComplianceConfig | AdmittanceConfig
Controller = ComplianceController | AdmittanceController

PAPER_PI = "paper-pi"
ADAPTIVE_ADMITTANCE = "adaptive-admittance"
DEFAULT_CONTROLLER = ADAPTIVE_ADMITTANCE


def paper_pi() -> ComplianceConfig:
    """The paper's PI with the gains this cell used (before the stable loop: Kp 0.06, Ki 0.09)."""
    base = ComplianceConfig()
    return replace(base, pi=replace(base.pi, kp_force=0.06, ki_force=0.09))


def adaptive_admittance() -> AdmittanceConfig:
    return AdmittanceConfig()


CONTROLLERS: Mapping[str, Callable[[], ControllerConfig]] = {
    PAPER_PI: paper_pi,
    ADAPTIVE_ADMITTANCE: adaptive_admittance,
}


def controller_config(name: str) -> ControllerConfig:
    """The named configuration; ConfigError naming the allowed names otherwise."""
    make = CONTROLLERS.get(name)
    if make is None:
        raise ConfigError("controller", name, "one of " + ", ".join(sorted(CONTROLLERS)))
    return make()


# Flat gain names -> (section, field) of each configuration class.
_PI_GAINS = {
    "kp_force": ("pi", "kp_force"),
    "ki_force": ("pi", "ki_force"),
    "kp_torque": ("pi", "kp_torque"),
    "ki_torque": ("pi", "ki_torque"),
    "cutoff_hz": ("low_pass", "cutoff_hz"),
    "dead_band_n": ("dead_band", "force_n"),
}
_ADMITTANCE_GAINS = {
    "mass_kg": ("dynamics", "mass_kg"),
    "damping_nspm": ("dynamics", "damping_nspm"),
    "hf_damping_nspm": ("dynamics", "hf_damping_nspm"),
    "hf_corner_hz": ("dynamics", "hf_corner_hz"),
    "release_tau_s": ("dynamics", "release_tau_s"),
    "release_speed_mps": ("dynamics", "release_speed_mps"),
    "release_hold_s": ("dynamics", "release_hold_s"),
    "brake_damping_nspm": ("dynamics", "brake_damping_nspm"),
    "brake_power_w": ("dynamics", "brake_power_w"),
    "brake_tau_s": ("dynamics", "brake_tau_s"),
    "inertia_kgm2": ("dynamics", "inertia_kgm2"),
    "rot_damping_nmspr": ("dynamics", "rot_damping_nmspr"),
    "cutoff_hz": ("low_pass", "cutoff_hz"),
    "dead_band_n": ("dead_band", "force_n"),
    "monitor": ("monitor", "enabled"),
    "max_damping_nspm": ("monitor", "max_damping_nspm"),
    "max_mass_kg": ("monitor", "max_mass_kg"),
    "slow_unconditional": ("monitor", "slow_unconditional"),
    "slow_ringing": ("monitor", "slow_ringing"),
    "passive_fraction": ("monitor", "passive_fraction"),
    "transient_ratio": ("monitor", "transient_ratio"),
}


def gain_names(config: ControllerConfig) -> tuple[str, ...]:
    """The flat gain names `with_gains` accepts for this configuration."""
    table = _PI_GAINS if isinstance(config, ComplianceConfig) else _ADMITTANCE_GAINS
    return tuple(sorted(table))


def with_gains(config: ControllerConfig, **gains: float | bool) -> ControllerConfig:
    """A copy of ``config`` with the named gains changed (each validated by its class)."""
    table = _PI_GAINS if isinstance(config, ComplianceConfig) else _ADMITTANCE_GAINS
    out: ControllerConfig = config
    for name, value in gains.items():
        where = table.get(name)
        if where is None:
            raise ConfigError(f"gains.{name}", value, "one of " + ", ".join(sorted(table)))
        section, attr = where
        part = getattr(out, section)
        out = replace(out, **{section: replace(part, **{attr: value})})
    return out


def build_controller(
    name_or_config: str | ControllerConfig,
    *,
    T_S_T: npt.ArrayLike,
    axes: AxisMask,
    saturation: SaturationConfig,
    stop: StopConfig,
) -> Controller:
    """The controller of one mode: the named (or given) configuration with this mode's axes,
    twist limits and stop limits."""
    cfg = controller_config(name_or_config) if isinstance(name_or_config, str) else name_or_config
    if isinstance(cfg, ComplianceConfig):
        return ComplianceController(
            replace(cfg, axes=axes, saturation=saturation, stop=stop), T_S_T=T_S_T
        )
    if isinstance(cfg, AdmittanceConfig):
        return AdmittanceController(
            replace(cfg, axes=axes, saturation=saturation, stop=stop), T_S_T=T_S_T
        )
    raise ConfigError("controller", type(cfg).__name__, "a name or a controller configuration")
