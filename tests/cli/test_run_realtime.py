"""`cs8c-client run --realtime`: real time where the OS allows it, else its one-line refusal;
never on simulated time; bad values named before anything runs."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

import pytest

from cs8c_client.cli.main import main

pytestmark = pytest.mark.slow


def _run(tmp_path: Path, *extra: str) -> int:
    return main(
        [
            "run", "--transport", "plant", "--record-dir", str(tmp_path), "--keys", "",
            "--max-seconds", "0.4", "--pendant", "none", "--library", "none", "--no-report",
            *extra,
        ]
    )  # fmt: skip


def test_realtime_on_the_wall_clock_took_effect_or_said_why(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    cpu = max(os.sched_getaffinity(0))
    before = os.sched_getscheduler(0), os.sched_getaffinity(0)
    with caplog.at_level(logging.INFO):
        assert _run(tmp_path, "--realtime", "--rt-priority", "20", "--cpu", str(cpu)) == 0
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("realtime: ")]
    assert len(lines) == 1
    rt = json.loads((tmp_path / "run.json").read_text())["process"]["realtime"]
    if rt["realtime"]:
        assert lines[0].startswith("realtime: SCHED_FIFO priority 20")
        assert rt["priority"] == 20 and rt["cpus"] == [cpu]
    else:
        assert "refused: " in lines[0] and "SCHED_FIFO" in lines[0] and rt["refused"]
    assert (os.sched_getscheduler(0), os.sched_getaffinity(0)) == before  # restored


def test_the_tick_stages_are_in_the_run_facts(tmp_path: Path) -> None:
    assert _run(tmp_path, "--fast") == 0
    stages = json.loads((tmp_path / "run.json").read_text())["process"]["stages_us"]
    assert set(stages) == {
        "keys", "sensor", "state", "controller", "motion", "telemetry", "arm_write",
    }  # fmt: skip
    assert all(s["p99_us"] >= s["p50_us"] > 0.0 for s in stages.values())


def test_realtime_is_not_used_on_simulated_time(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.INFO):
        assert _run(tmp_path, "--fast", "--realtime") == 0
    assert any("realtime: not used on simulated time" in r.getMessage() for r in caplog.records)
    rt = json.loads((tmp_path / "run.json").read_text())["process"]["realtime"]
    assert rt["realtime"] is False
    assert os.sched_getscheduler(0) == os.SCHED_OTHER


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--rt-priority", "0"], "--rt-priority=0: allowed 1..99"),
        (["--cpu", "x"], "--cpu=x: allowed CPU numbers >= 0"),
        (["--cpu", "4096"], "--cpu=4096: allowed CPUs of this machine"),
    ],
)
def test_bad_realtime_values_are_refused_by_name(
    tmp_path: Path, flags: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _run(tmp_path, "--realtime", *flags) == 64
    assert message in capsys.readouterr().err
