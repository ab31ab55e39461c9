"""Visual steering: the operator watches the stylus and shifts the hand to bring it onto the path.

A person tracing a wall does not just hold the planned hand path: they see the stylus leave the
line (cut a corner, drift off the wall) and pull it back. They correct where the stylus is
*across* the path, not when it gets there: a stylus a little behind schedule on the right line
is fine, and integrating the along-path lag would throw it past every corner. Model: the tip
error seen ``delay_s`` ago, e = p_intended_tip - p_tip (frame B), without its component along
the intended direction of motion (all of it while the intent is at rest), drives a leaky
integral that offsets the hand's voluntary target; the person also sees which way the stylus
is heading, so the velocity error (same projection) enters with the lead ``lead_s``::

    du/dt = gain · (e + lead · de/dt)_across(t - delay) - u / leak_tau      |u| <= max_offset

Figures: Saunders & Knill (2005, Exp. Brain Res. 162:458-473) saw corrections to a visually
shifted fingertip within 117 ms for direction errors and after 130-200 ms for distance errors;
the default 0.15 s sits in that range. Saunders & Knill (2004, J. Neurosci. 24:3223-3234) found
that both the position and the motion of the seen hand drive the corrections, hence the lead.
The gain is chosen for the loop, not taken from a source. The offset moves the tool through
the grip's own mode, P(s) = (K + D_h s) / ((M + m_h) s^2 + (D_v + D_h) s + K) (M, D_v: the
admittance's virtual mass and damping), which is slowest and least damped for a soft, heavy
grip; with the visual delay and the leak, the loop g / (s + 1/leak_tau) e^(-s delay) P(s) has a
gain margin, at g = 1 /s, of 13.6 dB at the nominal hand (K 300, D 10, 1.5 kg, M 1.5 kg) but
5.1 dB at K 100 / D 2 / 3 kg with M 3 kg, 2.9 dB with the ~5 kg the stability monitor adapts
there at +8 ms of sensor delay: it amplified that grip's 0.5-0.6 Hz cross-path swing by 2.3-3.6
(peak of the sensitivity), and on the stability map the swing after the first corner put the
stylus on the wall (protective stops; bench/bench_stability_map.py). Hence 0.5 /s: margins
19.6 dB nominal and 11.1 / 8.9 dB at that grip (sensitivity peak <= 1.6). Higher gains (2.5 /s
with a 0.1 s lead was tried) answered the stylus's overshoot at each corner a visual delay late
and made a 1 Hz wobble along the next side (cross-path deviation 1.8 mm instead of 0.8), so the
person here corrects gently, and without the lead (default 0).
The leak lets a steady error that the arm cannot remove (a locked axis) leave a bounded offset.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: Above this intended speed (m/s) the person corrects only across the direction of motion.
MOVING_MPS = 0.005


@dataclass(frozen=True)
class SteeringParams:
    """gain: 1/s (0..20, 0 = no steering); lead_s: weight of the velocity error, s (0..1);
    delay_s: s (0..0.5); leak_tau_s: s (0.1..100);
    max_offset_m: m (0..0.05); axes: which axes of B the person corrects (default the
    horizontal plane: they watch the stylus along the wall; the height is the arm's to hold)."""

    gain: float = 0.5
    lead_s: float = 0.0
    delay_s: float = 0.15
    leak_tau_s: float = 2.0
    max_offset_m: float = 0.01
    axes: tuple[bool, bool, bool] = (True, True, False)

    def __post_init__(self) -> None:
        if len(self.axes) != 3:
            raise ValueError(f"SteeringParams.axes={self.axes}: allowed 3 flags (x, y, z of B)")
        for name, value, lo, hi, unit in (
            ("gain", self.gain, 0.0, 20.0, "1/s"),
            ("lead_s", self.lead_s, 0.0, 1.0, "s"),
            ("delay_s", self.delay_s, 0.0, 0.5, "s"),
            ("leak_tau_s", self.leak_tau_s, 0.1, 100.0, "s"),
            ("max_offset_m", self.max_offset_m, 0.0, 0.05, "m"),
        ):
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"SteeringParams.{name}={value}: allowed {lo:g}..{hi:g} {unit}")


class VisualSteering:
    """The steering offset u (m, frame B), advanced once per control period."""

    def __init__(self, params: SteeringParams | None = None) -> None:
        self.params = params or SteeringParams()
        self.offset_B: FloatArray = np.zeros(3)
        self._axes_f = tuple(1.0 if a else 0.0 for a in self.params.axes)
        self._seen: deque[tuple[float, float, float]] = deque()
        self._delay_steps = 0
        self._dt = 0.0

    def reset(self) -> None:
        self.offset_B = np.zeros(3)
        self._seen.clear()
        self._dt = 0.0

    def advance(
        self, dt: float, error_B: FloatArray, error_rate_B: FloatArray, intended_v_B: FloatArray
    ) -> FloatArray:
        """Record the error seen now (m), its rate (m/s) and the intended velocity (m/s), and
        advance u by ``dt`` (s); returns u."""
        p = self.params
        if dt != self._dt:
            self._dt = dt
            self._delay_steps = round(p.delay_s / dt)
        if p.gain == 0.0:
            return self.offset_B
        lead = p.lead_s
        ex, ey, ez = (float(a + lead * b) for a, b in zip(error_B, error_rate_B, strict=True))
        vx, vy, vz = (float(c) for c in intended_v_B)
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        if speed > MOVING_MPS:
            along = (ex * vx + ey * vy + ez * vz) / (speed * speed)
            ex, ey, ez = ex - along * vx, ey - along * vy, ez - along * vz
        mx, my, mz = self._axes_f
        self._seen.append((ex * mx, ey * my, ez * mz))
        if len(self._seen) <= self._delay_steps:
            return self.offset_B
        sx, sy, sz = self._seen.popleft()
        ox, oy, oz = self.offset_B.tolist()
        g, leak = p.gain, 1.0 / p.leak_tau_s
        ox += dt * (g * sx - leak * ox)
        oy += dt * (g * sy - leak * oy)
        oz += dt * (g * sz - leak * oz)
        n = math.sqrt(ox * ox + oy * oy + oz * oz)
        if n > p.max_offset_m:
            k = p.max_offset_m / n
            ox, oy, oz = ox * k, oy * k, oz * k
        self.offset_B = np.array((ox, oy, oz))
        return self.offset_B
