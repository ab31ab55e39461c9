"""Statistics: bounded rings, nearest-rank percentiles, all-time maxima, counters."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from cs8c_client.sched import SimulatedSyncTask
from cs8c_client.sched.stats import TimingRing


def test_percentiles_match_numpy_nearest_rank() -> None:
    rng = random.Random(7)
    data = [rng.expovariate(1e4) for _ in range(1000)]
    ring = TimingRing(1000)
    for v in data:
        ring.record(v)
    s = ring.summary()
    assert s.count == 1000
    assert s.p50 == np.percentile(data, 50, method="inverted_cdf")
    assert s.p90 == np.percentile(data, 90, method="inverted_cdf")
    assert s.p99 == np.percentile(data, 99, method="inverted_cdf")
    assert s.max == max(data)
    assert s.mean == pytest.approx(sum(data) / len(data))


def test_ring_keeps_only_the_window_but_max_is_all_time() -> None:
    ring = TimingRing(8)
    ring.record(100.0)
    for i in range(20):
        ring.record(float(i))
    assert ring.values() == [float(i) for i in range(12, 20)]
    s = ring.summary()
    assert s.count == 8
    assert s.max_window == 19.0
    assert s.max == 100.0
    assert len(ring._buf) == 8  # fixed memory, no growth


def test_empty_summary_is_nan_and_window_must_be_positive() -> None:
    s = TimingRing(4).summary()
    assert s.count == 0
    assert math.isnan(s.p99)
    with pytest.raises(ValueError, match="window=0"):
        TimingRing(0)


async def test_compute_and_lateness_stats_of_a_simulated_run() -> None:
    computes = [0.0001 * (i % 10) for i in range(100)]  # 0 .. 0.9 ms, all inside 4 ms
    task: SimulatedSyncTask

    def tick(now: float, period: float) -> None:
        task.clock.advance(computes[round(now / period)])

    task = SimulatedSyncTask(0.004, tick, stats_window=64)
    snap = await task.run(max_ticks=100)
    assert snap.ticks == 100
    assert snap.overruns == snap.skipped == snap.missed == 0
    assert snap.lateness.max == 0.0
    assert snap.compute.count == 64
    window = computes[-64:]
    assert snap.compute.p50 == pytest.approx(np.percentile(window, 50, method="inverted_cdf"))
    assert snap.compute.max == pytest.approx(0.0009)
    assert snap.first_deadline == 0.0
    assert snap.last_deadline == pytest.approx(99 * 0.004)
    assert snap.last_wake == snap.last_deadline
    assert snap.backend == "sim"


def test_recent_copies_the_newest_samples_across_the_wrap() -> None:
    ring = TimingRing(7)
    for k in range(20):
        ring.record(float(k))
        for n in (0, 1, 3, 7, 50):
            assert ring.recent(n) == (ring.values()[-n:] if n else [])
    assert ring.recent_percentile(0.5, 3) == 18.0
    rng = random.Random(4)
    big = TimingRing(1500)
    for k in range(4000):
        big.record(rng.random())
        if k % 97 == 0:
            for q, n in ((0.99, 1000), (0.5, 7), (1.0, 3000), (0.01, 1)):
                newest = sorted(big.values()[-n:])
                want = newest[max(1, math.ceil(q * len(newest))) - 1]
                assert big.recent_percentile(q, n) == want
    assert TimingRing(3).recent_percentile(0.99, 5) is None
