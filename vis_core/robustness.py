"""Will the stack still pass with real rubber? Monte Carlo over the spread of K and C (or η).

Rubber pieces of one batch differ: a builder who measured a few finds their stiffness and
damping spread by some per cent. :func:`monte_carlo` draws every element's K_i and C_i
(or η_i) independently around the design's values, normal or uniform with the spreads the
user sets, and gives for each draw the isolation frequency, the main peak and the gap rms
on a floor, and the probability of meeting a requirement with its sampling uncertainty.
:func:`robust_design_search` ranks the designs of :func:`vis_core.design_search` by that
probability.

Draws
-----
``distribution="normal"``: factor 1 + s·z on the design's value, z standard normal
truncated to |z| ≤ 3 (so that a value never reaches 0; s ≤ 33 %); ``"uniform"``: 1 + s·u,
u uniform on [−1, 1] (s < 100 %). The draws come in chunks of :data:`DRAWS_PER_CHUNK`,
chunk j from ``numpy.random.SeedSequence(seed, spawn_key=(j,))``: the same seed gives the
same draws and the same results whether the chunks run here, in any order, or on any
number of Dask workers.

What each metric needs (evaluated for all draws at once)
--------------------------------------------------------
* Undamped modes by a batched symmetric eigen-solve of M^-1/2 K M^-1/2; modal damping
  ratios ζ_k = φ_kᵀ C φ_k /(2ω_k) + φ_kᵀ (ηK) φ_k /(2ω_k²) (mass-normalised modes; exact
  for proportional damping, used only to place the frequency points).
* Isolation frequency (the last crossing of ``isolation_db``): above the highest mode the
  response only falls, so a bracket is stepped up from 1.05·f_n and refined by the Illinois
  variant of regula falsi in ln f (dB is nearly linear in ln f there: a handful of steps to
  1e-12). Where the level is already reached below 1.05·f_n, the crossing lies among the
  modes: those draws are scanned on a grid refined around each of their modes first.
* Main peak and gap rms share one grid per draw: 20 points a decade over the floor's range
  (or f_1/30 to 3 f_n without a floor) plus :data:`MODE_POINTS` points at each mode, spaced
  as f_k·exp(ζ_k sinh s) (dense across the half-power band, geometric in the tails). The
  peak is the grid's maximum refined by golden section; the gap rms integrates |H|²|T|²S_floor
  with the budget's rule (exact for the power law through each pair of points).
* An isolation frequency alone needs no eigen-solve: the bracket starts above Gershgorin's
  bound on the highest mode.
* The design search's attenuation verdict ("≤ −A dB at and above f_req") needs not even the
  crossing: where f_req lies above 1.05 × a pair's highest mode (by Gershgorin's bound, then
  by its eigenvalues) the response only falls above f_req, so one kernel evaluation at f_req
  decides it, for every design × draw of one n in one batched call (designs broadcast against
  the draws, in blocks). Only the remaining pairs take the crossing search. The verdicts are
  those of the crossing search (tests/vis_core/test_robustness.py, and draw for draw in
  benchmarks/bench_robustness.py).
* The design search's gap-noise verdict (:func:`_gap_verdicts`) sums each pair's grid in
  contiguous runs, from the centre of its first mode outward, then the higher modes one
  mode's worth of points at a time, then the points below: every segment integral is ≥ 0, so
  a pair whose sum so far exceeds target² fails exactly, and is dropped there (in the
  benchmark's viscous search every pair fails at its first mode's three peak points). A pair
  whose whole sum ends within 1e-9 of target² is summed again whole, as the Monte Carlo sums
  it, so the verdicts are the full integral's. Designs of equal
  plates share one unit-mass eigen-solve per draw (bit for bit what :func:`_modes` gives each).
* Hysteretic rubber (no viscous term) on equal plates (:func:`_hysteretic_gap_verdicts`): |T|
  of plates m at f is |T| of unit plates at f·√m, so one kernel call per draw gives |T| at every
  design's mode points; and |T| = ∏|μ_k|/|μ_k − mω²| (μ_k the eigenvalues of K + j·ηK) does not
  decrease below f_1 nor increase above f_n, so the tails of the grid beyond the modes are
  bounded (:func:`_tail_bounded_power`). Each factor |μ_k|/|μ_k − mω²| is unimodal, so between two
  mode points ln|T| lies within per-draw bounds (:func:`_factor_bounds`); the coarse grid has one
  point in each window of its step, so whatever coarse points a pair puts among its mode points,
  its sum about the modes lies within per-draw constants times m^{−α/2} and the floor × head
  weight's bounds (W = f^α·V), and its tails within per-draw tables indexed by the tail's first
  coarse point (:func:`_draw_bounds`): a few lookups a pair decide 98.6 % of the benchmark's pairs.
  The rest are bounded more finely: the runs of mode points inside one cell of the coarse grid sum
  to m^{−α/2} times the draw's shared sum of G~ = f^α|T|² times V's bounds on that cell
  (:func:`_weight_cell_bounds`), with a kernel call only at the coarse points. A pair above target²
  from below fails, below it from above passes; only those straddling it take the whole grid.

The probability of passing is p̂ = k/N with standard error √(p̂(1 − p̂)/N) and Wilson's 95 %
score interval (E. B. Wilson, J. Am. Stat. Assoc. 22, 209, 1927), which stays inside 0–1
and is honest at p̂ = 0 or 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import special

from . import validation as _v
from ._batch import element_stiffness, top_log10_magnitude
from .budget import _segment_integrals, modal_refinement
from .constants import (
    ROBUST_SEARCH_MIN_PROBABILITY,
    ROBUSTNESS_DAMPING_SPREAD_PCT,
    ROBUSTNESS_DRAWS,
    ROBUSTNESS_SEED,
    ROBUSTNESS_STIFFNESS_SPREAD_PCT,
    TWO_PI,
)
from .design_space import (
    AttenuationRequirement,
    DesignLimits,
    DesignSearchResult,
    GapNoiseRequirement,
    as_rubbers,
)
from .errors import StackValueError
from .floor import FloorSpectrum, criterion_spectrum
from .head import DEFAULT_HEAD_Q, PAPER_HEAD_F0_HZ
from .stack import Stack
from .transmissibility import _check_stack
from .wording import number

#: Draws per chunk: the unit of seeding and of work sent to a Dask worker. Fixed, so that a
#: seed always means the same draws.
DRAWS_PER_CHUNK = 500
MAX_DRAWS = 1_000_000

#: Truncation of the normal draws [standard deviations].
NORMAL_TRUNCATION = 3.0

#: Level of the isolation frequency when the requirement does not set one [dB] (1 µm → 1 pm).
DEFAULT_ISOLATION_DB = -120.0

#: Wilson interval's z for 95 %.
_Z95 = 1.959963984540054

_DISTRIBUTIONS = ("normal", "uniform")
_ILLINOIS_ITERATIONS = 60
_GOLDEN_ITERATIONS = 30
#: Work arrays of one kernel call: rows × points ≤ this (complex, a few MB).
_BLOCK_POINTS = 200_000


@dataclass(frozen=True)
class ParameterSpread:
    """How much each element's constants vary from piece to piece.

    Attributes
    ----------
    stiffness_pct : float
        Spread of K_i [% of the design's value]: the standard deviation (normal) or the
        half-width (uniform).
    damping_pct : float
        The same for C_i and η_i [%].
    distribution : {"normal", "uniform"}
        Normal truncated at ±3σ (spreads ≤ 33 %), or uniform (spreads < 100 %).
    """

    stiffness_pct: float = ROBUSTNESS_STIFFNESS_SPREAD_PCT
    damping_pct: float = ROBUSTNESS_DAMPING_SPREAD_PCT
    distribution: str = "normal"

    def __post_init__(self):
        if self.distribution not in _DISTRIBUTIONS:
            raise StackValueError("distribution", self.distribution, f"one of {_DISTRIBUTIONS}")
        limit = 100.0 / NORMAL_TRUNCATION if self.distribution == "normal" else 100.0
        for name in ("stiffness_pct", "damping_pct"):
            value = _v.nonnegative_scalar(name, getattr(self, name))
            if not value < limit:
                raise StackValueError(
                    name,
                    getattr(self, name),
                    f"a spread ≥ 0 and < {number(limit, 4)} % for a {self.distribution} distribution "
                    "(every drawn value must stay > 0)",
                )
            object.__setattr__(self, name, value)

    def describe(self) -> str:
        kind = "σ (normal, truncated at ±3σ)" if self.distribution == "normal" else "half-width (uniform)"
        return f"K ±{number(self.stiffness_pct, 6)} %, C/η ±{number(self.damping_pct, 6)} % {kind}, each element independently"


def _chunk_factors(spread: ParameterSpread, seed: int, chunk: int, rows: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Relative factors (rows, n) for K and for the damping of chunk ``chunk``."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(chunk,)))
    u = rng.random((2, rows, n))
    if spread.distribution == "normal":
        lo = special.ndtr(-NORMAL_TRUNCATION)
        x = special.ndtri(lo + u * (1.0 - 2.0 * lo))
    else:
        x = 2.0 * u - 1.0
    return 1.0 + spread.stiffness_pct / 100.0 * x[0], 1.0 + spread.damping_pct / 100.0 * x[1]


def draw_elements(stack: Stack, spread: ParameterSpread, draws: int, seed: int, n_columns: int | None = None):
    """The drawn element constants: K, C, η of shape (draws, n) [N/m, N·s/m, -]."""
    n = stack.n
    cols = n if n_columns is None else n_columns
    k_chunks, d_chunks = [], []
    for j in range(_n_chunks(draws)):
        a, b = _chunk_factors(spread, seed, j, _chunk_rows(draws, j), cols)
        k_chunks.append(a[:, :n])
        d_chunks.append(b[:, :n])
    fk, fd = np.concatenate(k_chunks), np.concatenate(d_chunks)
    return stack.stiffnesses * fk, stack.dampings * fd, stack.loss_factors * fd


def _n_chunks(draws: int) -> int:
    return -(-draws // DRAWS_PER_CHUNK)


def _chunk_rows(draws: int, j: int) -> int:
    return min(DRAWS_PER_CHUNK, draws - j * DRAWS_PER_CHUNK)


# -- batched metrics ----------------------------------------------------------------------
_ONE = np.ones(1)


def _db(masses, k, c, eta, freq):
    """Top-stage dB at ``freq`` (B, m) for rows (B, n), in blocks that keep work arrays small."""
    b, m = freq.shape
    out = np.empty((b, m))
    rows = max(1, _BLOCK_POINTS // max(m * k.shape[-1], 1))
    for r0 in range(0, b, rows):
        r1 = min(b, r0 + rows)
        mm = masses if masses.ndim == 1 else masses[r0:r1]
        if np.any(c[r0:r1]):
            z = element_stiffness(k[r0:r1], c[r0:r1], eta[r0:r1], TWO_PI * freq[r0:r1])
        else:  # no viscous term: z = K(1 + jη), the same at every frequency (broadcast along it)
            z = element_stiffness(k[r0:r1], c[r0:r1], eta[r0:r1], _ONE)[:1]
        out[r0:r1] = 20.0 * top_log10_magnitude(mm, z, freq[r0:r1])
    return out


def _chain(v, inv=None):
    """The chain's matrix of element constants v (B, n): v_i + v_{i+1} on the diagonal, −v_{i+1}
    beside it; scaled by M^-1/2 on both sides when ``inv`` = 1/√M (B, n) is given."""
    b, n = v.shape
    mat = np.zeros((b, n, n))
    idx = np.arange(n)
    mat[:, idx, idx] = v
    mat[:, idx[:-1], idx[:-1]] += v[:, 1:]
    mat[:, idx[:-1], idx[1:]] = -v[:, 1:]
    mat[:, idx[1:], idx[:-1]] = -v[:, 1:]
    return mat if inv is None else mat * inv[:, :, None] * inv[:, None, :]


def _modes(masses, k, c, eta, damping_ratios=True):
    """Undamped natural frequencies [Hz] (B, n), ascending, and modal damping ratios (B, n)
    (None unless ``damping_ratios``). Rows whose masses are all equal (every design of the
    design search without a head mass) take :func:`_unit_modes` scaled by :func:`_scaled_modes`:
    M^-1/2 K M^-1/2 = K/m has K's eigenvectors and its eigenvalues over m."""
    b, n = k.shape
    m = np.broadcast_to(masses, (b, n))
    if np.all(m == m[:, :1]):
        return _scaled_modes(m[:, :1], *_unit_modes(k, c, eta, damping_ratios))
    inv = 1.0 / np.sqrt(m)
    if not damping_ratios:
        return np.sqrt(np.clip(np.linalg.eigvalsh(_chain(k, inv)), 1e-300, None)) / TWO_PI, None
    w2, vec = np.linalg.eigh(_chain(k, inv))
    w = np.sqrt(np.clip(w2, 1e-300, None))
    # a term that is zero everywhere (no viscous or no hysteretic damping) adds exactly 0: skipped
    zeta = np.zeros((b, n))
    if np.any(c):
        zeta += np.einsum("bik,bij,bjk->bk", vec, _chain(c, inv), vec) / (2.0 * w)
    if np.any(eta):
        zeta += np.einsum("bik,bij,bjk->bk", vec, _chain(k * eta, inv), vec) / (2.0 * w2.clip(1e-300))
    return w / TWO_PI, zeta


def _unit_modes(k, c, eta, damping_ratios=True):
    """The chain on unit masses: eigenvalues λ of K [N/m] (B, n), ascending, and (when
    ``damping_ratios``) the modal projections φᵀCφ and φᵀ(ηK)φ (B, n) (None for a term that is
    zero everywhere), φ the orthonormal eigenvectors."""
    if not damping_ratios:
        return np.linalg.eigvalsh(_chain(k)), None
    lam, vec = np.linalg.eigh(_chain(k))
    cm = np.einsum("bik,bij,bjk->bk", vec, _chain(c), vec) if np.any(c) else None
    hm = np.einsum("bik,bij,bjk->bk", vec, _chain(k * eta), vec) if np.any(eta) else None
    return lam, (cm, hm)


def _scaled_modes(m, lam, damping):
    """Modes [Hz] and damping ratios of equal masses m [kg] from :func:`_unit_modes`' λ and
    ``damping``: ω² = λ/m, ζ = (φᵀCφ/m)/(2ω) + (φᵀηKφ/m)/(2ω²). ``m`` broadcasts against λ:
    (B, 1) for rows, or (p, 1, 1) designs against (r, n) draws for (p, r, n)."""
    w2 = lam / m
    w = np.sqrt(np.clip(w2, 1e-300, None))
    if damping is None:
        return w / TWO_PI, None
    cm, hm = damping
    zeta = np.zeros(w2.shape)
    if cm is not None:
        zeta += (cm / m) / (2.0 * w)
    if hm is not None:
        zeta += (hm / m) / (2.0 * w2.clip(1e-300))
    return w / TWO_PI, zeta


def _top_mode_bound_hz(masses, k):
    """An upper bound [Hz] (...,) on the highest undamped mode: Gershgorin's circles of
    M^-1/2 K M^-1/2 (tight for chains, whose spectrum fills the circles' span). ``masses`` and
    ``k`` have shape (..., n) and broadcast (designs (p, 1, n) against draws (r, n) give (p, r))."""
    m, k = np.broadcast_arrays(np.asarray(masses, dtype=float), np.asarray(k, dtype=float))
    upper = np.zeros_like(k)
    upper[..., :-1] = k[..., 1:]  # K_{i+1}: the element above mass i (none above the top)
    diag = (k + upper) / m
    coupling = k[..., 1:] / np.sqrt(m[..., :-1] * m[..., 1:])
    off = np.zeros_like(k)
    off[..., 1:] += coupling
    off[..., :-1] += coupling
    return np.sqrt((diag + off).max(axis=-1)) / TWO_PI


def _isolation_frequency(masses, k, c, eta, modes_hz, zeta, level_db):
    """Last frequency where dB = level (B,) [Hz] (module docstring). Without modes
    (``modes_hz`` None) the bracket starts above Gershgorin's bound on the highest mode; only
    draws whose level is reached below it have their modes computed."""
    b = k.shape[0]
    f_top = 1.05 * (_top_mode_bound_hz(masses, k) if modes_hz is None else modes_hz[:, -1])
    lo_u = np.log(f_top)
    d_lo = _db(masses, k, c, eta, f_top[:, None])[:, 0] - level_db
    result = np.full(b, np.nan)
    inside = d_lo < 0
    if np.any(inside) and modes_hz is None:  # the bound may lie far above the top mode: find it
        i = np.nonzero(inside)[0]
        mm = masses[i] if masses.ndim > 1 else masses
        modes_hz = np.zeros((b, k.shape[1]))
        zeta = np.zeros((b, k.shape[1]))
        modes_hz[i], zeta[i] = _modes(mm, k[i], c[i], eta[i])
        f_top[i] = 1.05 * modes_hz[i, -1]
        lo_u[i] = np.log(f_top[i])
        d_lo[i] = _db(mm, k[i], c[i], eta[i], f_top[i, None])[:, 0] - level_db
        inside = d_lo < 0
    if np.any(inside):
        result[inside] = _crossing_among_modes(masses, k, c, eta, modes_hz, zeta, level_db, inside, f_top)
    out = ~inside
    hi_u = lo_u.copy()
    d_hi = d_lo.copy()
    active = out.copy()
    for _ in range(40):  # ×4 per step: 1e24 in frequency at most
        if not np.any(active):
            break
        idx = np.nonzero(active)[0]
        hi_u[idx] += np.log(4.0)
        if np.any(hi_u[idx] > np.log(_v.MAX_FREQUENCY_HZ)):
            raise StackValueError(
                "isolation_db", level_db, f"a level the stacks reach below {number(_v.MAX_FREQUENCY_HZ, 6)} Hz"
            )
        d_hi[idx] = (
            _db(masses[idx] if masses.ndim > 1 else masses, k[idx], c[idx], eta[idx], np.exp(hi_u[idx])[:, None])[:, 0]
            - level_db
        )
        active[idx] = d_hi[idx] >= 0
        lo_u[idx] = np.where(d_hi[idx] >= 0, hi_u[idx], lo_u[idx])
        d_lo[idx] = np.where(d_hi[idx] >= 0, d_hi[idx], d_lo[idx])
    idx = np.nonzero(out)[0]
    result[idx] = _illinois(masses, k, c, eta, level_db, idx, lo_u[idx], hi_u[idx], d_lo[idx], d_hi[idx])
    return result


def _illinois(masses, k, c, eta, level_db, idx, a, bb, fa, fb):
    """Root of dB(e^u) − level in [a, b] (fa ≥ 0 > fb), Illinois regula falsi, per row."""
    a, bb, fa, fb = a.copy(), bb.copy(), fa.copy(), fb.copy()
    side = np.zeros(a.size, dtype=int)
    active = np.ones(a.size, dtype=bool)
    for _ in range(_ILLINOIS_ITERATIONS):
        if not np.any(active):
            break
        j = np.nonzero(active)[0]
        u = (a[j] * fb[j] - bb[j] * fa[j]) / (fb[j] - fa[j])
        u = np.where(np.isfinite(u), u, 0.5 * (a[j] + bb[j]))
        rows = idx[j]
        fu = _db(masses[rows] if masses.ndim > 1 else masses, k[rows], c[rows], eta[rows], np.exp(u)[:, None])[:, 0]
        fu -= level_db
        left = fu >= 0  # the root is above u
        # Illinois: halve the value kept twice on the same side
        a[j] = np.where(left, u, a[j])
        fa[j] = np.where(left, fu, np.where(side[j] == -1, fa[j] * 0.5, fa[j]))
        bb[j] = np.where(left, bb[j], u)
        fb[j] = np.where(left, np.where(side[j] == 1, fb[j] * 0.5, fb[j]), fu)
        side[j] = np.where(left, 1, -1)
        hit = np.abs(fu) < 1e-10  # dB: with slopes ≥ 1 dB per unit ln f, ≤ 1e-10 relative in f
        a[j] = np.where(hit, u, a[j])
        bb[j] = np.where(hit, u, bb[j])
        active[j] = ~hit & ((bb[j] - a[j]) > 1e-13 * np.maximum(1.0, np.abs(u)))
    return np.exp(0.5 * (a + bb))


def _crossing_among_modes(masses, k, c, eta, modes_hz, zeta, level_db, rows_mask, f_top):
    """The last crossing for draws whose level is reached below 1.05·f_n: a scan refined around
    every mode, then Illinois between the last point above the level and the next."""
    idx = np.nonzero(rows_mask)[0]
    lo = modes_hz[idx, 0] / 100.0
    base = np.exp(np.linspace(0.0, 1.0, 401)[None, :] * np.log(f_top[idx] / lo)[:, None]) * lo[:, None]
    refine = modal_refinement(modes_hz[idx], zeta[idx])
    grid = np.sort(np.concatenate([base, np.clip(refine, lo[:, None], f_top[idx, None])], axis=1), axis=1)
    mm = masses[idx] if masses.ndim > 1 else masses
    d = _db(mm, k[idx], c[idx], eta[idx], grid) - level_db
    above = d >= 0
    any_above = above.any(axis=1)
    last = grid.shape[1] - 1 - np.argmax(above[:, ::-1], axis=1)
    out = np.where(any_above, np.nan, lo)  # never above the level: the scan's lower edge, as isolation.py
    j = np.nonzero(any_above)[0]
    if j.size:
        li = last[j]
        ua, ub = np.log(grid[j, li]), np.log(grid[j, li + 1])
        out[j] = _illinois(masses, k, c, eta, level_db, idx[j], ua, ub, d[j, li], d[j, li + 1])
    return out


#: Points per mode of the response grid and how far they reach: f_k·exp(ζ_k sinh(T t)),
#: t uniform on [−1, 1], T = asinh(MODE_REACH/ζ_k). In t the resonance ζ/(ζ² + (ln f/f_k)²)
#: becomes 1/cosh-like and smooth, so the points crowd at the peak (spacing ≈ ζ·T/20 there)
#: and thin out geometrically to ±MODE_REACH in ln f. Against a converged reference (1601
#: points a mode, 400 a decade) the gap rms of Fig. 6-like, hysteretic and 8-stage stacks
#: came within 3e-4 with 41 points a mode and 20 a decade (about 250–450 points a draw
#: instead of the budget's ≈ 3 800); tests/vis_core/test_robustness.py holds it to 5e-4 of
#: vis_core.noise_budget.
MODE_POINTS = 41
MODE_REACH = 0.5
BACKGROUND_POINTS_PER_DECADE = 20


def _base_points(lo, hi, b: int) -> np.ndarray:
    """The coarse log grid of :func:`_response_grid`, (B, nb) [Hz]."""
    lo = np.broadcast_to(np.asarray(lo, dtype=float), (b,))
    hi = np.broadcast_to(np.asarray(hi, dtype=float), (b,))
    decades = np.log10(hi / lo)
    nb = int(np.ceil(decades.max() * BACKGROUND_POINTS_PER_DECADE)) + 1
    return lo[:, None] * (hi / lo)[:, None] ** np.linspace(0.0, 1.0, nb)[None, :]


def _mode_points(modes_hz, zeta, lo, hi, cols=slice(None)) -> np.ndarray:
    """MODE_POINTS points at each of the given modes, clipped to [lo, hi], (B, k·MODE_POINTS) [Hz]:
    point by point the same values for any subset of the modes, or of the points (``cols``, the
    points' indices: (B, k·len(cols)))."""
    b = modes_hz.shape[0]
    lo = np.broadcast_to(np.asarray(lo, dtype=float), (b,))
    hi = np.broadcast_to(np.asarray(hi, dtype=float), (b,))
    z = np.clip(zeta, 1e-6, 1.0)
    t = np.linspace(-1.0, 1.0, MODE_POINTS)[cols]
    reach = np.arcsinh(MODE_REACH / z)
    pts = modes_hz[:, :, None] * np.exp(z[:, :, None] * np.sinh(reach[:, :, None] * t))
    return np.clip(pts.reshape(b, -1), lo[:, None], hi[:, None])


def _response_grid(modes_hz, zeta, lo, hi):
    """Per-row sorted grid (B, m) [Hz] on [lo, hi]: a coarse log grid plus MODE_POINTS per mode."""
    base = _base_points(lo, hi, modes_hz.shape[0])
    return np.sort(np.concatenate([base, _mode_points(modes_hz, zeta, lo, hi)], axis=1), axis=1)


def _log10_response(masses, k, c, eta, freq):
    """log10|X_n/Y0| at ``freq`` (B, m), blocked so that work arrays stay small."""
    return _db(masses, k, c, eta, freq) / 20.0


def _golden_peak(masses, k, c, eta, lo, hi):
    """Golden-section maximum of the top-stage dB in ln f on [lo, hi] (B,), every row at once."""
    a, bb = np.log(lo), np.log(hi)
    g = (np.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = bb - g * (bb - a), a + g * (bb - a)

    def db(x):
        return _db(masses, k, c, eta, np.exp(x)[:, None])[:, 0]

    f1v, f2v = db(x1), db(x2)
    for _ in range(_GOLDEN_ITERATIONS):
        right = f2v > f1v
        a = np.where(right, x1, a)
        bb = np.where(right, bb, x2)
        x1n = np.where(right, x2, bb - g * (bb - a))
        x2n = np.where(right, a + g * (bb - a), x1)
        fnew = db(np.where(right, x2n, x1n))
        f1v, f2v = np.where(right, f2v, fnew), np.where(right, fnew, f1v)
        x1, x2 = x1n, x2n
    return np.where(f1v > f2v, np.exp(x1), np.exp(x2)), np.maximum(f1v, f2v)


def _main_peak(masses, k, c, eta, grid, log_t, modes_hz):
    """Largest top-stage response (B,) [Hz], (B,) [dB]: the grid's maximum refined by golden
    section between its neighbours. Rows whose maximum sits at the grid's lower edge (heavy
    damping moves a viscous peak below f_1, or there is no peak at all) are searched again
    down to f_1·1e-4, as vis_core.sweeps does."""
    b = k.shape[0]
    rows = np.arange(b)
    best = np.argmax(log_t, axis=1)
    lo = grid[rows, np.maximum(best - 1, 0)]
    hi = grid[rows, np.minimum(best + 1, grid.shape[1] - 1)]
    edge = np.nonzero(best == 0)[0]
    if edge.size:
        wide = modes_hz[edge, :1] * np.geomspace(1e-4, 1.0, 161)[None, :]
        wide = np.concatenate([wide, grid[edge]], axis=1)
        mm = masses[edge] if masses.ndim > 1 else masses
        wdb = _db(mm, k[edge], c[edge], eta[edge], wide)
        wb = np.argmax(wdb, axis=1)
        r = np.arange(edge.size)
        lo[edge] = wide[r, np.maximum(wb - 1, 0)]
        hi[edge] = wide[r, np.minimum(wb + 1, wide.shape[1] - 1)]
    f_pk, db_pk = _golden_peak(masses, k, c, eta, lo, hi)
    grid_db = 20.0 * log_t[rows, best]
    keep_grid = grid_db > db_pk
    return np.where(keep_grid, grid[rows, best], f_pk), np.where(keep_grid, grid_db, db_pk)


def _gap_rms(grid, log_t, floor: FloorSpectrum, head_f0, head_q):
    """Gap rms [m] (B,) over the floor's range: S_gap = |H|²|T|²S_floor integrated per segment
    with the budget's rule (vis_core.budget): exact for the power law through each pair."""
    return np.sqrt(_gap_power(grid, log_t, floor, head_f0, head_q))


def _gap_power(grid, log_t, floor: FloorSpectrum, head_f0, head_q, nodes=None):
    """Gap rms² [m²] (B,) on the rows' grids (B, m) with the budget's rule: the power law
    through each pair of neighbours integrated exactly (vis_core/_integration.py).

    In u = ln f the rule's segment is G = f·S_gap exponential in u, so its integral is
    Δu times the logarithmic mean of its ends, Δu·G_max·(1 − e^{−|d|})/|d| with
    d = ln G_2 − ln G_1: the same number as the budget's S_1 f_1 [(f_2/f_1)^(b+1) − 1]/(b+1),
    from ln S_floor (the floor's log–log interpolant), ln |H|² and ln |T|² = 2 ln 10 · log_t
    without leaving the log domain (two transcendental functions a point fewer, and no
    underflow of |T|²). A floor with zeros, a grid outside the floor's range (where the
    budget takes the trapezoid against its zero) or a value that is not finite take the
    budget's own rule. Rows are taken in blocks of :data:`_GAP_BLOCK_POINTS` points, so that
    the work arrays stay in cache (twice as fast as whole arrays; the same numbers, row for row).
    ``nodes``: (ln f, ln S) of the floor's interpolant, default its whole table
    (:func:`_floor_log_nodes` gives the same interpolant on fewer nodes).
    """
    f_floor, s_floor = floor.freq_hz, floor.displacement_psd
    fast = bool(np.all(s_floor > 0)) and grid.min() >= f_floor[0] and grid.max() <= f_floor[-1]
    b, m = grid.shape
    if fast:
        uf, lsf = (np.log(f_floor), np.log(s_floor)) if nodes is None else nodes
        power = np.empty(b)
        rows = max(1, _GAP_BLOCK_POINTS // max(m, 1))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
            for r0 in range(0, b, rows):
                g = grid[r0 : r0 + rows]
                u = np.log(g)
                ln_g = np.interp(u, uf, lsf)
                ln_g += u
                r2 = (g / head_f0) ** 2
                ln_g += np.log(r2 * r2 / ((1.0 - r2) ** 2 + r2 / head_q**2))
                ln_g += _TWO_LN10 * log_t[r0 : r0 + rows]
                power[r0 : r0 + rows] = _log_segments(u[:, :-1], u[:, 1:], ln_g[:, :-1], ln_g[:, 1:]).sum(axis=1)
        bad = ~np.isfinite(power)
        if not np.any(bad):
            return power
    else:
        power = np.empty(b)
        bad = np.ones(b, dtype=bool)
    g, lt = grid[bad], log_t[bad]
    rr = (g / head_f0) ** 2
    sf = floor.resample(g.ravel(), outside="zero").reshape(g.shape)
    with np.errstate(under="ignore"):
        h2 = rr * rr / ((1.0 - rr) ** 2 + rr / head_q**2)
        gap = h2 * sf * 10.0 ** (2.0 * lt)
    power[bad] = _segment_integrals(g, gap).sum(axis=1)
    return power


#: Points per block of :func:`_gap_power` (about 30 work arrays of 256 KB: within a core's cache).
_GAP_BLOCK_POINTS = 32768


def _floor_log_nodes(floor: FloorSpectrum) -> tuple[np.ndarray, np.ndarray]:
    """(ln f, ln S) of the floor's log–log interpolant on fewer of its nodes, with the same values
    to 1e-13 (absolute in ln S, i.e. 1e-13 relative in S): a run of interior nodes where the slope
    does not change is dropped if the chord across it passes within 1e-13 of each of them (a
    criterion floor, a power law tabulated on 1 844 points, keeps its two ends; a measured floor
    keeps nearly all). Both interpolants are linear between the kept nodes' neighbours, so the
    largest difference is at a dropped node: checked there. Only the gap-noise search's partial
    sums use it: they decide only outside :data:`_VERDICT_MARGIN` (1e-9) of the target."""
    u, ls = np.log(floor.freq_hz), np.log(floor.displacement_psd)
    if not np.all(np.isfinite(ls)) or u.size < 3:
        return u, ls
    slope = np.diff(ls) / np.diff(u)
    same = np.abs(np.diff(slope)) <= 1e-9 * np.maximum(1.0, np.abs(slope[1:]))  # candidates (interior 1 … N−2)
    keep = np.ones(u.size, dtype=bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], same.astype(np.int8), [0]])))
    for a, b in zip(edges[::2] + 1, edges[1::2] + 1):  # interior nodes a … b−1, chord from a−1 to b
        chord = ls[a - 1] + (ls[b] - ls[a - 1]) * (u[a:b] - u[a - 1]) / (u[b] - u[a - 1])
        if np.max(np.abs(chord - ls[a:b])) <= 1e-13:
            keep[a:b] = False
    return u[keep], ls[keep]


_TWO_LN10 = 2.0 * np.log(10.0)


@dataclass(frozen=True)
class _Settings:
    level_db: float
    floor: FloorSpectrum | None
    head_f0: float
    head_q: float
    requirement: AttenuationRequirement | GapNoiseRequirement
    metrics: tuple
    #: The floor's interpolant on fewer nodes (:func:`_floor_log_nodes`), for the search's partial sums.
    floor_nodes: tuple | None = None


def _chunk_metrics(masses, k, c, eta, s: _Settings) -> dict:
    if {"gap", "peak"} & set(s.metrics):
        modes_hz, zeta = _modes(masses, k, c, eta)
    else:  # the isolation frequency alone needs only a bound on the highest mode
        modes_hz, zeta = None, None
    out = {}
    if "isolation" in s.metrics:
        out["isolation_frequency_hz"] = _isolation_frequency(masses, k, c, eta, modes_hz, zeta, s.level_db)
    if "gap" in s.metrics or "peak" in s.metrics:
        if s.floor is not None:  # one grid for both: the floor's range, resolved at every mode
            lo, hi = s.floor.freq_hz[0], s.floor.freq_hz[-1]
        else:
            lo, hi = modes_hz[:, 0] / 30.0, modes_hz[:, -1] * 3.0
        grid = _response_grid(modes_hz, zeta, lo, hi)
        log_t = _log10_response(masses, k, c, eta, grid)
        if "gap" in s.metrics:
            assert s.floor is not None  # _settings refuses the gap metric without a floor
            out["gap_rms_m"] = _gap_rms(grid, log_t, s.floor, s.head_f0, s.head_q)
        if "peak" in s.metrics:
            outside = (modes_hz[:, 0] / 30.0 < grid[:, 0]) | (modes_hz[:, -1] * 3.0 > grid[:, -1])
            if s.floor is not None and np.any(outside):  # modes beyond the floor's range: their own grid
                o = np.nonzero(outside)[0]
                g_o = _response_grid(modes_hz[o], zeta[o], modes_hz[o, 0] / 30.0, modes_hz[o, -1] * 3.0)
                mm = masses[o] if masses.ndim > 1 else masses
                f_o, d_o = _main_peak(
                    mm, k[o], c[o], eta[o], g_o, _log10_response(mm, k[o], c[o], eta[o], g_o), modes_hz[o]
                )
            f_pk, d_pk = _main_peak(masses, k, c, eta, grid, log_t, modes_hz)
            if s.floor is not None and np.any(outside):
                f_pk[o], d_pk[o] = f_o, d_o
            out["main_peak_hz"], out["main_peak_db"] = f_pk, d_pk
    req = s.requirement
    if isinstance(req, AttenuationRequirement):
        if req.at_and_above:  # max dB above f_req ≤ −A ⇔ the last crossing of −A lies at or below f_req
            if "isolation_frequency_hz" in out and s.level_db == -req.attenuation_db:
                iso = out["isolation_frequency_hz"]
            else:
                iso = _isolation_frequency(masses, k, c, eta, modes_hz, zeta, -req.attenuation_db)
            out["passes"] = iso <= req.freq_hz
        else:
            f = np.full((k.shape[0], 1), req.freq_hz)
            out["passes"] = _db(masses, k, c, eta, f)[:, 0] <= -req.attenuation_db
    else:
        out["passes"] = out["gap_rms_m"] <= req.target_m
    return out


def _mc_chunk(stack: Stack, spread: ParameterSpread, seed: int, chunk: int, draws: int, settings: _Settings) -> dict:
    """One chunk of draws: the unit of work run locally or on a Dask worker."""
    rows = _chunk_rows(draws, chunk)
    fk, fd = _chunk_factors(spread, seed, chunk, rows, stack.n)
    k = stack.stiffnesses * fk
    c = stack.dampings * fd
    eta = stack.loss_factors * fd
    out = _chunk_metrics(stack.masses, k, c, eta, settings)
    out.update(stiffnesses=k, dampings=c, loss_factors=eta)
    return out


# -- running chunks: here or on Dask -------------------------------------------------------------
def _map_chunks(fn, args_list, scheduler):
    """[fn(*args) for args in args_list], in order, here or on a Dask cluster.

    ``scheduler``: None (this process), ``"local"`` (a dask.distributed LocalCluster for the
    call), a scheduler address such as ``"tcp://10.0.0.5:8786"``, or a dask.distributed Client.
    """
    if scheduler is None:
        return [fn(*args) for args in args_list]
    try:
        from dask import distributed
    except ImportError:
        raise StackValueError("scheduler", scheduler, "None, or Dask installed (pip install 'stm-vis[dask]')") from None
    if isinstance(scheduler, distributed.Client):
        client, owned = scheduler, False
    elif scheduler == "local":
        client, owned = (
            distributed.Client(
                distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None)
            ),
            True,
        )
    elif isinstance(scheduler, str) and "://" in scheduler:
        client, owned = distributed.Client(scheduler), True
    else:
        raise StackValueError(
            "scheduler",
            scheduler,
            "None, 'local', a scheduler address like 'tcp://host:8786', or a dask.distributed.Client",
        )
    try:
        futures = [client.submit(fn, *args, pure=False) for args in args_list]
        return client.gather(futures)
    finally:
        if owned:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()


# -- results --------------------------------------------------------------------------------------
def pass_probability(passes) -> tuple[float, float, tuple[float, float]]:
    """p̂ = k/N, its standard error √(p̂(1 − p̂)/N) and Wilson's 95 % interval (Wilson 1927)."""
    arr = np.asarray(passes, dtype=bool)
    n = arr.size
    if n == 0:
        raise StackValueError("passes", passes, "at least one draw")
    p = float(arr.mean())
    z2 = _Z95**2
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = _Z95 / (1 + z2 / n) * np.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    lo = 0.0 if p == 0 else float(max(0.0, centre - half))  # exact ends: rounding would leave 1 − 1e-16
    hi = 1.0 if p == 1 else float(min(1.0, centre + half))
    return p, float(np.sqrt(p * (1 - p) / n)), (lo, hi)


@dataclass(frozen=True, eq=False)
class RobustnessResult:
    """Monte Carlo of one design over the spread of its rubber.

    Attributes
    ----------
    stack : Stack
        The design (nominal values).
    spread : ParameterSpread
    seed : int
        Reproduces the draws (with the same number of draws).
    draws : int
    stiffnesses, dampings, loss_factors : ndarray, shape (draws, n)
        The drawn element constants [N/m], [N·s/m], [-].
    isolation_frequency_hz : ndarray, shape (draws,)
        Last frequency where the top stage crosses ``isolation_db`` [Hz].
    isolation_db : float
        Its level [dB].
    main_peak_hz, main_peak_db : ndarray, shape (draws,)
        The largest response: where [Hz] and how high [dB].
    gap_rms_m : ndarray, shape (draws,)
        Gap rms [m] on ``floor_label`` with the head (``head_f0_hz``, ``head_q``), over ``gap_band_hz``.
    gap_band_hz : tuple of float
        The band of the gap rms [Hz]: the floor spectrum's range.
    passes : ndarray of bool, shape (draws,)
        The draw meets ``requirement``.
    requirement : str
    probability : float
        Fraction of draws that pass.
    probability_stderr : float
        √(p(1 − p)/N).
    probability_interval : tuple of float
        Wilson's 95 % interval.
    nominal : dict
        The same metrics for the design itself (keys as the arrays, plus "passes").
    floor_label : str
    head_f0_hz, head_q : float
    """

    stack: Stack
    spread: ParameterSpread
    seed: int
    draws: int
    stiffnesses: np.ndarray
    dampings: np.ndarray
    loss_factors: np.ndarray
    isolation_frequency_hz: np.ndarray
    isolation_db: float
    main_peak_hz: np.ndarray
    main_peak_db: np.ndarray
    gap_rms_m: np.ndarray
    gap_band_hz: tuple
    passes: np.ndarray
    requirement: str
    probability: float
    probability_stderr: float
    probability_interval: tuple
    nominal: dict
    floor_label: str
    head_f0_hz: float
    head_q: float

    METRICS = ("isolation_frequency_hz", "main_peak_hz", "main_peak_db", "gap_rms_m")

    def quantiles(self, q=(0.05, 0.5, 0.95)) -> dict:
        """Metric name → its quantiles at ``q`` (fractions) [the metric's unit]."""
        qq = _v.as_float_array("q", q, ndim=1)
        if np.any((qq < 0) | (qq > 1)):
            raise StackValueError("q", q, "fractions within 0–1")
        return {m: np.quantile(getattr(self, m), qq) for m in self.METRICS}

    def histogram(self, metric: str, bins: int = 30) -> tuple[np.ndarray, np.ndarray]:
        """(counts, edges) of one metric: fixed ``bins`` bins over its range (log-spaced for
        frequencies and the rms, linear for dB): what the page draws."""
        if metric not in self.METRICS:
            raise StackValueError("metric", metric, f"one of {self.METRICS}")
        nb = _v.as_positive_int("bins", bins, maximum=1000)
        x = getattr(self, metric)
        x = x[np.isfinite(x)]
        if x.size == 0:
            return np.zeros(nb, dtype=int), np.linspace(0.0, 1.0, nb + 1)
        lo, hi = float(x.min()), float(x.max())
        if metric == "main_peak_db":
            edges = np.linspace(lo, hi if hi > lo else lo + 1.0, nb + 1)
        else:
            edges = np.geomspace(lo, hi if hi > lo else lo * 1.01, nb + 1)
        counts, edges = np.histogram(x, edges)
        return counts, edges


def _requirement_and_settings(requirement, floor, head_f0_hz, head_q, isolation_db, metrics):
    req = AttenuationRequirement() if requirement is None else requirement
    if isinstance(req, GapNoiseRequirement):
        fl, f0, q = req.floor, req.head_f0_hz, req.head_q
    elif isinstance(req, AttenuationRequirement):
        fl = floor if isinstance(floor, FloorSpectrum) or floor is None else criterion_spectrum(floor)
        f0 = _v.positive_scalar("head_f0_hz", head_f0_hz)
        q = _v.positive_scalar("head_q", head_q)
    else:
        raise StackValueError("requirement", requirement, "an AttenuationRequirement or a GapNoiseRequirement")
    if fl is not None and not isinstance(fl, FloorSpectrum):
        raise StackValueError("floor", floor, "a FloorSpectrum, a criterion name such as 'VC-C', or None")
    if isolation_db is None:
        level = -req.attenuation_db if isinstance(req, AttenuationRequirement) else DEFAULT_ISOLATION_DB
    else:
        level = _v.finite_scalar("isolation_db", isolation_db)
        if level >= 0:
            raise StackValueError("isolation_db", isolation_db, "a level below 0 dB")
    need = set(metrics)
    if isinstance(req, GapNoiseRequirement):
        need.add("gap")
    elif req.at_and_above:
        need.add("isolation")
    if "gap" in need and fl is None:
        raise StackValueError("floor", floor, "a floor for the gap rms (a FloorSpectrum or a criterion name)")
    nodes = _floor_log_nodes(fl) if isinstance(req, GapNoiseRequirement) and fl is not None else None
    return req, _Settings(float(level), fl, float(f0), float(q), req, tuple(sorted(need)), nodes)


def _seed(seed) -> int:
    if seed is None:
        entropy = np.random.SeedSequence().entropy
        assert isinstance(entropy, int)  # made without entropy, a SeedSequence draws a 128-bit int
        return entropy
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise StackValueError("seed", seed, "an integer ≥ 0, or None for a fresh one (recorded in the result)")
    return int(seed)


def monte_carlo(
    stack: Stack,
    spread: ParameterSpread | None = None,
    requirement=None,
    *,
    draws: int = ROBUSTNESS_DRAWS,
    seed: int | None = ROBUSTNESS_SEED,
    floor="VC-C",
    head_f0_hz: float = PAPER_HEAD_F0_HZ,
    head_q: float = DEFAULT_HEAD_Q,
    isolation_db: float | None = None,
    scheduler=None,
) -> RobustnessResult:
    """Isolation frequency, main peak, gap rms and pass probability over the rubber's spread.

    Parameters
    ----------
    stack : Stack
        The design; its K_i, C_i and η_i are the centres of the draws, its masses are kept.
    spread : ParameterSpread, optional
        Default 10 % on K and 20 % on C/η, normal.
    requirement : AttenuationRequirement or GapNoiseRequirement, optional
        What "passing" means; default ``AttenuationRequirement()`` (120 dB at and above 800 Hz).
    draws : int
        Number of draws (default 1000).
    seed : int or None
        Seed of the draws (default 0); None draws a fresh one, kept in the result.
    floor : str, FloorSpectrum or None
        Floor of the gap rms (default "VC-C"); a GapNoiseRequirement brings its own.
    head_f0_hz, head_q : float
        The STM head of the gap rms [Hz], [-] (a GapNoiseRequirement brings its own).
    isolation_db : float, optional
        Level of the isolation frequency [dB]; default the attenuation requirement's, or −120.
    scheduler : None, "local", str or dask.distributed.Client
        Where the chunks run: here (None), on a local Dask cluster, on the Dask scheduler at
        this address, or on this client. The results are the same for the same seed.

    Returns
    -------
    RobustnessResult
    """
    stack = _check_stack(stack)
    spread = ParameterSpread() if spread is None else spread
    if not isinstance(spread, ParameterSpread):
        raise StackValueError("spread", spread, "a vis_core.ParameterSpread")
    n_draws = _v.as_positive_int("draws", draws, maximum=MAX_DRAWS)
    s = _seed(seed)
    gap_wanted = ("gap",) if floor is not None or isinstance(requirement, GapNoiseRequirement) else ()
    req, settings = _requirement_and_settings(
        requirement, floor, head_f0_hz, head_q, isolation_db, ("isolation", "peak") + gap_wanted
    )
    args = [(stack, spread, s, j, n_draws, settings) for j in range(_n_chunks(n_draws))]
    parts = _map_chunks(_mc_chunk, args, scheduler)
    cat = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    nominal = _chunk_metrics(
        stack.masses, stack.stiffnesses[None], stack.dampings[None], stack.loss_factors[None], settings
    )
    p, se, ci = pass_probability(cat["passes"])
    n_nan = np.full(n_draws, np.nan)
    return RobustnessResult(
        stack=stack,
        spread=spread,
        seed=s,
        draws=n_draws,
        stiffnesses=cat["stiffnesses"],
        dampings=cat["dampings"],
        loss_factors=cat["loss_factors"],
        isolation_frequency_hz=cat["isolation_frequency_hz"],
        isolation_db=settings.level_db,
        main_peak_hz=cat["main_peak_hz"],
        main_peak_db=cat["main_peak_db"],
        gap_rms_m=cat.get("gap_rms_m", n_nan),
        gap_band_hz=(float(settings.floor.freq_hz[0]), float(settings.floor.freq_hz[-1]))
        if settings.floor
        else (float("nan"), float("nan")),
        passes=cat["passes"],
        requirement=req.describe(),
        probability=p,
        probability_stderr=se,
        probability_interval=ci,
        nominal={key: (bool(v[0]) if key == "passes" else float(v[0])) for key, v in nominal.items()},
        floor_label=settings.floor.label if settings.floor else "",
        head_f0_hz=settings.head_f0,
        head_q=settings.head_q,
    )


def metrics_one_by_one(result: RobustnessResult, floor=None) -> dict:
    """The same metrics draw by draw through the public single-stack API: the plain loop.

    For each draw: :func:`vis_core.isolation_frequency`, :func:`vis_core.main_peak` and
    :func:`vis_core.noise_budget` on its own :class:`Stack` — independent code paths (Brent's
    method on a 400-per-decade grid, golden section, the budget's own grid), used to check
    :func:`monte_carlo` and as the baseline of its benchmark. ``floor`` is the floor of the
    gap rms (default: VC-C, or the requirement's; pass the same as to :func:`monte_carlo`).
    """
    import warnings

    from .budget import noise_budget
    from .isolation import isolation_frequency
    from .sweeps import main_peak

    fl = (
        criterion_spectrum("VC-C")
        if floor is None
        else (floor if isinstance(floor, FloorSpectrum) else criterion_spectrum(floor))
    )
    out = {
        key: np.empty(result.draws) for key in ("isolation_frequency_hz", "main_peak_hz", "main_peak_db", "gap_rms_m")
    }
    for i in range(result.draws):
        st = Stack(result.stack.masses, result.stiffnesses[i], result.dampings[i], result.loss_factors[i])
        out["isolation_frequency_hz"][i] = isolation_frequency(st, result.isolation_db)
        out["main_peak_hz"][i], out["main_peak_db"][i] = main_peak(st)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # "floor does not reach the fundamental"
            out["gap_rms_m"][i] = noise_budget(st, fl, result.head_f0_hz, result.head_q).gap_rms
    return out


# -- the design search, ranked by the probability of passing ----------------------------------
@dataclass(frozen=True, eq=False)
class RobustDesignSearchResult:
    """Every design of a :func:`vis_core.design_search`, with its probability of passing.

    Attributes
    ----------
    search : DesignSearchResult
        The nominal search (masses, margins, isolation frequencies …), index for index.
    probability : ndarray, shape (N,)
        Fraction of draws that pass (NaN for designs over the mass limit, not simulated).
    probability_stderr : ndarray, shape (N,)
        √(p(1 − p)/draws).
    probability_low, probability_high : ndarray, shape (N,)
        Wilson's 95 % interval.
    min_probability : float
        The robustness requirement (e.g. 0.95).
    meets : ndarray of bool, shape (N,)
        Feasible and probability ≥ min_probability.
    best_index : int or None
        The lightest design that meets it (ties → fewer stages).
    ranking : ndarray of int, shape (N_feasible,)
        Feasible designs by probability, highest first (ties → lighter first).
    draws, seed : int
    spread : ParameterSpread
    requirement : str
    """

    search: DesignSearchResult
    probability: np.ndarray
    probability_stderr: np.ndarray
    probability_low: np.ndarray
    probability_high: np.ndarray
    min_probability: float
    meets: np.ndarray
    best_index: int | None
    ranking: np.ndarray
    draws: int
    seed: int
    spread: ParameterSpread
    requirement: str

    def __len__(self):
        return len(self.search)

    def stack(self, index: int) -> Stack:
        """The nominal :class:`Stack` of design ``index``."""
        return self.search.stack(index)

    @property
    def best_stack(self) -> Stack | None:
        return None if self.best_index is None else self.stack(self.best_index)

    def to_records(self) -> list[dict]:
        """The nominal search's records with probability, its interval and ``meets`` added."""
        recs = self.search.to_records()
        for i, r in enumerate(recs):
            r.update(
                probability=float(self.probability[i]),
                probability_stderr=float(self.probability_stderr[i]),
                probability_low=float(self.probability_low[i]),
                probability_high=float(self.probability_high[i]),
                meets=bool(self.meets[i]),
                best=i == self.best_index,
            )
        return recs


def _search_chunk(
    masses: np.ndarray,
    rubber,
    spread: ParameterSpread,
    seed: int,
    chunk: int,
    draws: int,
    max_stages: int,
    settings: _Settings,
) -> np.ndarray:
    """Passes (p, rows) for p designs of one n (masses (p, n)) and chunk ``chunk`` of the draws.

    Common random numbers: every design sees the same relative factors (the first n of
    ``max_stages`` columns), so that designs are compared on the same rubber pieces. An
    attenuation requirement is decided for all designs × draws at once by
    :func:`_attenuation_verdicts`; a gap-noise one needs each draw's gap rms.
    """
    p, n = masses.shape
    rows = _chunk_rows(draws, chunk)
    fk, fd = _chunk_factors(spread, seed, chunk, rows, max_stages)
    k = rubber.stiffness * fk[:, :n]
    c = rubber.damping * fd[:, :n]
    eta = rubber.loss_factor * fd[:, :n]
    if isinstance(settings.requirement, AttenuationRequirement):
        return _attenuation_verdicts(masses, k, c, eta, settings.requirement)
    equal = bool(np.all(masses == masses[:, :1]))
    assert settings.floor is not None
    if equal and not np.any(c) and np.all(settings.floor.displacement_psd > 0):
        return _hysteretic_gap_verdicts(masses[:, 0], k, c, eta, settings)  # |T| a function of f·√m alone
    m = np.repeat(masses, rows, axis=0)
    tile = (p, 1)
    modes = None
    if equal:  # equal masses: one eigen-solve per draw for every design
        lam, damping = _unit_modes(k, c, eta)
        mp = masses[:, :1, None]  # (p, 1, 1) against (r, n): the same values as _modes row by row
        f, z = _scaled_modes(mp, lam[None], tuple(None if d is None else d[None] for d in damping))
        modes = (f.reshape(p * rows, n), z.reshape(p * rows, n))
    kt, ct, et = np.tile(k, tile), np.tile(c, tile), np.tile(eta, tile)
    return _gap_verdicts(m, kt, ct, et, settings, modes).reshape(p, rows)


#: The runs of the full grid that :func:`_gap_verdicts` sums first, stage by stage, by index of
#: the first mode's MODE_POINTS points: its peak (three points, t within ±0.05: a pair failing by
#: orders of magnitude, as every viscous pair of the benchmark does, fails there), its centre (t
#: within ±0.3, about its half-power band for ζ from 0.02 to 0.15), then the rest of its points.
_CENTRE_RUN = (19, 21)
_FIRST_MODE_STAGES = (
    (_CENTRE_RUN,),
    ((14, _CENTRE_RUN[0]), (_CENTRE_RUN[1], 26)),
    ((0, 14), (26, MODE_POINTS - 1)),
)

#: Relative margin of a verdict from a partial sum: a partial sum is rejected only when it
#: exceeds target² by more than this (the full sum's terms, summed in another order and with
#: their frequencies recomputed, agree with the partial's to ~1e-14 relative).
_VERDICT_MARGIN = 1e-9


def _gap_verdicts(masses, k, c, eta, s: _Settings, modes=None) -> np.ndarray:
    """Gap rms ≤ target? (B,) for rows (B, n): the verdicts of :func:`_chunk_metrics`, with what
    provably fails rejected first.

    The gap rms² is a sum of per-segment integrals over the row's grid (:func:`_response_grid`),
    each ≥ 0. The grid's points between any two of its points are a contiguous run of it, and
    their segments are segments of the full sum: their integral is a lower bound of it. The
    runs taken here lie among the first mode's MODE_POINTS points (spanning f_1·e^{±MODE_REACH}):
    the points there are the first mode's own, the coarse grid's and the second mode's that fall
    inside, built from the same expressions as the full grid's, point for point the same values
    (a row where a third mode's points reach into the first mode's goes to its whole grid). The
    centre of the first mode comes first (:data:`_CENTRE_RUN`), then the rest of its points, each
    time only for the rows still open: where the sum so far exceeds target² (a floor that falls
    with frequency puts most of the gap's power at the fundamental) the row fails whatever the
    rest holds. Only the other rows are evaluated on their whole grid, with the same code as
    :func:`_chunk_metrics`, so the verdicts are its verdicts. ``modes``: the rows' (modes [Hz],
    damping ratios), the values :func:`_modes` gives them, when the caller has them already.
    """
    req = s.requirement
    assert s.floor is not None and isinstance(req, GapNoiseRequirement)
    floor = s.floor
    lo, hi = floor.freq_hz[0], floor.freq_hz[-1]
    b, n = k.shape
    limit = req.target_m**2 * (1.0 + _VERDICT_MARGIN)
    modes_hz, zeta = _modes(masses, k, c, eta) if modes is None else modes
    nodes = s.floor_nodes
    ends = _mode_points(modes_hz[:, :1], zeta[:, :1], lo, hi, [0, MODE_POINTS - 1])  # the first mode's span
    base = _base_points(lo, hi, 1)[0]
    ok = np.ones(b, dtype=bool)
    if n > 2:  # a third mode's points inside the first mode's: that row takes its whole grid
        ok = modes_hz[:, 2] * np.exp(-MODE_REACH) * (1.0 - 1e-9) > ends[:, 1]
    open_rows = ok.copy()
    power = np.zeros(b)
    for runs in _FIRST_MODE_STAGES:
        r = np.nonzero(open_rows)[0]
        if r.size == 0:
            break
        mm = masses[r] if masses.ndim > 1 else masses
        for i0, i1 in runs:  # only the first mode's points i0 … i1, and the second's where they reach
            first = _mode_points(modes_hz[r, :1], zeta[r, :1], lo, hi, slice(i0, i1 + 1))
            pts = _run_points(first, 0, i1 - i0, _second_mode_candidates(modes_hz[r], zeta[r], lo, hi, first), base)
            power[r] += _gap_power(pts, _log10_response(mm, k[r], c[r], eta[r], pts), floor, s.head_f0, s.head_q, nodes)
        open_rows[r] = power[r] <= limit
    # the rows whose first mode's span is summed and still open: the rest of their grid, the
    # part above the span first (the higher modes: most of what is left), one mode's worth of
    # points at a time, each row dropped as soon as its sum exceeds target²
    target2 = req.target_m**2
    reference = ~ok  # rows summed on their whole grid as _chunk_metrics sums it
    passes = np.zeros(b, dtype=bool)
    rest = np.nonzero(ok & (power <= limit))[0]
    if rest.size:
        grid = _response_grid(modes_hz[rest], zeta[rest], lo, hi)
        for part in _grid_parts(grid, ends[rest, 0], ends[rest, 1]):
            j = np.nonzero(power[rest] <= limit)[0]
            if j.size == 0:
                break
            r = rest[j]
            pts = part[j]
            mm = masses[r] if masses.ndim > 1 else masses
            power[r] += _gap_power(pts, _log10_response(mm, k[r], c[r], eta[r], pts), floor, s.head_f0, s.head_q, nodes)
        total = power[rest]
        passes[rest] = total <= target2 * (1.0 - _VERDICT_MARGIN)
        # a sum within rounding of target² is summed again, whole
        reference[rest] = ~passes[rest] & (total <= limit)
    r = np.nonzero(reference)[0]
    if r.size:
        mm = masses[r] if masses.ndim > 1 else masses
        g = _response_grid(modes_hz[r], zeta[r], lo, hi)
        rms = _gap_rms(g, _log10_response(mm, k[r], c[r], eta[r], g), floor, s.head_f0, s.head_q)
        passes[r] = rms <= req.target_m
    return passes


def _second_mode_candidates(modes_hz, zeta, lo, hi, first) -> np.ndarray:
    """The second mode's points that may lie within the run ``first`` (B, w) of the first mode's
    points, (B, j) [Hz]: its lowest ones (a prefix; the lowest is f_2·e^{−MODE_REACH}), computed
    only for the rows that reach that far (the others get +inf, outside every run)."""
    b = modes_hz.shape[0]
    if modes_hz.shape[1] < 2:
        return np.zeros((b, 0))
    reach = modes_hz[:, 1] * np.exp(-MODE_REACH) * (1.0 - 1e-9) <= first[:, -1]
    if not np.any(reach):
        return np.zeros((b, 0))
    i = np.nonzero(reach)[0]
    pts = _mode_points(modes_hz[i, 1:2], zeta[i, 1:2], lo, hi)
    width = max(1, int((pts <= first[i, -1:]).sum(axis=1).max()))
    out = np.full((b, width), np.inf)
    out[i] = pts[:, :width]
    return out


#: Pairs (designs × draws) of one block of :func:`_hysteretic_gap_verdicts` (its work arrays
#: hold a few hundred doubles a pair: about 100 MB for a block of n = 8).
_SHARED_BLOCK_PAIRS = 40_000


def _hysteretic_gap_verdicts(plates, k, c, eta, s: _Settings) -> np.ndarray:
    """Gap rms ≤ target? (p, r) for designs of p equal plates ``plates`` [kg] (p,) against r draws
    (k, c, eta (r, n)) of a rubber without viscous damping (c = 0): the verdicts of
    :func:`_chunk_metrics` on every pair's own grid.

    Without a viscous term the kernel sees the masses and the frequency only through M·ω², so
    |T| of plates m at f is |T| of unit plates at f·√m, and the modes scale as 1/√m with the same
    damping ratios: a pair's mode points are its draw's unit-mass mode points over √m, and |T| at
    them is the draw's unit-mass |T| at those points, computed once per draw for every design (the
    same numbers as the pair's own kernel call, to rounding: M·ω² agrees to a few ulp). Only the
    coarse grid's points, fixed in f, would take a kernel call per pair. Each pair is bounded first
    from its draw's constants (:func:`_draw_bounds`, :func:`_pair_bounds`: a few lookups a pair, no
    kernel call; in the benchmark's search they decide 98.6 % of the pairs), then, where those
    straddle target², by :func:`_tail_bounded_power` with :func:`_shared_bounds_power` (the coarse
    points about the modes by the kernel, the runs of mode points from the draw's shared sums, the
    tails by |T|'s monotony): above target² from below fails, below it from above passes. Only pairs
    whose bounds still straddle the target (or whose mode points the floor's range clips) are summed
    on their whole grid, and one whose sum ends within :data:`_VERDICT_MARGIN` of target² is
    summed again by :func:`_chunk_metrics`' own code, so the verdicts are the full integral's.
    """
    req = s.requirement
    assert s.floor is not None and isinstance(req, GapNoiseRequirement)
    floor = s.floor
    lo, hi = float(floor.freq_hz[0]), float(floor.freq_hz[-1])
    p, (r, n) = plates.size, k.shape
    target2 = req.target_m**2
    limit = target2 * (1.0 + _VERDICT_MARGIN)
    lam, damping = _unit_modes(k, c, eta)
    unit_hz, zeta = _scaled_modes(np.ones((r, 1)), lam, damping)
    unit_pts = _mode_points(unit_hz, zeta, 0.0, np.inf)  # (r, n·MODE_POINTS), unclipped
    unit_log = _log10_response(np.ones(n), k, c, eta, unit_pts)
    base = _base_points(lo, hi, 1)[0]
    nodes = s.floor_nodes
    z_static = element_stiffness(k, c, eta, _ONE)[:1]  # K(1 + jη): the same at every frequency
    lnw_base = _ln_gap_weight(base, floor, s.head_f0, s.head_q, nodes)
    mode_lo, mode_hi = unit_pts.min(axis=1), unit_pts.max(axis=1)
    alpha = _weight_exponent(floor)
    shared = (
        _draw_prefix(unit_pts, unit_log, alpha),
        _weight_cell_bounds(base, floor, s.head_f0, s.head_q, nodes, alpha),
        alpha,
    )
    draw_bounds = _draw_bounds(k, eta, z_static, shared[0], base, lnw_base, shared[1], alpha)
    out = np.zeros((p, r), dtype=bool)
    dstep = max(1, _SHARED_BLOCK_PAIRS // r)
    for d0 in range(0, p, dstep):
        pd = min(dstep, p - d0)
        di, ri = (a.ravel() for a in np.meshgrid(np.arange(d0, d0 + pd), np.arange(r), indexing="ij"))
        pm = plates[di]
        sc = 1.0 / np.sqrt(pm)
        clean = (mode_lo[ri] * sc >= lo) & (mode_hi[ri] * sc <= hi)  # no mode point clipped by the floor
        jc = np.nonzero(clean)[0]
        j = np.nonzero(~clean)[0]  # decided by the whole grid
        for bounds in (_pair_bounds, _tail_bounded_power):  # a few lookups a pair, then finer bounds
            if jc.size == 0:
                break
            if bounds is _pair_bounds:
                low, high = _pair_bounds(draw_bounds, pm[jc], ri[jc], base, alpha)
            else:
                low, high = _tail_bounded_power(pm[jc], ri[jc], unit_pts, unit_log, base, lnw_base, z_static, s, shared)
            passes = high <= target2 * (1.0 - _VERDICT_MARGIN)
            out[di[jc[passes]], ri[jc[passes]]] = True
            jc = jc[~passes & (low <= limit)]  # the bounds straddle the target
        j = np.concatenate([j, jc])
        if j.size:
            total = _shared_grid_power(pm[j], ri[j], unit_pts, unit_log, base, lo, hi, z_static, s, nodes)
            ok = total <= target2 * (1.0 - _VERDICT_MARGIN)
            out[di[j[ok]], ri[j[ok]]] = True
            near = ~ok & (total <= limit)  # within rounding of target²: the full path's own sum
            if np.any(near):
                dn, rn = di[j[near]], ri[j[near]]
                mn = np.repeat(plates[dn, None], n, axis=1)
                f_n, z_n = _scaled_modes(mn[:, :1], lam[rn], tuple(None if t is None else t[rn] for t in damping))
                g = _response_grid(f_n, z_n, lo, hi)
                rms = _gap_rms(g, _log10_response(mn, k[rn], c[rn], eta[rn], g), floor, s.head_f0, s.head_q)
                out[dn, rn] = rms <= req.target_m
    return out


#: Points of the coarse grid taken beyond the lowest and the highest mode point in
#: :func:`_tail_bounded_power` (0.23 in ln f each side); the tails beyond them are bounded. Segments
#: of the coarse grid per bounded group of a tail (0.46 in ln f), and the part of the window's sum
#: below which a tail's remainder is left bounded as a whole. (2–6 points and groups of 2–4
#: measured within 10 % of each other on the benchmark's hysteretic search; these were fastest.)
_TAIL_POINTS = 2
_TAIL_STEP = 4
_TAIL_TOLERANCE = 1e-5


def _ln_gap_weight(f, floor: FloorSpectrum, head_f0, head_q, nodes=None) -> np.ndarray:
    """ln(f·S_floor(f)·|H(f)|²) at ``f`` [Hz]: the gap integrand of :func:`_gap_power` without |T|²."""
    uf, lsf = (np.log(floor.freq_hz), np.log(floor.displacement_psd)) if nodes is None else nodes
    u = np.log(f)
    r2 = (f / head_f0) ** 2
    return np.interp(u, uf, lsf) + u + np.log(r2 * r2 / ((1.0 - r2) ** 2 + r2 / head_q**2))


def _tail_bounded_power(pm, ri, unit_pts, unit_log, base, lnw_base, z_static, s: _Settings, shared=None):
    """Bounds (low, high) [m²] (B,) on the gap rms² of pairs (plate mass pm, draw ri) on their
    whole grid (:func:`_shared_grid_power`), from the grid between the coarse grid's
    :data:`_TAIL_POINTS`-th point below the lowest mode point and the as many-th above the
    highest, summed exactly, and bounds on the two tails beyond, which hold only coarse-grid
    points (every mode point lies within f_1·e^{-MODE_REACH} … f_n·e^{MODE_REACH}).

    Without viscous damping |T(f)| = |det K*| / |det(K* − m ω² I)| = ∏_k |μ_k| / |μ_k − m ω²|, μ_k
    the eigenvalues of the complex stiffness matrix K* = K + j·(ηK) (the chain's top-stage
    transmissibility is ∏ z_i over the dynamic stiffness determinant, and det K* = ∏ z_i). Each
    factor grows with ω while m ω² < Re μ_k and falls beyond, and Re μ_k = v^H K v / v^H v lies
    between the real chain K's extreme eigenvalues m ω_1², m ω_n² (v an eigenvector of K*; v^H K v
    and v^H (ηK) v are real). So |T| does not decrease below f_1 and does not increase above f_n.
    A segment's integral Δu·LM(G_a, G_b) (logarithmic mean of G = W·|T|², W the floor × head
    weight) lies between 0 and Δu·max(W_a, W_b)·max(|T_a|², |T_b|²): the lower tail's sum is at
    most |T|² at its top point times Σ Δu·max(W_a, W_b) over its segments, the upper tail's at most
    |T|² at its bottom point times the same sum over its own (W on the coarse grid is fixed in f:
    prefix and suffix sums computed once). Each tail is taken outward in groups of
    :data:`_TAIL_STEP` segments, one kernel point a group: a group's sum lies between |T|² at its
    outer end times Σ Δu·min(W_a, W_b) and |T|² at its inner end times Σ Δu·max(W_a, W_b); what is
    left of a tail once its bound falls below :data:`_TAIL_TOLERANCE` of the exact part is bounded
    as a whole (by 0 and |T|² at its inner end times the suffix sum). low: the exact part plus the
    groups' lower bounds; high: the exact part plus their upper bounds and the remainders'.
    """
    n = z_static[0].shape[1]
    nb = base.size
    inv = 1.0 / np.sqrt(pm)
    floor = s.floor
    assert floor is not None
    lo, hi = floor.freq_hz[0], floor.freq_hz[-1]
    # Σ Δu·max(W_a, W_b) over the coarse grid's segments: below point j (prefix) and above it (suffix)
    du = np.diff(np.log(base))
    seg = du * np.exp(np.maximum(lnw_base[:-1], lnw_base[1:]))
    below = np.concatenate([[0.0], np.cumsum(seg)])
    above = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
    seg = du * np.exp(np.minimum(lnw_base[:-1], lnw_base[1:]))  # the same with min(W_a, W_b): lower bounds
    below_min = np.concatenate([[0.0], np.cumsum(seg)])
    above_min = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
    step = np.log(base[-1] / base[0]) / (nb - 1)
    f_low = unit_pts[ri].min(axis=1) * inv
    f_high = unit_pts[ri].max(axis=1) * inv
    j_lo = np.clip(np.floor(np.log(f_low / base[0]) / step).astype(int) - _TAIL_POINTS, 0, nb - 1)
    j_hi = np.clip(np.ceil(np.log(f_high / base[0]) / step).astype(int) + _TAIL_POINTS, 0, nb - 1)
    # the rounding of the index: the bounds need b[j_lo] ≤ f_low and b[j_hi] ≥ f_high
    j_lo = np.where((j_lo > 0) & (base[j_lo] > f_low), j_lo - 1, j_lo)
    j_hi = np.where((j_hi < nb - 1) & (base[j_hi] < f_high), j_hi + 1, j_hi)
    width = int((j_hi - j_lo).max()) + 1
    low = np.empty(pm.size)
    t2_lo = np.empty(pm.size)
    t2_hi = np.empty(pm.size)
    rows = max(1, _GAP_BLOCK_POINTS // (width + unit_pts.shape[1]))  # work arrays within cache
    if shared is not None:  # the window bounded from the draws' shared sums, not summed point by point
        prefix, v_bounds, alpha = shared
        low, high = _shared_bounds_power(pm, ri, prefix, base, lnw_base, v_bounds, alpha, z_static, s, j_lo, j_hi)
        ends = top_log10_magnitude(
            pm[:, None] * np.ones(n), tuple(t[ri] for t in z_static), np.stack([base[j_lo], base[j_hi]], axis=1)
        )
        t2_lo, t2_hi = np.exp(_TWO_LN10 * ends[:, 0]), np.exp(_TWO_LN10 * ends[:, 1])
    for b0 in range(0, pm.size if shared is None else 0, rows):
        sl = slice(b0, b0 + rows)
        rr = ri[sl]
        cols = np.minimum(j_lo[sl, None] + np.arange(width)[None, :], j_hi[sl, None])  # repeats: zero-width
        bpts = base[cols]
        blog = top_log10_magnitude(pm[sl, None] * np.ones(n), tuple(t[rr] for t in z_static), bpts)
        mp = unit_pts[rr] * inv[sl, None]
        ml = np.where(mp < lo, blog[:, :1], np.where(mp > hi, blog[:, -1:], unit_log[rr]))
        mp = np.clip(mp, lo, hi)
        pts = np.concatenate([bpts, mp], axis=1)
        lng = np.concatenate([lnw_base[cols], _ln_gap_weight(mp, floor, s.head_f0, s.head_q, s.floor_nodes)], axis=1)
        lng += _TWO_LN10 * np.concatenate([blog, ml], axis=1)
        order = np.argsort(pts, axis=1)
        low[sl] = _log_segment_sum(
            np.log(np.take_along_axis(pts, order, axis=1)), np.take_along_axis(lng, order, axis=1)
        )
        t2_lo[sl] = np.exp(_TWO_LN10 * blog[:, 0])  # |T|² at the lower tail's top, the upper tail's bottom
        t2_hi[sl] = np.exp(_TWO_LN10 * blog[np.arange(rr.size), j_hi[sl] - j_lo[sl]])
    # each tail in groups of _TAIL_STEP segments, outward, a group bounded by |T|² at its inner end
    # (one kernel point a group), until what is left of the tail is bounded by _TAIL_TOLERANCE × low
    exact = low.copy()
    high = low.copy() if shared is None else high
    for t2, j, sums, sums_min, out_step in (
        (t2_lo, j_lo.copy(), below, below_min, -_TAIL_STEP),
        (t2_hi, j_hi.copy(), above, above_min, _TAIL_STEP),
    ):
        live = np.arange(pm.size)
        while live.size:
            rest = t2[live] * sums[j[live]]  # the whole remaining tail beyond point j
            done = rest <= _TAIL_TOLERANCE * exact[live]
            high[live[done]] += rest[done]
            live = live[~done]
            if live.size == 0:
                break
            nxt = np.clip(j[live] + out_step, 0, nb - 1)
            high[live] += t2[live] * np.abs(sums[j[live]] - sums[nxt])  # the group between j and nxt
            t2[live] = np.exp(
                _TWO_LN10
                * top_log10_magnitude(
                    pm[live, None] * np.ones(n), tuple(t[ri[live]] for t in z_static), base[nxt][:, None]
                )[:, 0]
            )
            low[live] += t2[live] * np.abs(sums_min[j[live]] - sums_min[nxt])  # |T|² at its outer end
            j[live] = nxt
    return low, high


def _weight_exponent(floor: FloorSpectrum) -> float:
    """α of W ≈ f^α·V (:func:`_weight_cell_bounds`): 5 + the floor's mean log–log slope from 10 to
    300 Hz (the band of the stacks' modes; any α gives valid bounds, this one keeps V flat: α = 2
    for a criterion floor, S ∝ f^-3)."""
    a, b = np.log(np.clip([10.0, 300.0], floor.freq_hz[0], floor.freq_hz[-1]))
    if not b > a:
        return 2.0
    ls = np.interp([a, b], np.log(floor.freq_hz), np.log(floor.displacement_psd))
    return float(5.0 + (ls[1] - ls[0]) / (b - a))


def _weight_cell_bounds(base, floor: FloorSpectrum, head_f0, head_q, nodes, alpha):
    """Bounds (ln V_min, ln V_max) (nb − 1,) of ln V = ln W − α ln f on each cell [b_j, b_{j+1}] of
    the coarse grid, W = f·S_floor·|H|² the gap weight: ln V = [ln S + (5 − α) u − 4 ln f0] −
    ln P(r²), P = (1 − r²)² + r²/Q², r = f/f0. The bracket is linear between the floor's nodes
    (its extremes at the cell's ends or a node inside); −ln P rises with f up to r² = 1 − 1/(2Q²)
    and falls beyond (its extremes at the ends or that point). The two extremes are added."""
    uf, lsf = nodes
    ub = np.log(base)
    lin_b = np.interp(ub, uf, lsf) + (5.0 - alpha) * ub
    lin_n = lsf + (5.0 - alpha) * uf
    lo_c, hi_c = ub[:-1], ub[1:]
    lin_max = np.maximum(lin_b[:-1], lin_b[1:])
    lin_min = np.minimum(lin_b[:-1], lin_b[1:])
    inside = (uf[None, :] > lo_c[:, None]) & (uf[None, :] < hi_c[:, None])  # floor nodes inside a cell
    if np.any(inside):
        lin_max = np.maximum(lin_max, np.where(inside, lin_n[None, :], -np.inf).max(axis=1))
        lin_min = np.minimum(lin_min, np.where(inside, lin_n[None, :], np.inf).min(axis=1))

    def neg_ln_p(f):
        r2 = (f / head_f0) ** 2
        return -np.log((1.0 - r2) ** 2 + r2 / head_q**2)

    pb = neg_ln_p(base)
    p_max = np.maximum(pb[:-1], pb[1:])
    p_min = np.minimum(pb[:-1], pb[1:])
    r2_star = 1.0 - 0.5 / head_q**2
    if r2_star > 0:
        f_star = head_f0 * np.sqrt(r2_star)
        has = (base[:-1] < f_star) & (base[1:] > f_star)
        p_max = np.where(has, np.maximum(p_max, neg_ln_p(np.array(f_star))), p_max)
    shift = -4.0 * np.log(head_f0)
    return lin_min + p_min + shift, lin_max + p_max + shift


def _draw_prefix(unit_pts, unit_log, alpha):
    """Per draw: the unit-mass mode points sorted (ln x (r, q)), ln G~ = α ln x + ln|T|² at them,
    and the prefix sums P~ (r, q) of Δu·LM(G~_a, G~_b) over consecutive points (P~[0] = 0)."""
    order = np.argsort(unit_pts, axis=1)
    lx = np.log(np.take_along_axis(unit_pts, order, axis=1))
    lg = alpha * lx + _TWO_LN10 * np.take_along_axis(unit_log, order, axis=1)
    seg = _log_segments(lx[:, :-1], lx[:, 1:], lg[:, :-1], lg[:, 1:])
    return lx, lg, np.concatenate([np.zeros((lx.shape[0], 1)), np.cumsum(seg, axis=1)], axis=1)


#: Slack of the per-factor bounds on ln|T| in :func:`_draw_bounds` (the eigenvalues' rounding moves
#: Σ_k ln|μ_k/(μ_k − s)| by ~1e-14; a draw whose product differs from the kernel's |T| at its mode
#: points by more than :data:`_FACTOR_CHECK` relative is left to the finer bounds).
_FACTOR_SLACK = 1e-10
_FACTOR_CHECK = 1e-11


@dataclass(frozen=True)
class _DrawBounds:
    """Per-draw constants of :func:`_draw_bounds` (r draws, nb coarse points)."""

    ok: np.ndarray  # (r,) the draw's bounds are usable
    lx_min: np.ndarray  # (r,) ln of the lowest unit-mass mode point
    lx_max: np.ndarray  # (r,) ln of the highest
    region: tuple  # (A^-, A^+) (r,): the mode region's sum over m^{-α/2}·V, bounded
    lower_tail: tuple  # (min, max) (r, nb): the lower tail's sum given its last coarse point j1
    upper_tail: tuple  # (min, max) (r, nb + 1): the upper tail's sum given its first coarse point j0
    v_tables: tuple  # sparse tables of ln V_min and ln V_max over the coarse cells


def _sparse_tables(v, fn):
    """Sparse table of ``fn`` (np.minimum or np.maximum) over v (nc,): level l holds fn over v[j : j + 2^l]."""
    out = [v]
    while 2 ** len(out) <= v.size:
        w = 2 ** (len(out) - 1)
        out.append(fn(out[-1][:-w], out[-1][w:]))
    return out


def _range_query(tables, fn, a, b):
    """fn over v[a … b] (a ≤ b elementwise) from :func:`_sparse_tables`."""
    lvl = np.frexp(b - a + 1)[1] - 1  # the largest l with 2^l ≤ b − a + 1 (exact for integers)
    out = np.empty(a.shape)
    for level in np.unique(lvl):
        t = tables[level]
        i = lvl == level
        out[i] = fn(t[a[i]], t[b[i] - 2**level + 1])
    return out


def _factor_bounds(k, eta, lx):
    """ln|T| of unit plates from the eigenvalues, and its bounds between consecutive points.

    Without viscous damping |T(x)| = ∏_k |μ_k|/|μ_k − s|, s = (2πx)², μ_k the eigenvalues of the
    complex stiffness matrix K + j·ηK (:func:`_tail_bounded_power`). Each factor is unimodal in s: it
    rises up to s = Re μ_k, where it is |μ_k|/|Im μ_k|, and falls beyond. So on [x_a, x_b] its least
    value is at an end, its largest at an end or at that peak, and ln|T| there lies within the sums
    of the factors' bounds. ``lx``: ln x of each draw's points (r, q), ascending. Returns μ (r, n),
    ln|T| at the points (r, q), and the bounds (L, U) on ln|T| over each interval (r, q − 1),
    widened by :data:`_FACTOR_SLACK`.
    """
    r, n = k.shape
    mu = np.linalg.eigvals(_chain(k) + 1j * _chain(k * eta))  # (r, n)
    re, im = mu.real, mu.imag
    ln_mu = np.log(np.abs(mu))
    s = (TWO_PI * np.exp(lx)) ** 2
    total = np.zeros(s.shape)
    low_t = np.full((r, s.shape[1] - 1), -_FACTOR_SLACK)
    high_t = np.full((r, s.shape[1] - 1), _FACTOR_SLACK)
    with np.errstate(divide="ignore"):
        for i in range(n):  # factor by factor: ln|μ_i| − ln|μ_i − s|
            t = ln_mu[:, i : i + 1] - 0.5 * np.log((re[:, i : i + 1] - s) ** 2 + im[:, i : i + 1] ** 2)
            total += t
            ta, tb = t[:, :-1], t[:, 1:]
            low_t += np.minimum(ta, tb)
            inside = (s[:, :-1] < re[:, i : i + 1]) & (re[:, i : i + 1] < s[:, 1:])  # its peak between
            high_t += np.where(inside, ln_mu[:, i : i + 1] - np.log(np.abs(im[:, i : i + 1])), np.maximum(ta, tb))
    return mu, total, low_t, high_t


def _draw_bounds(k, eta, z_static, prefix, base, lnw_base, v_bounds, alpha) -> _DrawBounds:
    """Per-draw bounds that decide most pairs of :func:`_hysteretic_gap_verdicts` with a few lookups
    a pair and no kernel call (:func:`_pair_bounds`).

    The mode region (from the lowest mode point to the highest): a pair's grid there is its draw's
    unit-mass mode points over √m with some coarse points (fixed in f) between them. With W = f^α·V
    as in :func:`_shared_bounds_power`, G at a mode point is m^{−α/2}·V·G~(q), G~ = q^α|T|², and at a
    coarse point between q_a and q_b it is m^{−α/2}·V·g with g within x^α·e^{2L}, x^α·e^{2U} at the
    interval's ends (:func:`_factor_bounds`). The logarithmic mean lies between its arguments, so
    however many coarse points fall into an interval, its pieces sum to between Δu·g⁻ and Δu·g⁺,
    g⁻ = min(x^α e^{2L}, G~_a, G~_b), g⁺ = max(x^α e^{2U}, G~_a, G~_b): at most ``loss`` below the
    interval's own segment and ``gain`` above it. The coarse grid holds one point in each window
    [w, w + h) of ln f (h its step), so at most one interval per window is broken: the region's sum
    lies within m^{−α/2}·[V_min·(Σ exact − Σ_w max loss), V_max·(Σ exact + Σ_w max gain)], the
    maxima over the intervals reaching into each window of a partition from the lowest mode point.

    The tails (only coarse points, W fixed in f) by |T|'s monotony beyond the modes, on a ladder of
    unit-mass points x_k = x_max·e^{2kh}: the coarse points b_j with b_j√m in [x_k, x_{k+1}) are
    exactly j0 + 2k and j0 + 2k + 1 (j0 the tail's first), with |T| ≤ |T(x_k)| and ≥ |T(x_{k+1})|
    there, so the tail's bounds are per-draw functions of j0 alone, tabulated for every j0 (the lower
    tail likewise from x_min·e^{−2kh}). The segment joining the last mode point to the tail's first
    coarse point is ≤ h·|T(x_max)|²·max W on its cell, ≥ 0.

    A draw is marked not ``ok`` (its pairs left to the finer bounds) where the eigenvalues' product
    differs from the kernel's |T| at its mode points by more than :data:`_FACTOR_CHECK`, or where
    some Re μ_k lies outside its lowest and highest mode points (the tails' monotony).
    """
    lx, lg, _ = prefix
    r, n = k.shape
    nb = base.size
    h = np.log(base[-1] / base[0]) / (nb - 1)
    mu, total, low_t, high_t = _factor_bounds(k, eta, lx)
    s_lo, s_hi = (TWO_PI * np.exp(lx[:, 0])) ** 2, (TWO_PI * np.exp(lx[:, -1])) ** 2
    ln_t = 0.5 * (lg - alpha * lx)  # ln|T| at the mode points, from the kernel
    ok = np.all(np.abs(total - ln_t) <= _FACTOR_CHECK * (1.0 + np.abs(ln_t)), axis=1)
    ok &= (s_lo < mu.real.min(axis=1)) & (s_hi > mu.real.max(axis=1))
    ua, ub, la, lb = lx[:, :-1], lx[:, 1:], lg[:, :-1], lg[:, 1:]
    du = ub - ua
    gm = np.minimum(np.minimum(alpha * ua, alpha * ub) + 2.0 * low_t, np.minimum(la, lb))
    gp = np.maximum(np.maximum(alpha * ua, alpha * ub) + 2.0 * high_t, np.maximum(la, lb))
    exact = _log_segments(ua, ub, la, lb)
    with np.errstate(over="ignore", invalid="ignore"):
        loss = np.maximum(exact - du * np.exp(gm), 0.0)  # at most this much lost where coarse points fall
        gain = np.maximum(du * np.exp(gp) - exact, 0.0)  # at most this much gained
    # windows of h from the lowest mode point: the largest loss (gain) of an interval reaching into each
    ka = np.floor((ua - lx[:, :1]) / h).astype(int)
    kb = np.floor((ub - lx[:, :1]) / h).astype(int)
    w_loss, w_gain = np.zeros((r, int(kb.max()) + 1)), np.zeros((r, int(kb.max()) + 1))
    rows = np.broadcast_to(np.arange(r)[:, None], ka.shape)
    for off in range(int((kb - ka).max()) + 1):  # an interval wider than h reaches into several windows
        kw = np.minimum(ka + off, kb)
        np.maximum.at(w_loss, (rows, kw), loss)
        np.maximum.at(w_gain, (rows, kw), gain)
    total_exact = exact.sum(axis=1)
    region = (total_exact - w_loss.sum(axis=1), total_exact + w_gain.sum(axis=1))
    # the tails: Σ Δu·max(W_a, W_b) and Σ Δu·min(W_a, W_b) of each coarse segment, and max W on each cell
    lvmin, lvmax = v_bounds
    ubase = np.log(base)
    seg_max = np.diff(ubase) * np.exp(np.maximum(lnw_base[:-1], lnw_base[1:]))
    seg_min = np.diff(ubase) * np.exp(np.minimum(lnw_base[:-1], lnw_base[1:]))
    w_cell = h * np.exp(lvmax + np.maximum(alpha * ubase[:-1], alpha * ubase[1:]))
    kk = nb // 2 + 1
    steps = 2.0 * h * np.arange(kk + 3)
    ones = np.ones(n)
    t_up = np.exp(_TWO_LN10 * top_log10_magnitude(ones, z_static, np.exp(lx[:, -1:] + steps[None, :])))
    t_dn = np.exp(_TWO_LN10 * top_log10_magnitude(ones, z_static, np.exp(lx[:, :1] - steps[None, :])))
    # group i holds the coarse points j0 + 2i, j0 + 2i + 1 (up) and j1 − 2i, j1 − 2i − 1 (down): each
    # table is Σ_i |T(x_i)|²·(its group's segments for that j0 or j1), one product of (r, ladder) with
    # (ladder, nb) for the max and min tables together (einsum: a BLAS call this small costs more
    # in threads than in arithmetic)
    pad = np.zeros(2 * kk + 4)
    up = 2 * np.arange(kk + 1)[:, None] + np.arange(nb + 1)[None, :]  # segment index of group i's first point
    dn = pad.size - 2 * np.arange(kk + 1)[:, None] - 1 + np.arange(nb)[None, :]
    sp, sm = np.concatenate([seg_max, pad]), np.concatenate([seg_min, pad])
    sl, sn = np.concatenate([pad, seg_max]), np.concatenate([pad, seg_min])
    m_up = np.zeros((kk + 3, 2, nb + 1))
    m_up[: kk + 1, 0] = sp[up] + sp[up + 1]  # |T| ≤ |T(x_i)| on group i
    m_up[1 : kk + 2, 1] += sm[up]  # |T| ≥ |T(x_{i+1})| on its first segment, |T(x_{i+2})| on its second
    m_up[2 : kk + 3, 1] += sm[up + 1]
    m_dn = np.zeros((kk + 3, 2, nb))
    m_dn[: kk + 1, 0] = sl[dn] + sl[dn - 1]
    m_dn[1 : kk + 2, 1] += sn[dn]
    m_dn[2 : kk + 3, 1] += sn[dn - 1]
    up_max, up_min = np.moveaxis(np.einsum("ri,isj->rsj", t_up, m_up), 1, 0)
    dn_max, dn_min = np.moveaxis(np.einsum("ri,isj->rsj", t_dn, m_dn), 1, 0)
    up_max += t_up[:, :1] * w_cell[np.clip(np.arange(nb + 1) - 1, 0, nb - 2)][None, :]  # the joining segment
    dn_max += t_dn[:, :1] * w_cell[np.minimum(np.arange(nb), nb - 2)][None, :]
    return _DrawBounds(
        ok=ok,
        lx_min=lx[:, 0],
        lx_max=lx[:, -1],
        region=region,
        lower_tail=(dn_min, dn_max),
        upper_tail=(up_min, up_max),
        v_tables=(_sparse_tables(lvmin, np.minimum), _sparse_tables(lvmax, np.maximum)),
    )


def _pair_bounds(db: _DrawBounds, pm, ri, base, alpha):
    """Bounds (low, high) [m²] (B,) on the gap rms² of pairs (plate mass pm, draw ri) whose mode
    points all lie inside the floor's range, from :func:`_draw_bounds` (a few lookups a pair)."""
    nb = base.size
    h = np.log(base[-1] / base[0]) / (nb - 1)
    half = 0.5 * np.log(pm)
    u0 = np.log(base[0])
    j0 = np.clip(np.ceil((db.lx_max[ri] - half - u0) / h).astype(int), 1, nb)  # the upper tail's first point
    j1 = np.clip(np.floor((db.lx_min[ri] - half - u0) / h).astype(int), 0, nb - 1)  # the lower tail's last
    c_hi = np.clip(j0 - 1, 0, nb - 2)
    c_lo = np.minimum(j1, c_hi)
    tmin, tmax = db.v_tables
    lv_lo = _range_query(tmin, np.minimum, c_lo, c_hi)
    lv_hi = _range_query(tmax, np.maximum, c_lo, c_hi)
    lnc = -alpha * half
    a_lo, a_hi = db.region
    low = np.exp(lnc + lv_lo) * a_lo[ri] + db.lower_tail[0][ri, j1] + db.upper_tail[0][ri, j0]
    high = np.exp(lnc + lv_hi) * a_hi[ri] + db.lower_tail[1][ri, j1] + db.upper_tail[1][ri, j0]
    bad = ~db.ok[ri]
    low[bad], high[bad] = 0.0, np.inf
    return low, high


def _log_segments(ua, ub, la, lb):
    """Δu·LM(G_a, G_b) elementwise from u = ln f and ln G at both ends (the rule of _gap_power)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        d = np.abs(lb - la)
        small = d < 1e-8
        factor = np.where(small, 1.0 - 0.5 * d, -np.expm1(-d) / np.where(small, 1.0, d))
        return (ub - ua) * np.exp(np.maximum(la, lb)) * factor


def _shared_bounds_power(pm, ri, prefix, base, lnw_base, v_bounds, alpha, z_static, s: _Settings, j_lo, j_hi):
    """Bounds (low, high) [m²] (B,) on the pairs' gap rms² over the coarse grid's points j_lo … j_hi
    and the mode points between (all of them), from shared per-draw sums: with W = f^α·V,
    G of plates m at a mode point q/√m is m^{−α/2}·G~(q)·V(q/√m), G~ = q^α |T|² the draw's; a run of
    mode points inside one cell of the coarse grid sums to m^{−α/2}·(P~ difference)·[V_min, V_max]
    (the logarithmic mean is increasing and homogeneous), the segments that end on a coarse point
    are summed with that point's |T| (the kernel, per pair) and the mode point's bounds."""
    lx, lg, pre = prefix
    nq = lx.shape[1]
    n = z_static[0].shape[1]
    lvmin, lvmax = v_bounds
    half = 0.5 * np.log(pm)
    lnc = -alpha * half
    width = int((j_hi - j_lo).max()) + 1
    low = np.zeros(pm.size)
    high = np.zeros(pm.size)
    rows = max(1, _GAP_BLOCK_POINTS // (4 * width))
    ub_all = np.log(base)
    cols_all = np.minimum(j_lo[:, None] + np.arange(width)[None, :], j_hi[:, None])  # (B, w); repeats: zero width
    # the mode points below each coarse point, counted in unit-mass ln x (ln b + ½ ln m), draw by draw
    key = ub_all[cols_all] + half[:, None]
    cnt_all = np.empty((pm.size, width), dtype=np.intp)
    order = np.argsort(ri, kind="stable")
    starts = np.flatnonzero(np.diff(np.concatenate([[-1], ri[order]])))
    for g0, g1 in zip(starts, np.append(starts[1:], order.size)):
        w = order[g0:g1]
        cnt_all[w] = np.searchsorted(lx[ri[w[0]]], key[w])
    for b0 in range(0, pm.size, rows):
        sl = slice(b0, b0 + rows)
        rr = ri[sl]
        cols = cols_all[sl]
        blog = top_log10_magnitude(pm[sl, None] * np.ones(n), tuple(t[rr] for t in z_static), base[cols])
        ub = ub_all[cols]
        lgb = lnw_base[cols] + _TWO_LN10 * blog  # ln G at the coarse points (exact)
        cnt = cnt_all[sl]
        a, b = cnt[:, :-1], cnt[:, 1:]  # mode points a … b−1 in the cell between columns c and c+1
        has = b > a
        cell = np.minimum(cols[:, :-1], lvmin.size - 1)
        lva, lvb = lvmin[cell], lvmax[cell]
        # interior runs: P~[b−1] − P~[a]
        inner = pre[rr[:, None], np.maximum(b - 1, 0)] - pre[rr[:, None], np.minimum(a, nq - 1)]
        inner = np.where(has, inner, 0.0) * np.exp(lnc[sl, None])
        # the edge segments: coarse point c to mode point a, mode point b−1 to coarse point c+1
        ia, ib = np.minimum(a, nq - 1), np.maximum(b - 1, 0)
        uqa = lx[rr[:, None], ia] - half[sl, None]
        uqb = lx[rr[:, None], ib] - half[sl, None]
        lqa = lg[rr[:, None], ia] + lnc[sl, None]
        lqb = lg[rr[:, None], ib] + lnc[sl, None]
        u0, u1, l0, l1 = ub[:, :-1], ub[:, 1:], lgb[:, :-1], lgb[:, 1:]
        for lv, out, inner_v in ((lva, low, inner * np.exp(lva)), (lvb, high, inner * np.exp(lvb))):
            e = _log_segments(u0, uqa, l0, lqa + lv) + _log_segments(uqb, u1, lqb + lv, l1)
            plain = _log_segments(u0, u1, l0, l1)  # a cell without mode points: one segment
            out[sl] = np.where(has, e + inner_v, plain).sum(axis=1)
    return low, high


def _log_segment_sum(u, ln_g) -> np.ndarray:
    """Σ Δu·LM(G_a, G_b) (B,) over the rows' sorted points u = ln f with ln G: the rule of
    :func:`_gap_power` (:func:`_log_segments`, as its fast path sums it), in blocks that stay in cache."""
    b, m = u.shape
    out = np.empty(b)
    rows = max(1, _GAP_BLOCK_POINTS // max(m, 1))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        for r0 in range(0, b, rows):
            uu, lg = u[r0 : r0 + rows], ln_g[r0 : r0 + rows]
            out[r0 : r0 + rows] = _log_segments(uu[:, :-1], uu[:, 1:], lg[:, :-1], lg[:, 1:]).sum(axis=1)
    return out


def _shared_grid_power(pm, ri, unit_pts, unit_log, base, lo, hi, z_static, s: _Settings, nodes) -> np.ndarray:
    """Gap rms² [m²] (B,) of pairs (plate mass pm (B,), draw ri (B,)) on their whole grid: the
    coarse grid (|T| by the kernel) and the draw's unit-mass mode points over √m (|T| shared;
    points the floor's range clips take the value at its end, a zero-width segment's)."""
    n = z_static[0].shape[1]
    inv = 1.0 / np.sqrt(pm)
    floor = s.floor
    assert floor is not None
    out = np.empty(pm.size)
    rows = max(1, _BLOCK_POINTS // (base.size * n))
    for b0 in range(0, pm.size, rows):
        sl = slice(b0, b0 + rows)
        rr = ri[sl]
        m = pm[sl, None] * np.ones(n)
        blog = top_log10_magnitude(m, tuple(t[rr] for t in z_static), np.broadcast_to(base, (rr.size, base.size)))
        mp = unit_pts[rr] * inv[sl, None]
        ml = unit_log[rr]
        ml = np.where(mp < lo, blog[:, :1], np.where(mp > hi, blog[:, -1:], ml))
        pts = np.concatenate([base[None].repeat(rr.size, axis=0), np.clip(mp, lo, hi)], axis=1)
        vals = np.concatenate([blog, ml], axis=1)
        order = np.argsort(pts, axis=1)
        out[sl] = _gap_power(
            np.take_along_axis(pts, order, axis=1),
            np.take_along_axis(vals, order, axis=1),
            floor,
            s.head_f0,
            s.head_q,
            nodes,
        )
    return out


#: Points of one part of the rest of a grid in :func:`_gap_verdicts` (about one mode's).
_PART_POINTS = MODE_POINTS


def _grid_parts(grid, f_a, f_b):
    """The sorted rows' points above f_b, then those below f_a (f_a ≤ f_b points of each row),
    as consecutive runs of about :data:`_PART_POINTS` points, each sharing its first point with
    the previous one's last: with the run [f_a, f_b] they tile the grid, so their integrals add
    up to the whole. Runs are compacted to the left; rows with fewer points end on repeats
    (zero-width segments)."""
    b, m = grid.shape
    rows = np.arange(b)[:, None]
    start = np.argmax(grid >= f_b[:, None], axis=1)  # f_b is a point of the row: found
    width = m - int(start.min())
    cols = np.minimum(start[:, None] + np.arange(width)[None, :], m - 1)
    above = grid[rows, cols]
    for c0 in range(0, width - 1, _PART_POINTS):
        yield above[:, c0 : c0 + _PART_POINTS + 1]
    stop = np.argmax(grid > f_a[:, None], axis=1)  # columns [0, stop) are ≤ f_a
    width = int(stop.max())
    if width > 1:
        below = np.minimum(grid[:, :width], f_a[:, None])
        for c0 in range(0, width - 1, _PART_POINTS):
            yield below[:, c0 : c0 + _PART_POINTS + 1]


def _run_points(first, i0: int, i1: int, others, base) -> np.ndarray:
    """The full grid's points from the first mode's point i0 to its point i1 (B, w) [Hz], sorted:
    the first mode's points i0…i1, those of ``others`` (B, j) and of the coarse grid ``base``
    (nb,) that lie between; rows with fewer points end on repeats of the last (zero-width
    segments, integral 0)."""
    fa, fb = first[:, i0], first[:, i1]
    nb = base.size
    step = np.log(base[-1] / base[0]) / (nb - 1)
    j0 = np.clip(np.floor(np.log(fa / base[0]) / step).astype(int) - 1, 0, nb - 1)  # one below, for rounding
    width = int(np.ceil(np.log(fb / fa).max() / step)) + 4  # from j0: one below, one above, each end
    cols = np.clip(j0[:, None] + np.arange(width)[None, :], 0, nb - 1)
    pts = np.concatenate([first[:, i0 : i1 + 1], others, base[cols]], axis=1)
    inside = (pts >= fa[:, None]) & (pts <= fb[:, None])
    pts = np.sort(np.where(inside, pts, fb[:, None]), axis=1)
    return pts[:, : max(2, int(inside.sum(axis=1).max()))]


#: Designs × draws decided per block of :func:`_attenuation_verdicts` (bounds its work arrays:
#: about 40 doubles per pair for n = 8, 30 MB for a block).
_VERDICT_BLOCK = 100_000


def _attenuation_verdicts(masses, k, c, eta, req: AttenuationRequirement) -> np.ndarray:
    """Does each design (masses (p, n)) with each draw (k, c, eta (r, n)) meet ``req``? (p, r).

    |T| ≤ −A dB at f_req is one kernel evaluation per pair. "At and above f_req" needs
    nothing more wherever f_req lies above 1.05 × Gershgorin's bound on the pair's highest
    mode: there the response only falls with frequency (the premise of the crossing search
    of :func:`_isolation_frequency`, module docstring), so max over f ≥ f_req of dB is dB at
    f_req and the verdict is dB(f_req) ≤ −A, the same verdict as "the last crossing of −A dB
    lies at or below f_req" up to the crossing's 1e-10 tolerance. Pairs whose bound lies above
    f_req (light plates, stiff draws; about 7 % of the default search) have their highest mode
    computed, and only those with f_req below 1.05 × that mode take the crossing search. All pairs of a
    block go through the kernel in one call, designs broadcast against draws (never tiled).
    """
    p, n = masses.shape
    r = k.shape[0]
    level = -req.attenuation_db
    w = np.array([TWO_PI * req.freq_hz])
    out = np.empty((p, r), dtype=bool)
    step = max(1, _VERDICT_BLOCK // r)
    for d0 in range(0, p, step):
        mm = masses[d0 : d0 + step]
        z = element_stiffness(k, c, eta, w)  # each term (r, n, 1)
        db = 20.0 * top_log10_magnitude(mm[:, None, :], z, np.array([req.freq_hz]))[..., 0]  # (designs, r)
        verdict = db <= level
        if req.at_and_above:
            hard = req.freq_hz < 1.05 * _top_mode_bound_hz(mm[:, None, :], k[None])
            if np.any(hard):  # the bound is loose for these: their highest mode itself
                i, j = np.nonzero(hard)
                top = _modes(mm[i], k[j], c[j], eta[j], damping_ratios=False)[0][:, -1]
                still = req.freq_hz < 1.05 * top
                i, j = i[still], j[still]
                if i.size:
                    iso = _isolation_frequency(mm[i], k[j], c[j], eta[j], None, None, level)
                    verdict[i, j] = iso <= req.freq_hz
        out[d0 : d0 + step] = verdict
    return out


def robust_design_search(
    rubber,
    spread: ParameterSpread | None = None,
    requirement=None,
    limits: DesignLimits | None = None,
    *,
    draws: int = ROBUSTNESS_DRAWS,
    seed: int | None = ROBUSTNESS_SEED,
    min_probability: float = ROBUST_SEARCH_MIN_PROBABILITY,
    scheduler=None,
) -> RobustDesignSearchResult:
    """:func:`vis_core.design_search`, each design simulated over the spread of its rubber.

    Parameters
    ----------
    rubber : RubberProperties, vis_core Rubber or mapping, or a list of them
        The element's nominal K [N/m], C [N·s/m], η [-]; a list searches each (every rubber
        sees the same relative draws, so materials are compared on the same spread).
    spread : ParameterSpread, optional
        Default 10 % on K, 20 % on C/η, normal.
    requirement : AttenuationRequirement or GapNoiseRequirement, optional
        Default 120 dB at and above 800 Hz. An attenuation needs only the isolation frequency
        of each draw (a few points each); a gap-noise requirement needs the gap rms, with
        every mode resolved (a few hundred points each), and is correspondingly slower.
    limits : DesignLimits, optional
    draws : int
        Draws per design (default 1000), the same relative factors for every design.
    seed : int or None
    min_probability : float
        The robustness requirement: P(pass) ≥ this (default 0.95).
    scheduler : None, "local", str or dask.distributed.Client
        As :func:`monte_carlo`; one task per (n, chunk of draws).

    Returns
    -------
    RobustDesignSearchResult
    """
    from .design_space import design_search

    rubs = as_rubbers(rubber)
    spread = ParameterSpread() if spread is None else spread
    if not isinstance(spread, ParameterSpread):
        raise StackValueError("spread", spread, "a vis_core.ParameterSpread")
    n_draws = _v.as_positive_int("draws", draws, maximum=MAX_DRAWS)
    p_min = _v.positive_scalar("min_probability", min_probability)
    if p_min > 1:
        raise StackValueError("min_probability", min_probability, "a probability in (0, 1], e.g. 0.95")
    s = _seed(seed)
    nominal = design_search(list(rubs), requirement, limits)
    req, settings = _requirement_and_settings(requirement, None, PAPER_HEAD_F0_HZ, DEFAULT_HEAD_Q, None, ())
    lim = DesignLimits() if limits is None else limits
    total = len(nominal)
    _v.check_grid_size("designs × draws", int(nominal.feasible.sum()) * n_draws)
    prob = np.full(total, np.nan)
    tasks, where = [], []
    for r_i, rub in enumerate(rubs):
        for n in np.unique(nominal.n_stages):
            idx = np.nonzero((nominal.n_stages == n) & nominal.feasible & (nominal.rubber_index == r_i))[0]
            if idx.size == 0:
                continue
            masses = np.repeat(nominal.plate_mass_kg[idx, None], int(n), axis=1)
            masses[:, -1] += nominal.head_mass_kg
            for j in range(_n_chunks(n_draws)):
                tasks.append((masses, rub, spread, s, j, n_draws, lim.max_stages, settings))
                where.append(idx)
    parts = _map_chunks(_search_chunk, tasks, scheduler)
    counts = np.zeros(total)
    for idx, part in zip(where, parts):
        counts[idx] += part.sum(axis=1)
    feasible = nominal.feasible
    prob[feasible] = counts[feasible] / n_draws
    p = np.where(feasible, prob, 0.0)
    se = np.where(feasible, np.sqrt(p * (1 - p) / n_draws), np.nan)
    z2 = _Z95**2
    centre = (p + z2 / (2 * n_draws)) / (1 + z2 / n_draws)
    half = _Z95 / (1 + z2 / n_draws) * np.sqrt(p * (1 - p) / n_draws + z2 / (4 * n_draws**2))
    low = np.where(feasible, np.where(p == 0, 0.0, np.maximum(0.0, centre - half)), np.nan)
    high = np.where(feasible, np.where(p == 1, 1.0, np.minimum(1.0, centre + half)), np.nan)
    meets = feasible & (p >= p_min)
    best = None
    if meets.any():
        i = np.nonzero(meets)[0]
        best = int(i[np.lexsort((nominal.rubber_index[i], nominal.n_stages[i], nominal.total_mass_kg[i]))[0]])
    fi = np.nonzero(feasible)[0]
    ranking = fi[np.lexsort((nominal.total_mass_kg[fi], -p[fi]))]
    return RobustDesignSearchResult(
        search=nominal,
        probability=prob,
        probability_stderr=se,
        probability_low=low,
        probability_high=high,
        min_probability=float(p_min),
        meets=meets,
        best_index=best,
        ranking=ranking,
        draws=n_draws,
        seed=s,
        spread=spread,
        requirement=req.describe(),
    )
