"""TEACH recorder: period boundaries, round trip, crash safety, torn tails, VAL3 export."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cs8c_client.motion.val3_units import rotation_from_rxyz_deg
from cs8c_client.teach.quaternions import matrix_from_quat
from cs8c_client.teach.recording import (
    COLUMNS,
    Recorder,
    RecordingFormatError,
    load_recording,
)
from cs8c_client.teach.val3_export import compress, to_val3, write_val3_csv

ROOT = Path(__file__).resolve().parents[2]


def _pose(x: float, rz: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation_from_rxyz_deg(*np.degrees([0.1, -0.2, rz]))
    T[:3, 3] = [x, 0.25, 0.5]
    return T


def test_one_row_per_period_boundary_without_drift(tmp_path: Path) -> None:
    path = tmp_path / "rec.csv"
    with Recorder(path, period=0.04) as rec:
        written = [
            rec.offer(k * 0.004, _pose(k * 1e-4), np.zeros(6), np.zeros(6)) for k in range(251)
        ]
    # 4 ms ticks over 1 s: rows at 0, 0.04, …, 1.0, i.e. every 10th tick.
    assert [k for k, w in enumerate(written) if w] == list(range(0, 251, 10))
    loaded = load_recording(path)
    assert len(loaded) == 26 and loaded.torn_tail is None
    np.testing.assert_allclose(np.diff(loaded.t), 0.04, atol=1e-12)


def test_due_says_beforehand_what_offer_does(tmp_path: Path) -> None:
    rec = Recorder(tmp_path / "d.csv", period=0.04)
    z = np.zeros(6)
    for now in (10.0, 10.03, 10.13, 10.159, 10.16, 10.199, 10.2, 13.0):
        due = rec.due(now)
        assert rec.offer(now, _pose(0), z, z) is due
    assert rec.due(9.0)  # before the first row: offer's own error, not a silent skip
    with pytest.raises(ValueError, match="allowed >= the first sample time"):
        rec.offer(9.0, _pose(0), z, z)
    rec.close()
    assert rec.due(13.01)  # closed: offer raises
    with pytest.raises(RuntimeError, match="closed"):
        rec.offer(13.01, _pose(0), z, z)


def test_late_offer_records_once_and_realigns(tmp_path: Path) -> None:
    rec = Recorder(tmp_path / "r.csv", period=0.04)
    z = np.zeros(6)
    assert rec.offer(10.0, _pose(0), z, z)
    assert not rec.offer(10.03, _pose(0), z, z)
    assert rec.offer(10.13, _pose(0), z, z)  # three boundaries late: one row, no burst
    assert not rec.offer(10.159, _pose(0), z, z)
    assert rec.offer(10.16, _pose(0), z, z)  # the grid is t0 + k·period, not 10.13 + period
    rec.close()
    assert load_recording(tmp_path / "r.csv").t.tolist() == [10.0, 10.13, 10.16]


def test_round_trip_values_and_header_units(tmp_path: Path) -> None:
    path = tmp_path / "rec.csv"
    rng = np.random.default_rng(3)
    poses, qs, ws = [], [], []
    with Recorder(path, period=0.04) as rec:
        for k in range(20):
            T = _pose(0.01 * k, rz=0.05 * k)
            q, w = rng.normal(size=6), rng.normal(size=6) * 10
            assert rec.offer(0.04 * k, T, q, w)
            poses.append(T)
            qs.append(q)
            ws.append(w)
    header = path.read_text().splitlines()[0]
    assert header.split(",") == list(COLUMNS)
    assert "x_B_m" in header and "q1_rad" in header and "fx_T_N" in header and "tx_T_Nm" in header
    loaded = load_recording(path)
    np.testing.assert_array_equal(loaded.q, np.array(qs))  # repr round-trips exactly
    np.testing.assert_array_equal(loaded.w_T, np.array(ws))
    np.testing.assert_array_equal(loaded.p_B, np.array([T[:3, 3] for T in poses]))
    for T, quat in zip(poses, loaded.quat_B, strict=True):
        assert quat[0] >= 0.0
        np.testing.assert_allclose(matrix_from_quat(quat), T[:3, :3], atol=1e-12)


_WRITER = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    from cs8c_client.teach.recording import Recorder
    rec = Recorder(sys.argv[1], period=0.04)
    T = np.eye(4)
    for k in range(50):
        T[0, 3] = 0.001 * k
        rec.offer(0.04 * k, T, np.full(6, 0.1 * k), np.full(6, -1.0 * k))
    print("written", rec.rows, flush=True)
    time.sleep(60)  # killed here, never closed
    """
)


def test_killed_writer_loses_nothing_already_recorded(tmp_path: Path) -> None:
    path = tmp_path / "crash.csv"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(path)],
        stdout=subprocess.PIPE,
        env=env,
        text=True,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()  # bounded: the child prints within seconds or dies
        assert line.strip() == "written 50"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    loaded = load_recording(path)
    assert len(loaded) == 50 and loaded.torn_tail is None
    np.testing.assert_allclose(loaded.p_B[:, 0], 0.001 * np.arange(50))
    np.testing.assert_allclose(loaded.q[:, 3], 0.1 * np.arange(50))


def test_torn_last_line_is_dropped_and_reported(tmp_path: Path) -> None:
    path = tmp_path / "torn.csv"
    with Recorder(path) as rec:
        for k in range(5):
            rec.offer(0.04 * k, _pose(0.0), np.zeros(6), np.zeros(6))
    full = path.read_text()
    last = full.splitlines()[-1]
    # Cut mid-number (parses, but no newline) and mid-row (too few fields).
    for cut in (full[:-3], full[: len(full) - len(last) // 2]):
        path.write_text(cut)
        loaded = load_recording(path)
        assert len(loaded) == 4
        assert loaded.torn_tail is not None and last.startswith(loaded.torn_tail)
    # A last line that is complete but garbled is also reported, not raised.
    path.write_text(full + "1.0,2.0,oops\n")
    assert load_recording(path).torn_tail == "1.0,2.0,oops"
    # Damage in the middle is not a crash artefact.
    lines = full.splitlines(keepends=True)
    path.write_text("".join([*lines[:2], "garbage\n", *lines[2:]]))
    with pytest.raises(RecordingFormatError, match="line 3"):
        load_recording(path)
    path.write_text("not,a,header\n")
    with pytest.raises(RecordingFormatError, match="line 1"):
        load_recording(path)


def test_header_only_file_loads_empty(tmp_path: Path) -> None:
    rec = Recorder(tmp_path / "e.csv")
    rec.close()
    loaded = load_recording(tmp_path / "e.csv")
    assert len(loaded) == 0 and loaded.p_B.shape == (0, 3)


def test_discard_close_overwrite_and_bad_input(tmp_path: Path) -> None:
    path = tmp_path / "d.csv"
    rec = Recorder(path)
    assert path.exists()
    with pytest.raises(FileExistsError):
        Recorder(path)
    with pytest.raises(ValueError, match="T_B_T"):
        rec.offer(0.0, np.eye(3), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="q"):
        rec.offer(0.0, np.eye(4), np.zeros(5), np.zeros(6))
    with pytest.raises(ValueError, match="w_T"):
        rec.offer(0.0, np.eye(4), np.zeros(6), [0, 0, 0, 0, 0, math.nan])
    assert rec.offer(1.0, np.eye(4), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="now"):
        rec.offer(0.5, np.eye(4), np.zeros(6), np.zeros(6))
    rec.discard()
    assert not path.exists() and rec.closed
    with pytest.raises(RuntimeError, match="closed"):
        rec.offer(2.0, np.eye(4), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="period=0"):
        Recorder(tmp_path / "p.csv", period=0)
    path.write_text("old")
    with pytest.raises(FileExistsError):  # never overwritten, whatever is in it
        Recorder(path)
    assert path.read_text() == "old"


def test_compress_and_export_in_val3_units(tmp_path: Path) -> None:
    path = tmp_path / "rec.csv"
    n = 351
    with Recorder(path) as rec:
        for k in range(n):
            s = k / (n - 1)
            T = np.eye(4)
            T[:3, :3] = rotation_from_rxyz_deg(180.0, 0.0, 10.0 * s)
            T[:3, 3] = [0.5 + 0.1 * math.sin(2 * math.pi * s), 0.2 * s, 0.3]
            rec.offer(0.04 * k, T, np.zeros(6), np.zeros(6))
    loaded = load_recording(path)
    kept = compress(loaded, 0.001)
    assert 5 < len(kept) < 60 and kept[0] == 0 and kept[-1] == n - 1
    assert len(compress(loaded, 0.001, math.radians(0.01))) >= len(kept)
    pts = to_val3(loaded, kept)
    np.testing.assert_allclose(pts[0], [500.0, 0.0, 300.0, 180.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(pts[-1], [500.0, 200.0, 300.0, 180.0, 0.0, 10.0], atol=1e-9)
    out = write_val3_csv(tmp_path / "val3.csv", loaded, kept)
    lines = out.read_text().splitlines()
    assert lines[0] == "index,t_s,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg"
    assert len(lines) == len(kept) + 1
    assert lines[-1].startswith(f"{n - 1},{0.04 * (n - 1)!r},500.000000,200.000000,300.000000")
