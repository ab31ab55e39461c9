"""Real time where the OS allows it (common/realtime.py): each request takes effect or is refused
in one line, and the scope restores what was there before."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from common.errors import FieldRangeError
from common.realtime import (
    RealtimeOutcome,
    RealtimeRequest,
    RealtimeScope,
    format_cpus,
    parse_cpus,
    release_thread,
)

ROOT = Path(__file__).resolve().parents[2]
linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux scheduling")


@pytest.mark.parametrize("priority", [0, 100, -5, True])
def test_a_priority_out_of_range_names_the_field(priority: int) -> None:
    with pytest.raises(FieldRangeError, match=r"^priority=.*: allowed 1\.\.99$"):
        RealtimeRequest(priority)


def test_cpu_lists_parse_and_format() -> None:
    assert parse_cpus("0") == {0}
    assert format_cpus(frozenset({0, 1, 2, 5})) == "0-2,5"
    assert format_cpus((3,)) == "3"
    assert format_cpus(set()) == "-"
    cpus = sorted(os.sched_getaffinity(0))
    text = f"{cpus[0]}-{cpus[-1]}"
    assert parse_cpus(text) == set(range(cpus[0], cpus[-1] + 1)) & set(range(cpus[-1] + 1))


@pytest.mark.parametrize("text", ["x", "-1", "3-1", "1,,2", ""])
def test_a_bad_cpu_list_names_the_flag(text: str) -> None:
    with pytest.raises(FieldRangeError, match=r"^--cpu=.*: allowed CPU numbers >= 0"):
        parse_cpus(text)


def test_a_cpu_this_machine_does_not_have_is_refused() -> None:
    missing = max(os.sched_getaffinity(0)) + 64
    with pytest.raises(FieldRangeError, match=r"--cpu=.*: allowed CPUs of this machine"):
        parse_cpus(str(missing))


def test_the_line_says_what_was_refused_and_that_it_runs_without() -> None:
    out = RealtimeOutcome(
        fifo_priority=None,
        memory_locked=False,
        cpus=(0, 1),
        refused=("SCHED_FIFO priority 50: Operation not permitted",),
    )
    assert out.line() == (
        "realtime: SCHED_OTHER, CPU 0-1; refused: SCHED_FIFO priority 50: Operation not "
        "permitted (running without real-time priority)"
    )
    assert out.as_dict()["policy"] == "SCHED_OTHER" and not out.realtime
    granted = RealtimeOutcome(fifo_priority=50, memory_locked=True, cpus=(1,))
    assert granted.line("box") == "box: SCHED_FIFO priority 50, memory locked, CPU 1"


@linux_only
def test_the_scope_takes_effect_or_says_why_and_restores_the_thread() -> None:
    policy0 = os.sched_getscheduler(0)
    cpus0 = os.sched_getaffinity(0)
    cpu = max(cpus0)
    seen: dict[str, object] = {}

    def worker() -> None:
        seen["policy"] = os.sched_getscheduler(0)
        release_thread(tuple(cpus0))
        seen["cpus"] = os.sched_getaffinity(0)

    with RealtimeScope(RealtimeRequest(10, frozenset({cpu}), lock_memory=False)) as out:
        policy = os.sched_getscheduler(0) & ~getattr(os, "SCHED_RESET_ON_FORK", 0)
        if out.realtime:
            assert policy == os.SCHED_FIFO and os.sched_getparam(0).sched_priority == 10
            assert out.refused == ()
        else:  # refused: said so, in the line, and nothing pretends
            assert policy == policy0
            assert any("SCHED_FIFO" in r for r in out.refused)
            assert "refused: " in out.line()
        assert os.sched_getaffinity(0) == {cpu} and out.cpus == (cpu,)
        t = threading.Thread(target=worker)
        t.start()
        t.join()
    # a thread started under SCHED_FIFO runs SCHED_OTHER (reset on fork), and is released
    assert seen["policy"] == os.SCHED_OTHER and seen["cpus"] == cpus0
    assert os.sched_getscheduler(0) == policy0 and os.sched_getaffinity(0) == cpus0


CHILD = """
import os, resource, sys
sys.path.insert(0, sys.argv[1])
from common.realtime import RealtimeRequest, apply_realtime
resource.setrlimit(resource.RLIMIT_MEMLOCK, (0, 0))
if os.geteuid() == 0:
    os.setgid(65534)
    os.setuid(65534)  # nobody: no CAP_SYS_NICE, no CAP_IPC_LOCK
out = apply_realtime(RealtimeRequest(50))
print(out.line())
print(os.sched_getscheduler(0) == os.SCHED_OTHER)
"""


@linux_only
def test_an_unprivileged_process_is_refused_in_one_line_and_runs_normally() -> None:
    if resource_limits_forbid():
        pytest.skip("cannot drop privileges here")
    done = subprocess.run(
        [sys.executable, "-c", CHILD, str(ROOT)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    line, still_other = done.stdout.splitlines()
    assert line.startswith("realtime: SCHED_OTHER, CPU ")
    assert (
        "refused: mlockall: " in line and "SCHED_FIFO priority 50: Operation not permitted" in line
    )
    assert line.endswith("(running without real-time priority)")
    assert still_other == "True"


def resource_limits_forbid() -> bool:
    """Non-root with an RLIMIT_RTPRIO that allows priority 50 cannot test the refusal."""
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_RTPRIO)
    return os.geteuid() != 0 and (soft == resource.RLIM_INFINITY or soft >= 50)
