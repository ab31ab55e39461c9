"""Orientation figures of a run: how well locked axes held, and how closely a replay followed the
compressed path's orientation (numpy, and Pinocchio's log3 for rotation vectors; SI in, mm and
degrees out where the name says so).

Poses are the measured ones (forward kinematics of the measured joints of ticks.csv).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = ["AXES", "lock_deviation", "quat_angle_deg", "replay_orientation_error_deg"]

AXES = ("x", "y", "z", "rx", "ry", "rz")


def lock_deviation(
    poses_B: Sequence[FloatArray], locked: Sequence[str], frame: str
) -> dict[str, float]:
    """Largest deviation along each locked axis from the first pose: mm for x/y/z, degrees for
    rx/ry/rz; frame "tool" (the axes of the first pose's tool frame) or "base" (B's axes, about
    the TCP)."""
    if not poses_B:
        return {}
    T0 = np.asarray(poses_B[0], dtype=np.float64)
    R0, p0 = T0[:3, :3], T0[:3, 3]
    worst = dict.fromkeys(locked, 0.0)
    for T in poses_B:
        R, p = T[:3, :3], T[:3, 3]
        if frame == "tool":
            dp, dr = R0.T @ (p - p0), pin.log3(R0.T @ R)
        else:
            dp, dr = p - p0, pin.log3(R @ R0.T)
        dev = np.concatenate((dp * 1e3, np.degrees(dr)))
        for axis in locked:
            worst[axis] = max(worst[axis], abs(float(dev[AXES.index(axis)])))
    return {k: round(v, 4) for k, v in worst.items()}


def quat_angle_deg(qa: ArrayLike, qb: ArrayLike) -> float:
    """Angle (degrees) between two unit quaternions (w, x, y, z); q and -q are one rotation."""
    d = abs(float(np.dot(np.asarray(qa, dtype=np.float64), np.asarray(qb, dtype=np.float64))))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def _slerp(qa: FloatArray, qb: FloatArray, u: float) -> FloatArray:
    if float(np.dot(qa, qb)) < 0.0:
        qb = -qb
    d = min(1.0, float(np.dot(qa, qb)))
    theta = math.acos(d)
    if theta < 1e-9:
        return qa
    s = math.sin(theta)
    out: FloatArray = (math.sin((1.0 - u) * theta) * qa + math.sin(u * theta) * qb) / s
    return out


#: Path poses within this distance (m) of the closest one count as the same place when the
#: executed orientation is compared (replay_orientation_error_deg).
SAME_PLACE_M = 1e-4
#: Samples of each candidate stretch of a segment.
_STRETCH_SAMPLES = 9


def replay_orientation_error_deg(
    executed_p_B: ArrayLike,
    executed_quat_B: ArrayLike,
    path_p_B: ArrayLike,
    path_quat_B: ArrayLike,
    same_place_m: float = SAME_PLACE_M,
) -> float:
    """Largest angle (degrees) between an executed orientation and the compressed path's
    orientation where the executed point is (movel slerps the orientation in step with the
    line). "Where it is" is every path pose within ``same_place_m`` of the closest path point
    to the executed one, and the smallest angle over them counts: where the person turned the
    tool nearly in place (a 0.1 mm segment carrying 0.7° on the tilted edge), the position
    alone cannot tell which of those orientations the replay has reached, and projecting a
    point 0.03 mm off the path onto so short a segment read a faithful replay as 0.3° off."""
    P = np.asarray(executed_p_B, dtype=np.float64).reshape(-1, 3)
    Q = np.asarray(executed_quat_B, dtype=np.float64).reshape(-1, 4)
    V = np.asarray(path_p_B, dtype=np.float64).reshape(-1, 3)
    VQ = np.asarray(path_quat_B, dtype=np.float64).reshape(-1, 4)
    if len(P) == 0 or len(V) == 0:
        return 0.0
    if len(V) == 1:
        return max(quat_angle_deg(q, VQ[0]) for q in Q)
    a, ab = V[:-1], V[1:] - V[:-1]
    ab2 = np.einsum("ij,ij->i", ab, ab)
    safe2 = np.where(ab2 > 0.0, ab2, 1.0)
    worst = 0.0
    for p, q in zip(P, Q, strict=True):
        u = np.clip(np.einsum("ij,ij->i", p - a, ab) / safe2, 0.0, 1.0)
        d = np.linalg.norm(a + u[:, None] * ab - p, axis=1)
        reach = float(d.min()) + same_place_m
        best = math.inf
        for k in np.flatnonzero(d <= reach):
            # the stretch of segment k within `reach` of p: |a + t ab - p|^2 <= reach^2
            half = math.sqrt(max(reach * reach - float(d[k]) ** 2, 0.0) / float(safe2[k]))
            lo, hi = max(float(u[k]) - half, 0.0), min(float(u[k]) + half, 1.0)
            for t in np.linspace(lo, hi, _STRETCH_SAMPLES):
                best = min(best, quat_angle_deg(q, _slerp(VQ[k], VQ[k + 1], float(t))))
        worst = max(worst, best)
    return worst
