"""Wrench sources: what the strain gauges feel (sensor frame S, N and N·m).

A source is asked for the load at time ``t`` (s since the box started). Bias, filter, tool
transform, units and counts are the device's work on top (netbox_server/device.py).
"""

from __future__ import annotations

import bisect
import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: Mini45 SI-145-5 resolution per axis (N, N, N, N·m, N·m, N·m), netft-protocol.md §9.
MINI45_RESOLUTION: tuple[float, ...] = (
    1.0 / 16.0,
    1.0 / 16.0,
    1.0 / 16.0,
    1.0 / 752.0,
    1.0 / 752.0,
    1.0 / 1504.0,
)


Wrench6 = tuple[float, float, float, float, float, float]


class WrenchSource(Protocol):
    """What the gauges feel at time ``t`` (s since start): w_S [Fx..Tz] in N, N·m.

    Plain float tuples, not numpy: the device asks 7000 times a second for six values.
    """

    def wrench_S(self, t: float) -> Wrench6: ...


def _six(values: Sequence[float]) -> Wrench6:
    v = [float(x) for x in values]
    if len(v) != 6:
        raise ValueError(f"a wrench needs 6 values, got {len(v)}")
    return (v[0], v[1], v[2], v[3], v[4], v[5])


def quantise(w: FloatArray, resolution: Sequence[float]) -> FloatArray:
    """Round each axis to a multiple of its resolution (0 = no quantisation)."""
    res = np.asarray(resolution, dtype=np.float64)
    safe = np.where(res > 0.0, res, 1.0)
    q = np.round(w / safe) * safe
    return np.where(res > 0.0, q, w)


class StaticSource:
    """A constant load plus optional Gaussian noise, quantised to the sensor's resolution.

    ``noise_S`` is the standard deviation per axis (N, N·m); noise is drawn afresh on every call
    (in blocks, for speed), so the device draws one value per query and holds it until the next.
    """

    _BLOCK = 4096

    def __init__(
        self,
        load_S: Sequence[float],
        noise_S: Sequence[float] = (0.0,) * 6,
        resolution: Sequence[float] = MINI45_RESOLUTION,
        seed: int = 0,
    ) -> None:
        self._load = np.asarray(_six(load_S), dtype=np.float64)
        self._noise = np.asarray(_six(noise_S), dtype=np.float64)
        self._res = _six(resolution)
        self._rng = np.random.default_rng(seed)
        self._noisy = bool(np.any(self._noise > 0.0))
        self._constant = _six(quantise(self._load, self._res).tolist())
        self._block: list[list[float]] = []
        self._next = 0

    def wrench_S(self, t: float) -> Wrench6:
        if not self._noisy:
            return self._constant
        if self._next >= len(self._block):
            w = self._load + self._rng.standard_normal((self._BLOCK, 6)) * self._noise
            self._block = quantise(w, self._res).tolist()
            self._next = 0
        row = self._block[self._next]
        self._next += 1
        return (row[0], row[1], row[2], row[3], row[4], row[5])


@dataclass(frozen=True, slots=True)
class Profile:
    """A load profile: increasing times ``t`` (s), loads ``w_S`` (N, N·m) of shape (n, 6)."""

    t: FloatArray
    w_S: FloatArray


def load_profile_csv(path: str | Path) -> Profile:
    """Read ``t,Fx,Fy,Fz,Tx,Ty,Tz`` rows (s, N, N·m); a non-numeric first row is a header.

    Raises ValueError naming the file and line for anything malformed.
    """
    p = Path(path)
    times: list[float] = []
    rows: list[list[float]] = []
    with p.open(newline="", encoding="utf-8") as fh:
        for lineno, row in enumerate(csv.reader(fh), start=1):
            cells = [c.strip() for c in row]
            if not cells or all(c == "" for c in cells) or cells[0].startswith("#"):
                continue
            if len(cells) != 7:
                raise ValueError(f"{p}:{lineno}: expected 7 columns t,Fx,Fy,Fz,Tx,Ty,Tz")
            try:
                values = [float(c) for c in cells]
            except ValueError:
                if not times and lineno == 1:
                    continue  # header row
                raise ValueError(f"{p}:{lineno}: non-numeric value in {cells!r}") from None
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f"{p}:{lineno}: values must be finite")
            if times and values[0] <= times[-1]:
                raise ValueError(f"{p}:{lineno}: t must be strictly increasing")
            times.append(values[0])
            rows.append(values[1:])
    if not times:
        raise ValueError(f"{p}: no data rows")
    return Profile(t=np.asarray(times), w_S=np.asarray(rows, dtype=np.float64).reshape(-1, 6))


class ProfileSource:
    """Play a profile, linearly interpolated; once (then hold the last row) or looped.

    Time starts at the profile's first ``t`` when the box starts. Looping wraps over the
    span from the first to the last row's ``t``.
    """

    def __init__(self, profile: Profile, loop: bool = False) -> None:
        self._t: list[float] = [float(x) for x in profile.t]
        self._w: list[Wrench6] = [_six(row) for row in profile.w_S.tolist()]
        self._loop = loop
        self._t0 = self._t[0]
        self._span = self._t[-1] - self._t[0]

    def wrench_S(self, t: float) -> Wrench6:
        tp = max(t, 0.0)
        if self._loop and self._span > 0.0:
            tp = math.fmod(tp, self._span)
        tp += self._t0
        k = bisect.bisect_right(self._t, tp)
        if k <= 0:
            return self._w[0]
        if k >= len(self._t):
            return self._w[-1]
        t0, t1 = self._t[k - 1], self._t[k]
        a = (tp - t0) / (t1 - t0)
        w0, w1 = self._w[k - 1], self._w[k]
        return _six([u + a * (v - u) for u, v in zip(w0, w1, strict=True)])


class GaugeSource:
    """The latest wrench received on the gauge link, held between samples (zero before any)."""

    def __init__(self) -> None:
        self._w: Wrench6 = (0.0,) * 6
        self.sequence: int | None = None
        self.plant_time: float | None = None
        self.samples = 0

    def push(self, sequence: int, plant_time: float, wrench_S: Sequence[float]) -> None:
        """Accept one gauge sample (the newest received wins; the plant may restart)."""
        self._w = _six(wrench_S)
        self.sequence = sequence
        self.plant_time = plant_time
        self.samples += 1

    def wrench_S(self, t: float) -> Wrench6:
        return self._w


class RampSource:
    """A straight line from ``start_S`` at ``t0`` to ``end_S`` at ``t1`` (s), held after it."""

    def __init__(
        self, start_S: Sequence[float], end_S: Sequence[float], t0: float, t1: float
    ) -> None:
        if not (math.isfinite(t0) and math.isfinite(t1)) or t1 < t0:
            raise ValueError(f"ramp from t0={t0} to t1={t1}: allowed t1 >= t0, finite")
        self._a = _six(start_S)
        self._b = _six(end_S)
        self._t0 = t0
        self._t1 = t1

    def wrench_S(self, t: float) -> Wrench6:
        if t >= self._t1:
            return self._b
        if t <= self._t0:
            return self._a
        k = (t - self._t0) / (self._t1 - self._t0)
        return _six([u + k * (v - u) for u, v in zip(self._a, self._b, strict=True)])


class StartedLater:
    """Another source started at time ``t0`` (s): it sees ``t - t0`` (a profile played from
    the moment it is handed to a running box)."""

    def __init__(self, inner: WrenchSource, t0: float) -> None:
        self._inner = inner
        self._t0 = t0

    def wrench_S(self, t: float) -> Wrench6:
        return self._inner.wrench_S(t - self._t0)
