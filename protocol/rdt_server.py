"""Sans-I/O RDT server session: what the box sends, to whom, and when.

The transport feeds received datagrams (`receive_datagram`) and asks, whenever it wakes, for the
datagrams now due (`datagrams_to_send(now)`) and when to wake next (`next_deadline()`). Time is
always passed in (seconds on the transport's clock); `epoch` is the box's power-up time on that
clock, so ft_sequence = floor((now - epoch) * 7000) mod 2**32.

Behaviour (netft-protocol.md §2, §7):
- Start commands (0x0001/0x0002/0x0004: one record per datagram; 0x0003: `buffer_size` records per
  datagram) restart rdt_sequence at 1 and send to the command's source address, or to the
  destination of an extended request. A later start from anyone takes over the stream.
- 0x0000 stops. 0x0041 / 0x0042 produce an event for the device model, get no reply and neither
  stop nor redirect the stream.
- `sample_count` N > 0 ends the stream after N *records* (also in buffered mode, as AXPY does;
  the reference leaves records-vs-datagrams open). The last buffered datagram may be short.
- Records are paced on absolute deadlines: record k of a stream is sampled at
  start + k / effective_rate; a datagram is due when its last record's time is reached. If the
  transport calls late and more than `max_burst` datagrams are overdue, the missed ones are
  skipped (their rdt_sequence numbers are not sent, so a client sees them as lost, as it would see
  a real box's lost datagrams) and only the newest due datagram is sent: no catch-up floods.
  Skipped records count toward N, so a finite stream still ends on time.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from protocol.errors import FieldValueError, LocalProtocolError, RemoteProtocolError
from protocol.rdt import (
    MAX_RECORDS_PER_DATAGRAM,
    RECORD_STRUCT,
    RdtCommand,
    decode_request,
)

__all__ = [
    "INTERNAL_RATE_HZ",
    "BiasRequested",
    "LatchResetRequested",
    "RdtServerEvent",
    "RdtServerSession",
    "RequestRejected",
    "StreamMode",
    "StreamStarted",
    "StreamStopped",
    "effective_rate_hz",
    "rate_divisor",
]

INTERNAL_RATE_HZ = 7000
_U32 = 2**32
_EPS = 1e-9  # s; a transport that wakes exactly at next_deadline() must get its datagram

Address = tuple[str, int]
Sampler = Callable[[int], tuple[int, tuple[int, ...]]]


def rate_divisor(requested_hz: int) -> int:
    """Internal samples per output record: ceil(7000 / requested) (the box rounds the rate up)."""
    if isinstance(requested_hz, bool) or not isinstance(requested_hz, int):
        raise FieldValueError("comrdtrate", requested_hz, f"integer 1..{INTERNAL_RATE_HZ}")
    if not 1 <= requested_hz <= INTERNAL_RATE_HZ:
        raise FieldValueError("comrdtrate", requested_hz, f"1..{INTERNAL_RATE_HZ}")
    return -(-INTERNAL_RATE_HZ // requested_hz)


def effective_rate_hz(requested_hz: int) -> float:
    """The rate the box really streams at: 7000 / ceil(7000 / requested), in Hz."""
    return INTERNAL_RATE_HZ / rate_divisor(requested_hz)


class StreamMode(Enum):
    IDLE = "idle"
    REALTIME = "realtime"
    BUFFERED = "buffered"


@dataclass(frozen=True)
class StreamStarted:
    destination: Address
    mode: StreamMode
    sample_count: int  # records; 0 = until stopped


@dataclass(frozen=True)
class StreamStopped:
    reason: str


@dataclass(frozen=True)
class BiasRequested:
    source: Address


@dataclass(frozen=True)
class LatchResetRequested:
    source: Address


@dataclass(frozen=True)
class RequestRejected:
    source: Address
    reason: str


RdtServerEvent = (
    StreamStarted | StreamStopped | BiasRequested | LatchResetRequested | RequestRejected
)

_STARTS = {
    RdtCommand.START_SINGLE_BLOCK: StreamMode.REALTIME,
    RdtCommand.START_REALTIME: StreamMode.REALTIME,
    RdtCommand.START_MULTI_UNIT: StreamMode.REALTIME,
    RdtCommand.START_BUFFERED: StreamMode.BUFFERED,
}


class RdtServerSession:
    """The box side of RDT, without sockets or clocks.

    `sample(ft_sequence) -> (status32, counts6)` is called once per record sent, with the
    ft_sequence of that record's sample time; counts are int32 in the box's configured units.
    """

    def __init__(
        self,
        *,
        epoch: float,
        sample: Sampler,
        rate_hz: int = INTERNAL_RATE_HZ,
        buffer_size: int = 1,
        max_burst: int = 2,
    ) -> None:
        self._epoch = float(epoch)
        self._sample = sample
        self._divisor = rate_divisor(rate_hz)
        self._rate_hz = rate_hz
        self._buffer_size = 1
        self.set_buffer_size(buffer_size)
        if max_burst < 1:
            raise FieldValueError("max_burst", max_burst, ">= 1")
        self._max_burst = max_burst
        self._mode = StreamMode.IDLE
        self._destination: Address | None = None
        self._sample_count = 0
        self._next_slot = 0  # index (0-based) of the next record of the current stream
        # slot k is sampled at anchor_t + (k - anchor_slot) * divisor / 7000
        self._anchor_t = 0.0
        self._anchor_slot = 0
        self._anchor_ft = 0
        self._records_sent = 0
        self._records_skipped = 0
        self._datagrams_sent = 0

    # -- properties ------------------------------------------------------------------------
    @property
    def mode(self) -> StreamMode:
        return self._mode

    @property
    def destination(self) -> Address | None:
        """Where the current (or last) stream goes."""
        return self._destination

    @property
    def records_sent(self) -> int:
        """Records handed to the transport in the current (or last) stream."""
        return self._records_sent

    @property
    def records_skipped(self) -> int:
        """Records of the current (or last) stream skipped because the transport was late."""
        return self._records_skipped

    @property
    def datagrams_sent(self) -> int:
        """Datagrams handed to the transport since this session was created."""
        return self._datagrams_sent

    @property
    def rate_hz(self) -> int:
        """The requested rate (comrdtrate); see `effective_rate_hz` for the real one."""
        return self._rate_hz

    @property
    def effective_rate_hz(self) -> float:
        return INTERNAL_RATE_HZ / self._divisor

    @property
    def buffer_size(self) -> int:
        return self._buffer_size

    @property
    def max_burst(self) -> int:
        """Overdue datagrams sent at one call before the older ones are skipped."""
        return self._max_burst

    @max_burst.setter
    def max_burst(self, n: int) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise FieldValueError("max_burst", n, ">= 1")
        self._max_burst = n

    @property
    def sample_count(self) -> int:
        """N of the current stream in records (0 = until stopped)."""
        return self._sample_count

    # -- clock -----------------------------------------------------------------------------
    def ft_sequence_at(self, now: float) -> int:
        """Internal 7000 Hz sample counter at `now`: floor((now - epoch) * 7000) mod 2**32."""
        return math.floor((now - self._epoch) * INTERNAL_RATE_HZ) % _U32

    # -- configuration ---------------------------------------------------------------------
    def set_rate(self, hz: int, now: float) -> None:
        """Change comrdtrate; a running stream continues from `now` at the new rate."""
        divisor = rate_divisor(hz)
        if self._mode is not StreamMode.IDLE:
            t = now
            if self._next_slot > self._anchor_slot:  # keep one new period after the last record
                t = max(now, self._slot_time(self._next_slot - 1) + divisor / INTERNAL_RATE_HZ)
            self._anchor(t, self._next_slot, divisor)
        self._divisor = divisor
        self._rate_hz = hz

    def set_buffer_size(self, n: int) -> None:
        """Change comrdtbsiz (1..40 records per buffered datagram); applies to the next one."""
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_RECORDS_PER_DATAGRAM:
            raise FieldValueError("comrdtbsiz", n, f"1..{MAX_RECORDS_PER_DATAGRAM}")
        self._buffer_size = n

    # -- input -----------------------------------------------------------------------------
    def receive_datagram(self, data: bytes, source: Address, now: float) -> list[RdtServerEvent]:
        """Handle one received UDP payload from `source`. Never raises on bad bytes."""
        try:
            req = decode_request(data)
        except RemoteProtocolError as exc:
            return [RequestRejected(source, str(exc))]
        cmd = req.command
        if cmd is RdtCommand.STOP:
            was = self._mode
            self._mode = StreamMode.IDLE
            return [StreamStopped("stop command")] if was is not StreamMode.IDLE else []
        if cmd is RdtCommand.SET_BIAS:
            return [BiasRequested(source)]
        if cmd is RdtCommand.RESET_LATCH:
            return [LatchResetRequested(source)]
        mode = _STARTS[cmd]
        destination = req.destination if req.destination is not None else source
        self._mode = mode
        self._destination = destination
        self._sample_count = req.sample_count
        self._next_slot = 0
        self._records_sent = 0
        self._records_skipped = 0
        self._anchor(now, 0, self._divisor)
        return [StreamStarted(destination, mode, req.sample_count)]

    # -- output ----------------------------------------------------------------------------
    def next_deadline(self) -> float | None:
        """When the next datagram is due (transport clock, s), or None when idle."""
        if self._mode is StreamMode.IDLE:
            return None
        return self._slot_time(self._next_slot + self._group_size() - 1)

    def datagrams_to_send(self, now: float) -> list[tuple[bytes, Address]]:
        """The datagrams due at `now`, in order, each with its destination."""
        if self._mode is StreamMode.IDLE or self._destination is None:
            return []
        self._skip_if_late(now)
        out: list[tuple[bytes, Address]] = []
        while self._mode is not StreamMode.IDLE:
            n = self._group_size()
            if self._slot_time(self._next_slot + n - 1) > now + _EPS:
                break
            out.append((self._build(n), self._destination))
            if self._sample_count and self._next_slot >= self._sample_count:
                self._mode = StreamMode.IDLE
        self._datagrams_sent += len(out)
        return out

    # -- internals -------------------------------------------------------------------------
    def _anchor(self, t: float, slot: int, divisor: int) -> None:
        self._anchor_t = t
        self._anchor_slot = slot
        self._anchor_ft = self.ft_sequence_at(t)
        self._divisor = divisor

    def _slot_time(self, slot: int) -> float:
        return self._anchor_t + (slot - self._anchor_slot) * self._divisor / INTERNAL_RATE_HZ

    def _group_size(self) -> int:
        n = self._buffer_size if self._mode is StreamMode.BUFFERED else 1
        if self._sample_count:
            n = min(n, self._sample_count - self._next_slot)
        return n

    def _last_due_slot(self, now: float) -> int:
        elapsed = (now + _EPS - self._anchor_t) * INTERNAL_RATE_HZ / self._divisor
        return self._anchor_slot + math.floor(elapsed)

    def _skip_if_late(self, now: float) -> None:
        last_due = self._last_due_slot(now)
        if self._sample_count:
            last_due = min(last_due, self._sample_count - 1)
        due_records = last_due - self._next_slot + 1
        if due_records <= 0:
            return
        size = self._buffer_size if self._mode is StreamMode.BUFFERED else 1
        due_groups = (
            -(-due_records // size)
            if self._sample_count and last_due == self._sample_count - 1
            else due_records // size
        )
        if due_groups <= self._max_burst:
            return
        skip = (due_groups - 1) * size
        self._next_slot += skip
        self._records_skipped += skip

    def _build(self, n: int) -> bytes:
        parts = []
        pack = RECORD_STRUCT.pack
        for _ in range(n):
            slot = self._next_slot
            ft = (self._anchor_ft + (slot - self._anchor_slot) * self._divisor) % _U32
            status, counts = self._sample(ft)
            try:
                parts.append(pack((slot + 1) % _U32, ft, status & 0xFFFFFFFF, *counts))
            except struct.error as exc:
                raise LocalProtocolError(
                    f"sample({ft}) gave an unencodable record: {exc}"
                ) from None
            self._next_slot = slot + 1
        self._records_sent += n
        return b"".join(parts)
