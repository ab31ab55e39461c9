"""The virtual operator's wrist: its rotational spring turns the tool back toward the intended
orientation, whatever the size and direction of the error."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim.plant import Plant
from sim.tilted_edge import tilted_edge_task
from sim.twisting_operator import WristImpedance


@pytest.mark.parametrize("angle_rad", [3e-7, 8e-7, 1e-3, 0.2])
def test_the_wrist_spring_turns_the_tool_back_by_the_error(angle_rad: float) -> None:
    """tau = K_r * level * log(R_int R^T), with no damping. A hand-written log once took the
    branch meant for angles near pi for errors of 1e-9..1e-6 rad (sin < 1e-6 there too) and
    returned the axis with an arbitrary sign: a wrist pushing the tool further off."""
    op = tilted_edge_task(wrist=WristImpedance(damping_nmsprad=0.0))
    plant = Plant(operator=op)
    while plant.time < 0.3:  # gripping from 0.2 s
        plant.step()
    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)  # kinematics and velocities of the current state
    R_tip = plant.site_pose_B("tool_tip")[:3, :3]
    for axis in np.vstack((np.eye(3), -np.eye(3))):
        error = angle_rad * axis
        R_int = pin.exp3(error) @ R_tip
        op.orientation = lambda p, v, R=R_int: (R, np.zeros(3))
        op.begin_period(m, d, plant.time, plant.control_period)
        op.apply(m, d, plant.time)
        k = op.wrist.stiffness_nmprad * op.stiffness / op.impedance.stiffness
        np.testing.assert_allclose(op.last_torque_B, k * error, rtol=1e-6, atol=1e-15)
