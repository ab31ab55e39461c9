"""What the box saw: requests, biases, latch resets and CGI writes, for a test to assert on.

Bounded (the newest MAX_EVENTS of each list are kept, the totals always count everything), and
JSON-ready. Times are seconds since the box first started (they carry on across reboots). The
plain READFT of a polling client is only counted (per command name), not listed: the hot path
stays one counter increment.
"""

from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any

__all__ = ["MAX_EVENTS", "BoxLog"]

MAX_EVENTS = 10_000
Address = tuple[str, int]


def _peer(addr: object) -> str:
    if isinstance(addr, tuple) and len(addr) >= 2:
        return f"{addr[0]}:{addr[1]}"
    return str(addr)


@dataclass
class BoxLog:
    """The box's own log of its inputs (started at ``t0`` on the box's clock)."""

    t0: float = 0.0
    rdt_requests: deque[dict[str, Any]] = field(default_factory=lambda: deque(maxlen=MAX_EVENTS))
    tcp_commands: Counter[str] = field(default_factory=Counter)
    tcp_events: deque[dict[str, Any]] = field(default_factory=lambda: deque(maxlen=MAX_EVENTS))
    biases: deque[dict[str, Any]] = field(default_factory=lambda: deque(maxlen=MAX_EVENTS))
    latch_resets: deque[dict[str, Any]] = field(default_factory=lambda: deque(maxlen=MAX_EVENTS))
    cgi_writes: deque[dict[str, Any]] = field(default_factory=lambda: deque(maxlen=MAX_EVENTS))
    totals: Counter[str] = field(default_factory=Counter)

    def _t(self, now: float) -> float:
        return round(now - self.t0, 6)

    def rdt_request(self, now: float, command: str, sample_count: int, source: Address) -> None:
        self.totals["rdt_requests"] += 1
        self.rdt_requests.append(
            {
                "t": self._t(now),
                "command": command,
                "sample_count": sample_count,
                "source": _peer(source),
            }
        )

    def tcp_command(self, now: float, name: str, peer: object, **detail: Any) -> None:
        """A TCP command other than a plain READFT (those are `count_readft`)."""
        self.tcp_commands[name] += 1
        self.tcp_events.append({"t": self._t(now), "command": name, "peer": _peer(peer), **detail})

    def count_readft(self, n: int = 1) -> None:
        self.tcp_commands["READFT"] += n

    def bias(self, now: float, via: str, peer: object) -> None:
        self.totals["biases"] += 1
        self.biases.append({"t": self._t(now), "via": via, "peer": _peer(peer)})

    def latch_reset(self, now: float, via: str, peer: object) -> None:
        self.totals["latch_resets"] += 1
        self.latch_resets.append({"t": self._t(now), "via": via, "peer": _peer(peer)})

    def cgi_write(self, now: float, page: str, query: str, status: int, peer: object) -> None:
        self.totals["cgi_writes"] += 1
        self.cgi_writes.append(
            {"t": self._t(now), "page": page, "query": query, "status": status, "peer": _peer(peer)}
        )

    def snapshot(self) -> dict[str, Any]:
        """Everything, as plain lists and dicts."""
        return {
            "rdt_requests": list(self.rdt_requests),
            "tcp_commands": dict(self.tcp_commands),
            "tcp_events": list(self.tcp_events),
            "biases": list(self.biases),
            "latch_resets": list(self.latch_resets),
            "cgi_writes": list(self.cgi_writes),
            "totals": dict(self.totals),
        }
