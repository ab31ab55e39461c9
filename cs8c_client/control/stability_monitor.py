"""Online stability monitor: watch the sensed force for oscillation and add damping or mass.

The field's practice (Dimeas & Aspragathos, "Online stability in human-robot cooperation with
admittance control", IEEE ToH 2016) is a high-frequency index of the force signal: a person
does not pull faster than a few Hz on purpose, so force content well above that is the loop
itself oscillating, and the admittance is made heavier until it stops. Their index is computed
from an FFT over a window; here the same idea runs in O(1) per tick with first-order filters,
so it fits the 4 ms task (no FFT in the hot path):

* slow band (default 2-10 Hz): second order at both edges (two first-order low-passes at
  the top, two first-order high-pass stages at the bottom), so a 20 Hz chatter does not read as
  a slow oscillation and get the wrong remedy; a stiff grip with too little virtual
  damping oscillates here (the hand spring against the rendered mass, a few Hz, made unstable
  by the loop delay: it needs D_v of the order of K·τ, see admittance.py). The second order
  matters: a first-order band-pass answers a force *ramp* with a constant (slope × the
  difference of the time constants), so a person pulling harder against more damping would
  read as oscillation and the adaptation would run away;
* fast band (above 15 Hz): a second-order high-pass; the inertial path (too little virtual mass
  for the mass behind the sensor, or delay) chatters here: at 60-75 Hz with the tool alone,
  down to ~20 Hz with a 3 kg hand and 8 ms of extra delay. The hand-spring mode stays below
  ~6 Hz (5000 N/m against 4-6 kg), so the two remedies are told apart by frequency;
* each band's energy is averaged over ``energy_tau_s``; its RMS (N, summed over the free
  translation axes) is the index of that band;
* in the slow band, the power the port takes in is averaged too (over ``power_tau_s``, several
  periods, so a half cycle does not flip its sign): the band-passed force times
  the band-passed commanded velocity (a few ms behind the motion, a small phase error at a few
  Hz). An oscillation the loop makes by itself is fed by the controller: the port puts energy
  *out* in that band (power < 0). The same band RMS from a person's tremor against a stiff grip
  (K 5000 N/m × 0.1 mm ≈ 0.5 N at 8-12 Hz) is fed by the person: the port takes energy in. So
  the slow band only counts as oscillation when its power is negative (a passivity check in the
  spirit of time-domain passivity observers); without this, a stiff, steady grip read as
  unstable and the damping ran up to its ceiling. The fast band needs no such check: a person's
  tremor (8-12 Hz) is mostly below it, and the velocity's delay would scramble the sign there.
  Nor does the slow band need it once its RMS over ``power_tau_s`` (long enough that a
  voluntary step of force, whose band-passed transient lasts ~0.1 s, stays below) exceeds
  ``slow_unconditional`` thresholds (4: 1.4 N, well above that tremor): the sign is read from
  the *commanded* velocity and the force as it arrives, and with 4-8 ms of extra sensor delay
  a stiff grip's 5-6 Hz mode can grow while the product stays positive (K 5000 / D 2 / +4 ms
  on the stability map: a slow band of 1.3-4 N for 2 s at a positive power, damping never
  raised, the swing put the stylus on the wall: a protective stop). Growth that large is an
  oscillation whoever feeds it. Between the two, a band that rings above ``slow_ringing``
  thresholds (0.7 N) counts as the person's only while its power is at least
  ``passive_fraction`` (0.3) of its apparent power F_rms·v_rms (the cosine of the phase between
  the band's force and velocity, both through the same filters): a mode near its stability
  limit neither takes in nor gives out much, so its sign is a coin toss, while tremor that a
  grip's spring passes on arrives with the velocity largely in phase. Measured: K 5000 / D 10 /
  1.5 kg / +8 ms rang at 1.2-1.6 N RMS through the final hold with cos φ ≈ +0.1 (damping held at
  31 N·s/m, a sustained oscillation, 0.16 mm of drift); a heavily damped K 5000 grip's tremor
  band wanders over cos φ ≈ -0.4..+0.4 but stays at 0.2-0.35 N, below the ringing level.

Adaptation: while a band's RMS exceeds its threshold, virtual damping (slow band) or virtual
mass (fast band) grows at a rate proportional to the excess (when both do, only the remedy of
the band with the larger excess relative to its threshold): more damping removes the phase lag
the delay costs the hand-spring loop, more mass lowers the admittance's gain at high frequency
(where the delays have turned the phase around), i.e. "raise damping / lower gain". Both change
only the admittance's coefficients, never its velocity state, so the commanded velocity stays
continuous: the arm gets heavier, it is never stopped. The fast band adds mass only while its
energy over ``transient_tau_s`` (10 ms) is at least ``transient_ratio`` (half) of that over
``energy_tau_s``: an oscillation of the loop is sustained or growing, while the stylus striking
the wall is one broadband transient that dies away by itself, and a band energy averaged over 40
ms stays above its threshold ~0.2 s after a single 9 N sample. Read as chatter, each bounce
made the arm heavier for seconds, which slows a soft grip's hand mode and lowers its damping
ratio: K 100 / D 2 / 3 kg / +4 ms on the stability map went from 1.8 to 6 kg in 0.2 s after
one bounce, and the stylus then drifted into the wall along the next side (a transducer-
saturation stop); gated, 3.75 kg and no stop. Once both bands have stayed quiet (below
QUIET of their thresholds, or the slow band passive) for ``hold_s``, the values relax back to
the bases with ``recover_tau_s``. A slow band at a positive power counts as quiet only below
``slow_ringing`` (2) thresholds: a stiff, lightly damped grip's mode (K 2000 / D 2 / 0.5 kg,
~4 Hz, ζ ≈ 0.1) excited by the person's tremor takes energy in at the port, yet once the
damping that held it relaxed, it rang at 1.1-1.6 N RMS through the final hold (the stability
map at +8 ms, seed 1: a sustained oscillation, 0.30 mm of drift at the release; kept, 0.27 N and
0.007 mm).
"""

from __future__ import annotations

import math

from cs8c_client.control.admittance_config import MonitorConfig

#: A band counts as quiet below this fraction of its threshold (hysteresis against hunting).
QUIET = 0.7


class StabilityMonitor:
    """The monitor of one controller: band filters, energies and the adapted D and M."""

    __slots__ = (
        "_a_e",
        "_a_fast",
        "_a_hi",
        "_a_lo",
        "_a_p",
        "_a_t",
        "_base_damping",
        "_base_mass",
        "_cfg",
        "_decay",
        "_lp_fast",
        "_lp_fast2",
        "_lp_hi",
        "_lp_hi2",
        "_lp_lo",
        "_lp_lo2",
        "_period",
        "_primed",
        "_vb_hi",
        "_vb_hi2",
        "_vb_lo",
        "_vb_lo2",
        "damping",
        "fast_energy",
        "fast_energy_short",
        "mass",
        "quiet_s",
        "slow_energy",
        "slow_energy_long",
        "slow_power",
        "slow_velocity_energy",
        "triggers",
    )

    def __init__(self, config: MonitorConfig, *, base_damping: float, base_mass: float) -> None:
        self._cfg = config
        self._base_damping = base_damping
        self._base_mass = base_mass
        self.damping = base_damping
        self.mass = base_mass
        self._lp_lo = [0.0, 0.0, 0.0]
        self._lp_lo2 = [0.0, 0.0, 0.0]
        self._lp_hi = [0.0, 0.0, 0.0]
        self._lp_hi2 = [0.0, 0.0, 0.0]
        self._lp_fast = [0.0, 0.0, 0.0]
        self._lp_fast2 = [0.0, 0.0, 0.0]
        self._vb_hi = [0.0, 0.0, 0.0]
        self._vb_hi2 = [0.0, 0.0, 0.0]
        self._vb_lo = [0.0, 0.0, 0.0]
        self._vb_lo2 = [0.0, 0.0, 0.0]
        self.slow_energy = 0.0
        self.slow_energy_long = 0.0
        self.fast_energy = 0.0
        self.fast_energy_short = 0.0
        self.slow_power = 0.0
        self.slow_velocity_energy = 0.0
        self.quiet_s = 0.0
        self.triggers = 0  # ticks on which a band was above its threshold
        self._primed = False
        self._period = math.nan
        self._a_lo = self._a_hi = self._a_fast = self._a_e = self._a_p = self._a_t = 0.0
        self._decay = 0.0

    @property
    def slow_rms(self) -> float:
        """RMS force in the slow band (N)."""
        return math.sqrt(self.slow_energy)

    @property
    def fast_rms(self) -> float:
        """RMS force in the fast band (N)."""
        return math.sqrt(self.fast_energy)

    def reset_filters(self) -> None:
        """Restart the band filters at the next sample (a bias or a mode switch steps the force,
        which is not an oscillation), keeping what has been adapted: a grip that needed more
        damping still needs it after a mode switch or a sensor bias."""
        self._primed = False
        self.slow_energy = 0.0
        self.slow_energy_long = 0.0
        self.fast_energy = 0.0
        self.fast_energy_short = 0.0
        self.slow_power = 0.0
        self.slow_velocity_energy = 0.0

    def adopt(self, other: StabilityMonitor) -> None:
        """Take over the damping ``other`` (the monitor of the cell's previous guiding mode)
        adapted, within this monitor's bounds: it answers the grip (a stiff grip against the
        loop's delay), which is the same person's whatever axes the new mode frees, and the slow
        band takes 0.3-1 s to grow again, which a K 5000 grip at +8 ms did not survive (the
        damping lost at WAIT -> TEACH, a protective stop 1.1-1.3 s later). Not the mass: it
        answers the inertial path's chatter on the axes that were free (lowering along z), the
        fast band finds it again within a few ticks if the new axes chatter, and carried into
        TEACH it made a soft 3 kg hand heavy and slow into the first corner (> 5 % chatter from
        the wall at K 100 / D 10 / 3 kg / +8 ms)."""
        cfg = self._cfg
        self.damping = min(max(other.damping, self._base_damping), cfg.max_damping_nspm)
        self.quiet_s = other.quiet_s

    def _coefficients(self, period: float) -> None:
        cfg = self._cfg
        lo, hi = cfg.slow_band_hz
        self._a_lo = -math.expm1(-2.0 * math.pi * lo * period)
        self._a_hi = -math.expm1(-2.0 * math.pi * hi * period)
        self._a_fast = -math.expm1(-2.0 * math.pi * cfg.fast_cutoff_hz * period)
        self._a_e = -math.expm1(-period / cfg.energy_tau_s)
        self._a_p = -math.expm1(-period / cfg.power_tau_s)
        self._a_t = -math.expm1(-period / cfg.transient_tau_s)
        self._decay = math.exp(-period / cfg.recover_tau_s)
        self._period = period

    def update(
        self, period: float, f: tuple[float, float, float], v: tuple[float, float, float]
    ) -> None:
        """One tick: the raw tool-frame force on the free translation axes (N, 0 if locked) and
        the last commanded velocity of those axes (m/s)."""
        fx, fy, fz = f
        if period != self._period:
            self._coefficients(period)
        if not self._primed:
            self._primed = True
            self._lp_hi = [fx, fy, fz]
            self._lp_hi2 = [fx, fy, fz]
            self._lp_lo = [fx, fy, fz]
            self._lp_lo2 = [0.0, 0.0, 0.0]
            self._lp_fast = [fx, fy, fz]
            self._lp_fast2 = [0.0, 0.0, 0.0]
            self._vb_hi = list(v)
            self._vb_hi2 = list(v)
            self._vb_lo = list(v)
            self._vb_lo2 = [0.0, 0.0, 0.0]
        a_lo, a_hi, a_f = self._a_lo, self._a_hi, self._a_fast
        hi, hi2, lo, lo2 = self._lp_hi, self._lp_hi2, self._lp_lo, self._lp_lo2
        fa, fa2 = self._lp_fast, self._lp_fast2
        vh, vh2, vl, vl2 = self._vb_hi, self._vb_hi2, self._vb_lo, self._vb_lo2
        slow = 0.0
        fast = 0.0
        power = 0.0
        v_energy = 0.0
        for i, u in enumerate((fx, fy, fz)):
            hi[i] += a_hi * (u - hi[i])
            hi2[i] += a_hi * (hi[i] - hi2[i])
            lo[i] += a_lo * (hi2[i] - lo[i])
            b1 = hi2[i] - lo[i]  # first high-pass stage
            lo2[i] += a_lo * (b1 - lo2[i])
            b = b1 - lo2[i]  # second stage: a ramp leaves nothing
            fa[i] += a_f * (u - fa[i])
            h1 = u - fa[i]
            fa2[i] += a_f * (h1 - fa2[i])
            h = h1 - fa2[i]
            vh[i] += a_hi * (v[i] - vh[i])
            vh2[i] += a_hi * (vh[i] - vh2[i])
            vl[i] += a_lo * (vh2[i] - vl[i])
            c1 = vh2[i] - vl[i]
            vl2[i] += a_lo * (c1 - vl2[i])
            c = c1 - vl2[i]
            slow += b * b
            fast += h * h
            power += b * c
            v_energy += c * c
        a_e = self._a_e
        self.slow_energy += a_e * (slow - self.slow_energy)
        self.fast_energy += a_e * (fast - self.fast_energy)
        self.fast_energy_short += self._a_t * (fast - self.fast_energy_short)
        self.slow_power += self._a_p * (power - self.slow_power)
        self.slow_velocity_energy += self._a_p * (v_energy - self.slow_velocity_energy)
        self.slow_energy_long += self._a_p * (slow - self.slow_energy_long)
        cfg = self._cfg
        if not cfg.enabled:
            return
        slow_rms = math.sqrt(self.slow_energy)
        fast_rms = math.sqrt(self.fast_energy)
        active = self.slow_power < 0.0  # the port puts energy out in the slow band
        big = cfg.slow_unconditional * cfg.slow_threshold_n
        active = active or self.slow_energy_long > big * big
        ring = cfg.slow_ringing * cfg.slow_threshold_n
        if not active and self.slow_energy_long > ring * ring:
            # ringing hard at a port power that is a small part of its apparent power: a mode
            # near its stability limit, which neither takes in nor gives out much
            apparent = math.sqrt(self.slow_energy_long * self.slow_velocity_energy)
            active = self.slow_power < cfg.passive_fraction * apparent
        excess_slow = slow_rms - cfg.slow_threshold_n if active else 0.0
        excess_fast = fast_rms - cfg.fast_threshold_n
        if excess_slow > 0.0 or excess_fast > 0.0:
            self.triggers += 1
            self.quiet_s = 0.0
            # one remedy at a time, that of the band the oscillation is in: each band leaks into
            # the other, and the wrong remedy hurts (mass slows a stiff grip's mode further,
            # damping only makes the person pull harder against chatter)
            if excess_fast / cfg.fast_threshold_n >= excess_slow / cfg.slow_threshold_n:
                # an oscillation of the loop is sustained or growing; an impact dies away by
                # itself: no mass for a band whose short energy has fallen below its mean
                if self.fast_energy_short >= cfg.transient_ratio * self.fast_energy:
                    m = self.mass + cfg.mass_rate * excess_fast * period
                    self.mass = min(m, cfg.max_mass_kg)
            else:
                d = self.damping + cfg.damping_rate * excess_slow * period
                self.damping = min(d, cfg.max_damping_nspm)
            return
        # a passive slow band is quiet, unless it still rings hard: the adapted damping is
        # what holds a lightly damped grip mode that the person's tremor keeps exciting
        slow_quiet = slow_rms < QUIET * cfg.slow_threshold_n or (
            not active and slow_rms < cfg.slow_ringing * cfg.slow_threshold_n
        )
        if slow_quiet and fast_rms < QUIET * cfg.fast_threshold_n:
            self.quiet_s += period
        else:
            self.quiet_s = 0.0
        if self.quiet_s >= cfg.hold_s:
            k = self._decay
            self.damping = self._base_damping + (self.damping - self._base_damping) * k
            self.mass = self._base_mass + (self.mass - self._base_mass) * k
