"""`netbox-server --realtime`: SCHED_FIFO where the OS allows it, else one line saying why; the
ready line is unchanged; a bad value is named."""

from __future__ import annotations

import os
import signal

from netbox_harness import FREE, spawn_box


def test_realtime_box_says_what_it_got_and_serves() -> None:
    cpu = str(min(os.sched_getaffinity(0)))
    p = spawn_box(*FREE, "--realtime", "--cpu", cpu, "--stats-interval", "0")
    try:
        assert p.stdout is not None
        assert p.stdout.readline().startswith("netbox-server ready rdt=127.0.0.1:")
        policy = os.sched_getscheduler(p.pid) & ~getattr(os, "SCHED_RESET_ON_FORK", 0)
        affinity = os.sched_getaffinity(p.pid)
    finally:
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=20)
    assert p.returncode == 0
    lines = [ln for ln in err.splitlines() if "netbox-server realtime: " in ln]
    assert len(lines) == 1
    if policy == os.SCHED_FIFO:
        assert "netbox-server realtime: SCHED_FIFO priority 40" in lines[0]
        assert affinity == {int(cpu)}
    else:
        assert "refused: " in lines[0] and "SCHED_FIFO" in lines[0]


def test_a_bad_realtime_priority_is_named() -> None:
    p = spawn_box(*FREE, "--realtime", "--rt-priority", "100")
    _, err = p.communicate(timeout=20)
    assert p.returncode == 2
    assert "--rt-priority=100: allowed 1..99" in err
