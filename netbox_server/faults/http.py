"""What the HTTP faults do to a response (pure): how long it waits first.

`http_slow` holds every response in its window; `http_down` is a timed event (the injector
closes the listener for the window and opens it again on the same port).
"""

from __future__ import annotations

from netbox_server.faults.armed import ArmedFault
from netbox_server.faults.spec import HttpDown, HttpSlow

__all__ = ["HTTP_KINDS", "HttpFaultPath"]

HTTP_KINDS = frozenset(k.KIND for k in (HttpSlow, HttpDown))


class HttpFaultPath:
    """The per-response HTTP faults of one box."""

    def __init__(self) -> None:
        self.faults: list[ArmedFault] = []
        self._requests = 0

    def add(self, fault: ArmedFault) -> None:
        if isinstance(fault.spec, HttpSlow):
            self.faults.append(fault)

    def remove(self, fault: ArmedFault) -> None:
        if fault in self.faults:
            self.faults.remove(fault)

    def delay(self, now: float) -> float:
        """Seconds the response to a request arriving at ``now`` waits (the longest live
        delay; each slow fault counts the responses it held)."""
        self._requests += 1
        longest = 0.0
        for f in self.faults:
            spec = f.spec
            if isinstance(spec, HttpSlow) and f.live(now):
                f.note(self._requests)
                longest = max(longest, spec.delay)
        return longest
