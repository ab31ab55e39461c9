"""On the wall clock the emulated arm steps its plant (and the pendant page is drawn) after the
tick, in the sync task's after-tick hook: the tick's compute is the controller's alone, the
plant has stepped before the next tick reads it, and on simulated time the tick still steps it
(a --fast run is unchanged)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cs8c_client.cli.wiring import RunSettings, build_cell
from cs8c_client.hardware.arm import CommandMode
from cs8c_client.hardware.mujoco_arm import MujocoArm
from sim.plant import Plant


async def test_a_deferred_write_steps_in_after_tick_and_a_read_never_sees_a_stale_plant() -> None:
    arm = MujocoArm(Plant(), step_after_tick=True)
    arm.set_command_mode(CommandMode.VELOCITY)
    qd = np.full(6, 0.05)
    q0 = arm.read(0.0).q
    await arm.write(0.0, q0, qd)
    assert arm.plant.time == 0.0  # the write only took the command
    await arm.after_tick()
    assert arm.plant.time == pytest.approx(0.004)
    await arm.write(0.004, q0, qd)
    state = arm.read(0.008)  # nobody ran after_tick: the read takes the pending step first
    assert arm.plant.time == pytest.approx(0.008)
    assert np.array_equal(state.q, arm.plant.q)
    await arm.after_tick()  # nothing left but the gauge send (no link here)
    assert arm.plant.time == pytest.approx(0.008)


@pytest.mark.parametrize("simulated", [False, True])
async def test_the_wiring_defers_the_plant_only_on_the_wall_clock(
    tmp_path: Path, simulated: bool
) -> None:
    runtime = await build_cell(
        RunSettings(
            record_dir=tmp_path, sensor="plant", simulated_time=simulated, keys="",
            max_seconds=0.2,
        )
    )  # fmt: skip
    try:
        arm = runtime.arm
        assert isinstance(arm, MujocoArm)
        assert arm.step_after_tick is (not simulated)
        assert (runtime.task.after_tick is not None) is (not simulated)
        snap = await runtime.run(0.2)
        assert arm.plant.time == pytest.approx(snap.ticks * 0.004 + 0.004 * arm.extra_steps)
        if simulated:
            assert snap.after_tick is None
        else:
            assert snap.after_tick is not None and snap.after_tick.count == snap.ticks
            assert snap.after_tick.p50 > 0.0
        # the pendant page is drawn either way (after the tick on the wall clock)
        assert runtime.cell.pendant_after_tick is (not simulated)
        assert runtime.pendant.screen[0].startswith("DIRECT TEACH")
    finally:
        await runtime.close()
