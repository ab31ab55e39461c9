"""REPLAY: the paper's replay program, run one instruction per tick like a VAL3 task.

    movej(first point)                 // connection move, joint space
    while i < nPoint
        movel(Position[i], tTool, mNomSpeed)
        i = i + 1
    endWhile
    waitEndMove()

A VAL3 program runs ahead of the arm: each move instruction only queues a command and blocks
when the motion memory is full. Here `step()` is called once per tick and queues at most one
move, so the costly straight-line check of `movel` (IK along the line) never piles up inside one
4 ms cycle. The executed tool path (measured, from the plant) is collected from the end of the
connection move to the end of the last move, for the deviation figures.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from cs8c_client.motion import Cs8cMotion, MDesc, MotionQueueFull, Val3MotionError

FloatArray = NDArray[np.float64]


class ReplayState(enum.Enum):
    IDLE = "idle"
    CONNECTING = "connecting"  # the movej to the first point is running
    TRACING = "tracing"  # movel through the points
    DONE = "done"
    FAILED = "failed"


class PathProgram(Protocol):
    """What the cell steps in REPLAY: this in-memory program, or a VAL3 application's start()
    (cs8c_client/val3/program.py)."""

    state: ReplayState
    error: str | None
    started_at: float | None
    traced_at: float | None
    finished_at: float | None

    def start(self, now: float) -> None: ...

    def step(self, now: float, tool_tip_measured_B: FloatArray) -> None: ...

    @property
    def running(self) -> bool: ...

    def executed_path_B(self) -> FloatArray: ...

    def commanded_path_B(self) -> FloatArray: ...


class PathWatch:
    """What both REPLAY programs do around their moves (this one and val3/program.py's
    `Val3Replay`): record the measured and the commanded tool tip per tick, tell when the arm
    has arrived, end in FAILED with a reason. Needs the attributes `PathProgram` names, plus
    `motion`, `executed_B`, `commanded_B`, `settle_timeout_s` and `_ended_at`."""

    motion: Cs8cMotion
    state: ReplayState
    error: str | None
    finished_at: float | None
    executed_B: list[FloatArray]
    commanded_B: list[FloatArray]
    settle_timeout_s: float
    _ended_at: float | None

    def _fail(self, now: float, reason: str | None) -> None:
        self.state = ReplayState.FAILED
        self.error = reason
        self.finished_at = now

    def _arrived(self, now: float) -> bool:
        """The commanded motion has ended (`waitEndMove`) and the arm has settled on it, or
        `settle_timeout_s` has passed since (an operator still holding the tool, say)."""
        if not self.motion.end_of_moves():
            self._ended_at = None
            return False
        if self._ended_at is None:
            self._ended_at = now
        return self.motion.is_settled() or now - self._ended_at >= self.settle_timeout_s

    def _record(self, tool_tip_measured_B: FloatArray) -> None:
        """This tick's measured tool tip and the commanded one (VAL3 here())."""
        self.executed_B.append(np.array(tool_tip_measured_B, dtype=np.float64))
        self.commanded_B.append(self.motion.here()[:3, 3].copy())

    @property
    def running(self) -> bool:
        return self.state in (ReplayState.CONNECTING, ReplayState.TRACING)

    def executed_path_B(self) -> FloatArray:
        if not self.executed_B:
            return np.zeros((0, 3))
        return np.vstack(self.executed_B)

    def commanded_path_B(self) -> FloatArray:
        """The commanded tool tip at the same ticks (VAL3 here(): what the drives are sent)."""
        if not self.commanded_B:
            return np.zeros((0, 3))
        return np.vstack(self.commanded_B)


@dataclass
class ReplayProgram(PathWatch):
    """Queue a connection move and one movel per compressed point; watch the executed path."""

    motion: Cs8cMotion
    poses_B: list[FloatArray]  # 4×4 tool poses T_B_T of the compressed path (m)
    mdesc: MDesc
    connect_mdesc: MDesc
    state: ReplayState = ReplayState.IDLE
    error: str | None = None
    executed_B: list[FloatArray] = field(default_factory=list)  # measured tool tip (m)
    commanded_B: list[FloatArray] = field(default_factory=list)  # here(): commanded tip (m)
    started_at: float | None = None
    traced_at: float | None = None
    finished_at: float | None = None
    settle_timeout_s: float = 0.5
    _next: int = 1
    _ended_at: float | None = None

    def start(self, now: float) -> None:
        if not self.poses_B:
            self._fail(now, "replay: the compressed path is empty")
            return
        self.started_at = now
        try:
            self.motion.movej(self.poses_B[0], self.connect_mdesc)
        except Val3MotionError as exc:
            self._fail(now, f"replay: connection move rejected: {exc}")
            return
        self.motion.wait_end_move()
        self.state = ReplayState.CONNECTING

    def step(self, now: float, tool_tip_measured_B: FloatArray) -> None:
        """One tick of the program (call after the motion layer ticked)."""
        if self.state is ReplayState.CONNECTING:
            if self._arrived(now):
                self.state = ReplayState.TRACING
                self.traced_at = now
                self._ended_at = None
            return
        if self.state is not ReplayState.TRACING:
            return
        self._record(tool_tip_measured_B)
        if self._next < len(self.poses_B):
            if self.motion.queue_free() > 0:
                try:
                    self.motion.movel(self.poses_B[self._next], self.mdesc)
                except MotionQueueFull:
                    return
                except Val3MotionError as exc:
                    self.motion.reset_motion()
                    self._fail(now, f"replay: movel to point {self._next} rejected: {exc}")
                    return
                self._next += 1
                if self._next == len(self.poses_B):
                    self.motion.wait_end_move()
            return
        if self._arrived(now):
            self.state = ReplayState.DONE
            self.finished_at = now
