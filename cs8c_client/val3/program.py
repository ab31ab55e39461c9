"""An application's `start()` as the cell's REPLAY program (the in-memory replay's interface).

The cell steps it once per tick after the motion layer's inputs are set, exactly as it steps
`teach.replay.ReplayProgram`; it collects the executed (measured) tool path from the first
queued movel to the end, and ends once the task is done and the arm has arrived (the
commanded motion ended and the arm settled, or `settle_timeout_s` passed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from cs8c_client.motion import Cs8cMotion
from cs8c_client.motion.arm_model import KinematicModel
from cs8c_client.teach.replay import PathWatch, ReplayState
from cs8c_client.val3.interpreter import TaskState, Val3Task
from cs8c_client.val3.loader import Val3Application

__all__ = ["Val3Replay"]

FloatArray = NDArray[np.float64]


@dataclass
class Val3Replay(PathWatch):
    app: Val3Application
    motion: Cs8cMotion
    kin: KinematicModel
    state: ReplayState = ReplayState.IDLE
    error: str | None = None
    executed_B: list[FloatArray] = field(default_factory=list)  # measured tool tip (m)
    commanded_B: list[FloatArray] = field(default_factory=list)  # here(): commanded tip (m)
    started_at: float | None = None
    traced_at: float | None = None
    finished_at: float | None = None
    settle_timeout_s: float = 0.5
    task: Val3Task | None = None
    _ended_at: float | None = None

    @property
    def name(self) -> str:
        return self.app.name

    def start(self, now: float) -> None:
        self.started_at = now
        self.task = Val3Task(self.app, self.motion, self.kin)
        self.state = ReplayState.CONNECTING

    def step(self, now: float, tool_tip_measured_B: FloatArray) -> None:
        task = self.task
        if task is None or not self.running:
            return
        if task.running:
            task.step(now)
            if self.state is ReplayState.CONNECTING and task.first_movel_at is not None:
                self.state = ReplayState.TRACING
                self.traced_at = now
        if self.state is ReplayState.TRACING:
            # From the tick the first movel is queued, as the in-memory replay collects.
            self._record(tool_tip_measured_B)
        if task.running:
            return
        if task.state is TaskState.FAILED:
            self._fail(now, task.error)
            return
        if self._arrived(now):
            self.state = ReplayState.DONE
            self.finished_at = now
