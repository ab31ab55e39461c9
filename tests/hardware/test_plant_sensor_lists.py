"""The plant sensor's reading on Python floats is the Calibration's array arithmetic, bit for
bit: the rounding (half to even), the clamps, NaN and infinities, the bias and saturation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol.calibration import (
    MINI45_SI_145_5,
    Calibration,
    ForceUnit,
    TorqueUnit,
    _clamp_round,
    clamp_round_f,
)

_I32 = (-(2**31), 2**31 - 1)


def _old_clamp_round(x: np.ndarray, lo: int, hi: int) -> tuple[int, ...]:
    """The array form it replaced."""
    y = np.clip(np.rint(np.nan_to_num(x, nan=0.0, posinf=hi, neginf=lo)), lo, hi)
    return tuple(int(v) for v in y)


EDGES = [0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, 2**31 - 0.5, 2**31 + 7.0,
         -(2**31) - 0.5, -(2**31) - 9.0, math.nan, math.inf, -math.inf, 32767.5, -32768.5,
         1e300, -1e300, 0.0, -0.0]  # fmt: skip


@pytest.mark.parametrize(("lo", "hi"), [_I32, (-32768, 32767)])
def test_clamp_round_is_rint_clip_and_nan_to_num(lo: int, hi: int) -> None:
    rng = np.random.default_rng(7)
    rows = [np.array(EDGES[i : i + 6]) for i in range(0, len(EDGES) - 5)]
    rows += [rng.normal(0.0, s, 6) for s in (1.0, 1e3, 1e6, 1e9, 1e12) for _ in range(200)]
    rows += [np.round(rng.normal(0.0, 1e4, 6)) + 0.5 for _ in range(200)]  # exact halves
    for x in rows:
        assert _clamp_round(x, lo, hi) == _old_clamp_round(x, lo, hi)
        assert tuple(clamp_round_f(x.tolist(), lo, hi)) == _old_clamp_round(x, lo, hi)


LBF = MINI45_SI_145_5.with_units(ForceUnit.LBF, TorqueUnit.LBF_IN)


@pytest.mark.parametrize("cal", [MINI45_SI_145_5, LBF])
def test_the_list_forms_are_the_array_forms(cal: Calibration) -> None:
    rng = np.random.default_rng(3)
    factors = cal.si_factors_f()
    for scale in (1e-3, 1.0, 50.0, 500.0, 1e7):
        for _ in range(300):
            w = rng.normal(0.0, scale, 6)
            counts = cal.si_to_counts(w)
            assert tuple(Calibration.si_to_counts_f(w.tolist(), factors)) == counts
            si = cal.counts_to_si(counts)
            got = np.array(Calibration.counts_to_si_f(list(counts), factors))
            assert got.tobytes() == si.tobytes()
            raw16 = cal.si_to_counts16(w)
            got16 = np.array(Calibration.counts16_to_si_f(raw16, factors))
            assert got16.tobytes() == cal.counts16_to_si(raw16).tobytes()


async def test_a_noisy_biased_reading_is_the_array_arithmetic() -> None:
    from cs8c_client.hardware.plant_sensor import PlantForceSensor
    from sim.operator import paper_task
    from sim.plant import Plant

    plant = Plant(operator=paper_task())
    plant.set_mode("velocity")
    noise = (0.5, 0.5, 0.5, 0.01, 0.01, 0.01)
    sensor = PlantForceSensor(plant, noise_S=noise, noise_seed=5)
    twin = np.random.default_rng(5)  # the sensor's noise, drawn the same way (blocks of 1024)
    block = twin.standard_normal((1024, 6)) * np.asarray(noise)
    cal = MINI45_SI_145_5
    await sensor.start()
    await sensor.bias()
    bias = np.asarray(cal.si_to_counts(plant.sensor_wrench_S()), dtype=np.int64)
    for k in range(200):
        plant.command(None, 0.05 * np.sin(np.arange(6) + k))
        plant.step()
        w = plant.sensor_wrench_S() + block[k]
        counts = np.asarray(cal.si_to_counts(w), dtype=np.int64) - bias
        sample = await sensor.read(float(k))
        assert sample is not None
        assert sample.counts == tuple(int(c) for c in counts)
        assert sample.w_S.tobytes() == cal.counts_to_si(tuple(int(c) for c in counts)).tobytes()
