"""TCP command interface (port 49151): a thin asyncio Protocol around the device.

Any number of connections; each command is answered as soon as it is framed, from
``data_received`` (no reader task, no futures per command). The hot case, one READFT per TCP
segment, goes through `protocol.tcp_fast` (struct codecs derived from protocol.tcp's layouts);
everything else through protocol.tcp's `CommandFramer`. A peer that sends bytes that cannot be
a command gets the answers to every whole command it sent before them, then is disconnected
(counted: tcp_garbage); the others carry on. Memory per connection is bounded: the framer
holds < 20 bytes, and while the kernel send buffer is full (asyncio's ``pause_writing``) we
stop reading from that peer, so a peer that never reads its answers stops being read from.
TCP_NODELAY is set on accepted sockets by asyncio itself.

Faults (netbox_server/faults/): answers are numbered per connection (1 = the answer to the
first command); with a fault path attached each one may be written late (later answers wait
behind it: TCP order is kept) or cut short (its first bytes, then the connection is closed);
`reset_all` resets every open connection (RST). Without a path the cost is one attribute test.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import logging
import socket
import struct
from collections.abc import Callable

from netbox_server.device import NetBoxDevice
from netbox_server.faults.tcp import TcpFaultPath
from netbox_server.seen import BoxLog
from netbox_server.stats import ServerStats
from protocol.status import tcp_status
from protocol.tcp import (
    CalInfoResponse,
    CommandFramer,
    ReadCalInfo,
    ReadFT,
    TcpCommand,
    WriteResponse,
    WriteThreshold,
    WriteTransform,
    encode_calinfo_response,
    encode_write_response,
)
from protocol.tcp_fast import decode_readft, encode_readft

log = logging.getLogger("netbox_server.tcp")


def answer_readft(device: NetBoxDevice, cmd: ReadFT, now: float) -> bytes:
    """The 16-byte answer to READFT (MCEnable, then bias, then latch reset, then the sample)."""
    if cmd.mc_enable:
        device.monitor.set_enable_mask(cmd.mc_enable)
        device.monitor_changed()
    if cmd.bias:
        device.bias(now)  # bias first, then answer with the biased sample
    if cmd.clear_latch:
        device.reset_latch()
    s = device.sample_at(now)
    return encode_readft(tcp_status(s.status), s.counts16)


def answer(device: NetBoxDevice, cmd: TcpCommand, now: float) -> bytes:
    """The response bytes to one command (the device's state changes as the command says)."""
    if isinstance(cmd, ReadFT):
        return answer_readft(device, cmd, now)
    if isinstance(cmd, ReadCalInfo):
        cal = device.slot_calibration()
        return encode_calinfo_response(
            CalInfoResponse(
                int(cal.force_units),
                int(cal.torque_units),
                cal.counts_per_force,
                cal.counts_per_torque,
                cal.scale_factors,
            )
        )
    if isinstance(cmd, WriteTransform):
        # Choice (netft-protocol.md §3.6: unverified for non-Axia firmware): always answer
        # the 4-byte write response; a client that does not expect it only sees extra bytes,
        # while a client that waits for it would otherwise hang.
        try:
            device.write_transform(cmd.dist_units, cmd.angle_units, cmd.values)
            status = 0
        except ValueError:
            status = 1
        return encode_write_response(WriteResponse(2, status))
    if isinstance(cmd, WriteThreshold):
        if 0 <= cmd.index < len(device.monitor.conditions) and 0 <= cmd.axis < 6:
            device.monitor.write_threshold(
                cmd.index, cmd.axis, cmd.output_code, cmd.comparison, cmd.compare_value
            )
            device.monitor_changed()
            status = 0
        else:
            status = 1
        return encode_write_response(WriteResponse(3, status))
    raise AssertionError(f"unhandled command {cmd!r}")


_LINGER_RST = struct.pack("ii", 1, 0)  # SO_LINGER on, 0 s: close() sends RST


def _note(seen: BoxLog, cmd: TcpCommand, now: float, peer: object) -> None:
    """Log one command in what the box saw (a plain READFT is only counted)."""
    if isinstance(cmd, ReadFT):
        if cmd.bias:
            seen.bias(now, "tcp", peer)
        if cmd.clear_latch:
            seen.latch_reset(now, "tcp", peer)
        if cmd.bias or cmd.clear_latch or cmd.mc_enable:
            seen.tcp_command(
                now, "READFT", peer, bias=cmd.bias, clear_latch=cmd.clear_latch,
                mc_enable=cmd.mc_enable,
            )  # fmt: skip
        else:
            seen.count_readft()
    else:
        seen.tcp_command(now, type(cmd).__name__.upper(), peer)


class _Connection(asyncio.Protocol):
    """One TCP peer: frames its bytes and writes the answers."""

    def __init__(self, owner: TcpCommandServer) -> None:
        self._owner = owner
        self._device = owner.device
        self._clock = owner.clock
        self._stats = owner.stats
        self._seen = owner.seen
        self._framer = CommandFramer()
        self._transport: asyncio.Transport | None = None
        self._peer: object = None
        self._answers = 0  # answers produced on this connection (the faults' index)
        # Answers held by a fault, in order: (release time, bytes, keep or None).
        self._held: collections.deque[tuple[float, bytes, int | None]] = collections.deque()
        self._release: asyncio.TimerHandle | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        self._transport = transport
        self._peer = transport.get_extra_info("peername")
        self._stats.tcp_connections += 1
        self._stats.tcp_open += 1
        self._owner.connections.add(self)

    def connection_lost(self, exc: Exception | None) -> None:
        self._stats.tcp_open -= 1
        self._owner.connections.discard(self)
        self._transport = None
        self._held.clear()
        if self._release is not None:
            self._release.cancel()
            self._release = None

    def data_received(self, data: bytes) -> None:
        transport = self._transport
        if transport is None:
            return
        if not self._framer.pending:
            cmd = decode_readft(data)
            if cmd is not None:
                self._stats.tcp_commands += 1
                now = self._clock()
                if self._seen is not None:
                    _note(self._seen, cmd, now, self._peer)
                reply = answer_readft(self._device, cmd, now)
                self._answers += 1
                if self._owner.faults is None and not self._held:
                    transport.write(reply)
                else:
                    self._deliver([reply], now)
                return
        framed = self._framer.feed(data)
        if framed.commands:
            now = self._clock()
            self._stats.tcp_commands += len(framed.commands)
            answers = []
            for c in framed.commands:
                if self._seen is not None:
                    _note(self._seen, c, now, self._peer)
                answers.append(answer(self._device, c, now))
            self._answers += len(answers)
            if self._owner.faults is None and not self._held:
                transport.write(b"".join(answers))
            else:
                self._deliver(answers, now)
        if framed.error is not None:
            # Out of step: the commands before the garbage are answered (close() flushes them
            # first), then the peer is disconnected.
            self._stats.tcp_disconnected_garbage += 1
            self._stats.drop("tcp_garbage")
            log.info(
                "TCP peer %s sent garbage after %d command(s) (%s): disconnected",
                self._peer,
                len(framed.commands),
                framed.error,
            )
            transport.close()

    # --- faults ------------------------------------------------------------------------------
    def _deliver(self, answers: list[bytes], now: float) -> None:
        """Write ``answers`` (numbered up to self._answers) through the fault path."""
        path = self._owner.faults
        first = self._answers - len(answers) + 1
        for k, a in enumerate(answers):
            plan = None if path is None else path.plan(first + k, now)
            if plan is None and not self._held:
                self._write(a, None)
                continue
            release = now + (0.0 if plan is None else plan.delay)
            if self._held:
                release = max(release, self._held[-1][0])  # TCP order: never overtake
            self._held.append((release, a, None if plan is None else plan.keep))
        self._schedule()

    def _schedule(self) -> None:
        if self._release is not None or not self._held or self._transport is None:
            return
        loop = asyncio.get_running_loop()
        self._release = loop.call_at(self._held[0][0], self._release_due)

    def _release_due(self) -> None:
        self._release = None
        now = self._clock()
        while self._held and self._held[0][0] <= now and self._transport is not None:
            _, a, keep = self._held.popleft()
            self._write(a, keep)
        self._schedule()

    def _write(self, answer: bytes, keep: int | None) -> None:
        transport = self._transport
        if transport is None:
            return
        if keep is None:
            transport.write(answer)
            return
        # Cut short: the first bytes of the answer, then the connection closes (FIN).
        transport.write(answer[:keep])
        self._held.clear()
        transport.close()
        self._transport = None

    def reset(self) -> None:
        """Abort with RST (SO_LINGER 0), as a box that loses the connection does."""
        transport = self._transport
        if transport is None:
            return
        sock = transport.get_extra_info("socket")
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, _LINGER_RST)
        transport.abort()

    def pause_writing(self) -> None:
        if self._transport is not None:
            self._transport.pause_reading()

    def resume_writing(self) -> None:
        if self._transport is not None:
            self._transport.resume_reading()

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()


class TcpCommandServer:
    """Serves the TCP command interface for one device."""

    def __init__(
        self,
        device: NetBoxDevice,
        clock: Callable[[], float],
        stats: ServerStats,
        *,
        seen: BoxLog | None = None,
    ) -> None:
        self.device = device
        self.clock = clock
        self.stats = stats
        self.seen = seen
        #: The fault path (set by the fault injector); None: no fault layer.
        self.faults: TcpFaultPath | None = None
        self.connections: set[_Connection] = set()
        self._server: asyncio.Server | None = None

    async def start(self, host: str, port: int) -> tuple[str, int]:
        loop = asyncio.get_running_loop()
        self._server = await loop.create_server(lambda: _Connection(self), host, port)
        sock = self._server.sockets[0].getsockname()
        return str(sock[0]), int(sock[1])

    def reset_all(self) -> int:
        """Reset every open connection (RST); returns how many."""
        conns = list(self.connections)
        for c in conns:
            c.reset()
        return len(conns)

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
        for c in list(self.connections):
            c.close()
        if self._server is not None:
            await self._server.wait_closed()
