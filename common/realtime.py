"""Real-time scheduling where the OS allows it: SCHED_FIFO, locked memory, CPU affinity.

ros2_control's practice for a control thread: a real-time priority (SCHED_FIFO), all memory
locked (`mlockall`, so no page fault is ever taken in the loop), optionally a CPU of its own.
Each request either takes effect or is refused with the OS's reason; `RealtimeOutcome.line()`
says which in one line, so a run never silently pretends to be real time.

Scope: the policy and the affinity are the calling thread's (Linux: pid 0 of
`sched_setscheduler` / `sched_setaffinity` is the calling thread); the memory lock is the whole
process's. SCHED_FIFO is set with SCHED_RESET_ON_FORK, so threads and processes started later
(worker threads, a report child) run SCHED_OTHER; they inherit the CPU affinity, which
`release_thread()` undoes in a worker thread. `RealtimeScope` applies a request and restores
what was there before on exit (a test process, a second run).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import os
import sys
from dataclasses import dataclass, field
from typing import Any

from common.errors import FieldRangeError

__all__ = [
    "DEFAULT_PRIORITY",
    "RealtimeOutcome",
    "RealtimeRequest",
    "RealtimeScope",
    "apply_realtime",
    "format_cpus",
    "parse_cpus",
    "release_thread",
]

DEFAULT_PRIORITY = 50  # ros2_control's controller-manager default; the box runs below it
PRIORITY_MIN, PRIORITY_MAX = 1, 99
MCL_CURRENT, MCL_FUTURE = 1, 2  # <sys/mman.h>, the same on every Linux architecture


@dataclass(frozen=True)
class RealtimeRequest:
    """What a process asks for. priority: SCHED_FIFO priority (1..99); cpus: the CPUs the
    thread may run on (None: leave the affinity alone); lock_memory: `mlockall`."""

    priority: int = DEFAULT_PRIORITY
    cpus: frozenset[int] | None = None
    lock_memory: bool = True

    def __post_init__(self) -> None:
        p = self.priority
        if isinstance(p, bool) or not isinstance(p, int) or not PRIORITY_MIN <= p <= PRIORITY_MAX:
            raise FieldRangeError("priority", p, f"{PRIORITY_MIN}..{PRIORITY_MAX}")
        if self.cpus is not None and (not self.cpus or min(self.cpus) < 0):
            raise FieldRangeError("cpus", format_cpus(self.cpus), "CPU numbers >= 0")


@dataclass(frozen=True)
class RealtimeOutcome:
    """What the OS granted. fifo_priority: None unless SCHED_FIFO took effect; memory_locked:
    `mlockall` took effect; cpus: the thread's CPUs afterwards; refused: one reason per
    refused request (empty: everything asked for took effect)."""

    fifo_priority: int | None
    memory_locked: bool
    cpus: tuple[int, ...]
    refused: tuple[str, ...] = ()
    asked: RealtimeRequest = field(default_factory=RealtimeRequest)

    @property
    def realtime(self) -> bool:
        """True when SCHED_FIFO is in effect (the rest is best effort around it)."""
        return self.fifo_priority is not None

    def line(self, who: str = "realtime") -> str:
        """One line: what is in effect, then what was refused and why."""
        prio = self.fifo_priority
        parts = [f"SCHED_FIFO priority {prio}" if prio is not None else "SCHED_OTHER"]
        if self.memory_locked:
            parts.append("memory locked")
        parts.append(f"CPU {format_cpus(self.cpus)}")
        text = f"{who}: {', '.join(parts)}"
        if self.refused:
            text += "; refused: " + "; ".join(self.refused)
            if not self.realtime:
                text += " (running without real-time priority)"
        return text

    def as_dict(self) -> dict[str, Any]:
        return {
            "realtime": self.realtime,
            "policy": "SCHED_FIFO" if self.realtime else "SCHED_OTHER",
            "priority": self.fifo_priority,
            "memory_locked": self.memory_locked,
            "cpus": list(self.cpus),
            "refused": list(self.refused),
        }


def parse_cpus(text: str, *, field_name: str = "--cpu") -> frozenset[int]:
    """ "1", "0,2", "2-3" → a set of CPU numbers; FieldRangeError names the flag otherwise."""
    cpus: set[int] = set()
    try:
        for item in text.split(","):
            lo, sep, hi = item.strip().partition("-")
            a = int(lo)
            b = int(hi) if sep else a
            if a < 0 or b < a:
                raise ValueError(item)
            cpus.update(range(a, b + 1))
    except ValueError:
        raise FieldRangeError(
            field_name, text, 'CPU numbers >= 0, e.g. "1", "0,2", "2-3"'
        ) from None
    available = _available_cpus()
    if available and not cpus <= set(available):
        raise FieldRangeError(field_name, text, f"CPUs of this machine: {format_cpus(available)}")
    return frozenset(cpus)


def format_cpus(cpus: frozenset[int] | tuple[int, ...] | set[int]) -> str:
    """{0, 1, 2, 5} → "0-2,5"."""
    out: list[str] = []
    for c in sorted(cpus):
        if out and out[-1].endswith(f"-{c - 1}"):
            out[-1] = out[-1].rsplit("-", 1)[0] + f"-{c}"
        elif out and out[-1] == str(c - 1):
            out[-1] = f"{c - 1}-{c}"
        else:
            out.append(str(c))
    return ",".join(out) or "-"


def _available_cpus() -> tuple[int, ...]:
    getter = getattr(os, "sched_getaffinity", None)
    if getter is None:
        return ()
    return tuple(sorted(getter(0)))


def _os_reason(exc: OSError, *, memory: bool = False) -> str:
    code = exc.errno
    text = os.strerror(code) if code else str(exc)
    if memory and code in (errno.EPERM, errno.ENOMEM):
        text += " (RLIMIT_MEMLOCK too small; needs root or CAP_IPC_LOCK)"
    elif code == errno.EPERM:
        text += " (needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO)"
    return text


def _set_fifo(priority: int) -> str | None:
    """SCHED_FIFO for the calling thread; None on success, else the reason."""
    setter = getattr(os, "sched_setscheduler", None)
    fifo = getattr(os, "SCHED_FIFO", None)
    if setter is None or fifo is None:
        return f"SCHED_FIFO: not available on {sys.platform}"
    policy = fifo | getattr(os, "SCHED_RESET_ON_FORK", 0)
    try:
        setter(0, policy, os.sched_param(priority))
    except OSError as exc:
        return f"SCHED_FIFO priority {priority}: {_os_reason(exc)}"
    return None


def _libc() -> Any:
    name = ctypes.util.find_library("c") or "libc.so.6"
    return ctypes.CDLL(name, use_errno=True)


def _mlockall() -> str | None:
    if not sys.platform.startswith("linux"):
        return f"mlockall: not available on {sys.platform}"
    try:
        fn = _libc().mlockall
    except (OSError, AttributeError) as exc:
        return f"mlockall: {exc}"
    fn.argtypes = (ctypes.c_int,)
    fn.restype = ctypes.c_int
    if fn(MCL_CURRENT | MCL_FUTURE) != 0:
        return f"mlockall: {_os_reason(OSError(ctypes.get_errno(), ''), memory=True)}"
    return None


def _munlockall() -> None:
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            _libc().munlockall()


def _set_affinity(cpus: frozenset[int]) -> str | None:
    setter = getattr(os, "sched_setaffinity", None)
    if setter is None:
        return f"CPU affinity: not available on {sys.platform}"
    try:
        setter(0, cpus)
    except OSError as exc:
        return f"CPU {format_cpus(cpus)}: {_os_reason(exc)}"
    return None


def apply_realtime(request: RealtimeRequest) -> RealtimeOutcome:
    """Ask the OS for `request` on the calling thread; never raises for a refusal."""
    refused: list[str] = []
    if request.cpus is not None and (reason := _set_affinity(request.cpus)) is not None:
        refused.append(reason)
    locked = False
    if request.lock_memory:
        reason = _mlockall()
        locked = reason is None
        if reason is not None:
            refused.append(reason)
    reason = _set_fifo(request.priority)
    if reason is not None:
        refused.append(reason)
    return RealtimeOutcome(
        fifo_priority=request.priority if reason is None else None,
        memory_locked=locked,
        cpus=_available_cpus(),
        refused=tuple(refused),
        asked=request,
    )


class RealtimeScope:
    """`with RealtimeScope(request) as outcome:` real time for the block, on the calling thread;
    the policy, the affinity and the memory lock before it are restored on exit."""

    def __init__(self, request: RealtimeRequest) -> None:
        self.request = request
        self.outcome: RealtimeOutcome | None = None
        self._policy: tuple[int, int] | None = None
        self._cpus: tuple[int, ...] = ()

    def __enter__(self) -> RealtimeOutcome:
        getter = getattr(os, "sched_getscheduler", None)
        if getter is not None:
            self._policy = (getter(0), os.sched_getparam(0).sched_priority)
        self._cpus = _available_cpus()
        self.outcome = apply_realtime(self.request)
        return self.outcome

    def __exit__(self, *exc: object) -> None:
        out = self.outcome
        if out is None:
            return
        if out.realtime and self._policy is not None:
            policy, prio = self._policy
            with contextlib.suppress(OSError):
                os.sched_setscheduler(0, policy, os.sched_param(prio))
        if self.request.cpus is not None and self._cpus:
            with contextlib.suppress(OSError):
                os.sched_setaffinity(0, self._cpus)
        if out.memory_locked:
            _munlockall()
        self.outcome = None


def release_thread(cpus: tuple[int, ...] | frozenset[int] | None = None) -> None:
    """In a worker thread started by a real-time thread: SCHED_OTHER (should SCHED_RESET_ON_FORK
    be missing) and the CPUs given (default: every CPU the process may use), so off-tick work
    never competes with the tick on its CPU."""
    getter = getattr(os, "sched_getscheduler", None)
    other = getattr(os, "SCHED_OTHER", None)
    if getter is not None and other is not None and getter(0) != other:
        with contextlib.suppress(OSError):
            os.sched_setscheduler(0, other, os.sched_param(0))
    setter = getattr(os, "sched_setaffinity", None)
    if setter is None:
        return
    target = frozenset(cpus) if cpus is not None else frozenset(range(os.cpu_count() or 1))
    with contextlib.suppress(OSError):
        setter(0, target)
