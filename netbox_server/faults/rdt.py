"""What the RDT faults do to the box's outgoing datagrams (pure: datagrams and `now` in, out).

The RDT transport hands every batch of due datagrams to `RdtFaultPath.outgoing(out, now)` and
sends what comes back; `next_release()` says when a held or delayed datagram is due, and
`stall(now)` whether the stream is in a stall window. Per datagram the first live fault (in
injection order) that picks it acts, so one datagram gets one fault and each client-side
count is unambiguous:

* drop: not sent (the client counts one record lost per record);
* duplicate: sent 1 + copies times;
* reorder: held, and sent after the next ``depth`` datagrams (or after HOLD_MAX_S if the stream
  goes quiet); the datagrams it lets pass are not picked for reordering themselves, so the
  client sees one gap and one late record per reorder;
* delay: sent ``delay`` seconds later, in release order (a rate of 1 delays every datagram by
  the same time: latency with the order kept).
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass

from netbox_server.faults.armed import ArmedFault
from netbox_server.faults.spec import RdtDelay, RdtDrop, RdtDuplicate, RdtReorder, RdtStall

__all__ = ["HOLD_MAX_S", "RDT_KINDS", "RdtFaultPath"]

Address = tuple[str, int]
Datagram = tuple[bytes, Address]
HOLD_MAX_S = 0.05
RDT_KINDS = frozenset(k.KIND for k in (RdtDrop, RdtDuplicate, RdtReorder, RdtDelay, RdtStall))


@dataclass(slots=True)
class _Held:
    datagram: Datagram
    remaining: int  # datagrams still to pass before this one goes
    until: float  # sent at this time at the latest


def _first_seq(data: bytes) -> int:
    return int.from_bytes(data[:4], "big")


class RdtFaultPath:
    """The RDT faults of one box, and the datagrams they hold back."""

    def __init__(self) -> None:
        self.faults: list[ArmedFault] = []
        self._held: list[_Held] = []
        self._delayed: list[tuple[float, int, Datagram]] = []
        self._order = itertools.count()
        self._first = math.inf  # earliest window start: before it, a wake-up costs one test

    def add(self, fault: ArmedFault) -> None:
        self.faults.append(fault)
        self._first = min(self._first, fault.start)

    def remove(self, fault: ArmedFault) -> None:
        if fault in self.faults:
            self.faults.remove(fault)
            self._first = min((f.start for f in self.faults), default=math.inf)

    @property
    def holding(self) -> int:
        """Datagrams held back or delayed, not sent yet."""
        return len(self._held) + len(self._delayed)

    def stall(self, now: float) -> ArmedFault | None:
        """The stall whose window holds ``now`` (the pacer sends nothing until its end)."""
        if now < self._first:
            return None
        for f in self.faults:
            if isinstance(f.spec, RdtStall) and f.live(now):
                return f
        return None

    def next_release(self) -> float | None:
        """When the earliest held or delayed datagram is due (None: nothing held)."""
        times = [h.until for h in self._held]
        if self._delayed:
            times.append(self._delayed[0][0])
        return min(times) if times else None

    def outgoing(self, out: list[Datagram], now: float) -> list[Datagram]:
        """The datagrams to send now: released ones first, then ``out`` with the faults on it."""
        if now < self._first and not self._held and not self._delayed:
            return out  # every fault is still ahead
        sent: list[Datagram] = self._release(now)
        self.faults = [f for f in self.faults if not f.over(now)]
        live = [f for f in self.faults if f.live(now) and not isinstance(f.spec, RdtStall)]
        if not live and not self._held:
            sent.extend(out)
            return sent
        for dg in out:
            seq = _first_seq(dg[0])
            fault = self._pick(live, seq, now)
            spec = None if fault is None else fault.spec
            if fault is None:
                self._pass(dg, sent)
            elif isinstance(spec, RdtDrop):
                fault.note(seq)
            elif isinstance(spec, RdtDuplicate):
                fault.note(seq, spec.copies)
                self._pass(dg, sent)
                sent.extend([dg] * spec.copies)
            elif isinstance(spec, RdtReorder):
                fault.note(seq)
                self._held.append(_Held(dg, spec.depth, now + HOLD_MAX_S))
            elif isinstance(spec, RdtDelay):
                fault.note(seq)
                heapq.heappush(self._delayed, (now + spec.delay, next(self._order), dg))
        return sent

    def _pick(self, live: list[ArmedFault], seq: int, now: float) -> ArmedFault | None:
        for f in live:
            if isinstance(f.spec, RdtReorder) and self._held:
                continue  # one reorder at a time: the datagrams it lets pass stay in place
            if f.live(now) and f.hits(seq):  # live again: a count may have run out
                return f
        return None

    def _pass(self, dg: Datagram, sent: list[Datagram]) -> None:
        """Send ``dg``; a held datagram whose turn has come follows it."""
        sent.append(dg)
        if not self._held:
            return
        keep: list[_Held] = []
        for h in self._held:
            h.remaining -= 1
            if h.remaining <= 0:
                sent.append(h.datagram)
            else:
                keep.append(h)
        self._held = keep

    def _release(self, now: float) -> list[Datagram]:
        out: list[Datagram] = []
        if self._held:
            due = [h for h in self._held if h.until <= now]
            if due:
                self._held = [h for h in self._held if h.until > now]
                out.extend(h.datagram for h in due)
        while self._delayed and self._delayed[0][0] <= now:
            out.append(heapq.heappop(self._delayed)[2])
        return out
