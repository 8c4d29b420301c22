"""Complex transmissibility X_r/Y0 of every stage of the stack (Eqs. 4–7 of Oliva et al. 1992).

Stable evaluation
-----------------
Writing a_i for the dynamic stiffness [N/m] seen at mass i looking up the stack
(mass i plus everything above it), the equations of motion (4)–(6) give, from the
top down,

    a_n = −M_n ω²,
    D_i = z_i + a_i,        r_i = X_i / X_{i−1} = z_i / D_i,        q_i = 1 − r_i = a_i / D_i,
    a_{i−1} = −M_{i−1} ω² + z_i q_i,

and X_r/Y0 = ∏_{i≤r} r_i (X_0 = Y0). This is the continued fraction of GUIDE §1 with
1 − r_i carried as its own quotient q_i, so nothing is ever computed as the small
difference of two numbers near 1. Magnitudes in dB are sums of 20·log10|r_i|, so
they stay exact far below the float64 underflow of the product (≈ −6000 dB).
No transfer-function polynomial is ever formed: those lose hundreds of dB at the
attenuations this model reaches (python-control issue #860; scipy #5648).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import validation as _v
from .errors import StackValueError
from .stack import Stack

TWO_PI = 2.0 * np.pi

#: Number of grid points processed at a time by the blocked kernels: a few complex
#: work arrays of this length fit in a core's L2 cache (8192 × 16 B = 128 kB each).
BLOCK_POINTS = 8192


def _check_stack(stack) -> Stack:
    if not isinstance(stack, Stack):
        raise StackValueError("stack", stack, "a vis_core.Stack (use Stack(...) or Stack.uniform(...))")
    return stack


def stage_index(stack: Stack, stage) -> int:
    """Normalise a 0-based stage index (negative counts from the top) or raise."""
    n = stack.n
    if isinstance(stage, bool) or not isinstance(stage, (int, np.integer)):
        raise StackValueError("stage", stage, f"an integer from {-n} to {n - 1}, or None for all stages")
    if not -n <= int(stage) < n:
        raise StackValueError("stage", stage, f"an integer from {-n} to {n - 1} for a {n}-stage stack")
    return int(stage) % n


def stage_ratios(masses: np.ndarray, z: np.ndarray, omega2: np.ndarray) -> np.ndarray:
    """Per-stage ratios r_i = X_i/X_{i−1} by the top-down continued fraction.

    Parameters
    ----------
    masses : ndarray, shape (n,)
        M_i [kg].
    z : ndarray, shape (n, ...) complex
        Element dynamic stiffnesses z_i [N/m], broadcastable against ``omega2``.
    omega2 : ndarray
        ω² [rad²/s²], the grid.

    Returns
    -------
    ndarray, shape (n, *broadcast(z[0], omega2).shape), complex
    """
    n = masses.size
    shape = np.broadcast_shapes(z.shape[1:], np.shape(omega2))
    ratios = np.empty((n,) + shape, dtype=complex)
    a = -masses[n - 1] * omega2  # a_n = −M_n ω²
    for i in range(n - 1, -1, -1):
        d = z[i] + a
        ratios[i] = z[i] / d
        if i:
            a = -masses[i - 1] * omega2 + z[i] * (a / d)
    return ratios


def _top_inverse_identical_elements(masses: np.ndarray, mw: np.ndarray) -> np.ndarray:
    """φ_1 = Y0/X_n for a stack whose elements are all identical (masses may differ).

    With the common element stiffness z, a reference mass M_ref = masses[-1] and
    mw = M_ref·ω²/z, the normalised continuant of the tridiagonal dynamic-stiffness
    matrix obeys φ_{n+1} = 1, φ_n = 1 − mw, φ_i = (2 − μ_i·mw) φ_{i+1} − φ_{i+2}
    with μ_i = M_i/M_ref; X_n/Y0 = 1/φ_1. For equal masses this is the Chebyshev
    recurrence of the third kind of GUIDE §1, V_n(x) with x = 1 − Mω²/(2z).
    Only multiply–adds per stage: no division, unlike the continued fraction.
    """
    n = masses.size
    ratios = masses / masses[-1]
    cur = 1.0 - mw
    if n == 1:
        return cur
    coeff_cache: dict[float, np.ndarray] = {}

    def coeff(mu: float) -> np.ndarray:
        c = coeff_cache.get(mu)
        if c is None:
            c = 2.0 - mw if mu == 1.0 else 2.0 - mu * mw
            coeff_cache[mu] = c
        return c

    # first step has φ_{n+1} = 1
    prev = cur
    cur = coeff(float(ratios[n - 2])) * prev
    cur -= 1.0
    nxt = np.empty_like(mw)
    for i in range(n - 3, -1, -1):
        np.multiply(coeff(float(ratios[i])), cur, out=nxt)
        nxt -= prev
        prev, cur, nxt = cur, nxt, prev
    return cur


def top_stage_db_grid(stack: Stack, stiffness_rows: np.ndarray | None, freq_hz: np.ndarray) -> np.ndarray:
    """dB of the top stage on a (rows × freq) grid; row i uses stiffness_rows[i] for every element.

    With ``stiffness_rows=None`` a single row with the stack's own stiffnesses is computed.
    Blocked over rows so that work arrays stay cache-sized; falls back to the
    continued fraction (exact in the log domain) where the continuant overflows.
    """
    omega = TWO_PI * freq_hz
    omega2 = omega * omega
    nf = freq_hz.size
    rows = 1 if stiffness_rows is None else stiffness_rows.size
    out = np.empty((rows, nf))
    if not stack.has_identical_elements:
        return _top_db_general(stack, stiffness_rows, omega, out)
    k_all = stack.stiffnesses[:1] if stiffness_rows is None else stiffness_rows
    k_complex = k_all * (1.0 + 1j * stack.loss_factors[0])  # K(1+jη) per row
    jwc = 1j * stack.dampings[0] * omega  # jωC per column
    m_omega2 = stack.masses[-1] * omega2  # M_ref·ω² per column
    block_rows = max(1, BLOCK_POINTS // max(nf, 1))
    cols = nf if nf <= BLOCK_POINTS else BLOCK_POINTS
    # overflow of the continuant (beyond ≈ −6000 dB) is expected and repaired below
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for c0 in range(0, nf, cols):
            c1 = min(nf, c0 + cols)
            w2 = m_omega2[None, c0:c1]
            row_jwc = jwc[None, c0:c1]
            for r0 in range(0, rows, block_rows):
                r1 = min(rows, r0 + block_rows)
                z = k_complex[r0:r1, None] + row_jwc
                phi = _top_inverse_identical_elements(stack.masses, w2 / z)
                target = out[r0:r1, c0:c1]
                np.log10(np.abs(phi), out=target)
                target *= -20.0
    bad = ~np.isfinite(out)
    if np.any(bad):
        bi, bj = np.nonzero(bad)
        z = k_complex[bi] + jwc[bj]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = stage_ratios(stack.masses, np.broadcast_to(z, (stack.n, z.size)), omega2[bj])
            vals = 20.0 * np.log10(np.abs(ratios)).sum(axis=0)
        out[bi, bj] = np.where(np.isnan(vals), np.inf, vals)  # NaN only at an exact undamped resonance
    return out


def _top_db_general(stack: Stack, stiffness_rows, omega: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Continued-fraction path for elements that differ (C_i or η_i per element)."""
    omega2 = omega * omega
    nf = omega.size
    rows = out.shape[0]
    eta = stack.loss_factors[:, None, None]
    jwc = 1j * stack.dampings[:, None, None] * omega[None, None, :]
    block_rows = max(1, BLOCK_POINTS // max(nf, 1))
    for r0 in range(0, rows, block_rows):
        r1 = min(rows, r0 + block_rows)
        if stiffness_rows is None:
            k = stack.stiffnesses[:, None, None]
        else:
            k = np.broadcast_to(stiffness_rows[None, r0:r1, None], (stack.n, r1 - r0, 1))
        z = k * (1.0 + 1j * eta) + jwc
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = stage_ratios(stack.masses, z, omega2[None, :])
            vals = 20.0 * np.log10(np.abs(ratios)).sum(axis=0)
        out[r0:r1] = np.where(np.isnan(vals), np.inf, vals)  # NaN only at an exact undamped resonance
    return out


@dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """Response of selected stages at a set of frequencies.

    Attributes
    ----------
    freq_hz : ndarray, shape (m,)
        Frequencies [Hz], as given.
    stages : ndarray of int, shape (s,)
        0-based stage indices (0 = on the base, n−1 = top).
    complex_response : ndarray, shape (s, m)
        X_r/Y0 [-]. Underflows to 0 below ≈ −6000 dB; use ``magnitude_db`` there.
    magnitude_db : ndarray, shape (s, m)
        20·log10|X_r/Y0| [dB] (Eq. 7), computed as a sum of logarithms.
    phase_deg : ndarray, shape (s, m)
        Phase of X_r/Y0 [deg], unwrapped along frequency (for sorted ``freq_hz``
        dense enough that the phase moves < 180° between neighbours).

    An undamped stack (every C_i = η_i = 0) evaluated exactly at one of its natural
    frequencies has an unbounded response: +inf dB (and complex inf), NaN phase.
    """

    freq_hz: np.ndarray
    stages: np.ndarray
    complex_response: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray

    def __iter__(self):
        """Unpack as ``mag_db, phase_deg, freq_hz`` (python-control style)."""
        return iter((self.magnitude_db, self.phase_deg, self.freq_hz))


def frequency_response(stack: Stack, freq_hz, stages=None) -> FrequencyResponse:
    """Complex transmissibility, dB (Eq. 7) and unwrapped phase of the chosen stages.

    Parameters
    ----------
    stack : Stack
    freq_hz : array_like, shape (m,)
        Frequencies [Hz], > 0.
    stages : None, int or sequence of int
        0-based stage indices (negative counts from the top); None = all stages.
    """
    stack = _check_stack(stack)
    f = _v.frequencies("freq_hz", freq_hz)
    if stages is None:
        idx = np.arange(stack.n)
    elif isinstance(stages, (int, np.integer)) and not isinstance(stages, bool):
        idx = np.array([stage_index(stack, stages)])
    else:
        try:
            seq = list(stages)
        except TypeError:
            raise StackValueError("stages", stages, "None, an integer, or a sequence of integers") from None
        if not seq:
            raise StackValueError("stages", stages, "at least one stage index")
        idx = np.array([stage_index(stack, s) for s in seq])
    _v.check_grid_size("stages × freq_hz", idx.size * f.size)
    omega = TWO_PI * f
    # an undamped stack driven exactly at a natural frequency divides by zero: its
    # response is unbounded there, reported as +inf dB with an undefined (NaN) phase
    with np.errstate(divide="ignore", invalid="ignore", under="ignore"):
        ratios = stage_ratios(stack.masses, stack.element_dynamic_stiffness(omega), omega * omega)
        cum = np.cumprod(ratios, axis=0)[idx]
        log_mag = np.cumsum(np.log10(np.abs(ratios)), axis=0)[idx]
    angles = np.cumsum(np.angle(ratios), axis=0)[idx]
    unbounded = ~np.all(np.isfinite(ratios), axis=0)
    if np.any(unbounded):
        ok = ~unbounded
        cum[:, unbounded] = np.inf
        log_mag[:, unbounded] = np.inf
        phase = np.full_like(angles, np.nan)
        phase[:, ok] = np.unwrap(angles[:, ok], axis=-1)
    else:
        phase = np.unwrap(angles, axis=-1)
    return FrequencyResponse(
        freq_hz=f,
        stages=idx,
        complex_response=cum,
        magnitude_db=20.0 * log_mag,
        phase_deg=np.degrees(phase),
    )


def _one_stage_or_all(stack, stage):
    return None if stage is None else stage_index(_check_stack(stack), stage)


def transmissibility(stack: Stack, freq_hz, stage=-1) -> np.ndarray:
    """Complex transmissibility X_r/Y0 [-] of stage ``stage`` (Eqs. 4–6, Oliva et al. 1992).

    Parameters
    ----------
    stack : Stack
    freq_hz : array_like, shape (m,)
        Frequencies [Hz], each > 0.
    stage : int or None
        0-based stage (0 = on the base, −1 = top, which carries the tunnel junction).
        None returns every stage.

    Returns
    -------
    ndarray, complex, shape (m,) — or (n, m) when ``stage is None``.
    """
    resp = frequency_response(stack, freq_hz, _one_stage_or_all(stack, stage))
    return resp.complex_response if stage is None else resp.complex_response[0]


def transmissibility_db(stack: Stack, freq_hz, stage=-1) -> np.ndarray:
    """20·log10|X_r/Y0| [dB] of one stage (−1 = top) or of all (None); Eq. 7."""
    resp = frequency_response(stack, freq_hz, _one_stage_or_all(stack, stage))
    return resp.magnitude_db if stage is None else resp.magnitude_db[0]


def phase_deg(stack: Stack, freq_hz, stage=-1) -> np.ndarray:
    """Unwrapped phase of X_r/Y0 [deg] of one stage (−1 = top) or of all (None)."""
    resp = frequency_response(stack, freq_hz, _one_stage_or_all(stack, stage))
    return resp.phase_deg if stage is None else resp.phase_deg[0]
