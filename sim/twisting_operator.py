"""A virtual operator whose grip also twists: it means the tool to have an orientation, not only
a tip position, and its wrist applies the torque that turns the tool there (SI, frame B).

Built on `sim.operator.VirtualOperator` (intent, grip activation, steering, the hand's mass and
its spring-damper at the physics rate). What is added:

* an orientation intent R_int(t) (and its angular velocity ω_int), given as a function of the
  intended tip position and velocity (a person tilts the stylus as the tip goes along the
  edge); the grip target turns with it: grip = tip + R_int r_T, with r_T the grip point in the
  tool frame, so the hand's force does not fight the rotation;
* the wrist's rotational spring-damper, at the physics rate like the hand's,
  τ = K_r log(R_int R^T) + D_r (ω_int - ω), capped at `max_torque_nm`; the wrist stiffens with
  the hand (K_r scales with the grip's activation, D_r with its square root). Wrist stiffness of
  a few to a few tens of N·m/rad is of the order reported for the human wrist (e.g. the 5-20
  N·m/rad the paper PI's tuning assumed, cs8c_client/control/config.py); a modelling choice.

The torque acts on the hand's body (welded to the handle) or, for a massless hand, on the tool:
either way it reaches the sensor through the tool.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from sim.operator import VirtualOperator

FloatArray = npt.NDArray[np.float64]

__all__ = ["OrientationIntent", "TwistingOperator", "WristImpedance"]

OrientationIntent = Callable[[FloatArray, FloatArray], tuple[FloatArray, FloatArray]]
"""(intended tip p_B, its velocity v_B) -> (intended tool orientation R_B_T, ω_B rad/s)."""


@dataclass(frozen=True)
class WristImpedance:
    """stiffness_nmprad: K_r, N·m/rad (0 < .. <= 200); damping_nmsprad: D_r, N·m·s/rad
    (0..20); max_torque_nm: cap on |τ|, N·m (0 < .. <= 10)."""

    stiffness_nmprad: float = 10.0
    damping_nmsprad: float = 0.3
    max_torque_nm: float = 3.0

    def __post_init__(self) -> None:
        for name, value, lo, hi, open_lo in (
            ("stiffness_nmprad", self.stiffness_nmprad, 0.0, 200.0, True),
            ("damping_nmsprad", self.damping_nmsprad, 0.0, 20.0, False),
            ("max_torque_nm", self.max_torque_nm, 0.0, 10.0, True),
        ):
            ok = math.isfinite(value) and (value > lo if open_lo else value >= lo) and value <= hi
            if not ok:
                raise ValueError(f"WristImpedance.{name}={value}: allowed {lo:g}..{hi:g}")


class TwistingOperator(VirtualOperator):
    """VirtualOperator plus an orientation intent and the wrist's torque.

    grip_offset_T: the grip point relative to the tip in the tool frame (m); orientation: the
    orientation intent (see OrientationIntent); wrist: the wrist's impedance. The other
    arguments are VirtualOperator's (its grip_offset_B is recomputed every period)."""

    def __init__(
        self,
        intent: Any,
        *,
        grip_offset_T: npt.ArrayLike,
        orientation: OrientationIntent,
        wrist: WristImpedance | None = None,
        **kwargs: Any,
    ) -> None:
        self.grip_offset_T = np.asarray(grip_offset_T, dtype=np.float64).copy()
        self.orientation = orientation
        self.wrist = wrist or WristImpedance()
        p, v = intent.sample(0.0)
        R0, _ = orientation(p, v)
        super().__init__(intent, grip_offset_B=R0 @ self.grip_offset_T, **kwargs)
        self._R0: FloatArray = R0
        self._w0: FloatArray = np.zeros(3)
        self._tip_site_t = -1
        self.last_torque_B: FloatArray = np.zeros(3)

    def intended_orientation_B(self, t: float) -> tuple[FloatArray, FloatArray]:
        """The intended tool orientation R_B_T and angular velocity (rad/s, frame B) at t."""
        p, v = self.intent.sample(t)
        return self.orientation(p, v)

    def bind(self, model: Any, rng: np.random.Generator) -> None:
        super().bind(model, rng)
        self._tip_site_t = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool_tip")
        self.last_torque_B = np.zeros(3)

    def begin_period(self, model: Any, data: Any, t: float, period: float) -> None:
        R0, w0 = self.intended_orientation_B(t)
        self._R0, self._w0 = R0, np.asarray(w0, dtype=np.float64)
        self.grip_offset_B = R0 @ self.grip_offset_T  # the grip target turns with the tool
        super().begin_period(model, data, t, period)
        if not self.is_gripping(t):
            self.last_torque_B = np.zeros(3)

    def apply(self, model: Any, data: Any, t: float) -> FloatArray:
        force = super().apply(model, data, t)  # also leaves the grip's [ω; v] in _vel6
        if not self.is_gripping(t):
            return force
        R = data.site_xmat[self._tip_site_t].reshape(3, 3)
        level = self.stiffness / self.impedance.stiffness  # the grip's activation
        k = self.wrist.stiffness_nmprad * level
        d = self.wrist.damping_nmsprad * math.sqrt(level)
        tau = k * pin.log3(self._R0 @ R.T) + d * (self._w0 - self._vel6[:3])
        norm = float(np.linalg.norm(tau))
        if norm > self.wrist.max_torque_nm:
            tau *= self.wrist.max_torque_nm / norm
        body = self._hand.body if self._hand is not None else self._tool_body
        if self._hand is not None:
            data.xfrc_applied[body, 3:] = tau
        else:
            data.xfrc_applied[body, 3:] += tau  # on top of the force's moment
        self.last_torque_B = tau
        return force
