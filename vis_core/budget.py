"""Noise budget from the floor to the tunnel gap (docs/MODEL.md, "Floor to gap").

Floor displacement Y0 → top plate X_n = T(f)·Y0 (the stack, Eqs. 4–7 of Oliva et al.
1992, :func:`vis_core.transmissibility.transmissibility`) → gap G = H(f)·X_n (the STM
head, Pohl 1986, :func:`vis_core.head.head_transfer`). For a random floor with
displacement PSD S_floor [m²/Hz] the spectra multiply by the squared magnitudes,

    S_top = |T|² S_floor,        S_gap = |H|² |T|² S_floor,

and the rms gap noise is σ = √(∫ S_gap df).

Integration rule
----------------
Spectra here are close to power laws between grid points (f⁻³ floors, f^(−4n) stacks,
f⁴ heads), so each grid segment [f_i, f_{i+1}] is integrated *exactly* for the power
law through its two end values, S = S_i (f/f_i)^b with b = ln(S_{i+1}/S_i)/ln(f_{i+1}/f_i):

    ∫ S df = S_i f_i [(f_{i+1}/f_i)^(b+1) − 1]/(b+1)     (= S_i f_i ln(f_{i+1}/f_i) for b = −1).

Segments with a zero end point fall back to the linear trapezoid. A band [f_a, f_b] that
does not fall on grid points is integrated over the same interpolant, cut at its edges.
The rule is exact for power laws on any grid. Near a resonance it is not: there the
accuracy comes from the grid, 400 points per decade refined around every mode of the
stack (:func:`modal_refinement`), which integrates the power within ±5ζ of a peak to
≲ 1e-4 relative for 1e-5 ≤ ζ ≤ 0.05 and a whole budget to ≲ 1e-5
(tests/vis_core/test_budget.py: mpmath quadrature and 400 001-point references).
The cumulative rms runs from the lowest frequency up.

Bands
-----
A floor criterion is defined over a band only (1–80 Hz for the VC and ISO curves);
outside it the floor spectrum is an extrapolation (:mod:`vis_core.floor`), and a rms of
a f⁻³ floor depends on where the grid starts (VC-C from 0.5 Hz: 5.85 µm; from 0.1 Hz:
29.2 µm). So :class:`NoiseBudget` quotes the floor and stack-top rms over a stated band,
``rms_band_hz``: by default the floor's ``valid_band_hz`` (the criterion's band, or a
measured file's frequency range). The gap rms is taken over the whole grid
(``gap_band_hz``, by default 0.5 Hz – 20 kHz): the head passes frame motion as (f/f0)²
below its resonance, so the gap rms hardly depends on the lower edge (26.41 pm for the
README's example from 0.5 Hz or from 0.1 Hz), and above 80 Hz the stack's higher modes
and the head still contribute. That part rests on the extrapolated floor; the budget
reports it as ``gap_extrapolated_fraction`` and the in-band value as ``gap_rms_in_band``.

Sinusoids
---------
The paper's own question is about one sinusoid: a 1 µm floor perturbation at 800 Hz,
which the Fig. 6 stack reduces to 10⁻⁶·10^(−122.4/20) ≈ 0.76 pm. The gap then moves
|H(800 Hz)|·0.76 pm; :func:`minimum_head_resonance` finds, with Brent's method, the
lowest f0 for which that stays below the target.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from . import validation as _v
from ._integration import band_integral
from ._integration import segment_integrals as _segment_integrals  # also used by design_space

# DEFAULT_TARGET_M (1 pm), PAPER_FLOOR_AMPLITUDE_M (1 µm) and PAPER_PERTURBATION_HZ
# (800 Hz) are defined, with their sources, in vis_core.constants.
from .constants import DEFAULT_TARGET_M, PAPER_FLOOR_AMPLITUDE_M, PAPER_PERTURBATION_HZ
from .errors import StackValueError
from .floor import DEFAULT_POINTS_PER_DECADE, FloorSpectrum, criterion_spectrum, default_frequency_grid
from .head import DEFAULT_HEAD_Q, PAPER_HEAD_F0_HZ, gain_squared, head_transfer
from .stack import Stack
from .transmissibility import _check_stack, frequency_response
from .wording import number

#: Grid density of budgets [points per decade]; see floor.default_frequency_grid.
POINTS_PER_DECADE = DEFAULT_POINTS_PER_DECADE

# Brent's method on log10(r): xtol 1e-13 in log10 is a relative 3e-13 in f0.
_BRENT_XTOL = 1e-13


def fig6_stack() -> Stack:
    """The paper's Fig. 6 stack (masses [0.026]*5 + [0.636] kg, K = 81 200 N/m, C = 3.5 N·s/m),
    from the single record of the paper's cases (vis_core/data/paper_cases.json)."""
    from .cases import paper_case

    return paper_case("fig6").stack


# -- integration ---------------------------------------------------------------------
def _grid_and_psd(freq_hz, psd):
    f = _v.frequencies("freq_hz", freq_hz)
    if f.size < 2 or np.any(np.diff(f) <= 0):
        raise StackValueError("freq_hz", freq_hz, "at least 2 frequencies in strictly increasing order")
    s = _v.as_float_array("psd", psd, ndim=None)
    if s.shape[-1:] != f.shape:
        raise StackValueError("psd", f"shape {s.shape}", f"last axis of length {f.size} (one value per frequency)")
    if np.any(s < 0):
        raise StackValueError("psd", psd, "values ≥ 0 (a power spectral density)")
    return f, s


def cumulative_rms(freq_hz, psd) -> np.ndarray:
    """Cumulative rms √(∫_{f_0}^{f} S df) from the lowest frequency up.

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        Frequencies [Hz], strictly increasing, > 0.
    psd : array_like, shape (..., m)
        One-sided PSD [unit²/Hz], ≥ 0 (leading axes are independent spectra).

    Returns
    -------
    ndarray, shape (..., m) — rms [unit]; 0 at the first frequency. Each grid segment is
    integrated exactly for the power law through its end values (module docstring).
    """
    f, s = _grid_and_psd(freq_hz, psd)
    seg = _segment_integrals(f, s)
    cum = np.concatenate([np.zeros(s.shape[:-1] + (1,)), np.cumsum(seg, axis=-1)], axis=-1)
    return np.sqrt(cum)


def _band(name: str, band_hz) -> tuple[float, float]:
    try:
        lo, hi = band_hz
    except (TypeError, ValueError):
        raise StackValueError(name, band_hz, "(low, high) [Hz]") from None
    lo = _v.positive_scalar(name, lo)
    hi = _v.positive_scalar(name, hi)
    if hi <= lo:
        raise StackValueError(name, band_hz, "(low, high) with high > low [Hz]")
    return lo, hi


def band_power(freq_hz, psd, band_hz=None) -> float | np.ndarray:
    """∫ S df [unit²] over ``band_hz`` = (low, high) [Hz], default the whole grid.

    The band is cut from the rule's piecewise power law (module docstring), so edges
    between grid points are exact for power laws; the part of the band outside the grid
    contributes nothing.
    """
    f, s = _grid_and_psd(freq_hz, psd)
    if band_hz is None:
        power = _segment_integrals(f, s).sum(axis=-1)
        return power if s.ndim > 1 else float(power)
    lo, hi = _band("band_hz", band_hz)
    power = band_integral(f, s, lo, hi)
    return power if s.ndim > 1 else float(power)


def band_rms(freq_hz, psd, band_hz=None) -> float | np.ndarray:
    """rms √(∫ S df) [unit] over ``band_hz`` = (low, high) [Hz], default the whole grid
    (see :func:`band_power` and :func:`cumulative_rms`)."""
    return np.sqrt(band_power(freq_hz, psd, band_hz))


def margin_db(rms_m, target_m=DEFAULT_TARGET_M):
    """Margin 20·log10(target/rms) [dB]: > 0 means quieter than the target."""
    rms = np.asarray(rms_m, dtype=float)
    target = _v.positive_scalar("target_m", target_m)
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(target / rms)


# -- broadband budget -----------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class NoiseBudget:
    """Displacement spectra from floor to gap and the verdict against a target.

    Every rms carries the band it was taken over (see the module docstring, "Bands").

    Attributes
    ----------
    freq_hz : ndarray, shape (m,)
        Frequencies [Hz].
    floor_psd, top_psd, gap_psd : ndarray, shape (m,)
        Displacement PSDs [m²/Hz] of the floor, the top plate and the tip–sample gap.
    stack_transmissibility : ndarray, shape (m,), complex
        T = X_n/Y0 [-].
    head_transfer : ndarray, shape (m,), complex
        H = gap/X_n [-].
    cumulative_gap_rms : ndarray, shape (m,)
        Gap rms [m] integrated from the lowest frequency up to each frequency.
    floor_rms, top_rms : float
        rms displacements [m] of the floor and the top plate over ``rms_band_hz``.
    rms_band_hz : tuple of float
        (low, high) [Hz] of ``floor_rms``, ``top_rms`` and ``gap_rms_in_band``; by default
        the floor's ``valid_band_hz`` (1–80 Hz for a VC or ISO criterion).
    gap_rms : float
        rms gap displacement [m] over ``gap_band_hz``: the number the verdict uses.
    gap_band_hz : tuple of float
        (low, high) [Hz] of ``gap_rms``: the whole grid.
    gap_rms_in_band : float
        rms gap displacement [m] over ``rms_band_hz`` only.
    floor_valid_band_hz : tuple of float
        (low, high) [Hz] where the floor spectrum is data or a criterion's definition;
        outside it the floor is an extrapolation.
    gap_extrapolated_fraction : float
        Fraction [-] of the gap variance (gap_rms²) from frequencies outside
        ``floor_valid_band_hz``, i.e. resting on the extrapolated floor.
    target_m : float
        Gap-noise target [m].
    margin_db : float
        20·log10(target/gap_rms) [dB]; ≥ 0 passes.
    passes : bool
        gap_rms ≤ target_m.
    head_f0_hz, head_q : float
        The head model used.
    floor_label : str
        The floor spectrum's label (plain text).
    integration : str
        The integration rule (for reports).
    """

    freq_hz: np.ndarray
    floor_psd: np.ndarray
    top_psd: np.ndarray
    gap_psd: np.ndarray
    stack_transmissibility: np.ndarray
    head_transfer: np.ndarray
    cumulative_gap_rms: np.ndarray
    floor_rms: float
    top_rms: float
    gap_rms: float
    target_m: float
    margin_db: float
    passes: bool
    head_f0_hz: float
    head_q: float
    floor_label: str
    rms_band_hz: tuple[float, float]
    gap_band_hz: tuple[float, float]
    gap_rms_in_band: float
    floor_valid_band_hz: tuple[float, float]
    gap_extrapolated_fraction: float
    integration: str = (
        "exact power law per segment (trapezoid where a PSD is 0) on a 400-per-decade grid "
        "refined around every mode; low to high"
    )

    @property
    def dominant_frequency_hz(self) -> float:
        """Frequency [Hz] where the gap PSD per log-frequency, f·S_gap, is largest."""
        return float(self.freq_hz[np.argmax(self.freq_hz * self.gap_psd)])


def _as_floor(floor) -> FloorSpectrum:
    if isinstance(floor, FloorSpectrum):
        return floor
    if isinstance(floor, str):
        return criterion_spectrum(floor)
    raise StackValueError("floor", floor, "a FloorSpectrum or a criterion name such as 'VC-C'")


#: Modal refinement around each mode f_k with damping ratio ζ_k: points
#: f_k·exp(ζ_k·u_j) with u_j = sinh(s_j), s_j evenly spaced over ±asinh(U_k),
#: U_k = max(MODAL_HALF_WIDTH, MODAL_SPAN/ζ_k). In u (frequency offset in half-power
#: half-widths) the spacing is ≈ Δs ≈ 0.03 across the peak (|u| ≲ 1: about 70 points per
#: half-power bandwidth) and grows in proportion to |u| in the tails, where the resonance
#: falls as 1/u². The refinement reaches ±40ζ or ±10 % in frequency, whichever is wider;
#: beyond that the 400-per-decade grid (0.58 % steps) resolves the tail.
MODAL_HALF_WIDTH = 40.0
MODAL_SPAN = 0.1
MODAL_POINTS = 321
_ZETA_RANGE = (1e-6, 0.05)


def modal_refinement(mode_hz, damping_ratio) -> np.ndarray:
    """Extra grid points [Hz] resolving lightly damped resonances.

    Points f_k·exp(ζ_k sinh s), s evenly spaced (see :data:`MODAL_POINTS`): dense across
    each half-power bandwidth, geometric in the tails. With the budget's power-law rule the
    power within ±5ζ of a resonance is integrated to ≲ 1e-4 relative for 1e-5 ≤ ζ ≤ 0.05
    (tests/vis_core/test_budget.py checks ζ = 0.003 against 400 001-point and mpmath
    references; the previous evenly spaced ζ/4 points lost 0.28 % there).

    Parameters
    ----------
    mode_hz : array_like, shape (..., k)
        Natural frequencies [Hz].
    damping_ratio : array_like, shape (..., k)
        Modal damping ratios ζ [-] (clipped to 1e-6 … 0.05).

    Returns
    -------
    ndarray, shape (..., k·MODAL_POINTS), unsorted.
    """
    f = np.asarray(mode_hz, dtype=float)
    zeta = np.clip(np.asarray(damping_ratio, dtype=float), *_ZETA_RANGE)
    reach = np.maximum(MODAL_HALF_WIDTH, MODAL_SPAN / zeta)  # U_k, in half-widths
    s = np.linspace(-1.0, 1.0, MODAL_POINTS) * np.arcsinh(reach)[..., None]
    pts = f[..., None] * np.exp(zeta[..., None] * np.sinh(s))
    return pts.reshape(f.shape[:-1] + (-1,))


def _budget_grid(stack: Stack, floor: FloorSpectrum, band=()) -> np.ndarray:
    """Dense log grid over the floor's range, refined around every mode of the stack,
    with the floor's own points and the edges of ``band``."""
    from .modes import damped_modes

    lo, hi = floor.freq_hz[0], floor.freq_hz[-1]
    grid = default_frequency_grid(lo, hi, POINTS_PER_DECADE)
    modes = damped_modes(stack)
    extra = np.concatenate([modal_refinement(modes.natural_frequencies_hz, modes.damping_ratios), band])
    extra = extra[(extra > lo) & (extra < hi)]
    return np.unique(np.concatenate([grid, extra, floor.freq_hz]))


def _warn_if_fundamental_uncovered(stack: Stack, floor: FloorSpectrum) -> None:
    """RuntimeWarning (stacklevel 3: the caller of noise_budget) when the floor spectrum does
    not reach the stack's fundamental, where most of the gap noise usually comes from."""
    from .modes import natural_frequencies

    f1 = float(natural_frequencies(stack)[0])
    lo, hi = floor.freq_hz[0], floor.freq_hz[-1]
    if not lo <= f1 <= hi:
        warnings.warn(
            f"the floor spectrum covers {number(lo, 6)}–{number(hi, 6)} Hz but the stack's fundamental is at {number(f1)} Hz; "
            "floor motion outside the spectrum is taken as zero, so the gap noise may be underestimated",
            RuntimeWarning,
            stacklevel=3,
        )


def noise_budget(
    stack: Stack,
    floor="VC-C",
    head_f0_hz: float = PAPER_HEAD_F0_HZ,
    head_q: float = DEFAULT_HEAD_Q,
    target_m: float = DEFAULT_TARGET_M,
    freq_hz=None,
    rms_band_hz=None,
) -> NoiseBudget:
    """Floor → stack top → gap displacement spectra, cumulative gap rms and verdict.

    Parameters
    ----------
    stack : Stack
        The isolation stack; the head sits on its top stage.
    floor : FloorSpectrum or str
        Floor displacement spectrum, or a criterion name (``"VC-C"``: see
        :data:`vis_core.floor.FLOOR_CRITERIA`; band velocity held constant outside its band).
    head_f0_hz : float
        Head resonance f0 [Hz]; default 8 kHz (the paper's requirement).
    head_q : float
        Head quality factor [-]; default 10.
    target_m : float
        Gap rms target [m]; default 1 pm.
    freq_hz : array_like, optional
        Grid [Hz], strictly increasing. Default: 400 points per decade over the floor
        spectrum's range, refined around each mode (:func:`modal_refinement`), with the
        edges of ``rms_band_hz``. The floor is interpolated log–log and taken as zero
        outside its own range.
    rms_band_hz : (float, float), optional
        Band [Hz] of the floor and stack-top rms; default the floor's ``valid_band_hz``.

    Returns
    -------
    NoiseBudget
    """
    stack = _check_stack(stack)
    floor = _as_floor(floor)
    f0 = _v.positive_scalar("head_f0_hz", head_f0_hz)
    q = _v.positive_scalar("head_q", head_q)
    target = _v.positive_scalar("target_m", target_m)
    band = floor.valid_band_hz if rms_band_hz is None else _band("rms_band_hz", rms_band_hz)
    if freq_hz is None:
        f = _budget_grid(stack, floor, band)
    else:
        f = _v.frequencies("freq_hz", freq_hz)
        if f.size < 2 or np.any(np.diff(f) <= 0):
            raise StackValueError("freq_hz", freq_hz, "at least 2 frequencies in strictly increasing order")
    _warn_if_fundamental_uncovered(stack, floor)
    s_floor = floor.resample(f, outside="zero")
    t = frequency_response(stack, f, -1).complex_response[0]
    h = head_transfer(f, f0, q)
    with np.errstate(under="ignore"):
        s_top = np.abs(t) ** 2 * s_floor
        s_gap = np.abs(h) ** 2 * s_top
    cum = cumulative_rms(f, s_gap)
    gap_rms = float(cum[-1])
    valid = floor.valid_band_hz
    gap_power = gap_rms**2
    in_valid = float(band_power(f, s_gap, valid))
    extrapolated = max(0.0, 1.0 - in_valid / gap_power) if gap_power > 0 else 0.0
    return NoiseBudget(
        freq_hz=f,
        floor_psd=s_floor,
        top_psd=s_top,
        gap_psd=s_gap,
        stack_transmissibility=t,
        head_transfer=h,
        cumulative_gap_rms=cum,
        floor_rms=float(band_rms(f, s_floor, band)),
        top_rms=float(band_rms(f, s_top, band)),
        gap_rms=gap_rms,
        target_m=target,
        margin_db=float(margin_db(gap_rms, target)),
        passes=bool(gap_rms <= target),
        head_f0_hz=f0,
        head_q=q,
        floor_label=floor.label,
        rms_band_hz=(float(band[0]), float(band[1])),
        gap_band_hz=(float(f[0]), float(f[-1])),
        gap_rms_in_band=float(band_rms(f, s_gap, band)),
        floor_valid_band_hz=(float(valid[0]), float(valid[1])),
        gap_extrapolated_fraction=float(extrapolated),
    )


def gap_rms_vs_head_resonance(
    stack: Stack, floor, head_f0_hz, head_q: float = DEFAULT_HEAD_Q, freq_hz=None
) -> np.ndarray:
    """Gap rms [m] for each of several head resonances, in one vectorised evaluation.

    Parameters
    ----------
    head_f0_hz : array_like, shape (k,)
        Head resonances [Hz], > 0.
    Other parameters as :func:`noise_budget`.

    Returns
    -------
    ndarray, shape (k,) — gap rms [m].
    """
    base = noise_budget(stack, floor, PAPER_HEAD_F0_HZ, head_q, DEFAULT_TARGET_M, freq_hz)
    f0 = _v.frequencies("head_f0_hz", head_f0_hz)
    return _gap_rms_for_f0(base.freq_hz, base.top_psd, f0, base.head_q)


def _gap_rms_for_f0(freq_hz: np.ndarray, top_psd: np.ndarray, f0: np.ndarray, q: float) -> np.ndarray:
    _v.check_grid_size("head_f0_hz × freq_hz", f0.size * freq_hz.size)
    with np.errstate(under="ignore"):
        h2 = gain_squared(freq_hz[None, :] / f0[:, None], q)
        return np.asarray(band_rms(freq_hz, h2 * top_psd[None, :]))


@dataclass(frozen=True)
class FloorHeadRequirement:
    """Lowest head resonance that keeps the broadband gap rms under the target.

    Attributes
    ----------
    f0_min_hz : float
        Lowest f0 [Hz] (on the stiff branch: every f0 above it passes, checked on the
        scan grid); 0.0 when even the softest head scanned passes; inf if none does.
    head_q : float
    target_m : float
    floor_label : str
    gap_rms_at_paper_f0_m : float
        Gap rms [m] with the paper's 8 kHz head, for comparison.
    gap_band_hz : tuple of float
        (low, high) [Hz] of every gap rms here: the budget's whole grid (as
        :attr:`NoiseBudget.gap_band_hz`).
    """

    f0_min_hz: float
    head_q: float
    target_m: float
    floor_label: str
    gap_rms_at_paper_f0_m: float
    gap_band_hz: tuple[float, float] = (float("nan"), float("nan"))


def minimum_head_resonance_for_floor(
    stack: Stack,
    floor="VC-C",
    head_q: float = DEFAULT_HEAD_Q,
    target_m: float = DEFAULT_TARGET_M,
    f0_range_hz=(1.0, 1e7),
) -> FloorHeadRequirement:
    """Lowest head resonance f0 [Hz] such that the gap rms stays ≤ target for all f0 above it.

    A vectorised scan (64 points per decade over ``f0_range_hz``) brackets the last
    crossing; Brent's method (scipy.optimize.brentq) refines it in log f0.
    """
    stack = _check_stack(stack)
    floor = _as_floor(floor)
    target = _v.positive_scalar("target_m", target_m)
    lo, hi = (_v.positive_scalar("f0_range_hz", x) for x in f0_range_hz)
    if hi <= lo:
        raise StackValueError("f0_range_hz", f0_range_hz, "(low, high) with high > low [Hz]")
    base = noise_budget(stack, floor, PAPER_HEAD_F0_HZ, head_q, target)
    scan = np.geomspace(lo, hi, int(np.ceil(np.log10(hi / lo) * 64)) + 1)
    rms = _gap_rms_for_f0(base.freq_hz, base.top_psd, scan, base.head_q)
    bad = np.nonzero(rms > target)[0]
    if bad.size == 0:
        f0_min = 0.0
    elif bad[-1] == scan.size - 1:
        f0_min = float("inf")
    else:
        i = bad[-1]

        def g(log_f0):
            return float(_gap_rms_for_f0(base.freq_hz, base.top_psd, np.array([10.0**log_f0]), base.head_q)[0]) - target

        f0_min = float(10.0 ** optimize.brentq(g, np.log10(scan[i]), np.log10(scan[i + 1]), xtol=_BRENT_XTOL))
    return FloorHeadRequirement(
        f0_min_hz=f0_min,
        head_q=base.head_q,
        target_m=target,
        floor_label=base.floor_label,
        gap_rms_at_paper_f0_m=base.gap_rms,
        gap_band_hz=base.gap_band_hz,
    )


# -- sinusoids: the paper's question --------------------------------------------------
@dataclass(frozen=True)
class SinusoidGapResponse:
    """Amplitudes for a sinusoidal floor perturbation (arrays broadcast over the inputs).

    Attributes
    ----------
    perturbation_hz : float or ndarray
        Frequency of the floor sinusoid [Hz].
    floor_amplitude_m : float
        Floor amplitude [m].
    stack_db : float or ndarray
        20·log10|T| [dB] of the top stage at the perturbation frequency.
    top_amplitude_m : float or ndarray
        Top-plate amplitude [m].
    head_gain : float or ndarray
        |H| [-] of the head at the perturbation frequency.
    gap_amplitude_m : float or ndarray
        Gap amplitude [m] = |H|·|T|·floor amplitude.
    head_f0_hz, head_q : float
    """

    perturbation_hz: float | np.ndarray
    floor_amplitude_m: float
    stack_db: float | np.ndarray
    top_amplitude_m: float | np.ndarray
    head_gain: float | np.ndarray
    gap_amplitude_m: float | np.ndarray
    head_f0_hz: float
    head_q: float


def _unwrap0(a: np.ndarray, shape):
    a = np.asarray(a).reshape(shape)
    return float(a) if a.ndim == 0 else a


def _top_amplitude(stack: Stack, perturbation_hz, floor_amplitude_m):
    fp = np.asarray(perturbation_hz, dtype=float)
    flat = _v.frequencies("perturbation_hz", fp.ravel())
    y0 = _v.positive_scalar("floor_amplitude_m", floor_amplitude_m)
    db = frequency_response(stack, flat, -1).magnitude_db[0]
    top = y0 * 10.0 ** (db / 20.0)
    return fp.shape, flat, y0, db, top


def sinusoid_gap_response(
    stack: Stack,
    perturbation_hz=PAPER_PERTURBATION_HZ,
    floor_amplitude_m: float = PAPER_FLOOR_AMPLITUDE_M,
    head_f0_hz: float = PAPER_HEAD_F0_HZ,
    head_q: float = DEFAULT_HEAD_Q,
) -> SinusoidGapResponse:
    """Gap amplitude for a sinusoidal floor motion: |H(f)|·|T(f)|·Y0.

    Parameters
    ----------
    stack : Stack
    perturbation_hz : float or array_like
        Floor sinusoid frequency [Hz]; default the paper's 800 Hz.
    floor_amplitude_m : float
        Floor amplitude Y0 [m]; default the paper's 1 µm.
    head_f0_hz, head_q : float
        Head resonance [Hz] and quality factor [-]; default 8 kHz, Q = 10.
    """
    stack = _check_stack(stack)
    shape, flat, y0, db, top = _top_amplitude(stack, perturbation_hz, floor_amplitude_m)
    f0 = _v.positive_scalar("head_f0_hz", head_f0_hz)
    q = _v.positive_scalar("head_q", head_q)
    gain = np.abs(head_transfer(flat, f0, q))
    return SinusoidGapResponse(
        perturbation_hz=_unwrap0(flat, shape),
        floor_amplitude_m=y0,
        stack_db=_unwrap0(db, shape),
        top_amplitude_m=_unwrap0(top, shape),
        head_gain=_unwrap0(gain, shape),
        gap_amplitude_m=_unwrap0(gain * top, shape),
        head_f0_hz=f0,
        head_q=q,
    )


def _head_gain_from_r(r, q):
    return np.sqrt(gain_squared(r, q))


def head_peak_ratio(q: float) -> float:
    """r = f/f0 where |H| peaks: √(2/(2 − 1/Q²)) for Q > 1/√2, else inf (|H| rises monotonically to 1)."""
    q = _v.positive_scalar("q", q)
    denom = 2.0 - 1.0 / (q * q)
    return float(np.sqrt(2.0 / denom)) if denom > 0 else float("inf")


def _lowest_f0_for_gain(perturbation_hz: float, allowed_gain: float, q: float) -> float:
    """Lowest f0 with |H(f_p; f0, Q)| ≤ allowed_gain for every higher f0 (stiff branch)."""
    r_pk = head_peak_ratio(q)
    peak = _head_gain_from_r(r_pk, q) if np.isfinite(r_pk) else 1.0
    if allowed_gain >= peak:
        return 0.0  # even a head resonating at f_p keeps the gap under the target
    # |H| rises monotonically from 0 (r → 0) to its peak (r = r_pk, or 1 as r → ∞):
    # find r1 with |H(r1)| = allowed_gain on that branch; f0_min = f_p / r1.
    hi = np.log10(r_pk) if np.isfinite(r_pk) else 12.0
    lo = min(-12.0, hi - 1.0)

    def g(log_r):
        return float(np.log(_head_gain_from_r(10.0**log_r, q) / allowed_gain))

    log_r1 = optimize.brentq(g, lo, hi, xtol=_BRENT_XTOL)
    return float(perturbation_hz / 10.0**log_r1)


@dataclass(frozen=True)
class HeadRequirement:
    """Lowest head resonance keeping the gap amplitude of a floor sinusoid under a target.

    Attributes
    ----------
    perturbation_hz : float or ndarray
        Floor sinusoid frequency [Hz].
    floor_amplitude_m, target_m : float
        Floor amplitude and gap target [m].
    head_q : float
        Head quality factor assumed [-].
    top_amplitude_m : float or ndarray
        Top-plate amplitude [m] the stack leaves.
    allowed_head_gain : float or ndarray
        target/top amplitude: the largest |H| allowed [-].
    f0_min_hz : float or ndarray
        Lowest f0 [Hz] such that every stiffer head keeps the gap ≤ target; 0.0 where the
        stack alone is so quiet that even a head resonating at the perturbation passes.
    """

    perturbation_hz: float | np.ndarray
    floor_amplitude_m: float
    target_m: float
    head_q: float
    top_amplitude_m: float | np.ndarray
    allowed_head_gain: float | np.ndarray
    f0_min_hz: float | np.ndarray


def minimum_head_resonance(
    stack: Stack,
    perturbation_hz=PAPER_PERTURBATION_HZ,
    floor_amplitude_m: float = PAPER_FLOOR_AMPLITUDE_M,
    target_m: float = DEFAULT_TARGET_M,
    head_q: float = DEFAULT_HEAD_Q,
) -> HeadRequirement:
    """Lowest head resonance f0 [Hz] keeping |H|·|T|·Y0 ≤ target for a floor sinusoid.

    The stack's response is evaluated once for all perturbation frequencies; for each,
    Brent's method solves |H(f_p; f0, Q)| = target/(|T|·Y0) on the stiff branch of the
    head (r = f_p/f0 below the peak of |H|, where |H| grows monotonically with r).

    Parameters
    ----------
    stack : Stack
    perturbation_hz : float or array_like
        Floor sinusoid frequency [Hz]; default 800 Hz.
    floor_amplitude_m : float
        Floor amplitude [m]; default 1 µm.
    target_m : float
        Largest allowed gap amplitude [m]; default 1 pm.
    head_q : float
        Head quality factor [-]; default 10.
    """
    stack = _check_stack(stack)
    shape, flat, y0, _db, top = _top_amplitude(stack, perturbation_hz, floor_amplitude_m)
    target = _v.positive_scalar("target_m", target_m)
    q = _v.positive_scalar("head_q", head_q)
    with np.errstate(divide="ignore"):
        allowed = target / top
    f0 = np.array([_lowest_f0_for_gain(fp, a, q) for fp, a in zip(flat, allowed)])
    return HeadRequirement(
        perturbation_hz=_unwrap0(flat, shape),
        floor_amplitude_m=y0,
        target_m=target,
        head_q=q,
        top_amplitude_m=_unwrap0(top, shape),
        allowed_head_gain=_unwrap0(allowed, shape),
        f0_min_hz=_unwrap0(f0, shape),
    )


@dataclass(frozen=True)
class Fig6Answer:
    """The paper's Fig. 6 question answered with the head model.

    Attributes
    ----------
    stack_db_at_perturbation : float
        20·log10|T(800 Hz)| [dB] of the Fig. 6 stack (paper: "−120 dB at 800 Hz").
    paper_head : SinusoidGapResponse
        Gap motion with the paper's 8 kHz head.
    requirement : HeadRequirement
        Lowest head resonance keeping the gap ≤ 1 pm.
    margin_db_paper_head : float
        20·log10(target/gap) [dB] with the 8 kHz head.
    """

    stack_db_at_perturbation: float
    paper_head: SinusoidGapResponse
    requirement: HeadRequirement
    margin_db_paper_head: float


def fig6_head_question(
    head_q: float = DEFAULT_HEAD_Q,
    head_f0_hz: float = PAPER_HEAD_F0_HZ,
    perturbation_hz: float = PAPER_PERTURBATION_HZ,
    floor_amplitude_m: float = PAPER_FLOOR_AMPLITUDE_M,
    target_m: float = DEFAULT_TARGET_M,
) -> Fig6Answer:
    """Fig. 6 of Oliva et al. 1992: gap motion for 1 µm at 800 Hz, and the lowest head f0.

    Uses :func:`fig6_stack`, the head of :func:`vis_core.head.head_transfer` with
    ``head_q`` (default 10; below resonance the answer depends on Q only through r²/Q²).
    """
    stack = fig6_stack()
    resp = sinusoid_gap_response(stack, perturbation_hz, floor_amplitude_m, head_f0_hz, head_q)
    req = minimum_head_resonance(stack, perturbation_hz, floor_amplitude_m, target_m, head_q)
    return Fig6Answer(
        stack_db_at_perturbation=float(resp.stack_db),
        paper_head=resp,
        requirement=req,
        margin_db_paper_head=float(margin_db(resp.gap_amplitude_m, target_m)),
    )
