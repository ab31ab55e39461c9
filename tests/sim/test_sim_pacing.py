"""Pacing: the person slows the task down while the stylus trails far behind, waits for it to
come to rest before letting go, and never falls more than ``max_slip_s`` behind the plan."""

from __future__ import annotations

import pytest

from sim.operator import original_paper_task, paper_task
from sim.pacing import Pacing, PacingParams

T = 0.004


def test_a_small_lag_keeps_the_plan_s_clock_exactly() -> None:
    pace = Pacing()
    for _ in range(2000):
        pace.advance(T, 0.009)  # below lag_ok_m (10 mm): the nominal hand's lag stays below
    assert pace.slip_s == 0.0 and pace.rate == 1.0
    assert pace.task_time(7.3) == 7.3


def test_a_large_lag_slows_the_task_down_to_min_rate_within_the_slip_bound() -> None:
    p = PacingParams()
    pace = Pacing(p)
    delay_ticks = round(p.delay_s / T)
    for _ in range(delay_ticks):
        pace.advance(T, 0.05)
    assert pace.slip_s == 0.0  # the lag is seen a visual delay late
    for _ in range(round(2.0 / T)):
        pace.advance(T, 0.05)  # beyond lag_slow_m
    assert pace.rate == pytest.approx(p.min_rate, abs=1e-3)
    slip = pace.slip_s
    assert slip == pytest.approx((1.0 - p.min_rate) * (2.0 - p.rate_tau_s), rel=0.05)
    for _ in range(round(20.0 / T)):
        pace.advance(T, 0.05)
    assert pace.slip_s == p.max_slip_s  # a person does not wait for ever
    assert pace.rate == pytest.approx(1.0, abs=1e-3)  # then back at the plan's pace


def test_hold_stops_the_task_clock_within_the_bound() -> None:
    pace = Pacing(PacingParams(max_slip_s=0.01))
    pace.hold(T)
    assert pace.slip_s == pytest.approx(T)
    for _ in range(10):
        pace.hold(T)
    assert pace.slip_s == 0.01


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lag_ok_m": -0.001}, r"PacingParams.lag_ok_m=-0.001: allowed 0..0.1 m"),
        ({"lag_slow_m": 0.005}, r"PacingParams.lag_slow_m=0.005: allowed 0.01..0.2 m"),
        ({"lag_ok_m": 0.02, "lag_slow_m": 0.02}, r"lag_slow_m=0.02: allowed > lag_ok_m"),
        ({"min_rate": 0.0}, r"PacingParams.min_rate=0.0: allowed 0.05..1"),
        ({"delay_s": 1.0}, r"PacingParams.delay_s=1.0: allowed 0..0.5 s"),
        ({"rate_tau_s": 0.0}, r"PacingParams.rate_tau_s=0.0: allowed 0.01..5 s"),
        ({"release_speed_mps": -1.0}, r"release_speed_mps=-1.0: allowed 0..1 m/s"),
        ({"max_slip_s": 11.0}, r"PacingParams.max_slip_s=11.0: allowed 0..10 s"),
    ],
)
def test_each_value_names_its_field_and_range(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        PacingParams(**kwargs)


def test_the_paper_operator_paces_and_the_original_one_keeps_the_plan() -> None:
    paced = paper_task()
    original = original_paper_task()
    assert paced.slip_s == 0.0 and paced.timeline == paced.plan_timeline
    assert original.timeline is original.plan_timeline and original.slip_s == 0.0
    with pytest.raises(AttributeError):
        original.timeline = None  # type: ignore[misc]  # the plan is plan_timeline
