"""Solid materials as data: density, Young's modulus, Poisson ratio, shear modulus, conductivity.

The rigid masses of an isolation chain (plates, slabs, granite blocks), the wire of coil
springs and the conductors of eddy-current dampers are made of these. The numbers live in
``vis_core/data/solids.json``, each entry with its source and how much a real piece may
differ; :data:`SOLIDS` reads that file on first use.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources

from . import validation as _v
from ._lazy_mapping import LazyMapping
from .errors import StackValueError
from .wording import exact


@dataclass(frozen=True)
class Solid:
    """An isotropic solid.

    Attributes
    ----------
    key : str
        Identifier in :data:`SOLIDS` (or ``"custom"``).
    name : str
        Plain-text name.
    density_kg_m3 : float
        ρ [kg/m³], > 0.
    youngs_modulus_pa : float or None
        E [Pa] (None for an elastomer, whose modulus is given separately).
    poisson_ratio : float
        ν [-], in (−1, 0.5].
    shear_modulus_pa : float or None
        G [Pa]; when None, G = E/(2(1 + ν)) for an isotropic solid.
    conductivity_s_per_m : float or None
        Electrical conductivity σ [S/m] at room temperature (None: an insulator or not given).
    source, variability : str
        Where the numbers come from, and how much a real piece may differ.
    """

    key: str
    name: str
    density_kg_m3: float
    youngs_modulus_pa: float | None
    poisson_ratio: float
    shear_modulus_pa: float | None = None
    conductivity_s_per_m: float | None = None
    source: str = ""
    variability: str = ""

    def __post_init__(self):
        object.__setattr__(self, "density_kg_m3", _bounded("density_kg_m3", self.density_kg_m3, 1e5, "kg/m³"))
        if self.youngs_modulus_pa is not None:
            object.__setattr__(
                self, "youngs_modulus_pa", _bounded("youngs_modulus_pa", self.youngs_modulus_pa, 1e13, "Pa")
            )
        nu = _v.finite_scalar("poisson_ratio", self.poisson_ratio)
        if not -1.0 < nu <= 0.5:
            raise StackValueError("poisson_ratio", self.poisson_ratio, "a number in (−1, 0.5] (isotropic solid)")
        object.__setattr__(self, "poisson_ratio", nu)
        for name, limit, unit in (("shear_modulus_pa", 1e13, "Pa"), ("conductivity_s_per_m", 1e12, "S/m")):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _bounded(name, value, limit, unit))
        object.__setattr__(self, "key", str(self.key)[:80])
        object.__setattr__(self, "name", str(self.name)[:200])

    @property
    def shear_modulus(self) -> float:
        """G [Pa]: the tabulated value, else E/(2(1 + ν))."""
        if self.shear_modulus_pa is not None:
            return self.shear_modulus_pa
        if self.youngs_modulus_pa is None:
            raise StackValueError("shear_modulus_pa", None, f"a shear modulus for {self.name!r} (no E or G given)")
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))

    def to_dict(self) -> dict:
        return {
            "key": self.key,
            "name": self.name,
            "density_kg_m3": self.density_kg_m3,
            "youngs_modulus_pa": self.youngs_modulus_pa,
            "poisson_ratio": self.poisson_ratio,
            "shear_modulus_pa": self.shear_modulus_pa,
            "conductivity_s_per_m": self.conductivity_s_per_m,
            "source": self.source,
        }


def _bounded(name: str, value, limit: float, unit: str) -> float:
    v = _v.positive_scalar(name, value)
    if v > limit:
        raise StackValueError(name, value, f"a value > 0 and ≤ {exact(limit)} {unit}")
    return v


def _load() -> dict:
    text = resources.files("vis_core").joinpath("data/solids.json").read_text(encoding="utf-8")
    raw = json.loads(text)["materials"]
    return {
        key: Solid(
            key=key,
            name=v["name"],
            density_kg_m3=v["density_kg_m3"],
            youngs_modulus_pa=v.get("youngs_modulus_pa"),
            poisson_ratio=v["poisson_ratio"],
            shear_modulus_pa=v.get("shear_modulus_pa"),
            conductivity_s_per_m=v.get("conductivity_s_per_m"),
            source=v["source"],
            variability=v.get("variability", ""),
        )
        for key, v in raw.items()
    }


#: The named solids of ``vis_core/data/solids.json`` (read on first use).
SOLIDS = LazyMapping(_load, "material")


def as_solid(material) -> Solid:
    """A :class:`Solid` from itself, a key of :data:`SOLIDS`, or a mapping of its fields."""
    if isinstance(material, Solid):
        return material
    if isinstance(material, str):
        return SOLIDS[material]
    if isinstance(material, dict):
        fields = {k: material[k] for k in material if k in Solid.__dataclass_fields__}
        fields.setdefault("key", "custom")
        fields.setdefault("name", "custom material")
        try:
            return Solid(**fields)
        except TypeError:
            raise StackValueError(
                "material", material, "a mapping with density_kg_m3, youngs_modulus_pa and poisson_ratio"
            ) from None
    raise StackValueError("material", material, f"a vis_core.Solid, a mapping, or one of {sorted(SOLIDS)}")
