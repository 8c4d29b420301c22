"""Pneumatic legs and air tables, from the natural frequency and Q their maker states.

Vendors of air-spring isolators state a vertical natural frequency f_n (typically 1–3 Hz) and
the resonant amplification (Q, or a damping ratio ζ = 1/(2Q)) for payloads within a rated
range. An air spring's stiffness scales with the pressure that holds the load, so f_n stays
nearly the same whatever the payload; for the mass m = W/g it actually supports,

    K = m ω_n²,    C = m ω_n / Q       (viscous: Q = 1/(2ζ), the amplification at resonance)
    or  η = 1/Q                         (hysteretic: the same peak, a steeper roll-off)

so z(ω) = K(1 + jη) + jωC. By default the supported mass comes from the chain (everything above
the isolator); ``supported_mass_kg`` fixes it instead. The viscous form falls at −20 dB per
decade above f_n for the chain, the hysteretic one at −40 dB: a real leg with a damping orifice
lies in between, so the viscous default is the conservative choice above resonance. Height is
held by levelling valves, so the static deflection is taken as zero; a load beyond the rated
capacity is flagged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import validation as _v
from .constants import TWO_PI
from .element import STANDARD_GRAVITY, ElementStatics, IsolationElement, _label, _text, bounded, length
from .errors import StackValueError
from .wording import number

DAMPING_FORMS = ("viscous", "hysteretic")


@dataclass(frozen=True, eq=False)
class PneumaticIsolator(IsolationElement):
    """A set of air legs (or an air table's isolators) acting as one element.

    Parameters
    ----------
    natural_frequency_hz : float
        Vertical f_n [Hz] as the maker states it, 0 < f_n ≤ 100.
    quality_factor : float
        Q at resonance [-], > 0 (Q = 1/(2ζ)).
    damping_form : {"viscous", "hysteretic"}
        How Q is turned into damping (module docstring).
    supported_mass_kg : float, optional
        Mass the isolator carries [kg]; default: the static load the chain puts on it, W/g.
    rated_load_n : float, optional
        The maker's largest payload [N] (the sum over all legs).
    levelled : bool
        True (default): levelling valves hold the height, static deflection 0. False: the
        air spring deflects W/K = g/ω_n².
    free_height_m : float
        Height of the legs [m].
    element_mass_kg : float
        Mass of the legs' moving parts [kg] (usually negligible).
    label, source : str
    """

    natural_frequency_hz: float
    quality_factor: float
    damping_form: str = "viscous"
    supported_mass_kg: float | None = None
    rated_load_n: float | None = None
    levelled: bool = True
    free_height_m: float = 0.0
    element_mass_kg: float = 0.0
    label: str = "pneumatic isolator"
    source: str = ""

    kind: ClassVar[str] = "pneumatic_isolator"

    def __post_init__(self):
        fn = _v.positive_scalar("natural_frequency_hz", self.natural_frequency_hz)
        if fn > 100.0:
            raise StackValueError(
                "natural_frequency_hz", self.natural_frequency_hz, "0 < f_n ≤ 100 Hz (air springs are 0.5–5 Hz)"
            )
        q = _v.positive_scalar("quality_factor", self.quality_factor)
        if q > 1e4:
            raise StackValueError("quality_factor", self.quality_factor, "0 < Q ≤ 10 000")
        if self.damping_form not in DAMPING_FORMS:
            raise StackValueError("damping_form", self.damping_form, f"one of {DAMPING_FORMS}")
        if self.supported_mass_kg is not None:
            m = _v.positive_scalar("supported_mass_kg", self.supported_mass_kg)
            _v.at_most("supported_mass_kg", np.asarray(m), _v.MAX_MASS_KG, self.supported_mass_kg, "kg")
            object.__setattr__(self, "supported_mass_kg", m)
        if self.rated_load_n is not None:
            object.__setattr__(self, "rated_load_n", bounded("rated_load_n", self.rated_load_n, 1e8, "N"))
        object.__setattr__(self, "natural_frequency_hz", fn)
        object.__setattr__(self, "quality_factor", q)
        object.__setattr__(self, "levelled", bool(self.levelled))
        object.__setattr__(self, "free_height_m", length("free_height_m", self.free_height_m, allow_zero=True))
        object.__setattr__(
            self,
            "element_mass_kg",
            bounded("element_mass_kg", self.element_mass_kg, _v.MAX_MASS_KG, "kg", allow_zero=True),
        )
        object.__setattr__(self, "label", _label(self.label, "pneumatic isolator"))
        object.__setattr__(self, "source", _text("source", self.source))

    def mass_supported(self, load_n: float) -> float:
        """m [kg]: ``supported_mass_kg`` or W/g."""
        return self.supported_mass_kg if self.supported_mass_kg is not None else load_n / STANDARD_GRAVITY

    def stiffness_and_damping(self, load_n: float) -> tuple:
        """(K [N/m], C [N·s/m], η [-]) for the load ``load_n`` [N] (module docstring)."""
        m = self.mass_supported(load_n)
        wn = TWO_PI * self.natural_frequency_hz
        k = m * wn * wn
        if self.damping_form == "viscous":
            return k, m * wn / self.quality_factor, 0.0
        return k, 0.0, 1.0 / self.quality_factor

    def _dynamic_stiffness(self, omega, load_n):
        k, c, eta = self.stiffness_and_damping(load_n)
        return k * (1.0 + 1j * eta) + 1j * omega * c

    def static_stiffness(self, load_n: float = 0.0) -> float:
        return self.stiffness_and_damping(load_n)[0]

    @property
    def mass_kg(self) -> float:
        return self.element_mass_kg

    @property
    def height_m(self) -> float:
        return self.free_height_m

    def statics(self, load_n: float) -> ElementStatics:
        load = _v.nonnegative_scalar("load_n", load_n)
        k = self.static_stiffness(load)
        if self.levelled:
            deflection, note = 0.0, "height held by levelling valves"
        else:
            deflection = load / k if k > 0 else math.inf
            note = "not levelled: the air spring sags W/K = g/ω_n²"
        if self.rated_load_n is None:
            use, limit, source, ok = math.nan, "", "", True
        else:
            use = load / self.rated_load_n
            limit, source, ok = (
                f"load ≤ {number(self.rated_load_n, 6)} N (rated)",
                "the maker's rated payload",
                use <= 1.0,
            )
        return ElementStatics(
            label=self.label,
            kind=self.kind,
            load_n=load,
            static_stiffness_n_per_m=k,
            deflection_m=deflection,
            free_height_m=self.free_height_m,
            loaded_height_m=self.free_height_m - deflection,
            limit=limit,
            utilisation=use,
            within_limit=ok,
            limit_source=source,
            note=note,
        )

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "natural_frequency_hz": self.natural_frequency_hz,
            "quality_factor": self.quality_factor,
            "damping_form": self.damping_form,
            "supported_mass_kg": self.supported_mass_kg,
            "rated_load_n": self.rated_load_n,
            "levelled": self.levelled,
            "free_height_m": self.free_height_m,
            "element_mass_kg": self.element_mass_kg,
            "label": self.label,
            "source": self.source,
        }

    def describe(self) -> str:
        return f"{self.label}: f_n = {number(self.natural_frequency_hz, 6)} Hz, Q = {number(self.quality_factor, 6)} ({self.damping_form})"
