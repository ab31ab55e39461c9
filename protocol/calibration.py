"""Calibration and units: unit codes, counts <-> engineering units <-> SI.

Unit codes are the Net F/T's 1-based ones (netft-protocol.md §5.1; the Axia console's 0-based
codes are not used anywhere here). RDT counts: value = counts / counts_per_force (Fx, Fy, Fz) or
/ counts_per_torque (Tx, Ty, Tz), in the calibration's configured units (§5.2). TCP 16-bit
values: value = raw16 * scale_factor[i] / counts_per_unit (§3.3).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import IntEnum

import numpy as np
import numpy.typing as npt

from protocol.errors import FieldValueError, LocalProtocolError

__all__ = [
    "FORCE_UNIT_NAME",
    "FORCE_UNIT_SI",
    "MINI45_SI_145_5",
    "TORQUE_UNIT_NAME",
    "TORQUE_UNIT_SI",
    "AngleUnit",
    "Calibration",
    "DistUnit",
    "ForceUnit",
    "TorqueUnit",
    "scale_factors_for",
    "units_from_codes",
]

Six = tuple[int, int, int, int, int, int]
SixF = tuple[float, float, float, float, float, float]
FloatArray = npt.NDArray[np.float64]

_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1
_INT16_MIN, _INT16_MAX = -(2**15), 2**15 - 1
_U32_MAX = 2**32 - 1
_U16_MAX = 2**16 - 1

_LBF_N = 4.4482216152605  # exact by definition (avoirdupois pound x standard gravity)
_IN_M = 0.0254
_G0 = 9.80665


class ForceUnit(IntEnum):
    LBF = 1
    N = 2
    KLBF = 3
    KN = 4
    KGF = 5
    GF = 6


class TorqueUnit(IntEnum):
    LBF_IN = 1
    LBF_FT = 2
    N_M = 3
    N_MM = 4
    KGF_CM = 5
    KN_M = 6


def units_from_codes(
    force_code: int, torque_code: int, *, source: str
) -> tuple[ForceUnit, TorqueUnit]:
    """The force and torque units of the box's 1-based unit codes (netft-protocol.md §8.1), as every
    interface reports them (netftapi2.xml cfgfu/cfgtu, READCALINFO); `source` names where the
    codes came from. A code outside 1..6 raises FieldValueError naming it."""
    try:
        force = ForceUnit(force_code)
    except ValueError:
        raise FieldValueError(f"{source} force unit", force_code, "1..6") from None
    try:
        torque = TorqueUnit(torque_code)
    except ValueError:
        raise FieldValueError(f"{source} torque unit", torque_code, "1..6") from None
    return force, torque


class DistUnit(IntEnum):
    IN = 1
    FT = 2
    MM = 3
    CM = 4
    M = 5


class AngleUnit(IntEnum):
    DEG = 1
    RAD = 2


FORCE_UNIT_SI: dict[ForceUnit, float] = {  # newtons per unit
    ForceUnit.LBF: _LBF_N,
    ForceUnit.N: 1.0,
    ForceUnit.KLBF: 1000.0 * _LBF_N,
    ForceUnit.KN: 1000.0,
    ForceUnit.KGF: _G0,
    ForceUnit.GF: _G0 / 1000.0,
}
TORQUE_UNIT_SI: dict[TorqueUnit, float] = {  # newton-metres per unit
    TorqueUnit.LBF_IN: _LBF_N * _IN_M,
    TorqueUnit.LBF_FT: _LBF_N * 12.0 * _IN_M,
    TorqueUnit.N_M: 1.0,
    TorqueUnit.N_MM: 0.001,
    TorqueUnit.KGF_CM: _G0 * 0.01,
    TorqueUnit.KN_M: 1000.0,
}
DIST_UNIT_SI: dict[DistUnit, float] = {  # metres per unit
    DistUnit.IN: _IN_M,
    DistUnit.FT: 12.0 * _IN_M,
    DistUnit.MM: 0.001,
    DistUnit.CM: 0.01,
    DistUnit.M: 1.0,
}
ANGLE_UNIT_SI: dict[AngleUnit, float] = {AngleUnit.DEG: math.pi / 180.0, AngleUnit.RAD: 1.0}

# Strings as the box shows them in scfgfu / scfgtu (SYW menu strings).
FORCE_UNIT_NAME: dict[ForceUnit, str] = {
    ForceUnit.LBF: "lbf",
    ForceUnit.N: "N",
    ForceUnit.KLBF: "klbf",
    ForceUnit.KN: "kN",
    ForceUnit.KGF: "kgf",
    ForceUnit.GF: "gf",
}
TORQUE_UNIT_NAME: dict[TorqueUnit, str] = {
    TorqueUnit.LBF_IN: "lbf-in",
    TorqueUnit.LBF_FT: "lbf-ft",
    TorqueUnit.N_M: "Nm",
    TorqueUnit.N_MM: "Nmm",
    TorqueUnit.KGF_CM: "kgf-cm",
    TorqueUnit.KN_M: "kNm",
}
DIST_UNIT_NAME: dict[DistUnit, str] = {
    DistUnit.IN: "in",
    DistUnit.FT: "ft",
    DistUnit.MM: "mm",
    DistUnit.CM: "cm",
    DistUnit.M: "m",
}
ANGLE_UNIT_NAME: dict[AngleUnit, str] = {AngleUnit.DEG: "degrees", AngleUnit.RAD: "radians"}


def scale_factors_for(
    max_rating: Sequence[float], counts_per_force: int, counts_per_torque: int
) -> Six:
    """Smallest 16-bit scale factors whose int16 full scale (32767) covers each axis's rating."""
    out = []
    for i, rating in enumerate(max_rating):
        cpu = counts_per_force if i < 3 else counts_per_torque
        sf = max(1, math.ceil(abs(rating) * cpu / _INT16_MAX))
        if sf > _U16_MAX:
            raise LocalProtocolError(f"scale factor {sf} for axis {i} exceeds 16 bits")
        out.append(sf)
    return _six_int(out)


@dataclass(frozen=True)
class Calibration:
    """One sensor calibration as the box reports it, in its configured units.

    `max_rating` is per axis in the calibration's units (force unit for Fx..Fz, torque unit for
    Tx..Tz); `scale_factors` convert the TCP interface's int16 values.
    """

    serial: str
    force_units: ForceUnit
    torque_units: TorqueUnit
    counts_per_force: int
    counts_per_torque: int
    max_rating: SixF
    scale_factors: Six

    def __post_init__(self) -> None:
        if not (0 < self.counts_per_force <= _U32_MAX and 0 < self.counts_per_torque <= _U32_MAX):
            raise LocalProtocolError("counts per force/torque must be in 1..2**32-1")
        if len(self.max_rating) != 6 or len(self.scale_factors) != 6:
            raise LocalProtocolError("max_rating and scale_factors need 6 values")
        if not all(1 <= s <= _U16_MAX for s in self.scale_factors):
            raise LocalProtocolError(f"scale factors allowed 1..{_U16_MAX}")

    # -- per-axis factors ------------------------------------------------------------------
    @property
    def counts_per_unit(self) -> FloatArray:
        """Counts per engineering unit for each of the six axes."""
        f, t = float(self.counts_per_force), float(self.counts_per_torque)
        return np.array([f, f, f, t, t, t])

    @property
    def unit_si(self) -> FloatArray:
        """SI (N or N·m) per engineering unit for each of the six axes."""
        f, t = FORCE_UNIT_SI[self.force_units], TORQUE_UNIT_SI[self.torque_units]
        return np.array([f, f, f, t, t, t])

    @property
    def force_unit_name(self) -> str:
        return FORCE_UNIT_NAME[self.force_units]

    @property
    def torque_unit_name(self) -> str:
        return TORQUE_UNIT_NAME[self.torque_units]

    # -- 32-bit RDT counts -----------------------------------------------------------------
    def counts_to_units(self, counts: Sequence[int]) -> FloatArray:
        """int32 counts -> engineering units (the calibration's force/torque units)."""
        return np.asarray(counts, dtype=np.float64) / self.counts_per_unit

    def units_to_counts(self, values: Sequence[float] | FloatArray) -> Six:
        """Engineering units -> int32 counts (rounded, clamped to int32)."""
        return _clamp_round(
            np.asarray(values, dtype=np.float64) * self.counts_per_unit, _INT32_MIN, _INT32_MAX
        )

    def counts_to_si(self, counts: Sequence[int]) -> FloatArray:
        """int32 counts -> wrench [Fx, Fy, Fz, Tx, Ty, Tz] in N, N·m (sensor frame)."""
        return self.counts_to_units(counts) * self.unit_si

    def si_factors_f(self) -> Factors:
        """(counts per unit, SI per unit, scale factors) per axis as Python floats, for the
        list forms below (kept per calibration: a reading asks for them every tick)."""
        return _factors_of(self)

    @staticmethod
    def si_to_counts_f(w_si: list[float], factors: Factors) -> list[int]:
        """`si_to_counts` on Python floats (the same IEEE operations: w / unit_si * cpu, then
        rounded and clamped to int32); `factors` from `si_factors_f`."""
        cpu, usi, _ = factors
        return clamp_round_f(
            [w / u * c for w, u, c in zip(w_si, usi, cpu, strict=True)], _INT32_MIN, _INT32_MAX
        )

    @staticmethod
    def counts_to_si_f(counts: Sequence[int], factors: Factors) -> list[float]:
        """`counts_to_si` on Python numbers: counts / cpu * unit_si, the same IEEE operations."""
        cpu, usi, _ = factors
        return [float(n) / c * u for n, c, u in zip(counts, cpu, usi, strict=True)]

    @staticmethod
    def counts16_to_si_f(raw16: Sequence[int], factors: Factors) -> list[float]:
        """`counts16_to_si` on Python numbers: raw16 * sf / cpu * unit_si, the same operations."""
        cpu, usi, sf = factors
        return [float(r) * s / c * u for r, s, c, u in zip(raw16, sf, cpu, usi, strict=True)]

    def si_to_counts(self, w_si: Sequence[float] | FloatArray) -> Six:
        """Wrench in N, N·m -> int32 counts (rounded, clamped to int32)."""
        return self.units_to_counts(np.asarray(w_si, dtype=np.float64) / self.unit_si)

    # -- 16-bit TCP values -----------------------------------------------------------------
    def counts16_to_units(self, raw16: Sequence[int]) -> FloatArray:
        """TCP int16 values -> engineering units: raw16 * scale_factor / counts_per_unit."""
        sf = np.asarray(self.scale_factors, dtype=np.float64)
        return np.asarray(raw16, dtype=np.float64) * sf / self.counts_per_unit

    def units_to_counts16(self, values: Sequence[float] | FloatArray) -> Six:
        """Engineering units -> TCP int16 values (rounded, clamped to int16)."""
        sf = np.asarray(self.scale_factors, dtype=np.float64)
        raw = np.asarray(values, dtype=np.float64) * self.counts_per_unit / sf
        return _clamp_round(raw, _INT16_MIN, _INT16_MAX)

    def counts16_to_si(self, raw16: Sequence[int]) -> FloatArray:
        """TCP int16 values -> wrench in N, N·m."""
        return self.counts16_to_units(raw16) * self.unit_si

    def si_to_counts16(self, w_si: Sequence[float] | FloatArray) -> Six:
        """Wrench in N, N·m -> TCP int16 values (rounded, clamped to int16)."""
        return self.units_to_counts16(np.asarray(w_si, dtype=np.float64) / self.unit_si)

    def counts32_to_counts16(self, counts: Sequence[int]) -> Six:
        """RDT int32 counts -> TCP int16 values (counts / scale_factor, rounded, clamped)."""
        raw = np.asarray(counts, dtype=np.float64) / np.asarray(self.scale_factors, np.float64)
        return _clamp_round(raw, _INT16_MIN, _INT16_MAX)

    # -- other units -----------------------------------------------------------------------
    def with_units(self, force_units: ForceUnit, torque_units: TorqueUnit) -> Calibration:
        """The same sensor reported in other units.

        Counts per SI unit are kept (so int32 counts and scale factors are unchanged) and
        counts_per_force/torque are rescaled to the new units. Where that would overflow u32
        (e.g. klbf at 1e6 counts/N), counts per unit are divided by 10 until they fit and the
        scale factors shrink by the same ratio, keeping the int16 full scale over the rating.
        """
        force_units, torque_units = ForceUnit(force_units), TorqueUnit(torque_units)
        kf = FORCE_UNIT_SI[force_units] / FORCE_UNIT_SI[self.force_units]
        kt = TORQUE_UNIT_SI[torque_units] / TORQUE_UNIT_SI[self.torque_units]
        cpf, rf = _fit_u32(self.counts_per_force * kf)
        cpt, rt = _fit_u32(self.counts_per_torque * kt)
        ratios = (rf, rf, rf, rt, rt, rt)
        rating = tuple(r / (kf if i < 3 else kt) for i, r in enumerate(self.max_rating))
        # ceil keeps the int16 full scale covering the rating after a resolution cut
        sf = tuple(
            max(1, min(_U16_MAX, math.ceil(s * q - 1e-9)))
            for s, q in zip(self.scale_factors, ratios, strict=True)
        )
        return replace(
            self,
            force_units=force_units,
            torque_units=torque_units,
            counts_per_force=cpf,
            counts_per_torque=cpt,
            max_rating=_six_float(rating),
            scale_factors=_six_int(sf),
        )


def _fit_u32(cpu: float) -> tuple[int, float]:
    """Round counts-per-unit into 1..2**32-1; returns (value, fraction of resolution kept)."""
    ratio = 1.0
    while round(cpu * ratio) > _U32_MAX:
        ratio /= 10.0
    return max(1, round(cpu * ratio)), ratio


Factors = tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]


@functools.lru_cache(maxsize=32)
def _factors_of(cal: Calibration) -> Factors:
    sf = tuple(float(s) for s in cal.scale_factors)
    return tuple(cal.counts_per_unit.tolist()), tuple(cal.unit_si.tolist()), sf


def _clamp_round(x: FloatArray, lo: int, hi: int) -> Six:
    """NaN -> 0, else rounded half to even (as np.rint) and clamped to lo..hi, ±inf included.
    On Python floats: six values cost less so than numpy's nan_to_num, rint and clip."""
    return _six_int(clamp_round_f(np.asarray(x, dtype=np.float64).tolist(), lo, hi))


def clamp_round_f(values: list[float], lo: int, hi: int) -> list[int]:
    """`_clamp_round` of a list of floats (lo, hi: integers, so round() stays inside them)."""
    out: list[int] = []
    for v in values:
        if v >= hi:
            out.append(hi)
        elif v <= lo:
            out.append(lo)
        elif v > lo:
            out.append(round(v))  # half to even, like np.rint
        else:  # NaN: every comparison is false
            out.append(0)
    return out


def _six_int(values: object) -> Six:
    v = tuple(int(x) for x in values)  # type: ignore[attr-defined]
    if len(v) != 6:
        raise LocalProtocolError(f"6 values required, got {len(v)}")
    return (v[0], v[1], v[2], v[3], v[4], v[5])


def _six_float(values: Sequence[float]) -> SixF:
    v = tuple(float(x) for x in values)
    if len(v) != 6:
        raise LocalProtocolError(f"6 values required, got {len(v)}")
    return (v[0], v[1], v[2], v[3], v[4], v[5])


_MINI45_RATING: SixF = (145.0, 145.0, 290.0, 5.0, 5.0, 5.0)

MINI45_SI_145_5 = Calibration(
    serial="FT-EMU-45",
    force_units=ForceUnit.N,
    torque_units=TorqueUnit.N_M,
    counts_per_force=1_000_000,
    counts_per_torque=1_000_000,
    max_rating=_MINI45_RATING,
    scale_factors=scale_factors_for(_MINI45_RATING, 1_000_000, 1_000_000),
)
"""ATI Mini45 SI-145-5 (±145 N Fx/Fy, ±290 N Fz, ±5 N·m) in N and N·m, 1e6 counts per unit."""
