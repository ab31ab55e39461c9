"""The TEACH recorder: one CSV row per sample period, appended and flushed as it goes.

File format (UTF-8 CSV, one header row that names every unit, then one row per sample):

    t_s, x_B_m, y_B_m, z_B_m, qw_B, qx_B, qy_B, qz_B, q1_rad … q6_rad,
    fx_T_N, fy_T_N, fz_T_N, tx_T_Nm, ty_T_Nm, tz_T_Nm

- ``t_s``: the ``now`` the scheduler handed to :meth:`Recorder.offer` (s);
- tool pose in the base frame B: position (m) and unit quaternion w, x, y, z (w >= 0);
- joints (rad); wrench in the tool frame T (N, N·m).

Each row is written whole and flushed to the operating system, so a crash of the process loses
nothing already recorded (``fsync=True`` also survives a power cut, at the cost of a disk sync
per row: keep it off inside the 4 ms task). A crash in the middle of a write can leave a torn
last line: :func:`load_recording` drops it and says so in ``Recording.torn_tail``.

Pure: the recorder never reads a clock; the caller passes ``now``. Its file is its only I/O.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cs8c_client.teach.quaternions import quat_from_matrix

__all__ = [
    "COLUMNS",
    "DEFAULT_PERIOD",
    "Recorder",
    "Recording",
    "RecordingFormatError",
    "load_recording",
]

DEFAULT_PERIOD = 0.04  # s, the paper's sampling of here()

COLUMNS: tuple[str, ...] = (
    "t_s",
    "x_B_m",
    "y_B_m",
    "z_B_m",
    "qw_B",
    "qx_B",
    "qy_B",
    "qz_B",
    *(f"q{i}_rad" for i in range(1, 7)),
    "fx_T_N",
    "fy_T_N",
    "fz_T_N",
    "tx_T_Nm",
    "ty_T_Nm",
    "tz_T_Nm",
)
_HEADER = ",".join(COLUMNS) + "\n"

FloatArray = NDArray[np.float64]


class RecordingFormatError(ValueError):
    """A recording file is not in the format above (other than a torn last line)."""


def _vector(name: str, value: ArrayLike, size: int) -> FloatArray:
    v = np.asarray(value, dtype=np.float64).reshape(-1)
    if v.shape != (size,) or not np.isfinite(v).all():
        raise ValueError(f"{name}: allowed {size} finite numbers, got shape {np.shape(value)}")
    return v


class Recorder:
    """Appends one row per ``period`` (s) of TEACH to ``path``.

    The first :meth:`offer` records and fixes the time origin t0; after that a row is recorded
    by the first offer at or after each boundary t0 + k·period (k = 1, 2, …). Boundaries are
    computed from t0, so the rows do not drift; a late offer records once, never a burst.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        period: float = DEFAULT_PERIOD,
        *,
        fsync: bool = False,
    ) -> None:
        if not (math.isfinite(period) and 0.0 < period <= 60.0):
            raise ValueError(f"period={period!s}: allowed 0 < period <= 60 s")
        self.path = Path(path)
        self.period = float(period)
        self._fsync = fsync
        self._file: IO[str] | None = open(  # noqa: SIM115 - lives as long as the recorder
            self.path, "x", encoding="utf-8", newline=""
        )  # exclusive: a recording is never overwritten (FileExistsError instead)
        self._t0: float | None = None
        self._last_k = -1
        self.rows = 0
        self._write(_HEADER)

    @property
    def closed(self) -> bool:
        return self._file is None

    def _write(self, text: str) -> None:
        assert self._file is not None
        self._file.write(text)
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())

    def due(self, now: float) -> bool:
        """Whether `offer(now, ...)` would write a row (or refuse the call): False only for a
        sample inside a period already recorded, so the caller can skip computing the pose."""
        if self._file is None or self._t0 is None or not now >= self._t0:
            return True  # the first row, or offer's own error
        return math.floor((now - self._t0) / self.period + 1e-9) > self._last_k

    def offer(self, now: float, T_B_T: ArrayLike, q: ArrayLike, w_T: ArrayLike) -> bool:
        """Record this sample if a period boundary has been crossed; True if a row was written.

        ``now`` (s); ``T_B_T`` 4×4 pose of the tool in the base frame (m); ``q`` 6 joints
        (rad); ``w_T`` wrench in the tool frame [Fx, Fy, Fz, Tx, Ty, Tz] (N, N·m).
        """
        if self._file is None:
            raise RuntimeError("Recorder.offer: the recorder is closed")
        if not math.isfinite(now):
            raise ValueError(f"now={now!s}: allowed a finite time in s")
        if self._t0 is None:
            k = 0
        else:
            if now < self._t0:
                raise ValueError(f"now={now!s}: allowed >= the first sample time {self._t0!s}")
            # The small slack absorbs float error in now = t0 + k * period.
            k = math.floor((now - self._t0) / self.period + 1e-9)
            if k <= self._last_k:
                return False
        T = np.asarray(T_B_T, dtype=np.float64)
        if T.shape != (4, 4) or not np.isfinite(T).all():
            raise ValueError(f"T_B_T: allowed a finite 4x4 pose, got shape {T.shape}")
        joints = _vector("q", q, 6)
        wrench = _vector("w_T", w_T, 6)
        quat = quat_from_matrix(T[:3, :3])
        values = (now, *T[:3, 3], *quat, *joints, *wrench)
        self._write(",".join(repr(float(v)) for v in values) + "\n")
        if self._t0 is None:
            self._t0 = now
        self._last_k = k
        self.rows += 1
        return True

    def close(self) -> None:
        """Close the file; the recording stays on disk. Closing twice is harmless."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def discard(self) -> None:
        """Close and delete the file (F8 in TEACH: the recording is thrown away)."""
        self.close()
        self.path.unlink(missing_ok=True)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class Recording:
    """A loaded recording. Arrays have one row per sample."""

    t: FloatArray  # (N,) s
    p_B: FloatArray  # (N, 3) m, tool position in base frame B
    quat_B: FloatArray  # (N, 4) w, x, y, z, tool orientation in B
    q: FloatArray  # (N, 6) rad
    w_T: FloatArray  # (N, 6) N, N·m, tool frame
    torn_tail: str | None = None  # the dropped torn last line, if the writer crashed mid-row

    def __len__(self) -> int:
        return int(self.t.shape[0])


def _parse_row(line: str) -> list[float] | None:
    fields = line.split(",")
    if len(fields) != len(COLUMNS):
        return None
    try:
        values = [float(f) for f in fields]
    except ValueError:
        return None
    return values if all(math.isfinite(v) for v in values) else None


def load_recording(path: str | os.PathLike[str]) -> Recording:
    """Load a recording written by :class:`Recorder`.

    A damaged last line (no newline, wrong field count, or not numbers: the mark of a crash
    mid-write) is dropped and returned in ``torn_tail``; damage anywhere else raises
    :class:`RecordingFormatError` with the line number.
    """
    text = Path(path).read_text(encoding="utf-8")
    lines = text.split("\n")
    # A complete file ends with "\n", so the final split element is "" unless the tail is torn.
    tail = lines.pop()
    if not lines or lines[0] + "\n" != _HEADER:
        raise RecordingFormatError(f"{path}: line 1: allowed the header {_HEADER.strip()!r}")
    rows: list[list[float]] = []
    # A tail without its newline is torn even if it parses: its last number may be cut short.
    torn: str | None = tail if tail else None
    body = lines[1:]
    for number, line in enumerate(body, start=2):
        values = _parse_row(line)
        if values is None:
            if number == len(body) + 1 and torn is None:
                torn = line
                continue
            raise RecordingFormatError(f"{path}: line {number}: allowed {len(COLUMNS)} numbers")
        rows.append(values)
    data = np.array(rows, dtype=np.float64).reshape(-1, len(COLUMNS))
    return Recording(
        t=data[:, 0].copy(),
        p_B=data[:, 1:4].copy(),
        quat_B=data[:, 4:8].copy(),
        q=data[:, 8:14].copy(),
        w_T=data[:, 14:20].copy(),
        torn_tail=torn,
    )
