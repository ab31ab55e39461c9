"""The faults the emulated box can be told to commit: one frozen, validated dataclass per kind.

Times are seconds. ``at`` counts from the moment the fault is handed to the box (the box's
start for a scenario file, the call for a fault injected at run time); ``duration`` is the
length of its window (None: until it is cleared, or until ``count`` items were hit).

Faults that pick items (datagrams, answers, acknowledgements) choose them by a seeded,
stateless rule (netbox_server/faults/select.py): ``indices`` names the items exactly, otherwise
each item is hit with probability ``rate`` (default 1: every item in the window); ``count``
ends the fault after that many hits. The item's index is what the client can see:

* RDT: the rdt_sequence of the datagram's first record (it restarts at 1 with every stream);
* TCP: the answer's ordinal on its connection (1 = the answer to the first command);
* gauge link: the gauge sample's sequence number.

`fault_from_table` builds a fault from a TOML or JSON table (``kind`` plus the fields); every
bad value raises ConfigError naming the field and its allowed range.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any, ClassVar, cast

from netbox_server.config import ConfigError, parse_noise
from protocol import status as st

__all__ = [
    "AXES",
    "FAULT_KINDS",
    "Drift",
    "Fault",
    "GaugeAckDelay",
    "GaugeAckDrop",
    "HttpDown",
    "HttpSlow",
    "NoiseBurst",
    "RdtDelay",
    "RdtDrop",
    "RdtDuplicate",
    "RdtReorder",
    "RdtStall",
    "Reboot",
    "Saturate",
    "Selecting",
    "StatusBits",
    "TcpCut",
    "TcpLate",
    "TcpReset",
    "ThresholdTrip",
    "fault_from_table",
    "fault_to_table",
]

AXES = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")
MAX_DELAY_S = 10.0
MAX_WINDOW_S = 3600.0 * 24
MAX_INDICES = 100_000
_STATUS_NAMES = {name: getattr(st, name) for name in st.__all__ if name.isupper()}


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)  # normalising a frozen dataclass's field


def _finite(v: object) -> bool:
    """A real number that is finite as a float (a JSON integer may be too large for one)."""
    if not isinstance(v, int | float) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def _number(name: str, v: object, lo: float, hi: float, *, lo_open: bool = False) -> float:
    ok = _finite(v)
    if ok:
        x = float(v)  # type: ignore[arg-type]
        ok = (lo < x if lo_open else lo <= x) and x <= hi
    if not ok:
        low = f"> {lo:g}" if lo_open else f">= {lo:g}"
        raise ConfigError(name, repr(v), f"a number {low} and <= {hi:g} (s)")
    return float(v)  # type: ignore[arg-type]


def _integer(name: str, v: object, lo: int, hi: int) -> int:
    if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
        raise ConfigError(name, repr(v), f"an integer {lo}..{hi}")
    return v


def _axis(v: object) -> int:
    if isinstance(v, str) and v in AXES:
        return AXES.index(v)
    if isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 5:
        return v
    raise ConfigError("axis", repr(v), f"{'|'.join(AXES)} or 0..5")


def _bits(v: object) -> int:
    items: Sequence[object] = v if isinstance(v, list | tuple) else [v]
    out = 0
    for item in items:
        if isinstance(item, str) and item.upper() in _STATUS_NAMES:
            out |= _STATUS_NAMES[item.upper()]
        elif isinstance(item, int) and not isinstance(item, bool) and 0 < item <= 0xFFFFFFFF:
            out |= item
        else:
            raise ConfigError(
                "bits", repr(v), "an integer 1..0xFFFFFFFF or names like ANALOG_BOARD_ERROR"
            )
    return out


def _six(name: str, v: object) -> tuple[float, ...]:
    if isinstance(v, int | float) and not isinstance(v, bool):
        v = [v]
    if not isinstance(v, list | tuple):
        raise ConfigError(name, repr(v), "6 numbers")
    try:
        return tuple(float(x) for x in v)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(name, repr(v), "6 numbers") from None


def _sigma(v: object) -> tuple[float, ...]:
    try:
        return parse_noise(v)
    except ConfigError as e:
        raise ConfigError("sigma", e.value, e.allowed) from None


def _indices(v: object) -> tuple[int, ...]:
    if not isinstance(v, list | tuple):
        raise ConfigError("indices", repr(v), "a list of integers")
    return tuple(v)  # validated by the dataclass


@dataclass(frozen=True, kw_only=True)
class Fault:
    """A fault with a window: from ``at`` (s after it is handed to the box) for ``duration``."""

    KIND: ClassVar[str] = ""
    #: False for instantaneous faults (a reset, a reboot, a latch trip): no window.
    WINDOWED: ClassVar[bool] = True
    DURATION_REQUIRED: ClassVar[bool] = False

    at: float = 0.0
    duration: float | None = None

    def __post_init__(self) -> None:
        _set(self, "at", _number("at", self.at, 0.0, MAX_WINDOW_S))
        if self.duration is not None:
            if not self.WINDOWED:
                raise ConfigError("duration", repr(self.duration), f"absent for {self.KIND}")
            _set(
                self,
                "duration",
                _number("duration", self.duration, 0.0, MAX_WINDOW_S, lo_open=True),
            )
        elif self.DURATION_REQUIRED:
            raise ConfigError("duration", None, f"a number > 0 (s), required by {self.KIND}")


@dataclass(frozen=True, kw_only=True)
class Selecting(Fault):
    """A fault that hits chosen items: exact ``indices``, or each with probability ``rate``."""

    rate: float | None = None
    indices: Sequence[int] | None = None  # stored as a tuple
    seed: int | None = None  # None: the box's seed
    count: int | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.indices is not None:
            _set(self, "indices", _indices(self.indices))
        if self.rate is not None and self.indices is not None:
            raise ConfigError("rate", repr(self.rate), "absent when indices are given")
        if self.rate is not None:
            r = self.rate
            if not isinstance(r, int | float) or isinstance(r, bool) or not 0.0 <= r <= 1.0:
                raise ConfigError("rate", repr(r), "a probability 0..1")
            _set(self, "rate", float(r))
        if self.indices is not None:
            idx = self.indices
            if (
                not isinstance(idx, tuple)
                or not 1 <= len(idx) <= MAX_INDICES
                or not all(isinstance(i, int) and not isinstance(i, bool) for i in idx)
                or not all(0 <= i < 2**32 for i in idx)
            ):
                shown = repr(idx) if len(idx) <= 8 else f"<{len(idx)} values>"
                raise ConfigError("indices", shown, f"1..{MAX_INDICES} integers 0..{2**32 - 1}")
        if self.seed is not None:
            _integer("seed", self.seed, 0, 2**63 - 1)
        if self.count is not None:
            _integer("count", self.count, 1, 2**31 - 1)

    @property
    def probability(self) -> float:
        """The rate, 1.0 when neither rate nor indices were given."""
        return 1.0 if self.rate is None else float(self.rate)


# --- RDT ------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class RdtDrop(Selecting):
    """Datagrams not sent (the client counts a gap)."""

    KIND: ClassVar[str] = "rdt_drop"


@dataclass(frozen=True, kw_only=True)
class RdtDuplicate(Selecting):
    """Datagrams sent ``copies`` extra times, right after the original."""

    KIND: ClassVar[str] = "rdt_duplicate"
    copies: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        _integer("copies", self.copies, 1, 10)


@dataclass(frozen=True, kw_only=True)
class RdtReorder(Selecting):
    """A datagram held back and sent after the next ``depth`` datagrams (or after 50 ms)."""

    KIND: ClassVar[str] = "rdt_reorder"
    depth: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        _integer("depth", self.depth, 1, 100)


@dataclass(frozen=True, kw_only=True)
class RdtDelay(Selecting):
    """Datagrams sent ``delay`` seconds late (later ones overtake them; rate 1 keeps order)."""

    KIND: ClassVar[str] = "rdt_delay"
    delay: float = 0.01

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "delay", _number("delay", self.delay, 0.0, MAX_DELAY_S, lo_open=True))


STALL_THEN = ("skip", "burst")


@dataclass(frozen=True, kw_only=True)
class RdtStall(Fault):
    """The stream stops for ``duration``; then the missed records are skipped (their
    rdt_sequence numbers are never sent) or sent at once in a burst."""

    KIND: ClassVar[str] = "rdt_stall"
    DURATION_REQUIRED: ClassVar[bool] = True
    then: str = "skip"

    def __post_init__(self) -> None:
        super().__post_init__()
        assert self.duration is not None
        if self.duration > 60.0:
            raise ConfigError("duration", repr(self.duration), "a number > 0 and <= 60 (s)")
        if self.then not in STALL_THEN:
            raise ConfigError("then", repr(self.then), "|".join(STALL_THEN))


# --- TCP ------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class TcpLate(Selecting):
    """Answers written ``delay`` seconds late (TCP order is kept: later answers wait too)."""

    KIND: ClassVar[str] = "tcp_late"
    delay: float = 0.05

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "delay", _number("delay", self.delay, 0.0, MAX_DELAY_S, lo_open=True))


@dataclass(frozen=True, kw_only=True)
class TcpCut(Selecting):
    """An answer cut short: its first ``keep`` bytes are sent, then the connection is closed."""

    KIND: ClassVar[str] = "tcp_cut"
    keep: int = 8

    def __post_init__(self) -> None:
        super().__post_init__()
        _integer("keep", self.keep, 0, 15)


@dataclass(frozen=True, kw_only=True)
class TcpReset(Fault):
    """Every open TCP connection is reset (RST) at ``at``."""

    KIND: ClassVar[str] = "tcp_reset"
    WINDOWED: ClassVar[bool] = False


# --- HTTP -----------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class HttpSlow(Fault):
    """Every HTTP response in the window waits ``delay`` seconds first."""

    KIND: ClassVar[str] = "http_slow"
    delay: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "delay", _number("delay", self.delay, 0.0, MAX_DELAY_S, lo_open=True))


@dataclass(frozen=True, kw_only=True)
class HttpDown(Fault):
    """The HTTP listener is closed for the window (connections refused), then back."""

    KIND: ClassVar[str] = "http_down"
    DURATION_REQUIRED: ClassVar[bool] = True


# --- the whole box --------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Reboot(Fault):
    """Every socket closed at ``at``; back after ``down`` seconds on the same ports, with the
    box's counters reset (ft_sequence from 0, bias, latch and stream gone; saved settings
    kept)."""

    KIND: ClassVar[str] = "reboot"
    WINDOWED: ClassVar[bool] = False
    down: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "down", _number("down", self.down, 0.0, 60.0))


# --- the gauges and the status word ---------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Saturate(Fault):
    """One gauge axis reads ``value`` (N or N·m; default 1.25 x its rating) in the window, so
    the box flags saturation (status bit 17) and clips the counts."""

    KIND: ClassVar[str] = "saturate"
    axis: int | str = 2  # Fx..Tz or 0..5; stored as 0..5
    value: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "axis", _axis(self.axis))

    @property
    def axis_index(self) -> int:
        """The axis, 0..5 (Fx..Tz)."""
        return cast(int, self.axis)
        if self.value is not None:
            if not _finite(self.value):
                raise ConfigError("value", repr(self.value), "a finite number (N or N·m)")
            _set(self, "value", float(self.value))


@dataclass(frozen=True, kw_only=True)
class ThresholdTrip(Fault):
    """The monitor latches (status bit 16) at the first sample at or after ``at``, as if a
    condition had held; it stays latched until a client resets it (RDT 0x0041, READFT bit 1)."""

    KIND: ClassVar[str] = "threshold_trip"
    WINDOWED: ClassVar[bool] = False


@dataclass(frozen=True, kw_only=True)
class StatusBits(Fault):
    """``bits`` OR-ed into every sample's status word in the window; any error bit also sets
    the roll-up bit 31, as the box does."""

    KIND: ClassVar[str] = "status_bits"
    bits: int | str | Sequence[int | str] = st.ANALOG_BOARD_ERROR  # stored as an int

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "bits", _bits(self.bits))

    @property
    def mask(self) -> int:
        """The bits as one 32-bit mask."""
        return cast(int, self.bits)


@dataclass(frozen=True, kw_only=True)
class Drift(Fault):
    """An offset creeping with time: ``per_s`` (N/s, N·m/s per axis) x seconds since ``at``,
    added to what the gauges feel while the fault lasts."""

    KIND: ClassVar[str] = "drift"
    per_s: Sequence[float] = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)  # stored as a tuple

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "per_s", _six("per_s", self.per_s))
        p = self.per_s
        if not isinstance(p, tuple) or len(p) != 6 or not all(_finite(x) for x in p):
            raise ConfigError("per_s", repr(p), "6 finite numbers (N/s, N·m/s)")


@dataclass(frozen=True, kw_only=True)
class NoiseBurst(Fault):
    """Gaussian noise of ``sigma`` (N, N·m per axis) added in the window; the values depend
    only on the seed and the sample index, so they repeat from run to run."""

    KIND: ClassVar[str] = "noise_burst"
    sigma: float | Sequence[float] = (1.0, 1.0, 1.0, 0.01, 0.01, 0.01)  # 1, 2 or 6 values
    seed: int | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (isinstance(self.sigma, tuple) and len(self.sigma) == 6):
            _set(self, "sigma", _sigma(self.sigma))
        s = self.sigma
        if not isinstance(s, tuple) or len(s) != 6 or not all(_finite(x) and x >= 0 for x in s):
            raise ConfigError("sigma", repr(s), "6 numbers >= 0 (N, N·m)")
        if self.seed is not None:
            _integer("seed", self.seed, 0, 2**63 - 1)


# --- the gauge link (emulation only) --------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class GaugeAckDrop(Selecting):
    """Gauge samples applied but not acknowledged (a controller on simulated time waits, then
    gives up and its reading ages)."""

    KIND: ClassVar[str] = "gauge_ack_drop"


@dataclass(frozen=True, kw_only=True)
class GaugeAckDelay(Selecting):
    """Gauge acknowledgements sent ``delay`` seconds late."""

    KIND: ClassVar[str] = "gauge_ack_delay"
    delay: float = 0.01

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "delay", _number("delay", self.delay, 0.0, MAX_DELAY_S, lo_open=True))


FAULT_KINDS: dict[str, type[Fault]] = {
    k.KIND: k
    for k in (
        RdtDrop,
        RdtDuplicate,
        RdtReorder,
        RdtDelay,
        RdtStall,
        TcpLate,
        TcpCut,
        TcpReset,
        HttpSlow,
        HttpDown,
        Reboot,
        Saturate,
        ThresholdTrip,
        StatusBits,
        Drift,
        NoiseBurst,
        GaugeAckDrop,
        GaugeAckDelay,
    )
}


# --- tables (TOML, JSON) --------------------------------------------------------------------
def fault_from_table(table: Mapping[str, Any]) -> Fault:
    """A fault from ``{"kind": ..., field: value, ...}`` (TOML or JSON); ConfigError names the
    bad field and what it allows."""
    if not isinstance(table, Mapping):
        raise ConfigError("fault", repr(table), "a table with a kind and its fields")
    kind = table.get("kind")
    if not isinstance(kind, str) or kind not in FAULT_KINDS:
        raise ConfigError("kind", repr(kind), "|".join(FAULT_KINDS))
    cls = FAULT_KINDS[kind]
    known = {f.name for f in fields(cls)}
    values: dict[str, Any] = {}
    for key, raw in table.items():
        if key == "kind":
            continue
        if key not in known:
            names = ", ".join(sorted(known))
            raise ConfigError(key, repr(raw), f"one of the fields of {kind}: {names}")
        values[key] = raw  # the dataclass converts (axis names, bit names, lists)
    try:
        return cls(**values)
    except TypeError as e:  # a value of a type no check above expected
        raise ConfigError(kind, repr(dict(table)), f"the fields of {kind} ({e})") from None


def fault_to_table(fault: Fault) -> dict[str, Any]:
    """The JSON/TOML table of a fault (None fields left out); `fault_from_table` reads it back."""
    out: dict[str, Any] = {"kind": fault.KIND}
    for key, value in asdict(fault).items():
        if value is None:
            continue
        out[key] = list(value) if isinstance(value, tuple) else value
    return out
