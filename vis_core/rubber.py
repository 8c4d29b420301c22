"""Rubber elements: the paper's measurement formulas and measured materials.

Oliva et al. 1992, Sec. II: K from Hooke's law K = F/δ; C from a decaying oscillation,
C = −(2M/t)·ln(X/X0) (the envelope of a viscously damped oscillator of mass M decays
as X0·e^{−(C/2M)t}). Measured toroidal viton: K = 8.12e4 N/m, C = 3.5 N·s/m.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, signal, stats

from . import validation as _v
from .errors import StackValueError
from .wording import count, number


@dataclass(frozen=True)
class Rubber:
    """One rubber element: its constants and where they come from.

    The one type for an element's constants: :data:`MATERIALS`, the design search
    (``vis_core.RubberProperties`` is this class) and the command line use it. The
    constants are validated; equality and hashing compare them only, not the texts.

    Parameters
    ----------
    stiffness : float
        Spring constant K [N/m], > 0.
    damping : float
        Viscous damping C [N·s/m], ≥ 0 (the paper's model).
    loss_factor : float
        Loss factor η [-], ≥ 0 (hysteretic damping, stiffness K(1 + jη)).
    name, source, notes : str
        What the element is, where the numbers come from, and remarks.

    Examples
    --------
    >>> from vis_core import Rubber
    >>> Rubber(8.12e4, 3.5) == Rubber(stiffness=8.12e4, damping=3.5, name="viton ring")
    True
    """

    stiffness: float
    damping: float = 0.0
    loss_factor: float = 0.0
    name: str = field(default="", compare=False)
    source: str = field(default="", compare=False)
    notes: str = field(default="", compare=False)

    def __post_init__(self):
        object.__setattr__(self, "stiffness", _v.stiffness_scalar("stiffness", self.stiffness))
        object.__setattr__(self, "damping", _v.damping_scalar("damping", self.damping))
        object.__setattr__(self, "loss_factor", _v.loss_factor_scalar("loss_factor", self.loss_factor))


MATERIALS: dict[str, Rubber] = {
    "viton_toroidal_oliva1992": Rubber(
        name="Toroidal viton ring, 3.6 mm OD, 1.3 mm cross-section",
        stiffness=8.12e4,
        damping=3.5,
        loss_factor=0.0,
        source="Oliva et al., Rev. Sci. Instrum. 63, 3326 (1992), Sec. II: average measured values",
        notes="K from Hooke's law with loads up to 12 N; C from C = −(2M/t) ln(X/X0). "
        "Static stiffness: the dynamic stiffness of elastomers can be several times higher.",
    ),
    "viton_ligo_hysteretic": Rubber(
        name="Viton, hysteretic model (Q ≈ 3.3)",
        stiffness=8.12e4,
        damping=0.0,
        loss_factor=0.3,
        source="assumed: a loss factor of the order used for viton in passive isolation stacks "
        "(e.g. LIGO's, Giaime et al., Rev. Sci. Instrum. 67, 208 (1996)); K from Oliva et al. 1992. "
        "An illustration for comparing damping models, not a measurement (docs/MODEL.md)",
        notes="Loss factor η = 1/Q; use to compare hysteretic and viscous damping of the same ring.",
    ),
}


@dataclass(frozen=True)
class StiffnessFit:
    """Hooke's-law fit F = K·(δ − δ0) of force–deflection pairs.

    Attributes
    ----------
    stiffness, stderr : float
        K [N/m] and its standard error [N/m].
    offset_m : float
        δ0 [m], the deflection at zero force (e.g. seating of the ring); 0 through the origin.
    r_squared : float
        Squared correlation of force and deflection [-].
    n_points : int
        Load–deflection pairs.
    noisy : {"deflection", "force", "both"}
        Which measurement the fit took as the noisy one.
    regression : str
        The regression that was used, in words (for reports).
    """

    stiffness: float
    stderr: float
    offset_m: float
    r_squared: float
    n_points: int
    noisy: str = "deflection"
    regression: str = ""


NOISY_CHOICES = ("deflection", "force", "both")


def _ols(x: np.ndarray, y: np.ndarray, through_origin: bool) -> tuple[float, float, float]:
    """Least squares y = intercept + slope·x: (slope, its standard error, intercept)."""
    if through_origin:
        slope = float(np.dot(x, y) / np.dot(x, x))
        resid = y - slope * x
        stderr = float(np.sqrt(np.dot(resid, resid) / (x.size - 1) / np.dot(x, x)))
        return slope, stderr, 0.0
    res = stats.linregress(x, y)
    return float(res.slope), float(res.stderr), float(res.intercept)


def _deming_slope(x: np.ndarray, y: np.ndarray, ratio: float, through_origin: bool) -> float:
    """Errors-in-variables slope of y on x for a known error-variance ratio λ = σ_y²/σ_x²
    (Deming regression: the maximum-likelihood line for normal errors in both)."""
    if through_origin:
        sxx, syy, sxy = np.dot(x, x), np.dot(y, y), np.dot(x, y)
    else:
        dx, dy = x - x.mean(), y - y.mean()
        sxx, syy, sxy = np.dot(dx, dx), np.dot(dy, dy), np.dot(dx, dy)
    d = syy - ratio * sxx
    return float((d + np.sqrt(d * d + 4 * ratio * sxy * sxy)) / (2 * sxy))


def stiffness_from_load_deflection(
    force_n,
    deflection_m,
    *,
    through_origin: bool = False,
    noisy: str = "deflection",
    force_sigma_n: float | None = None,
    deflection_sigma_m: float | None = None,
) -> StiffnessFit:
    """Spring constant K [N/m] from loads F [N] and deflections δ [m] (Hooke's law, K = F/δ).

    Least squares over all loads, regressing the *noisy* quantity on the exact one, since
    regressing on a noisy regressor biases the slope towards zero (regression dilution):
    with δ noisy, F on δ gives K·var(δ)/(var(δ) + σ_δ²), too low.

    * ``noisy="deflection"`` (default; dead weights or a load cell are exact, the deflection
      gauge is what scatters): δ = δ0 + F/K by least squares, K = 1/slope, its standard error
      by the delta method.
    * ``noisy="force"``: F = K(δ − δ0) by least squares.
    * ``noisy="both"``: errors in both (Deming regression) with the given standard
      deviations ``force_sigma_n`` [N] and ``deflection_sigma_m`` [m]; standard error by the
      jackknife.

    With ``through_origin=True`` the line is forced through (0, 0), the paper's K = F/δ
    (Oliva et al. 1992, Sec. II); by default an offset δ0 is fitted so that a seating
    deflection does not bias K. Needs ≥ 3 points (≥ 2 through the origin).
    """
    f = _v.as_float_array("force_n", force_n, ndim=1)
    d = _v.as_float_array("deflection_m", deflection_m, ndim=1)
    if f.size != d.size:
        raise StackValueError("deflection_m", deflection_m, f"as many values as force_n ({f.size})")
    if noisy not in NOISY_CHOICES:
        raise StackValueError("noisy", noisy, f"one of {NOISY_CHOICES}")
    need = 2 if through_origin else 3
    if f.size < need:
        raise StackValueError("force_n", force_n, f"at least {need} load–deflection pairs")
    if np.ptp(d) == 0:
        raise StackValueError("deflection_m", deflection_m, "deflections that differ between loads")
    if np.ptp(f) == 0:
        raise StackValueError("force_n", force_n, "loads that differ")
    origin = "through the origin" if through_origin else "with an offset"
    if noisy == "deflection":
        slope, se, intercept = _ols(f, d, through_origin)
        if slope <= 0:
            raise StackValueError("force_n", force_n, "loads that grow with deflection (the fit gave K ≤ 0)")
        k, stderr, offset = 1.0 / slope, se / slope**2, intercept
        how = f"deflection on force, K = 1/slope, {origin} (deflection taken as the noisy measurement)"
    elif noisy == "force":
        k, stderr, intercept = _ols(d, f, through_origin)
        offset = -intercept / k if k != 0 else 0.0
        how = f"force on deflection, K = slope, {origin} (force taken as the noisy measurement)"
    else:
        if force_sigma_n is None or deflection_sigma_m is None:
            raise StackValueError("noisy", noisy, "force_sigma_n and deflection_sigma_m with noisy='both'")
        sf = _v.positive_scalar("force_sigma_n", force_sigma_n)
        sd = _v.positive_scalar("deflection_sigma_m", deflection_sigma_m)
        ratio = (sf / sd) ** 2
        k = _deming_slope(d, f, ratio, through_origin)
        jack = np.array([_deming_slope(np.delete(d, i), np.delete(f, i), ratio, through_origin) for i in range(f.size)])
        stderr = float(np.sqrt((f.size - 1) / f.size * np.sum((jack - jack.mean()) ** 2)))
        offset = 0.0 if through_origin else float(d.mean() - f.mean() / k)
        how = (
            f"errors in both (Deming regression, σ_F = {number(sf, 6)} N, σ_δ = {number(sd, 6)} m), {origin}; "
            "standard error by the jackknife"
        )
    if not k > 0:
        raise StackValueError("force_n", force_n, "loads that grow with deflection (the fit gave K ≤ 0)")
    if through_origin:
        denom = float(np.dot(f, f) * np.dot(d, d))
        r2 = float(np.dot(f, d) ** 2 / denom) if denom > 0 else 1.0
    else:
        r2 = float(np.corrcoef(f, d)[0, 1] ** 2)
    return StiffnessFit(
        stiffness=float(k),
        stderr=float(stderr),
        offset_m=float(offset),
        r_squared=r2,
        n_points=int(f.size),
        noisy=noisy,
        regression=how,
    )


def damping_from_decay(mass, time, amplitude, initial_amplitude) -> float:
    """Viscous damping C [N·s/m] from one decay: C = −(2M/t)·ln(X/X0) (Oliva et al. 1992, Sec. II).

    mass M [kg], time t [s] between the two amplitudes, amplitude X and
    initial_amplitude X0 [any common unit], X < X0.
    """
    m = _v.positive_scalar("mass", mass)
    t = _v.positive_scalar("time", time)
    x = _v.positive_scalar("amplitude", amplitude)
    x0 = _v.positive_scalar("initial_amplitude", initial_amplitude)
    if x >= x0:
        raise StackValueError("amplitude", amplitude, f"an amplitude below initial_amplitude={number(x0, 6)} (a decay)")
    return float(-(2.0 * m / t) * np.log(x / x0))


#: Largest ring-down record accepted [samples]: the fit holds a samples × 5 Jacobian
#: (1e6 samples: 40 MB), and a ring-down of a rubber mount needs far fewer.
MAX_RINGDOWN_SAMPLES = 1_000_000


@dataclass(frozen=True, eq=False)
class RingdownFit:
    """Whole-record fit of a free decay of a mass M on the rubber (viscous oscillator).

    The record is fitted by x(t) = x_off + A·e^{−στ}·cos(ω_d τ + φ), τ = t − t_first.

    Attributes
    ----------
    damping, damping_stderr : float
        C = 2Mσ [N·s/m] and its standard error.
    decay_rate, decay_rate_stderr : float
        σ [1/s] and its standard error.
    damped_frequency_hz, damped_frequency_stderr_hz : float
        f_d = ω_d/2π [Hz] and its standard error.
    damping_ratio : float
        ζ = σ/ω_n, ω_n² = ω_d² + σ² [-].
    loss_factor : float
        η ≈ 2ζ [-] (equal energy loss per cycle at resonance).
    log_decrement : float
        δ = σ/f_d [-].
    stiffness, stiffness_stderr : float
        Dynamic K = M(ω_d² + σ²) [N/m] and its standard error.
    amplitude_m, phase_rad, offset_m : float
        A [m], φ [rad] and x_off [m] of the fitted curve (:meth:`curve`).
    residual_rms_m : float
        rms of data − fit [m]: the noise the uncertainties are scaled by.
    n_samples : int
        Samples fitted.
    peak_times, peak_amplitudes : ndarray
        Times [s] and half peak-to-trough amplitudes [m] of the cycles found in the record
        (used for the start values and for drawing; not for the result).
    method : str
        The estimator, for reports.
    time_origin_s : float
        t_first [s], the origin of τ.

    Standard errors come from the Jacobian at the optimum scaled by the residual variance,
    (JᵀJ)⁻¹·s², s² = Σr²/(N − 5): right for white measurement noise; correlated noise
    (e.g. a low-passed record) makes them too small.
    """

    damping: float
    damping_stderr: float
    decay_rate: float
    damped_frequency_hz: float
    damping_ratio: float
    loss_factor: float
    log_decrement: float
    stiffness: float
    peak_times: np.ndarray
    peak_amplitudes: np.ndarray
    decay_rate_stderr: float = float("nan")
    damped_frequency_stderr_hz: float = float("nan")
    stiffness_stderr: float = float("nan")
    amplitude_m: float = float("nan")
    phase_rad: float = float("nan")
    offset_m: float = float("nan")
    residual_rms_m: float = float("nan")
    n_samples: int = 0
    method: str = "whole-record damped-sine least squares (scipy.optimize.least_squares)"

    time_origin_s: float = 0.0

    def curve(self, time_s) -> np.ndarray:
        """The fitted x(t) [m] at ``time_s`` [s] (on the record's time axis)."""
        tau = np.asarray(time_s, dtype=float) - self.time_origin_s
        wd = 2 * np.pi * self.damped_frequency_hz
        return self.offset_m + self.amplitude_m * np.exp(-self.decay_rate * tau) * np.cos(wd * tau + self.phase_rad)


def _ringdown_model(p: np.ndarray, tau: np.ndarray) -> np.ndarray:
    off, a, b, w, sigma = p
    return off + np.exp(-sigma * tau) * (a * np.cos(w * tau) + b * np.sin(w * tau))


def _ringdown_jacobian(p: np.ndarray, tau: np.ndarray) -> np.ndarray:
    _off, a, b, w, sigma = p
    e = np.exp(-sigma * tau)
    c, s = np.cos(w * tau), np.sin(w * tau)
    jac = np.empty((tau.size, 5))
    jac[:, 0] = 1.0
    jac[:, 1] = e * c
    jac[:, 2] = e * s
    jac[:, 3] = e * tau * (b * c - a * s)
    jac[:, 4] = -tau * e * (a * c + b * s)
    return jac


def _ringdown_start(t: np.ndarray, x: np.ndarray):
    """Start values: ω_d from the spectrum's peak, σ from a log-decrement fit of the cycles
    weighted by their amplitude (ln a has a scatter ∝ noise/a), and the cycles themselves."""
    xc = x - np.median(x)
    span = np.ptp(xc)
    dt = float(np.median(np.diff(t)))
    pad = 8 * xc.size
    spec = np.abs(np.fft.rfft(xc * np.hanning(xc.size), n=pad))
    freqs = np.fft.rfftfreq(pad, dt)
    i = 1 + int(np.argmax(spec[1:]))
    if 1 < i < spec.size - 1:  # parabolic interpolation of the peak (log magnitude)
        la, lb, lc = np.log(spec[i - 1 : i + 2] + 1e-300)
        denom = la - 2 * lb + lc
        shift = 0.5 * (la - lc) / denom if denom < 0 else 0.0
        f_dom = freqs[i] + float(np.clip(shift, -0.5, 0.5)) * (freqs[1] - freqs[0])
    else:
        f_dom = freqs[i]
    # the dominant period sets the minimum spacing of extrema, so noise wiggles near a
    # crest are not taken as cycles of their own
    distance = max(1, int(0.7 / (f_dom * dt)))
    maxima, _ = signal.find_peaks(xc, distance=distance, prominence=0.02 * span)
    minima, _ = signal.find_peaks(-xc, distance=distance, prominence=0.02 * span)
    cycle_t, cycle_a = [], []
    for k in maxima:
        later = minima[minima > k]
        if later.size:
            j = later[0]
            cycle_t.append(0.5 * (t[k] + t[j]))
            cycle_a.append(0.5 * (x[k] - x[j]))
    times, amps = np.asarray(cycle_t), np.asarray(cycle_a)
    if times.size < 3 or np.any(amps <= 0):
        raise StackValueError("displacement_m", "record", "a decaying oscillation with at least 3 full cycles")
    slope = np.polyfit(times, np.log(amps), 1, w=amps)[0]
    sigma0 = -float(slope)
    if not sigma0 > 0:
        raise StackValueError("displacement_m", "record", "an oscillation whose amplitude decays")
    return 2 * np.pi * f_dom, sigma0, times, amps


def fit_ringdown(time_s, displacement_m, mass_kg) -> RingdownFit:
    """Damping C, loss factor and dynamic stiffness from a free decay, fitted over the whole record.

    The record is fitted by x(t) = x_off + e^{−στ}(a cos ω_d τ + b sin ω_d τ), τ = t − t_first,
    with scipy.optimize.least_squares (Levenberg–Marquardt, analytic Jacobian), started from
    the spectrum's peak (ω_d) and an amplitude-weighted log-decrement fit of the cycles (σ).
    Every sample counts in proportion to its signal, so a record that runs on into noise
    does not bias σ (fitting ln(amplitude) of each cycle did: C came out 14–62 % low at 1 %
    noise). C = 2Mσ (the envelope X0·e^{−(C/2M)t} of Oliva et al. 1992, Sec. II).

    Parameters
    ----------
    time_s : array_like, shape (N,)
        Sample times [s], strictly increasing; 16 ≤ N ≤ :data:`MAX_RINGDOWN_SAMPLES`.
    displacement_m : array_like, shape (N,)
        Displacement [m] (any constant offset).
    mass_kg : float
        The oscillating mass M [kg].

    Returns
    -------
    RingdownFit
        With standard errors from the Jacobian (see :class:`RingdownFit`).
    """
    t = _v.as_float_array("time_s", time_s, ndim=1)
    x = _v.as_float_array("displacement_m", displacement_m, ndim=1)
    m = _v.positive_scalar("mass_kg", mass_kg)
    if t.size != x.size:
        raise StackValueError("displacement_m", count(x.size, "sample"), f"as many samples as time_s ({t.size})")
    if t.size < 16:
        raise StackValueError("time_s", time_s, "at least 16 samples of a ring-down")
    if t.size > MAX_RINGDOWN_SAMPLES:
        raise StackValueError("time_s", count(t.size, "sample"), f"at most {MAX_RINGDOWN_SAMPLES} samples")
    if np.any(np.diff(t) <= 0):
        raise StackValueError("time_s", time_s, "strictly increasing times")
    scale = float(np.ptp(x))
    if scale == 0:
        raise StackValueError("displacement_m", displacement_m, "a record that oscillates")
    w0, sigma0, times, amps = _ringdown_start(t, x)
    tau = t - t[0]
    y = x / scale  # fit in units of the record's span: residuals and parameters of order 1
    e = np.exp(-sigma0 * tau)
    basis = np.column_stack([np.ones_like(tau), e * np.cos(w0 * tau), e * np.sin(w0 * tau)])
    lin = np.linalg.lstsq(basis, y, rcond=None)[0]
    p0 = np.array([lin[0], lin[1], lin[2], w0, sigma0])
    res = optimize.least_squares(
        lambda p: _ringdown_model(p, tau) - y, p0, jac=lambda p: _ringdown_jacobian(p, tau), method="lm", x_scale="jac"
    )
    off, a, b, wd, sigma = res.x
    if not (res.success and np.all(np.isfinite(res.x))):
        raise StackValueError(
            "displacement_m", "record", "a record the damped-sine fit converges on (a single decaying mode)"
        )
    if not sigma > 0:
        raise StackValueError("displacement_m", "record", "an oscillation whose amplitude decays")
    wd = abs(wd)
    dof = t.size - 5
    s2 = float(res.fun @ res.fun) / dof
    _u, sv, vt = np.linalg.svd(res.jac, full_matrices=False)
    with np.errstate(divide="ignore"):
        cov = (vt.T / sv**2) @ vt * s2
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    wn2 = wd**2 + sigma**2
    wn = np.sqrt(wn2)
    zeta = sigma / wn
    fd = wd / (2 * np.pi)
    grad_k = m * np.array([0, 0, 0, 2 * wd, 2 * sigma])  # dK/dp, K = M(ω_d² + σ²)
    fit = RingdownFit(
        damping=float(2.0 * m * sigma),
        damping_stderr=float(2.0 * m * sd[4]),
        decay_rate=float(sigma),
        damped_frequency_hz=float(fd),
        damping_ratio=float(zeta),
        loss_factor=float(2.0 * zeta),
        log_decrement=float(sigma / fd),
        stiffness=float(m * wn2),
        peak_times=times,
        peak_amplitudes=amps,
        decay_rate_stderr=float(sd[4]),
        damped_frequency_stderr_hz=float(sd[3] / (2 * np.pi)),
        stiffness_stderr=float(np.sqrt(max(grad_k @ cov @ grad_k, 0.0))),
        amplitude_m=float(np.hypot(a, b) * scale),
        phase_rad=float(np.arctan2(-b, a)),
        offset_m=float(off * scale),
        residual_rms_m=float(np.sqrt(np.mean(res.fun**2)) * scale),
        n_samples=int(t.size),
        time_origin_s=float(t[0]),
    )
    return fit
