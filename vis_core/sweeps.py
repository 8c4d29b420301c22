"""Vectorised parameter sweeps: Fig. 4's K–frequency surface, Fig. 5's main-peak trend
and Figs. 2–3's responses for several n (Oliva et al. 1992).

No Python loop runs per grid point: loops run over stages (≤ MAX_STAGES) or over
cache-sized blocks of the grid only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import _kernel
from . import validation as _v
from .constants import PEAK_PROMINENCE_DB, TWO_PI
from .errors import StackValueError
from .stack import Stack
from .transmissibility import _check_stack, top_stage_db_grid


def surface_db(stack: Stack, stiffness, freq_hz) -> np.ndarray:
    """Top-stage transmissibility [dB] on a K × f grid (Fig. 4 of Oliva et al. 1992).

    Parameters
    ----------
    stack : Stack
        Supplies masses, dampings C_i [N·s/m] and loss factors η_i; its stiffnesses are ignored.
    stiffness : array_like, shape (p,)
        Element stiffnesses K [N/m]; row i sets every element's stiffness to stiffness[i].
    freq_hz : array_like, shape (m,)
        Frequencies [Hz].

    Returns
    -------
    ndarray, shape (p, m): 20·log10|X_n/Y0| [dB] (Eq. 7).

    Examples
    --------
    Fig. 4(b): six 30 g stages, C = 10 N·s/m, K from 1 to 1e5 N/m.

    >>> import numpy as np, vis_core as vc
    >>> stack = vc.Stack.uniform(6, mass=0.03, stiffness=1.0, damping=10.0)
    >>> db = vc.surface_db(stack, np.logspace(0, 5, 150), np.logspace(0, 3, 300))
    >>> db.shape, round(float(db.max()), 1)
    ((150, 300), 29.1)
    """
    stack = _check_stack(stack)
    k = _v.stiffness_array("stiffness", stiffness, ndim=1)
    f = _v.frequencies("freq_hz", freq_hz)
    _v.check_grid_size("stiffness × freq_hz", k.size * f.size)
    return top_stage_db_grid(stack, k, f)


def responses_for_n(n_values, mass, stiffness, damping, freq_hz, loss_factor=0.0) -> np.ndarray:
    """Top-stage dB for uniform stacks of several n (Figs. 2–3), shape (len(n_values), len(freq_hz)).

    mass [kg], stiffness [N/m], damping [N·s/m], loss_factor [-] per stage; freq_hz [Hz].
    """
    try:
        ns = list(n_values)
    except TypeError:
        raise StackValueError("n_values", n_values, "a sequence of integers ≥ 1") from None
    if not ns:
        raise StackValueError("n_values", n_values, "at least one integer ≥ 1")
    f = _v.frequencies("freq_hz", freq_hz)
    _v.check_grid_size("n_values × freq_hz", len(ns) * f.size)
    out = np.empty((len(ns), f.size))
    for row, n in enumerate(ns):
        stack = Stack.uniform(n, mass, stiffness, damping, loss_factor)
        out[row] = top_stage_db_grid(stack, None, f)[0]
    return out


# -- main peak --------------------------------------------------------------------------

#: Search grid of the main-peak finder, relative to each design's undamped first and
#: last natural frequencies: from f_1/30 to 3·f_n at 200 points per decade plus the n
#: natural frequencies themselves (a lightly damped peak, narrower than a grid step, is
#: then sampled at its top), widened down to f_1/10⁴ for the rows whose maximum sits at
#: the lower edge (heavy damping moves a viscous peak below f_1 as ζ^(−1/2)). Above 3·f_n
#: the response only falls.
_PEAK_SPAN_LOW = 1.0 / 30.0
_PEAK_SPAN_LOW_WIDE = 1e-4
_PEAK_SPAN_HIGH = 3.0
_PEAK_POINTS_PER_DECADE = 200
#: Below f_1/3 the grid has 50 points per decade: no natural frequency lies below f_1, and a
#: maximum down there is a viscous one of heavy damping, broad (its slope changes by ~1 per
#: unit of ln f), so a sample 0.023 in ln f from its top is ≲ 0.003 dB below it. A quarter
#: of the grid's points, and half of the widened grid's, went to this smooth region.
_PEAK_SPAN_SPARSE = 1.0 / 3.0
_PEAK_POINTS_PER_DECADE_SPARSE = 50
#: Besides the grid's best sample, its next-highest local maximum is refined too where it is
#: sampled within this much of the best [dB]. A maximum that non-proportional damping moves
#: off its natural frequency can be narrower than a grid step, and its best sample then lies
#: below its top: by up to 1.4 dB over 300 random designs (1–12 stages, per-stage M, C, η)
#: × 61 K. Two such peaks are told apart by their refined tops, not by where the grid fell;
#: before, 4 of those 18 300 rows gave the lower of two peaks (0.03–0.8 dB lower).
_PEAK_SECOND_DB = 3.0
#: Grid points per row counted against MAX_GRID_POINTS: the widened grid has at most
#: about 1600 (1100 for six equal stages, 1600 for MAX_STAGES = 200).
_PEAK_GRID_BOUND = 2000
#: Fallback refinement (rows whose bracket does not hold one clean sign change of the
#: slope): golden section on dB; 0.618^45 of the two-step bracket (0.023 in ln f) is
#: 9e-12 in ln f, but on a flat maximum dB is known only to ~1e-16 relative, so this
#: path locates f to ~1e-8 relative. The slope root (the normal path) reaches ~1e-13.
_GOLDEN_ITERATIONS = 45
#: The slope root: Newton's method on s(f) = d ln|T|/d ln f with its analytic derivative,
#: kept inside the grid's bracket by bisection. A row is done when its last step moved f
#: by at most this much, relative: the iteration converges quadratically, so the error
#: left after such a step is of order (step)² times the slope's relative curvature, far
#: below float64 rounding; what is left is the rounding of s at its root (≲ 1e-15 on
#: the tested designs).
_NEWTON_RTOL = 1e-14
#: Newton steps allowed per row: from the better start point the designs tested need 3–5;
#: a bisection step halves the bracket, so 60 reach any float64 resolution, and a row
#: that still has not converged falls back to golden section.
_NEWTON_MAX_STEPS = 60
#: A Newton step this small (relative) that does not halve |s| shows s at its rounding
#: floor. After such a step, Newton's quadratic convergence multiplies |s| by about
#: step/(2·width), width ≈ ζ the peak's relative width: 5e-6 for ζ = 1e-2, 0.05 for
#: ζ = 1e-6; a lighter peak starts from its natural frequency, within ~ζ² of its maximum,
#: deep inside that regime. A flat maximum's floor (s rounded to ~1e-15 where
#: ds/d ln f ≈ 1e-6) is a band of ~1e-9 in f: far below this step.
_NEWTON_FLOOR_STEP = 1e-7


def _point_terms(stack: Stack, omega: np.ndarray, k: np.ndarray | None, c: np.ndarray | None) -> tuple:
    """z = K(1 + jη) + jωC as kernel terms at ω (shape (P, nf): nf frequencies for each of P
    kernel rows), and dz/dω = jC; ``k`` and ``c`` (shape (P,)), where given, replace every
    element's K and C in their row.

    Returns ((K(1 + jη), jωC), jC) with a stage axis of length 1 when every element is alike.
    """
    eta = stack.loss_factors
    alike = bool(np.all(eta == eta[0]))
    alike &= c is not None or bool(np.all(stack.dampings == stack.dampings[0]))
    alike &= k is not None or bool(np.all(stack.stiffnesses == stack.stiffnesses[0]))
    s = slice(0, 1) if alike else slice(None)
    kk = stack.stiffnesses[s][None, :] if k is None else k[:, None]
    cc = stack.dampings[s][None, :] if c is None else c[:, None]
    k_term = (kk * (1.0 + 1j * eta[s]))[:, :, None]
    dz = (1j * cc)[:, :, None]
    return (k_term, dz * omega[:, None, :]), dz


def _top_db_rows(stack: Stack, freq_hz: np.ndarray, k: np.ndarray | None, c: np.ndarray | None) -> np.ndarray:
    """dB of the top stage on a grid, shape (R, m): row r at frequencies ``freq_hz[r]`` [Hz] (shape
    (R, m), or (1, m) for one design) with every K_i = k[r] and C_i = c[r] where those are given.

    The layout of :func:`_point_terms` with a frequency axis: K(1 + jη) is one value per row,
    so only jωC is as large as the grid.
    """
    omega = TWO_PI * freq_hz
    terms, _ = _point_terms(stack, omega, k, c)
    return _kernel.top_db(stack.masses, terms, omega)


def _flat_points(freq_hz, k, c):
    """Broadcast (f, K, C) to one flat list of points: ω (P, 1), K (P,) or None, C (P,) or None, shape."""
    f = np.asarray(freq_hz, dtype=float)
    shape = np.broadcast_shapes(f.shape, *(np.shape(x) for x in (k, c) if x is not None))
    omega = TWO_PI * np.broadcast_to(f, shape).reshape(-1, 1)
    flat = [None if x is None else np.broadcast_to(x, shape).reshape(-1) for x in (k, c)]
    return omega, flat[0], flat[1], shape


def _top_db_points(stack: Stack, freq_hz, k: np.ndarray | None, c: np.ndarray | None = None) -> np.ndarray:
    """dB of the top stage at arbitrary (broadcast) points; ``k``/``c`` override every K_i/C_i."""
    omega, kf, cf, shape = _flat_points(freq_hz, k, c)
    terms, _ = _point_terms(stack, omega, kf, cf)
    return _kernel.top_db(stack.masses, terms, omega).reshape(shape)


def _log_slope(
    stack: Stack, freq_hz, k: np.ndarray | None, c: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """s = d ln|X_n/Y0| / d ln f and ds/d ln f at each point (broadcast as :func:`_top_db_points`).

    From the kernel's analytic derivatives of the continued fraction, in one pass:
    s = ω·Re(d ln T/dω) is zero exactly where d|T|²/df is, positive below a maximum and
    negative above it; ds/d ln ω = s + ω²·Re(d² ln T/dω²).
    """
    omega, kf, cf, shape = _flat_points(freq_hz, k, c)
    terms, dz = _point_terms(stack, omega, kf, cf)
    d = _kernel.top_log_derivatives(stack.masses, terms, dz, omega)
    w = omega[:, 0]
    s = w * d.first[:, 0].real
    return s.reshape(shape), (s + w * w * d.second[:, 0].real).reshape(shape)


class _Candidates(NamedTuple):
    """One candidate maximum per row of the coarse grid: its bracket [a, b] [Hz] (the samples
    either side), two start points (the sample, the parabola's vertex), the lowest dB between
    DC (0 dB) and it (the base of its prominence), its sampled dB and its grid index (at)."""

    a: np.ndarray
    b: np.ndarray
    starts: np.ndarray
    base: np.ndarray
    grid_db: np.ndarray
    at: np.ndarray

    def put(self, rows: np.ndarray, other: _Candidates) -> None:
        for mine, theirs in zip(self, other):
            mine[..., rows] = theirs


def _candidate(grid, db, i) -> _Candidates:
    rows = np.arange(grid.shape[0])
    ic = np.clip(i, 1, grid.shape[1] - 2)
    left = np.where(np.arange(grid.shape[1])[None, :] < i[:, None], db, np.inf).min(axis=1)
    a, f1, b = grid[rows, ic - 1], grid[rows, ic], grid[rows, ic + 1]
    starts = np.stack([f1, _vertex(a, f1, b, db[rows, ic - 1], db[rows, ic], db[rows, ic + 1])])
    return _Candidates(a, b, starts, np.minimum(0.0, left), db[rows, i], i)


def _coarse_search(stack, modes_hz, scale, k, c, rel_low):
    """Coarse grid per row: its best sample and its next-highest local maximum (:class:`_Candidates`),
    whether that second one is within :data:`_PEAK_SECOND_DB` of the best, and the grid's size."""
    lo, mid, hi = modes_hz[0] * rel_low, modes_hz[0] * _PEAK_SPAN_SPARSE, modes_hz[-1] * _PEAK_SPAN_HIGH
    sparse = int(np.ceil(np.log10(mid / lo) * _PEAK_POINTS_PER_DECADE_SPARSE))
    points = int(np.ceil(np.log10(hi / mid) * _PEAK_POINTS_PER_DECADE)) + 1
    base = np.concatenate(
        [
            np.logspace(np.log10(lo), np.log10(mid), sparse, endpoint=False),
            np.logspace(np.log10(mid), np.log10(hi), points),
            modes_hz,
        ]
    )
    grid = np.sort(base)[None, :] * scale
    db = _top_db_rows(stack, grid, k, c)
    rows = np.arange(grid.shape[0])
    i = np.argmax(db, axis=1)
    inner = db[:, 1:-1]
    local = (inner > db[:, :-2]) & (inner >= db[:, 2:])
    local[rows, i - 1] = False  # the best sample itself (at i ≥ 1; i = 0 is the edge, not inner)
    j = np.argmax(np.where(local, inner, -np.inf), axis=1) + 1
    second = local.any(axis=1) & (db[rows, j] >= db[rows, i] - _PEAK_SECOND_DB)
    return _candidate(grid, db, i), _candidate(grid, db, j), second, grid.shape[1]


def _vertex(a, f1, b, ya, y1, yb):
    """The vertex [Hz] of the parabola in ln f through three samples (f1 where it has none
    inside (a, b)): a start point for the root search as good as the grid is fine."""
    xa, x1, xb = np.log(a), np.log(f1), np.log(b)
    p, q = (x1 - xa) * (y1 - yb), (x1 - xb) * (y1 - ya)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = x1 - 0.5 * ((x1 - xa) * p - (x1 - xb) * q) / (p - q)
    inside = (x > xa) & (x < xb)
    # exp only of the vertices kept: np.where evaluates both branches, and a far vertex overflows
    return np.where(inside, np.exp(np.where(inside, x, x1)), f1)


def _golden(stack: Stack, a: np.ndarray, b: np.ndarray, k: np.ndarray | None, c: np.ndarray | None) -> np.ndarray:
    """Golden-section maximisation of dB over ln f inside [a, b] [Hz], row by row (vectorised)."""
    a, b = np.log(a), np.log(b)
    g = (np.sqrt(5.0) - 1.0) / 2.0
    x1 = b - g * (b - a)
    x2 = a + g * (b - a)
    f1v = _top_db_points(stack, np.exp(x1), k, c)
    f2v = _top_db_points(stack, np.exp(x2), k, c)
    for _ in range(_GOLDEN_ITERATIONS):
        left = f1v > f2v  # the maximum lies in [a, x2]: drop (x2, b]; else drop [a, x1)
        b = np.where(left, x2, b)
        a = np.where(left, a, x1)
        x1_new = np.where(left, b - g * (b - a), x2)
        x2_new = np.where(left, x1, a + g * (b - a))
        f_new = _top_db_points(stack, np.exp(np.where(left, x1_new, x2_new)), k, c)
        f1v, f2v = np.where(left, f_new, f2v), np.where(left, f1v, f_new)
        x1, x2 = x1_new, x2_new
    return np.exp(0.5 * (a + b))


def _take(x: np.ndarray | None, idx: np.ndarray) -> np.ndarray | None:
    return None if x is None else x[idx]


def _slope_root(stack: Stack, a, b, f0, k, c) -> np.ndarray:
    """The root of d ln|T|/d ln f inside each bracket [a, b] [Hz], from the better of two
    start points f0 (shape (2, rows), in (a, b)).

    Safeguarded Newton (the "rtsafe" of Press et al., Numerical Recipes, 3rd ed., 2007,
    sect. 9.4), vectorised over rows: each step is Newton's on the analytic slope and its
    derivative (one kernel pass for both), replaced by bisection of the bracket wherever it
    would leave the bracket or where the slope is not decreasing (not near a maximum). A row is done when
    its Newton step is below :data:`_NEWTON_RTOL`, or when a small Newton step
    (≤ :data:`_NEWTON_FLOOR_STEP`) failed to halve |s|: s is then at its rounding floor
    (a flat maximum, where every point of a band is a root to float64 and no method can
    tell them apart), and the point with the smaller |s| is kept. Brackets with no clean
    sign change (+ at a, − at b) and rows not done in :data:`_NEWTON_MAX_STEPS` give NaN.

    scipy.optimize.elementwise.find_root (Chandrupatla's bracketing method) reaches the same
    root but took 12–14 slope evaluations per row from these brackets, and its per-iteration
    bookkeeping cost more than the slope itself (benchmarks/bench_peaks.py measures the
    whole search); scipy.optimize.newton's array mode has no bracket and no relative
    tolerance, and it switches to its scalar mode for one row.
    """
    # the bracket's ends and both start points in one kernel pass: 4 points per row
    s, ds = _log_slope(stack, np.concatenate([[a, b], f0]), k, c)
    clean = (s[0] > 0) & (s[1] < 0)
    # start where Newton's first step is shorter (the vertex, unless the peak is narrower
    # than the grid and the sample at its natural frequency is nearer)
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(ds[2:] < 0, np.abs(s[2:] / ds[2:]), np.inf)
    pick = 2 + (first[1] < first[0])
    cols = np.arange(a.size)
    s, ds, f0 = s[pick, cols], ds[pick, cols], f0[pick - 2, cols]
    out = np.full(a.shape, np.nan)
    idx = np.nonzero(clean)[0]
    lo, hi, f, sf, dsf = a[idx], b[idx], f0[idx], s[idx], ds[idx]
    k, c = _take(k, idx), _take(c, idx)
    prev_f, prev_s, small_newton = f, np.full(f.shape, np.inf), np.zeros(f.shape, bool)
    for _ in range(_NEWTON_MAX_STEPS):
        lo = np.where(sf > 0, f, lo)
        hi = np.where(sf < 0, f, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = sf / dsf  # Newton in f on s(f): df = −s/(ds/df) = −f·s/(ds/d ln f)
        f_new = f * (1.0 - step)
        newton = (dsf < 0) & (f_new > lo) & (f_new < hi)
        # a Newton step below the tolerance is the answer even where it rounds onto a bracket end
        converged = (dsf < 0) & (np.abs(step) <= _NEWTON_RTOL)
        floor = small_newton & (np.abs(sf) > 0.5 * prev_s) & ~converged
        f_new = np.where(newton | converged, f_new, 0.5 * (lo + hi))
        f_new = np.where(floor, np.where(np.abs(sf) > prev_s, prev_f, f), f_new)
        done = converged | floor | (hi - lo <= _NEWTON_RTOL * f)
        small_newton = newton & (np.abs(step) <= _NEWTON_FLOOR_STEP)
        prev_f, prev_s = f, np.abs(sf)
        if np.any(done):
            out[idx[done]] = f_new[done]
            keep = ~done
            idx, lo, hi, f_new = idx[keep], lo[keep], hi[keep], f_new[keep]
            prev_f, prev_s, small_newton = prev_f[keep], prev_s[keep], small_newton[keep]
            k, c = _take(k, keep), _take(c, keep)
        if not idx.size:
            break
        f = f_new
        sf, dsf = _log_slope(stack, f, k, c)
    return out


def _refine(stack: Stack, a, b, f0, k, c, grid_max_db) -> tuple[np.ndarray, np.ndarray]:
    """The maximum inside each bracket [a, b] [Hz] and its dB: the root of d ln|T|/d ln f.

    :func:`_slope_root`; rows whose bracket holds no clean sign change (+ then −), or whose
    root is not above the best grid sample, fall back to golden section on dB.
    """
    f_peak = _slope_root(stack, a, b, f0, k, c)
    gain = _top_db_points(stack, np.where(np.isnan(f_peak), a, f_peak), k, c)
    # a slope root below the best grid sample is a minimum between two maxima: refine by dB
    worse = np.isnan(f_peak) | (gain < grid_max_db - 1e-9 * np.maximum(1.0, np.abs(grid_max_db)))
    if np.any(worse):
        kw, cw = _take(k, worse), _take(c, worse)
        f_peak[worse] = _golden(stack, a[worse], b[worse], kw, cw)
        gain[worse] = _top_db_points(stack, f_peak[worse], kw, cw)
    return f_peak, gain


def _peaks(
    stack: Stack, stiffness: np.ndarray | None, damping: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised main-peak search: rows = stiffness values (or the stack itself), each row
    with every element's K set to ``stiffness[p]`` and, where given, every C to ``damping[p]``."""
    from .modes import natural_frequencies

    modes = natural_frequencies(stack if stiffness is None else stack.with_stiffness(1.0))
    scale = np.ones((1, 1)) if stiffness is None else np.sqrt(stiffness)[:, None]  # f ∝ √K when every K_i = K
    best, second, has_second, size = _coarse_search(stack, modes, scale, stiffness, damping, _PEAK_SPAN_LOW)
    last = np.full(best.at.shape, size - 1)
    at_edge = best.at == 0
    if np.any(at_edge):
        sub = np.nonzero(at_edge)[0]
        wide = _coarse_search(
            stack,
            modes,
            scale[sub] if stiffness is not None else scale,
            _take(stiffness, sub),
            _take(damping, sub),
            _PEAK_SPAN_LOW_WIDE,
        )
        best.put(sub, wide[0])  # still at the lower edge (index 0): no interior maximum
        second.put(sub, wide[1])
        has_second[sub] = wide[2]
        last[sub] = wide[3] - 1
    interior = (best.at > 0) & (best.at < last)
    f_peak = np.full(interior.shape, np.nan)
    gain = np.full(interior.shape, np.nan)
    base = best.base.copy()
    for cand, rows in ((best, np.nonzero(interior)[0]), (second, np.nonzero(interior & has_second)[0])):
        if not rows.size:
            continue
        f, g = _refine(
            stack,
            cand.a[rows],
            cand.b[rows],
            cand.starts[:, rows],
            _take(stiffness, rows),
            _take(damping, rows),
            cand.grid_db[rows],
        )
        higher = np.isnan(gain[rows]) | (g > gain[rows])  # the first candidate, or a higher second one
        take = rows[higher]
        f_peak[take], gain[take], base[take] = f[higher], g[higher], cand.base[take]
    # a resonance stands at least PEAK_PROMINENCE_DB above the lowest point between DC and it
    prominent = gain - base >= PEAK_PROMINENCE_DB
    return np.where(prominent, f_peak, np.nan), np.where(prominent, gain, np.nan)


def main_peak(stack: Stack) -> tuple[float, float]:
    """Frequency [Hz] and gain [dB] of the main peak: the global maximum of |X_n/Y0|.

    The paper's "main peak (at the lowest resonant frequency)". A maximum counts as a
    resonance only if it stands at least :data:`~vis_core.constants.PEAK_PROMINENCE_DB`
    (0.1 dB) above the lowest point of the response between DC (0 dB) and it, its
    topographic prominence; otherwise there is no main peak (heavy damping leaves ripples
    of 10⁻³ dB; docs/MODEL.md, "What counts as a peak").

    The peak is located as the root of d ln|X_n/Y0|/d ln f, computed from the analytic
    derivative of the continued fraction, bracketed by a coarse grid that includes the
    natural frequencies and solved by safeguarded Newton
    (docs/MODEL.md, "What counts as a peak"); it agrees with 60-digit mpmath to ≤ 1e-15
    relative on the designs of tests/vis_core/test_sweeps.py (the test requires 1e-13).

    Parameters
    ----------
    stack : Stack

    Returns
    -------
    (float, float)
        Frequency [Hz] and 20·log10|X_n/Y0| there [dB]; (nan, nan) if the response has no
        resonance, and (f_1, inf) for an undamped stack, whose response is unbounded at
        every natural frequency.

    Examples
    --------
    The four-stage stack of the paper's Fig. 2 (the paper reads "100 Hz"):

    >>> import vis_core as vc
    >>> f, gain = vc.main_peak(vc.Stack.uniform(4, mass=0.03, stiffness=8.1e4, damping=5.0))
    >>> print(f"{f:.3f} Hz, {gain:.2f} dB")
    90.809 Hz, 30.94 dB
    """
    stack = _check_stack(stack)
    if stack.is_undamped:
        from .modes import natural_frequencies

        return float(natural_frequencies(stack)[0]), float("inf")
    f, g = _peaks(stack, None)
    return float(f[0]), float(g[0])


def main_peak_frequency(stack: Stack) -> float:
    """Frequency [Hz] of the main peak of the top stage (see :func:`main_peak`)."""
    return main_peak(stack)[0]


def main_peak_frequencies(stack: Stack, stiffness) -> np.ndarray:
    """Main-peak frequency [Hz] for each element stiffness K [N/m] (Fig. 5 of Oliva et al. 1992).

    Every element's stiffness is set to each K in turn; masses, dampings and loss factors
    come from ``stack``. NaN where the response has no resonance (:func:`main_peak`).
    Vectorised over K: one grid search and one bracketed root search for all rows.

    Parameters
    ----------
    stack : Stack
        Supplies masses, dampings C_i [N·s/m] and loss factors η_i; its stiffnesses are ignored.
    stiffness : array_like, shape (p,)
        Element stiffnesses K [N/m], each > 0 and ≤ 1e12.

    Returns
    -------
    ndarray, shape (p,)

    Examples
    --------
    Heavy damping (C = 100 N·s/m, Fig. 4(c)): soft elements give no resonance at all.

    >>> import numpy as np, vis_core as vc
    >>> stack = vc.Stack.uniform(6, mass=0.03, stiffness=1.0, damping=100.0)
    >>> np.round(vc.main_peak_frequencies(stack, [10.0, 1e3, 1e5]), 2)
    array([  nan,  3.85, 68.24])
    """
    stack = _check_stack(stack)
    k = _v.stiffness_array("stiffness", stiffness, ndim=1)
    if stack.is_undamped:
        from .modes import natural_frequencies

        return natural_frequencies(stack.with_stiffness(1.0))[0] * np.sqrt(k)
    _v.check_grid_size("stiffness × peak-search grid", k.size * _PEAK_GRID_BOUND)
    return _peaks(stack, k)[0]


@dataclass(frozen=True)
class PowerLawFit:
    """f_M = a·K^b fitted by least squares on log10 f against log10 K (Eq. 8 of Oliva et al. 1992).

    Attributes
    ----------
    a : float
        Prefactor [Hz·(N/m)^−b].
    b : float
        Exponent [-]; 0.5 for a mass–spring system.
    r_squared : float
        Coefficient of determination of the log–log fit.
    equivalent_mass_kg : float
        M_eq [kg] from f = (1/2π)√(K/M_eq) fitted with b fixed at 0.5 (the paper's
        "equivalent mass of the complete system", derived from its line I).
    n_points : int
        Number of (K, f) points with a peak used in the fit.
    """

    a: float
    b: float
    r_squared: float
    equivalent_mass_kg: float
    n_points: int


def fit_power_law(stiffness, freq_hz) -> PowerLawFit:
    """Fit f = a·K^b to main-peak frequencies [Hz] against K [N/m] (Eq. 8 of Oliva et al. 1992).

    Least squares of log10 f on log10 K over the points that have a peak.

    Parameters
    ----------
    stiffness : array_like, shape (p,)
        K [N/m], finite and > 0; at least two different values among the points fitted.
    freq_hz : array_like, shape (p,)
        Peak frequencies [Hz], > 0, or NaN where a K has no peak (those points are skipped);
        inf is refused.

    Returns
    -------
    PowerLawFit

    Examples
    --------
    >>> import numpy as np, vis_core as vc
    >>> k = np.array([1e2, 1e3, 1e4, 1e5])
    >>> fit = vc.fit_power_law(k, [np.nan, 3.0, 9.0, 27.0])   # no peak at 100 N/m
    >>> print(f"a = {fit.a:.4f}, b = {fit.b:.4f}, from {fit.n_points} points")
    a = 0.1111, b = 0.4771, from 3 points
    """
    k = _v.stiffness_array("stiffness", stiffness, ndim=1)
    f = _v.as_float_array("freq_hz", freq_hz, ndim=1, allow_nan=True)
    if f.shape != k.shape:
        raise StackValueError("freq_hz", freq_hz, f"as many values as stiffness ({k.size})")
    ok = ~np.isnan(f)
    if np.any(f[ok] <= 0):
        raise StackValueError("freq_hz", freq_hz, "peak frequencies > 0 [Hz] (NaN where a K has no peak)")
    if ok.sum() < 2:
        raise StackValueError("freq_hz", freq_hz, "at least two peak frequencies (not NaN) to fit")
    if np.ptp(k[ok]) == 0:
        raise StackValueError("stiffness", stiffness, "at least two different values among the points with a peak")
    x, y = np.log10(k[ok]), np.log10(f[ok])
    b, intercept = np.polyfit(x, y, 1)
    resid = y - (b * x + intercept)
    ss_tot = np.sum((y - y.mean()) ** 2)
    r2 = 1.0 - np.sum(resid**2) / ss_tot if ss_tot > 0 else 1.0
    a_half = 10 ** np.mean(y - 0.5 * x)
    return PowerLawFit(
        a=float(10**intercept),
        b=float(b),
        r_squared=float(r2),
        equivalent_mass_kg=float(1.0 / (TWO_PI * a_half) ** 2),
        n_points=int(ok.sum()),
    )


@dataclass(frozen=True, eq=False)
class PeakTrend:
    """Main-peak frequency against K for several C (Fig. 5), with a power-law fit per C."""

    stiffness: np.ndarray
    dampings: np.ndarray
    peak_frequencies_hz: np.ndarray  # shape (len(dampings), len(stiffness)); NaN = no peak
    fits: tuple


def _trend_peaks(stack: Stack, k: np.ndarray, cs: np.ndarray) -> np.ndarray:
    """Main-peak frequencies [Hz], shape (len(cs), len(k)): every (C, K) row in one search.

    Row (j, p) sets every element's C to cs[j] and K to k[p]; the same values as
    :func:`main_peak_frequencies` of ``stack.replace(dampings=cs[j])`` row by row, but
    one coarse grid and one root search for all of them (per-call work, not points,
    dominated the sweep C by C). At most MAX_GRID_POINTS of search grid per batch.
    """
    _v.check_grid_size("stiffness × peak-search grid", k.size * _PEAK_GRID_BOUND)
    out = np.empty((cs.size, k.size))
    undamped = (cs == 0) & np.all(stack.loss_factors == 0)
    if np.any(undamped):
        from .modes import natural_frequencies

        out[undamped] = natural_frequencies(stack.with_stiffness(1.0))[0] * np.sqrt(k)
    damped = np.nonzero(~undamped)[0]
    per_batch = max(1, _v.MAX_GRID_POINTS // (k.size * _PEAK_GRID_BOUND))
    for j0 in range(0, damped.size, per_batch):
        js = damped[j0 : j0 + per_batch]
        rows_c = np.repeat(cs[js], k.size)
        out[js] = _peaks(stack, np.tile(k, js.size), rows_c)[0].reshape(js.size, k.size)
    return out


def peak_trend(stack: Stack, stiffness, dampings) -> PeakTrend:
    """Fig. 5: main-peak frequency [Hz] over K [N/m] for each damping C [N·s/m], with fits.

    Examples
    --------
    Eq. 8's exponents for lines I, II and III (paper: 0.500, 0.529, 0.647):

    >>> import numpy as np, vis_core as vc
    >>> trend = vc.peak_trend(vc.paper_case("fig5").stack, np.logspace(1, 5, 41), [1.0, 10.0, 100.0])
    >>> [round(fit.b, 3) for fit in trend.fits]
    [0.502, 0.554, 0.651]
    """
    stack = _check_stack(stack)
    k = _v.stiffness_array("stiffness", stiffness, ndim=1)
    cs = _v.nonnegative_array("dampings", dampings, ndim=1)
    _v.at_most("dampings", cs, _v.MAX_DAMPING_NS_PER_M, dampings, "N·s/m", "≥ 0")
    peaks = _trend_peaks(stack, k, cs)
    fits = []
    for row in peaks:
        fits.append(fit_power_law(k, row) if np.isfinite(row).sum() >= 2 else None)
    return PeakTrend(stiffness=k, dampings=cs, peak_frequencies_hz=peaks, fits=tuple(fits))
