"""Configuration of the adaptive admittance controller (frozen, validated dataclasses, SI).

The law and the reasoning behind the defaults are in cs8c_client/control/admittance.py (loop
algebra) and cs8c_client/control/stability_monitor.py (online adaptation). Axis order is the
wrench/twist order [x, y, z, rx, ry, rz] of the tool frame T.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from cs8c_client.control.config import (
    AxisMask,
    ConfigError,
    DeadBandConfig,
    LowPassConfig,
    SaturationConfig,
    StopConfig,
    _check_finite,
    _zero_wrench,
)


def _check_range(name: str, value: float, lo: float, hi: float, unit: str) -> None:
    _check_finite(name, value)
    if not lo <= value <= hi:
        raise ConfigError(name, value, f"{lo:g}..{hi:g} ({unit})")


@dataclass(frozen=True, slots=True)
class VirtualDynamicsConfig:
    """The rendered dynamics, per translation axis (rotation alike, with J and B):

        M v' + D v + D_hf (v - w) = F,      w' = 2π f_hf (v - w)

    i.e. a mass M, a damper D to ground, and a damper D_hf that acts only on velocity changes
    faster than f_hf (w is v low-passed at f_hf): it damps the hand-spring mode without asking
    for force at a steady speed (see admittance.py).

    mass_kg: virtual mass M, kg (0.5..50); damping_nspm: base virtual damping D, N·s/m
    (0.5..2000); hf_damping_nspm: D_hf, N·s/m (0..2000); hf_corner_hz: f_hf, Hz (0.1..50);
    inertia_kgm2: virtual inertia J, kg·m² (0.001..5); rot_damping_nmspr: base rotational
    damping B, N·m·s/rad (0.01..200); rot_hf_damping_nmspr: B_hf, N·m·s/rad (0..200);
    release_tau_s: inside the dead band the twist also decays with this time constant, s
    (0.005..5), so a released handle stops the arm. It starts at once if the tool is slower
    than release_speed_mps (m/s, 0..1, on the speed low-passed at hf_corner_hz; rotation: the
    same at a 0.1 m lever, rad/s), else only after release_hold_s (s, 0..1) inside the dead
    band: wherever the operator's pull turns into a brake the force passes through the dead
    band for a few ticks at speed, and a velocity step there accelerates the tool and the hand
    behind the sensor, a jolt that the sensor reads and the loop answers (see admittance.py).
    The monitor raises D (and B in proportion) and M (and J in proportion) above these bases and
    brings them back.
    brake_damping_nspm: D_b, damping added to the translation while the operator's force
    opposes the motion (they mean to slow down), N·s/m (0..2000, 0 = off); brake_power_w: the
    opposing power F·v at which all of D_b applies, W (1e-4..10); brake_tau_s: time constant of
    the brake's level, s (0.004..2), so the damping follows the intent, not each tick's sign.
    """

    mass_kg: float = 1.5
    damping_nspm: float = 10.0
    hf_damping_nspm: float = 0.0
    hf_corner_hz: float = 2.0
    inertia_kgm2: float = 0.01
    rot_damping_nmspr: float = 0.25
    rot_hf_damping_nmspr: float = 2.0
    release_tau_s: float = 0.05
    release_speed_mps: float = 0.04
    release_hold_s: float = 0.12
    brake_damping_nspm: float = 150.0
    brake_power_w: float = 0.02
    brake_tau_s: float = 0.15

    def __post_init__(self) -> None:
        _check_range("VirtualDynamicsConfig.mass_kg", self.mass_kg, 0.5, 50.0, "kg")
        _check_range("VirtualDynamicsConfig.damping_nspm", self.damping_nspm, 0.5, 2000.0, "N·s/m")
        _check_range(
            "VirtualDynamicsConfig.hf_damping_nspm", self.hf_damping_nspm, 0.0, 2000.0, "N·s/m"
        )
        _check_range("VirtualDynamicsConfig.hf_corner_hz", self.hf_corner_hz, 0.1, 50.0, "Hz")
        _check_range(
            "VirtualDynamicsConfig.rot_hf_damping_nmspr",
            self.rot_hf_damping_nmspr,
            0.0,
            200.0,
            "N·m·s/rad",
        )
        _check_range("VirtualDynamicsConfig.release_tau_s", self.release_tau_s, 0.005, 5.0, "s")
        _check_range(
            "VirtualDynamicsConfig.release_speed_mps", self.release_speed_mps, 0.0, 1.0, "m/s"
        )
        _check_range("VirtualDynamicsConfig.release_hold_s", self.release_hold_s, 0.0, 1.0, "s")
        _check_range(
            "VirtualDynamicsConfig.brake_damping_nspm",
            self.brake_damping_nspm,
            0.0,
            2000.0,
            "N·s/m",
        )
        _check_range("VirtualDynamicsConfig.brake_power_w", self.brake_power_w, 1e-4, 10.0, "W")
        _check_range("VirtualDynamicsConfig.brake_tau_s", self.brake_tau_s, 0.004, 2.0, "s")
        _check_range("VirtualDynamicsConfig.inertia_kgm2", self.inertia_kgm2, 0.001, 5.0, "kg·m²")
        _check_range(
            "VirtualDynamicsConfig.rot_damping_nmspr",
            self.rot_damping_nmspr,
            0.01,
            200.0,
            "N·m·s/rad",
        )


@dataclass(frozen=True, slots=True)
class MonitorConfig:
    """Online stability monitor (see stability_monitor.py for the index and the law).

    enabled: adapt (True) or only measure (False).
    slow_band_hz: (lo, hi) band of a loop oscillation, Hz (0.5 <= lo < hi <= 60).
    fast_cutoff_hz: above this is chatter, Hz (hi of slow_band..120).
    energy_tau_s: averaging time of the band energies, s (0.01..2).
    power_tau_s: averaging time of the slow band's port power, s (0.05..5): several periods of
        the band's lowest frequency, so the sign is that of the net flow, not of a half cycle.
    slow_threshold_n / fast_threshold_n: band RMS force above which the loop is taken to
        oscillate, N (0.01..20).
    slow_unconditional: above this many slow thresholds the slow band counts whatever the sign
        of its port power (1..1000; 1000: never), see stability_monitor.py.
    slow_ringing: above this many slow thresholds a slow band at a positive port power still
        holds off the recovery (1..1000; 1000: never), see stability_monitor.py.
    passive_fraction: a slow band ringing above ``slow_ringing`` thresholds counts as fed by
        the person only while the port takes in at least this fraction of the band's apparent
        power (F_rms · v_rms); below it the ringing is the loop's own and adds damping (0..1;
        0: the sign of the power alone), see stability_monitor.py.
    damping_rate: virtual damping added per second per N of slow-band RMS above the threshold,
        N·s/m per N·s (0..1e5); mass_rate: virtual mass added likewise for the fast band, kg per
        N·s (0..1e4).
    max_damping_nspm / max_mass_kg: ceilings of the adapted values (>= the bases).
    hold_s: how long the index must stay below half its threshold before recovery starts, s
        (0..30); recover_tau_s: time constant of the return to the base values, s (0.05..120).
    transient_tau_s: averaging time of the fast band's short energy, s (0.002..energy_tau_s);
    transient_ratio: the fast band adds mass only while its short energy is at least this
        fraction of its energy over ``energy_tau_s`` (0..1; 0: always), i.e. while the band is
        not dying away on its own (an impact), see stability_monitor.py.
    """

    enabled: bool = True
    slow_band_hz: tuple[float, float] = (2.0, 10.0)
    fast_cutoff_hz: float = 15.0
    energy_tau_s: float = 0.04
    power_tau_s: float = 0.3
    slow_threshold_n: float = 0.35
    slow_unconditional: float = 4.0
    slow_ringing: float = 2.0
    passive_fraction: float = 0.3
    fast_threshold_n: float = 0.3
    damping_rate: float = 400.0
    mass_rate: float = 15.0
    max_damping_nspm: float = 100.0
    max_mass_kg: float = 12.0
    hold_s: float = 0.3
    recover_tau_s: float = 1.0
    transient_tau_s: float = 0.01
    transient_ratio: float = 0.5

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ConfigError("MonitorConfig.enabled", self.enabled, "true or false")
        if len(self.slow_band_hz) != 2:
            raise ConfigError("MonitorConfig.slow_band_hz", self.slow_band_hz, "(lo, hi) in Hz")
        lo, hi = self.slow_band_hz
        _check_range("MonitorConfig.slow_band_hz[0]", lo, 0.5, 60.0, "Hz")
        _check_range("MonitorConfig.slow_band_hz[1]", hi, lo, 60.0, "Hz")
        if hi <= lo:
            raise ConfigError("MonitorConfig.slow_band_hz", self.slow_band_hz, "lo < hi (Hz)")
        _check_range("MonitorConfig.fast_cutoff_hz", self.fast_cutoff_hz, hi, 120.0, "Hz")
        _check_range("MonitorConfig.energy_tau_s", self.energy_tau_s, 0.01, 2.0, "s")
        _check_range("MonitorConfig.power_tau_s", self.power_tau_s, 0.05, 5.0, "s")
        _check_range("MonitorConfig.slow_threshold_n", self.slow_threshold_n, 0.01, 20.0, "N")
        _check_range("MonitorConfig.fast_threshold_n", self.fast_threshold_n, 0.01, 20.0, "N")
        _check_range("MonitorConfig.slow_unconditional", self.slow_unconditional, 1.0, 1000.0, "")
        _check_range("MonitorConfig.slow_ringing", self.slow_ringing, 1.0, 1000.0, "")
        _check_range("MonitorConfig.passive_fraction", self.passive_fraction, 0.0, 1.0, "")
        _check_range("MonitorConfig.damping_rate", self.damping_rate, 0.0, 1e5, "N·s/m per N·s")
        _check_range("MonitorConfig.mass_rate", self.mass_rate, 0.0, 1e4, "kg per N·s")
        _check_range("MonitorConfig.max_damping_nspm", self.max_damping_nspm, 0.5, 5000.0, "N·s/m")
        _check_range("MonitorConfig.max_mass_kg", self.max_mass_kg, 0.5, 100.0, "kg")
        _check_range("MonitorConfig.hold_s", self.hold_s, 0.0, 30.0, "s")
        _check_range("MonitorConfig.recover_tau_s", self.recover_tau_s, 0.05, 120.0, "s")
        _check_range(
            "MonitorConfig.transient_tau_s", self.transient_tau_s, 0.002, self.energy_tau_s, "s"
        )
        _check_range("MonitorConfig.transient_ratio", self.transient_ratio, 0.0, 1.0, "")


@dataclass(frozen=True, slots=True)
class AdmittanceConfig:
    """Everything the admittance controller needs, apart from the sensor-to-tool pose.

    The filter, dead band, saturation, stop limits, axes and desired wrench mean what they mean
    for the paper's PI (config.ComplianceConfig), so the cell treats both alike.
    """

    low_pass: LowPassConfig = field(default_factory=lambda: LowPassConfig(cutoff_hz=10.0))
    dead_band: DeadBandConfig = field(default_factory=DeadBandConfig)
    dynamics: VirtualDynamicsConfig = field(default_factory=VirtualDynamicsConfig)
    monitor: MonitorConfig = field(default_factory=MonitorConfig)
    saturation: SaturationConfig = field(default_factory=SaturationConfig)
    stop: StopConfig = field(default_factory=StopConfig)
    axes: AxisMask = field(default_factory=AxisMask)
    desired_w_T: tuple[float, ...] = field(default_factory=_zero_wrench)

    def __post_init__(self) -> None:
        if len(self.desired_w_T) != 6:
            raise ConfigError("AdmittanceConfig.desired_w_T", self.desired_w_T, "6 numbers")
        for i, v in enumerate(self.desired_w_T):
            _check_finite(f"AdmittanceConfig.desired_w_T[{i}]", v)
            limit = self.stop.force_limit_n if i < 3 else self.stop.torque_limit_nm
            if abs(v) >= limit:
                raise ConfigError(
                    f"AdmittanceConfig.desired_w_T[{i}]", v, f"|value| < {limit} (stop limit)"
                )
        if not self.axes.as_array().any():
            raise ConfigError("AdmittanceConfig.axes", self.axes, "at least one free axis")
        m = self.monitor
        if m.max_damping_nspm < self.dynamics.damping_nspm:
            raise ConfigError(
                "MonitorConfig.max_damping_nspm",
                m.max_damping_nspm,
                f">= VirtualDynamicsConfig.damping_nspm ({self.dynamics.damping_nspm:g} N·s/m)",
            )
        if m.max_mass_kg < self.dynamics.mass_kg:
            raise ConfigError(
                "MonitorConfig.max_mass_kg",
                m.max_mass_kg,
                f">= VirtualDynamicsConfig.mass_kg ({self.dynamics.mass_kg:g} kg)",
            )
