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


async def _planned_arm(ticks: int) -> tuple[MujocoArm, float]:
    """Position mode along a planned joint line q(t) = q0 + QD t (a replay's movel, say): each
    write is the plan's set-point one period ahead of its tick."""
    arm = MujocoArm(Plant(control_period=PERIOD))
    arm.set_command_mode(CommandMode.POSITION)
    q0 = arm.read(0.0).q_setpoint
    now = 0.0
    for _ in range(ticks):
        await arm.write(now, q0 + (now + PERIOD) * QD, QD)
        now += PERIOD
    arm.q0 = q0  # type: ignore[attr-defined]
    return arm, now


@pytest.mark.parametrize("skipped", [1, 3])
async def test_a_skipped_cycle_in_position_mode_stays_on_the_plan(skipped: int) -> None:
    """The missed periods came before the late tick's command: the drive goes on along the last
    set-point over them, and the new one (the plan a period after the late tick) takes the last
    step. Taking the new set-point first ran the set-point (skipped + 1) periods ahead in one
    step and then past the plan, and the next tick pulled it back: a speed spike and a back
    swing at each late tick (the wall-clock replay's corner spikes, 250-500 mm/s)."""
    late, now = await _planned_arm(100)
    q0 = late.q0  # type: ignore[attr-defined]
    assert late.extra_steps == 0
    now += skipped * PERIOD  # the late arm's tick came `skipped` periods late
    # the late tick reads the arm where it is: it went on along the plan while nobody wrote
    assert np.allclose(late.read(now).q_setpoint, q0 + now * QD, atol=1e-9)
    speeds = []
    for _ in range(5):
        before = late.plant.q_setpoint
        await late.write(now, q0 + (now + PERIOD) * QD, QD)
        after = late.plant.q_setpoint
        speeds.append(np.abs(after - before).max())
        now += PERIOD
        # on the plan at every tick: where the plan is at the plant's time
        assert np.allclose(after, q0 + late.plant.time * QD, atol=1e-9)
    assert late.extra_steps == skipped
    planned = np.abs(QD).max() * PERIOD
    assert speeds == pytest.approx([planned] * 5, rel=1e-6)  # each period at the plan's pace
