"""First flexural mode of a thin (Kirchhoff) plate: where a "rigid" mass stops being rigid.

An isolation chain treats each plate, slab or granite block as a rigid mass. That holds
below the plate's first flexural resonance; above it the plate is a structure, not a mass,
and the lumped model is not to be trusted. For a plate of thickness h, flexural rigidity
D = E h³ / (12 (1 − ν²)) and mass per area ρh, classical (Kirchhoff) plate theory gives

    ω = (λ² / a²) · √(D / (ρ h))        [rad/s]                     (Leissa 1969, Eq. 1.4)

with a the side length (rectangles, along the longer side) or the radius (discs), and λ² a
number set by the shape, the aspect ratio, ν and the edge support.

* **Rectangles** (free, simply supported or clamped on all four edges): the Rayleigh–Ritz
  method with products of Legendre polynomials times a boundary function (1 for a free
  edge, 1 − ξ² for simple support, (1 − ξ²)² for a clamped edge: Bhat 1985's approach of
  polynomials that satisfy the geometric edge conditions). Ritz values are upper bounds that
  converge from above; with 12 × 12 terms they agree with the exact simply supported value
  π²(1 + (a/b)²) to better than 1e-9 and with Leissa's (1973) tabulated free and clamped
  values to their printed precision (tests/vis_core/test_plate_modes.py).
* **Discs**: the exact frequency equations in Bessel functions J_n and modified Bessel
  functions I_n (Leissa 1969, Sec. 2.1), solved with Brent's method for n = 0 … 5 nodal
  diameters; the lowest root that is not a rigid-body motion is the first flexural mode.

A free plate (one resting on compliant pads or air legs) has three rigid-body modes at
zero frequency; they are the lumped model's own degrees of freedom and are skipped.
Kirchhoff theory ignores shear deformation and rotary inertia: it overestimates the
frequency of thick plates (about 5 % at h/a = 0.1, more for thicker blocks), which
:class:`FlexuralMode` states in ``note``.

References
----------
.. [1] A. W. Leissa, "Vibration of Plates", NASA SP-160 (1969).
.. [2] A. W. Leissa, "The free vibration of rectangular plates", J. Sound Vib. 31, 257 (1973).
.. [3] R. B. Bhat, "Natural frequencies of rectangular plates using characteristic orthogonal
   polynomials in Rayleigh–Ritz method", J. Sound Vib. 102, 493 (1985).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre as _leg
from scipy import linalg, optimize, special

from . import validation as _v
from .errors import StackValueError
from .wording import number

SUPPORTS = ("free", "simply_supported", "clamped")

#: Ritz terms per direction for rectangles (144 unknowns; one eigen-solve ≈ 1 ms).
RITZ_TERMS = 12

#: Largest aspect ratio (long side / short side) accepted: beyond this a plate is a beam.
MAX_ASPECT_RATIO = 20.0

# Rigid-body modes of a free plate have λ² ≈ 0 (round-off ~1e-6 here); elastic ones ≥ ≈ 5.
_RIGID_LAMBDA2 = 1e-3


@dataclass(frozen=True)
class FlexuralMode:
    """The first flexural mode of a plate.

    Attributes
    ----------
    frequency_hz : float
        First flexural natural frequency [Hz] (rigid-body modes of a free plate excluded).
    frequency_parameter : float
        λ² = ω a² √(ρh/D) [-] (Leissa's convention; a = longer side, or radius).
    shape, support : str
    thickness_ratio : float
        h / (shortest in-plane dimension) [-]; Kirchhoff theory is a thin-plate result.
    note : str
        How far the thin-plate result can be trusted for this thickness.
    method : str
        "exact (Bessel)", "exact (Navier)" or "Rayleigh–Ritz, 12 × 12 Legendre terms".
    """

    frequency_hz: float
    frequency_parameter: float
    shape: str
    support: str
    thickness_ratio: float
    note: str
    method: str


def flexural_rigidity(youngs_modulus_pa: float, poisson_ratio: float, thickness_m: float) -> float:
    """D = E h³ / (12 (1 − ν²)) [N·m] (Leissa 1969, Eq. 1.2)."""
    e = _v.positive_scalar("youngs_modulus_pa", youngs_modulus_pa)
    nu = _poisson(poisson_ratio)
    h = _v.positive_scalar("thickness_m", thickness_m)
    return e * h**3 / (12.0 * (1.0 - nu * nu))


def _poisson(value) -> float:
    nu = _v.finite_scalar("poisson_ratio", value)
    if not -1.0 < nu < 0.5:
        raise StackValueError(
            "poisson_ratio", value, "a number in (−1, 0.5) for a plate (0.5 is an incompressible rubber)"
        )
    return nu


def _bounded(name: str, value, limit: float) -> float:
    v = _v.positive_scalar(name, value)
    if v > limit:
        raise StackValueError(name, value, f"a value > 0 and ≤ {number(limit, 6)} (SI units)")
    return v


def _support(value: str) -> str:
    if value not in SUPPORTS:
        raise StackValueError("support", value, f"one of {SUPPORTS}")
    return value


# -- rectangles: Rayleigh–Ritz ----------------------------------------------------------
def _boundary_basis(support: str, terms: int):
    """Legendre-series coefficients of g(ξ)·P_i(ξ), i < terms, and of their 1st/2nd derivatives."""
    g: np.ndarray = {
        "free": np.array([1.0]),
        "simply_supported": _leg.poly2leg([1.0, 0.0, -1.0]),
        "clamped": _leg.poly2leg([1.0, 0.0, -2.0, 0.0, 1.0]),
    }[support]
    funcs = []
    for i in range(terms):
        p = np.zeros(i + 1)
        p[i] = 1.0
        c = _leg.legmul(g, p)
        funcs.append((c, _leg.legder(c, 1), _leg.legder(c, 2)))
    return funcs


@lru_cache(maxsize=16)
def _ritz_integrals(support: str, terms: int):
    """1-D integrals ∫ X_i^(r) X_k^(s) dξ over [−1, 1] for r, s ∈ {0, 1, 2} (exact Gauss–Legendre)."""
    nodes, weights = _leg.leggauss(terms + 6)  # integrands are polynomials of degree ≤ 2·terms + 6
    funcs = _boundary_basis(support, terms)
    vals = np.array([[_leg.legval(nodes, f[r]) for f in funcs] for r in range(3)])  # (3, terms, q)
    out = {}
    for r in range(3):
        for s in range(3):
            out[(r, s)] = (vals[r] * weights) @ vals[s].T
    return out


@lru_cache(maxsize=256)
def _rect_lambda2(support: str, aspect: float, nu: float, terms: int = RITZ_TERMS) -> float:
    """λ² of the first flexural mode of an a × b plate, a/b = aspect ≥ 1, all edges ``support``."""
    if support == "simply_supported":
        return float(np.pi**2 * (1.0 + aspect**2))  # Navier: ω₁₁ = π²(1/a² + 1/b²)√(D/ρh)
    return _rect_lambda2_ritz(support, aspect, nu, terms)


def _rect_lambda2_ritz(support: str, aspect: float, nu: float, terms: int = RITZ_TERMS) -> float:
    """Rayleigh–Ritz λ² (any support) with D = ρh = a = 1, b = 1/aspect; see the module docstring."""
    ints = _ritz_integrals(support, terms)
    a, b = 1.0, 1.0 / aspect
    cx, cy = 2.0 / a, 2.0 / b  # d/dx = (2/a) d/dξ
    area = a * b / 4.0  # dx dy = (ab/4) dξ dη
    kron = np.kron
    stiff = area * (
        cx**4 * kron(ints[(2, 2)], ints[(0, 0)])
        + cy**4 * kron(ints[(0, 0)], ints[(2, 2)])
        + nu * cx**2 * cy**2 * (kron(ints[(2, 0)], ints[(0, 2)]) + kron(ints[(0, 2)], ints[(2, 0)]))
        + 2.0 * (1.0 - nu) * cx**2 * cy**2 * kron(ints[(1, 1)], ints[(1, 1)])
    )
    mass = area * kron(ints[(0, 0)], ints[(0, 0)])
    # g·P_i has the parity of i, so modes split into four symmetry classes (even/odd in ξ and
    # in η): four small eigen-problems instead of one of size terms², same eigenvalues
    parity = np.arange(terms) % 2
    per_class = []
    for px in (0, 1):
        for py in (0, 1):
            sel = np.nonzero(np.kron(parity == px, parity == py))[0]
            w2 = linalg.eigh(stiff[np.ix_(sel, sel)], mass[np.ix_(sel, sel)], eigvals_only=True)
            per_class.append(np.sqrt(np.clip(w2, 0.0, None)))  # ω with D = ρh = a = 1 is λ² itself
    lam2 = np.sort(np.concatenate(per_class))
    elastic = lam2[lam2 > _RIGID_LAMBDA2]
    return float(elastic[0])


# -- discs: exact Bessel frequency equations ----------------------------------------------
def _disc_determinant(lam, n: int, nu: float, support: str):
    """Frequency determinant of a disc at λ = ka for n nodal diameters (scaled by I_n(λ))."""
    j, dj = special.jv(n, lam), special.jvp(n, lam, 1)
    i, di = special.iv(n, lam), special.ivp(n, lam, 1)
    if support == "clamped":  # w = w_r = 0
        return (j * di - i * dj) / i
    # second derivatives from Bessel's equations
    d2j = -dj / lam - (1.0 - n * n / lam**2) * j
    d2i = -di / lam + (1.0 + n * n / lam**2) * i
    mj = lam**2 * d2j + nu * (lam * dj - n * n * j)  # radial moment M_r · a²/(−D)
    mi = lam**2 * d2i + nu * (lam * di - n * n * i)
    if support == "simply_supported":  # w = M_r = 0
        return (j * mi - i * mj) / i
    # free: M_r = 0 and the Kirchhoff effective shear V_r = 0
    vj = -(lam**3) * dj - (1.0 - nu) * n * n * (lam * dj - j)
    vi = lam**3 * di - (1.0 - nu) * n * n * (lam * di - i)
    return (mj * vi - mi * vj) / (i * i)


@lru_cache(maxsize=64)
def _disc_lambda2(support: str, nu: float) -> float:
    """λ² of the first flexural mode of a disc (radius a) with edge ``support``."""
    best = np.inf
    grid = np.linspace(0.3, 12.0, 400)  # roots are ≈ π apart: 0.03 steps cannot miss one
    for n in range(6):
        vals = _disc_determinant(grid, n, nu, support)  # vectorised over the scan
        sign = np.sign(vals)
        idx = np.nonzero(sign[:-1] * sign[1:] < 0)[0]
        for k in idx:
            root = optimize.brentq(_disc_determinant, grid[k], grid[k + 1], args=(n, nu, support), xtol=1e-14)
            if root * root > _RIGID_LAMBDA2 * 100:
                best = min(best, root * root)
                break
    if not np.isfinite(best):  # pragma: no cover - the scan covers every case's first root
        raise StackValueError("support", support, "a disc whose first mode lies below λ = 12")
    return float(best)


# -- public -------------------------------------------------------------------------------
def _thickness_note(ratio: float) -> str:
    if ratio <= 0.05:
        return "thin plate: Kirchhoff theory is accurate (shear and rotary inertia < 2 %)"
    if ratio <= 0.15:
        return (
            f"moderately thick (h/L = {number(ratio, 2)}): Kirchhoff theory overestimates the frequency by a few "
            "per cent (Mindlin theory lowers it)"
        )
    return (
        f"thick block (h/L = {number(ratio, 2)}): the Kirchhoff value is an upper bound; shear deformation "
        "lowers the true first mode noticeably"
    )


def plate_frequency_parameter(
    shape: str, support: str = "free", poisson_ratio: float = 0.3, aspect_ratio: float = 1.0
) -> float:
    """λ² = ω a² √(ρh/D) [-] of the first flexural mode (Leissa's convention).

    Parameters
    ----------
    shape : {"rectangular", "circular"}
    support : {"free", "simply_supported", "clamped"}
        The same condition on every edge.
    poisson_ratio : float
        ν [-].
    aspect_ratio : float
        Long side / short side ≥ 1 (rectangles; a is the long side).
    """
    sup = _support(support)
    nu = _poisson(poisson_ratio)
    if shape == "circular":
        return _disc_lambda2(sup, round(nu, 12))
    if shape != "rectangular":
        raise StackValueError("shape", shape, "'rectangular' or 'circular'")
    r = _v.positive_scalar("aspect_ratio", aspect_ratio)
    if r < 1.0:
        r = 1.0 / r
    if r > MAX_ASPECT_RATIO:
        raise StackValueError(
            "aspect_ratio", aspect_ratio, f"at most {number(MAX_ASPECT_RATIO, 6)} (a longer strip is a beam)"
        )
    return _rect_lambda2(sup, round(r, 12), round(nu, 12))


def first_flexural_mode(
    youngs_modulus_pa: float,
    poisson_ratio: float,
    density_kg_m3: float,
    thickness_m: float,
    *,
    length_m: float | None = None,
    width_m: float | None = None,
    diameter_m: float | None = None,
    support: str = "free",
) -> FlexuralMode:
    """First flexural mode of a rectangular (length × width) or circular (diameter) plate.

    Parameters
    ----------
    youngs_modulus_pa : float
        E [Pa].
    poisson_ratio : float
        ν [-].
    density_kg_m3 : float
        ρ [kg/m³].
    thickness_m : float
        h [m].
    length_m, width_m : float
        Sides of a rectangle [m] (give both), or
    diameter_m : float
        Diameter of a disc [m].
    support : {"free", "simply_supported", "clamped"}
        Edge condition on every edge. A plate on pads or air legs is close to free.

    Returns
    -------
    FlexuralMode
    """
    e = _bounded("youngs_modulus_pa", youngs_modulus_pa, 1e13)
    nu = _poisson(poisson_ratio)
    rho = _bounded("density_kg_m3", density_kg_m3, 1e5)
    h = _bounded("thickness_m", thickness_m, 1e3)
    sup = _support(support)
    d_rigidity = e * h**3 / (12.0 * (1.0 - nu * nu))
    if diameter_m is not None:
        if length_m is not None or width_m is not None:
            raise StackValueError(
                "diameter_m", diameter_m, "either diameter_m (a disc) or length_m and width_m, not both"
            )
        dia = _bounded("diameter_m", diameter_m, 1e3)
        a = dia / 2.0
        lam2 = plate_frequency_parameter("circular", sup, nu)
        shape, method, smallest = "circular", "exact (Bessel)", dia
    else:
        if length_m is None or width_m is None:
            raise StackValueError(
                "length_m", length_m, "length_m and width_m [m] of a rectangle, or diameter_m of a disc"
            )
        ln = _bounded("length_m", length_m, 1e3)
        wd = _bounded("width_m", width_m, 1e3)
        a, smallest = max(ln, wd), min(ln, wd)
        lam2 = plate_frequency_parameter("rectangular", sup, nu, a / smallest)
        shape = "rectangular"
        method = (
            "exact (Navier)"
            if sup == "simply_supported"
            else f"Rayleigh–Ritz, {RITZ_TERMS} × {RITZ_TERMS} Legendre terms"
        )
    omega = lam2 / a**2 * np.sqrt(d_rigidity / (rho * h))
    ratio = h / smallest
    return FlexuralMode(
        frequency_hz=float(omega / (2.0 * np.pi)),
        frequency_parameter=float(lam2),
        shape=shape,
        support=sup,
        thickness_ratio=float(ratio),
        note=_thickness_note(ratio),
        method=method,
    )
