"""The one evaluation kernel of the chain model: X_r/Y0 of n masses on n elements.

Every vis_core function that evaluates the stack's response calls this module; nothing
else runs the recursion. docs/MODEL.md ("The kernel") describes it for callers that
bring their own element models (frequency-dependent stiffness, measured tables, Monte
Carlo draws).

Inputs shared by every function
-------------------------------
masses : array_like, shape (..., n)
    Plate masses M_i [kg], from the base up. Mass 0 sits on element 0, which sits on
    the vibrating base; mass n−1 is the top (it carries the tunnel junction).
z : array_like or tuple of array_like, complex, shape (..., n, nf) or (..., 1, nf)
    Element dynamic stiffness z_i(ω) [N/m]: the force element i transmits per unit
    relative displacement of its two ends, at e^{jωt}. For the paper's rubber
    z = K(1 + jη) + jωC; any model works (a complex-modulus table, a pneumatic leg).
    A stage axis of length 1 gives every element the same z ("identical elements"),
    which lets :func:`top_db` use the division-free continuant. A tuple is a sum of
    terms, added one block at a time, so that e.g. K_p(1 + jη) + jωC over a large
    K × f grid is never stored whole.
omega : array_like, shape (..., nf)
    Angular frequencies ω [rad/s], > 0.

The leading (batch) dimensions of ``masses[..., :]``, ``z[..., :, :]`` and
``omega[..., :]`` broadcast against each other by numpy's rules, and the frequency axes
of ``z`` and ``omega`` likewise: masses (designs, draws, n) with one element table
z (n, nf) and one grid omega (nf,) give results of shape (designs, draws, nf). Broadcast
inputs are never expanded: work is done in blocks of ``BLOCK_POINTS`` grid points, so
memory stays near the size of the output. Inputs are used as given; the public
functions validate them.

The recursion
-------------
Writing a_i for the dynamic stiffness seen at mass i looking up the stack,

    a_{n−1} = −M_{n−1} ω²,
    D_i = z_i + a_i,    r_i = X_i/X_{i−1} = z_i/D_i,    q_i = 1 − r_i = a_i/D_i,
    a_{i−1} = −M_{i−1} ω² + z_i q_i,

and X_r/Y0 = ∏_{i≤r} r_i: a continued fraction from the top down that carries 1 − r_i as
its own quotient, so nothing is the difference of two numbers near 1. Magnitudes are
sums of logarithms (exact far below the float64 underflow of the product, ≈ −6000 dB),
phases sums of per-stage angles (continuous in ω; see :func:`passive_angle`). For
identical elements the normalised continuant φ_n = 1, φ_{n−1} = 1 − μ_{n−1} w,
φ_i = (2 − μ_i w) φ_{i+1} − φ_{i+2}, w = M_{n−1} ω²/z, μ_i = M_i/M_{n−1}, gives
X_{n−1}/Y0 = 1/φ_0 with one complex division per point instead of one per stage.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .constants import BLOCK_POINTS

ComplexArray = NDArray[np.complexfloating]
FloatArray = NDArray[np.floating]
#: A z argument: one array, or a tuple of arrays that add up to it.
Stiffness = ArrayLike | Sequence[ArrayLike]

_HALF_PI = 0.5 * np.pi


# -- shapes and blocks ---------------------------------------------------------------------
class _Operand:
    """One input seen as rows of its broadcast batch: ``rows(r0, r1)`` gives rows r0:r1.

    ``core`` trailing axes belong to the input itself (stage, frequency); the leading axes
    broadcast against the common batch shape. A full input is reshaped once; a broadcast
    one is gathered block by block (never expanded).
    """

    def __init__(self, x: np.ndarray, core: int, batch: tuple[int, ...]):
        lead = x.shape[: x.ndim - core]
        self.core_shape = x.shape[x.ndim - core :]
        pad = (1,) * (len(batch) - len(lead)) + lead
        self.kind = "one" if all(s == 1 for s in pad) else "full" if pad == batch else "gather"
        if self.kind == "one":
            self.x = x.reshape((1,) + self.core_shape)
        elif self.kind == "full":
            self.x = x.reshape((-1,) + self.core_shape)
        else:
            self.x = x.reshape(pad + self.core_shape)
            self.pad = pad
            self.batch = batch

    def rows(self, r0: int, r1: int) -> np.ndarray:
        if self.kind == "one":
            return self.x
        if self.kind == "full":
            return self.x[r0:r1]
        idx = np.unravel_index(np.arange(r0, r1), self.batch)
        sel = tuple(i if s > 1 else 0 for i, s in zip(idx, self.pad))
        return self.x[sel]


class _Grid:
    """Validated shapes of (masses, z, omega) and their block iteration."""

    def __init__(self, masses: ArrayLike, z: Stiffness, omega: ArrayLike, extra: Stiffness | None = None):
        m = np.asarray(masses, dtype=float)
        terms = [np.asarray(t) for t in z] if isinstance(z, (tuple, list)) else [np.asarray(z)]
        w = np.asarray(omega, dtype=float)
        if m.ndim < 1 or w.ndim < 1 or any(t.ndim < 2 for t in terms):
            raise ValueError("masses need shape (..., n), z (..., n or 1, nf), omega (..., nf)")
        n = m.shape[-1]
        stages = np.broadcast_shapes(*(t.shape[-2:-1] for t in terms))[0]
        if stages not in (1, n):
            raise ValueError(f"z has {stages} elements on its stage axis; {n} masses need {n} or 1")
        extra_terms = []
        if extra is not None:
            extra_terms = [np.asarray(t) for t in extra] if isinstance(extra, (tuple, list)) else [np.asarray(extra)]
        every = terms + extra_terms
        self.nf = np.broadcast_shapes(*(t.shape[-1:] for t in every), w.shape[-1:])[0]
        self.batch = np.broadcast_shapes(m.shape[:-1], *(t.shape[:-2] for t in every), w.shape[:-1])
        self.rows = int(np.prod(self.batch, dtype=np.int64))
        self.n = n
        self.identical = stages == 1 and all(t.shape[-2] == 1 for t in extra_terms)
        self._m = _Operand(m, 1, self.batch)
        self._z = [_Operand(t, 2, self.batch) for t in terms]
        self._dz = [_Operand(t, 2, self.batch) for t in extra_terms]
        self._w = _Operand(w, 1, self.batch)
        self.uniform_rows = self._m.kind == "one"  # the same masses for every row

    def blocks(self) -> Iterator[tuple[slice, slice]]:
        cols = max(1, min(self.nf, BLOCK_POINTS))
        step = max(1, BLOCK_POINTS // cols)
        for r0 in range(0, self.rows, step):
            r1 = min(self.rows, r0 + step)
            for c0 in range(0, self.nf, cols):
                yield slice(r0, r1), slice(c0, min(self.nf, c0 + cols))

    @staticmethod
    def _cols(x: np.ndarray, cs: slice) -> np.ndarray:
        return x if x.shape[-1] == 1 else x[..., cs]

    def masses(self, rs: slice) -> np.ndarray:
        """(R or 1, n) masses of the rows."""
        return self._m.rows(rs.start, rs.stop)

    def omega(self, rs: slice, cs: slice) -> np.ndarray:
        """(R or 1, C or 1) angular frequencies."""
        return self._cols(self._w.rows(rs.start, rs.stop), cs)

    def z(self, rs: slice, cs: slice) -> np.ndarray:
        """(R or 1, n or 1, C or 1) element stiffnesses (terms added)."""
        out = None
        for op in self._z:
            part = self._cols(op.rows(rs.start, rs.stop), cs)
            out = part.astype(complex) if out is None else out + part
        assert out is not None
        return out

    def dz(self, rs: slice, cs: slice) -> np.ndarray:
        out: np.ndarray = np.zeros((1, 1, 1), dtype=complex)
        for op in self._dz:
            out = out + self._cols(op.rows(rs.start, rs.stop), cs)
        return out

    def empty(self, dtype) -> np.ndarray:
        return np.empty((self.rows, self.nf), dtype=dtype)

    def shaped(self, out: np.ndarray) -> np.ndarray:
        return out.reshape(self.batch + (self.nf,))


# -- the recursion ---------------------------------------------------------------------------
def _ratios_top_down(m: np.ndarray, z: np.ndarray, w2: np.ndarray) -> Iterator[tuple[int, np.ndarray]]:
    """Yield (i, r_i) for i = n−1 … 0: the continued fraction on one block.

    m (R|1, n), z (R|1, n|1, C|1), w2 (R|1, C|1); each r_i has the block's broadcast shape.
    """
    n = m.shape[-1]
    identical = z.shape[-2] == 1
    a = -m[:, n - 1 : n] * w2  # a_{n−1} = −M_{n−1} ω²
    for i in range(n - 1, -1, -1):
        zi = z[:, 0 if identical else i, :]
        inv = 1.0 / (zi + a)  # 1/D_i
        yield i, zi * inv  # r_i = z_i/D_i
        if i:
            a = zi * (a * inv) - m[:, i - 1 : i] * w2  # a_{i−1} = z_i q_i − M_{i−1} ω²


def passive_angle(ratio: np.ndarray) -> np.ndarray:
    """Phase [rad] of per-stage ratios r_i, in [−π, π/2): their sum is continuous in ω.

    For passive elements (Re z > 0, Im z ≥ 0, i.e. z = K(1 + jη) + jωC or any spring–damper
    network) every a_i lies in the closed upper half-plane, so arg(a_i/z_i) ∈ (−π/2, π] and
    arg r_i = −arg(1 + a_i/z_i) ∈ [−π, π/2): r_i never crosses the branch cut of the
    principal angle except where it is exactly negative real (a lossless element under a
    lossless stack), where the limit of vanishing damping is −π. Mapping the principal
    angles above π/2 (only +π, or rounding of a lossless case) by −2π therefore makes
    Σ_{i≤r} arg r_i the phase continuous from DC, with the −180° steps of an undamped
    resonance, and no unwrapping along frequency is needed.
    """
    ang = np.angle(ratio)
    return np.where(ang > _HALF_PI, ang - 2.0 * np.pi, ang)


def stage_ratios(masses: ArrayLike, z: Stiffness, omega: ArrayLike) -> ComplexArray:
    """Per-stage ratios r_i = X_i/X_{i−1}, shape (..., n, nf) (module docstring for inputs)."""
    g = _Grid(masses, z, omega)
    out = np.empty((g.rows, g.n, g.nf), dtype=complex)
    for rs, cs in g.blocks():
        w = g.omega(rs, cs)
        for i, r in _ratios_top_down(g.masses(rs), g.z(rs, cs), w * w):
            out[rs, i, cs] = r
    return out.reshape(g.batch + (g.n, g.nf))


class StageResponses(NamedTuple):
    """Every stage's response, each of shape (..., n, nf).

    response : X_r/Y0 [-], complex (the product of the ratios; underflows to 0 below
        ≈ −6000 dB, +inf where an undamped stack is driven exactly at resonance).
    db : 20·log10|X_r/Y0| [dB], a sum of logarithms (+inf at such a resonance).
    phase_rad : arg(X_r/Y0) [rad], continuous from DC (NaN at such a resonance).
    """

    response: ComplexArray
    db: FloatArray
    phase_rad: FloatArray


def stage_responses(masses: ArrayLike, z: Stiffness, omega: ArrayLike) -> StageResponses:
    """X_r/Y0, its dB and its continuous phase for every stage r (module docstring for inputs)."""
    # an undamped stack driven exactly at a natural frequency divides by zero: its response
    # is unbounded there, reported as +inf dB with an undefined (NaN) phase
    with np.errstate(divide="ignore", invalid="ignore", under="ignore", over="ignore"):
        ratios = stage_ratios(masses, z, omega)
        response = np.cumprod(ratios, axis=-2)
        db = 20.0 * np.cumsum(np.log10(np.abs(ratios)), axis=-2)
        phase = np.cumsum(passive_angle(ratios), axis=-2)
    unbounded = np.broadcast_to(~np.all(np.isfinite(ratios), axis=-2, keepdims=True), ratios.shape)
    if np.any(unbounded):
        response[unbounded] = np.inf
        db[unbounded] = np.inf
        phase[unbounded] = np.nan
    return StageResponses(response=response, db=db, phase_rad=phase)


def _continuant_inverse(m: np.ndarray, z: np.ndarray, w2: np.ndarray, uniform_rows: bool) -> np.ndarray:
    """φ_0 = Y0/X_{n−1} for identical elements (z of shape (R|1, 1, C|1)) on one block."""
    n = m.shape[-1]
    mref = m[:, n - 1 : n]
    w = (mref * w2) / z[:, 0, :]  # M_{n−1} ω²/z: the one division per point
    cur = 1.0 - w  # φ_{n−1}
    if n == 1:
        return cur
    mu = m / mref
    cache: dict[float, np.ndarray] = {}

    def coeff(i: int) -> np.ndarray:
        if not uniform_rows:
            return 2.0 - mu[:, i : i + 1] * w
        key = float(mu[0, i])
        c = cache.get(key)
        if c is None:
            c = 2.0 - w if key == 1.0 else 2.0 - key * w
            cache[key] = c
        return c

    prev = cur
    cur = coeff(n - 2) * prev
    cur -= 1.0  # φ_n = 1
    nxt = np.empty(np.broadcast_shapes(cur.shape, w.shape), dtype=complex)
    for i in range(n - 3, -1, -1):
        np.multiply(coeff(i), cur, out=nxt)
        nxt -= prev
        prev, cur, nxt = cur, nxt, prev
    return cur


#: Stages multiplied together between two renormalisations of the running product in
#: :func:`_log10_sum`: one abs and one log per this many stages instead of per stage.
_RENORMALISE_EVERY = 8


def _log10_sum(m: np.ndarray, z: np.ndarray, w2: np.ndarray) -> np.ndarray:
    """Σ log10|r_i| by the continued fraction on one block (+inf at an exact resonance).

    The ratios are multiplied together and the product's log taken (and the product
    renormalised to modulus 1) every ``_RENORMALISE_EVERY`` stages. Where that product
    under- or overflowed in between (|r_i| below 1e-38 per stage on average), the sum is
    taken again one stage at a time.
    """
    n = m.shape[-1]
    acc: np.ndarray | float = 0.0
    prod: np.ndarray | None = None
    for i, r in _ratios_top_down(m, z, w2):
        prod = r if prod is None else prod * r
        if (n - i) % _RENORMALISE_EVERY == 0 or i == 0:
            mag = np.abs(prod)
            acc = acc + np.log10(mag)
            prod = prod / mag
    out = np.asarray(acc)
    bad = ~np.isfinite(out)
    if np.any(bad):
        exact = _log10_sum_per_stage(m, z, w2)
        out = np.where(bad, exact, out)
    return np.where(np.isnan(out), np.inf, out)


def _log10_sum_per_stage(m: np.ndarray, z: np.ndarray, w2: np.ndarray) -> np.ndarray:
    acc: np.ndarray | float = 0.0
    for _, r in _ratios_top_down(m, z, w2):
        acc = acc + np.log10(np.abs(r))
    return np.asarray(acc)


def _top_log10(masses: ArrayLike, z: Stiffness, omega: ArrayLike, scale: float) -> FloatArray:
    """scale·log10|X_{n−1}/Y0| on the grid (scale 1 for log10, 20 for dB)."""
    g = _Grid(masses, z, omega)
    out = g.empty(float)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        for rs, cs in g.blocks():
            m, zb, w = g.masses(rs), g.z(rs, cs), g.omega(rs, cs)
            w2 = w * w
            target = out[rs, cs]
            if not g.identical:
                target[...] = _log10_sum(m, zb, w2)
                target *= scale
                continue
            np.log10(np.abs(_continuant_inverse(m, zb, w2, g.uniform_rows)), out=target)
            target *= -scale
            # the continuant overflowed (beyond ≈ −6000 dB) or hit a resonance: a sum is one
            # pass over the block and is not finite exactly when some value is not
            if not np.isfinite(target.sum()):
                bi, bj = np.nonzero(~np.isfinite(target))
                mb = m[bi] if m.shape[0] > 1 else m
                zf = np.broadcast_to(zb[:, 0, :], target.shape)[bi, bj]
                wf = np.broadcast_to(w2, target.shape)[bi, bj]
                target[bi, bj] = scale * _log10_sum(mb, zf[:, None, None], wf[:, None])[:, 0]
    return g.shaped(out)


def top_log10_magnitude(masses: ArrayLike, z: Stiffness, omega: ArrayLike) -> FloatArray:
    """log10|X_{n−1}/Y0| of the top stage, shape (..., nf) (module docstring for inputs).

    Identical elements (a stage axis of length 1 in ``z``) take the division-free
    continuant; where it overflows (beyond ≈ −6000 dB) or is not finite, and for
    differing elements, the continued fraction in the log domain. +inf where an
    undamped stack is driven exactly at a natural frequency.
    """
    return _top_log10(masses, z, omega, 1.0)


def top_db(masses: ArrayLike, z: Stiffness, omega: ArrayLike) -> FloatArray:
    """20·log10|X_{n−1}/Y0| [dB] of the top stage, shape (..., nf); see :func:`top_log10_magnitude`."""
    return _top_log10(masses, z, omega, 20.0)


def top_log_response(masses: ArrayLike, z: Stiffness, omega: ArrayLike) -> ComplexArray:
    """ln(X_{n−1}/Y0) of the top stage, shape (..., nf), by the continued fraction.

    Re = ln|X/Y0| (exact far below float64 underflow; ×20/ln 10 for dB), Im = the phase
    [rad], continuous from DC (:func:`passive_angle`). +inf + NaN·j at an exact undamped
    resonance.
    """
    g = _Grid(masses, z, omega)
    out = g.empty(complex)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        for rs, cs in g.blocks():
            w = g.omega(rs, cs)
            acc = None
            for _, r in _ratios_top_down(g.masses(rs), g.z(rs, cs), w * w):
                term = np.log(np.abs(r)) + 1j * passive_angle(r)
                acc = term if acc is None else acc + term
            assert acc is not None
            acc = np.where(np.isnan(acc.real), complex(np.inf, np.nan), acc)
            out[rs, cs] = acc
    return g.shaped(out)


def top_log_derivative(masses: ArrayLike, z: Stiffness, dz: Stiffness, omega: ArrayLike) -> ComplexArray:
    """d ln(X_{n−1}/Y0)/dω [s/rad] of the top stage, shape (..., nf).

    ``dz`` is dz_i/dω [N·s/(m·rad)] with the shape conventions of ``z`` (jC for the
    paper's rubber). Differentiating the recursion:

        d ln r_i/dω = z_i'/z_i − D_i'/D_i,    D_i' = z_i' + a_i',
        a_{n−1}' = −2 M_{n−1} ω,    a_{i−1}' = −2 M_{i−1} ω + z_i' q_i² + a_i' r_i²,

    so Re of the result is d ln|T|/dω, zero at every extremum of |T|: the main-peak search
    solves for its root (d|T|²/dω = 2|T|² Re(d ln T/dω)).
    """
    return _log_derivatives(masses, z, dz, omega, second=False)[0]


class LogDerivatives(NamedTuple):
    """The top stage's d ln T/dω and d² ln T/dω² (T = X_{n−1}/Y0), each of shape (..., nf).

    first : d ln T/dω [s/rad]; Re is d ln|T|/dω.
    second : d² ln T/dω² [s²/rad²].
    """

    first: ComplexArray
    second: ComplexArray


def top_log_derivatives(masses: ArrayLike, z: Stiffness, dz: Stiffness, omega: ArrayLike) -> LogDerivatives:
    """d ln T/dω and d² ln T/dω² of the top stage T = X_{n−1}/Y0 (:class:`LogDerivatives`).

    For elements whose z is affine in ω (z_i'' = 0, as the paper's K(1 + jη) + jωC);
    ``dz`` as in :func:`top_log_derivative`. Differentiating its recursion once more, with
    q_i' = (a_i' r_i − z_i' q_i)/D_i = −r_i':

        d² ln r_i/dω² = −(z_i'/z_i)² − D_i''/D_i + (D_i'/D_i)²,    D_i'' = a_i'',
        a_{n−1}'' = −2 M_{n−1},    a_{i−1}'' = −2 M_{i−1} + a_i'' r_i² − 2 (a_i' r_i − z_i' q_i)²/D_i.

    Both come from one pass of the recursion: Newton's method on the slope (the main-peak
    search) needs the slope and its derivative at every step.
    """
    return LogDerivatives(*_log_derivatives(masses, z, dz, omega, second=True))


def _log_derivatives(masses, z, dz, omega, second: bool) -> tuple:
    g = _Grid(masses, z, omega, extra=dz)
    out = g.empty(complex)
    out2 = g.empty(complex)  # filled only for ``second``
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for rs, cs in g.blocks():
            m, zb, dzb, w = g.masses(rs), g.z(rs, cs), g.dz(rs, cs), g.omega(rs, cs)
            n = m.shape[-1]
            same = zb.shape[-2] == 1
            same_d = dzb.shape[-2] == 1
            w2 = w * w
            a = -m[:, n - 1 : n] * w2
            da = -2.0 * m[:, n - 1 : n] * w
            d2a = -2.0 * m[:, n - 1 : n] + 0j
            acc = acc2 = None
            for i in range(n - 1, -1, -1):
                zi = zb[:, 0 if same else i, :]
                dzi = dzb[:, 0 if same_d else i, :]
                inv = 1.0 / (zi + a)
                r, q = zi * inv, a * inv
                dd = (dzi + da) * inv  # D_i'/D_i
                dlz = dzi / zi
                term = dlz - dd
                acc = term if acc is None else acc + term
                if second:
                    term2 = dd * dd - dlz * dlz - d2a * inv
                    acc2 = term2 if acc2 is None else acc2 + term2
                if i:
                    if second:
                        s = da * r - dzi * q
                        d2a = -2.0 * m[:, i - 1 : i] + d2a * r * r - 2.0 * s * s * inv
                    da = -2.0 * m[:, i - 1 : i] * w + dzi * q * q + da * r * r
                    a = zi * q - m[:, i - 1 : i] * w2
            assert acc is not None
            out[rs, cs] = acc
            if acc2 is not None:
                out2[rs, cs] = acc2
    return g.shaped(out), (g.shaped(out2) if second else None)
