"""Where the paper's lumped stack stops holding: rigid plates and massless rubber.

The model of Oliva et al. (1992, Eqs. 4–7) treats every plate as a rigid mass and every rubber
element as a massless spring and damper. Both fail at some frequency:

* a plate stops being rigid at its first flexural (bending) mode (:mod:`vis_core.plate_modes`);
* a rubber element stops being massless at its first standing wave, f = ½√(K/m)
  (:func:`vis_core.element._standing_wave`).

A :class:`vis_core.Stack` knows only M, K, C and η, not the geometry, so this module states
the geometry it assumes (every assumption is in the returned limit's ``formula`` text):

* each plate is a free disc of ``plate_material`` (default stainless steel 304) whose diameter
  is ``diameter_to_thickness`` times its thickness (default 10), with the stage's mass M:
  h = (4M / (π ρ r²))^⅓ with r the diameter-to-thickness ratio, D = r·h;
* each rubber element is made of the paper's toroidal viton rings (3.6 mm outer diameter,
  1.3 mm cross-section, 18 mg, K = 8.12e4 N/m each: :meth:`vis_core.SpringDamper.viton_oliva1992`),
  as many in parallel as make the element's K. Rings in parallel add their stiffness and their
  mass alike, so the standing-wave frequency is that of one ring whatever the count.

The result is a :class:`vis_core.chain.ChainValidity`, as :meth:`vis_core.Chain.validity`
returns for a chain whose geometry is known.
"""

from __future__ import annotations

import math

from .chain import ChainValidity
from .element import SpringDamper, ValidityLimit, _standing_wave
from .errors import StackValueError
from .plate_modes import first_flexural_mode
from .solids import as_solid
from .stack import Stack
from .wording import number

#: The default plate proportions: a disc ten times wider than thick.
DEFAULT_DIAMETER_TO_THICKNESS = 10.0


def plate_validity(
    mass_kg: float,
    *,
    plate_material="stainless_304",
    diameter_to_thickness: float = DEFAULT_DIAMETER_TO_THICKNESS,
    label: str = "plate",
) -> ValidityLimit:
    """First flexural mode of a free disc of mass ``mass_kg`` [kg] with the given proportions."""
    solid = as_solid(plate_material)
    ratio = float(diameter_to_thickness)
    if not (math.isfinite(ratio) and 1.0 < ratio <= 1000.0):
        raise StackValueError("diameter_to_thickness", diameter_to_thickness, "a number from 1 to 1000")
    if solid.youngs_modulus_pa is None:
        raise StackValueError("plate_material", plate_material, "a solid with a Young's modulus (not an elastomer)")
    rho = solid.density_kg_m3
    h = (4.0 * mass_kg / (math.pi * rho * ratio**2)) ** (1.0 / 3.0)
    mode = first_flexural_mode(
        solid.youngs_modulus_pa, solid.poisson_ratio, rho, h, diameter_m=ratio * h, support="free"
    )
    return ValidityLimit(
        mode.frequency_hz,
        label,
        "first bending mode of the plate",
        f"free {solid.name} disc of {number(mass_kg, 4)} kg, diameter {number(ratio, 6)} × thickness (assumed): "
        f"h = {number(h * 1e3)} mm, D = {number(ratio * h * 1e3)} mm; Kirchhoff plate, Leissa (1969)",
    )


def rubber_validity(label: str = "rubber") -> ValidityLimit:
    """First standing wave of an element made of the paper's viton rings (any number in parallel)."""
    ring = SpringDamper.viton_oliva1992()
    (limit,) = _standing_wave(label, ring.stiffness, ring.element_mass_kg, "first standing wave in the rubber")
    return ValidityLimit(
        limit.frequency_hz,
        label,
        limit.what,
        f"{limit.formula}; the paper's viton rings (K = {number(ring.stiffness)} N/m, {number(ring.element_mass_kg * 1e6)} mg "
        "each, assumed), as many in parallel as make K",
    )


def stack_validity(
    stack: Stack, *, plate_material="stainless_304", diameter_to_thickness: float = DEFAULT_DIAMETER_TO_THICKNESS
) -> ChainValidity:
    """Every plate's first bending mode and the rubber's standing wave, lowest first.

    Parameters
    ----------
    stack : Stack
        The design (its masses M_i [kg]; K, C and η do not enter: see the module docstring).
    plate_material : str, Solid or mapping
        The plates' solid (:data:`vis_core.SOLIDS`), default stainless steel 304.
    diameter_to_thickness : float
        Each plate's diameter over its thickness, default 10.

    Returns
    -------
    ChainValidity
        ``lowest_hz`` [Hz] is where the lumped model stops holding.

    Examples
    --------
    >>> import vis_core as vc
    >>> from vis_core.validity import stack_validity
    >>> v = stack_validity(vc.Stack.uniform(6, 0.03, 8.1e4, 5.0))
    >>> round(v.lowest_hz), v.lowest.label, v.lowest.what
    (14012, 'plates 1–6', 'first bending mode of the plate')
    """
    limits = [rubber_validity()]
    for mass in sorted(set(float(m) for m in stack.masses)):
        stages = [i + 1 for i, m in enumerate(stack.masses) if float(m) == mass]
        contiguous = len(stages) > 2 and stages[-1] - stages[0] == len(stages) - 1
        names = f"{stages[0]}–{stages[-1]}" if contiguous else ", ".join(map(str, stages))
        label = f"plate{'s' if len(stages) > 1 else ''} {names}"
        limits.append(
            plate_validity(
                mass, plate_material=plate_material, diameter_to_thickness=diameter_to_thickness, label=label
            )
        )
    limits.sort(key=lambda v: v.frequency_hz)
    return ChainValidity(tuple(limits), limits[0].frequency_hz, limits[0])
