"""Gauge link (emulation only): the plant's wrench at the sensor site, one UDP datagram each.

The newest valid sample is handed to the GaugeSource, and the sender gets an acknowledgement
naming the first internal sample (ft_sequence) that reflects it (protocol/gauge.py); the
device's cached sample is dropped, so a READFT answered after the acknowledgement reflects it
too. Malformed datagrams are dropped and counted. asyncio-dgram's receive queue is unbounded,
so the loop discards the oldest backlog beyond a bound rather than let a flood grow memory
(only the newest sample matters anyway).

Faults (netbox_server/faults/gauge.py): an acknowledgement may be dropped or sent late; the
sample itself is always applied.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable
from typing import cast

import asyncio_dgram

from netbox_server.device import NetBoxDevice
from netbox_server.faults.gauge import DROP, GaugeFaultPath
from netbox_server.sources import GaugeSource
from netbox_server.stats import ServerStats
from protocol.errors import RemoteProtocolError
from protocol.gauge import GaugeAck, decode_gauge, encode_gauge_ack

_U32 = 1 << 32

log = logging.getLogger("netbox_server.gauge")
MAX_BACKLOG = 256


def trim_backlog(stream: asyncio_dgram.DatagramServer, stats: ServerStats, name: str) -> None:
    """Drop the oldest queued datagrams beyond MAX_BACKLOG (asyncio-dgram's queue is unbounded)."""
    q: asyncio.Queue[tuple[bytes, tuple[str, int]]] = getattr(stream, "_recvq")  # noqa: B009
    while q.qsize() > MAX_BACKLOG:
        q.get_nowait()
        stats.drop(f"{name}_backlog")


class GaugeReceiver:
    """Receives GaugeSample datagrams, feeds a GaugeSource (if one is in use) and acknowledges.

    device/clock: the box's device and its clock (`loop.time`), to name the internal sample
    from which the new value is in effect; without them nothing is acknowledged.
    """

    def __init__(
        self,
        source: GaugeSource | None,
        stats: ServerStats,
        *,
        device: NetBoxDevice | None = None,
        clock: Callable[[], float] | None = None,
    ) -> None:
        self._source = source
        self._stats = stats
        self._device = device
        self._clock = clock
        self._stream: asyncio_dgram.DatagramServer | None = None
        self._task: asyncio.Task[None] | None = None
        self._late: set[asyncio.Task[None]] = set()
        #: The fault path (set by the fault injector); None: no fault layer.
        self.faults: GaugeFaultPath | None = None

    async def start(self, host: str, port: int) -> tuple[str, int]:
        self._stream = await asyncio_dgram.bind((host, port))
        self._task = asyncio.get_running_loop().create_task(self._run(self._stream))
        addr = self._stream.sockname
        return str(addr[0]), int(addr[1])

    async def close(self) -> None:
        for t in [self._task, *self._late]:
            if t is not None:
                t.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await t
        if self._stream is not None:
            self._stream.close()

    async def _run(self, stream: asyncio_dgram.DatagramServer) -> None:
        stats = self._stats
        while True:
            try:
                data, peer = await stream.recv()
            except asyncio_dgram.TransportClosed:
                return
            except OSError:
                stats.drop("gauge_socket_error")
                continue
            trim_backlog(stream, stats, "gauge")
            _addr = cast(tuple[str, int], peer)
            try:
                s = decode_gauge(data)
            except RemoteProtocolError:
                stats.drop("gauge_malformed")
                continue
            stats.gauge_samples += 1
            if self._source is None:
                continue
            self._source.push(s.sequence, s.t, s.wrench_S)
            dev, clock = self._device, self._clock
            if dev is None or clock is None:
                continue
            dev.source_changed()
            # Samples from the next internal index on reflect it (one already sent at the
            # current index may hold the old value); a READFT from now on does too.
            now = clock()
            first = (dev.seq_at(now) + 1) % _U32
            ack = encode_gauge_ack(GaugeAck(s.sequence, s.t, first))
            faults = self.faults
            delay = 0.0 if faults is None else faults.ack_delay(s.sequence, now)
            if delay == DROP:
                continue
            if delay > 0.0:
                task = asyncio.get_running_loop().create_task(self._ack_later(ack, _addr, delay))
                self._late.add(task)
                task.add_done_callback(self._late.discard)
                continue
            await self._ack(stream, ack, _addr)

    async def _ack(
        self, stream: asyncio_dgram.DatagramServer, ack: bytes, addr: tuple[str, int]
    ) -> None:
        try:
            await stream.send(ack, addr)
            self._stats.gauge_acks += 1
        except OSError:
            self._stats.drop("gauge_ack_error")
        except asyncio_dgram.TransportClosed:
            pass

    async def _ack_later(self, ack: bytes, addr: tuple[str, int], delay: float) -> None:
        await asyncio.sleep(delay)
        if self._stream is not None:
            await self._ack(self._stream, ack, addr)
