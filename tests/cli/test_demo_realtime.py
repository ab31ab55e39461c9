"""teach-demo passes --realtime on to the box and the controller on the wall clock (each on a
CPU of its own when there are two), never with --fast, and says which mode the controller ran
in from run.json."""

from __future__ import annotations

import os

from cs8c_client.cli.demo import build_parser, realtime_argv, realtime_mode


def test_on_the_wall_clock_both_processes_get_it_on_different_cpus() -> None:
    box, client = realtime_argv(build_parser().parse_args([]))
    cpus = sorted(os.sched_getaffinity(0))
    assert box[0] == client[0] == "--realtime"
    if len(cpus) >= 2:
        assert box[1:] == ["--cpu", str(cpus[0])] and client[1:] == ["--cpu", str(cpus[-1])]


def test_not_with_fast_nor_no_realtime() -> None:
    assert realtime_argv(build_parser().parse_args(["--fast"])) == ([], [])
    assert realtime_argv(build_parser().parse_args(["--no-realtime"])) == ([], [])


def test_the_mode_line_comes_from_the_run_facts() -> None:
    granted = {"realtime": True, "priority": 50, "cpus": [1], "refused": []}
    assert realtime_mode({"process": {"realtime": granted}}) == "SCHED_FIFO 50, CPU 1"
    refused = {"realtime": False, "refused": ["SCHED_FIFO priority 50: Operation not permitted"]}
    assert realtime_mode({"process": {"realtime": refused}}) == (
        "refused: SCHED_FIFO priority 50: Operation not permitted"
    )
    assert realtime_mode({"process": {}}) == "off"
