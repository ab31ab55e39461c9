"""The stable loop on the in-process cell: the paper's PI chatters on the sensed force, the
default controller does not; a stability-map point reports every figure; a sweep gives the same
figures on a local process pool and on a Dask cluster."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest

from cs8c_client.cli.wiring import RunSettings
from cs8c_client.control import ADAPTIVE_ADMITTANCE, PAPER_PI, ConfigError
from cs8c_client.report.stability_metrics import high_frequency_share
from cs8c_client.tuning.cell_run import run_cell
from cs8c_client.tuning.paper_point import PointSpec, run_point
from cs8c_client.tuning.sweep import damping_values, grid, local_pool, run_sweep

pytestmark = pytest.mark.slow
FAULT = 3.0


def _sensed_chatter(controller: str) -> tuple[float, int]:
    """The > 20 Hz share of the sensed force while the hand grips, over the first 2 s (zero at
    0.1 s, grip at 0.2 s, the hand starts lowering the stylus at 0.5 s), up to any stop."""
    with tempfile.TemporaryDirectory() as tmp:
        run = run_cell(
            RunSettings(
                record_dir=Path(tmp),
                sensor="plant",
                simulated_time=True,
                controller=controller,
                trace_s=4.0,
                keys="0.1:F1",
            ),
            seconds=2.0,
        )
    log = run.log
    faults = np.flatnonzero(log.mode == FAULT)
    end = int(faults[0]) if faults.size else len(log.t)
    window = log.gripping[:end]
    return high_frequency_share(log.f_B[:end][window], 250.0).share, run.protective_stops


def test_the_paper_pi_chatters_on_the_sensed_force_and_the_default_does_not() -> None:
    share_pi, _stops = _sensed_chatter(PAPER_PI)
    share_new, stops_new = _sensed_chatter(ADAPTIVE_ADMITTANCE)
    assert share_pi > 0.05  # the bar: > 20 Hz share <= 5 %
    assert share_new < 0.01 and stops_new == 0  # the goal: <= 1 %


def test_a_point_reports_every_figure() -> None:
    r = run_point(PointSpec(ADAPTIVE_ADMITTANCE, trace_s=8.0))
    for key in (
        "chatter_share", "chatter_peak_hz", "band_rms_n", "stability_index_peak",
        "energy_in_j", "energy_returned_j", "energy_deficit_j", "hf_velocity_p2p_mps",
        "peak_force_n", "rms_lag_mm", "drift_mm", "z_dev_mm", "wall_dev_mm",
        "sustained_osc_n", "release_osc_n",
    ):  # fmt: skip
        assert r[key] is not None, key
    assert r["protective_stops"] == 0 and not r["sustained"]
    assert r["kept_points"]["0.5"] >= r["kept_points"]["2"] >= 2
    assert r["chatter_share"] < 0.05
    assert r["energy_in_j"] > 0.0  # the person does the work, the port takes it in
    assert r["spec"]["controller"] == ADAPTIVE_ADMITTANCE


def test_a_lightly_damped_grip_with_a_tick_of_delay_stays_off_the_wall() -> None:
    """K 300 N/m, D 2 N·s/m, a 3 kg hand, +4 ms: without the deceleration brake the grip's mode
    rings at the corners and its back swing puts the stylus ball on the wall (a protective stop,
    18 % of the sensed force above 20 Hz); with it, no stop and the chatter bar is met."""
    r = run_point(PointSpec(ADAPTIVE_ADMITTANCE, 300.0, 2.0, 3.0, extra_delay_ticks=1))
    assert r["protective_stops"] == 0
    assert r["chatter_share"] < 0.05


def test_a_very_soft_grip_is_paced_to_the_stylus_and_stays_off_the_wall() -> None:
    """K 100 N/m, D 2, a 1.5 kg hand, +4 ms: at the plan's pace the stylus trails 15-20 mm,
    cuts and overshoots the corners into the wall (eight protective stops); the person who
    slows down for it (sim/pacing.py) and lets go once it is at rest makes no contact."""
    r = run_point(PointSpec(ADAPTIVE_ADMITTANCE, 100.0, 2.0, 1.5, extra_delay_ticks=1))
    assert r["protective_stops"] == 0
    assert r["chatter_share"] < 0.05
    assert r["drift_mm"] is not None and r["drift_mm"] < 0.5


def test_a_soft_heavy_grip_with_two_ticks_of_delay_stays_off_the_wall() -> None:
    """K 100 N/m, D 2, a 3 kg hand, +8 ms: the monitor makes the arm heavy (~5 kg) against the
    inertial chatter, the stylus trailed 34 mm, overshot the first corner by 8 mm and swung back
    onto the wall (a protective stop). The person who slows down further for a stylus that far
    behind (sim/pacing.py) and steers it gently (sim/steering.py) makes no contact."""
    r = run_point(PointSpec(ADAPTIVE_ADMITTANCE, 100.0, 2.0, 3.0, extra_delay_ticks=2))
    assert r["protective_stops"] == 0
    assert not r["sustained"]
    assert r["drift_mm"] is not None and r["drift_mm"] < 0.5


def test_a_stiff_grip_near_its_stability_limit_does_not_ring_on_through_the_hold() -> None:
    """K 5000 N/m, D 10, a 1.5 kg hand, +8 ms: the grip's ~4 Hz mode rang at 1.5 N RMS through
    the final hold (a sustained oscillation, 0.16 mm of drift at the release) while the monitor
    read the barely positive port power as the person's; ringing that hard at so small a power
    now adds damping (MonitorConfig.passive_fraction)."""
    r = run_point(PointSpec(ADAPTIVE_ADMITTANCE, 5000.0, 10.0, 1.5, extra_delay_ticks=2))
    assert r["protective_stops"] == 0
    assert not r["sustained"] and r["sustained_osc_n"] < 1.0  # 0.60 N (1.55 before)
    assert r["drift_mm"] is not None and r["drift_mm"] < 0.05  # 0.009 mm (0.16 before)


def test_the_grid_and_point_specs_are_validated() -> None:
    assert damping_values(300.0) == (2.0, 10.0, 15.0)
    assert damping_values(200.0) == (2.0, 10.0)  # 0.05 K = 10: once
    points = grid([PAPER_PI, ADAPTIVE_ADMITTANCE], stiffness_npm=[300.0], hand_mass_kg=[1.5],
                  extra_delay_ms=[0.0, 4.0])  # fmt: skip
    assert len(points) == 2 * 1 * 2 * 3
    assert {p.extra_delay_ticks for p in points} == {0, 1}
    with pytest.raises(ConfigError, match=r"extra_delay_ms=5.0: allowed multiples of the 4 ms"):
        grid([PAPER_PI], extra_delay_ms=[5.0])
    with pytest.raises(ConfigError, match=r"controller=nope: allowed one of"):
        PointSpec("nope")
    with pytest.raises(ConfigError, match=r"PointSpec.extra_delay_ticks=99: allowed 0..50"):
        PointSpec(PAPER_PI, extra_delay_ticks=99)
    with pytest.raises(ConfigError, match=r"PointSpec.trace_s=1.0: allowed 4..120"):
        PointSpec(PAPER_PI, trace_s=1.0)
    with pytest.raises(ValueError, match=r"HandImpedance.mass=9.0"):
        PointSpec(PAPER_PI, hand_mass_kg=9.0)
    with pytest.raises(ConfigError, match=r"gains.kp=1.0: allowed one of"):
        PointSpec(PAPER_PI, gains=(("kp", 1.0),))
    swept = grid([ADAPTIVE_ADMITTANCE], stiffness_npm=[300.0], hand_mass_kg=[1.5],
                 extra_delay_ms=[0.0], gains=(("damping_nspm", 5.0),))  # fmt: skip
    assert {p.gains for p in swept} == {(("damping_nspm", 5.0),)}
    assert {p.controller_config().dynamics.damping_nspm for p in swept} == {5.0}  # type: ignore[union-attr]
    with pytest.raises(ConfigError, match=r"gains.damping_nspm=5.0: allowed one of"):
        grid([PAPER_PI], gains=(("damping_nspm", 5.0),))  # a gain the PI does not have


def test_the_stability_map_bench_rejects_a_bad_gain_by_name() -> None:
    import subprocess
    import sys

    bench = Path(__file__).resolve().parents[2] / "bench" / "bench_stability_map.py"
    out = subprocess.run(
        [sys.executable, str(bench), "--controllers", ADAPTIVE_ADMITTANCE, "--gains", "nope=1"],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert out.returncode == 2
    assert "--gains: gains.nope=1.0: allowed one of" in out.stderr


def test_a_sweep_on_a_dask_cluster_matches_the_process_pool() -> None:
    distributed = pytest.importorskip("distributed")
    points = [
        PointSpec(PAPER_PI, trace_s=8.0),
        PointSpec(ADAPTIVE_ADMITTANCE, stiffness_npm=2000.0, extra_delay_ticks=1, trace_s=8.0),
    ]
    with local_pool(2) as pool:
        local = run_sweep(points, pool)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = run_sweep(points, client.get_executor())
    assert remote == local
    assert [r["spec"]["controller"] for r in remote] == [PAPER_PI, ADAPTIVE_ADMITTANCE]
