"""Fit the stack model to a measured transmissibility: per-element K, and C or η.

Given the design a builder assembled (plate masses known: they were weighed) and a
measured |X/Y0| (:class:`~vis_core.measured_transmissibility.MeasuredTransmissibility`),
find the element constants that explain it.

Method
------
Weighted least squares on the log magnitude (scipy.optimize.least_squares, trust-region
reflective), with residuals

    r_i = (ln|T(f_i; θ)| − ln|H_i|) / σ_i,       σ_i = √(1 − γ_i²) / (γ_i √(2 n_d)),

i.e. each point weighted by the inverse of the random error of a measured transfer
function of coherence γ_i² (Bendat and Piersol, *Random Data*, 4th ed., 2010, Eq. 9.73;
see :meth:`MeasuredTransmissibility.log_magnitude_sigma`). The parameters are the
logarithms θ = ln p of the constants (K_i [N/m], and C_i [N·s/m] or η_i [-]): they stay
positive, and a step means the same relative change for a stiff and a soft element. The
start is the current design. With ``elements="each"`` a two-parameter fit of one common
factor on every K and one on every damping constant runs first, so that the per-element
fit starts near the data even when the design is some way off.

Uncertainties
-------------
At the optimum, cov(θ) = s² (JᵀJ)⁻¹, with J the Jacobian of the weighted residuals and
s² = Σ r_i² / (N − P) the residual variance (Press et al., *Numerical Recipes*, 3rd ed.,
Sec. 15.4.2; the scale of the weights cancels, so n_d need not be known). This assumes
that the model is right for this stack, that the residuals of different frequency lines
are independent (true for the lines of an FFT analyser, not for a file interpolated onto
a finer grid), that σ_i is right up to one common factor, and that the model is close to
linear in θ over the uncertainty. The standard error of a constant p = e^θ is p·σ_θ (the
delta method); the confidence intervals are exp(θ̂ ± t σ_θ), with t Student's quantile
for N − P degrees of freedom.

Which constants a measurement determines
----------------------------------------
The top stage's |X_n/Y0| fixes the stack's complex natural frequencies and the product of
its element stiffnesses, but for n ≥ 2 several sets of per-element constants share them
exactly: a spring–mass chain is fixed by one spectrum only together with a second one
(Gladwell, *Inverse Problems in Vibration*, 2nd ed., Kluwer 2004, Ch. 4). A fit of one
top-stage measurement then returns the set it reaches from the design, with uncertainties
that are local to it. Measuring an intermediate plate as well (a list of measurements, one
per stage, fitted together) removes the ambiguity; so does ``elements="shared"`` when the
pieces are alike.

Viscous or hysteretic?
----------------------
Both damping models have the same number of parameters, so they are compared by
Akaike's information criterion on the weighted residual, AIC = N ln(RSS/N) + 2P
(Akaike, IEEE Trans. Autom. Control 19, 716, 1974; Burnham and Anderson, *Model Selection
and Multimodel Inference*, 2nd ed., Springer 2002, Sec. 2.2): the lower one is chosen;
with ΔAIC ≤ 2 the data do not tell them apart (Burnham and Anderson, Sec. 2.6), which
the result says. BIC = N ln(RSS/N) + P ln N is reported beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

from . import validation as _v
from ._batch import element_stiffness, top_log10_magnitude
from .constants import FIT_CONFIDENCE_LEVEL, TWO_PI
from .errors import StackValueError
from .measured_transmissibility import MeasuredTransmissibility
from .stack import Stack
from .transmissibility import _check_stack, frequency_response, stage_index
from .wording import number

DAMPING_MODELS = ("viscous", "hysteretic")
_LN10 = np.log(10.0)

#: Lines of lower coherence γ² are left out of a fit (see fit_transmissibility).
DEFAULT_MIN_COHERENCE = 0.5

#: ΔAIC at or below which two models have "substantial support" both (Burnham and Anderson 2002, Sec. 2.6).
AIC_INDISTINGUISHABLE = 2.0

#: Relative step of the central-difference Jacobian in θ = ln p. Truncation error ~ h² ≈ 1e-10
#: of the second derivative; rounding ~ 1e-16·|ln T| / h ≈ 3e-9 at −300 dB: both negligible.
_JAC_STEP = 1e-5

#: Search bounds of the constants [SI]: from far below any rubber to the solver's limits.
_BOUNDS = {
    "stiffness": (1e-3, _v.MAX_STIFFNESS_N_PER_M),
    "damping": (1e-9, _v.MAX_DAMPING_NS_PER_M),
    "loss_factor": (1e-8, _v.MAX_LOSS_FACTOR),
}
_UNITS = {"stiffness": "N/m", "damping": "N·s/m", "loss_factor": "-"}
_SYMBOL = {"stiffness": "K", "damping": "C", "loss_factor": "eta"}


@dataclass(frozen=True)
class FitParameter:
    """One fitted constant: ``name`` (e.g. ``"K2"`` or ``"C"``), what it is (``kind``:
    stiffness, damping or loss_factor), the 0-based ``elements`` it sets and its ``unit``."""

    name: str
    kind: str
    elements: tuple
    unit: str


def stack_parameters(stack: Stack, damping_model: str, elements: str = "each") -> tuple[FitParameter, ...]:
    """The named parameters of a stack fit: K1..Kn and C1..Cn (or eta1..etan), or K, C (eta) shared."""
    if damping_model not in DAMPING_MODELS:
        raise StackValueError("damping", damping_model, f"one of {DAMPING_MODELS} (or 'auto' in fit_transmissibility)")
    if elements not in ("each", "shared"):
        raise StackValueError("elements", elements, "'each' (per-element constants) or 'shared' (one K and one C or η)")
    kinds = ("stiffness", "damping" if damping_model == "viscous" else "loss_factor")
    n = stack.n
    if elements == "shared":
        return tuple(FitParameter(_SYMBOL[k], k, tuple(range(n)), _UNITS[k]) for k in kinds)
    return tuple(FitParameter(f"{_SYMBOL[k]}{i + 1}", k, (i,), _UNITS[k]) for k in kinds for i in range(n))


def _element_arrays(base: dict, params: tuple[FitParameter, ...], values: np.ndarray) -> dict:
    """K, C, η arrays of shape (..., n) with the parameters' values (..., P) put in place."""
    lead = values.shape[:-1]
    out = {kind: np.broadcast_to(arr, lead + arr.shape).copy() for kind, arr in base.items()}
    for j, p in enumerate(params):
        out[p.kind][..., list(p.elements)] = values[..., j : j + 1]
    return out


def _start_values(stack: Stack, params, damping_model: str) -> np.ndarray:
    """Start from the design; a damping the design does not have is taken as equivalent at
    its fundamental (ωC = Kη at ω_1, as in vis_core.damping_models)."""
    from .modes import natural_frequencies

    w1 = TWO_PI * float(natural_frequencies(stack)[0])
    k, c, eta = stack.stiffnesses, stack.dampings, stack.loss_factors
    if damping_model == "viscous":
        damp = np.where(c > 0, c, eta * k / w1)
        damp = np.where(damp > 0, damp, 0.02 * k / w1)  # undamped design: ζ ≈ 1 % at ω_1
    else:
        damp = np.where(eta > 0, eta, c * w1 / k)
        damp = np.where(damp > 0, damp, 0.02)
    values = []
    for p in params:
        arr = k if p.kind == "stiffness" else damp
        values.append(float(np.exp(np.mean(np.log(arr[list(p.elements)])))))
    return np.clip(np.array(values), [_BOUNDS[p.kind][0] for p in params], [_BOUNDS[p.kind][1] for p in params])


@dataclass(frozen=True, eq=False)
class DampingSelection:
    """Viscous against hysteretic damping, by AIC on the same weighted residuals.

    Attributes
    ----------
    criterion : str
        "AIC" (Akaike 1974): the lower wins.
    aic, bic, rss : dict
        Per model ("viscous", "hysteretic").
    delta_aic : float
        AIC of the other model minus AIC of the chosen one (≥ 0).
    akaike_weights : dict
        exp(−Δ_m/2)/Σ exp(−Δ/2): the relative support of each model (Burnham and Anderson 2002).
    chosen : str
    distinguishable : bool
        ΔAIC > 2: the data prefer the chosen model; otherwise both are supported.
    """

    criterion: str
    aic: dict
    bic: dict
    rss: dict
    delta_aic: float
    akaike_weights: dict
    chosen: str
    distinguishable: bool


@dataclass(frozen=True, eq=False)
class TransmissibilityFit:
    """The stack model fitted to a measured transmissibility (see the module docstring).

    Attributes
    ----------
    damping_model : str
        "viscous" (C_i fitted, η_i = 0) or "hysteretic" (η_i fitted, C_i = 0).
    parameters : tuple of FitParameter
        What was fitted, by name (``parameter_names``) and unit.
    values : ndarray, shape (P,)
        Fitted constants [N/m, N·s/m or -].
    stderr : ndarray, shape (P,)
        Standard errors [same units] (delta method: p·σ_θ); inf where not identifiable.
    relative_stderr : ndarray, shape (P,)
        σ_θ = σ(ln p) [-], about the relative uncertainty.
    covariance_log : ndarray, shape (P, P)
        Covariance of θ = ln p.
    correlation : ndarray, shape (P, P)
    start_values : ndarray, shape (P,)
        Where the fit started (from the design).
    design : Stack
        The design the fit started from (masses and the constants not fitted).
    stage : tuple of int
        The stages measured (0-based), one per measurement.
    point_stage : ndarray of int, shape (N,)
        The stage of each point (the points of all measurements, one after the other).
    freq_hz : ndarray, shape (N,)
        The frequencies used (in the band, with a coherence ≥ ``min_coherence``) [Hz].
    measured_db, model_db, residual_db : ndarray, shape (N,)
        Measured and fitted 20·log10|X/Y0| and measured − model [dB].
    sigma_db : ndarray, shape (N,)
        Each point's standard error implied by the fit, s·σ_i·20/ln 10 [dB]: the band to draw
        around the residual.
    normalised_residual : ndarray, shape (N,)
        residual / sigma [-]: ≈ N(0, 1) when the model and the error model are right.
    n_points : int
    dof : int
        N − P.
    rss : float
        Σ r_i² of the weighted residuals at the optimum.
    residual_variance : float
        s² = rss / dof.
    reduced_chi_square : float
        rss/dof with σ_i from the file's number of averages: ≈ 1 when the error model is
        right in absolute terms; NaN when the number of averages is not known.
    aic, bic : float
    identifiable : bool
        Whether JᵀJ has full rank (otherwise some combination of constants is not
        determined by this measurement, and its stderr is inf).
    success : bool
    message : str
    nfev : int
    selection : DampingSelection or None
        With ``damping="auto"``: the comparison that chose this model.
    alternative : TransmissibilityFit or None
        With ``damping="auto"``: the other model's fit.
    band_hz : tuple of float
        The frequency band fitted [Hz].
    assumptions : str
    """

    damping_model: str
    parameters: tuple
    values: np.ndarray
    stderr: np.ndarray
    relative_stderr: np.ndarray
    covariance_log: np.ndarray
    correlation: np.ndarray
    start_values: np.ndarray
    design: Stack
    stage: tuple
    point_stage: np.ndarray
    freq_hz: np.ndarray
    measured_db: np.ndarray
    model_db: np.ndarray
    residual_db: np.ndarray
    sigma_db: np.ndarray
    normalised_residual: np.ndarray
    n_points: int
    dof: int
    rss: float
    residual_variance: float
    reduced_chi_square: float
    aic: float
    bic: float
    identifiable: bool
    success: bool
    message: str
    nfev: int
    band_hz: tuple
    selection: DampingSelection | None = None
    alternative: TransmissibilityFit | None = None
    assumptions: str = (
        "masses known; model right for this stack; frequency lines independent; errors of ln|H| normal with "
        "σ ∝ √(1−γ²)/γ (Bendat & Piersol Eq. 9.73), scaled by the residual variance; linear within the uncertainty"
    )

    @property
    def parameter_names(self) -> tuple:
        return tuple(p.name for p in self.parameters)

    @property
    def parameter_units(self) -> tuple:
        return tuple(p.unit for p in self.parameters)

    def as_dict(self) -> dict:
        """Parameter name → fitted value [SI]."""
        return {p.name: float(v) for p, v in zip(self.parameters, self.values)}

    def confidence_intervals(self, level: float = FIT_CONFIDENCE_LEVEL) -> np.ndarray:
        """(P, 2) lower and upper bounds [SI]: exp(θ̂ ± t σ_θ), t from Student's t with dof degrees."""
        lvl = _v.positive_scalar("level", level)
        if not lvl < 1:
            raise StackValueError("level", level, "a confidence level between 0 and 1, e.g. 0.95")
        t = stats.t.ppf(0.5 + lvl / 2.0, max(self.dof, 1))
        theta = np.log(self.values)
        with np.errstate(over="ignore", invalid="ignore"):
            return np.exp(np.stack([theta - t * self.relative_stderr, theta + t * self.relative_stderr], axis=1))

    def to_records(self, level: float = FIT_CONFIDENCE_LEVEL) -> list[dict]:
        """One dict per parameter: name, kind, unit, value, stderr, relative stderr, interval, start."""
        ci = self.confidence_intervals(level)
        return [
            {
                "name": p.name,
                "kind": p.kind,
                "unit": p.unit,
                "value": float(v),
                "stderr": float(s),
                "relative_stderr": float(r),
                "ci_low": float(lo),
                "ci_high": float(hi),
                "level": float(level),
                "start": float(s0),
            }
            for p, v, s, r, (lo, hi), s0 in zip(
                self.parameters, self.values, self.stderr, self.relative_stderr, ci, self.start_values
            )
        ]

    def to_stack(self) -> Stack:
        """The design with the fitted constants: "use the fitted values" in one call."""
        base = {
            "stiffness": self.design.stiffnesses,
            "damping": self.design.dampings,
            "loss_factor": self.design.loss_factors,
        }
        if self.damping_model == "viscous":
            base["loss_factor"] = np.zeros(self.design.n)
        else:
            base["damping"] = np.zeros(self.design.n)
        arrays = _element_arrays(base, self.parameters, self.values)
        return Stack(self.design.masses, arrays["stiffness"], arrays["damping"], arrays["loss_factor"])

    def model_curve_db(self, freq_hz, stage: int | None = None) -> np.ndarray:
        """The fitted stack's 20·log10|X_r/Y0| at ``freq_hz`` [Hz] (for an overlay); r = ``stage``,
        default the first stage measured."""
        return frequency_response(self.to_stack(), freq_hz, self.stage[0] if stage is None else stage).magnitude_db[0]


class _Problem:
    """Residuals and batched Jacobian of one fit: parameters θ = ln p, weights 1/σ."""

    def __init__(self, stack, params, base, freq, log_h, weights, stage):
        self.stack, self.params, self.base = stack, params, base
        self.freq, self.log_h, self.weights, self.stage = freq, log_h, weights, stage
        self.omega = TWO_PI * freq

    def log_model(self, theta: np.ndarray) -> np.ndarray:
        """ln|X_r/Y0| at the measured points (each of its own stage r) for θ (..., P) → (..., N)."""
        arrays = _element_arrays(self.base, self.params, np.exp(theta))
        out = np.empty(np.shape(theta)[:-1] + (self.freq.size,))
        for st in np.unique(self.stage):
            sel = np.nonzero(self.stage == st)[0]
            z = element_stiffness(arrays["stiffness"], arrays["damping"], arrays["loss_factor"], self.omega[sel])
            out[..., sel] = _LN10 * top_log10_magnitude(self.stack.masses, z, self.freq[sel], int(st))
        return out

    def residuals(self, theta):
        r = self.weights * (self.log_model(theta) - self.log_h)
        return np.where(np.isfinite(r), r, 1e6)  # an exact undamped resonance: far from the data

    def jacobian(self, theta):
        p = theta.size
        steps = np.concatenate([np.eye(p), -np.eye(p)]) * _JAC_STEP
        rows = self.weights * self.log_model(theta[None, :] + steps)  # one batched evaluation
        jac = (rows[:p] - rows[p:]).T / (2.0 * _JAC_STEP)
        return np.where(np.isfinite(jac), jac, 0.0)


def _solve(problem: _Problem, theta0: np.ndarray, lower, upper):
    """Levenberg–Marquardt (MINPACK, QR: fast for many points); the trust-region reflective
    method within the solver's bounds only if LM leaves them."""
    res = optimize.least_squares(
        problem.residuals,
        theta0,
        jac=problem.jacobian,
        method="lm",
        x_scale="jac",
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=400,
    )
    if np.all((res.x > lower) & (res.x < upper)):
        return res
    return optimize.least_squares(
        problem.residuals,
        np.clip(res.x, lower + 1e-9, upper - 1e-9),
        jac=problem.jacobian,
        bounds=(lower, upper),
        method="trf",
        x_scale="jac",
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=400,
    )


def _fit_one(data, stack, damping_model, elements, band, averages_known) -> TransmissibilityFit:
    params = stack_parameters(stack, damping_model, elements)
    base = {"stiffness": stack.stiffnesses, "damping": stack.dampings, "loss_factor": stack.loss_factors}
    if damping_model == "viscous":
        base["loss_factor"] = np.zeros(stack.n)
    else:
        base["damping"] = np.zeros(stack.n)
    f, log_h, sigma, stage = data
    scale = float(np.median(sigma))
    weights = scale / sigma  # relative weights (≈ 1), better conditioned; the scale cancels in cov
    problem = _Problem(stack, params, base, f, log_h, weights, stage)
    start = _start_values(stack, params, damping_model)
    lower = np.log([_BOUNDS[p.kind][0] for p in params])
    upper = np.log([_BOUNDS[p.kind][1] for p in params])
    theta0 = np.clip(np.log(start), lower + 1e-9, upper - 1e-9)
    # common factors on every K and every damping constant first (module docstring): the best
    # of a coarse grid of factors (one batched evaluation), then refined by least squares
    k0, d0 = start_by_kind(params, start)
    pre = _Problem(stack, (), base, f, log_h, weights, stage)
    pre.log_model = _factor_model(problem, params, k0, d0)  # type: ignore[method-assign]
    grid = np.stack(np.meshgrid(_K_FACTORS, _D_FACTORS, indexing="ij"), axis=-1).reshape(-1, 2)
    costs = np.nansum(np.square(pre.residuals(grid)), axis=-1)
    ab0 = grid[int(np.argmin(costs))]
    res0 = optimize.least_squares(
        pre.residuals, ab0, jac=pre.jacobian, method="lm", x_scale="jac", xtol=1e-10, ftol=1e-10, max_nfev=200
    )
    theta0 = np.clip(np.log(_factor_values(params, k0, d0, res0.x)), lower + 1e-9, upper - 1e-9)
    res = _solve(problem, theta0, lower, upper)
    theta = res.x
    r = res.fun
    n_pts, n_par = f.size, len(params)
    dof = n_pts - n_par
    rss = float(r @ r)
    s2 = rss / dof
    jac = problem.jacobian(theta)
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    identifiable = bool(sv.size == n_par and sv[-1] > sv[0] * 1e-10)
    inv_sv2 = np.where(sv > sv[0] * 1e-10, 1.0 / np.maximum(sv, 1e-300) ** 2, np.inf)
    with np.errstate(invalid="ignore"):
        cov = (vt.T * inv_sv2) @ vt * s2 if identifiable else np.full((n_par, n_par), np.inf)
    rel = np.sqrt(np.diag(cov))
    values = np.exp(theta)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(rel, rel)
    model_log = problem.log_model(theta)
    resid_db = 20.0 / _LN10 * (log_h - model_log)
    sigma_db = 20.0 / _LN10 * np.sqrt(s2) * sigma / scale
    if averages_known:
        chi = (model_log - log_h) / sigma
        reduced = float(chi @ chi / dof)
    else:
        reduced = float("nan")
    log_rss = np.log(rss / n_pts)
    return TransmissibilityFit(
        damping_model=damping_model,
        parameters=params,
        values=values,
        stderr=values * rel,
        relative_stderr=rel,
        covariance_log=cov,
        correlation=corr,
        start_values=start,
        design=stack,
        stage=tuple(int(x) for x in np.unique(stage)),
        point_stage=stage,
        freq_hz=f,
        measured_db=20.0 / _LN10 * log_h,
        model_db=20.0 / _LN10 * model_log,
        residual_db=resid_db,
        sigma_db=sigma_db,
        normalised_residual=resid_db / sigma_db,
        n_points=n_pts,
        dof=dof,
        rss=rss,
        residual_variance=s2,
        reduced_chi_square=reduced,
        aic=float(n_pts * log_rss + 2 * n_par),
        bic=float(n_pts * log_rss + n_par * np.log(n_pts)),
        identifiable=identifiable,
        success=bool(res.success),
        message=str(res.message),
        nfev=int(res.nfev),
        band_hz=(float(f[0]), float(f[-1])),
    )


#: Coarse factors [ln] tried on every K (0.25–4 ×) and every damping constant (0.01–100 ×)
#: before the fit proper: a design can be off by the dynamic-to-static stiffness ratio of an
#: elastomer, and by more than an order of magnitude in damping.
_K_FACTORS = np.log(np.geomspace(0.25, 4.0, 7))
_D_FACTORS = np.log(np.geomspace(0.01, 100.0, 9))


def start_by_kind(params, start):
    """Start values of the stiffness and of the damping parameters, separately."""
    kinds = np.array([p.kind == "stiffness" for p in params])
    return start[kinds], start[~kinds]


def _factor_values(params, k0, d0, ab):
    """The parameter values with every K scaled by e^a and every damping constant by e^b."""
    ab = np.asarray(ab)
    kinds = np.array([p.kind == "stiffness" for p in params])
    out = np.empty(ab.shape[:-1] + (len(params),))
    out[..., kinds] = k0 * np.exp(ab[..., :1])
    out[..., ~kinds] = d0 * np.exp(ab[..., 1:2])
    return out


def _factor_model(problem: _Problem, params, k0: np.ndarray, d0: np.ndarray):
    """ln|T| with every K scaled by e^{a} and every damping constant by e^{b}: θ = (a, b)."""

    def log_model(theta):
        return problem.log_model(np.log(_factor_values(params, k0, d0, theta)))

    return log_model


def fit_transmissibility(
    measurement,
    design: Stack,
    *,
    damping: str = "auto",
    elements: str = "each",
    stage: int = -1,
    band_hz=None,
    min_coherence: float = DEFAULT_MIN_COHERENCE,
) -> TransmissibilityFit:
    """Fit K and C (viscous) or η (hysteretic) of the design's elements to a measurement.

    Parameters
    ----------
    measurement : MeasuredTransmissibility or list of them
        |X_r/Y0| of stage r = ``stage`` with its coherence (all points weigh alike without one);
        or several, one per stage (``stage`` then a list): see "Which constants a measurement
        determines" in the module docstring.
    design : Stack
        The stack as built: its masses [kg] are taken as known, its constants are the start.
    damping : {"auto", "viscous", "hysteretic"}
        The damping model; "auto" fits both and keeps the one with the lower AIC
        (module docstring), the other in ``alternative``.
    elements : {"each", "shared"}
        Per-element constants K1..Kn and C1..Cn (or eta1..etan), or one K and one C (or η)
        for every element (identical rubber pieces).
    stage : int or list of int
        The stage measured (0-based; −1 the top), or one per measurement.
    band_hz : (float, float), optional
        Fit only this band [Hz]; default every frequency of the measurement.
    min_coherence : float
        Leave out lines of lower coherence γ² (default 0.5). Below it the estimate is the
        sensor's noise rather than the stack (H1 then measures the noise floor), and the
        random-error formula, a small-error result, no longer holds. Without a coherence
        in the measurement every line is used.

    Returns
    -------
    TransmissibilityFit
        ``to_stack()`` gives the fitted design.

    Raises
    ------
    StackValueError
        For a bad argument, or too few informative points (coherence > 0 in the band) for
        the number of parameters.
    """
    stack = _check_stack(design)
    many = isinstance(measurement, (list, tuple))
    measurements = list(measurement) if many else [measurement]
    stages = list(stage) if isinstance(stage, (list, tuple)) else [stage]
    if not measurements or not all(isinstance(m, MeasuredTransmissibility) for m in measurements):
        raise StackValueError(
            "measurement",
            measurement,
            "a vis_core.MeasuredTransmissibility (see read_transmissibility), or a list of them",
        )
    if len(stages) != len(measurements):
        raise StackValueError("stage", stage, f"one stage per measurement ({len(measurements)})")
    if damping not in DAMPING_MODELS + ("auto",):
        raise StackValueError("damping", damping, "'auto', 'viscous' or 'hysteretic'")
    stages = [stage_index(stack, st) for st in stages]
    if len(set(stages)) != len(stages):
        raise StackValueError("stage", stage, "different stages (one measurement per stage)")
    if band_hz is None:
        band = (min(float(m.freq_hz[0]) for m in measurements), max(float(m.freq_hz[-1]) for m in measurements))
    else:
        try:
            lo, hi = band_hz
        except (TypeError, ValueError):
            raise StackValueError("band_hz", band_hz, "(low, high) [Hz]") from None
        lo, hi = _v.positive_scalar("band_hz", lo), _v.positive_scalar("band_hz", hi)
        if hi <= lo:
            raise StackValueError("band_hz", band_hz, "(low, high) with high > low [Hz]")
        band = (lo, hi)
    g_min = _v.nonnegative_scalar("min_coherence", min_coherence)
    if g_min >= 1:
        raise StackValueError("min_coherence", min_coherence, "a coherence from 0 to below 1 (default 0.5)")
    parts = []
    for m, st in zip(measurements, stages):
        coherent = m.coherence >= g_min if m.has_coherence else np.ones(len(m), dtype=bool)
        sigma = m.log_magnitude_sigma()
        use = (m.freq_hz >= band[0]) & (m.freq_hz <= band[1]) & coherent & np.isfinite(sigma)
        parts.append((m.freq_hz[use], np.log(m.magnitude[use]), sigma[use], np.full(int(use.sum()), st)))
    data = tuple(np.concatenate([p[i] for p in parts]) for i in range(4))
    n_par = len(stack_parameters(stack, "viscous", elements))
    if data[0].size < n_par + 2:
        raise StackValueError(
            "measurement",
            f"{data[0].size} usable points in {number(band[0], 6)}–{number(band[1], 6)} Hz",
            f"at least {n_par + 2} points with coherence ≥ {number(g_min, 6)} to fit {n_par} parameters",
        )
    known = all(m.averages is not None for m in measurements)
    models = DAMPING_MODELS if damping == "auto" else (damping,)
    fits = {m: _fit_one(data, stack, m, elements, band, known) for m in models}
    if damping != "auto":
        return fits[damping]
    aic = {m: fits[m].aic for m in models}
    chosen = min(aic, key=lambda m: aic[m])
    other = "hysteretic" if chosen == "viscous" else "viscous"
    delta = aic[other] - aic[chosen]
    rel = {m: np.exp(-(aic[m] - aic[chosen]) / 2.0) for m in models}
    total = sum(rel.values())
    selection = DampingSelection(
        criterion="AIC",
        aic=aic,
        bic={m: fits[m].bic for m in models},
        rss={m: fits[m].rss for m in models},
        delta_aic=float(delta),
        akaike_weights={m: float(v / total) for m, v in rel.items()},
        chosen=chosen,
        distinguishable=bool(delta > AIC_INDISTINGUISHABLE),
    )
    best = fits[chosen]
    return TransmissibilityFit(**{**best.__dict__, "selection": selection, "alternative": fits[other]})
