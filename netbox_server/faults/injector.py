"""The fault injector: arms faults on a running box, times the timed ones, says what they did.

Per-item faults go to the pure fault paths the transports and the device consult (rdt.py,
tcp.py, http.py, gauge.py, device.py); timed ones (a TCP reset, an HTTP outage, a reboot) are
scheduled on the box's event loop. The paths are re-attached to the new transports and device
after a reboot, so a fault outlives it. Every injected fault is logged (WARNING) when it is
injected and when its window closes, with what it did, and counted per kind.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
from collections import Counter
from collections.abc import Callable, Coroutine
from typing import TYPE_CHECKING, Any

import numpy as np

from netbox_server.faults.armed import ArmedFault
from netbox_server.faults.device import DEVICE_KINDS, DeviceFaultPath
from netbox_server.faults.gauge import GAUGE_KINDS, GaugeFaultPath
from netbox_server.faults.http import HttpFaultPath
from netbox_server.faults.rdt import RDT_KINDS, RdtFaultPath
from netbox_server.faults.spec import Fault, HttpDown, HttpSlow, Reboot, TcpReset, fault_to_table
from netbox_server.faults.tcp import TcpFaultPath

if TYPE_CHECKING:
    from netbox_server.server import NetBoxServer

__all__ = ["FaultInjector"]

log = logging.getLogger("netbox_server.faults")


def _table_text(fault: Fault) -> str:
    table = fault_to_table(fault)
    table.pop("kind")
    if "indices" in table and len(table["indices"]) > 8:
        idx = table["indices"]
        table["indices"] = f"[{idx[0]}, {idx[1]}, ... {idx[-1]}] ({len(idx)})"
    return " ".join(f"{k}={v}" for k, v in table.items()) or "-"


class FaultInjector:
    """The fault layer of one NetBoxServer. seed: the default seed of faults without one."""

    def __init__(self, server: NetBoxServer, *, seed: int = 0) -> None:
        self._server = server
        self.seed = seed
        self.rdt = RdtFaultPath()
        self.tcp = TcpFaultPath()
        self.http = HttpFaultPath()
        self.gauge = GaugeFaultPath()
        self.device: DeviceFaultPath | None = None
        self.faults: list[ArmedFault] = []
        self._next_id = 1
        self._handles: list[asyncio.TimerHandle] = []
        self._tasks: set[asyncio.Task[None]] = set()

    # --- wiring --------------------------------------------------------------------------------
    def attach(self) -> None:
        """Hand the paths to the server's current transports and device (after a start or a
        reboot)."""
        srv = self._server
        dev = srv.device
        assert dev is not None
        if self.device is None:
            cal = dev.calibration
            ratings = np.abs(np.asarray(cal.max_rating, dtype=np.float64)) * cal.unit_si
            self.device = DeviceFaultPath(tuple(float(r) for r in ratings))
        dev.faults = self.device
        if srv.rdt is not None:
            srv.rdt.faults = self.rdt
        if srv.tcp is not None:
            srv.tcp.faults = self.tcp
        if srv.http is not None:
            srv.http.faults = self.http
            now = srv.clock()
            if any(isinstance(f.spec, HttpDown) and f.effects and f.live(now) for f in self.faults):
                srv.http.down = True  # rebooted during an outage: the new listener stays shut
        if srv.gauge is not None:
            srv.gauge.faults = self.gauge

    # --- injecting -----------------------------------------------------------------------------
    def inject(self, spec: Fault) -> ArmedFault:
        """Arm ``spec`` now (its ``at`` counts from now); returns the armed fault."""
        srv = self._server
        now = srv.clock()
        fault = ArmedFault.arm(self._next_id, spec, now, self.seed)
        self._next_id += 1
        self.faults.append(fault)
        kind = spec.KIND
        window = (
            f"at +{spec.at:.3f} s"
            if math.isinf(fault.end)
            else f"from +{spec.at:.3f} s for {fault.end - fault.start:.3f} s"
        )
        log.warning("fault #%d %s injected: %s (%s)", fault.id, kind, _table_text(spec), window)
        if kind in RDT_KINDS:
            self.rdt.add(fault)
        elif kind in ("tcp_late", "tcp_cut"):
            self.tcp.add(fault)
        elif isinstance(spec, HttpSlow):
            self.http.add(fault)
        elif kind in GAUGE_KINDS:
            self.gauge.add(fault)
        elif kind in DEVICE_KINDS:
            assert self.device is not None
            self.device.add(fault)
        elif isinstance(spec, TcpReset):
            self._at(fault.start, self._reset_tcp, fault)
        elif isinstance(spec, HttpDown):
            self._at(fault.start, self._spawn, self._http_down, fault)
        elif isinstance(spec, Reboot):
            self._at(fault.start, self._spawn, self._reboot, fault)
        if not math.isinf(fault.end):
            self._at(fault.end, self._window_closed, fault)
        return fault

    def _at(self, when: float, callback: Any, *args: Any) -> None:
        loop = asyncio.get_running_loop()
        self._handles.append(loop.call_at(when, callback, *args))

    def _spawn(
        self, run: Callable[[ArmedFault], Coroutine[Any, Any, None]], fault: ArmedFault
    ) -> None:
        """Start ``run(fault)`` as a task (the coroutine is made only now: a timer cancelled
        before it fires leaves nothing un-awaited)."""
        task: asyncio.Task[None] = asyncio.get_running_loop().create_task(run(fault))
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    def _reset_tcp(self, fault: ArmedFault) -> None:
        if fault.cleared:
            return
        tcp = self._server.tcp
        n = 0 if tcp is None or not self._server.up else tcp.reset_all()
        fault.note(0, n)
        log.warning("fault #%d tcp_reset: %d connection(s) reset", fault.id, n)

    async def _http_down(self, fault: ArmedFault) -> None:
        http = self._server.http
        if fault.cleared or http is None:
            return
        fault.note(0)
        await http.pause()
        log.warning("fault #%d http_down: HTTP listener closed", fault.id)

    async def _reboot(self, fault: ArmedFault) -> None:
        spec = fault.spec
        assert isinstance(spec, Reboot)
        if fault.cleared:
            return
        fault.note(0)
        try:
            await self._server.reboot(spec.down)
        except (OSError, RuntimeError) as e:
            log.error("fault #%d reboot failed: %s", fault.id, e)

    def _window_closed(self, fault: ArmedFault) -> None:
        if fault.cleared:
            return
        if isinstance(fault.spec, HttpDown):
            self._spawn(self._http_up, fault)
        self._log_over(fault, "window closed")

    async def _http_up(self, fault: ArmedFault) -> None:
        http = self._server.http
        if http is not None and http.down and not self._other_http_down(fault):
            await http.resume()
            log.warning("fault #%d http_down over: HTTP listener open again", fault.id)

    def _other_http_down(self, fault: ArmedFault) -> bool:
        now = self._server.clock()
        return any(
            f is not fault and isinstance(f.spec, HttpDown) and f.live(now) and f.effects
            for f in self.faults
        )

    def _log_over(self, fault: ArmedFault, why: str) -> None:
        extra = f" {fault.detail}" if fault.detail else ""
        log.warning(
            "fault #%d %s %s: %d effect(s)%s", fault.id, fault.kind, why, fault.effects, extra
        )

    # --- clearing ------------------------------------------------------------------------------
    def clear(self, fault_id: int | None = None) -> int:
        """Clear one fault (by id) or all; returns how many were cleared. KeyError: no such id."""
        targets = [f for f in self.faults if not f.cleared]
        if fault_id is not None:
            if not any(f.id == fault_id for f in self.faults):
                raise KeyError(fault_id)
            targets = [f for f in targets if f.id == fault_id]
        for f in targets:
            f.cleared = True
            for path in (self.rdt, self.tcp, self.http, self.gauge, self.device):
                if path is not None:
                    path.remove(f)
            if isinstance(f.spec, HttpDown):
                self._spawn(self._http_up, f)
            self._log_over(f, "cleared")
        return len(targets)

    # --- what happened -------------------------------------------------------------------------
    def find(self, fault_id: int) -> ArmedFault:
        for f in self.faults:
            if f.id == fault_id:
                return f
        raise KeyError(fault_id)

    def describe(self) -> list[dict[str, Any]]:
        """Every fault injected so far, with its window (s since the box started) and effects."""
        epoch = self._server.seen.t0
        return [f.describe(epoch) for f in self.faults]

    def counts(self) -> dict[str, dict[str, int]]:
        """Faults injected and effects, per kind."""
        injected: Counter[str] = Counter()
        effects: Counter[str] = Counter()
        for f in self.faults:
            injected[f.kind] += 1
            effects[f.kind] += f.effects
        return {"injected": dict(injected), "effects": dict(effects)}

    async def close(self) -> None:
        for h in self._handles:
            h.cancel()
        self._handles = []
        for t in list(self._tasks):
            t.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await t
