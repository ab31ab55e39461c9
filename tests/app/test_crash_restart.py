"""Crash and restart, as a user would see it: `kill -9` of either process mid-teach, then a
restart on the same record folder. Nothing recorded is lost or overwritten."""

from __future__ import annotations

import asyncio
import json
import signal
import time
from pathlib import Path
from typing import Any

import pytest

from cs8c_client.cli.processes import (
    EPHEMERAL_PORT_ARGS,
    NetBoxAddresses,
    start_netbox,
    start_process,
    stop_process,
)
from cs8c_client.teach.recording import RecordingFormatError, load_recording
from cs8c_client.teach.recording_dir import done_mark_path

pytestmark = pytest.mark.slow

BOX_ARGS = ["--source", "gauge", "--stats-interval", "0"]


def _client_args(addr: NetBoxAddresses, record_dir: Path, *extra: str) -> list[str]:
    return [
        "run", "--netbox", addr.host, "--tcp-port", str(addr.tcp_port),
        "--rdt-port", str(addr.rdt_port), "--http-port", str(addr.http_port),
        "--gauge-port", str(addr.gauge_port), "--record-dir", str(record_dir),
        "--pendant", "none", *extra,
    ]  # fmt: skip


def _complete_rows(path: Path) -> int:
    try:
        return len(load_recording(path))
    except FileNotFoundError:
        return 0
    except RecordingFormatError:  # created, its header not written yet (we poll a live file)
        return 0


async def _wait_rows(path: Path, rows: int, proc: asyncio.subprocess.Process) -> None:
    deadline = time.monotonic() + 60.0
    while _complete_rows(path) < rows:
        assert proc.returncode is None, "the client ended before it recorded enough"
        assert time.monotonic() < deadline, f"{path} never reached {rows} rows"
        await asyncio.sleep(0.005)


async def _finish(proc: asyncio.subprocess.Process, timeout_s: float = 120.0) -> int:
    assert proc.stdout is not None
    await asyncio.wait_for(proc.stdout.read(), timeout_s)
    return await asyncio.wait_for(proc.wait(), 10.0)


async def test_client_killed_mid_teach_then_restarted(tmp_path: Path) -> None:
    box, addr = await start_netbox([*EPHEMERAL_PORT_ARGS, *BOX_ARGS])
    first = tmp_path / "teach_001.csv"
    try:
        client = await start_process(
            "cs8c_client",
            _client_args(addr, tmp_path, "--fast", "--keys", "0.1:F1,2.2:F2,300:F1,301:F8,302:F8"),
        )
        try:
            await _wait_rows(first, 100, client)
            client.send_signal(signal.SIGKILL)
            await client.wait()
        finally:
            await stop_process(client)
        survived = first.read_bytes()
        rows = _complete_rows(first)
        assert rows >= 100 and not done_mark_path(first).exists()

        again = await start_process(
            "cs8c_client",
            _client_args(addr, tmp_path, "--fast", "--keys", "0.1:F1,2.2:F2,4.2:F1,4.4:F8,4.6:F8"),
        )
        try:
            assert await _finish(again) == 0
        finally:
            await stop_process(again)
    finally:
        assert await stop_process(box) == 0
    assert first.read_bytes() == survived  # not truncated, not appended to
    report: dict[str, Any] = json.loads((tmp_path / "run.json").read_text())
    assert report["recording"] == str(tmp_path / "teach_002.csv")
    assert report["samples"] == round((4.2 - 2.2) / 0.04)
    assert report["interrupted_recordings"][0]["path"] == str(first)
    assert report["interrupted_recordings"][0]["rows"] == rows
    assert any("teach_001.csv: cut off by a crash" in e for e in report["events"])


async def test_box_killed_mid_teach_then_restarted(tmp_path: Path) -> None:
    """Wall clock, no virtual operator: the box dies while recording and comes back on the same
    ports. The recording made so far is closed whole (FAULT keeps it), a new teach after the
    fault takes the next name, and nothing is overwritten."""
    box, addr = await start_netbox([*EPHEMERAL_PORT_ARGS, *BOX_ARGS])
    same_ports = [
        "--rdt-port", str(addr.rdt_port), "--tcp-port", str(addr.tcp_port),
        "--http-port", str(addr.http_port), "--gauge-port", str(addr.gauge_port),
    ]  # fmt: skip
    first = tmp_path / "teach_001.csv"
    keys = "0.1:F1,0.4:F2,4.0:F1,4.3:F2,5.5:F1,6.0:F8,6.2:F8"
    client = await start_process(
        "cs8c_client", _client_args(addr, tmp_path, "--operator", "none", "--keys", keys)
    )
    try:
        await _wait_rows(first, 20, client)
        box.send_signal(signal.SIGKILL)
        await box.wait()
        rows_at_kill = _complete_rows(first)
        box, _ = await start_netbox([*same_ports, *BOX_ARGS])
        assert await _finish(client) == 0
    finally:
        await stop_process(client)
        await stop_process(box)
    report: dict[str, Any] = json.loads((tmp_path / "run.json").read_text())
    assert any("protective stop" in e for e in report["events"]), report["events"]
    kept = load_recording(first)
    assert len(kept) >= rows_at_kill and kept.torn_tail is None
    assert done_mark_path(first).is_file()  # closed by the fault, not cut off
    second = tmp_path / "teach_002.csv"
    assert report["recording"] == str(second) and report["samples"] > 10
    assert report["interrupted_recordings"] == []
