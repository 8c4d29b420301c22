"""Rigid masses of a chain: a given mass, or a plate, slab or block from material and dimensions.

Between its elements a chain holds masses that move as rigid bodies (the paper's plates, a
floated concrete slab, an optical table top, a granite block, the STM head). A
:class:`Plate` computes its mass from its material (:mod:`vis_core.solids`) and dimensions,
and its first flexural mode (:mod:`vis_core.plate_modes`): above that frequency it is not
rigid and the lumped chain is not to be trusted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, cast

import numpy as np

from . import validation as _v
from .element import ValidityLimit, _label, _text, bounded, length
from .errors import StackValueError
from .plate_modes import SUPPORTS, FlexuralMode, first_flexural_mode
from .solids import Solid, as_solid
from .wording import number


class ChainMass:
    """Interface of a chain's masses: ``mass_kg`` [kg], ``height_m`` [m], validity limits."""

    kind: ClassVar[str] = "mass"
    label: str

    @property
    def mass_kg(self) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def height_m(self) -> float:
        return 0.0

    def validity_limits(self) -> tuple:
        return ()

    def describe(self) -> str:
        return f"{self.label}: {number(self.mass_kg, 4)} kg"


@dataclass(frozen=True, eq=False)
class RigidMass(ChainMass):
    """A rigid mass [kg] of given height [m] (e.g. the STM head, a plate of known mass).

    Parameters
    ----------
    mass : float
        M [kg], > 0.
    height : float
        Its height along the load path [m], ≥ 0 (for the total height).
    first_mode_hz : float, optional
        Its own first internal resonance [Hz], if known (e.g. a head's frame): a validity limit.
    label, source : str
    """

    mass: float
    height: float = 0.0
    first_mode_hz: float | None = None
    label: str = "mass"
    source: str = ""

    kind: ClassVar[str] = "rigid_mass"

    def __post_init__(self):
        m = _v.positive_scalar("mass", self.mass)
        _v.at_most("mass", np.asarray(m), _v.MAX_MASS_KG, self.mass, "kg")
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "height", length("height", self.height, allow_zero=True))
        if self.first_mode_hz is not None:
            object.__setattr__(
                self, "first_mode_hz", bounded("first_mode_hz", self.first_mode_hz, _v.MAX_FREQUENCY_HZ, "Hz")
            )
        object.__setattr__(self, "label", _label(self.label, "mass"))
        object.__setattr__(self, "source", _text("source", self.source))

    @property
    def mass_kg(self) -> float:
        return self.mass

    @property
    def height_m(self) -> float:
        return self.height

    def validity_limits(self) -> tuple:
        if self.first_mode_hz is None:
            return ()
        return (ValidityLimit(self.first_mode_hz, self.label, "first internal mode (given)", "given"),)

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "mass_kg": self.mass,
            "height_m": self.height,
            "first_mode_hz": self.first_mode_hz,
            "label": self.label,
            "source": self.source,
        }


@dataclass(frozen=True, eq=False)
class Plate(ChainMass):
    """A plate, slab or block of a solid material, rectangular or circular.

    Parameters
    ----------
    material : Solid, str or mapping
        E.g. ``"stainless_304"``, ``"granite_black"``, ``"concrete_normal"`` (:data:`vis_core.SOLIDS`).
    thickness_m : float
        h [m], > 0.
    length_m, width_m : float
        Sides of a rectangle [m] (``width_m`` defaults to ``length_m``), or
    diameter_m : float
        Diameter of a disc [m].
    support : {"free", "simply_supported", "clamped"}
        Edge support for the flexural mode (a plate on pads or legs is close to free).
    added_mass_kg : float
        Mass rigidly fixed to the plate [kg] (counted in the mass, not in the plate's mode).
    label, source : str
    """

    material: Solid  # a key of SOLIDS or a mapping is converted on construction
    thickness_m: float
    length_m: float | None = None
    width_m: float | None = None
    diameter_m: float | None = None
    support: str = "free"
    added_mass_kg: float = 0.0
    label: str = "plate"
    source: str = ""

    kind: ClassVar[str] = "plate"

    def __post_init__(self):
        mat = as_solid(self.material)
        if mat.youngs_modulus_pa is None:
            raise StackValueError("material", mat.key, "a solid with a Young's modulus (a plate, not an elastomer)")
        object.__setattr__(self, "material", mat)
        object.__setattr__(self, "thickness_m", length("thickness_m", self.thickness_m))
        if self.diameter_m is not None:
            if self.length_m is not None or self.width_m is not None:
                raise StackValueError("diameter_m", self.diameter_m, "either diameter_m or length_m/width_m, not both")
            object.__setattr__(self, "diameter_m", length("diameter_m", self.diameter_m))
        else:
            if self.length_m is None:
                raise StackValueError("length_m", None, "the plate's length [m] (or diameter_m for a disc)")
            a = length("length_m", self.length_m)
            b = a if self.width_m is None else length("width_m", self.width_m)
            object.__setattr__(self, "length_m", a)
            object.__setattr__(self, "width_m", b)
        if self.support not in SUPPORTS:
            raise StackValueError("support", self.support, f"one of {SUPPORTS}")
        object.__setattr__(
            self, "added_mass_kg", bounded("added_mass_kg", self.added_mass_kg, _v.MAX_MASS_KG, "kg", allow_zero=True)
        )
        object.__setattr__(self, "label", _label(self.label, "plate"))
        object.__setattr__(self, "source", _text("source", self.source))
        _v.at_most("mass", np.asarray(self.mass_kg), _v.MAX_MASS_KG, self.mass_kg, "kg")

    @property
    def area_m2(self) -> float:
        if self.diameter_m is not None:
            return math.pi * self.diameter_m**2 / 4.0
        return cast(float, self.length_m) * cast(float, self.width_m)

    @property
    def plate_mass_kg(self) -> float:
        """ρ·A·h [kg]."""
        return self.material.density_kg_m3 * self.area_m2 * self.thickness_m

    @property
    def mass_kg(self) -> float:
        return self.plate_mass_kg + self.added_mass_kg

    @property
    def height_m(self) -> float:
        return self.thickness_m

    def flexural_mode(self) -> FlexuralMode:
        """First flexural mode of the bare plate (:func:`vis_core.plate_modes.first_flexural_mode`)."""
        m = self.material
        return first_flexural_mode(
            cast(float, m.youngs_modulus_pa),
            m.poisson_ratio,
            m.density_kg_m3,
            self.thickness_m,
            length_m=self.length_m,
            width_m=self.width_m,
            diameter_m=self.diameter_m,
            support=self.support,
        )

    def validity_limits(self) -> tuple:
        mode = self.flexural_mode()
        return (
            ValidityLimit(
                mode.frequency_hz,
                self.label,
                f"first flexural mode of the {mode.shape} plate ({self.support})",
                f"Kirchhoff plate, λ² = {number(mode.frequency_parameter, 5)} ({mode.method}; Leissa 1969); {mode.note}",
            ),
        )

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "material": self.material.to_dict(),
            "thickness_m": self.thickness_m,
            "length_m": self.length_m,
            "width_m": self.width_m,
            "diameter_m": self.diameter_m,
            "support": self.support,
            "added_mass_kg": self.added_mass_kg,
            "label": self.label,
            "source": self.source,
        }

    def describe(self) -> str:
        if self.diameter_m is not None:
            geom = f"⌀{number(self.diameter_m * 1e3, 4)} mm"
        else:
            geom = f"{number(cast(float, self.length_m) * 1e3, 4)} × {number(cast(float, self.width_m) * 1e3, 4)} mm"
        return f"{self.label}: {self.material.name}, {geom} × {number(self.thickness_m * 1e3, 4)} mm, {number(self.mass_kg, 4)} kg"
