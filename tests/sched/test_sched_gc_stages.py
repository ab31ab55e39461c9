"""The collector between ticks (never inside one), the offload worker's setup, and the
per-stage breakdown of a tick."""

from __future__ import annotations

import gc
import threading
from typing import Any

import pytest

from cs8c_client.sched import SimulatedSyncTask
from cs8c_client.sched.stages import StageTimes

P = 0.004


class _Cycle:
    def __init__(self) -> None:
        self.me = self


async def test_collections_run_between_ticks_never_inside_one() -> None:
    in_tick = False
    during: list[bool] = []

    def watch(phase: str, info: dict[str, Any]) -> None:
        if phase == "start":
            during.append(in_tick)

    def tick(now: float, period: float) -> None:
        nonlocal in_tick
        in_tick = True
        assert not gc.isenabled()
        for _ in range(300):  # cyclic garbage: only the collector frees it
            _Cycle()
        in_tick = False

    gc.callbacks.append(watch)
    try:
        task = SimulatedSyncTask(P, tick)
        task.collect_between_ticks = True
        assert gc.isenabled()
        snap = await task.run(max_ticks=50)
    finally:
        gc.callbacks.remove(watch)
    assert gc.isenabled()  # given back after the run
    assert during and not any(during)
    assert snap.gc is not None and snap.gc.count == len(during)


async def test_without_it_the_collector_is_left_alone() -> None:
    task = SimulatedSyncTask(P, lambda now, period: None)
    snap = await task.run(max_ticks=5)
    assert gc.isenabled() and snap.gc is None


async def test_an_offloaded_job_runs_the_worker_setup_first_in_its_thread() -> None:
    calls: list[tuple[str, int]] = []
    task = SimulatedSyncTask(P, lambda now, period: None)
    task.worker_setup = lambda: calls.append(("setup", threading.get_ident()))

    def job(x: int) -> int:
        calls.append(("job", threading.get_ident()))
        return x + 1

    assert await task.offload(job, 41) == 42
    assert [c[0] for c in calls] == ["setup", "job"]
    assert calls[0][1] == calls[1][1] != threading.get_ident()


def test_laps_go_to_their_stage_and_add_up_within_a_tick() -> None:
    now = [0.0]
    st = StageTimes(("a", "b"), window=16, clock=lambda: now[0])
    for _ in range(3):
        st.start()
        now[0] += 1e-6
        st.lap(0)
        now[0] += 5e-6
        st.lap(1)
        now[0] += 2e-6
        st.lap(0)  # a stage visited twice in a tick
        st.end()
    s = st.summary_us()
    assert s["a"]["p50_us"] == pytest.approx(3.0) and s["b"]["max_us"] == pytest.approx(5.0)
    assert st.ticks == 3


def test_stage_names_must_be_distinct() -> None:
    with pytest.raises(ValueError, match="distinct"):
        StageTimes(("a", "a"))


def test_the_window_keeps_the_newest_ticks_and_a_partial_tick_is_not_filed() -> None:
    now = [0.0]
    st = StageTimes(("a",), window=3, clock=lambda: now[0])
    for d in (1.0, 2.0, 3.0, 4.0, 5.0):  # µs
        st.start()
        now[0] += d * 1e-6
        st.lap(0)
        st.end()
    st.start()
    now[0] += 100e-6
    st.lap(0)  # a tick in progress: not in the figures
    s = st.summary_us()["a"]
    assert (s["p50_us"], s["max_us"], s["mean_us"]) == pytest.approx((4.0, 5.0, 4.0))
    assert StageTimes(("a",)).summary_us() == {}
