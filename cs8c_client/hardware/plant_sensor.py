"""A force/torque sensor read straight from the plant's gauges, with no box and no network.

The simulated implementation of the `ForceTorqueSensor` interface (docs/architecture.md §4: hardware
interfaces with simulated and real implementations chosen by configuration). It does what the
box does to the gauge wrench — bias, Mini45 count quantisation, saturation and status word — so
the cell can be run deterministically in-process (same seed, same result), e.g. to tune the
controller or to test the application logic. The networked path (gauge link → netbox-server →
RDT/TCP client) is what `cs8c-client run` uses and what the loopback tests cover.

The reading returned at a tick is the wrench the plant's gauges felt at the end of the previous
tick: one tick of delay, like the TCP READFT the paper uses. `extra_delay_ticks` adds a
deterministic delay line of that many reads between the gauges and the box (a slower sensor,
filter or link: the knob for the controller's delay margin); the bias then zeroes the delayed
reading, which is what the box sees. Samples are stamped with the `now` of the read (the cell's
clock), so their age is counted on the cell's one clock.

`noise_S` adds seeded Gaussian noise (standard deviation per axis, N and N·m) to what the gauges
feel, before the counts are quantised, as the box's static source does
(netbox_server/sources.py): off by default, so a run without it is unchanged; the same seed
gives the same noise.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from numpy.typing import NDArray

from cs8c_client.hardware.arm import Arm
from cs8c_client.hardware.ft_sample import FtSample
from cs8c_client.hardware.registry import HardwareSpec
from cs8c_client.hardware.sensor import SensorIdentity
from cs8c_client.hardware.sensor_health import SensorHealth, SensorState
from protocol.calibration import MINI45_SI_145_5, Calibration
from protocol.status import ERROR, SATURATION, is_healthy
from sim.plant import Plant

FloatArray = NDArray[np.float64]

MAX_EXTRA_DELAY_TICKS = 50
#: Bounds of the noise option: a standard deviation per axis (N ×3, N·m ×3).
MAX_NOISE_N = 10.0
MAX_NOISE_NM = 1.0
_NOISE_BLOCK = 1024


def check_noise(noise_S: tuple[float, ...]) -> tuple[float, ...]:
    """The noise option as 6 floats; ValueError naming the bounds otherwise."""
    values = tuple(float(v) for v in noise_S)
    ok = len(values) == 6 and all(
        math.isfinite(v) and 0.0 <= v <= (MAX_NOISE_N if i < 3 else MAX_NOISE_NM)
        for i, v in enumerate(values)
    )
    if not ok:
        raise ValueError(
            f"noise_S={noise_S}: allowed 6 standard deviations, 0..{MAX_NOISE_N:g} N "
            f"(forces) and 0..{MAX_NOISE_NM:g} N·m (torques)"
        )
    return values


def delay_ticks_from_ms(delay_ms: float, period_s: float) -> int:
    """Whole ticks of ``delay_ms`` at ``period_s``; ValueError unless it is a whole number of
    periods in 0..MAX_EXTRA_DELAY_TICKS."""
    if not (math.isfinite(period_s) and period_s > 0.0):
        raise ValueError(f"period_s={period_s}: allowed a finite value > 0 (s)")
    limit_ms = MAX_EXTRA_DELAY_TICKS * period_s * 1e3
    if not (math.isfinite(delay_ms) and 0.0 <= delay_ms <= limit_ms + 1e-9):
        raise ValueError(f"extra_delay_ms={delay_ms}: allowed 0..{limit_ms:g} ms")
    ticks = delay_ms / (period_s * 1e3)
    n = round(ticks)
    if abs(ticks - n) > 1e-6:
        raise ValueError(
            f"extra_delay_ms={delay_ms}: allowed a multiple of the {period_s * 1e3:g} ms period"
        )
    return int(n)


class PlantForceSensor:
    """`ForceTorqueSensor` over `Plant.sensor_wrench_S()`."""

    def __init__(
        self,
        plant: Plant,
        *,
        calibration: Calibration = MINI45_SI_145_5,
        extra_delay_ticks: int = 0,
        noise_S: tuple[float, ...] = (0.0,) * 6,
        noise_seed: int = 0,
    ) -> None:
        if not (
            isinstance(extra_delay_ticks, int) and 0 <= extra_delay_ticks <= MAX_EXTRA_DELAY_TICKS
        ):
            raise ValueError(
                f"extra_delay_ticks={extra_delay_ticks}: allowed 0..{MAX_EXTRA_DELAY_TICKS} ticks"
            )
        self.extra_delay_ticks = extra_delay_ticks
        self.noise_S = check_noise(noise_S)
        self._noise = np.asarray(self.noise_S, dtype=np.float64)
        self._noisy = bool(self._noise.any())
        self._rng = np.random.default_rng(noise_seed)
        self._noise_block = np.zeros((0, 6))
        self._noise_next = 0
        self._line: deque[FloatArray] = deque(maxlen=extra_delay_ticks + 1)
        self._plant = plant
        self._cal = calibration
        self._rating_si = np.asarray(calibration.max_rating, dtype=np.float64) * calibration.unit_si
        self._rating_si_f: list[float] = self._rating_si.tolist()
        self._factors = calibration.si_factors_f()
        self._bias_f = [0] * 6
        self._sample: FtSample | None = None
        self._state = SensorState.STOPPED
        self._received = 0
        self._flagged = 0
        self.failed = False  # set True to emulate a dead box: read() then returns the old sample

    @property
    def identity(self) -> SensorIdentity:
        cal = self._cal
        return SensorIdentity(
            product="simulated gauges (in process, no box)",
            serial=None,
            calibration_serial=cal.serial,
            force_unit=cal.force_unit_name,
            torque_unit=cal.torque_unit_name,
            counts_per_force=cal.counts_per_force,
            counts_per_torque=cal.counts_per_torque,
            firmware=None,
            source="plant",
        )

    async def start(self) -> None:
        self._state = SensorState.STREAMING

    async def read(self, now: float) -> FtSample | None:
        if self.failed:
            self._state = SensorState.CONNECTING
            return self._sample
        self._state = SensorState.STREAMING
        # On Python floats: the same IEEE operations as the Calibration's array forms, without
        # a dozen numpy temporaries per tick (tests/hardware/test_plant_sensor_lists.py).
        w: list[float] = self._delayed(
            np.asarray(self._plant.sensor_wrench_S(), dtype=np.float64)
        ).tolist()
        if self._noisy:
            w = [a + b for a, b in zip(w, self._draw_noise().tolist(), strict=True)]
        raw = Calibration.si_to_counts_f(w, self._factors)
        counts = tuple([c - b for c, b in zip(raw, self._bias_f, strict=True)])
        saturated = any(abs(a) > r for a, r in zip(w, self._rating_si_f, strict=True))
        status = ERROR | SATURATION if saturated else 0
        sample = FtSample(
            w_S=np.array(Calibration.counts_to_si_f(list(counts), self._factors)),
            counts=counts,  # type: ignore[arg-type]
            rdt_sequence=None,
            ft_sequence=None,
            status=status,
            received_at=now,
            fault=None if is_healthy(status) else "transducer saturation",
        )
        self._received += 1
        self._flagged += 0 if sample.ok else 1
        self._sample = sample
        return sample

    def _draw_noise(self) -> FloatArray:
        """One noise sample (drawn in blocks: a numpy call per tick costs more than the draw)."""
        if self._noise_next >= self._noise_block.shape[0]:
            self._noise_block = self._rng.standard_normal((_NOISE_BLOCK, 6)) * self._noise
            self._noise_next = 0
        row: FloatArray = self._noise_block[self._noise_next]
        self._noise_next += 1
        return row

    def _delayed(self, w_S: FloatArray) -> FloatArray:
        """Push the gauges' wrench into the delay line; the one ``extra_delay_ticks`` reads old
        (before that many reads, the oldest one)."""
        line = self._line
        line.append(w_S)
        return line[0]

    def newest(self) -> FtSample | None:
        return self._sample

    async def bias(self) -> None:
        """Zero at the reading the box sees now (what the next read returns), as the box's
        software bias does."""
        seq = [*self._line, np.asarray(self._plant.sensor_wrench_S(), dtype=np.float64)]
        w_S = seq[max(0, len(seq) - 1 - self.extra_delay_ticks)]
        self._bias_f = list(self._cal.si_to_counts(w_S))

    async def stop(self) -> None:
        self._state = SensorState.STOPPED

    def health(self, now: float) -> SensorHealth:
        return SensorHealth(
            state=self._state,
            received=self._received,
            malformed=0,
            flagged=self._flagged,
            timeouts=0,
            reconnects=0,
            last_record_age=None if self._sample is None else now - self._sample.received_at,
            last_error="emulated failure" if self.failed else None,
        )


async def open_plant_sensor(spec: HardwareSpec, arm: Arm) -> PlantForceSensor:
    """The `plant` sensor backend: the gauges of the `mujoco` arm's plant, in process."""
    plant = getattr(arm, "plant", None)
    if not isinstance(plant, Plant):
        raise ValueError("sensor='plant': allowed only with arm='mujoco' (it reads its gauges)")
    return PlantForceSensor(
        plant,
        extra_delay_ticks=spec.sensor_delay_ticks,
        noise_S=spec.sensor_noise_S,
        noise_seed=spec.seed,
    )
