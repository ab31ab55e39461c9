"""Adaptive admittance controller: sensor wrench in, tool-frame twist out. Pure code.

Pipeline of one tick (same front end as the paper's PI, compliance.py)::

    w_S --adjoint(T_S_T)--> w_T --low-pass--> minus desired, axis mask --> dead band --> F
    F --> M(t) v' + D(t) v = F  (exact discretisation over the period) --> axis mask
      --> tvel/rvel limit --> v_T
    raw w_T --> stability monitor --> D(t), M(t)

Why a mass-damper and not the paper's PI (the loop algebra; numbers for this cell at 4 ms):

* What the sensor reads. Behind the sensor are the tool (0.97 kg) and the operator's hand
  (0.5-3 kg, rigidly on the handle); the sensor reads F_s = F_h - m_post a with m_post = 1.5 to
  4 kg. Commanded velocity reaches the tool through the motion layer (the mean of two ticks'
  commands), the drive's set-point ramp and its 25 Hz critically damped servo: identified on the
  plant, a one-tick velocity pulse moves the tip by 27 / 77 / 107 / 114 % of T·v after 1 / 2 /
  3 / 4 ticks (≈ 1.5 ticks of delay), and the sensed force of the tool alone answers
  -86, -29, +82, +33 N per m/s over ticks 1-4. Its gain |H_F| / ω is ≈ 0.97 kg up to ~20 Hz and
  falls above (servo bandwidth); its phase passes -180° near 25 Hz.
* The paper's PI, v = Kp F + Ki ∫F, has no virtual mass: its gain at high frequency is Kp, so
  the inertial loop gain is Kp |H_F| ≈ 0.06 × 180 N/(m/s) ≈ 11 around 40-60 Hz (3.4 after the
  10 Hz low-pass) with a -180° crossing there: a limit cycle at 60-75 Hz, for every hand.
* An admittance C(z) = b / (1 - a z^-1) (exact zero-order-hold discretisation of 1/(M s + D))
  has gain ≈ 1/(M ω) at high frequency, so the inertial loop gain is ≈ m_post(ω) / M: with M
  above the mass behind the sensor, |L| < 1 at every frequency and the inertial loop is stable
  for *any* extra delay (small-gain theorem). This is the passivity argument of Keemink, van der
  Kooij & Stienen (IJRR 2018, "Admittance control for physical human-robot interaction"):
  rendering less than the post-sensor inertia makes the controller active, so the virtual mass
  has to be of the order of the mass behind the sensor; force filtering and delay shrink the
  stable region, a little virtual damping and a faster inner loop widen it. Computed on the
  identified plant (D 10, 10 Hz filter), sup |L| = 0.48 / 0.25 at M 1.5 / 3 kg with the tool
  alone, 1.34 / 0.69 / 0.35 at M 1.5 / 3 / 6 kg with a 1.5 kg hand, 2.29 / 1.17 / 0.59 with a
  3 kg hand (|H_F| / ω at 20 Hz: 0.97, 2.67, 4.06 kg).
* The hand spring closes a second loop: the rendered mass on the grip's spring K oscillates at
  ≈ √(K / (M + m_post)) and the loop delay τ (sensor ~1 ms + 1.5 ticks of motion + the filter's
  1/(2π fc) + any extra delay, 15-40 ms) turns the spring force into negative damping ≈ K τ.
  The discrete closed loop (identified plant with the hand body, K, D, m_h, filter, admittance,
  extra delay d ticks; roots of the characteristic polynomial) needs D_v of roughly: 2-10 N·s/m
  at K 300, 10-30 at K 1000-2000 and 40-100 at K 5000, D 2-10, for d = 0..3 at M 3 kg, fc 10 Hz;
  a heavily damped stiff grip (K 5000, D 250) needs none. So no fixed law serves both ends: the
  lag at a soft grip is ≈ (D_v v + (M + m_post) a + th) / K (≈ 4.5 mm RMS at K 300 with D_v 10
  at the paper task's 0.14 m/s peak), while a stiff grip needs ten times the damping (and loses
  little lag by it, since the lag scales as 1/K). The same holds for the mass: M 3 kg makes the
  nominal hand's inertial loop delay-proof (0.69 < 1) but costs ~1.5 mm of RMS lag.
* Hence the default (registry ``adaptive-admittance``): M 1.5 kg, D_v 10 N·s/m, a 10 Hz filter,
  0.5 N dead band, and the stability monitor (stability_monitor.py) that raises D when the slow
  band oscillates with the port putting energy out (a grip that stiffens, co-contraction at a
  corner) and M when the fast band chatters (a heavy hand, extra delay), towards the bounds
  above, and relaxes them afterwards. Light by default, delay-proof when the loop asks for it.
  The monitor is what makes the law stable over the grid: without it (``monitor=False``) the
  nominal hand is fine (0.5 % chatter) but a K 5000 / D 10 grip, a K 2000 grip with +8 ms and a
  3 kg hand with +8 ms each end in a protective stop, which they do not with it. Measured
  figures: bench/bench_stability_map.py.

* Deceleration damping (``brake_damping_nspm`` D_b, ``brake_power_w`` P_b, ``brake_tau_s``).
  The grip's own mode rings at the corners, where the intent stops: (M + m_post) x'' +
  (D + D_h) x' + K x = K x0 has ζ = (D + D_h) / (2 √(K (M + m_post))), 0.17 at K 300, D_h 2 and
  a 1.5 kg hand (m_post 2.5 kg, M 1.5, D 10), so the tool overshoots the corner by ~60 % of its
  approach and its back swing carries the 4 mm stylus ball 2 mm inside the 6 mm stand-off: the
  protective stops of K 300 / D 2 / +4 ms on the stability map were wall contacts at 3.9-4.0 mm
  from the wall (ticks.csv). A larger fixed D costs lag D v / K (0.47 mm per N·s/m at K 300 and
  the trace's 0.14 m/s), but the person announces the stop: their force opposes the motion. So
  D + D_b b, with b = min(1, -F·v / P_b) while F·v < 0 (else 0), low-passed over ``brake_tau_s``
  (the operator's intent as a variable admittance, as Duchaine & Gosselin, 2007, read it from the
  force's derivative). D_b 150 N·s/m gives that mode ζ ≈ 2.3 for the braking half cycle only;
  0.15 s keeps the brake on through one corner's deceleration and away from the sign of F·v at
  the 20-40 Hz of residual chatter (unsmoothed, the tool's > 20 Hz velocity p2p at +4 ms rose from
  10-15 to 22-40 mm/s). Passive by construction: M is unchanged and D(t) >= 0, so d/dt(½ M v²) =
  F v - D(t) v² <= F v for any D(t), and each period's coefficients are the exact discretisation.
  Measured (bench/bench_stability_map.py, 162 points K 100-5000 × D × m 0.5-3 kg × 0/4/8 ms):
  stable 127 -> 137, stops at 0/+4 ms 12 -> 8, > 5 % chatter 8 -> 4 (max 33 -> 16 %), +8 ms at
  K <= 2000 stopped or sustained 12 -> 8 of 36; nominal hand unchanged within 0.01 mm of lag and
  0.1 N of peak force; the cost, at the lightly damped K 300 / D 2 grips with +4-8 ms, up to
  ~1-3 mm more lag and ~3 N more peak hand force.

The velocity state is continuous through any change of M and D; inside the dead band the twist
also decays with ``release_tau_s`` (a brake, like the PI's integral decay) and is snapped to
zero below the rest speed, so a released handle brings the arm to a true stop within a few
hundred ms. That release brake starts at once for a tool slower than ``release_speed_mps`` (0.04
m/s: the operator lets go of a tool that is nearly still; the speed low-passed at
``hf_corner_hz``, the admittance's w, so a tool still ringing in place after the release counts
as still) and otherwise only after ``release_hold_s`` (0.12 s) inside the dead band. Wherever
the operator's pull turns into a brake (each corner) the force passes through the dead band for
a few ticks at full speed; a release brake there dropped the commanded speed by ~8 % per tick
(140 -> 100 mm/s in two ticks at K 300 / D 2 / +4 ms), an acceleration of the tool and the hand
behind the sensor that the sensor read as a 2-3 N jolt; the loop answered it and the grip's mode
rang into the wall (the last protective stops of the K 300 / D 2 grips, and their > 20 Hz
share). Measured on the stability map (216 points, bench/bench_stability_map.py): stable 175 ->
184, > 1 % chatter at 0/+4 ms 26 -> 8 points, drift after release max 1.12 -> 0.42 mm; the
nominal hand's chatter 0.3 -> 0.005 %, its drift 0.003 -> 0.004 mm. Judged on the instantaneous
speed instead of w, a stiff grip still ringing when let go of never got the brake (K 5000 / D 10
/ 3 kg / +12 ms: 1.35 mm of drift; 0.01 mm with w). The cost: a handle let go of at 0.2 m/s
coasts ~21 mm instead of ~11 mm (tests/control/test_control_admittance.py); the enabling switch,
not this brake, is what stops the arm for safety (app/enabling.py).

An optional damper on velocity changes only (``hf_damping_nspm``, off by default: it cost more
lag than it saved in the sweeps) is part of the discretised dynamics (virtual_dynamics.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from cs8c_client.control.admittance_config import AdmittanceConfig
from cs8c_client.control.lowpass import lowpass_gain
from cs8c_client.control.protective_stop import check_sample
from cs8c_client.control.records import (
    ComplianceDiagnostics,
    ProtectiveStop,
    TwistCommand,
    WrenchSample,
)
from cs8c_client.control.stability_monitor import StabilityMonitor
from cs8c_client.control.virtual_dynamics import discretize
from cs8c_client.control.wrench_adjoint import wrench_adjoint

FloatArray = npt.NDArray[np.float64]

#: Below these speeds with no force outside the dead band, the admittance is set to rest.
REST_SPEED_MPS = 1e-4
REST_RATE_RADPS = 1e-3
#: Below this brake level the brake's damping is left out (the cached coefficients are used).
BRAKE_MIN_LEVEL = 1e-3


def _zeros6() -> FloatArray:
    return np.zeros(6)


@dataclass(slots=True)
class AdmittanceState:
    """Mutable state: filtered tool wrench, the admittance's twist v_T and its low-passed copy
    w_T (the reference of the high-frequency damper), a latched stop."""

    w_T_filtered: FloatArray = field(default_factory=_zeros6)
    v_T: FloatArray = field(default_factory=_zeros6)
    w_T: FloatArray = field(default_factory=_zeros6)
    stop: ProtectiveStop | None = None
    ticks: int = 0
    brake_level: float = 0.0
    quiet_s: list[float] = field(default_factory=lambda: [0.0, 0.0])  # translation, rotation

    def reset(self) -> None:
        self.w_T_filtered = np.zeros(6)
        self.v_T = np.zeros(6)
        self.w_T = np.zeros(6)
        self.stop = None
        self.ticks = 0
        self.brake_level = 0.0
        self.quiet_s = [0.0, 0.0]


class AdmittanceController:
    """Adaptive mass-damper admittance of one tool (interface of ComplianceController).

    T_S_T: pose (4x4) of the tool frame T in the sensor frame S.
    """

    def __init__(self, config: AdmittanceConfig | None = None, *, T_S_T: npt.ArrayLike) -> None:
        self.config = config if config is not None else AdmittanceConfig()
        cfg = self.config
        self._X_T_S = wrench_adjoint(T_S_T)
        self._mask_f: list[float] = cfg.axes.as_array().tolist()
        self._desired_f: list[float] = list(cfg.desired_w_T)
        dyn = cfg.dynamics
        self._rot_d_ratio = dyn.rot_damping_nmspr / dyn.damping_nspm
        self._rot_m_ratio = dyn.inertia_kgm2 / dyn.mass_kg
        self._hf = (dyn.hf_damping_nspm, dyn.rot_hf_damping_nmspr)
        self._hf_omega = 2.0 * math.pi * dyn.hf_corner_hz
        self._force_limit = cfg.stop.force_limit_n
        self._torque_limit = cfg.stop.torque_limit_nm
        self._period = math.nan
        self._lp = 0.0
        self._release = 0.0
        self._release_hold = dyn.release_hold_s - 1e-9  # a sum of periods may fall short
        self._release_speed2 = (dyn.release_speed_mps**2, (dyn.release_speed_mps / 0.1) ** 2)
        self._brake_a = 0.0  # the brake level's smoothing gain per period
        # Φ, Γ of the translation and the rotation part for the (M, D) they were computed at
        self._coeffs_key = (math.nan, math.nan)
        self._coeffs: tuple[tuple[float, ...], tuple[float, ...]] = ((), ())
        self.monitor = StabilityMonitor(
            cfg.monitor, base_damping=dyn.damping_nspm, base_mass=dyn.mass_kg
        )
        self.state = AdmittanceState()

    @property
    def wrench_adjoint(self) -> FloatArray:
        """The 6x6 matrix mapping w_S to w_T."""
        return self._X_T_S.copy()

    @property
    def stop(self) -> ProtectiveStop | None:
        return self.state.stop

    def reset(self) -> None:
        """Unlatch a protective stop and restart from rest (filter and velocity cleared); the
        monitor keeps what it adapted."""
        self.state.reset()
        self.monitor.reset_filters()

    def adopt_adaptation(self, previous: object) -> None:
        """On a guiding-mode switch: keep the damping the previous mode's admittance
        adapted (StabilityMonitor.adopt); nothing to take from another kind of controller."""
        if isinstance(previous, AdmittanceController) and previous is not self:
            self.monitor.adopt(previous.monitor)

    def update(self, now: float, period: float, sample: WrenchSample | None) -> TwistCommand:
        """Run one tick (now: tick time, s, recorded; period: s, > 0) and return the twist."""
        if period != self._period:
            if not (math.isfinite(period) and period > 0.0):
                raise ValueError(f"period={period}: allowed a finite value > 0 (s)")
            self._period = period
            self._lp = lowpass_gain(self.config.low_pass.cutoff_hz, period)
            self._release = math.exp(-period / self.config.dynamics.release_tau_s)
            self._brake_a = -math.expm1(-period / self.config.dynamics.brake_tau_s)
            self._coeffs_key = (math.nan, math.nan)
        st = self.state
        st.ticks += 1
        w_S: FloatArray | None = None
        if st.stop is None:
            w_S = self._usable_wrench(sample)
            if w_S is None:
                verdict = check_sample(sample, self.config.stop)
                if verdict is not None:
                    st.stop = ProtectiveStop(kind=verdict[0], reason=verdict[1], at=now)
                    st.v_T = np.zeros(6)
                    st.w_T = np.zeros(6)
                elif sample is not None:
                    w_S = np.asarray(sample.w_S, dtype=np.float64)
        if st.stop is not None or w_S is None:
            return TwistCommand(
                v_T=np.zeros(6), stop=st.stop, diagnostics=ComplianceDiagnostics(now, period)
            )

        w_T = self._X_T_S @ w_S
        w = w_T.tolist()
        mask = self._mask_f
        v_last = st.v_T.tolist()
        self.monitor.update(
            period,
            (w[0] * mask[0], w[1] * mask[1], w[2] * mask[2]),
            (v_last[0], v_last[1], v_last[2]),
        )
        a = self._lp
        filtered = [y + a * (u - y) for y, u in zip(st.w_T_filtered.tolist(), w, strict=True)]
        raw = [(f - d) * m for f, d, m in zip(filtered, self._desired_f, mask, strict=True)]
        error = self._band(raw)

        mon = self.monitor
        key = (mon.mass, mon.damping)
        if key != self._coeffs_key:
            self._coeffs_key = key
            self._coeffs = (
                discretize(mon.mass, mon.damping, self._hf[0], self._hf_omega, period),
                discretize(
                    mon.mass * self._rot_m_ratio,
                    mon.damping * self._rot_d_ratio,
                    self._hf[1],
                    self._hf_omega,
                    period,
                ),
            )
        v_old = st.v_T.tolist()
        w_old = st.w_T.tolist()
        coeffs = self._coeffs
        dyn = self.config.dynamics
        if dyn.brake_damping_nspm > 0.0:
            # deceleration intent: the force (past the dead band) opposes the motion
            p_in = error[0] * v_old[0] + error[1] * v_old[1] + error[2] * v_old[2]
            wanted = min(1.0, -p_in / dyn.brake_power_w) if p_in < 0.0 else 0.0
            st.brake_level += self._brake_a * (wanted - st.brake_level)
            if st.brake_level > BRAKE_MIN_LEVEL:
                d_b = mon.damping + dyn.brake_damping_nspm * st.brake_level
                lin = discretize(mon.mass, d_b, self._hf[0], self._hf_omega, period)
                coeffs = (lin, coeffs[1])
        v_raw = [0.0] * 6
        w_new = [0.0] * 6
        release = self._release
        hold = self._release_hold
        quiet_s = st.quiet_s
        for part, rest in ((0, REST_SPEED_MPS), (1, REST_RATE_RADPS)):
            p11, p12, p21, p22, g1, g2 = coeffs[part]
            idx = range(3 * part, 3 * part + 3)
            quiet = error[3 * part] == 0.0 and error[3 * part + 1] == 0.0
            quiet = quiet and error[3 * part + 2] == 0.0
            quiet_s[part] = quiet_s[part] + period if quiet else 0.0
            if quiet and quiet_s[part] < hold:
                # a force passing through the dead band at speed (a pull turning into a
                # brake) is not a release: that needs a slow tool or release_hold_s of quiet
                x, y, z = (w_old[i] for i in idx)
                quiet = x * x + y * y + z * z < self._release_speed2[part]
            for i in idx:
                v, w, e = v_old[i], w_old[i], error[i]
                vn = (p11 * v + p12 * w + g1 * e) * mask[i]
                wn = (p21 * v + p22 * w + g2 * e) * mask[i]
                if quiet:  # nobody pulls: brake (release_tau_s) on top of the dynamics
                    vn *= release
                    wn *= release
                v_raw[i] = vn
                w_new[i] = wn
            if quiet:
                x, y, z = (v_raw[i] for i in idx)
                if math.sqrt(x * x + y * y + z * z) < rest:
                    for i in idx:
                        v_raw[i] = 0.0
                        w_new[i] = 0.0

        sat = self.config.saturation
        nv = math.sqrt(v_raw[0] * v_raw[0] + v_raw[1] * v_raw[1] + v_raw[2] * v_raw[2])
        nw = math.sqrt(v_raw[3] * v_raw[3] + v_raw[4] * v_raw[4] + v_raw[5] * v_raw[5])
        sv = 1.0 if nv <= sat.tvel_mps else sat.tvel_mps / nv
        sw = 1.0 if nw <= sat.rvel_radps else sat.rvel_radps / nw
        v_T = [v_raw[0] * sv, v_raw[1] * sv, v_raw[2] * sv, v_raw[3] * sw, v_raw[4] * sw]
        v_T.append(v_raw[5] * sw)

        filtered_a = np.array(filtered)
        v_T_a = np.array(v_T)
        st.w_T_filtered = filtered_a
        st.v_T = v_T_a  # the state is the saturated twist: no windup
        st.w_T = np.array(w_new)
        diag = ComplianceDiagnostics(
            now=now,
            period=period,
            w_T=w_T,
            w_T_filtered=filtered_a,
            error=np.array(error),
            v_T_unsaturated=np.array(v_raw),
            v_T=v_T_a,
            saturated_linear=sv < 1.0,
            saturated_angular=sw < 1.0,
        )
        return TwistCommand(v_T=v_T_a, stop=None, diagnostics=diag)

    def _usable_wrench(self, sample: WrenchSample | None) -> FloatArray | None:
        """w_S if the sample surely passes `check_sample`, else None (then ask check_sample)."""
        if sample is None or not sample.fresh or not sample.healthy or sample.saturated:
            return None
        w = np.asarray(sample.w_S, dtype=np.float64)
        if w.shape != (6,):
            return None
        fx, fy, fz, tx, ty, tz = w.tolist()
        if math.sqrt(fx * fx + fy * fy + fz * fz) <= self._force_limit and (
            math.sqrt(tx * tx + ty * ty + tz * tz) <= self._torque_limit
        ):
            return w
        return None

    def _band(self, raw: list[float]) -> list[float]:
        """Dead band (dead_band.dead_band) on the six errors, as floats."""
        db = self.config.dead_band
        if db.mode == "axis":
            out: list[float] = []
            for i, e in enumerate(raw):
                th = db.force_n if i < 3 else db.torque_nm
                d = abs(e) - th
                out.append(math.copysign(d, e) if d > 0.0 else 0.0)
            return out
        out = []
        for part, th in ((raw[:3], db.force_n), (raw[3:], db.torque_nm)):
            x, y, z = part
            n = math.sqrt(x * x + y * y + z * z)
            if n <= th:
                out += (0.0, 0.0, 0.0)
            else:
                k = (n - th) / n
                out += (x * k, y * k, z * k)
        return out
