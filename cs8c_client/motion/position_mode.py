"""Position mode: the VAL3 motion queue executed tick by tick.

Each active move follows its path with a smooth rest-ending profile on u (see profile.py).
Joint blending superposes two moves: the next move starts while the previous one runs its last
`leave` mm, timed so that the previous ends no later than the next reaches its `reach` mm, and
the commanded joints are q_rest + Σ (q_path(u) − q_path(0)). The blend is resolved only when the
next move is queued; until then a blended move stops at its leave point (as in VAL3 single-step).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from cs8c_client.motion.mdesc import Blend, MDesc
from cs8c_client.motion.paths import Path
from cs8c_client.motion.profile import SmoothProfile

FloatArray = npt.NDArray[np.float64]


@dataclass(slots=True)
class Move:
    """A queued move: id (VAL3 s7 move id), its path and mdesc; blend may be cancelled."""

    move_id: int
    path: Path
    mdesc: MDesc
    blend: bool = field(init=False)
    # Execution state, set on activation.
    t0: float = 0.0
    u0: float = 0.0
    u_goal: float = 1.0
    final: bool = False
    profile: SmoothProfile | None = None
    blend_at: float | None = None
    q_origin: FloatArray = field(default_factory=lambda: np.zeros(6))

    def __post_init__(self) -> None:
        self.blend = self.mdesc.blend is Blend.JOINT

    def u(self, t: float) -> float:
        assert self.profile is not None
        return self.u0 + self.profile.position(t - self.t0)

    def udot(self, t: float) -> float:
        assert self.profile is not None
        return self.profile.velocity(t - self.t0)

    def t_end(self) -> float:
        assert self.profile is not None
        return self.t0 + self.profile.duration

    def u_leave(self) -> float:
        leave = min(self.mdesc.leave_si, 0.5 * self.path.tcp_length)
        if leave <= 0.0:
            return 1.0
        return self.path.u_at_distance(self.path.tcp_length - leave)

    def plan(self, t: float, u_goal: float, final: bool) -> None:
        """(Re)plan from the state at time t to rest at u_goal."""
        if self.profile is None:
            u_now, v_now = 0.0, 0.0
        else:
            u_now, v_now = self.u(t), self.udot(t)
        lim = self.path.limits
        self.t0 = t
        self.u0 = u_now
        self.u_goal = max(u_goal, u_now)
        self.final = final
        self.profile = SmoothProfile(self.u_goal - u_now, v_now, lim.v, lim.a, lim.d)
        self.blend_at = None


def _reach_u(prev: Move, nxt: Move) -> float:
    reach = min(prev.mdesc.reach_si, 0.5 * nxt.path.tcp_length)
    if reach <= 0.0 or prev.path.tcp_length <= 0.0:
        return 0.0
    return nxt.path.u_at_distance(reach)


#: The longest interval between two set-points a mean speed is taken over (s); after a longer
#: silence the drive's watchdog has stopped the arm, and the speed is that of one period.
MAX_SPAN_S = 0.1


class PositionMode:
    """The motion queue and its executor. Commanded joints start at q_start (rad)."""

    def __init__(self, q_start: FloatArray, queue_size: int) -> None:
        self.q_rest = np.array(q_start, dtype=np.float64)
        self.q_cmd = self.q_rest.copy()
        self.t_cmd: float | None = None  # the time q_cmd is the set-point for (s)
        self.queue: deque[Move] = deque()
        self.active: list[Move] = []
        self.queue_size = queue_size
        self._stop_requested = False

    # -- queue -----------------------------------------------------------------------------
    def free(self) -> int:
        return self.queue_size - len(self.queue) - len(self.active)

    def push(self, move: Move) -> None:
        self.queue.append(move)

    def cancel_last_blend(self) -> None:
        """waitEndMove(): the last queued move stops at its target."""
        last = self.queue[-1] if self.queue else (self.active[-1] if self.active else None)
        if last is not None:
            last.blend = False

    def reset(self) -> None:
        """resetMotion(): flush the queue; active moves stop on their paths (next tick)."""
        self.queue.clear()
        self._stop_requested = True

    def end_of_moves(self) -> bool:
        return not self.queue and not self.active

    # -- execution ---------------------------------------------------------------------------
    def _activate(self, move: Move, t: float) -> None:
        move.q_origin = move.path.q_at(0.0)
        move.profile = None
        self._plan_goal(move, t)
        self.active.append(move)

    def _plan_goal(self, move: Move, t: float) -> None:
        """Plan to the target, or to the leave point if the blend is not resolved yet."""
        if move.blend and not self.queue:
            move.plan(t, move.u_leave(), final=False)
        else:
            move.plan(t, 1.0, final=True)

    def _stop_all(self, t: float) -> None:
        for m in self.active:
            assert m.profile is not None
            v = m.udot(t)
            dist = v * v / m.path.limits.d if v > 0.0 else 0.0
            m.blend = False
            m.plan(t, min(m.u(t) + dist, 1.0), final=True)
        self._stop_requested = False

    def _schedule(self, now: float, t_eval: float) -> None:
        """Start queued moves whose start time falls before t_eval."""
        for _ in range(len(self.queue) + 2):
            if not self.active:
                if not self.queue:
                    return
                self._activate(self.queue.popleft(), now)
                continue
            lead = self.active[-1]
            assert lead.profile is not None
            if not lead.final and (not lead.blend or self.queue):
                # Blend resolved (next move known) or cancelled: continue to the target.
                lead.plan(now, 1.0, final=True)
            if not self.queue:
                return
            nxt = self.queue[0]
            if lead.blend and lead.u_goal >= 1.0:
                if lead.blend_at is None:
                    u_l = lead.u_leave()
                    t_leave = (
                        lead.t0 + lead.profile.time_at(u_l - lead.u0) if u_l > lead.u0 else now
                    )
                    lim = nxt.path.limits
                    tentative = SmoothProfile(1.0, 0.0, lim.v, lim.a, lim.d)
                    t_reach = tentative.time_at(_reach_u(lead, nxt))
                    lead.blend_at = max(t_leave, lead.t_end() - t_reach, now)
                start = lead.blend_at
            else:
                start = lead.t_end()
            start = max(start, now)
            if start > t_eval:
                return
            self._activate(self.queue.popleft(), start)

    def tick(self, now: float, period: float) -> tuple[FloatArray, FloatArray]:
        """Commanded (q at now+period, mean qd over the period), rad and rad/s."""
        t_eval = now + period
        if self._stop_requested:
            self._stop_all(now)
        self._schedule(now, t_eval)
        q = self.q_rest.copy()
        still: list[Move] = []
        for m in self.active:
            if m.final and t_eval >= m.t_end():
                self.q_rest = self.q_rest + (m.path.q_at(m.u_goal) - m.q_origin)
                q = q + (m.path.q_at(m.u_goal) - m.q_origin)
            else:
                q = q + (m.path.q_at(m.u(t_eval)) - m.q_origin)
                still.append(m)
        self.active = still
        if not self.active:
            q = self.q_rest.copy()
        # the mean speed since the last set-point: after a skipped cycle that is two periods
        # back, and q / period would command twice the plan's speed (the drive feeds it forward)
        dt = period if self.t_cmd is None else t_eval - self.t_cmd
        if not period <= dt <= MAX_SPAN_S:
            dt = period
        qd = (q - self.q_cmd) / dt
        self.q_cmd = q
        self.t_cmd = t_eval
        return q.copy(), qd
