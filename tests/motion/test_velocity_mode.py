"""$velTool / $setVelCmd emulation on the real TX90 kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from cs8c_client.motion import Cs8cMotion, MDesc, MotionMode, MotionModeError
from sim.kinematics import Tx90Kinematics

DT = 0.004
LOCK_Z_ROT = (False, False, True, True, True, True)


def _run(m: Cs8cMotion, n: int, cmd: list[float] | None, t0: float = 0.0) -> float:
    t = t0
    for _ in range(n):
        if cmd is not None:
            m.set_vel_cmd(cmd)
        m.tick(t, DT)
        t += DT
    return t


def test_tool_twist_moves_tool_along_tool_axis(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    m.vel_tool(MDesc())
    T0 = m.here()
    _run(m, 250, [50.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # 1 s at 50 mm/s along tool x
    d_T = T0[:3, :3].T @ (m.here()[:3, 3] - T0[:3, 3])
    assert d_T[0] == pytest.approx(0.05, abs=0.003)  # minus the short acceleration ramp
    assert abs(d_T[1]) < 1e-4 and abs(d_T[2]) < 1e-4
    assert m.joint_speed_cmd() @ m.joint_speed_cmd() > 0.0


def test_watchdog_unrefreshed_command_drops_to_zero(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    m.vel_tool(MDesc())
    t = _run(m, 100, [0.0, 80.0, 0.0, 0.0, 0.0, 0.0])
    assert np.linalg.norm(m.joint_speed_cmd()) > 0.05
    # No refresh: the command is zero from the next tick on; the arm decelerates to rest.
    t = _run(m, 50, None, t)
    assert m.watchdog_drops == 1
    assert np.all(m.joint_speed_cmd() == 0.0)
    q_rest = m.herej()
    _run(m, 20, None, t)
    assert m.herej() == pytest.approx(q_rest, abs=0.0)


def test_watchdog_single_command_moves_one_tick_only(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    m.vel_tool(MDesc())
    m.set_vel_cmd([100.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    m.tick(0.0, DT)
    v1 = np.linalg.norm(m.joint_speed_cmd())
    m.tick(DT, DT)  # not refreshed: target is zero, the speed can only go down
    assert v1 > 0.0
    assert np.linalg.norm(m.joint_speed_cmd()) <= v1


def test_tvel_saturation_and_joint_speed_clamp(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    m.vel_tool(MDesc(tvel=30.0))
    T0 = m.here()
    _run(m, 250, [500.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert np.linalg.norm(m.here()[:3, 3] - T0[:3, 3]) <= 0.030 + 1e-9
    # vel 10 %: every joint within 10 % of nominal, direction kept (pure tool x motion).
    m2 = Cs8cMotion(kin, kin.q_home)
    m2.vel_tool(MDesc(vel=10.0))
    T0 = m2.here()
    t = 0.0
    for _ in range(200):
        m2.set_vel_cmd([0.0, 0.0, 0.0, 0.0, 0.0, 200.0])  # spin about tool z
        m2.tick(t, DT)
        t += DT
        assert np.all(np.abs(m2.joint_speed_cmd()) <= 0.1 * kin.qd_nominal + 1e-9)
    assert np.linalg.norm(m2.here()[:3, 3] - T0[:3, 3]) < 1e-4  # still a pure rotation


def test_range_margin_stops_joint_before_limit(kin: Tx90Kinematics) -> None:
    q = kin.q_home.copy()
    q[5] = kin.q_max[5] - np.radians(10.0)
    m = Cs8cMotion(kin, q)
    m.vel_tool(MDesc())
    _run(m, 1000, [0.0, 0.0, 0.0, 0.0, 0.0, 180.0])  # +wz tool spins joint 6 toward +limit
    q6 = m.herej()[5]
    assert q6 <= kin.q_max[5]
    assert q6 > kin.q_max[5] - np.radians(0.5)
    assert np.all(np.abs(m.joint_speed_cmd()) < 1e-3)


def test_near_singularity_stays_bounded(kin: Tx90Kinematics) -> None:
    q = kin.q_home.copy()
    q[4] = 1e-4  # wrist almost straight
    m = Cs8cMotion(kin, q)
    m.vel_tool(MDesc())
    t = 0.0
    for _ in range(100):
        m.set_vel_cmd([0.0, 0.0, 0.0, 30.0, 30.0, 0.0])
        m.tick(t, DT)
        t += DT
        assert np.all(np.abs(m.joint_speed_cmd()) <= kin.qd_nominal + 1e-9)
        assert np.all(np.isfinite(m.herej()))


def test_locked_z_over_14s_random_xy(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    m.vel_tool(MDesc(), locked=LOCK_Z_ROT)
    T0 = m.here()
    rng = np.random.default_rng(7)
    t = 0.0
    z_dev = rot_dev = 0.0
    v = np.zeros(2)
    for i in range(3500):  # 14 s at 4 ms
        if i % 25 == 0:
            v = rng.uniform(-120.0, 120.0, 2)
        # Noise on the locked axes too: they must be ignored.
        noise = rng.normal(0.0, 5.0, 4)
        m.set_vel_cmd([v[0], v[1], noise[0], noise[1], noise[2], noise[3]])
        m.tick(t, DT)
        t += DT
        T = m.here()
        z_dev = max(z_dev, abs(float(T[2, 3] - T0[2, 3])))
        rot_dev = max(rot_dev, float(np.abs(T[:3, :3] - T0[:3, :3]).max()))
    assert z_dev < 0.05e-3
    assert rot_dev < 1e-4
    assert np.linalg.norm(m.here()[:2, 3] - T0[:2, 3]) > 0.01  # it did move in XY


def test_mode_switching(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    with pytest.raises(MotionModeError):
        m.set_vel_cmd([0.0] * 6)
    m.vel_tool(MDesc())
    with pytest.raises(MotionModeError):
        m.movej(kin.q_home)
    t = _run(m, 50, [50.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    m.reset_motion()
    assert m.mode is MotionMode.STOPPING_VELOCITY
    m.movej(kin.q_home)  # may be queued while stopping; runs once at rest
    for _ in range(500):
        m.tick(t, DT)
        t += DT
        if m.end_of_moves():
            break
    assert m.mode.value == MotionMode.POSITION.value  # (mypy narrows the earlier check)
    assert m.herej() == pytest.approx(kin.q_home, abs=1e-9)


@pytest.mark.parametrize("skipped", [1, 3])
def test_a_skipped_tick_leaves_the_command_with_the_arm(kin: Tx90Kinematics, skipped: int) -> None:
    """A late tick (the sync task skipped cycles): the drive went on along its last set-point
    over the missed periods, and so does the command, so herej() (what the recording stores
    and the replay follows) stays with the arm. Integrated one period per tick, every skip left
    the command a period behind: on the wall clock, 70 overruns drifted a taught side 2.5 mm
    into the workpiece and the replay pressed the stylus on the wall at 90 N."""
    cmd = [50.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # mm/s along tool x, at a steady speed
    steady, late = Cs8cMotion(kin, kin.q_home), Cs8cMotion(kin, kin.q_home)
    for m in (steady, late):
        m.vel_tool(MDesc())
        _run(m, 250, cmd)
    t = 250 * DT
    _run(steady, skipped + 1, cmd, t0=t)  # every deadline ticks
    late.set_vel_cmd(cmd)
    late.tick(t + skipped * DT, DT)  # the first `skipped` deadlines did not
    # (to second order: the coast is straight in joint space, the ticks along the tool line)
    np.testing.assert_allclose(late.herej(), steady.herej(), rtol=0, atol=2e-5)
