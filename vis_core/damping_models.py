"""Viscous versus hysteretic damping of the same rubber, side by side (docs/MODEL.md, "Closed forms").

The paper models each rubber element as a spring K and a viscous damper C, so its
dynamic stiffness z = K + jωC grows with frequency; measured elastomers behave more
like a complex stiffness z = K(1 + jη) with a loss factor η roughly independent of
frequency (hysteretic, or structural, damping). The two agree near a resonance when
ωC = Kη there, but they differ far above it:

* undamped:   |X_n/Y0| → (K/Mω²)^n          → −40n dB/decade,
* viscous:    |X_n/Y0| → (C/Mω)^n  for ω ≫ K/C → −20n dB/decade,
* hysteretic: |X_n/Y0| → (K√(1+η²)/Mω²)^n     → −40n dB/decade,

so above the crossover f_c = K/(2πC) (3.7 kHz for the paper's viton, K = 8.12e4 N/m,
C = 3.5 N·s/m) the viscous model predicts far *less* isolation than a hysteretic one.
For one stage the hysteretic transmissibility is T = (1 + jη)/(1 + jη − r²), r = f/f_n,
with its peak √(1 + η²)/η exactly at r = 1 (η = 0.1 → 10.05, i.e. 20.04 dB).

The slopes returned here are *measured* from the computed response (least-squares
fit of dB against log10 f over a band), not the asymptotes, so they show where each
model actually is at the frequencies of interest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from . import validation as _v
from .constants import TWO_PI
from .errors import StackValueError
from .modes import natural_frequencies
from .stack import Stack
from .transmissibility import frequency_response
from .wording import count


def rolloff_slope(freq_hz, magnitude_db, band_hz) -> float:
    """Least-squares slope [dB/decade] of a response over ``band_hz`` = (low, high) [Hz].

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        Frequencies [Hz], > 0.
    magnitude_db : array_like, shape (m,)
        Response [dB].
    band_hz : (float, float)
        Fit band [Hz]; at least 3 grid points must fall inside it.
    """
    f = _v.frequencies("freq_hz", freq_hz)
    db = _v.as_float_array("magnitude_db", magnitude_db, ndim=1)
    if db.shape != f.shape:
        raise StackValueError("magnitude_db", count(db.size, "value"), f"one per frequency ({f.size})")
    lo, hi = _band(band_hz)
    sel = (f >= lo) & (f <= hi)
    if sel.sum() < 3:
        raise StackValueError("band_hz", band_hz, "a band holding at least 3 of the frequencies")
    return float(np.polyfit(np.log10(f[sel]), db[sel], 1)[0])


def _band(band_hz):
    try:
        lo, hi = band_hz
    except (TypeError, ValueError):
        raise StackValueError("band_hz", band_hz, "(low, high) [Hz]") from None
    lo = _v.positive_scalar("band_hz", lo)
    hi = _v.positive_scalar("band_hz", hi)
    if hi <= lo:
        raise StackValueError("band_hz", band_hz, "(low, high) with high > low [Hz]")
    return lo, hi


@dataclass(frozen=True, eq=False)
class DampingModelResponse:
    """Top-stage response of one damping model.

    Attributes
    ----------
    model : str
        "viscous" or "hysteretic".
    stack : Stack
        The stack evaluated (C = 0 for hysteretic, η = 0 for viscous).
    freq_hz, magnitude_db : ndarray, shape (m,)
        Grid [Hz] and 20·log10|X_n/Y0| [dB].
    peak_hz, peak_db : float
        Main (largest) peak [Hz], [dB], refined between grid points by Brent's method. For an
        undamped model (C = 0, η = 0) the resonances are unbounded: ``peak_db`` is +inf at the
        fundamental natural frequency ``peak_hz`` (the finite grid values near it say only how
        close a grid point fell).
    slope_db_per_decade : float
        Measured roll-off over the comparison's slope band [dB/decade].
    asymptotic_slope_db_per_decade : float
        −20n (viscous, C > 0), −40n (hysteretic or undamped).
    undamped : bool
        True when the model has no damping at all (then ``peak_db`` is +inf).
    """

    model: str
    stack: Stack
    freq_hz: np.ndarray
    magnitude_db: np.ndarray
    peak_hz: float
    peak_db: float
    slope_db_per_decade: float
    asymptotic_slope_db_per_decade: float
    undamped: bool = False


@dataclass(frozen=True, eq=False)
class DampingComparison:
    """The same rubber under both damping models.

    Attributes
    ----------
    viscous, hysteretic : DampingModelResponse
    loss_factor : float
        η [-] used for the hysteretic model (given, or the resonance-equivalent C·ω_1/K).
    crossover_hz : float
        K/(2πC) [Hz]: above it the viscous force exceeds the spring force (inf if C = 0).
    slope_band_hz : tuple of float
        Band of the measured slopes [Hz].
    """

    viscous: DampingModelResponse
    hysteretic: DampingModelResponse
    loss_factor: float
    crossover_hz: float
    slope_band_hz: tuple

    @property
    def difference_db(self) -> np.ndarray:
        """Hysteretic minus viscous response [dB] on the common grid."""
        return self.hysteretic.magnitude_db - self.viscous.magnitude_db


def _refined_peak(stack: Stack, f: np.ndarray, db: np.ndarray) -> tuple[float, float]:
    i = int(np.argmax(db))
    lo, hi = f[max(i - 1, 0)], f[min(i + 1, f.size - 1)]
    if not 0 < i < f.size - 1:
        return float(f[i]), float(db[i])

    def neg(log_f):
        with np.errstate(divide="ignore", invalid="ignore"):
            v = float(frequency_response(stack, [10.0**log_f], -1).magnitude_db[0, 0])
        return -v if np.isfinite(v) else -1e300

    res = optimize.minimize_scalar(neg, bounds=(np.log10(lo), np.log10(hi)), method="bounded", options={"xatol": 1e-12})
    if np.isfinite(res.fun) and -res.fun >= db[i]:
        return float(10.0**res.x), float(-res.fun)
    return float(f[i]), float(db[i])


def _model(name: str, stack: Stack, f: np.ndarray, band, slope_asym: float) -> DampingModelResponse:
    with np.errstate(divide="ignore"):
        db = frequency_response(stack, f, -1).magnitude_db[0]
    undamped = not (np.any(stack.dampings > 0) or np.any(stack.loss_factors > 0))
    if undamped:  # |X_n/Y0| → ∞ at every natural frequency: the main peak is unbounded
        pk_f, pk_db = float(natural_frequencies(stack)[0]), float("inf")
    else:
        pk_f, pk_db = _refined_peak(stack, f, db)
    db_ro = db.copy()
    db_ro.setflags(write=False)
    ff = f.copy()
    ff.setflags(write=False)
    return DampingModelResponse(
        model=name,
        stack=stack,
        freq_hz=ff,
        magnitude_db=db_ro,
        peak_hz=pk_f,
        peak_db=pk_db,
        slope_db_per_decade=rolloff_slope(f, db, band),
        asymptotic_slope_db_per_decade=slope_asym,
        undamped=undamped,
    )


def compare_damping_models(
    stiffness: float,
    damping: float,
    mass: float,
    n: int = 1,
    loss_factor: float | None = None,
    freq_hz=None,
    slope_band_hz=None,
) -> DampingComparison:
    """Roll-off slopes and peak heights of one rubber under viscous and hysteretic damping.

    Parameters
    ----------
    stiffness : float
        Element stiffness K [N/m].
    damping : float
        Viscous damping C [N·s/m] of the viscous model.
    mass : float
        Plate mass M [kg] (every stage).
    n : int
        Stages.
    loss_factor : float, optional
        η [-] of the hysteretic model. Default: the value that gives the fundamental
        mode the same damping, η = C·ω_1/K (viscous ζ_1 = Cω_1/2K, hysteretic ζ = η/2).
    freq_hz : array_like, optional
        Grid [Hz]; default 400 points/decade from f_1/100 to 100·max(f_n, K/2πC).
    slope_band_hz : (float, float), optional
        Band for the measured slopes [Hz]; default the grid's top decade.

    With ``damping=0`` and no ``loss_factor`` both models are the same undamped stack; the
    comparison is still made (the roll-offs are meaningful), and both peaks are reported as
    unbounded (+inf dB at the fundamental) rather than as the height of whichever grid
    point fell nearest a resonance.
    """
    k = _v.positive_scalar("stiffness", stiffness)
    c = _v.nonnegative_scalar("damping", damping)
    m = _v.positive_scalar("mass", mass)
    n = _v.as_positive_int("n", n, maximum=_v.MAX_STAGES)
    undamped = Stack.uniform(n, m, k)
    fn = natural_frequencies(undamped)
    if loss_factor is None:
        eta = c * TWO_PI * fn[0] / k
    else:
        eta = _v.nonnegative_scalar("loss_factor", loss_factor)
    crossover = k / (TWO_PI * c) if c > 0 else float("inf")
    if freq_hz is None:
        top = 100.0 * max(fn[-1], crossover if np.isfinite(crossover) else fn[-1])
        lo = fn[0] / 100.0
        f = np.geomspace(lo, top, int(np.ceil(np.log10(top / lo) * 400)) + 1)
    else:
        f = np.sort(_v.frequencies("freq_hz", freq_hz))
    band = (f[-1] / 10.0, f[-1]) if slope_band_hz is None else _band(slope_band_hz)
    viscous = Stack.uniform(n, m, k, damping=c)
    hysteretic = Stack.uniform(n, m, k, loss_factor=eta)
    return DampingComparison(
        viscous=_model("viscous", viscous, f, band, -20.0 * n if c > 0 else -40.0 * n),
        hysteretic=_model("hysteretic", hysteretic, f, band, -40.0 * n),
        loss_factor=float(eta),
        crossover_hz=float(crossover),
        slope_band_hz=(float(band[0]), float(band[1])),
    )
