"""The adaptive admittance: its discretisation, its behaviour on a sample stream, the registry."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from cs8c_client.control import (
    ADAPTIVE_ADMITTANCE,
    DEFAULT_CONTROLLER,
    PAPER_PI,
    AdmittanceConfig,
    AdmittanceController,
    AxisMask,
    ComplianceConfig,
    ComplianceController,
    ConfigError,
    DeadBandConfig,
    MonitorConfig,
    SaturationConfig,
    StopConfig,
    VirtualDynamicsConfig,
    WrenchSample,
    build_controller,
    controller_config,
    with_gains,
)
from cs8c_client.control.virtual_dynamics import discretize

T = 0.004


def _euler(mass: float, d: float, d_hf: float, w: float) -> tuple[float, float]:
    """One period of the continuous law from v = 0.1, w = 0.02 under F = 3 N (fine Euler)."""
    v, lp, f = 0.1, 0.02, 3.0
    dt = 1e-6
    for _ in range(round(T / dt)):
        dv = (f - d * v - d_hf * (v - lp)) / mass
        dlp = w * (v - lp)
        v += dv * dt
        lp += dlp * dt
    return v, lp


@pytest.mark.parametrize(
    ("mass", "d", "d_hf", "hz"),
    [(1.5, 10.0, 0.0, 2.0), (1.5, 4.0, 120.0, 2.0), (3.0, 80.0, 30.0, 5.0)],
)
def test_discretisation_is_the_exact_zero_order_hold_solution(
    mass: float, d: float, d_hf: float, hz: float
) -> None:
    p11, p12, p21, p22, g1, g2 = discretize(mass, d, d_hf, 2 * math.pi * hz, T)
    v, lp = _euler(mass, d, d_hf, 2 * math.pi * hz)
    assert p11 * 0.1 + p12 * 0.02 + g1 * 3.0 == pytest.approx(v, rel=1e-4)
    assert p21 * 0.1 + p22 * 0.02 + g2 * 3.0 == pytest.approx(lp, rel=1e-4)


def _cfg(**dyn: float) -> AdmittanceConfig:
    return AdmittanceConfig(
        dynamics=VirtualDynamicsConfig(**dyn),
        monitor=MonitorConfig(enabled=False),
        axes=AxisMask.xy(),
    )


def _pull(f_x: float) -> WrenchSample:
    return WrenchSample(w_S=np.array([f_x, 0.0, 0.0, 0.0, 0.0, 0.0]))


def _steady(ctrl: AdmittanceController, force_n: float, seconds: float = 6.0) -> float:
    v = 0.0
    for k in range(round(seconds / T)):  # many M/D time constants
        v = float(ctrl.update(k * T, T, _pull(force_n)).v_T[0])
    return v


def test_a_steady_pull_reaches_the_damper_speed_and_a_release_stops_the_arm() -> None:
    ctrl = AdmittanceController(_cfg(mass_kg=1.5, damping_nspm=10.0), T_S_T=np.eye(4))
    v = _steady(ctrl, 2.5)
    band = DeadBandConfig().force_n
    assert v == pytest.approx((2.5 - band) / 10.0, rel=1e-3)  # (F - th) / D
    speeds = []
    for k in range(150):
        speeds.append(float(ctrl.update(6.0 + k * T, T, _pull(0.0)).v_T[0]))
    assert all(b <= a for a, b in itertools.pairwise(speeds))  # no rebound
    assert speeds[-1] == 0.0  # a true stop within 0.6 s
    # at 0.2 m/s the release brake waits release_hold_s (0.12 s) of quiet: the mass-damper
    # alone over the hold, then v·τ_release; still well short of v·M/D = 30 mm
    dyn = ctrl.config.dynamics
    m_d = dyn.mass_kg / dyn.damping_nspm
    at_hold = v * math.exp(-dyn.release_hold_s / m_d)
    bound = (v - at_hold) * m_d + at_hold * dyn.release_tau_s
    coast = sum(speeds) * T
    assert coast < bound * 1.05 + 0.001
    assert coast < 0.75 * v * m_d


def _release(force_n: float, ticks: int, **dyn: float) -> tuple[float, list[float]]:
    """The speed of a steady pull of ``force_n`` and the twist over ``ticks`` after letting go."""
    ctrl = AdmittanceController(_cfg(brake_damping_nspm=0.0, **dyn), T_S_T=np.eye(4))
    v0 = _steady(ctrl, force_n)
    return v0, [float(ctrl.update(6.0 + k * T, T, _pull(0.0)).v_T[0]) for k in range(ticks)]


def test_a_slow_tool_released_stops_at_once() -> None:
    """Below release_speed_mps a force inside the dead band is a release from its first tick:
    bit for bit the release of release_hold_s = 0."""
    v0, default = _release(0.8, 100)  # (0.8 - 0.5) / 10 = 0.03 m/s
    assert v0 < VirtualDynamicsConfig().release_speed_mps
    _, at_once = _release(0.8, 100, release_hold_s=0.0)
    _, held = _release(0.8, 100, release_speed_mps=0.0)
    assert default == at_once
    assert default[-1] == 0.0
    assert sum(default) < 0.75 * sum(held)


def test_a_force_passing_through_the_dead_band_at_speed_is_not_a_release() -> None:
    """Where the operator's pull turns into a brake the force crosses the dead band in a few
    ticks; at speed the twist there is the mass-damper's alone (as with no release brake at
    all): a velocity step at speed is an acceleration of the tool and hand behind the sensor, a
    jolt the loop would answer. With release_hold_s = 0 (the behaviour before) it brakes."""
    ticks = round(VirtualDynamicsConfig().release_hold_s / T) - 1
    _, default = _release(2.5, ticks)
    _, never = _release(2.5, ticks, release_hold_s=1.0, release_speed_mps=0.0)
    _, at_once = _release(2.5, ticks, release_hold_s=0.0)
    assert default == never
    assert at_once[-1] < 0.75 * default[-1]


def test_a_tool_oscillating_in_place_is_a_release_at_once() -> None:
    """The release test reads the tool's speed low-passed at hf_corner_hz (the admittance's w):
    a tool swinging about one place (fast now, no mean motion: a stiff grip let go of while
    the loop still rings) is braked at once; the same speed with the mean motion of a pull
    is not. Read from the instantaneous speed, a ringing tool never got the brake: at K 5000 /
    D 10 / 3 kg / +12 ms on the stability map it drifted 1.35 mm after the release (0.01 now)."""
    out = {}
    for mean in (0.005, 0.06):  # m/s: swinging in place / moving on
        ctrl = AdmittanceController(_cfg(brake_damping_nspm=0.0), T_S_T=np.eye(4))
        ctrl.update(0.0, T, _pull(0.0))
        ctrl.state.v_T = np.array([0.06, 0.0, 0.0, 0.0, 0.0, 0.0])
        ctrl.state.w_T = np.array([mean, 0.0, 0.0, 0.0, 0.0, 0.0])
        out[mean] = float(ctrl.update(T, T, _pull(0.0)).v_T[0])
    release = math.exp(-T / VirtualDynamicsConfig().release_tau_s)
    assert out[0.005] < release * out[0.06] * 1.01  # braked (and pulled back by w a little)
    assert out[0.06] > 0.95 * 0.06  # the mass-damper alone


def test_the_brake_damps_a_deceleration_and_leaves_a_pull_alone() -> None:
    """The operator's force opposing the motion (F·v < 0) adds D_b (brake_damping_nspm): the
    tool slows down sooner than with the plain mass-damper; a pull along the motion is rendered
    bit for bit as without the brake."""
    braked = AdmittanceController(_cfg(), T_S_T=np.eye(4))
    plain = AdmittanceController(_cfg(brake_damping_nspm=0.0), T_S_T=np.eye(4))
    assert braked.config.dynamics.brake_damping_nspm > 0.0  # on by default
    pulls = [
        [float(c.update(k * T, T, _pull(2.5)).v_T[0]) for k in range(750)] for c in (braked, plain)
    ]
    assert pulls[0] == pulls[1]  # F·v > 0: no brake
    speeds = {}
    for name, ctrl in (("braked", braked), ("plain", plain)):
        v = [float(ctrl.update(3.0 + k * T, T, _pull(-1.5)).v_T[0]) for k in range(50)]
        speeds[name] = v
    # F·v < 0: D + D_b b instead of D (b follows its target within brake_tau_s): slower sooner
    moving = [(b, p) for b, p in zip(speeds["braked"], speeds["plain"], strict=True) if b > 0.0]
    assert all(b <= p for b, p in moving)
    assert speeds["braked"][10] < 0.85 * speeds["plain"][10]
    stop_braked = next(k for k, v in enumerate(speeds["braked"]) if v <= 0.0)
    stop_plain = next(k for k, v in enumerate(speeds["plain"]) if v <= 0.0)
    assert stop_braked < 0.7 * stop_plain  # then the pull back turns it, as the person means


def test_the_brake_keeps_the_port_passive() -> None:
    """Whatever the force does, the rendered mass never gives back more energy than the port put
    in: Σ F v T >= ½ M v² at every tick (from rest, with the brake switching on and off)."""
    ctrl = AdmittanceController(_cfg(), T_S_T=np.eye(4))
    rng = np.random.default_rng(3)
    band = DeadBandConfig().force_n
    work, v = 0.0, 0.0
    for k in range(2000):
        f = 4.0 * math.sin(2 * math.pi * 1.3 * k * T) + rng.normal(0.0, 1.0)
        v_next = float(ctrl.update(k * T, T, _pull(f)).v_T[0])
        e = math.copysign(max(abs(f) - band, 0.0), f)
        work += e * 0.5 * (v + v_next) * T  # the force the law saw, over the period
        v = v_next
        assert work >= 0.5 * 1.5 * v * v - 1e-6


def test_locked_axes_and_saturation() -> None:
    cfg = replace(_cfg(), saturation=SaturationConfig(tvel_mps=0.05))
    ctrl = AdmittanceController(cfg, T_S_T=np.eye(4))
    w = np.array([20.0, 20.0, 20.0, 1.0, 1.0, 1.0])
    for k in range(500):
        cmd = ctrl.update(k * T, T, WrenchSample(w_S=w))
    assert cmd.v_T[2:].tolist() == [0.0] * 4  # z and the rotations are locked
    assert float(np.linalg.norm(cmd.v_T[:3])) == pytest.approx(0.05)
    assert cmd.diagnostics.saturated_linear


def test_a_bad_sample_latches_a_stop_and_reset_clears_it() -> None:
    ctrl = AdmittanceController(_cfg(), T_S_T=np.eye(4))
    ctrl.update(0.0, T, _pull(5.0))
    cmd = ctrl.update(T, T, _pull(80.0))  # over the 50 N limit
    assert cmd.stopped and "force" in (cmd.stop_reason or "")
    assert ctrl.update(2 * T, T, _pull(1.0)).stopped  # latched
    ctrl.reset()
    assert not ctrl.update(3 * T, T, _pull(1.0)).stopped
    assert ctrl.stop is None


def test_the_interface_the_cell_uses_is_the_pis() -> None:
    for name in (PAPER_PI, ADAPTIVE_ADMITTANCE):
        ctrl = build_controller(
            name,
            T_S_T=np.eye(4),
            axes=AxisMask.xy(),
            saturation=SaturationConfig(tvel_mps=0.1),
            stop=StopConfig(force_limit_n=30.0),
        )
        assert ctrl.config.axes == AxisMask.xy()
        assert ctrl.config.saturation.tvel_mps == 0.1
        assert ctrl.config.stop.force_limit_n == 30.0
        assert ctrl.wrench_adjoint.shape == (6, 6)
        assert ctrl.stop is None
        cmd = ctrl.update(0.0, T, _pull(3.0))
        assert cmd.v_T.shape == (6,) and not cmd.stopped
        ctrl.reset()
        assert ctrl.state.ticks == 0


def test_registry_names_and_the_paper_pi_is_todays_cell_pi() -> None:
    assert DEFAULT_CONTROLLER == ADAPTIVE_ADMITTANCE
    base = ComplianceConfig()
    pi = replace(base.pi, kp_force=0.06, ki_force=0.09)  # the gains this cell always ran
    assert controller_config(PAPER_PI) == replace(base, pi=pi)
    pi = controller_config(PAPER_PI)
    assert isinstance(pi, ComplianceConfig)
    assert (pi.pi.kp_force, pi.pi.ki_force, pi.low_pass.cutoff_hz) == (0.06, 0.09, 10.0)
    ctrl = build_controller(
        PAPER_PI, T_S_T=np.eye(4), axes=AxisMask(), saturation=SaturationConfig(), stop=StopConfig()
    )
    assert isinstance(ctrl, ComplianceController)
    assert isinstance(
        build_controller(
            DEFAULT_CONTROLLER,
            T_S_T=np.eye(4),
            axes=AxisMask(),
            saturation=SaturationConfig(),
            stop=StopConfig(),
        ),
        AdmittanceController,
    )
    tuned = with_gains(controller_config(ADAPTIVE_ADMITTANCE), mass_kg=4.0, monitor=False)
    assert isinstance(tuned, AdmittanceConfig)
    assert tuned.dynamics.mass_kg == 4.0 and not tuned.monitor.enabled
    assert with_gains(pi, kp_force=0.02).pi.kp_force == 0.02  # type: ignore[union-attr]


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: controller_config("fast-pi"), "controller=fast-pi: allowed one of"),
        (lambda: with_gains(AdmittanceConfig(), mass=3.0), "gains.mass=3.0: allowed one of"),
        (lambda: with_gains(ComplianceConfig(), mass_kg=3.0), "gains.mass_kg"),
        (lambda: with_gains(AdmittanceConfig(), mass_kg=0.1), r"VirtualDynamicsConfig.mass_kg=0.1"),
        (lambda: VirtualDynamicsConfig(mass_kg=60.0), r"mass_kg=60.0: allowed 0.5..50 \(kg\)"),
        (lambda: VirtualDynamicsConfig(damping_nspm=0.0), r"damping_nspm=0.0: allowed 0.5..2000"),
        (lambda: VirtualDynamicsConfig(hf_damping_nspm=-1.0), r"hf_damping_nspm=-1.0: allowed"),
        (lambda: VirtualDynamicsConfig(hf_corner_hz=0.0), r"hf_corner_hz=0.0: allowed 0.1..50"),
        (lambda: VirtualDynamicsConfig(inertia_kgm2=9.0), r"inertia_kgm2=9.0: allowed"),
        (lambda: VirtualDynamicsConfig(rot_damping_nmspr=0.0), r"rot_damping_nmspr=0.0"),
        (lambda: VirtualDynamicsConfig(rot_hf_damping_nmspr=999.0), r"rot_hf_damping_nmspr="),
        (lambda: VirtualDynamicsConfig(release_tau_s=0.0), r"release_tau_s=0.0: allowed"),
        (lambda: VirtualDynamicsConfig(release_hold_s=2.0), r"release_hold_s=2.0: allowed 0..1"),
        (lambda: VirtualDynamicsConfig(release_speed_mps=-1.0), r"release_speed_mps=-1.0: all"),
        (lambda: with_gains(AdmittanceConfig(), release_hold_s=math.nan), r"release_hold_s=nan"),
        (lambda: MonitorConfig(slow_unconditional=0.5), r"slow_unconditional=0.5: allowed 1..1000"),
        (lambda: VirtualDynamicsConfig(brake_damping_nspm=-1.0), r"brake_damping_nspm=-1.0: al"),
        (lambda: VirtualDynamicsConfig(brake_power_w=0.0), r"brake_power_w=0.0: allowed 0.0001"),
        (lambda: VirtualDynamicsConfig(brake_tau_s=3.0), r"brake_tau_s=3.0: allowed 0.004..2"),
        (lambda: with_gains(AdmittanceConfig(), brake_tau_s=0.0), r"brake_tau_s=0.0: allowed"),
        (lambda: VirtualDynamicsConfig(mass_kg=math.nan), r"mass_kg=nan: allowed a finite"),
        (lambda: MonitorConfig(enabled=1), r"MonitorConfig.enabled=1: allowed true or false"),  # type: ignore[arg-type]
        (lambda: MonitorConfig(slow_band_hz=(5.0, 3.0)), r"slow_band_hz\[1\]=3.0: allowed 5..60"),
        (lambda: MonitorConfig(slow_band_hz=(3.0,)), r"slow_band_hz=\(3.0,\): allowed \(lo, hi\)"),  # type: ignore[arg-type]
        (lambda: MonitorConfig(fast_cutoff_hz=5.0), r"fast_cutoff_hz=5.0: allowed 10..120"),
        (lambda: MonitorConfig(energy_tau_s=5.0), r"energy_tau_s=5.0: allowed 0.01..2"),
        (lambda: MonitorConfig(power_tau_s=0.0), r"power_tau_s=0.0: allowed 0.05..5"),
        (lambda: MonitorConfig(slow_threshold_n=0.0), r"slow_threshold_n=0.0: allowed"),
        (lambda: MonitorConfig(fast_threshold_n=50.0), r"fast_threshold_n=50.0: allowed"),
        (lambda: MonitorConfig(damping_rate=-1.0), r"damping_rate=-1.0: allowed 0..100000"),
        (lambda: MonitorConfig(mass_rate=1e9), r"mass_rate=1000000000.0: allowed"),
        (lambda: MonitorConfig(max_damping_nspm=0.0), r"max_damping_nspm=0.0: allowed"),
        (lambda: MonitorConfig(max_mass_kg=0.0), r"max_mass_kg=0.0: allowed"),
        (lambda: MonitorConfig(hold_s=-1.0), r"hold_s=-1.0: allowed 0..30"),
        (lambda: MonitorConfig(recover_tau_s=0.0), r"recover_tau_s=0.0: allowed"),
        (lambda: MonitorConfig(transient_tau_s=0.1), r"transient_tau_s=0.1: allowed 0.002..0.04"),
        (lambda: MonitorConfig(transient_ratio=1.5), r"transient_ratio=1.5: allowed 0..1"),
        (lambda: MonitorConfig(slow_ringing=0.5), r"slow_ringing=0.5: allowed 1..1000"),
        (lambda: with_gains(AdmittanceConfig(), transient_ratio=-1), r"transient_ratio=-1: al"),
        (
            lambda: AdmittanceConfig(monitor=MonitorConfig(max_damping_nspm=5.0)),
            r"max_damping_nspm=5.0: allowed >= VirtualDynamicsConfig.damping_nspm",
        ),
        (
            lambda: AdmittanceConfig(monitor=MonitorConfig(max_mass_kg=1.0)),
            r"max_mass_kg=1.0: allowed >= VirtualDynamicsConfig.mass_kg",
        ),
        (
            lambda: AdmittanceConfig(axes=AxisMask(False, False, False, False, False, False)),
            r"AdmittanceConfig.axes=.*: allowed at least one free axis",
        ),
        (
            lambda: AdmittanceConfig(desired_w_T=(60.0, 0, 0, 0, 0, 0)),
            r"desired_w_T\[0\]=60.0: allowed \|value\| < 50.0",
        ),
    ],
)
def test_each_new_value_names_its_field_and_range(make: object, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        make()  # type: ignore[operator]


def test_bad_period_is_rejected() -> None:
    ctrl = AdmittanceController(_cfg(), T_S_T=np.eye(4))
    with pytest.raises(ValueError, match="period="):
        ctrl.update(0.0, 0.0, _pull(1.0))
