"""What the gauge and status faults do to the box's samples (pure: ``now`` and values in).

The device model asks, for every internal sample it evaluates (``now`` = the sample's time on
the box's clock), `wrench_S(now, seq, w_S)` for what the gauges feel and `status(now)` for
bits to OR into the status word, and `trip(now)` whether the monitor latches now. Before the
earliest window opens each call is one comparison, so a fault scheduled for later costs the
7000 Hz path next to nothing.

* saturate: the axis reads the fault's value (default 1.25 x its rating), so the device flags
  saturation and clips the counts itself;
* drift: per_s x (now - start) added while the fault lasts;
* noise burst: Gaussian noise of sigma, drawn from the fault's seed and indexed by the sample
  number, so the same sample gets the same noise on every run;
* status bits: OR-ed in (any error bit with the roll-up bit 31);
* threshold trip: latches once, at the first sample at or after its time.
"""

from __future__ import annotations

import math

import numpy as np

from netbox_server.faults.armed import ArmedFault
from netbox_server.faults.spec import Drift, NoiseBurst, Saturate, StatusBits, ThresholdTrip
from protocol import status as st

__all__ = ["DEVICE_KINDS", "NOISE_BLOCK", "DeviceFaultPath"]

DEVICE_KINDS = frozenset(k.KIND for k in (Saturate, Drift, NoiseBurst, StatusBits, ThresholdTrip))
#: Noise values per burst before they repeat (one second at the internal rate).
NOISE_BLOCK = 7000

Wrench6 = tuple[float, float, float, float, float, float]


def _roll_up(bits: int) -> int:
    return bits | st.ERROR if bits & ~(st.ERROR | st.LATCHED) else bits


class DeviceFaultPath:
    """The gauge and status-word faults of one box.

    ratings_S: |max rating| per axis in N, N·m (the default value of a saturating axis).
    """

    def __init__(self, ratings_S: tuple[float, ...]) -> None:
        self.ratings_S = ratings_S
        self.faults: list[ArmedFault] = []
        self._wrench: list[ArmedFault] = []
        self._status: list[ArmedFault] = []
        self._trips: list[ArmedFault] = []
        self._noise: dict[int, list[list[float]]] = {}
        #: Earliest window start of any fault (box clock, s): the device skips the path
        #: entirely before it, so a fault scheduled for later costs one comparison per sample.
        self.first = math.inf

    def add(self, fault: ArmedFault) -> None:
        spec = fault.spec
        if isinstance(spec, NoiseBurst):
            rng = np.random.default_rng(fault.seed)
            sigma = np.asarray(spec.sigma, dtype=np.float64)
            self._noise[fault.id] = (rng.standard_normal((NOISE_BLOCK, 6)) * sigma).tolist()
        self.faults.append(fault)
        self._sort()

    def remove(self, fault: ArmedFault) -> None:
        if fault in self.faults:
            self.faults.remove(fault)
            self._noise.pop(fault.id, None)
            self._sort()

    def _sort(self) -> None:
        self._wrench = [f for f in self.faults if isinstance(f.spec, Saturate | Drift | NoiseBurst)]
        self._status = [f for f in self.faults if isinstance(f.spec, StatusBits)]
        self._trips = [f for f in self.faults if isinstance(f.spec, ThresholdTrip)]
        self.first = min((f.start for f in self.faults if not f.cleared), default=math.inf)

    def wrench_S(self, now: float, seq: int, w: Wrench6) -> Wrench6:
        """What the gauges feel at sample ``seq`` (time ``now``), with the live faults on it."""
        if now < self.first or not self._wrench:
            return w
        out: list[float] | None = None
        for f in self._wrench:
            if not f.live(now):
                continue
            if out is None:
                out = list(w)
            spec = f.spec
            if isinstance(spec, Saturate):
                axis = spec.axis_index
                out[axis] = self.ratings_S[axis] * 1.25 if spec.value is None else spec.value
            elif isinstance(spec, Drift):
                dt = now - f.start
                for i, r in enumerate(spec.per_s):
                    out[i] += r * dt
            elif isinstance(spec, NoiseBurst):
                row = self._noise[f.id][seq % NOISE_BLOCK]
                for i in range(6):
                    out[i] += row[i]
            f.note(seq)
        if out is None:
            return w
        return (out[0], out[1], out[2], out[3], out[4], out[5])

    def status(self, now: float, seq: int) -> int:
        """Bits to OR into the status word of sample ``seq``."""
        if now < self.first or not self._status:
            return 0
        bits = 0
        for f in self._status:
            if f.live(now):
                spec = f.spec
                assert isinstance(spec, StatusBits)
                bits |= _roll_up(spec.mask)
                f.note(seq)
        return bits

    def trip(self, now: float, seq: int) -> bool:
        """True once per threshold trip: at the first sample at or after its time."""
        if now < self.first or not self._trips:
            return False
        tripped = False
        for f in self._trips:
            if f.effects == 0 and not f.cleared and now >= f.start:
                f.note(seq)
                tripped = True
        return tripped
