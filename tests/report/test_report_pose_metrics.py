"""The replay's orientation error: measured against the compressed path's orientation where the
executed point is, robust where the person turned the tool nearly in place."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cs8c_client.report.pose_metrics import replay_orientation_error_deg


def _quat_z(deg: float) -> list[float]:
    half = math.radians(deg) / 2.0
    return [math.cos(half), 0.0, 0.0, math.sin(half)]


# a path that turns the tool 0.7° about z over 0.1 mm, then runs 20 mm turning 8° more
PATH_P = np.array([[0.0, 0.0, 0.0], [1e-4, 0.0, 0.0], [0.0201, 0.0, 0.0]])
PATH_Q = np.array([_quat_z(0.0), _quat_z(0.7), _quat_z(8.7)])


def test_a_replay_that_follows_the_path_in_step_reads_zero() -> None:
    u = np.linspace(0.0, 1.0, 21)
    p = PATH_P[1] + u[:, None] * (PATH_P[2] - PATH_P[1])
    q = [_quat_z(0.7 + 8.0 * x) for x in u]
    assert replay_orientation_error_deg(p, q, PATH_P, PATH_Q) < 1e-4  # float round-off of acos


def test_a_turn_made_in_place_is_not_read_from_a_noisy_projection() -> None:
    """Half-way through the in-place turn (0.35°), 0.03 mm off the line and 0.03 mm ahead of
    where the turn's projection would put it: the nearest-segment projection read 0.3° here."""
    p = [[5e-5 + 3e-5, 3e-5, 0.0]]
    err = replay_orientation_error_deg(p, [_quat_z(0.35)], PATH_P, PATH_Q)
    assert err < 0.01
    strict = replay_orientation_error_deg(p, [_quat_z(0.35)], PATH_P, PATH_Q, same_place_m=0.0)
    assert strict > 0.2  # the projection alone


def test_a_wrong_orientation_along_the_path_is_measured() -> None:
    p = [[0.0101, 0.0, 0.0]]  # half-way along the long segment: the path has 4.7°
    err = replay_orientation_error_deg(p, [_quat_z(4.7 + 3.0)], PATH_P, PATH_Q)
    assert err == pytest.approx(3.0, abs=0.05)  # less the 0.04° the path turns in 0.1 mm
    tilted = [math.cos(math.radians(1.0)), math.sin(math.radians(1.0)), 0.0, 0.0]  # 2° about x
    assert replay_orientation_error_deg(p, [tilted], PATH_P, PATH_Q) > 4.0
