"""The operator's hand as a mechanical impedance: mass, spring, damper, and how it stiffens.

Model (frame B, SI). The hand's endpoint is a mass ``m_h`` held rigidly on the handle (the tool
side of the sensor), pulled toward the voluntary target ``x0`` by the arm's intrinsic
spring-damper::

    F = K_eff (x0 - x) + D_eff (v0 - v)          (limited to ``max_force``)

``K_eff`` and ``D_eff`` change with the task (muscle activation), not with every physics step:

* stiffness grows with the force the hand exerts: ``K0 (1 + force_stiffening min(|F|,
  STIFFENING_FORCE_N))``. Tee, Burdet, Chew & Milner (2004, Biol. Cybern. 90:368-375) model
  joint stiffness as *linearly related to the magnitude of the joint torque*; the slope here
  (``force_stiffening``, per N) is a modelling choice, not a measured figure. The force it
  counts is capped: stiffness that grows with the force it makes is a positive feedback, and a
  hand pushing a held arm would otherwise wind itself up to the force limit;
* co-contraction at corners multiplies it by up to ``max_cocontraction`` (the issue asks for
  "up to 4-5x"; I found no source figure I could check for that factor, so it is a parameter);
  force and co-contraction together never exceed that factor. It stiffens the hand *across*
  the direction of motion, not along it (``cocontraction_along``, default 0): people tune
  their endpoint stiffness selectively, to the direction of the instability (Burdet, Osu,
  Franklin, Milner & Kawato 2001, Nature 414:446-449: "selective control of impedance
  geometry"; Kadiallah et al. 2011, J. Neurophysiol.: "without superfluous stiffness in other
  directions"); here, at a corner, that is off the line towards or away from the wall. The
  sources are not unanimous: Selen, Franklin & Wolpert (2009, J. Neurosci. 29:12606) found
  stiffness rising mainly *parallel* to a curved surface the hand pushed on, a force task
  unlike tracing. Isotropic, a soft grip trailing 25 mm at a corner (K 100 N/m) had its pull
  doubled by the stiffening, which yanked a 3 kg hand to 0.2 m/s, over the corner and back
  into the wall (the stability map's +8 ms corner);
* ``K_eff`` never exceeds ``max_stiffness``; damping follows stiffness as ``D0 sqrt(K_eff / K0)``
  (a constant damping ratio for a fixed mass: Dolan, Friedman & Nagurka 1993, IEEE SMC
  23(3):698-709, report that joint damping is related to both joint stiffness and inertia);
* activation follows its command with a first-order lag ``activation_tau_s`` (muscles do not
  co-contract instantly; 0.1 s is a modelling choice).

Figures checked in the sources (their abstracts or figure captions as stored here):
* stiffness in maintained posture of a few hundred N/m (Mussa-Ivaldi, Hogan & Bizzi 1985),
  higher during movement (Gomi & Kawato 1997, Biol. Cybern.); the default 300 N/m is relaxed;
* one fitted trial of van Beek et al. (2015, Sci. Rep. 5:18004, postural arm dynamics in 3D):
  M = 0.554 kg, B = 6.45 N·s/m, K = 135 N/m, so 0.5 kg and 5-20 N·s/m are of the right order;
  the 0.5-3 kg range of effective hand mass is the issue's. Sources disagree widely on these
  numbers because they depend on posture, direction and grip force (Fu & Cavusoglu identified
  grip-force dependent models for 1-3 N of grip; Hasser & Cutkosky found damping and stiffness
  rising steadily with grip force).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Hand force (N) above which pulling harder stiffens the grip no further.
STIFFENING_FORCE_N = 10.0


def _check(name: str, value: float, lo: float, hi: float, unit: str, *, open_lo: bool) -> None:
    ok = math.isfinite(value) and (lo < value if open_lo else lo <= value) and value <= hi
    if not ok:
        lo_text = f"{lo:g} < value" if open_lo else f"{lo:g} <="
        raise ValueError(f"HandImpedance.{name}={value}: allowed {lo_text} .. {hi:g} {unit}")


@dataclass(frozen=True)
class HandImpedance:
    """The hand's parameters (SI). Defaults: the paper's nominal hand (300 N/m, 10 N·s/m, 1.5 kg).

    stiffness: K0, N/m (0 < K0 <= 5000); damping: D0, N·s/m (0..500); mass: m_h on the handle,
    kg (0..3; 0 leaves the plant's model untouched); max_force: cap on |F|, N (0 < .. <= 200);
    force_stiffening: stiffness gain per N of hand force, 1/N (0..1); max_cocontraction:
    stiffness factor at full co-contraction (1..5); max_stiffness: cap on K_eff, N/m (>= K0,
    <= 20000); activation_tau_s: activation lag, s (0.005..1); inertia_feedforward: the share
    of their own arm's inertia along the intended path the person's command carries, m_h a_int
    (0..1; sim/operator.py); cocontraction_along: the share of the co-contraction that also
    stiffens the direction of motion (0..1; 0: only across it, 1: every direction alike).
    """

    stiffness: float = 300.0
    damping: float = 10.0
    mass: float = 1.5
    max_force: float = 60.0
    force_stiffening: float = 0.03
    max_cocontraction: float = 4.0
    max_stiffness: float = 5000.0
    activation_tau_s: float = 0.1
    inertia_feedforward: float = 1.0
    cocontraction_along: float = 0.0

    def __post_init__(self) -> None:
        _check("stiffness", self.stiffness, 0.0, 5000.0, "N/m", open_lo=True)
        _check("damping", self.damping, 0.0, 500.0, "N·s/m", open_lo=False)
        _check("mass", self.mass, 0.0, 3.0, "kg", open_lo=False)
        _check("max_force", self.max_force, 0.0, 200.0, "N", open_lo=True)
        _check("force_stiffening", self.force_stiffening, 0.0, 1.0, "1/N", open_lo=False)
        _check("max_cocontraction", self.max_cocontraction, 1.0, 5.0, "(factor)", open_lo=False)
        _check("max_stiffness", self.max_stiffness, self.stiffness, 20000.0, "N/m", open_lo=False)
        _check("activation_tau_s", self.activation_tau_s, 0.005, 1.0, "s", open_lo=False)
        _check("inertia_feedforward", self.inertia_feedforward, 0.0, 1.0, "", open_lo=False)
        _check("cocontraction_along", self.cocontraction_along, 0.0, 1.0, "", open_lo=False)


class GripActivation:
    """K_eff and D_eff of the hand, advanced once per control period (plain floats):
    ``stiffness``/``damping`` across the direction of motion (and in every direction at rest),
    ``stiffness_along``/``damping_along`` along it."""

    def __init__(self, params: HandImpedance) -> None:
        self.params = params
        self._level = 1.0  # current stiffness factor (activation), 1 = relaxed
        self._level_along = 1.0
        self.stiffness = self.stiffness_along = params.stiffness
        self.damping = self.damping_along = params.damping

    def reset(self) -> None:
        self._level = self._level_along = 1.0
        self.stiffness = self.stiffness_along = self.params.stiffness
        self.damping = self.damping_along = self.params.damping

    def advance(self, dt: float, force_n: float, cocontraction: float) -> None:
        """One period ``dt`` (s) with hand force magnitude ``force_n`` (N) and a co-contraction
        command in [0, 1]; updates ``stiffness`` (N/m) and ``damping`` (N·s/m)."""
        p = self.params
        c = min(max(cocontraction, 0.0), 1.0)
        f = min(force_n, STIFFENING_FORCE_N)
        by_force = 1.0 + p.force_stiffening * f
        cc = p.max_cocontraction - 1.0
        # both effects together stay within the cap
        wanted = min(by_force * (1.0 + cc * c), p.max_cocontraction)
        wanted_along = min(by_force * (1.0 + cc * c * p.cocontraction_along), p.max_cocontraction)
        a = -math.expm1(-dt / p.activation_tau_s)
        self._level += a * (wanted - self._level)
        self._level_along += a * (wanted_along - self._level_along)
        self.stiffness, self.damping = self._impedance(self._level)
        self.stiffness_along, self.damping_along = self._impedance(self._level_along)

    def _impedance(self, level: float) -> tuple[float, float]:
        """K_eff (capped) and D_eff = D0 sqrt(K_eff / K0) at the stiffness factor ``level``."""
        p = self.params
        k = min(p.stiffness * level, p.max_stiffness)
        return k, p.damping * math.sqrt(k / p.stiffness)
