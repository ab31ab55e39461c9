"""Counters of the box's transports, and the one-line summary logged periodically."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field, fields


@dataclass
class ServerStats:
    """Drops by reason (per transport) and records sent per RDT destination."""

    drops: Counter[str] = field(default_factory=Counter)
    records_sent: Counter[str] = field(default_factory=Counter)
    datagrams_sent: int = 0
    #: RDT records never sent: the box woke too late (skip-not-flood) or a stall skipped them.
    records_skipped: int = 0
    send_errors: int = 0
    rdt_requests: int = 0
    tcp_connections: int = 0
    tcp_open: int = 0
    tcp_commands: int = 0
    tcp_disconnected_garbage: int = 0
    http_requests: int = 0  # responses to requests that reached the app
    http_rejected: int = 0  # of those, answered >= 400 (bad value, bad index, unknown path)
    http_malformed: int = 0  # refused by the HTTP parser (never reached the app)
    gauge_samples: int = 0
    gauge_acks: int = 0
    reboots: int = 0  # fault: the box rebooted (these statistics carry on across reboots)

    def as_dict(self) -> dict[str, object]:
        """Every field, the counters as plain dicts (JSON-ready; `dataclasses.asdict` would
        turn a Counter's items into keys)."""
        return {
            f.name: dict(v) if isinstance(v := getattr(self, f.name), Counter) else v
            for f in fields(self)
        }

    def drop(self, reason: str, n: int = 1) -> None:
        self.drops[reason] += n

    def line(self) -> str:
        """One line: records per client, drops by reason, connection counts."""
        sent = " ".join(f"{k}:{v}" for k, v in sorted(self.records_sent.items())) or "-"
        drops = " ".join(f"{k}:{v}" for k, v in sorted(self.drops.items())) or "-"
        return (
            f"records sent [{sent}] datagrams={self.datagrams_sent} send_errors={self.send_errors}"
            f" records_skipped={self.records_skipped}"
            f" rdt_requests={self.rdt_requests} tcp_open={self.tcp_open}"
            f" tcp_commands={self.tcp_commands}"
            f" http={self.http_requests} http_rejected={self.http_rejected}"
            f" http_malformed={self.http_malformed}"
            f" gauge={self.gauge_samples} gauge_acks={self.gauge_acks} drops [{drops}]"
        )
