"""A skipped cycle of the sync task (the wall clock was late): the emulated arm takes the missed
plant steps along the last set-point, at its speed, as a drive interpolating its reference
does, so the tool neither stops dead (a jolt the wrist sensor reads: it stopped the wall-clock
demo once, 39 N after a 9 ms stall at 140 mm/s) nor runs on for ever: after EXTRAPOLATE_S the
servo's watchdog stops it."""

from __future__ import annotations

import numpy as np
import pytest

from cs8c_client.hardware.arm import CommandMode
from cs8c_client.hardware.mujoco_arm import EXTRAPOLATE_S, MujocoArm
from sim.plant import Plant

PERIOD = 0.004
QD = np.array([0.3, 0.25, -0.2, 0.0, 0.2, 0.0])  # rad/s: ~0.1-0.2 m/s at the tool


async def _moving_arm() -> tuple[MujocoArm, float]:
    arm = MujocoArm(Plant(control_period=PERIOD))
    arm.set_command_mode(CommandMode.VELOCITY)
    now = 0.0
    for _ in range(100):  # 0.4 s at a steady speed
        q = arm.read(now).q_setpoint
        await arm.write(now, q + PERIOD * QD, QD)
        now += PERIOD
    return arm, now


def _sensor_force_n(arm: MujocoArm) -> float:
    return float(np.linalg.norm(arm.plant.sensor_wrench_S()[:3]))


@pytest.mark.parametrize("skipped", [1, 2, 5])
async def test_a_skipped_cycle_goes_on_at_the_set_point_speed(skipped: int) -> None:
    late, now = await _moving_arm()
    steady, _ = await _moving_arm()  # the same arm, its controller never late
    for k in range(skipped):
        q = steady.read(now + k * PERIOD).q_setpoint
        await steady.write(now + k * PERIOD, q + PERIOD * QD, QD)
    now += skipped * PERIOD  # the late arm's tick came `skipped` periods late
    for arm in (late, steady):
        q = arm.read(now).q_setpoint
        await arm.write(now, q + PERIOD * QD, QD)
    assert late.extra_steps == skipped and steady.extra_steps == 0
    a, b = late.read(now + PERIOD), steady.read(now + PERIOD)
    assert np.allclose(a.qd, b.qd, atol=1e-3)  # still moving as commanded, no slam
    assert np.allclose(a.tip_B, b.tip_B, atol=1e-5)
    assert abs(_sensor_force_n(late) - _sensor_force_n(steady)) < 0.1  # no jolt on the wrist


async def test_a_long_silence_is_left_to_the_servo_watchdog() -> None:
    arm, now = await _moving_arm()
    skipped = round(EXTRAPOLATE_S / PERIOD) + 25  # 0.1 s past the extrapolation
    now += skipped * PERIOD
    q = arm.read(now).q_setpoint
    arm.plant.command(None, QD)  # (the write below commands once more, after the steps)
    await arm.write(now, q + PERIOD * QD, QD)
    q_set = arm.plant.q_setpoint
    travelled = np.abs(q_set - q).max()
    assert travelled < np.abs(QD).max() * (EXTRAPOLATE_S + 3 * PERIOD)  # it did not run on
