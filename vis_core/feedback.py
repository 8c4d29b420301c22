"""The STM's z feedback loop: what the constant-current loop does to the tip–sample motion.

An STM holds the tunnelling current constant by moving the tip with a z piezo. Following
Park and Quate (Rev. Sci. Instrum. 58, 2004 (1987)), the loop is a chain of linear blocks
around the tunnel gap; here, with a logarithmic current amplifier (the usual choice, which
makes the loop gain independent of the set-point current, Stirling, Beilstein
J. Nanotechnol. 5, 337 (2014)):

    L(s) = κ_t · d_z · C(s) · A(s) · P(s) · e^{−sτ}

* κ_t = ln(10)·N_dec / 1 Å [1/m]: the tunnelling sensitivity d ln I / d gap, about one
  decade of current per ångström (N_dec ≈ 1; I ∝ e^{−2κ s} with κ ≈ 1.1 Å⁻¹ for a 4–5 eV
  barrier);
* C(s) = K_p + K_i/s: an integrator (K_p = 0) or PI controller [V per unit of ln(I/I_set)];
* A(s) = 1/(1 + s/ω_a): the current preamplifier's bandwidth f_a;
* P(s) = ω_p²/(s² + s ω_p/Q_p + ω_p²): the z piezo's resonance f_p with quality factor Q_p,
  d_z [m/V] its sensitivity (with the high-voltage amplifier's gain);
* e^{−sτ}: the loop delay τ (a digital controller's sample and processing time).

With d the tip–sample motion the mechanics cause (the floor through the chain and the head,
:mod:`vis_core.instrument`), the gap the current sees and the z motion the image records are

    gap = S·d,  S = 1/(1 + L)         (the sensitivity: what the loop fails to remove)
    z   = T·d,  T = L/(1 + L)         (complementary sensitivity: vibration shown as topography)

S + T = 1. Below the loop's bandwidth the current is quiet but the image moves; above it the
current carries the vibration and the image does not.

Stability
---------
The open loop has no poles in the right half-plane (the integrator sits at s = 0; the preamp
and piezo are stable for f_a, Q_p > 0), so by Nyquist's criterion the closed loop is stable
if and only if L(jω) does not encircle −1. With the integrator's indentation mapped to an arc
through +∞, the number of closed-loop right-half-plane poles is

    Z = 2 Σ_k s_k,

summed over the frequencies where L crosses the negative real axis at |L| > 1: s_k = +1 where
the (continuous) phase falls through an odd multiple of −180°, −1 where it rises through one.
Over a band where |L| > 1 throughout, that sum is the number of such levels between the
phase at the band's two ends, so :func:`loop_margins` needs only the gain crossovers and the
phase in closed form there — exact however fast a long delay turns the phase.
That count is what :func:`loop_margins` uses; the gain and phase margins are reported beside
it. "Both margins positive" is not the same test here: a lightly damped piezo resonance that
the delay has already turned past −360° (its peak points along +1) lifts |L| above 1 with a
phase "margin" far below zero at those crossovers, yet the loop is stable — and the margins
of only the first crossovers would miss a resonance peak that does encircle −1
(tests/vis_core/test_feedback.py checks both cases against the closed-loop poles of a
state-space model with a high-order Padé delay).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from . import validation as _v
from .constants import TWO_PI
from .errors import StackValueError
from .wording import number

#: 1 Å [m].
ANGSTROM_M = 1e-10

#: Defaults: typical of a room-temperature STM with a tube scanner and a digital controller
#: (an illustration, not one instrument): tube z resonance 10 kHz with Q 20, a 1e9 V/A
#: preamplifier's 3 kHz bandwidth, one 10 µs controller sample of delay, 10 nm/V.
DEFAULT_PIEZO_RESONANCE_HZ = 10e3
DEFAULT_PIEZO_Q = 20.0
DEFAULT_PREAMP_BANDWIDTH_HZ = 3e3
DEFAULT_DELAY_S = 10e-6
DEFAULT_PIEZO_SENSITIVITY_M_PER_V = 10e-9
DEFAULT_DECADES_PER_ANGSTROM = 1.0
#: Default integrator crossover [Hz] (the loop's unity-gain frequency at low frequency).
DEFAULT_CROSSOVER_HZ = 300.0


class UnstableLoopError(StackValueError):
    """The loop is unstable; ``margins`` holds the :class:`LoopMargins` that say why."""

    def __init__(self, parameter: str, value, valid: str, margins: LoopMargins):
        self.margins = margins
        super().__init__(parameter, value, valid)


@dataclass(frozen=True)
class FeedbackLoop:
    """The z feedback loop of an STM (module docstring for the model).

    Parameters
    ----------
    integral_gain_v_per_s : float
        K_i [V/s per unit of ln(I/I_set)], > 0 (see :meth:`integrator` to set it from a crossover).
    proportional_gain_v : float
        K_p [V per unit of ln(I/I_set)], ≥ 0 (0: a pure integrator).
    piezo_resonance_hz : float
        f_p [Hz], > 0.
    piezo_q : float
        Q_p [-], > 0.
    preamp_bandwidth_hz : float
        f_a [Hz], > 0.
    delay_s : float
        τ [s], ≥ 0.
    piezo_sensitivity_m_per_v : float
        d_z [m/V], > 0 (with the high-voltage amplifier's gain).
    current_decades_per_angstrom : float
        N_dec: decades of current per Å of gap [-], > 0 (about 1).
    """

    integral_gain_v_per_s: float
    proportional_gain_v: float = 0.0
    piezo_resonance_hz: float = DEFAULT_PIEZO_RESONANCE_HZ
    piezo_q: float = DEFAULT_PIEZO_Q
    preamp_bandwidth_hz: float = DEFAULT_PREAMP_BANDWIDTH_HZ
    delay_s: float = DEFAULT_DELAY_S
    piezo_sensitivity_m_per_v: float = DEFAULT_PIEZO_SENSITIVITY_M_PER_V
    current_decades_per_angstrom: float = DEFAULT_DECADES_PER_ANGSTROM

    def __post_init__(self):
        ki = _v.positive_scalar("integral_gain_v_per_s", self.integral_gain_v_per_s)
        kp = _v.nonnegative_scalar("proportional_gain_v", self.proportional_gain_v)
        fp = _v.positive_scalar("piezo_resonance_hz", self.piezo_resonance_hz)
        qp = _v.positive_scalar("piezo_q", self.piezo_q)
        fa = _v.positive_scalar("preamp_bandwidth_hz", self.preamp_bandwidth_hz)
        tau = _v.nonnegative_scalar("delay_s", self.delay_s)
        dz = _v.positive_scalar("piezo_sensitivity_m_per_v", self.piezo_sensitivity_m_per_v)
        nd = _v.positive_scalar("current_decades_per_angstrom", self.current_decades_per_angstrom)
        for name, value, hi, unit in (
            ("piezo_resonance_hz", fp, 1e10, "Hz"),
            ("preamp_bandwidth_hz", fa, 1e10, "Hz"),
            ("piezo_q", qp, 1e5, ""),
            ("delay_s", tau, 1.0, "s"),
            ("current_decades_per_angstrom", nd, 10.0, ""),
            ("piezo_sensitivity_m_per_v", dz, 1e-3, "m/V"),
        ):
            if value > hi:
                raise StackValueError(name, value, f"a value ≤ {number(hi, 6)} {unit}".rstrip())
        for name, value in (("integral_gain_v_per_s", ki), ("proportional_gain_v", kp)):
            if value * dz * nd * math.log(10) / ANGSTROM_M > 1e12:
                raise StackValueError(name, value, "a gain giving a loop crossover below 1e11 Hz")
        for name, value in (
            ("integral_gain_v_per_s", ki),
            ("proportional_gain_v", kp),
            ("piezo_resonance_hz", fp),
            ("piezo_q", qp),
            ("preamp_bandwidth_hz", fa),
            ("delay_s", tau),
            ("piezo_sensitivity_m_per_v", dz),
            ("current_decades_per_angstrom", nd),
        ):
            object.__setattr__(self, name, value)

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def integrator(cls, crossover_hz: float = DEFAULT_CROSSOVER_HZ, **kw) -> FeedbackLoop:
        """A pure integrator whose low-frequency loop gain |L| ≈ f_c/f crosses 1 at ``crossover_hz``.

        K_i = 2π f_c / (κ_t d_z). The true crossover is a little lower where the preamp,
        piezo or delay already act; :attr:`LoopMargins.crossover_hz` gives it exactly.
        """
        fc = _v.positive_scalar("crossover_hz", crossover_hz)
        probe = cls(1.0, **kw)
        return cls(TWO_PI * fc / probe.dc_sensitivity, **kw)

    @classmethod
    def pi(cls, crossover_hz: float = DEFAULT_CROSSOVER_HZ, zero_hz: float = 100.0, **kw) -> FeedbackLoop:
        """A PI controller C = K_i (1 + s/ω_z)/s with its zero at ``zero_hz``.

        K_i and K_p = K_i/ω_z are set so that the ideal loop (no preamp, piezo or delay),
        |L| = (f_i/f)·√(1 + (f/f_z)²), crosses 1 at ``crossover_hz``: f_i = f_c/√(1 + (f_c/f_z)²).
        A zero below the crossover adds phase there and low-frequency gain below it.
        """
        fc = _v.positive_scalar("crossover_hz", crossover_hz)
        fz = _v.positive_scalar("zero_hz", zero_hz)
        base = cls.integrator(fc / math.sqrt(1.0 + (fc / fz) ** 2), **kw)
        return cls(base.integral_gain_v_per_s, base.integral_gain_v_per_s / (TWO_PI * fz), **kw)

    def replace(self, **changes) -> FeedbackLoop:
        """A copy with some parameters changed."""
        fields = {k: getattr(self, k) for k in self.__dataclass_fields__}
        unknown = set(changes) - set(fields)
        if unknown:
            raise StackValueError("replace", sorted(unknown), f"parameters among {sorted(fields)}")
        fields.update(changes)
        return FeedbackLoop(**fields)

    # -- the blocks ------------------------------------------------------------------------------
    @property
    def tunnelling_sensitivity_per_m(self) -> float:
        """κ_t = d ln I / d gap = ln(10)·N_dec / 1 Å [1/m]."""
        return math.log(10.0) * self.current_decades_per_angstrom / ANGSTROM_M

    @property
    def dc_sensitivity(self) -> float:
        """κ_t·d_z [1/V]: ln-current change per volt on the piezo."""
        return self.tunnelling_sensitivity_per_m * self.piezo_sensitivity_m_per_v

    @property
    def integrator_crossover_hz(self) -> float:
        """K_i κ_t d_z / 2π [Hz]: where the integral part alone has |L| = 1."""
        return self.integral_gain_v_per_s * self.dc_sensitivity / TWO_PI

    def _gain(self, omega: np.ndarray) -> np.ndarray:
        s = 1j * omega
        wp = TWO_PI * self.piezo_resonance_hz
        wa = TWO_PI * self.preamp_bandwidth_hz
        c = self.proportional_gain_v + self.integral_gain_v_per_s / s
        a = 1.0 / (1.0 + s / wa)
        p = wp * wp / (s * s + s * wp / self.piezo_q + wp * wp)
        return self.dc_sensitivity * c * a * p * np.exp(-s * self.delay_s)

    def _phase(self, omega: np.ndarray) -> np.ndarray:
        """Continuous phase of L [rad] (the sum of its blocks' phases; −π/2 at DC)."""
        wp = TWO_PI * self.piezo_resonance_hz
        wa = TWO_PI * self.preamp_bandwidth_hz
        ctrl = -0.5 * np.pi + np.arctan2(omega * self.proportional_gain_v, self.integral_gain_v_per_s)
        pre = -np.arctan(omega / wa)
        piezo = -np.arctan2(omega * wp / self.piezo_q, wp * wp - omega * omega)  # 0 … −π, continuous
        return ctrl + pre + piezo - omega * self.delay_s

    def _log_mag(self, omega: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", under="ignore"):  # |L| underflows to 0 far above every corner
            return np.log(np.abs(self._gain(omega)))

    def loop_gain(self, freq_hz) -> np.ndarray:
        """L(j2πf) [-], complex, same shape as ``freq_hz``."""
        f = np.asarray(freq_hz, dtype=float)
        return self._gain(TWO_PI * _v.frequencies("freq_hz", f.ravel())).reshape(f.shape)

    def sensitivity(self, freq_hz) -> np.ndarray:
        """S = 1/(1 + L) [-]: the share of the tip–sample motion left in the gap (and the current)."""
        return 1.0 / (1.0 + self.loop_gain(freq_hz))

    def complementary_sensitivity(self, freq_hz) -> np.ndarray:
        """T = L/(1 + L) [-]: the share of the tip–sample motion the image records as topography."""
        lg = self.loop_gain(freq_hz)
        return lg / (1.0 + lg)

    def response(self, freq_hz) -> LoopResponse:
        """L, S and T on ``freq_hz`` with magnitudes [dB] and the continuous phase of L [deg]."""
        f = _v.frequencies("freq_hz", freq_hz)
        omega = TWO_PI * f
        lg = self._gain(omega)
        s = 1.0 / (1.0 + lg)
        t = lg * s
        with np.errstate(divide="ignore"):
            return LoopResponse(
                freq_hz=f,
                loop_gain=lg,
                sensitivity=s,
                complementary_sensitivity=t,
                loop_gain_db=20.0 * np.log10(np.abs(lg)),
                loop_phase_deg=np.degrees(self._phase(omega)),
                sensitivity_db=20.0 * np.log10(np.abs(s)),
                complementary_db=20.0 * np.log10(np.abs(t)),
            )

    def margins(self) -> LoopMargins:
        """Gain and phase margins, every crossover, and the Nyquist verdict (:func:`loop_margins`)."""
        return loop_margins(self)

    def check_stable(self) -> LoopMargins:
        """The margins of a stable loop; an unstable one raises :class:`UnstableLoopError`
        naming the margin that fails."""
        m = self.margins()
        if not m.stable:
            raise UnstableLoopError("loop", self.describe(), m.failure_message(), m)
        return m

    def describe(self) -> str:
        ctrl = "integrator" if self.proportional_gain_v == 0 else f"PI (K_p = {number(self.proportional_gain_v)} V)"
        return (
            f"{ctrl}, K_i = {number(self.integral_gain_v_per_s, 4)} V/s (integrator crossover "
            f"{number(self.integrator_crossover_hz, 4)} Hz), piezo {number(self.piezo_resonance_hz, 4)} Hz Q {number(self.piezo_q, 6)}, "
            f"preamp {number(self.preamp_bandwidth_hz, 4)} Hz, delay {number(self.delay_s * 1e6)} µs, "
            f"{number(self.current_decades_per_angstrom, 6)} decade/Å"
        )

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    @classmethod
    def from_dict(cls, data) -> FeedbackLoop:
        if not isinstance(data, dict):
            raise StackValueError("loop", data, "a mapping of FeedbackLoop parameters")
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise StackValueError("loop", sorted(unknown), f"parameters among {sorted(cls.__dataclass_fields__)}")
        try:
            return cls(**data)
        except TypeError as exc:
            raise StackValueError("loop", sorted(data), f"the parameters of FeedbackLoop ({exc})") from None


@dataclass(frozen=True, eq=False)
class LoopResponse:
    """L, S and T on a grid (all shape (m,)).

    Attributes
    ----------
    freq_hz : ndarray
        [Hz].
    loop_gain, sensitivity, complementary_sensitivity : ndarray, complex
        L, S = 1/(1 + L), T = L/(1 + L) [-].
    loop_gain_db, sensitivity_db, complementary_db : ndarray
        Their magnitudes [dB].
    loop_phase_deg : ndarray
        Continuous phase of L [deg] (−90° at DC for the integrator).
    """

    freq_hz: np.ndarray
    loop_gain: np.ndarray
    sensitivity: np.ndarray
    complementary_sensitivity: np.ndarray
    loop_gain_db: np.ndarray
    loop_phase_deg: np.ndarray
    sensitivity_db: np.ndarray
    complementary_db: np.ndarray


@dataclass(frozen=True)
class Crossing:
    """A frequency where |L| = 1 (gain crossover) or L is negative real (phase crossover).

    frequency_hz [Hz]; magnitude |L| [-]; phase_deg (continuous) [deg]; margin: for a gain
    crossover 180° + phase (the phase margin there) [deg], for a phase crossover
    −20·log10|L| [dB]; direction: for a phase crossover +1 where the phase falls through
    −180° (mod 360°), −1 where it rises (0 for gain crossovers).
    """

    frequency_hz: float
    magnitude: float
    phase_deg: float
    margin: float
    direction: int


@dataclass(frozen=True)
class LoopMargins:
    """Stability of the loop (module docstring).

    Attributes
    ----------
    stable : bool
        The Nyquist verdict: no closed-loop pole in the right half-plane.
    unstable_poles : int
        Z = 2 Σ s_k, closed-loop poles in the right half-plane.
    crossover_hz : float
        The lowest gain crossover (|L| = 1) [Hz]: the loop's bandwidth.
    phase_margin_deg : float
        180° + ∠L at ``crossover_hz`` [deg].
    gain_margin_db : float
        −20·log10|L| at the phase crossover where |L| is largest [dB] (inf without one).
    gain_margin_hz : float
        Where that is [Hz] (nan without one).
    delay_margin_s : float
        Extra delay the loop tolerates at its crossover, phase margin / ω_c [s].
    peak_sensitivity : float
        M_s = max |S| on the evaluation grid [-]; 1/M_s is the distance from L to −1.
    peak_sensitivity_hz : float
    bandwidth_hz : float
        Lowest frequency where |T| falls below 1/√2 (−3 dB) [Hz].
    gain_crossovers, phase_crossovers : tuple of Crossing
        Every crossing, ascending (phase crossovers where |L| ≥ 1e-3, at most the 500 with the
        largest |L|).
    phase_crossovers_complete : bool
        False when a delay turns the phase too fast to resolve every phase crossover (then
        those listed are approximate; the stability verdict does not depend on them).
    """

    stable: bool
    unstable_poles: int
    crossover_hz: float
    phase_margin_deg: float
    gain_margin_db: float
    gain_margin_hz: float
    delay_margin_s: float
    peak_sensitivity: float
    peak_sensitivity_hz: float
    bandwidth_hz: float
    gain_crossovers: tuple
    phase_crossovers: tuple
    phase_crossovers_complete: bool = True

    def failure_message(self) -> str:
        """What fails, in one sentence (for an unstable loop)."""
        parts = []
        bad_gm = [c for c in self.phase_crossovers if c.margin <= 0]
        if bad_gm:
            worst = min(bad_gm, key=lambda c: c.margin)
            parts.append(
                f"gain margin {number(worst.margin)} dB at {number(worst.frequency_hz, 4)} Hz (|L| = {number(worst.magnitude)} "
                "where L is negative real)"
            )
        bad_pm = [c for c in self.gain_crossovers if c.margin <= 0]
        if bad_pm:
            worst = min(bad_pm, key=lambda c: c.margin)
            parts.append(
                f"phase margin {number(worst.margin)}° at the {number(worst.frequency_hz, 4)} Hz gain crossover"
            )
        why = "; ".join(parts) if parts else "L(jω) encircles −1"
        return (
            f"a stable loop; this one has {self.unstable_poles} closed-loop poles in the right half-plane "
            f"(Nyquist): {why}. Lower the gain, or raise the preamp bandwidth or the piezo resonance"
        )


def _magnitude_grid(loop: FeedbackLoop) -> np.ndarray:
    """ω grid [rad/s] for |L|, which the delay does not touch: from where |L| ≫ 1 to where it
    is < 1e-3 past every corner, 200 points per decade plus the piezo resonance resolved."""
    fc = max(loop.integrator_crossover_hz, 1e-12)
    if loop.proportional_gain_v > 0:  # the proportional part alone: |L| ≈ κ d_z K_p
        fc = max(fc, loop.dc_sensitivity * loop.proportional_gain_v * loop.preamp_bandwidth_hz)
    corners = [loop.piezo_resonance_hz, loop.preamp_bandwidth_hz, fc]
    lo = min(corners) * 1e-4
    hi = max(corners) * 1e3
    # extend until |L| < 1e-3 (the loop falls at least as f^-2 past every corner)
    while abs(loop._gain(np.array([TWO_PI * hi]))[0]) > 1e-3 and hi < 1e13:
        hi *= 10.0
    f = np.geomspace(lo, hi, int(200 * math.log10(hi / lo)) + 1)
    fp, qp = loop.piezo_resonance_hz, loop.piezo_q
    if qp > 2:  # resolve the resonance: eight points per half-power width f_p/Q_p
        u = np.linspace(-40.0, 40.0, 641)
        f = np.concatenate([f, fp * np.exp(u / (2.0 * qp))])
    return np.unique(TWO_PI * f[(f >= lo) & (f <= hi)])


#: Phase crossovers where |L| stays below this are not reported (the delay makes infinitely
#: many, ever smaller; none of them can matter for stability or the margins).
_NEGLIGIBLE_GAIN = 1e-3

#: Largest grid used to locate phase crossovers: a delay that turns the phase faster than
#: this resolves is far from a working STM loop; its phase crossovers are then listed only
#: as far as the grid resolves them (the stability count does not need them).
_MAX_PHASE_POINTS = 20_000


#: Phase crossovers located to 1e-12 by Brent's method (the largest |L| first); the others are
#: placed at the midpoint of their grid interval. At most _REPORTED_PHASE_CROSSINGS are listed.
_REFINED_PHASE_CROSSINGS = 40
_REPORTED_PHASE_CROSSINGS = 500


def _phase_grid(loop: FeedbackLoop, omega: np.ndarray) -> tuple:
    """Refine ``omega`` where |L| ≥ 1e-3 until the phase moves < 0.2 rad between points.

    Returns (grid, complete): ``complete`` is False when the cap stopped the refinement.
    """
    for _ in range(30):
        ph = loop._phase(omega)
        mag = np.abs(loop._gain(omega))
        coarse = (np.abs(np.diff(ph)) > 0.2) & (np.maximum(mag[:-1], mag[1:]) > _NEGLIGIBLE_GAIN)
        if not coarse.any():
            return omega, True
        if omega.size + coarse.sum() > _MAX_PHASE_POINTS:
            return omega, False
        # enough points in each coarse interval to bring its phase step under 0.2 rad
        steps = np.ceil(np.abs(np.diff(ph))[coarse] / 0.2).astype(int)
        if omega.size + steps.sum() > _MAX_PHASE_POINTS:
            steps = np.minimum(steps, 2)
        a, b = omega[:-1][coarse], omega[1:][coarse]
        mids = [np.geomspace(x, y, n + 1)[1:-1] for x, y, n in zip(a, b, steps)]
        omega = np.unique(np.concatenate([omega] + mids))
    return omega, False


def _refine(fun, a: float, b: float) -> float:
    """Root of fun(ln ω) between ln a and ln b (Brent's method, ω to 1e-12 relative)."""
    return math.exp(optimize.brentq(lambda x: fun(math.exp(x)), math.log(a), math.log(b), xtol=1e-12))


def _level(phase_rad: float) -> int:
    """k = floor((φ + π)/2π): which odd multiple of −180° the continuous phase φ lies above."""
    return int(math.floor((phase_rad + math.pi) / (2.0 * math.pi)))


def loop_margins(loop: FeedbackLoop) -> LoopMargins:
    """Every crossover of L, the gain and phase margins, and the Nyquist count (module docstring).

    The count needs only the gain crossovers: over an interval where |L| > 1 throughout, the
    net number of crossings of the negative real axis (beyond −1) is the number of levels
    −180° − 360°·m between the continuous phase at its two ends, k(φ(a)) − k(φ(b)); outside
    such intervals crossings lie inside the unit circle and do not count. |L| does not depend
    on the delay, so its grid need not resolve the delay's phase; the phase is evaluated in
    closed form at the crossovers. Z = 2 Σ over the intervals (the first starts at ω → 0,
    where the integrator makes |L| → ∞ at −90°).
    """
    if not isinstance(loop, FeedbackLoop):
        raise StackValueError("loop", loop, "a vis_core.FeedbackLoop")
    omega = _magnitude_grid(loop)
    lm = loop._log_mag(omega)

    def logmag(w):
        return float(loop._log_mag(np.array([w]))[0])

    def phase(w):
        return float(loop._phase(np.array([w]))[0])

    gains = []
    for i in np.nonzero(np.sign(lm[:-1]) * np.sign(lm[1:]) < 0)[0]:
        w = _refine(logmag, omega[i], omega[i + 1])
        p = math.degrees(phase(w))
        gains.append(Crossing(w / TWO_PI, 1.0, p, 180.0 + p, 0))
    # Nyquist: |L| > 1 from ω → 0 up to the first gain crossover, then between every other pair
    edges = [-0.5 * math.pi] + [math.radians(g.phase_deg) for g in gains]
    if lm[0] <= 0:  # cannot happen with an integrator; kept so the count stays correct
        edges = edges[1:]
    encircle = sum(_level(edges[j]) - _level(edges[j + 1]) for j in range(0, len(edges) - 1, 2))
    z = 2 * encircle
    # phase crossovers, for the gain margin (the stability count above does not need them)
    pgrid, complete = _phase_grid(loop, omega)
    ph = loop._phase(pgrid)
    mag_grid = np.abs(loop._gain(pgrid))
    k = np.floor((ph + np.pi) / (2.0 * np.pi))
    idx = np.nonzero(np.diff(k) != 0)[0]
    idx = idx[np.maximum(mag_grid[idx], mag_grid[idx + 1]) >= _NEGLIGIBLE_GAIN]  # others cannot matter
    crossed_i: list[int] = []
    crossed_target: list[float] = []
    for i in idx:
        for m in range(int(min(k[i], k[i + 1])), int(max(k[i], k[i + 1]))):
            crossed_i.append(int(i))
            crossed_target.append(-np.pi + 2.0 * np.pi * (m + 1))  # the odd multiple of π crossed
    cand_i = np.array(crossed_i, dtype=int)
    cand_target = np.array(crossed_target)
    # keep the largest |L| (the gain margin is set by the largest); Brent's method on the first
    # ones, the grid interval's midpoint (within 0.2 rad of the crossing) for the rest
    order = np.argsort(-np.maximum(mag_grid[cand_i], mag_grid[cand_i + 1]), kind="stable")[:_REPORTED_PHASE_CROSSINGS]
    cand_i, cand_target = cand_i[order], cand_target[order]
    w = np.sqrt(pgrid[cand_i] * pgrid[cand_i + 1])
    if complete:
        for n in range(min(_REFINED_PHASE_CROSSINGS, w.size)):
            lo_i, target = int(cand_i[n]), float(cand_target[n])
            w[n] = _refine(lambda x, t=target: phase(x) - t, pgrid[lo_i], pgrid[lo_i + 1])
    mags = np.abs(loop._gain(w)) if w.size else np.array([])
    falling = ph[cand_i + 1] < ph[cand_i]
    phases = [
        Crossing(
            float(w[n] / TWO_PI),
            float(mags[n]),
            math.degrees(float(cand_target[n])),
            -20.0 * math.log10(float(mags[n])),
            1 if falling[n] else -1,
        )
        for n in range(w.size)
    ]
    phases.sort(key=lambda c: c.frequency_hz)
    marginal = any(math.isclose(c.magnitude, 1.0, rel_tol=1e-9) for c in phases)
    stable = z == 0 and not marginal
    first = gains[0] if gains else None
    worst = max(phases, key=lambda c: c.magnitude) if phases else None
    lg = loop._gain(omega)
    s = np.abs(1.0 / (1.0 + lg))
    t = np.abs(lg) * s
    j = int(np.argmax(s))
    below = np.nonzero(t < 1.0 / math.sqrt(2.0))[0]
    bw = float(omega[below[0]] / TWO_PI) if below.size else math.nan
    pm = first.margin if first else math.inf
    return LoopMargins(
        stable=bool(stable),
        unstable_poles=int(max(z, 2 if marginal and z == 0 else z)),
        crossover_hz=first.frequency_hz if first else math.nan,
        phase_margin_deg=pm,
        gain_margin_db=worst.margin if worst else math.inf,
        gain_margin_hz=worst.frequency_hz if worst else math.nan,
        delay_margin_s=math.radians(pm) / (TWO_PI * first.frequency_hz) if first and pm > 0 else 0.0,
        peak_sensitivity=float(s[j]),
        peak_sensitivity_hz=float(omega[j] / TWO_PI),
        bandwidth_hz=bw,
        gain_crossovers=tuple(gains),
        phase_crossovers=tuple(phases),
        phase_crossovers_complete=bool(complete),
    )
