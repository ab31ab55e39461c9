"""A stability map: many `PointSpec` runs on an injected executor, in order, as plain dicts.

The executor is a `concurrent.futures.Executor`: a local process pool by default (`local_pool`),
or a Dask cluster's (`dask_executor(address)`: `distributed.Client(address).get_executor()`,
the same interface), so the sweep code is the same on one machine and on a cluster. Each point
is deterministic (same spec, same figures), so the map does not depend on where it ran.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any

from cs8c_client.control import ConfigError
from cs8c_client.tuning.paper_point import PAPER_TRACE_S, PointSpec, run_point

#: The issue's grid.
STIFFNESS_NPM = (100.0, 300.0, 1000.0, 2000.0, 3000.0, 5000.0)
HAND_MASS_KG = (0.5, 1.5, 3.0)
EXTRA_DELAY_MS = (0.0, 4.0, 8.0, 12.0)
PERIOD_MS = 4.0


def damping_values(stiffness_npm: float) -> tuple[float, ...]:
    """The grid's hand dampings for a stiffness: 2, 10 and 0.05·K N·s/m (duplicates removed)."""
    return tuple(dict.fromkeys((2.0, 10.0, round(0.05 * stiffness_npm, 6))))


def grid(
    controllers: Sequence[str],
    *,
    stiffness_npm: Iterable[float] = STIFFNESS_NPM,
    hand_mass_kg: Iterable[float] = HAND_MASS_KG,
    extra_delay_ms: Iterable[float] = EXTRA_DELAY_MS,
    trace_s: float = PAPER_TRACE_S,
    seed: int = 0,
    gains: tuple[tuple[str, float | bool], ...] = (),
) -> list[PointSpec]:
    """Every (controller, K, D, hand mass, delay) point; delays must be whole 4 ms ticks;
    ``gains`` (flat names, registry.with_gains) apply to every controller of the sweep, and
    ConfigError names one a controller does not have."""
    ticks = []
    for ms in extra_delay_ms:
        n = ms / PERIOD_MS
        if not (n >= 0 and abs(n - round(n)) < 1e-9):
            raise ConfigError("extra_delay_ms", ms, f"multiples of the {PERIOD_MS:g} ms period")
        ticks.append(round(n))
    masses = tuple(hand_mass_kg)
    points = []
    for ctrl, k, delay in itertools.product(controllers, tuple(stiffness_npm), ticks):
        for d in damping_values(k):
            for m in masses:
                points.append(
                    PointSpec(
                        controller=ctrl,
                        stiffness_npm=k,
                        damping_nspm=d,
                        hand_mass_kg=m,
                        extra_delay_ticks=delay,
                        trace_s=trace_s,
                        seed=seed,
                        gains=gains,
                    )
                )
    return points


def run_sweep(points: Sequence[PointSpec], executor: Executor) -> list[dict[str, Any]]:
    """The figures of every point, in the order of ``points``."""
    return list(executor.map(run_point, points))


@contextmanager
def local_pool(workers: int | None = None) -> Iterator[Executor]:
    """A process pool of ``workers`` (default: every core)."""
    n = workers if workers is not None else (os.cpu_count() or 1)
    if not 1 <= n <= 512:
        raise ConfigError("workers", n, "1..512")
    with ProcessPoolExecutor(max_workers=n) as pool:
        yield pool


@contextmanager
def dask_executor(address: str) -> Iterator[Executor]:
    """The executor of the Dask cluster at ``address`` (``tcp://host:8786``)."""
    from distributed import Client  # optional dependency: only a cluster run needs it

    with Client(address) as client:  # type: ignore[no-untyped-call]
        yield client.get_executor()
