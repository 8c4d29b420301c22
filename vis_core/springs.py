"""Coil springs and eddy-current dampers: the STM suspension of Binnig & Rohrer and Park & Quate.

Helical spring (Budynas and Nisbett, Shigley's Mechanical Engineering Design, 9th ed., Ch. 10):

    K = G d⁴ / (8 D³ N_a)                              (Eq. 10-9)
    τ = K_B · 8 F D / (π d³),  K_B = (4C + 2)/(4C − 3),  C = D/d      (Eqs. 10-5, 10-7)
    surge:  f = ½ √(K / m_a),  m_a = ρ (π d²/4)(π D N_a)   (Eq. 10-25, both ends against plates)

with d the wire diameter, D the mean coil diameter, N_a the active turns, G the wire's shear
modulus and m_a the active mass. The surge frequency is the first standing wave along the
coil: above it the spring transmits vibration through its own resonances and is no longer a
massless spring. A compression spring with squared-and-ground ends has N_a + 2 total turns
and solid length N_t·d (Table 10-1): its travel is free length − solid length.

Eddy-current damper: a conductor of conductivity σ and thickness t moving at speed v through a
magnet's field B over a pole area A carries eddy currents whose drag is F = σ t B² A v at low
speed (Wiederick, Gauthier, Campbell and Rochon, Am. J. Phys. 55, 500 (1987)), i.e.

    C = κ σ t B² A        [N·s/m]

with κ ≤ 1 the share of that ideal drag left once the resistance of the currents' return path
outside the pole is counted: κ = 1 is the simple theory's upper bound, and the true κ depends
on the conductor's extent around the pole (Wiederick et al. discuss it). Pass a measured κ. It holds while the skin depth √(2/(ωμ₀σ)) exceeds t, i.e. below
f = 1/(π μ₀ σ t²); above it the damping falls (which only helps isolation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, cast

import numpy as np

from . import validation as _v
from .element import (
    MAX_AREA_M2,
    ElementStatics,
    IsolationElement,
    Parallel,
    _label,
    _standing_wave,
    _text,
    bounded,
    length,
)
from .errors import StackValueError
from .solids import Solid, as_solid
from .wording import number

#: Vacuum permeability μ₀ [H/m] (CODATA 2018: 1.25663706212e-6).
MU_0 = 1.25663706212e-6

#: Shigley's recommended spring index range 4 ≤ C ≤ 12 (Sec. 10-5).
SPRING_INDEX_RANGE = (4.0, 12.0)

SPRING_LOADINGS = ("compression", "extension")


@dataclass(frozen=True, eq=False)
class CoilSpring(IsolationElement):
    """``count`` identical helical springs in parallel.

    Parameters
    ----------
    wire_diameter_m : float
        d [m], > 0.
    coil_diameter_m : float
        Mean coil diameter D [m], > d.
    active_turns : float
        N_a [-], > 0.
    material : Solid, str or mapping
        Wire material with a shear modulus and density (default ``"music_wire_a228"``).
    total_turns : float, optional
        N_t [-] (default N_a + 2: squared and ground ends).
    free_length_m : float, optional
        Unloaded length [m]; with it the travel of a compression spring is known.
    loading : {"compression", "extension"}
        An extension spring has no solid length; give ``max_travel_m`` for its limit.
    max_travel_m : float, optional
        Largest allowed deflection [m] (overrides free − solid length).
    allowable_shear_stress_pa : float, optional
        Largest allowed corrected shear stress [Pa] (e.g. 45 % of S_ut for music wire, Shigley Table 10-6).
    loss_factor : float
        Material loss factor η of the wire [-] (steel: 1e-4 … 1e-3; default 0).
    count : int
        Springs in parallel (1–100).
    label, source : str
    """

    wire_diameter_m: float
    coil_diameter_m: float
    active_turns: float
    material: Solid = "music_wire_a228"  # type: ignore[assignment]  # a key of SOLIDS is converted on construction
    total_turns: float | None = None
    free_length_m: float | None = None
    loading: str = "compression"
    max_travel_m: float | None = None
    allowable_shear_stress_pa: float | None = None
    loss_factor: float = 0.0
    count: int = 1
    label: str = "coil spring"
    source: str = ""

    kind: ClassVar[str] = "coil_spring"

    def __post_init__(self):
        d = length("wire_diameter_m", self.wire_diameter_m)
        big_d = length("coil_diameter_m", self.coil_diameter_m)
        if big_d <= d:
            raise StackValueError(
                "coil_diameter_m", self.coil_diameter_m, f"a mean coil diameter > the wire diameter {number(d, 6)} m"
            )
        na = _v.positive_scalar("active_turns", self.active_turns)
        if na > 10_000:
            raise StackValueError("active_turns", self.active_turns, "at most 10 000 turns")
        mat = as_solid(self.material)
        _ = mat.shear_modulus  # raises if the material has neither G nor E
        nt = na + 2.0 if self.total_turns is None else bounded("total_turns", self.total_turns, 10_002, "")
        if nt < na:
            raise StackValueError("total_turns", self.total_turns, f"at least the active turns ({number(na, 6)})")
        if self.loading not in SPRING_LOADINGS:
            raise StackValueError("loading", self.loading, f"one of {SPRING_LOADINGS}")
        for name in ("free_length_m", "max_travel_m"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, length(name, value))
        if self.allowable_shear_stress_pa is not None:
            object.__setattr__(
                self,
                "allowable_shear_stress_pa",
                bounded("allowable_shear_stress_pa", self.allowable_shear_stress_pa, 1e11, "Pa"),
            )
        if self.free_length_m is not None and self.loading == "compression" and self.free_length_m <= nt * d:
            raise StackValueError(
                "free_length_m", self.free_length_m, f"a free length > the solid length N_t·d = {number(nt * d, 6)} m"
            )
        eta = _v.nonnegative_scalar("loss_factor", self.loss_factor)
        _v.at_most("loss_factor", np.asarray(eta), _v.MAX_LOSS_FACTOR, self.loss_factor, "", "≥ 0")
        object.__setattr__(self, "wire_diameter_m", d)
        object.__setattr__(self, "coil_diameter_m", big_d)
        object.__setattr__(self, "active_turns", na)
        object.__setattr__(self, "total_turns", nt)
        object.__setattr__(self, "material", mat)
        object.__setattr__(self, "loss_factor", eta)
        object.__setattr__(self, "count", _v.as_positive_int("count", self.count, maximum=100))
        object.__setattr__(self, "label", _label(self.label, "coil spring"))
        object.__setattr__(self, "source", _text("source", self.source))

    # -- spring data ---------------------------------------------------------------------
    @property
    def spring_index(self) -> float:
        """C = D/d [-]."""
        return self.coil_diameter_m / self.wire_diameter_m

    @property
    def rate_per_spring(self) -> float:
        """K = G d⁴/(8 D³ N_a) [N/m] of one spring (Shigley Eq. 10-9)."""
        d, big_d = self.wire_diameter_m, self.coil_diameter_m
        return self.material.shear_modulus * d**4 / (8.0 * big_d**3 * self.active_turns)

    @property
    def active_mass_per_spring_kg(self) -> float:
        """m_a = ρ (πd²/4)(πD N_a) [kg] (Shigley Eq. 10-26)."""
        d = self.wire_diameter_m
        return (
            self.material.density_kg_m3 * (math.pi * d * d / 4.0) * (math.pi * self.coil_diameter_m * self.active_turns)
        )

    @property
    def surge_frequency_hz(self) -> float:
        """f = ½√(K/m_a) [Hz], both ends against plates (Shigley Eq. 10-25)."""
        return 0.5 * math.sqrt(self.rate_per_spring / self.active_mass_per_spring_kg)

    @property
    def solid_length_m(self) -> float:
        """N_t·d [m] (squared and ground ends, Shigley Table 10-1)."""
        return cast(float, self.total_turns) * self.wire_diameter_m  # set on construction

    @property
    def travel_m(self) -> float | None:
        """Largest allowed deflection [m]: ``max_travel_m``, else free − solid length, else None."""
        if self.max_travel_m is not None:
            return self.max_travel_m
        if self.free_length_m is not None and self.loading == "compression":
            return self.free_length_m - self.solid_length_m
        return None

    def shear_stress_pa(self, load_n: float) -> float:
        """τ = K_B·8FD/(πd³) [Pa] in each spring under a total load ``load_n`` (Shigley Eqs. 10-5, 10-7)."""
        c = self.spring_index
        kb = (4.0 * c + 2.0) / (4.0 * c - 3.0)
        force = load_n / self.count
        return kb * 8.0 * force * self.coil_diameter_m / (math.pi * self.wire_diameter_m**3)

    # -- element interface ----------------------------------------------------------------
    @property
    def mass_kg(self) -> float:
        d = self.wire_diameter_m
        return (
            self.count
            * self.material.density_kg_m3
            * (math.pi * d * d / 4.0)
            * (math.pi * self.coil_diameter_m * cast(float, self.total_turns))
        )

    @property
    def height_m(self) -> float:
        return 0.0 if self.free_length_m is None else self.free_length_m

    def _dynamic_stiffness(self, omega, load_n):
        return np.full(omega.shape, self.count * self.rate_per_spring * (1.0 + 1j * self.loss_factor))

    def static_stiffness(self, load_n: float = 0.0) -> float:
        return self.count * self.rate_per_spring

    def statics(self, load_n: float) -> ElementStatics:
        base = super().statics(load_n)
        notes = [f"spring index C = {number(self.spring_index)}"]
        lo, hi = SPRING_INDEX_RANGE
        if not lo <= self.spring_index <= hi:
            notes.append(f"outside the recommended {number(lo, 6)}–{number(hi, 6)} (Shigley Sec. 10-5)")
        tau = self.shear_stress_pa(base.load_n)
        notes.append(f"shear stress {number(tau / 1e6)} MPa")
        uses, limits, sources = [], [], []
        travel = self.travel_m
        if travel is not None:
            uses.append(base.deflection_m / travel)
            limits.append(f"deflection ≤ {number(travel * 1e3)} mm travel")
            sources.append(
                "given (max_travel_m)"
                if self.max_travel_m is not None
                else "free length − solid length N_t·d (Shigley Table 10-1)"
            )
        if self.allowable_shear_stress_pa is not None:
            uses.append(tau / self.allowable_shear_stress_pa)
            limits.append(f"shear stress ≤ {number(self.allowable_shear_stress_pa / 1e6)} MPa")
            sources.append("given (allowable_shear_stress_pa)")
        if not uses:
            notes.append("give free_length_m or max_travel_m to check the travel")
            return ElementStatics(**{**base.__dict__, "note": "; ".join(notes)})
        worst = int(np.argmax(uses))
        return ElementStatics(
            **{
                **base.__dict__,
                "limit": "; ".join(limits),
                "utilisation": float(uses[worst]),
                "within_limit": bool(max(uses) <= 1.0),
                "limit_source": sources[worst],
                "note": "; ".join(notes),
            }
        )

    def validity_limits(self, load_n: float = 0.0):
        return _standing_wave(
            self.label,
            self.rate_per_spring,
            self.active_mass_per_spring_kg,
            "surge (first standing wave along the coil)",
        )

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "wire_diameter_m": self.wire_diameter_m,
            "coil_diameter_m": self.coil_diameter_m,
            "active_turns": self.active_turns,
            "material": self.material.to_dict(),
            "total_turns": self.total_turns,
            "free_length_m": self.free_length_m,
            "loading": self.loading,
            "max_travel_m": self.max_travel_m,
            "allowable_shear_stress_pa": self.allowable_shear_stress_pa,
            "loss_factor": self.loss_factor,
            "count": self.count,
            "label": self.label,
            "source": self.source,
        }

    def describe(self) -> str:
        return (
            f"{self.label}: {self.count} × (d = {number(self.wire_diameter_m * 1e3)} mm, D = "
            f"{number(self.coil_diameter_m * 1e3)} mm, N_a = {number(self.active_turns, 6)}), K = {number(self.static_stiffness(), 4)} N/m, "
            f"surge {number(self.surge_frequency_hz, 4)} Hz"
        )


@dataclass(frozen=True, eq=False)
class EddyCurrentDamper(IsolationElement):
    """``count`` magnet–conductor pairs: a pure viscous damper z = jωC, C = κ σ t B² A.

    Parameters
    ----------
    flux_density_t : float
        B in the conductor [T], 0 < B ≤ 3.
    pole_area_m2 : float
        Area of the magnet pole face over the conductor [m²].
    conductor_thickness_m : float
        t [m].
    conductor : Solid, str or mapping
        Conductor material with a conductivity (default ``"copper_ofhc"``).
    conductivity_s_per_m : float, optional
        σ [S/m], overriding the material's (e.g. copper at 4 K).
    geometry_factor : float
        κ, 0 < κ ≤ 1 (default 1: the simple theory's upper bound; see the module docstring).
    count : int
    label, source : str

    It carries no static load: put it in :class:`vis_core.element.Parallel` with a spring
    (:func:`eddy_current_suspension`).
    """

    flux_density_t: float
    pole_area_m2: float
    conductor_thickness_m: float
    conductor: Solid = "copper_ofhc"  # type: ignore[assignment]  # a key of SOLIDS is converted on construction
    conductivity_s_per_m: float | None = None
    geometry_factor: float = 1.0
    count: int = 1
    label: str = "eddy-current damper"
    source: str = ""

    kind: ClassVar[str] = "eddy_current_damper"

    def __post_init__(self):
        b = _v.positive_scalar("flux_density_t", self.flux_density_t)
        if b > 3.0:
            raise StackValueError(
                "flux_density_t", self.flux_density_t, "a flux density 0 < B ≤ 3 T (permanent magnets reach ≈ 1.4 T)"
            )
        object.__setattr__(self, "flux_density_t", b)
        object.__setattr__(self, "pole_area_m2", bounded("pole_area_m2", self.pole_area_m2, MAX_AREA_M2, "m²"))
        object.__setattr__(self, "conductor_thickness_m", length("conductor_thickness_m", self.conductor_thickness_m))
        mat: Solid = as_solid(self.conductor)
        sigma = mat.conductivity_s_per_m if self.conductivity_s_per_m is None else self.conductivity_s_per_m
        if sigma is None:
            raise StackValueError(
                "conductor", mat.key, "a conductor with a conductivity (or give conductivity_s_per_m)"
            )
        object.__setattr__(self, "conductor", mat)
        object.__setattr__(self, "conductivity_s_per_m", bounded("conductivity_s_per_m", sigma, 1e12, "S/m"))
        kappa = _v.positive_scalar("geometry_factor", self.geometry_factor)
        if kappa > 1.0:
            raise StackValueError(
                "geometry_factor", self.geometry_factor, "a factor 0 < κ ≤ 1 (1 is the simple theory's upper bound)"
            )
        object.__setattr__(self, "geometry_factor", kappa)
        object.__setattr__(self, "count", _v.as_positive_int("count", self.count, maximum=100))
        object.__setattr__(self, "label", _label(self.label, "eddy-current damper"))
        object.__setattr__(self, "source", _text("source", self.source))

    @property
    def damping(self) -> float:
        """C = count · κ σ t B² A [N·s/m] (Wiederick et al. 1987)."""
        return (
            self.count
            * self.geometry_factor
            * cast(float, self.conductivity_s_per_m)
            * self.conductor_thickness_m
            * self.flux_density_t**2
            * self.pole_area_m2
        )

    @property
    def skin_depth_frequency_hz(self) -> float:
        """f = 1/(π μ₀ σ t²) [Hz], where the skin depth equals t; above it C falls."""
        return 1.0 / (math.pi * MU_0 * cast(float, self.conductivity_s_per_m) * self.conductor_thickness_m**2)

    def _dynamic_stiffness(self, omega, load_n):
        return 1j * omega * self.damping

    def static_stiffness(self, load_n: float = 0.0) -> float:
        return 0.0

    def statics(self, load_n: float) -> ElementStatics:
        load = _v.nonnegative_scalar("load_n", load_n)
        return ElementStatics(
            label=self.label,
            kind=self.kind,
            load_n=load,
            static_stiffness_n_per_m=0.0,
            deflection_m=0.0,
            free_height_m=0.0,
            loaded_height_m=0.0,
            limit="",
            utilisation=math.nan,
            within_limit=True,
            limit_source="",
            note=(
                f"C = {number(self.damping, 4)} N·s/m; constant up to the skin-depth frequency "
                f"{number(self.skin_depth_frequency_hz)} Hz, lower above (conservative for isolation)"
            ),
        )

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "flux_density_t": self.flux_density_t,
            "pole_area_m2": self.pole_area_m2,
            "conductor_thickness_m": self.conductor_thickness_m,
            "conductor": self.conductor.to_dict(),
            "conductivity_s_per_m": self.conductivity_s_per_m,
            "geometry_factor": self.geometry_factor,
            "count": self.count,
            "label": self.label,
            "source": self.source,
        }

    def describe(self) -> str:
        return f"{self.label}: C = {number(self.damping, 4)} N·s/m (B = {number(self.flux_density_t, 6)} T, κ = {number(self.geometry_factor, 6)})"


def eddy_current_suspension(
    spring: CoilSpring, damper: EddyCurrentDamper, label: str = "spring suspension"
) -> Parallel:
    """A spring suspension with eddy-current damping: the spring and the damper in parallel."""
    if not isinstance(spring, CoilSpring):
        raise StackValueError("spring", spring, "a vis_core.springs.CoilSpring")
    if not isinstance(damper, EddyCurrentDamper):
        raise StackValueError("damper", damper, "a vis_core.springs.EddyCurrentDamper")
    return Parallel((spring, damper), label=label)
