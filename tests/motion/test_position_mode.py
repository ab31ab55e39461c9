"""Position mode: movej/movel queue, profiles, blending, waitEndMove, resetMotion, rejections."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cs8c_client.motion import (
    Blend,
    Cs8cMotion,
    JointLimitError,
    MDesc,
    MotionConfig,
    MotionQueueFull,
    StraightLineError,
    UnreachableError,
)
from cs8c_client.motion.val3_units import Val3Trsf
from sim.kinematics import Tx90Kinematics

DT = 0.004
FloatArray = np.ndarray


def _run(m: Cs8cMotion, t: float, max_ticks: int = 5000) -> tuple[float, list[FloatArray]]:
    """Tick until end_of_moves(); returns the time and the commanded joints of each tick."""
    qs = [m.herej()]
    for _ in range(max_ticks):
        if m.end_of_moves():
            return t, qs
        q, _ = m.tick(t, DT)
        qs.append(q)
        t += DT
    raise AssertionError("moves did not finish")


def _tcp(kin: Tx90Kinematics, qs: list[FloatArray]) -> FloatArray:
    return np.array([kin.fk(q)[:3, 3] for q in qs])


def _shifted(T: FloatArray, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> FloatArray:
    out = T.copy()
    out[:3, 3] += [dx, dy, dz]
    return out


def test_movej_furthest_joint_sets_time_at_vel_percent(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    dq = np.radians([60.0, -20.0, 30.0, 90.0, -40.0, 20.0])
    vel = 50.0
    m.movej(kin.q_home + dq, MDesc(vel=vel))
    t, qs = _run(m, 0.0)
    q = np.array(qs)
    qd = np.diff(q, axis=0) / DT
    ratio = np.abs(qd).max(axis=0) / kin.qd_nominal
    limiting = int(np.argmax(np.abs(dq) / kin.qd_nominal))
    assert ratio[limiting] == pytest.approx(vel / 100.0, rel=1e-3)
    assert np.all(ratio <= vel / 100.0 + 1e-9)
    # Synchronised: every joint is at the same fraction of its travel at every tick.
    frac = (q - kin.q_home) / dq
    assert np.allclose(frac, frac[:, :1], atol=1e-9)
    # Duration of the sin² profile: L/v + v/a + v/d for the limiting joint (cruise reached).
    v = vel / 100.0 * kin.qd_nominal[limiting]
    a = kin.qd_nominal[limiting] / MotionConfig().accel_time_s
    expected = abs(dq[limiting]) / v + v / a + v / a
    assert t == pytest.approx(expected, abs=DT)
    assert m.herej() == pytest.approx(kin.q_home + dq, abs=1e-12)


def test_movel_straight_and_tvel(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    T1 = _shifted(T0, -0.10, 0.12, 0.05)
    T1[:3, :3] = T1[:3, :3] @ Val3Trsf(rz=30.0).to_matrix()[:3, :3]
    m.movel(T1, MDesc(tvel=120.0))
    _, qs = _run(m, 0.0)
    p = _tcp(kin, qs)
    d = p - T0[:3, 3]
    L = T1[:3, 3] - T0[:3, 3]
    along = d @ L / (L @ L)
    perp = d - np.outer(along, L)
    assert np.max(np.linalg.norm(perp, axis=1)) < 0.01e-3
    assert np.all(np.diff(along) >= -1e-12) and along[-1] == pytest.approx(1.0)
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / DT
    assert speed.max() <= 0.120 + 1e-6
    assert speed.max() > 0.119  # it does cruise at tvel
    assert np.abs(m.here() - T1).max() < 1e-9
    # Orientation interpolated: the rotation angle grows with the same fraction as position.
    ang = [
        np.degrees(np.arccos(np.clip((np.trace(T0[:3, :3].T @ kin.fk(q)[:3, :3]) - 1) / 2, -1, 1)))
        for q in qs
    ]
    assert np.allclose(np.array(ang) / 30.0, along, atol=1e-4)


def test_movel_respects_rvel(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    T1 = T0.copy()
    T1[:3, :3] = T0[:3, :3] @ Val3Trsf(rz=45.0).to_matrix()[:3, :3]
    m.movel(T1, MDesc(rvel=30.0))
    t, qs = _run(m, 0.0)
    assert t > 1.5  # 45° at ≤ 30 °/s
    R = [kin.fk(q)[:3, :3] for q in qs]
    rates = [
        np.degrees(np.arccos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1))) / DT
        for a, b in itertools.pairwise(R)
    ]
    assert max(rates) <= 30.0 + 1e-3


def test_unreachable_movel_rejected_before_motion(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    with pytest.raises(StraightLineError, match="out of reach"):
        m.movel(_shifted(T0, 1.5, 0.0, 0.0))  # 1.5 m further: beyond the 1 m reach
    with pytest.raises(UnreachableError):
        m.movej(_shifted(T0, 1.5, 0.0, 0.0))
    with pytest.raises(JointLimitError, match="joint_2"):
        m.movej(kin.q_home + np.array([0.0, 3.0, 0.0, 0.0, 0.0, 0.0]))
    # Nothing was queued and nothing moves.
    assert m.end_of_moves()
    for i in range(10):
        m.tick(i * DT, DT)
    assert m.herej() == pytest.approx(kin.q_home, abs=0.0)


def test_movel_through_the_base_axis_rejected(kin: Tx90Kinematics) -> None:
    # Mirroring the tool across the J1 axis: J3 runs out of range or the shoulder flips.
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    T1 = T0.copy()
    T1[0, 3] = -T0[0, 3]
    with pytest.raises((StraightLineError, JointLimitError)):
        m.movel(T1)
    assert m.end_of_moves()


def test_movel_needing_wrist_flip_rejected(kin: Tx90Kinematics) -> None:
    q_a = kin.q_home.copy()
    q_a[4] = 0.3
    q_b = q_a.copy()
    q_b[4] = -0.3  # same arm, other wrist configuration
    m = Cs8cMotion(kin, q_a)
    with pytest.raises(StraightLineError, match=r"configuration change|singularity"):
        m.movel(kin.fk(q_b))
    m.movej(q_b)  # a joint move may change configuration
    _run(m, 0.0)
    assert m.herej() == pytest.approx(q_b, abs=1e-12)


def test_queue_full(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home, MotionConfig(queue_size=3))
    T0 = m.here()
    for i in range(3):
        m.movel(_shifted(T0, 0.01 * (i + 1)))
    assert m.queue_free() == 0
    with pytest.raises(MotionQueueFull):
        m.movel(_shifted(T0, 0.05))
    _t, _ = _run(m, 0.0)
    assert m.queue_free() == 3
    assert m.here()[0, 3] == pytest.approx(T0[0, 3] + 0.03, abs=1e-9)


def test_blend_off_stops_at_every_target(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    corner = _shifted(T0, 0.1)
    m.movel(corner, MDesc(tvel=200.0))
    m.movel(_shifted(corner, dy=0.1), MDesc(tvel=200.0))
    _, qs = _run(m, 0.0)
    p = _tcp(kin, qs)
    # Passes through the corner at rest (the stop falls between two 4 ms ticks).
    k = int(np.argmin(np.linalg.norm(p - corner[:3, 3], axis=1)))
    assert np.linalg.norm(p[k] - corner[:3, 3]) < 1e-6
    assert np.linalg.norm(p[k + 1] - p[k]) / DT < 1e-3


def test_blend_joint_leave_and_reach(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    corner = _shifted(T0, 0.1)
    end = _shifted(corner, dy=0.1)
    md = MDesc(tvel=200.0, blend=Blend.JOINT, leave=20.0, reach=20.0)
    m.movel(corner, md)
    m.movel(end, MDesc(tvel=200.0))
    _, qs = _run(m, 0.0)
    p = _tcp(kin, qs)
    c = corner[:3, 3]
    # Does not pass through the target, and does not stop there.
    d_corner = np.linalg.norm(p - c, axis=1)
    assert d_corner.min() > 1e-3
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / DT
    k = int(np.argmin(d_corner))
    assert speed[k - 1] > 0.05
    # Off the nominal polyline only between 20 mm before and 20 mm after the corner.
    dev_first = np.abs(p[:, 1] - c[1])  # distance from the first segment's line (y = y0)
    dev_second = np.abs(p[:, 0] - c[0])  # distance from the second segment's line (x = xc)
    on_nominal = (dev_first < 1e-6) | (dev_second < 1e-6)
    off = ~on_nominal
    assert np.any(off)
    before = c[0] - p[off, 0]  # how far before the corner along the first segment
    after = p[off, 1] - c[1]  # how far along the second segment
    assert np.all((before <= 0.020 + 1e-6) & (after <= 0.020 + 1e-6))
    assert before.max() > 0.015  # the blend does use the leave distance
    assert np.linalg.norm(p[-1] - end[:3, 3]) < 1e-9


def test_blend_holds_at_leave_point_until_next_move(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    corner = _shifted(T0, 0.1)
    m.movel(corner, MDesc(blend=Blend.JOINT, leave=30.0, reach=30.0))
    t = 0.0
    for _ in range(1000):
        m.tick(t, DT)
        t += DT
    # Held at the leave point: 30 mm before the target, at rest, and not finished.
    assert m.here()[0, 3] == pytest.approx(corner[0, 3] - 0.030, abs=1e-7)
    assert not m.end_of_moves()
    assert np.all(m.joint_speed_cmd() == 0.0)
    m.movel(_shifted(corner, dy=0.05))
    t, qs = _run(m, t)
    p = _tcp(kin, qs)
    assert np.linalg.norm(p - corner[:3, 3], axis=1).min() > 1e-3  # blended, from rest


def test_wait_end_move_cancels_last_blend(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    corner = _shifted(T0, 0.1)
    m.movel(corner, MDesc(blend=Blend.JOINT, leave=30.0, reach=30.0))
    m.wait_end_move()
    _t, _ = _run(m, 0.0)
    assert np.abs(m.here() - corner).max() < 1e-9
    assert m.end_of_moves()


def test_wait_end_move_while_holding_at_leave(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    corner = _shifted(m.here(), 0.1)
    m.movel(corner, MDesc(blend=Blend.JOINT, leave=30.0))
    t = 0.0
    for _ in range(500):
        m.tick(t, DT)
        t += DT
    assert not m.end_of_moves()
    m.wait_end_move()
    _run(m, t)
    assert np.abs(m.here() - corner).max() < 1e-9


def test_reset_motion_stops_on_path_and_flushes(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    T0 = m.here()
    m.movel(_shifted(T0, -0.2), MDesc(tvel=200.0))
    m.movel(_shifted(T0, -0.2, 0.1))
    m.movel(_shifted(T0, 0.0, 0.1))
    t = 0.0
    for _ in range(100):  # 0.4 s: mid first segment, at speed
        m.tick(t, DT)
        t += DT
    m.reset_motion()
    assert m.queue_free() >= MotionConfig().queue_size - 1  # queued moves cancelled at once
    t, qs = _run(m, t)
    p = _tcp(kin, qs)
    # Stopped on the first segment's line, short of its end; the others never ran.
    assert np.max(np.abs(p[:, 1] - T0[1, 3])) < 1e-8
    assert T0[0, 3] - 0.2 < m.here()[0, 3] < T0[0, 3]
    m.tick(t, DT)
    t += DT
    assert np.all(m.joint_speed_cmd() == 0.0)
    # Afterwards the queue works again from the stop point.
    m.movej(kin.q_home)
    _run(m, t)
    assert m.herej() == pytest.approx(kin.q_home, abs=1e-12)


def test_reset_motion_with_connection_move(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    m.movel(_shifted(m.here(), -0.2), MDesc(tvel=200.0))
    t = 0.0
    for _ in range(60):
        m.tick(t, DT)
        t += DT
    m.reset_motion(kin.q_home)
    _run(m, t)
    assert m.herej() == pytest.approx(kin.q_home, abs=1e-9)


def test_is_settled_needs_measured_joints(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    m.movej(kin.q_home + 0.01)
    t, _ = _run(m, 0.0)
    assert not m.is_settled()
    for i in range(20):
        m.observe(t + i * DT, m.herej() + 1e-5)
    assert m.is_settled()
    m.observe(t + 1.0, m.herej() + 0.1)
    assert not m.is_settled()


def test_val3_unit_entry_points(kin: Tx90Kinematics) -> None:
    m = Cs8cMotion(kin, kin.q_home)
    p = m.here_point()
    target = Val3Trsf(p.x + 50.0, p.y, p.z, p.rx, p.ry, p.rz)
    m.movel_point(target)
    _run(m, 0.0)
    assert m.here_point().x == pytest.approx(p.x + 50.0, abs=1e-6)
    m.movej_deg(np.degrees(kin.q_home).tolist())
    _run(m, 0.0)
    assert m.herej_deg() == pytest.approx(np.degrees(kin.q_home), abs=1e-9)


def test_after_a_skipped_tick_the_speed_command_is_the_plans(kin: Tx90Kinematics) -> None:
    """A late tick (the sync task skipped a cycle) commands q at now + period; the mean speed
    it sends is over the time since the last set-point (two periods), not q / one period: that
    was twice the plan's speed, which the drive feeds forward (a jolt at each late replay tick)."""
    T0 = kin.fk(kin.q_home)
    m = Cs8cMotion(kin, kin.q_home)
    m.movel(_shifted(T0, dy=0.1), MDesc(tvel=50.0))  # 2 s at 50 mm/s
    t = 0.0
    for _ in range(200):  # well into the constant-speed part
        q_prev, qd = m.tick(t, DT)
        t += DT
    assert np.abs(qd).max() > 0.01  # moving
    t += DT  # the deadline at t is skipped
    q, qd_late = m.tick(t, DT)
    np.testing.assert_allclose(qd_late, (q - q_prev) / (2 * DT))
    np.testing.assert_allclose(qd_late, qd, rtol=0.02)  # the plan's speed, about
    _, qd_next = m.tick(t + DT, DT)
    np.testing.assert_allclose(qd_next, qd, rtol=0.02)
