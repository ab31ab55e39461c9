"""RDT over UDP: asyncio-dgram adapter around protocol's sans-I/O RdtServerSession.

Pacing uses the session's absolute deadlines (epoch + k / rate), never "sleep(period)": at each
wake-up every record that is due is sent, so no record is lost to timer jitter and the count
over any long interval is rate x time. Three pacing settings (Linux timerfd for the last two):

* ``pace_us=0`` (default): asyncio's timers, millisecond-granular (epoll), so at 7000 Hz a
  wake-up sends the ~7 records due since the last; the newest record is up to ~1 ms old.
* ``pace_us=N`` (50..1000): a periodic timerfd ticks every N µs on a grid anchored at start;
  each tick sends the records due by then (~N x rate / 1e6 of them). When the next record is
  more than one tick away (low rates) the timer is armed once, at the first tick at or after it.
* ``use_timerfd`` (``--timerfd``): pace at the record period: a one-shot timerfd at each
  record's own deadline, one wake-up per record (143 µs at 7000 Hz; most CPU).

Malformed datagrams are dropped and counted by reason; they never reach the stream's state.

Faults (netbox_server/faults/): with a fault path attached, every batch of due datagrams goes
through it (drop, duplicate, reorder, delay), and a stall window stops the pacer, then skips or
bursts what it missed. Without one (``faults`` None) the path costs one attribute test per
wake-up.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import struct
from collections.abc import Callable
from typing import cast

import asyncio_dgram

from common.timerfd import LoopTimer
from netbox_server.device import NetBoxDevice
from netbox_server.faults.armed import ArmedFault
from netbox_server.faults.rdt import RdtFaultPath
from netbox_server.faults.spec import RdtStall
from netbox_server.gauge_transport import trim_backlog
from netbox_server.seen import BoxLog
from netbox_server.stats import ServerStats
from protocol.errors import RemoteProtocolError
from protocol.rdt import (
    EXTENDED_REQUEST_SIZE,
    RDT_HEADER,
    RECORD_SIZE,
    REQUEST_SIZE,
    RdtCommand,
    RdtRequest,
    decode_request,
    encode_request,
)
from protocol.rdt_server import (
    BiasRequested,
    LatchResetRequested,
    RdtServerSession,
    RequestRejected,
    StreamStarted,
    StreamStopped,
)

log = logging.getLogger("netbox_server.rdt")
_HEADER = struct.Struct(">HH")
#: Datagrams the session may send at one wake-up before it skips the overdue ones. asyncio's ms
#: timers make ~7 due per wake-up at 7000 Hz; a loaded machine stalls the process for tens of
#: ms. 350 (50 ms at 7000 Hz) delivers through such a stall instead of losing it (measured:
#: 22-30 ms stalls on the shared machine); longer stalls are skipped, never flooded.
MAX_BURST = 350
#: max_burst for the one call after a stall that ends in a burst: every missed datagram.
BURST_ALL = 1 << 30
_STOP = encode_request(RdtRequest(RdtCommand.STOP))
_KNOWN_COMMANDS = frozenset({0x0000, 0x0001, 0x0002, 0x0003, 0x0004, 0x0041, 0x0042})


def classify(data: bytes) -> str | None:
    """Reason a request datagram is malformed (None = looks like a request)."""
    if len(data) not in (REQUEST_SIZE, EXTENDED_REQUEST_SIZE):
        return "wrong_length"
    header, command = _HEADER.unpack_from(data)
    if header != RDT_HEADER:
        return "bad_header"
    if command & 0x7FFF not in _KNOWN_COMMANDS:
        return "unknown_command"
    return None


class RdtServer:
    """The box's RDT endpoint: one session, one socket, one pacer task."""

    def __init__(
        self,
        device: NetBoxDevice,
        clock: Callable[[], float],
        stats: ServerStats,
        *,
        use_timerfd: bool = False,
        pace_us: int = 0,
        seen: BoxLog | None = None,
    ) -> None:
        """``pace_us`` > 0 wins over ``use_timerfd``; both fall back to asyncio's ms timers
        where timerfd is unavailable (non-Linux). ``seen`` logs the requests."""
        self._device = device
        self._clock = clock
        self._stats = stats
        self._seen = seen
        #: The fault path (set by the fault injector); None: no fault layer.
        self.faults: RdtFaultPath | None = None
        self._after_stall: ArmedFault | None = None
        self.session = RdtServerSession(
            epoch=device.epoch,
            sample=device.sample_wrapped,
            rate_hz=device.rdt_rate,
            buffer_size=device.buffer_size,
            max_burst=MAX_BURST,
        )
        self._stream: asyncio_dgram.DatagramServer | None = None
        self._tasks: list[asyncio.Task[None]] = []
        self._wake: asyncio.Event = asyncio.Event()
        self._use_timerfd = use_timerfd or pace_us > 0
        #: Tick of the periodic pacer (s); 0 = one wake-up per deadline.
        self._pace_s = pace_us * 1e-6
        self._grid_origin = 0.0
        self._periodic = False
        self._timerfd: LoopTimer | None = None
        device.rdt_listeners.append(self._settings_changed)

    async def start(self, host: str, port: int) -> tuple[str, int]:
        self._stream = await asyncio_dgram.bind((host, port))
        loop = asyncio.get_running_loop()
        if self._use_timerfd and LoopTimer.available():
            self._timerfd = LoopTimer(loop)
        elif self._use_timerfd:
            log.warning("timerfd unavailable here: RDT paced on asyncio's millisecond timers")
        self._grid_origin = self._clock()
        self._tasks = [
            loop.create_task(self._receive(self._stream)),
            loop.create_task(self._pace(self._stream)),
        ]
        addr = self._stream.sockname
        return str(addr[0]), int(addr[1])

    async def close(self) -> None:
        for t in self._tasks:
            t.cancel()
        for t in self._tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await t
        if self._timerfd is not None:
            self._timerfd.close()
        if self._stream is not None:
            self._stream.close()
        with contextlib.suppress(ValueError):
            self._device.rdt_listeners.remove(self._settings_changed)

    def _settings_changed(self) -> None:
        """comm.cgi changed rate / buffer size / enable: apply to the running session."""
        now = self._clock()
        d = self._device
        self.session.set_rate(d.rdt_rate, now)
        self.session.set_buffer_size(d.buffer_size)
        dest = self.session.destination
        if not d.rdt_enabled and dest is not None:
            # The session has no stop() of its own: hand it the stop command a client would send.
            self.session.receive_datagram(_STOP, dest, now)
        self._wake.set()

    async def _receive(self, stream: asyncio_dgram.DatagramServer) -> None:
        stats = self._stats
        dev = self._device
        while True:
            try:
                data, peer = await stream.recv()
            except asyncio_dgram.TransportClosed:
                return
            except OSError:
                # ICMP port unreachable from a receiver that went away, reported on this socket.
                stats.drop("icmp_error")
                continue
            trim_backlog(stream, stats, "rdt")
            reason = classify(data)
            if reason is not None:
                stats.drop(reason)
                continue
            if not dev.rdt_enabled:
                # Choice (netft-protocol.md §10: unverified): with comrdte off, requests are
                # ignored.
                stats.drop("rdt_disabled")
                continue
            now = self._clock()
            try:
                host, port = cast(tuple[str, int], peer)
                source = (str(host), int(port))
                events = self.session.receive_datagram(data, source, now)
            except RemoteProtocolError:
                stats.drop("malformed")
                continue
            stats.rdt_requests += 1
            seen = self._seen
            if seen is not None:
                try:
                    req = decode_request(data)
                except RemoteProtocolError:
                    pass  # rejected by the session too: counted below, not a request
                else:
                    seen.rdt_request(now, req.command.name, req.sample_count, source)
            for ev in events:
                if isinstance(ev, BiasRequested):
                    dev.bias(now)
                    if seen is not None:
                        seen.bias(now, "rdt", source)
                elif isinstance(ev, LatchResetRequested):
                    dev.reset_latch()
                    if seen is not None:
                        seen.latch_reset(now, "rdt", source)
                elif isinstance(ev, RequestRejected):
                    stats.drop("rejected")
                    log.debug("RDT request from %s rejected: %s", ev.source, ev.reason)
                elif isinstance(ev, StreamStarted):
                    log.info(
                        "stream %s to %s:%s (%s samples)",
                        ev.mode.name,
                        *ev.destination,
                        ev.sample_count or "infinite",
                    )
                elif isinstance(ev, StreamStopped):
                    log.info("stream stopped (%s)", ev.reason)
            self._wake.set()

    async def _sleep_paced(self, tfd: LoopTimer, deadline: float | None) -> None:
        """Periodic pacing: sleep to the first grid tick at or after ``deadline``."""
        pace = self._pace_s
        if deadline is None:
            if self._periodic:
                tfd.disarm()
                self._periodic = False
            await self._wake.wait()
            return
        now = self._clock()
        k = math.ceil((deadline - self._grid_origin) / pace - 1e-6)
        tick = self._grid_origin + k * pace
        if tick - now <= pace * 1.000001:
            # Due by the next tick: let the kernel tick (no re-arm per wake-up).
            if not self._periodic:
                tfd.arm(tick, pace)
                self._periodic = True
        else:
            tfd.arm(tick)
            self._periodic = False
        await tfd.wait(self._wake)

    async def _sleep_until(self, deadline: float | None) -> None:
        """Sleep until ``deadline`` (loop clock) or until woken by a request / setting change."""
        if self._timerfd is not None and self._pace_s > 0:
            await self._sleep_paced(self._timerfd, deadline)
            return
        if deadline is not None and self._timerfd is not None:
            await self._timerfd.wait_until(deadline, self._wake)
            return
        if deadline is None:
            await self._wake.wait()
            return
        delay = deadline - self._clock()
        if delay <= 0:
            return
        # A plain sleep, unless a request arrives first: wait on the event with a timer.
        loop = asyncio.get_running_loop()
        handle = loop.call_at(deadline, self._wake.set)
        try:
            await self._wake.wait()
        finally:
            handle.cancel()

    async def _pace(self, stream: asyncio_dgram.DatagramServer) -> None:
        stats = self._stats
        session = self.session
        while True:
            self._wake.clear()
            now = self._clock()
            faults = self.faults
            skipped = session.records_skipped
            if faults is None:
                out = session.datagrams_to_send(now)
            else:
                stall = faults.stall(now)
                if stall is not None:
                    await self._stall(stall, now)
                    continue
                out = faults.outgoing(self._due_after_stall(now), now)
            if session.records_skipped > skipped:  # the box was late: skipped, never flooded
                stats.records_skipped += session.records_skipped - skipped
            for data, dest in out:
                try:
                    await stream.send(data, dest)
                except asyncio_dgram.TransportClosed:
                    return
                except OSError:
                    stats.send_errors += 1
                    continue
                stats.datagrams_sent += 1
                stats.records_sent[f"{dest[0]}:{dest[1]}"] += len(data) // RECORD_SIZE
            deadline = session.next_deadline()
            if faults is not None:
                release = faults.next_release()
                if release is not None and (deadline is None or release < deadline):
                    deadline = release
            await self._sleep_until(deadline)

    async def _stall(self, fault: ArmedFault, now: float) -> None:
        """Send nothing until the stall's window ends (requests are still taken in)."""
        if fault.effects == 0:
            s = self.session
            fault.note(s.records_sent + s.records_skipped + 1)  # rdt_sequence of the next record
            log.warning("fault #%d rdt_stall: stream stalled for %.3f s", fault.id, fault.end - now)
        self._after_stall = fault
        await asyncio.sleep(max(0.0, fault.end - now))

    def _due_after_stall(self, now: float) -> list[tuple[bytes, tuple[str, int]]]:
        """The due datagrams; right after a stall, with its skip or burst."""
        session = self.session
        fault, self._after_stall = self._after_stall, None
        if fault is None:
            return session.datagrams_to_send(now)
        spec = fault.spec
        assert isinstance(spec, RdtStall)
        skipped = session.records_skipped
        session.max_burst = 1 if spec.then == "skip" else BURST_ALL
        try:
            out = session.datagrams_to_send(now)
        finally:
            session.max_burst = MAX_BURST
        if spec.then == "skip":
            fault.add("records_skipped", session.records_skipped - skipped)
        else:
            fault.add("burst_datagrams", len(out))
        log.warning("fault #%d rdt_stall over: %s", fault.id, fault.detail)
        return out
