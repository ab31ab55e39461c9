"""The box's device model: pure, driven by `now` (s, monotonic) or by the internal sample count.

Signal path per sample (all in the sensor frame S until the tool transform):

    source w_S (what the gauges feel, N, N·m)
      -> saturation check against the calibration's ratings (status bit 17)
      -> low-pass filter (setuserfilter, at the 7000 Hz internal rate, filter.py)
      -> minus the software bias
      -> tool transform of the active configuration slot (w_T, transform.py)
      -> counts in the slot's units (cfgcpf/cfgcpt) and 16-bit counts (scale factors)
      -> monitor conditions on the 16-bit counts (latch, status bit 16)

Faults (netbox_server/faults/device.py): with a fault path attached, what the gauges feel,
the status word and the monitor latch go through it at each evaluated sample (``None``: one
attribute test per sample).

Choice: the bias is subtracted after the filter, and a bias command stores the current filtered
load, so the reported value is exactly zero right after a bias even with the filter on (a
client that checks "zero after tare" does not trip on a filter transient).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from netbox_server.faults.device import DeviceFaultPath
from netbox_server.filter import HeldInputLowPass
from netbox_server.monitor import MonitorConditions
from netbox_server.sources import WrenchSource
from netbox_server.transform import tool_wrench_matrix
from protocol import status as st
from protocol.calibration import (
    MINI45_SI_145_5,
    Calibration,
    ForceUnit,
    TorqueUnit,
)
from protocol.rdt import MAX_RECORDS_PER_DATAGRAM
from protocol.rdt_server import INTERNAL_RATE_HZ

FloatArray = npt.NDArray[np.float64]
Six = tuple[int, int, int, int, int, int]
N_SLOTS = 16
_U32 = 2**32


@dataclass(slots=True)
class ConfigSlot:
    """One of the 16 configuration slots (netft-protocol.md §4.2 cfg* fields)."""

    name: str = ""
    calsel: int = 0
    force_units: int = int(ForceUnit.N)
    torque_units: int = int(TorqueUnit.N_M)
    transform: tuple[float, ...] = (0.0,) * 6  # dx, dy, dz, rx, ry, rz in dist/angle units
    dist_units: int = 3  # mm
    angle_units: int = 1  # degrees
    user_a: str = ""
    user_b: str = ""


@dataclass
class NetSettings:
    """Saved network settings (applied at "power-up": shown, never used)."""

    ip: str = "192.168.1.1"
    mask: str = "255.255.255.0"
    gateway: str = "0.0.0.0"
    dhcp: int = 1  # 0 = use DHCP if available, 1 = static (netft-protocol.md §4.4)
    eip: int = 0
    msyn: int = 0


@dataclass(frozen=True, slots=True)
class Sample:
    """One output sample: ft_sequence (wrapped u32), status word and counts."""

    ft_sequence: int
    status: int
    counts: Six
    counts16: Six


@dataclass(slots=True)
class DeviceCounters:
    biases: int = 0
    latch_resets: int = 0
    samples: int = 0
    saturated_samples: int = 0


@dataclass(slots=True)
class _SlotCache:
    """Per-slot conversion constants as plain floats for the 7 kHz path."""

    calibration: Calibration
    matrix: list[list[float]] | None  # w_T = M @ w_S, or None for identity
    k32: list[float] = field(default_factory=list)  # int32 counts per SI unit, per axis
    k16: list[float] = field(default_factory=list)  # int16 counts per SI unit, per axis
    ratings_si: list[float] = field(default_factory=list)  # |max rating| in N, N·m


_I32 = (-(2**31), 2**31 - 1)
_I16 = (-(2**15), 2**15 - 1)


def _counts(w: Sequence[float], k: Sequence[float], lo: int, hi: int) -> Six:
    c = [round(wi * ki) for wi, ki in zip(w, k, strict=True)]
    if min(c) < lo or max(c) > hi:
        c = [min(hi, max(lo, x)) for x in c]
    return (c[0], c[1], c[2], c[3], c[4], c[5])


class NetBoxDevice:
    """Calibration, 16 configuration slots, bias, filter, status and RDT settings of one box.

    ``epoch`` is the `now` of power-up: ft_sequence = floor((now - epoch) * 7000) mod 2**32.
    """

    def __init__(
        self,
        source: WrenchSource,
        *,
        epoch: float,
        calibration: Calibration = MINI45_SI_145_5,
        filter_code: int = 0,
        rdt_rate: int = 7000,
        buffer_size: int = 1,
        source_time_offset: float = 0.0,
    ) -> None:
        """source_time_offset: added to the sample time the source is asked at (s), so a
        source's clock carries on across a reboot while ft_sequence starts again at 0."""
        self.source = source
        self.epoch = epoch
        self.source_time_offset = source_time_offset
        #: The fault path (set by the fault injector); None: no fault layer.
        self.faults: DeviceFaultPath | None = None
        self.calibrations: list[Calibration] = [calibration]
        self.slots = [ConfigSlot() for _ in range(N_SLOTS)]
        self.slots[0].name = "Config 0"
        self.active_slot = 0
        self.filter = HeldInputLowPass(filter_code)
        self.monitor = MonitorConditions()
        self.rdt_enabled = True
        self.rdt_rate = rdt_rate  # requested comrdtrate (Hz); the stream runs at 7000/ceil(7000/r)
        self.buffer_size = buffer_size
        self.peak_logging = False
        self.counters = DeviceCounters()
        self.net_settings = NetSettings()
        #: called after a change of rate, buffer size or enable (the RDT transport re-reads).
        self.rdt_listeners: list[Callable[[], None]] = []
        self._bias_S: list[float] = [0.0] * 6
        self._last_seq = 0  # unwrapped internal sample index of the last evaluation
        self._last: Sample | None = None
        self._raw_S: tuple[float, ...] = (0.0,) * 6
        self._peak_max: list[int] | None = None
        self._peak_min: list[int] | None = None
        self._slot_cache: _SlotCache | None = None

    def rebooted(self, *, epoch: float) -> NetBoxDevice:
        """The same box after a power cycle at ``epoch`` (fault ``reboot``).

        Choice (netft-protocol.md says only that ft_sequence is 0 at power-up): what a box
        keeps in flash survives (calibrations, the 16 slots and the selected one, network
        settings, RDT rate and buffer size, filter, monitor conditions); what is in RAM does
        not (software bias, the latch, peak logging, the stream, counters; ft_sequence starts
        again at 0). The source's clock carries on: the load is physical, not the box's.
        """
        new = NetBoxDevice(
            self.source,
            epoch=epoch,
            filter_code=self.filter.code,
            rdt_rate=self.rdt_rate,
            buffer_size=self.buffer_size,
            source_time_offset=self.source_time_offset + (epoch - self.epoch),
        )
        new.calibrations = list(self.calibrations)
        new.slots = [replace(slot) for slot in self.slots]
        new.active_slot = self.active_slot
        new.net_settings = replace(self.net_settings)
        new.rdt_enabled = self.rdt_enabled
        new.monitor.conditions = [replace(c) for c in self.monitor.conditions]
        new.monitor.master_enable = self.monitor.master_enable
        return new

    # --- clock -------------------------------------------------------------------------------
    def seq_at(self, now: float) -> int:
        """Unwrapped internal sample index at ``now`` (7000 per second since the epoch)."""
        return max(0, math.floor((now - self.epoch) * INTERNAL_RATE_HZ))

    def unwrap(self, ft_sequence: int) -> int:
        """Unwrapped index of a wrapped u32 ft_sequence, taken nearest to the last evaluation."""
        d = (ft_sequence - self._last_seq) % _U32
        if d >= _U32 // 2:
            d -= _U32
        return max(0, self._last_seq + d)

    # --- calibration and slots ---------------------------------------------------------------
    @property
    def calibration(self) -> Calibration:
        """The calibration in its own units (netftcalapi.xml)."""
        return self.calibrations[self.slots[self.active_slot].calsel]

    def slot_calibration(self, index: int | None = None) -> Calibration:
        """The calibration seen through a slot's units (cfgcpf/cfgcpt, cfgmr)."""
        slot = self.slots[self.active_slot if index is None else index]
        cal = self.calibrations[slot.calsel]
        fu, tu = ForceUnit(slot.force_units), TorqueUnit(slot.torque_units)
        if fu == cal.force_units and tu == cal.torque_units:
            return cal
        return cal.with_units(fu, tu)

    def _cache(self) -> _SlotCache:
        if self._slot_cache is None:
            slot = self.slots[self.active_slot]
            cal = self.slot_calibration()
            m = tool_wrench_matrix(slot.transform, slot.dist_units, slot.angle_units)
            k32 = cal.counts_per_unit / cal.unit_si
            k16 = k32 / np.asarray(cal.scale_factors, dtype=np.float64)
            base = self.calibration
            ratings = np.abs(np.asarray(base.max_rating, dtype=np.float64)) * base.unit_si
            self._slot_cache = _SlotCache(
                calibration=cal,
                matrix=None if m is None else m.tolist(),
                k32=k32.tolist(),
                k16=k16.tolist(),
                ratings_si=ratings.tolist(),
            )
        return self._slot_cache

    def settings_changed(self) -> None:
        """Call after changing slots/units/transform directly: drops cached conversions."""
        self._slot_cache = None
        self._last = None

    def monitor_changed(self) -> None:
        """Call after changing monitor conditions directly: the next sample re-evaluates them
        even within the same 1/7000 s sample period (the cached sample predates the change)."""
        self._last = None

    def select_slot(self, index: int) -> None:
        if not 0 <= index < N_SLOTS:
            raise ValueError(f"setcfgsel={index}: allowed 0..{N_SLOTS - 1}")
        self.active_slot = index
        self.settings_changed()

    def write_transform(self, dist_units: int, angle_units: int, values: Sequence[float]) -> None:
        """WRITETRANSFORM / cfgtfx on the active slot (values in the given unit codes)."""
        tool_wrench_matrix(values, dist_units, angle_units)  # validates
        slot = self.slots[self.active_slot]
        slot.dist_units, slot.angle_units = dist_units, angle_units
        slot.transform = tuple(float(v) for v in values)
        self.settings_changed()

    # --- commands ----------------------------------------------------------------------------
    def bias(self, now: float) -> None:
        """Software bias (RDT 0x0042, READFT bit 0): zero the current load."""
        self._advance(self.seq_at(now))
        y = self.filter.output
        self._bias_S = [float(v) for v in (y if y is not None else self._raw_S)]
        self.counters.biases += 1
        self._last = None

    @property
    def bias_S(self) -> FloatArray:
        """The stored bias in the sensor frame (N, N·m)."""
        return np.array(self._bias_S)

    def bias_counts16(self) -> Six:
        """The bias as 6 int16 values (setbias), in the calibration's 16-bit counts."""
        return self.calibration.si_to_counts16(self._bias_S)

    def set_bias_counts16(self, values: Sequence[int]) -> None:
        """setting.cgi setbias0..5 (16-bit counts of the calibration; all zero removes it)."""
        self._bias_S = [float(v) for v in self.calibration.counts16_to_si(tuple(values))]
        self._last = None

    def reset_latch(self) -> None:
        """RDT 0x0041 / READFT sysCommands bit 1."""
        self.monitor.reset_latch()
        self.counters.latch_resets += 1
        self._last = None

    def set_filter(self, code: int) -> None:
        self.filter.set_code(code)
        self._last = None

    def set_rdt(
        self,
        *,
        rate: int | None = None,
        buffer_size: int | None = None,
        enabled: bool | None = None,
    ) -> None:
        if rate is not None:
            if not 1 <= rate <= INTERNAL_RATE_HZ:
                raise ValueError(f"comrdtrate={rate}: allowed 1..{INTERNAL_RATE_HZ}")
            self.rdt_rate = rate
        if buffer_size is not None:
            if not 1 <= buffer_size <= MAX_RECORDS_PER_DATAGRAM:
                raise ValueError(f"comrdtbsiz={buffer_size}: allowed 1..{MAX_RECORDS_PER_DATAGRAM}")
            self.buffer_size = buffer_size
        if enabled is not None:
            self.rdt_enabled = enabled
        for listener in list(self.rdt_listeners):
            listener()

    # --- sampling ----------------------------------------------------------------------------
    def _advance(self, seq: int) -> None:
        n = seq - self._last_seq
        if n < 0:
            return  # an older query (e.g. a late RDT record): keep the newest state
        t = seq / INTERNAL_RATE_HZ
        raw = self.source.wrench_S(t + self.source_time_offset)
        faults = self.faults
        if faults is not None and self.epoch + t >= faults.first:
            raw = faults.wrench_S(self.epoch + t, seq, raw)
        self._raw_S = raw
        self.filter.update(raw, n)
        self._last_seq = seq

    def source_changed(self) -> None:
        """The source's value changed (a gauge sample arrived): the next query at the current
        instant reads it, instead of returning the sample cached before the change."""
        self._last = None

    def sample_at(self, now: float) -> Sample:
        """The sample at ``now`` (TCP READFT, XML runft)."""
        return self.sample_seq(self.seq_at(now))

    def sample_wrapped(self, ft_sequence: int) -> tuple[int, Six]:
        """RdtServerSession's ``sample`` callback: (status32, counts6) for a wrapped ft_sequence."""
        s = self.sample_seq(self.unwrap(ft_sequence))
        return s.status, s.counts

    def sample_seq(self, seq: int) -> Sample:
        """The sample at unwrapped internal index ``seq``."""
        last = self._last
        if last is not None and seq <= self._last_seq:
            # Same instant (or an older one, e.g. a late record): the state has not moved.
            if seq == self._last_seq:
                return last
            return Sample(seq % _U32, last.status, last.counts, last.counts16)
        self._advance(seq)
        cache = self._cache()
        raw = self._raw_S
        y = self.filter.output
        w = [a - b for a, b in zip(y if y is not None else raw, self._bias_S, strict=True)]
        m = cache.matrix
        if m is not None:
            w = [sum(r[j] * w[j] for j in range(6)) for r in m]
        counts = _counts(w, cache.k32, *_I32)
        counts16 = _counts(w, cache.k16, *_I16)
        status = 0
        faults = self.faults
        if faults is not None and (t := self.epoch + seq / INTERNAL_RATE_HZ) >= faults.first:
            status = faults.status(t, seq)
            if faults.trip(t, seq):
                self.monitor.latched = True  # as if a condition had held
        if any(abs(x) > r for x, r in zip(raw, cache.ratings_si, strict=True)):
            # Choice: saturation also sets the error roll-up bit 31 (it is an error condition).
            status |= st.SATURATION | st.ERROR
            self.counters.saturated_samples += 1
        if self.monitor.evaluate(counts16):
            # 0x80010000 is the documented healthy "condition latched" word
            # (netft-protocol.md §6.1).
            status |= st.LATCHED | st.ERROR
        if self.peak_logging:
            self._track_peaks(counts)
        self.counters.samples += 1
        out = Sample(ft_sequence=seq % _U32, status=status, counts=counts, counts16=counts16)
        self._last = out
        return out

    def _track_peaks(self, counts: Sequence[int]) -> None:
        if self._peak_max is None or self._peak_min is None:
            self._peak_max, self._peak_min = list(counts), list(counts)
            return
        for i, c in enumerate(counts):
            self._peak_max[i] = max(self._peak_max[i], c)
            self._peak_min[i] = min(self._peak_min[i], c)

    def peaks(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """(runpkmx, runpkmn) counts since peak logging was enabled (zeros when off)."""
        if self._peak_max is None or self._peak_min is None:
            return (0,) * 6, (0,) * 6
        return tuple(self._peak_max), tuple(self._peak_min)

    def set_peak_logging(self, on: bool) -> None:
        self.peak_logging = on
        if on:
            self._peak_max = self._peak_min = None
