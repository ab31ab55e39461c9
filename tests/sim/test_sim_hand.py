"""The operator's hand: its mass on the tool side of the sensor, carried by the person; its
spring-damper at the physics rate; stiffening with force and at corners; visual steering."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.drive_feedforward import DriveFeedForward
from sim.hand import GripActivation, HandImpedance
from sim.hand_body import HAND_BODY, model_with_hand
from sim.kinematics import DEFAULT_MODEL_PATH, Tx90Kinematics
from sim.min_jerk import Hold, Line, Segment, TimedPath
from sim.operator import VirtualOperator, paper_task
from sim.plant import Plant
from sim.steering import SteeringParams, VisualSteering

KIN = Tx90Kinematics.from_model_file()


def _holding_operator(
    mass: float, *, stiffness: float = 300.0, damping: float = 10.0
) -> VirtualOperator:
    """A hand that grips at once and holds the home pose (no tremor, no steering, no stiffening)."""
    tip = KIN.fk(KIN.q_home, "tool_tip")[:3, 3]
    grip = KIN.fk(KIN.q_home, "grip")[:3, 3]
    return VirtualOperator(
        TimedPath((Segment((Hold((float(tip[0]), float(tip[1]), float(tip[2]))),), 100.0),)),
        grip_offset_B=grip - tip,
        impedance=HandImpedance(
            stiffness=stiffness, damping=damping, mass=mass, force_stiffening=0.0,
            max_cocontraction=1.0,
        ),
        tremor_amplitude=0.0,
        steering=SteeringParams(gain=0.0),
    )  # fmt: skip


def test_the_hand_body_leaves_the_robot_model_and_pinocchio_alone() -> None:
    plain = mujoco.MjModel.from_xml_path(str(DEFAULT_MODEL_PATH))
    with_hand = model_with_hand(DEFAULT_MODEL_PATH)
    assert with_hand.nq == plain.nq == KIN.nq  # welded: no new joint
    assert with_hand.body(HAND_BODY).mass[0] == 0.0  # massless until the hand grips
    hand = with_hand.body(HAND_BODY)
    assert with_hand.body_parentid[hand.id] == with_hand.body("tool").id
    np.testing.assert_allclose(hand.pos, plain.site("grip").pos)
    # the MJCF Pinocchio reads is unchanged: it has no hand
    assert "hand" not in [KIN.model.frames[i].name for i in range(len(KIN.model.frames))]


def test_the_person_carries_the_hand_the_sensor_and_the_drives_do_not() -> None:
    plant = Plant(operator=_holding_operator(2.0))
    bare = Plant()
    for _ in range(round(0.5 / plant.control_period)):
        plant.step()
        bare.step()
    # at rest with the hand on the handle: the sensor reads the tool's weight only
    np.testing.assert_allclose(plant.sensor_wrench_S(), bare.sensor_wrench_S(), atol=0.02)
    assert plant.model.body(HAND_BODY).mass[0] == pytest.approx(2.0)
    # the drives' feed-forward was declared when the plant was built: sensor + tool, no hand
    ff = plant._feed_forward
    assert plant.model.body(HAND_BODY).id not in ff.payload_bodies
    assert 1.0 < ff.payload_mass < 1.2
    # (declared with the hand's mass on, it would carry it: the declaration is what counts)
    assert DriveFeedForward(plant.model).payload_mass == pytest.approx(ff.payload_mass + 2.0)


def test_the_sensor_feels_the_hands_inertia() -> None:
    """Shake the tool sideways in velocity mode: with a 2 kg hand the inertial force the sensor
    reads grows by about (m_tool + m_hand) / m_tool."""

    def peak_force(mass: float) -> float:
        op = _holding_operator(mass, stiffness=1.0, damping=0.0) if mass > 0 else None
        plant = Plant(operator=op)
        plant.set_mode("velocity")
        w0 = plant.sensor_wrench_S()
        peak = 0.0
        for k in range(200):
            v_T = np.array(
                [0.05 * math.sin(2 * math.pi * 4.0 * k * plant.control_period)] + [0] * 5
            )
            plant.command(None, np.linalg.solve(KIN.jacobian(plant.q, "tool_tip"), v_T))
            plant.step()
            peak = max(peak, abs(float(plant.sensor_wrench_S()[0] - w0[0])))
        return peak

    bare, heavy = peak_force(0.0), peak_force(2.0)
    ratio = heavy / bare
    assert 2.5 < ratio < 3.6  # (0.97 + 2.0) / 0.97 = 3.1


def test_the_person_moves_their_own_arm_the_sensor_reads_no_inertia_of_it() -> None:
    """The command carries m_h a_int (inertia_feedforward): with the tool moving exactly as the
    person means (a 50 mm minimum-jerk move in 0.5 s, the arm in velocity mode along the intent)
    the sensor reads the tool's inertia and hardly any of the 2 kg hand's; without it, m_h a
    more."""
    tip = KIN.fk(KIN.q_home, "tool_tip")[:3, 3]
    grip = KIN.fk(KIN.q_home, "grip")[:3, 3]
    start = (float(tip[0]), float(tip[1]), float(tip[2]))
    end = (start[0], start[1] + 0.05, start[2])
    path = TimedPath((
        Segment((Hold(start),), 0.3),
        Segment((Line(start=start, end=end),), 0.5),
        Segment((Hold(end),), 0.5),
    ))  # fmt: skip

    def peak_force(share: float | None) -> float:
        op = None if share is None else VirtualOperator(
            path,
            grip_offset_B=grip - tip,
            impedance=HandImpedance(
                stiffness=300.0, damping=10.0, mass=2.0, force_stiffening=0.0,
                max_cocontraction=1.0, inertia_feedforward=share or 0.0,
            ),
            tremor_amplitude=0.0,
            steering=SteeringParams(gain=0.0),
        )  # fmt: skip
        plant = Plant(operator=op)
        plant.set_mode("velocity")
        w0 = plant.sensor_wrench_S().copy()
        peak = 0.0
        for _ in range(round(1.3 / plant.control_period)):
            t = plant.time + plant.control_period / 2
            v_int = path.sample(t)[1]
            twist = np.concatenate([v_int, np.zeros(3)])
            plant.command(None, np.linalg.solve(KIN.jacobian(plant.q, "tool_tip", "world"), twist))
            plant.step()
            peak = max(peak, float(np.linalg.norm(plant.sensor_wrench_S()[:3] - w0[:3])))
        return peak

    # min-jerk peak acceleration 5.77 L / T² = 1.15 m/s²: ~2.3 N of the hand's inertia on top
    # of the tool's own (~1.1 N, the 0.97 kg beyond the sensor, read with or without a hand)
    tool = peak_force(None)
    without, with_ff = peak_force(0.0), peak_force(1.0)
    assert without > tool + 1.5
    assert with_ff < tool + 0.3


def test_the_spring_damper_acts_at_every_physics_step() -> None:
    op = _holding_operator(1.0, stiffness=2000.0)
    plant = Plant(operator=op)
    calls: list[float] = []
    real_apply = op.apply

    def spy(model, data, t):  # type: ignore[no-untyped-def]
        calls.append(t)
        return real_apply(model, data, t)

    op.apply = spy  # type: ignore[method-assign]
    plant.step()
    assert len(calls) == plant.substeps
    np.testing.assert_allclose(np.diff(calls), plant.control_period / plant.substeps)


def test_grip_stiffens_with_force_and_at_corners_within_the_cap() -> None:
    p = HandImpedance(stiffness=300.0, damping=10.0, force_stiffening=0.03, max_cocontraction=4.0)
    act = GripActivation(p)
    for _ in range(200):
        act.advance(0.004, 10.0, 0.0)
    assert act.stiffness == pytest.approx(300.0 * 1.3, rel=1e-3)  # (1 + 0.03 · 10 N)
    for _ in range(500):
        act.advance(0.004, 10.0, 1.0)
    assert act.stiffness == pytest.approx(1200.0, rel=1e-3)  # capped at 4x
    assert act.damping == pytest.approx(10.0 * 2.0, rel=1e-3)  # D0 sqrt(K/K0)
    stiff = GripActivation(HandImpedance(stiffness=5000.0, max_stiffness=5000.0))
    for _ in range(500):
        stiff.advance(0.004, 20.0, 1.0)
    assert stiff.stiffness == 5000.0


def _pull_force_B(along_share: float) -> np.ndarray:
    """The hand force (N, frame B) 0.6 s into a co-contracted pull: the intent runs along +y at
    20 mm/s from the tip of the held arm (plant in its position hold), the grip offset 2 mm
    across (+x)."""
    tip = KIN.fk(KIN.q_home, "tool_tip")[:3, 3]
    grip = KIN.fk(KIN.q_home, "grip")[:3, 3]
    start = (float(tip[0]), float(tip[1]), float(tip[2]))
    op = VirtualOperator(
        TimedPath((Segment((Line(start=start, end=(start[0], start[1] + 0.02, start[2])),), 1.0),)),
        grip_offset_B=grip - tip + np.array([0.002, 0.0, 0.0]),
        impedance=HandImpedance(
            stiffness=300.0, damping=10.0, mass=0.0, force_stiffening=0.0,
            max_cocontraction=4.0, cocontraction_along=along_share,
        ),
        tremor_amplitude=0.0,
        steering=SteeringParams(gain=0.0),
        cocontraction_windows=((0.0, 10.0),),
    )  # fmt: skip
    plant = Plant(operator=op)
    for _ in range(round(0.6 / plant.control_period)):
        plant.step()
    return op.last_force_B.copy()


def test_co_contraction_stiffens_the_hand_across_its_motion_not_along_it() -> None:
    """Selective impedance (Burdet et al. 2001): against the stylus leaving the line, not
    against the tool trailing along it. Isotropic, a soft grip's corner lag had its pull raised
    4x at once: a yank over the corner."""
    f = _pull_force_B(0.0)
    iso = _pull_force_B(1.0)
    # across: 2 mm at 4 x 300 N/m, both ways
    assert f[0] == pytest.approx(2.4, rel=0.15)
    assert iso[0] == pytest.approx(f[0], rel=0.05)
    # along: the pull to the min-jerk intent 13 mm ahead at the relaxed 300 N/m (~4.2 N with
    # the damper), not at 4x it (16.8 N)
    assert f[1] == pytest.approx(4.2, rel=0.1)
    assert iso[1] > 3.5 * f[1]


def test_paper_task_co_contracts_at_the_four_corners() -> None:
    op = paper_task(KIN)
    assert len(op.cocontraction_windows) == 4
    tl = op.timeline
    assert tl is not None
    for a, b in op.cocontraction_windows:
        assert tl.trace_start < a < b <= tl.trace_end
    assert op.cocontraction(tl.trace_start) == 0.0
    assert op.cocontraction(op.cocontraction_windows[0][1]) == 1.0


def test_steering_corrects_across_the_path_not_along_it() -> None:
    s = VisualSteering(SteeringParams(gain=2.0, delay_s=0.1, leak_tau_s=100.0))
    moving_x = np.array([0.05, 0.0, 0.0])
    for _ in range(250):  # 1 s: the tool 3 mm behind (along x) and 1 mm off (along y)
        u = s.advance(0.004, np.array([0.003, 0.001, 0.0]), np.zeros(3), moving_x)
    assert abs(u[0]) < 1e-12  # behind schedule on the right line: no correction
    assert u[1] == pytest.approx(2.0 * 0.001 * 0.9, rel=0.02)  # ∫ gain·e after the delay
    assert u[2] == 0.0  # the height is the arm's: not steered by default


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"stiffness": 0.0}, "stiffness=0.0: allowed 0 < value"),
        ({"damping": -1.0}, "damping=-1.0: allowed 0 <="),
        ({"mass": 3.5}, r"mass=3.5: allowed 0 <= .. 3 kg"),
        ({"max_force": 0.0}, "max_force=0.0"),
        ({"force_stiffening": 2.0}, "force_stiffening=2.0"),
        ({"max_cocontraction": 6.0}, r"max_cocontraction=6.0: allowed 1 <= .. 5"),
        ({"max_stiffness": 100.0}, r"max_stiffness=100.0: allowed 300 <="),
        ({"activation_tau_s": 0.0}, "activation_tau_s=0.0"),
        ({"inertia_feedforward": 1.5}, r"inertia_feedforward=1.5: allowed 0 <= .. 1"),
        ({"cocontraction_along": -0.1}, r"cocontraction_along=-0.1: allowed 0 <= .. 1"),
    ],
)
def test_hand_parameters_name_their_field_and_range(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        HandImpedance(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"gain": -1.0}, "gain=-1.0: allowed 0..20"),
        ({"lead_s": 2.0}, "lead_s=2.0: allowed 0..1"),
        ({"delay_s": 1.0}, "delay_s=1.0: allowed 0..0.5"),
        ({"leak_tau_s": 0.0}, "leak_tau_s=0.0"),
        ({"max_offset_m": 1.0}, "max_offset_m=1.0"),
        ({"axes": (True, True)}, "axes="),
    ],
)
def test_steering_parameters_name_their_field_and_range(
    kwargs: dict[str, object], field: str
) -> None:
    with pytest.raises(ValueError, match=field):
        SteeringParams(**kwargs)  # type: ignore[arg-type]
