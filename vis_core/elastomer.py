"""Elastomer pads from their geometry: shape factor, Gent–Lindley modulus, durometer, standing waves.

A rubber pad bonded (or held by friction) between two plates cannot bulge freely, so in
compression it is stiffer than its Young's modulus E says. Gent and Lindley (1959) give the
apparent compression modulus of a bonded block as

    E_a = E (1 + β S²),      with bulk compression:  1/E_a = 1/(E (1 + β S²)) + 1/B,

where S is the shape factor, the loaded area of one face over the force-free (bulging)
area — S = ab/(2(a + b)h) for an a × b pad of thickness h, S = d/(4h) for a disc — and
β ≈ 2 for square, circular or moderately rectangular pads (smaller for carbon-black filled
compounds; Gent and Lindley, Proc. Inst. Mech. Eng. 173, 111 (1959)). The pad's stiffness is
K = E_a A/h. With a frequency-dependent complex modulus E*(ω) (:mod:`vis_core.viscoelastic`)
the same holds at every frequency, K*(ω) = E_a*(ω) A/h.

A durometer reading gives E through Gent's (1958) relation between Shore A hardness S_A and
Young's modulus,

    E = 0.0981 (56 + 7.62336 S_A) / (0.137505 (254 − 2.54 S_A))   [MPa]

(A. N. Gent, Trans. Inst. Rubber Ind. 34, 46 (1958)), which Gent found appropriate above
about 40° hardness; below that it is used with a warning.

Limits
------
* A pad taller than it is wide is refused: it buckles or tilts, and the Gent–Lindley
  result (a thin-layer theory) does not describe it.
* Linear range: the Gent–Lindley modulus is a small-strain result, and the load–deflection
  curve of a bonded pad stiffens at larger compression. The default limit is 15 %
  static compressive strain, the usual design limit for rubber compression mounts; we found
  no single primary source that fixes the number, so it is a parameter (``strain_limit``):
  set it from the pad maker's data.
* Standing waves: above f = ½√(K/m_pad) (the first internal resonance of the pad between two
  heavier plates, ``element._standing_wave``) the pad is no longer a massless spring.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import ClassVar, cast

import numpy as np

from . import validation as _v
from .element import ElementStatics, IsolationElement, ValidityLimit, _label, _standing_wave, _text, bounded, length
from .errors import StackValueError
from .viscoelastic import ComplexModulus, ConstantModulus, modulus_from_dict
from .wording import number

PAD_SHAPES = ("rectangular", "circular")

#: Gent and Lindley (1959): β = 2 for square, circular and moderately rectangular pads.
GENT_LINDLEY_BETA = 2.0

#: Default linear range of a pad in compression (static strain); see the module docstring.
DEFAULT_STRAIN_LIMIT = 0.15
STRAIN_LIMIT_SOURCE = (
    "design convention for rubber compression mounts (Gent–Lindley is a small-strain result); "
    "no single primary source: set strain_limit from the pad maker's data"
)

#: Gent (1958) is appropriate above about 40° (Shore A / IRHD): warn below.
GENT_HARDNESS_RANGE = (40.0, 100.0)

#: Default pad density [kg/m³]: a fluoroelastomer (viton) compound (vis_core/data/solids.json).
DEFAULT_PAD_DENSITY = 1850.0


def modulus_from_shore_a(shore_a: float) -> float:
    """Young's modulus E [Pa] from a Shore A durometer reading (Gent 1958).

    E = 0.0981 (56 + 7.62336 S) / (0.137505 (254 − 2.54 S)) MPa.

    Parameters
    ----------
    shore_a : float
        Hardness S [Shore A], 0 < S < 100.

    Warns
    -----
    RuntimeWarning
        Below 40 Shore A, where Gent found his relation less appropriate.
    """
    s = _v.positive_scalar("shore_a", shore_a)
    if s >= 100.0:
        raise StackValueError("shore_a", shore_a, "a Shore A hardness between 0 and 100 (exclusive)")
    if s < GENT_HARDNESS_RANGE[0]:
        warnings.warn(
            f"shore_a={number(s, 6)}: Gent's (1958) hardness–modulus relation is appropriate above about "
            f"{number(GENT_HARDNESS_RANGE[0], 6)}; below it the modulus is uncertain",
            RuntimeWarning,
            stacklevel=2,
        )
    return 1e6 * 0.0981 * (56.0 + 7.62336 * s) / (0.137505 * (254.0 - 2.54 * s))


def shape_factor(thickness_m: float, *, length_m=None, width_m=None, diameter_m=None) -> float:
    """S = loaded area of one face / force-free area [-] (Gent and Lindley 1959).

    Rectangle a × b: S = ab / (2(a + b) h); disc of diameter d: S = d / (4h).
    """
    h = length("thickness_m", thickness_m)
    if diameter_m is not None:
        d = length("diameter_m", diameter_m)
        return d / (4.0 * h)
    a = length("length_m", length_m)
    b = length("width_m", width_m)
    return a * b / (2.0 * (a + b) * h)


def apparent_modulus(modulus, shape_factor_value: float, beta: float = GENT_LINDLEY_BETA, bulk_modulus_pa=None):
    """E_a = E(1 + βS²), or with bulk compression 1/E_a = 1/(E(1 + βS²)) + 1/B (Gent and Lindley 1959).

    ``modulus`` may be complex (a dynamic modulus) and an array; B [Pa] is real.
    """
    ea = np.asarray(modulus) * (1.0 + beta * shape_factor_value**2)
    if bulk_modulus_pa is not None:
        ea = 1.0 / (1.0 / ea + 1.0 / bulk_modulus_pa)
    return ea


@dataclass(frozen=True, eq=False)
class ElastomerPad(IsolationElement):
    """``count`` identical rubber pads side by side, each of the given geometry.

    Parameters
    ----------
    modulus : ComplexModulus or float
        The rubber's Young's modulus: a :mod:`vis_core.viscoelastic` model, or E [Pa] (then
        ``loss_factor`` applies, frequency-independent).
    thickness_m : float
        Pad thickness h [m] (unloaded), > 0.
    shape : {"rectangular", "circular"}, optional
        Default: circular when ``diameter_m`` is given, else rectangular.
    length_m, width_m : float
        Sides of a rectangular pad [m] (``width_m`` defaults to ``length_m``: square).
    diameter_m : float
        Diameter of a circular pad [m].
    count : int
        Number of identical pads in parallel (1–1000).
    loss_factor : float
        η [-] when ``modulus`` is a number.
    beta : float
        Gent–Lindley β [-] (default 2; lower for filled compounds, about 0 for lubricated faces).
    bulk_modulus_pa : float, optional
        Bulk modulus B [Pa] for very high shape factors (about 2 GPa for most rubbers).
    density_kg_m3 : float
        Rubber density [kg/m³] (default 1850, a viton compound).
    strain_limit : float
        Largest static compressive strain of the linear range [-] (default 0.15).
    label, source : str

    Raises
    ------
    StackValueError
        For non-positive geometry or moduli, an unknown shape, or a pad taller than wide.
    """

    modulus: ComplexModulus  # a number or a mapping is converted on construction
    thickness_m: float
    shape: str | None = None
    length_m: float | None = None
    width_m: float | None = None
    diameter_m: float | None = None
    count: int = 1
    loss_factor: float = 0.0
    beta: float = GENT_LINDLEY_BETA
    bulk_modulus_pa: float | None = None
    density_kg_m3: float = DEFAULT_PAD_DENSITY
    strain_limit: float = DEFAULT_STRAIN_LIMIT
    label: str = "elastomer pad"
    source: str = ""

    kind: ClassVar[str] = "elastomer_pad"

    def __post_init__(self):
        mod = self.modulus
        if isinstance(mod, dict):
            mod = modulus_from_dict(mod)
        elif not isinstance(mod, ComplexModulus):
            mod = ConstantModulus(bounded("modulus", mod, 1e12, "Pa"), self.loss_factor)
        object.__setattr__(self, "modulus", mod)
        h = length("thickness_m", self.thickness_m)
        if self.shape is None:
            object.__setattr__(
                self, "shape", "circular" if self.diameter_m is not None and self.length_m is None else "rectangular"
            )
        if self.shape not in PAD_SHAPES:
            raise StackValueError("shape", self.shape, f"one of {PAD_SHAPES}")
        if self.shape == "circular":
            if self.diameter_m is None:
                raise StackValueError("diameter_m", None, "the diameter [m] of a circular pad")
            d = length("diameter_m", self.diameter_m)
            object.__setattr__(self, "diameter_m", d)
            narrowest = d
        else:
            a = length("length_m", self.length_m)
            b = a if self.width_m is None else length("width_m", self.width_m)
            object.__setattr__(self, "length_m", a)
            object.__setattr__(self, "width_m", b)
            narrowest = min(a, b)
        if h > narrowest:
            raise StackValueError(
                "thickness_m",
                self.thickness_m,
                f"a pad no taller than it is wide (≤ {number(narrowest, 6)} m here): a taller pad buckles or tilts, "
                "and the Gent–Lindley compression modulus does not describe it",
            )
        object.__setattr__(self, "thickness_m", h)
        object.__setattr__(self, "count", _v.as_positive_int("count", self.count, maximum=1000))
        beta = _v.nonnegative_scalar("beta", self.beta)
        if beta > 10:
            raise StackValueError("beta", self.beta, "a Gent–Lindley β between 0 and 10 (2 for most pads)")
        object.__setattr__(self, "beta", beta)
        if self.bulk_modulus_pa is not None:
            object.__setattr__(self, "bulk_modulus_pa", bounded("bulk_modulus_pa", self.bulk_modulus_pa, 1e12, "Pa"))
        object.__setattr__(self, "density_kg_m3", bounded("density_kg_m3", self.density_kg_m3, 1e5, "kg/m³"))
        lim = _v.positive_scalar("strain_limit", self.strain_limit)
        if lim >= 1.0:
            raise StackValueError("strain_limit", self.strain_limit, "a compressive strain between 0 and 1")
        object.__setattr__(self, "strain_limit", lim)
        object.__setattr__(self, "label", _label(self.label, "elastomer pad"))
        object.__setattr__(self, "source", _text("source", self.source))

    @classmethod
    def from_shore_a(cls, shore_a: float, loss_factor: float = 0.0, **geometry) -> ElastomerPad:
        """A pad whose E comes from its Shore A hardness (Gent 1958), with a constant loss factor η."""
        e = modulus_from_shore_a(shore_a)
        source = (
            geometry.pop("source", "") or f"E = {number(e / 1e6)} MPa from {number(shore_a, 6)} Shore A (Gent 1958)"
        )
        return cls(
            ConstantModulus(e, loss_factor, source=f"Gent 1958 from {number(shore_a, 6)} Shore A"),
            source=source,
            **geometry,
        )

    # -- geometry ------------------------------------------------------------------------
    @property
    def loaded_area_m2(self) -> float:
        """Area of one loaded face of one pad [m²]."""
        if self.shape == "circular":
            return math.pi * cast(float, self.diameter_m) ** 2 / 4.0
        return cast(float, self.length_m) * cast(float, self.width_m)

    @property
    def shape_factor(self) -> float:
        """S [-] (Gent and Lindley 1959)."""
        if self.shape == "circular":
            return shape_factor(self.thickness_m, diameter_m=self.diameter_m)
        return shape_factor(self.thickness_m, length_m=self.length_m, width_m=self.width_m)

    @property
    def mass_kg(self) -> float:
        return self.count * self.density_kg_m3 * self.loaded_area_m2 * self.thickness_m

    @property
    def height_m(self) -> float:
        return self.thickness_m

    def _stiffness_from_modulus(self, e):
        ea = apparent_modulus(e, self.shape_factor, self.beta, self.bulk_modulus_pa)
        return self.count * ea * self.loaded_area_m2 / self.thickness_m

    # -- element interface ----------------------------------------------------------------
    def _dynamic_stiffness(self, omega, load_n):
        return self._stiffness_from_modulus(self.modulus._modulus(omega))

    def static_stiffness(self, load_n: float = 0.0) -> float:
        return float(self._stiffness_from_modulus(self.modulus.static_modulus_pa))

    def statics(self, load_n: float) -> ElementStatics:
        base = super().statics(load_n)
        strain = base.deflection_m / self.thickness_m
        use = strain / self.strain_limit
        source = STRAIN_LIMIT_SOURCE if self.strain_limit == DEFAULT_STRAIN_LIMIT else "given (strain_limit)"
        return ElementStatics(
            **{
                **base.__dict__,
                "limit": f"compressive strain ≤ {self.strain_limit:.0%}",
                "utilisation": use,
                "within_limit": use <= 1.0,
                "limit_source": source,
                "note": f"strain {strain:.1%}, shape factor S = {number(self.shape_factor)}",
            }
        )

    def standing_wave_frequency_hz(self) -> float:
        """First internal (standing-wave) resonance f = ½√(Re K(f)/m_pad) [Hz], solved for f.

        With a frequency-dependent modulus K depends on f; a fixed-point iteration from the
        static value converges because K rises slowly with f.
        """
        m = self.mass_kg
        f = 0.5 * math.sqrt(self.static_stiffness() / m)
        for _ in range(50):
            k = float(self._dynamic_stiffness(np.array([2.0 * math.pi * f]), 0.0)[0].real)
            f_new = 0.5 * math.sqrt(k / m)
            if abs(f_new - f) <= 1e-9 * f:
                return f_new
            f = f_new
        return f

    def validity_limits(self, load_n: float = 0.0):
        f = self.standing_wave_frequency_hz()
        k_at_f = float(self._dynamic_stiffness(np.array([2.0 * math.pi * f]), 0.0)[0].real)
        out = list(_standing_wave(self.label, k_at_f, self.mass_kg, "first standing wave in the pad"))
        lo, hi = self.modulus.valid_range_hz
        if math.isfinite(hi) and hi > 0:
            out.append(
                ValidityLimit(
                    hi,
                    self.label,
                    "end of the measured modulus table",
                    "E′ and η are held constant beyond the table's highest frequency",
                )
            )
        return tuple(out)

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "modulus": self.modulus.to_dict(),
            "thickness_m": self.thickness_m,
            "shape": self.shape,
            "length_m": self.length_m,
            "width_m": self.width_m,
            "diameter_m": self.diameter_m,
            "count": self.count,
            "beta": self.beta,
            "bulk_modulus_pa": self.bulk_modulus_pa,
            "density_kg_m3": self.density_kg_m3,
            "strain_limit": self.strain_limit,
            "label": self.label,
            "source": self.source,
        }

    def describe(self) -> str:
        if self.shape == "circular":
            geom = f"⌀{number(cast(float, self.diameter_m) * 1e3)} mm"
        else:
            geom = f"{number(cast(float, self.length_m) * 1e3)} × {number(cast(float, self.width_m) * 1e3)} mm"
        return (
            f"{self.label}: {self.count} × {geom} × {number(self.thickness_m * 1e3)} mm, S = {number(self.shape_factor)}, "
            f"K_static = {number(self.static_stiffness(), 4)} N/m"
        )
