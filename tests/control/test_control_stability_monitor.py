"""The online stability monitor: it sees injected chatter and an unstable stiff grip, makes the
admittance heavier without a jump in the commanded velocity, and recovers afterwards; a person's
tremor against a stiff grip (the person feeds that energy) is left alone."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

import numpy as np

from cs8c_client.control import (
    AdmittanceConfig,
    AdmittanceController,
    AxisMask,
    MonitorConfig,
    VirtualDynamicsConfig,
    WrenchSample,
)

T = 0.004


def _controller(monitor: bool = True, damping: float = 10.0) -> AdmittanceController:
    """The admittance with the monitor alone adapting it (no deceleration brake)."""
    cfg = AdmittanceConfig(
        dynamics=VirtualDynamicsConfig(damping_nspm=damping, brake_damping_nspm=0.0),
        monitor=MonitorConfig(enabled=monitor),
        axes=AxisMask.xy(),
    )
    return AdmittanceController(cfg, T_S_T=np.eye(4))


def _sample(fx: float) -> WrenchSample:
    return WrenchSample(w_S=np.array([fx, 0.0, 0.0, 0.0, 0.0, 0.0]))


def test_injected_chatter_adds_mass_smoothly_and_recovers() -> None:
    ctrl = _controller()
    base_mass = ctrl.monitor.mass
    v, mass = [], []
    forces = []
    for k in range(round(8.0 / T)):
        t = k * T
        f = 3.0 + (2.0 * math.sin(2 * math.pi * 70.0 * t) if 1.0 <= t < 2.0 else 0.0)
        forces.append(f)
        v.append(float(ctrl.update(t, T, _sample(f)).v_T[0]))
        mass.append(ctrl.monitor.mass)
    mass_a = np.array(mass)
    t = np.arange(len(mass)) * T
    assert mass_a[t < 1.0].max() == base_mass  # nothing before the chatter
    assert mass_a[(t >= 1.0) & (t < 2.0)].max() > 2.0 * base_mass  # detected: heavier
    assert ctrl.monitor.triggers > 0
    assert mass_a[-1] < base_mass * 1.05  # recovered within 6 s of quiet
    # never an abrupt stop: every velocity step is what the base mass alone allows, or less
    dv = np.abs(np.diff(v))
    assert dv.max() <= T * max(abs(x) for x in forces) / base_mass * 1.05
    assert min(v[round(1.0 / T) :]) > 0.0  # the arm kept following the pull throughout


def _stiff_grip(
    ctrl: AdmittanceController,
    seconds: float,
    *,
    k_grip: float = 3000.0,
    delay_ticks: int = 2,
    tremor_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Toy loop: a grip spring to a target 2 mm ahead (with an 8 Hz tremor of ``tremor_m``), read
    `delay_ticks` late; the tool follows the command one tick later (an ideal velocity servo)."""
    x = 0.0
    pipe: deque[float] = deque()
    xs, damping = [], []
    for k in range(round(seconds / T)):
        target = 0.002 + tremor_m * math.sin(2 * math.pi * 8.0 * k * T)
        pipe.append(k_grip * (target - x))
        f = pipe.popleft() if len(pipe) > delay_ticks else 0.0
        x += float(ctrl.update(k * T, T, _sample(f)).v_T[0]) * T
        xs.append(x)
        damping.append(ctrl.monitor.damping)
    return np.array(xs), np.array(damping)


def test_an_unstable_stiff_grip_is_damped_by_the_monitor() -> None:
    # Without the monitor the loop (D 10 against 3000 N/m and 8 ms of delay plus a tick) grows
    # into a limit cycle (bounded by the dead band and the saturation).
    xs, _ = _stiff_grip(_controller(monitor=False), 2.0)
    late = np.abs(xs[-100:] - 0.002).max()
    assert late > 5e-4
    xs, damping = _stiff_grip(_controller(monitor=True), 4.0)
    assert damping.max() > 50.0  # raised towards K·τ
    assert np.abs(xs[-100:] - 0.002).max() < 2e-4  # settled near the grip's target


def test_tremor_against_a_stiff_stable_grip_does_not_add_damping() -> None:
    # A stable loop (enough damping for the stiff grip), the person's 8 Hz tremor (0.3 mm):
    # more force in the slow band than the threshold, but the person feeds it: the port takes
    # energy in.
    ctrl = _controller(monitor=True, damping=90.0)
    _, damping = _stiff_grip(ctrl, 4.0, delay_ticks=1, tremor_m=3e-4)
    assert ctrl.monitor.slow_rms > ctrl.config.monitor.slow_threshold_n
    assert damping.max() == 90.0


def test_a_disabled_monitor_still_measures() -> None:
    ctrl = _controller(monitor=False)
    for k in range(500):
        ctrl.update(k * T, T, _sample(3.0 + 2.0 * math.sin(2 * math.pi * 70.0 * k * T)))
    assert ctrl.monitor.fast_rms > 0.5  # 1.4 N RMS at 70 Hz through the 25 Hz high-pass
    assert ctrl.monitor.mass == ctrl.config.dynamics.mass_kg


def test_reset_keeps_the_adaptation_and_restarts_the_filters() -> None:
    ctrl = _controller()
    for k in range(500):
        ctrl.update(k * T, T, _sample(3.0 + 2.0 * math.sin(2 * math.pi * 70.0 * k * T)))
    adapted = ctrl.monitor.mass
    ctrl.reset()
    assert ctrl.monitor.mass == adapted
    assert ctrl.monitor.fast_rms == 0.0
    # a force step right after the reset (a new bias) is not taken for chatter
    ctrl.update(2.0, T, _sample(9.0))
    assert ctrl.monitor.fast_rms == 0.0


def test_the_monitor_config_replace_is_validated() -> None:
    cfg = AdmittanceConfig()
    assert replace(cfg.monitor, hold_s=0.5).hold_s == 0.5


def _fed_oscillation(amplitude_n: float, **monitor: float) -> float:
    """The monitor alone, fed a 6 Hz force of ``amplitude_n`` with the commanded velocity in
    phase (the port takes energy in: by its sign the person feeds it) for 2 s; the damping."""
    from cs8c_client.control.stability_monitor import StabilityMonitor

    mon = StabilityMonitor(MonitorConfig(**monitor), base_damping=10.0, base_mass=1.5)
    for k in range(round(2.0 / T)):
        s = math.sin(2 * math.pi * 6.0 * k * T)
        mon.update(T, (amplitude_n * s, 0.0, 0.0), (0.01 * s, 0.0, 0.0))
    assert mon.slow_power > 0.0
    return mon.damping


def test_a_large_slow_oscillation_is_damped_whatever_the_sign_of_its_power() -> None:
    """The power's sign comes from the commanded velocity and the force as it arrives; with the
    sensor's delay a stiff grip's mode can grow at a positive reading (K 5000 / D 2 / +4 ms on
    the stability map). Past slow_unconditional thresholds (RMS over power_tau_s) it counts."""
    assert _fed_oscillation(5.0) > 50.0  # ~2.3 N RMS in the band > 4 x 0.35 N
    assert _fed_oscillation(5.0, slow_unconditional=1000.0) == 10.0  # the sign check alone
    assert _fed_oscillation(1.5) == 10.0  # tremor-sized (~0.7 N RMS): the person's


def _impact_mass(**monitor: float) -> float:
    """The monitor alone, fed a steady 3 N pull that an impact of the stylus on the wall
    interrupts once (a spike of 9 N in one 4 ms sample, then a 40 Hz ring decaying in ~20 ms:
    the shape of the stability map's wall bounces); the most mass it adds (kg)."""
    from cs8c_client.control.stability_monitor import StabilityMonitor

    mon = StabilityMonitor(MonitorConfig(**monitor), base_damping=10.0, base_mass=1.5)
    most = 0.0
    for k in range(round(1.0 / T)):
        t = k * T - 0.5
        hit = 9.0 if k == round(0.5 / T) else 0.0
        ring = -2.0 * math.exp(-t / 0.02) * math.cos(2 * math.pi * 40.0 * t) if t > 0 else 0.0
        mon.update(T, (3.0 + hit + ring, 0.0, 0.0), (0.05, 0.0, 0.0))
        most = max(most, mon.mass - 1.5)
    return most


def test_an_impact_that_dies_away_by_itself_adds_little_mass() -> None:
    """A loop oscillation is sustained or growing; an impact decays on its own. Made heavier for
    every bounce, a soft grip's slow mode got slower and less damped (K 100 / D 2 / 3 kg / +4 ms
    on the stability map: 6 kg after one bounce, then the stylus drifted into the wall)."""
    assert _impact_mass(transient_ratio=0.0) > 1.0  # every tick above the threshold: 1.07 kg
    assert _impact_mass() < 0.6  # only while the bounce itself lasts: 0.51 kg
    # a sustained chatter of the same band still adds mass at the full rate: see
    # test_injected_chatter_adds_mass_smoothly_and_recovers


def _damping_after_ringing(amplitude_n: float, **monitor: float) -> tuple[float, float]:
    """The monitor alone: 0.5 s of a 6 Hz oscillation the port feeds (force against the
    commanded velocity) raises the damping; then 3 s of a 6 Hz force of ``amplitude_n`` in phase
    with the velocity (the port takes energy in: the person's tremor exciting a lightly damped
    grip). The damping after the first half second and at the end (N·s/m)."""
    from cs8c_client.control.stability_monitor import StabilityMonitor

    mon = StabilityMonitor(MonitorConfig(**monitor), base_damping=10.0, base_mass=1.5)
    raised = 0.0
    for k in range(round(4.0 / T)):
        s = math.sin(2 * math.pi * 6.0 * k * T)
        if k * T < 0.5:
            mon.update(T, (2.0 * s, 0.0, 0.0), (-0.01 * s, 0.0, 0.0))
            raised = mon.damping
        else:
            mon.update(T, (amplitude_n * s, 0.0, 0.0), (0.01 * s, 0.0, 0.0))
    return raised, mon.damping


def test_damping_is_kept_while_a_passive_slow_band_still_rings_hard() -> None:
    """A stiff, lightly damped grip's mode excited by tremor takes energy in at the port; the
    damping that holds it must not relax while it still rings at ~1 N (K 2000 / D 2 / 0.5 kg /
    +8 ms on the stability map, seed 1: 1.1-1.6 N RMS through the final hold once it did)."""
    raised, end = _damping_after_ringing(2.2)  # ~1.0 N RMS in the band: 2.9 thresholds
    assert raised > 20.0
    assert end >= raised  # held, not relaxed (the first ticks still see the fed power's mean)
    _, relaxed = _damping_after_ringing(2.2, slow_ringing=1000.0)  # passive alone is quiet
    assert relaxed < 0.5 * (raised + 10.0)
    _, tremor = _damping_after_ringing(1.0)  # tremor-sized (~0.46 N RMS): relaxes as before
    assert tremor < 0.5 * (raised + 10.0)


def _damping_under_ringing(amplitude_n: float, lag_deg: float, **monitor: float) -> float:
    """The monitor alone: 2 s of a 6 Hz force of ``amplitude_n`` with the commanded velocity
    ``lag_deg`` behind it; the damping at the end (N·s/m, base 10)."""
    from cs8c_client.control.stability_monitor import StabilityMonitor

    mon = StabilityMonitor(MonitorConfig(**monitor), base_damping=10.0, base_mass=1.5)
    lag = math.radians(lag_deg)
    for k in range(round(2.0 / T)):
        phase = 2 * math.pi * 6.0 * k * T
        mon.update(
            T, (amplitude_n * math.sin(phase), 0.0, 0.0), (0.01 * math.sin(phase - lag), 0.0, 0.0)
        )
    return mon.damping


def test_a_hard_ringing_that_the_port_barely_takes_in_adds_damping() -> None:
    """A stiff grip's mode near its stability limit (K 5000 / D 10 / 1.5 kg / +8 ms on the
    stability map: 1.2-1.6 N RMS at ~4 Hz through the final hold, a sustained oscillation) has
    force and velocity nearly in quadrature: the port power is a small positive fraction of the
    band's apparent power, which read as the person's tremor feeding it. Ringing that hard with
    so little power taken in is the loop's own: it gets damping."""
    assert _damping_under_ringing(2.0, 80.0) > 30.0  # ~1.3 N RMS, cos 0.17
    assert _damping_under_ringing(2.0, 80.0, passive_fraction=0.0) == 10.0  # the sign alone
    assert _damping_under_ringing(2.0, 20.0) == 10.0  # clearly taken in: the person's
    assert _damping_under_ringing(0.8, 80.0) == 10.0  # tremor-sized (~0.5 N RMS): left alone


def test_a_new_mode_adopts_the_adapted_damping_within_its_bounds() -> None:
    from cs8c_client.control import ComplianceConfig, ComplianceController

    old, new = _controller(), _controller()
    old.monitor.damping, old.monitor.mass = 1e4, 6.0
    new.adopt_adaptation(old)
    assert new.monitor.damping == new.config.monitor.max_damping_nspm  # within its ceiling
    assert new.monitor.mass == new.config.dynamics.mass_kg  # the mass is not carried
    old.monitor.damping = 0.0
    new.adopt_adaptation(old)
    assert new.monitor.damping == new.config.dynamics.damping_nspm  # never below its base
    new.monitor.damping = 30.0
    new.adopt_adaptation(ComplianceController(ComplianceConfig(), T_S_T=np.eye(4)))
    assert new.monitor.damping == 30.0  # nothing to take from the paper's PI
