"""The whole application on simulated time: the paper's experiment, determinism, faults.

The sensor here is the plant's own gauges (PlantForceSensor): deterministic and fast. The same
application over real sockets is in test_cell_loopback.py.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cs8c_client.teach.modes import Mode
from cs8c_client.teach.recording import load_recording
from cs8c_client.telemetry.record import MODE_CODES
from tests.app.cell_harness import make_cell

pytestmark = pytest.mark.slow


async def test_paper_experiment_teaches_compresses_and_replays(tmp_path: Path) -> None:
    sim = await make_cell(tmp_path)
    snap = await sim.run(45.0)
    r = await sim.report(snap)
    assert r["failed"] is None, r["events"]
    assert r["protective_stops"] == 0
    # 14.04 s of TEACH sampled every 0.04 s, as in the paper.
    assert r["samples"] == 351
    kept = r["kept_points"]
    assert kept["0.5"] >= kept["1"] >= kept["2"] >= 4
    assert kept["0.5"] < 351 // 5
    for tol, err in r["max_dp_error_mm"].items():
        assert err < float(tol)
    # The arm followed the hand in XY and held Z (locked axis) and stopped after release.
    assert r["rms_lag_mm"] < 8.0
    assert r["z_dev_mm"] < 0.2
    assert r["drift_mm"] < 0.5
    assert r["peak_force_n"] < 15.0
    # Replay ran through every compressed point close to the compressed path.
    assert r["replay_points"] == kept["0.5"]
    assert r["replay_dev_mm"] < 0.5
    # Transitions in the paper's order, each logged with its cause.
    causes = [e.split("] ", 1)[1] for e in r["events"] if "->" in e]
    assert causes[:3] == [
        "WAIT -> WAIT: F1: zero the sensor",
        "WAIT -> TEACH: F2: start teaching",
        "TEACH -> REPLAY: F1: stop recording",
    ]
    assert causes[-1] == "WAIT -> QUIT: F8: quit"
    # The recording on disk is the one that was compressed, and the VAL3 export exists.
    rec = load_recording(tmp_path / "teach_001.csv")
    assert len(rec) == 351 and rec.torn_tail is None
    assert (tmp_path / "teach_001_compressed_val3.csv").is_file()


async def test_same_seed_gives_identical_runs(tmp_path: Path) -> None:
    keys = "0.1:F1,2.2:F2,6.0:F1"
    a = await make_cell(tmp_path / "a", keys=keys)
    b = await make_cell(tmp_path / "b", keys=keys)
    await a.run(7.0)
    await b.run(7.0)
    ta, tb = a.cell.trace.array(), b.cell.trace.array()
    assert ta.shape == tb.shape and ta.shape[0] > 1000
    assert np.array_equal(ta, tb)


async def test_no_motion_before_the_sensor_is_zeroed(tmp_path: Path) -> None:
    """Unbiased, the reading holds the tool's weight: the arm must not follow it."""
    sim = await make_cell(tmp_path, keys="")
    q0 = sim.plant.q_setpoint.copy()
    await sim.run(2.5)  # the operator grips at 0.2 s and pulls from 0.5 s, down to 2.0 s
    assert np.abs(sim.cell.motion.herej() - q0).max() < 1e-9
    assert sim.cell.modes.mode is Mode.WAIT


async def test_sensor_loss_mid_teach_stops_the_arm_and_keeps_the_recording(
    tmp_path: Path,
) -> None:
    sim = await make_cell(tmp_path, keys="0.1:F1,2.2:F2")
    await sim.run(6.0)  # teaching, the arm is moving
    assert sim.cell.modes.mode is Mode.TEACH
    assert np.abs(sim.cell.motion.joint_speed_cmd()).max() > 1e-3
    recorder = sim.cell.actions.recorder
    rows_before = recorder.rows if recorder else 0
    sim.sensor.failed = True  # the box dies: no new readings, the link is down
    kin = sim.cell.kin
    speeds = []
    for _ in range(3):
        await sim.run(0.004)
        J = kin.jacobian(sim.cell.motion.herej(), "tool_tip", "world")
        speeds.append(float(np.linalg.norm((J @ sim.cell.motion.joint_speed_cmd())[:3])))
    # At rest within 3 ticks: what remains is the locked-axis hold (< 0.1 mm/s).
    assert speeds[-1] < 1e-4, speeds
    assert sim.cell.modes.mode is Mode.TEACH  # holding still, not yet a fault
    await sim.run(0.1)  # no reading for longer than stale_limit_s (0.1 s): protective stop
    assert sim.cell.modes.mode is Mode.FAULT
    await sim.run(0.1)
    assert np.abs(sim.cell.motion.joint_speed_cmd()).max() == 0.0  # protective stop: still
    assert "stale" in (sim.cell.modes.fault_reason or "")
    rec = load_recording(tmp_path / "teach_001.csv")
    assert len(rec) >= rows_before > 50  # nothing recorded was lost
    # The box comes back: after the cause has cleared for 0.25 s the cell is in WAIT, and the
    # arm waits for a new F1 (the box may have lost its bias).
    sim.sensor.failed = False
    sim.plant.operator.release()  # type: ignore[union-attr]
    await sim.run(0.5)
    assert sim.cell.modes.mode is Mode.WAIT
    assert not sim.cell.biased
    assert any("fault cleared" in e for e in sim.cell.events)


async def test_over_force_makes_a_protective_stop(tmp_path: Path) -> None:
    sim = await make_cell(tmp_path, keys="0.1:F1", operator="none")
    await sim.run(0.5)
    tool = sim.plant.model.body("tool").id
    sim.plant.data.xfrc_applied[tool, :3] = (0.0, 80.0, 0.0)  # a hard shove: 80 N > 50 N
    await sim.run(0.1)
    assert sim.cell.modes.mode is Mode.FAULT
    assert "force" in (sim.cell.modes.fault_reason or "")
    assert np.abs(sim.cell.motion.joint_speed_cmd()).max() == 0.0
    sim.plant.data.xfrc_applied[tool, :3] = 0.0
    await sim.run(0.5)
    assert sim.cell.modes.mode is Mode.WAIT


async def test_sensor_saturation_makes_a_protective_stop(tmp_path: Path) -> None:
    sim = await make_cell(tmp_path, keys="0.1:F1", operator="none")
    await sim.run(0.5)
    tool = sim.plant.model.body("tool").id
    sim.plant.data.xfrc_applied[tool, :3] = (0.0, 0.0, 400.0)  # beyond the ±290 N Fz rating
    await sim.run(0.1)
    assert sim.cell.modes.mode is Mode.FAULT
    assert "saturat" in (sim.cell.modes.fault_reason or "")


def test_mode_codes_cover_every_mode() -> None:
    assert set(MODE_CODES) == set(Mode)


async def test_the_damping_a_grip_needed_in_wait_carries_into_teach(tmp_path: Path) -> None:
    """Each guiding mode has its own controller (its axes), the person's grip is the same: the
    damping the stability monitor adapted in WAIT goes on in TEACH (at the stability map's K 5000
    / 0.5 kg / +8 ms it was lost at F2 and the grip rang into a protective stop 1.1 s later); the
    mass, which answers chatter on the axes that were free, starts again from its base."""
    from cs8c_client.control import AdmittanceController

    sim = await make_cell(tmp_path, keys="0.1:F1,1.0:F2", operator="none")
    await sim.run(0.9)
    wait = sim.cell.actions.controller
    assert isinstance(wait, AdmittanceController)
    wait.monitor.damping, wait.monitor.mass = 60.0, 4.0  # what a stiff grip made it adapt
    await sim.run(0.2)
    assert sim.cell.modes.mode is Mode.TEACH
    teach = sim.cell.actions.controller
    assert isinstance(teach, AdmittanceController) and teach is not wait
    base = teach.config.dynamics
    assert teach.monitor.damping > 0.9 * 60.0  # carried (then relaxing once quiet: 1 s)
    assert teach.monitor.mass == base.mass_kg
