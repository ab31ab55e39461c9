"""Locked axes in the base frame: a twist with components on every axis moves only the free
ones (the motion layer alone, no plant)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cs8c_client.motion import MDesc, MotionConfig
from cs8c_client.motion.velocity_mode import VelocityMode
from sim.kinematics import Tx90Kinematics


@pytest.fixture(scope="module")
def kin() -> Tx90Kinematics:
    return Tx90Kinematics.from_model_file()


@pytest.mark.parametrize("frame", ["base", "tool"])
def test_locked_axes_hold_while_the_free_ones_move(kin: Tx90Kinematics, frame: str) -> None:
    locked = (False, False, True, False, True, True)  # x, y, rx free
    vm = VelocityMode(kin, MotionConfig(), MDesc(tvel=250.0, rvel=60.0), kin.q_home,
                      locked=locked, lock_frame=frame)  # fmt: skip
    T0 = vm.pose()
    # a twist in the tool frame with components on every axis
    for _ in range(250):
        vm.set_vel_cmd_si(np.array([0.03, -0.02, 0.04, 0.2, 0.15, -0.1]))
        vm.tick(0.004)
    T = vm.pose()
    if frame == "base":
        dp, dr = T[:3, 3] - T0[:3, 3], pin.log3(T[:3, :3] @ T0[:3, :3].T)
    else:
        dp, dr = T0[:3, :3].T @ (T[:3, 3] - T0[:3, 3]), pin.log3(T0[:3, :3].T @ T[:3, :3])
    assert abs(dp[2]) < 1e-5  # z held (m)
    assert abs(dr[1]) < 1e-4 and abs(dr[2]) < 1e-4  # ry, rz held (rad)
    assert abs(dp[0]) > 0.01 and abs(dr[0]) > 0.05  # x and rx moved


def test_lock_frame_is_validated(kin: Tx90Kinematics) -> None:
    with pytest.raises(ValueError, match="lock_frame"):
        VelocityMode(kin, MotionConfig(), MDesc(), kin.q_home, lock_frame="world")
