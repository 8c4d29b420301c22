"""Isolation elements: what joins one mass of a chain to the next.

Every element of an isolation chain — the paper's measured viton ring, an elastomer pad
given by its geometry, a coil spring with eddy-current damping, a pneumatic leg — is
described to the chain solver by one function, its complex dynamic stiffness

    z(ω; W) = F / δ      [N/m]

the force across the element per unit relative displacement of its two ends at angular
frequency ω, when it carries the static load W [N] (an air spring's stiffness depends on the
load it carries; most elements ignore W). The viscously damped spring of Oliva et al. (1992,
Eqs. 4–6) is z = K(1 + jη) + jωC. Each element also states its own mass, its height along
the load path, its static stiffness, how far it may be loaded (the linear range or travel,
with the source of that limit) and the frequency above which its lumped description fails
(the first standing wave inside it). This module holds the common interface, the paper's
element (:class:`SpringDamper`) and the two ways to combine elements, side by side
(:class:`Parallel`) and one on top of the other without a mass between (:class:`Series`).

Frequencies are in Hz at the API, ω = 2πf [rad/s] inside; loads are compressive forces [N].
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import validation as _v
from .constants import TWO_PI
from .errors import StackValueError
from .wording import exact, number

#: Standard acceleration of gravity g [m/s²] (CGPM 1901, ISO 80000-3), for static loads W = M g.
STANDARD_GRAVITY = 9.80665

#: Largest length accepted for any dimension of an element or mass [m] (a building slab is
#: tens of metres); it keeps every area, volume and d⁴ inside float64.
MAX_LENGTH_M = 1000.0

#: Largest area [m²] (pole faces, pads): a (1000 m)² slab.
MAX_AREA_M2 = 1e6


def length(name: str, value, *, allow_zero: bool = False) -> float:
    """A length [m]: finite, > 0 (or ≥ 0 with ``allow_zero``) and ≤ MAX_LENGTH_M, or a StackValueError."""
    v = _v.nonnegative_scalar(name, value) if allow_zero else _v.positive_scalar(name, value)
    if v > MAX_LENGTH_M:
        raise StackValueError(name, value, f"a length {'≥ 0' if allow_zero else '> 0'} and ≤ {exact(MAX_LENGTH_M)} m")
    return v


def bounded(name: str, value, limit: float, unit: str, *, allow_zero: bool = False) -> float:
    """A positive (or non-negative) finite number ≤ ``limit``, or a StackValueError naming it."""
    v = _v.nonnegative_scalar(name, value) if allow_zero else _v.positive_scalar(name, value)
    if v > limit:
        raise StackValueError(
            name, value, f"a value {'≥ 0' if allow_zero else '> 0'} and ≤ {exact(limit)} {unit}".rstrip()
        )
    return v


@dataclass(frozen=True)
class ElementStatics:
    """An element under the static load it carries.

    Attributes
    ----------
    label, kind : str
        The element's label and kind (``"spring_damper"``, ``"elastomer_pad"``, …).
    load_n : float
        Static compressive load W [N].
    static_stiffness_n_per_m : float
        K_static [N/m].
    deflection_m : float
        Static deflection W/K_static [m] (0 for a levelled air spring).
    free_height_m : float
        Unloaded height [m] (0 when not given).
    loaded_height_m : float
        free_height − deflection [m].
    limit : str
        What is limited, e.g. "compressive strain ≤ 15 %" ("" when the element states none).
    utilisation : float
        The loaded quantity over its limit [-]; > 1 is beyond the limit; NaN without a limit.
    within_limit : bool
        ``utilisation ≤ 1`` (True when there is no limit).
    limit_source : str
        Where the limit comes from.
    note : str
        Anything else the user should know (plain text).
    """

    label: str
    kind: str
    load_n: float
    static_stiffness_n_per_m: float
    deflection_m: float
    free_height_m: float
    loaded_height_m: float
    limit: str
    utilisation: float
    within_limit: bool
    limit_source: str
    note: str = ""

    def message(self) -> str:
        """One plain sentence saying how the element stands under its load."""
        if math.isnan(self.utilisation):
            return f"{self.label}: {number(self.deflection_m * 1e3)} mm static deflection (no load limit stated)"
        state = "within" if self.within_limit else "BEYOND"
        return (
            f"{self.label}: {number(self.deflection_m * 1e3)} mm static deflection, {self.utilisation:.0%} of its "
            f"limit ({self.limit}; {self.limit_source}): {state} the limit"
        )


@dataclass(frozen=True)
class ValidityLimit:
    """A frequency above which part of a lumped chain model is not to be trusted.

    Attributes
    ----------
    frequency_hz : float
        The limit [Hz].
    label : str
        The element or mass it belongs to.
    what : str
        The physics, e.g. "first standing wave in the pad" or "first flexural mode of the plate".
    formula : str
        How it was computed, with its source.
    """

    frequency_hz: float
    label: str
    what: str
    formula: str


def _text(name: str, value, limit: int = 2000) -> str:
    """Plain text (a source, a note) bounded in size; never markup."""
    text = "" if value is None else str(value)
    if len(text) > limit:
        raise StackValueError(name, text[:40] + "…", f"text of at most {limit} characters")
    return text


def _label(value, default: str) -> str:
    text = default if value is None else str(value)
    if len(text) > 200:
        raise StackValueError("label", text[:40] + "…", "a label of at most 200 characters")
    return text


class IsolationElement(abc.ABC):
    """Interface of every isolation element (subclasses are frozen dataclasses).

    Subclasses implement :meth:`_dynamic_stiffness` (ω in rad/s, already validated) and
    :meth:`static_stiffness`; they may override :attr:`mass_kg`, :attr:`height_m`,
    :meth:`statics` and :meth:`validity_limits`.
    """

    kind: ClassVar[str] = "element"

    # -- to implement -------------------------------------------------------------------
    @abc.abstractmethod
    def _dynamic_stiffness(self, omega: np.ndarray, load_n: float) -> np.ndarray:
        """Complex z(ω) [N/m] on a validated ω grid [rad/s], same shape as ``omega``."""

    @abc.abstractmethod
    def static_stiffness(self, load_n: float = 0.0) -> float:
        """K_static [N/m] under the static load ``load_n`` [N] (0 when it cannot carry a load)."""

    @abc.abstractmethod
    def to_dict(self) -> dict:
        """Plain-JSON description (SI units), inverse of :func:`vis_core.chain.element_from_dict`."""

    # -- defaults -------------------------------------------------------------------------
    @property
    def mass_kg(self) -> float:
        """The element's own mass [kg] (0 when not given)."""
        return 0.0

    @property
    def height_m(self) -> float:
        """Unloaded height along the load path [m] (0 when not given)."""
        return 0.0

    @property
    def name(self) -> str:
        return getattr(self, "label", self.kind)

    def dynamic_stiffness(self, freq_hz, load_n: float = 0.0) -> np.ndarray:
        """Complex dynamic stiffness z(f) [N/m] at ``freq_hz`` [Hz] under the static load ``load_n`` [N].

        Returns
        -------
        ndarray, complex, same shape as ``freq_hz``.
        """
        f = np.asarray(freq_hz, dtype=float)
        flat = _v.frequencies("freq_hz", f.ravel())
        load = _v.nonnegative_scalar("load_n", load_n)
        return self._dynamic_stiffness(TWO_PI * flat, load).reshape(f.shape)

    def statics(self, load_n: float) -> ElementStatics:
        """The element under ``load_n`` [N]; without a stated limit, deflection only."""
        load = _v.nonnegative_scalar("load_n", load_n)
        k = self.static_stiffness(load)
        deflection = load / k if k > 0 else math.inf
        return ElementStatics(
            label=self.name,
            kind=self.kind,
            load_n=load,
            static_stiffness_n_per_m=k,
            deflection_m=deflection,
            free_height_m=self.height_m,
            loaded_height_m=self.height_m - deflection,
            limit="",
            utilisation=math.nan,
            within_limit=True,
            limit_source="",
        )

    def validity_limits(self, load_n: float = 0.0) -> tuple[ValidityLimit, ...]:
        """Frequencies above which this element's lumped model fails (none by default)."""
        return ()

    def describe(self) -> str:
        """Plain-text one-liner for tables and logs."""
        return f"{self.kind} {self.name!r}"


def _standing_wave(label: str, stiffness: float, mass: float, what: str) -> tuple[ValidityLimit, ...]:
    """First standing wave of a uniform element between two heavier masses: f = ½√(K/m) [Hz].

    The 1-D wave equation in a rod (or spring) of stiffness K and mass m fixed at both ends
    has its first internal resonance at ω = π√(K/m), i.e. f = ½√(K/m): where the element's
    own mass stops moving with its ends (Wahl, Mechanical Springs (1963); Shigley's
    Mechanical Engineering Design, Eq. 10-25, for springs; the same for a pad).
    """
    if mass <= 0 or stiffness <= 0:
        return ()
    return (
        ValidityLimit(
            0.5 * math.sqrt(stiffness / mass),
            label,
            what,
            "f = ½√(K/m) (first standing wave between two heavier masses)",
        ),
    )


@dataclass(frozen=True, eq=False)
class SpringDamper(IsolationElement):
    """A spring K, a viscous damper C and a loss factor η in parallel: the paper's rubber element.

    z(ω) = K (1 + j η) + j ω C  [N/m]  (Oliva et al. 1992, Eqs. 4–6, with hysteretic damping).

    Parameters
    ----------
    stiffness : float
        K [N/m], > 0.
    damping : float
        C [N·s/m], ≥ 0.
    loss_factor : float
        η [-], ≥ 0.
    element_mass_kg : float
        The element's own mass [kg], ≥ 0 (for its standing-wave frequency; 0 = not given).
    free_height_m : float
        Unloaded height [m], ≥ 0.
    max_load_n : float or None
        Largest static load [N] for which K was measured (its known linear range), or None.
    max_load_source : str
        Where ``max_load_n`` comes from.
    label, source : str
        Name, and where K, C and η come from.
    """

    stiffness: float
    damping: float = 0.0
    loss_factor: float = 0.0
    element_mass_kg: float = 0.0
    free_height_m: float = 0.0
    max_load_n: float | None = None
    max_load_source: str = ""
    label: str = "spring-damper"
    source: str = ""

    kind: ClassVar[str] = "spring_damper"

    def __post_init__(self):
        k = _v.positive_scalar("stiffness", self.stiffness)
        _v.at_most("stiffness", np.asarray(k), _v.MAX_STIFFNESS_N_PER_M, self.stiffness, "N/m")
        c = _v.nonnegative_scalar("damping", self.damping)
        _v.at_most("damping", np.asarray(c), _v.MAX_DAMPING_NS_PER_M, self.damping, "N·s/m", "≥ 0")
        eta = _v.nonnegative_scalar("loss_factor", self.loss_factor)
        _v.at_most("loss_factor", np.asarray(eta), _v.MAX_LOSS_FACTOR, self.loss_factor, "", "≥ 0")
        object.__setattr__(self, "stiffness", k)
        object.__setattr__(self, "damping", c)
        object.__setattr__(self, "loss_factor", eta)
        object.__setattr__(
            self,
            "element_mass_kg",
            bounded("element_mass_kg", self.element_mass_kg, _v.MAX_MASS_KG, "kg", allow_zero=True),
        )
        object.__setattr__(self, "free_height_m", length("free_height_m", self.free_height_m, allow_zero=True))
        if self.max_load_n is not None:
            object.__setattr__(self, "max_load_n", bounded("max_load_n", self.max_load_n, 1e8, "N"))
        object.__setattr__(self, "label", _label(self.label, "spring-damper"))
        object.__setattr__(self, "source", _text("source", self.source))
        object.__setattr__(self, "max_load_source", _text("max_load_source", self.max_load_source))

    @classmethod
    def viton_oliva1992(cls, label: str = "viton ring (Oliva 1992)") -> SpringDamper:
        """The paper's measured toroidal viton ring: K = 8.12e4 N/m, C = 3.5 N·s/m per element.

        3.6 mm outer diameter, 1.3 mm cross-section (Oliva et al. 1992, Sec. II), measured with
        loads up to 12 N: that is the range where K is known. Its mass, 18 mg, follows from the
        torus volume 2π²Rr² (R = 1.15 mm, r = 0.65 mm) and a viton density of 1850 kg/m³.
        """
        big_r, small_r = (3.6e-3 - 1.3e-3) / 2.0, 1.3e-3 / 2.0
        mass = 2.0 * math.pi**2 * big_r * small_r**2 * 1850.0
        return cls(
            stiffness=8.12e4,
            damping=3.5,
            loss_factor=0.0,
            element_mass_kg=mass,
            free_height_m=1.3e-3,
            max_load_n=12.0,
            max_load_source="Oliva et al. 1992, Sec. II: K measured with loads up to 12 N",
            label=label,
            source="Oliva et al., Rev. Sci. Instrum. 63, 3326 (1992), Sec. II: average measured K and C",
        )

    def _dynamic_stiffness(self, omega, load_n):
        return self.stiffness * (1.0 + 1j * self.loss_factor) + 1j * omega * self.damping

    def static_stiffness(self, load_n: float = 0.0) -> float:
        return self.stiffness

    @property
    def mass_kg(self) -> float:
        return self.element_mass_kg

    @property
    def height_m(self) -> float:
        return self.free_height_m

    def statics(self, load_n: float) -> ElementStatics:
        base = super().statics(load_n)
        if self.max_load_n is None:
            return base
        use = base.load_n / self.max_load_n
        return ElementStatics(
            **{
                **base.__dict__,
                "limit": f"load ≤ {number(self.max_load_n, 6)} N (the measured range)",
                "utilisation": use,
                "within_limit": use <= 1.0,
                "limit_source": self.max_load_source or "given",
            }
        )

    def validity_limits(self, load_n: float = 0.0):
        return _standing_wave(self.label, self.stiffness, self.element_mass_kg, "first standing wave in the element")

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "stiffness_n_per_m": self.stiffness,
            "damping_ns_per_m": self.damping,
            "loss_factor": self.loss_factor,
            "element_mass_kg": self.element_mass_kg,
            "free_height_m": self.free_height_m,
            "max_load_n": self.max_load_n,
            "max_load_source": self.max_load_source,
            "label": self.label,
            "source": self.source,
        }

    def describe(self) -> str:
        return f"{self.label}: K = {number(self.stiffness, 4)} N/m, C = {number(self.damping, 4)} N·s/m, η = {number(self.loss_factor)}"


def _as_elements(name: str, elements) -> tuple:
    try:
        items = tuple(elements)
    except TypeError:
        raise StackValueError(name, elements, "a sequence of isolation elements") from None
    if not items:
        raise StackValueError(name, elements, "at least one isolation element")
    if len(items) > 50:
        raise StackValueError(name, f"{len(items)} elements", "at most 50 elements")
    for e in items:
        if not isinstance(e, IsolationElement):
            raise StackValueError(name, e, "isolation elements (SpringDamper, ElastomerPad, CoilSpring, …)")
    return items


class _Combination(IsolationElement):
    """What :class:`Parallel` and :class:`Series` share: a tuple of elements and a label.

    Subclasses set ``_joiner`` (how :meth:`describe` joins the parts) and implement how the
    static load reaches each part (:meth:`_part_loads`, in N, one per element) and the
    combined deflection (:meth:`_deflection`).
    """

    elements: tuple  # declared for type checkers; the fields are the dataclass subclasses'
    label: str
    _joiner: ClassVar[str] = ", "

    def __post_init__(self):
        object.__setattr__(self, "elements", _as_elements("elements", self.elements))
        object.__setattr__(self, "label", _label(self.label, f"in {self.kind}"))

    def _part_loads(self, load_n: float) -> list:
        raise NotImplementedError

    def _deflection(self, load_n: float, parts: list) -> float:
        raise NotImplementedError

    @property
    def mass_kg(self) -> float:
        return float(sum(e.mass_kg for e in self.elements))

    def statics(self, load_n: float) -> ElementStatics:
        load = _v.nonnegative_scalar("load_n", load_n)
        parts = [e.statics(part) for e, part in zip(self.elements, self._part_loads(load))]
        worst = max(parts, key=lambda p: -1.0 if math.isnan(p.utilisation) else p.utilisation)
        deflection = self._deflection(load, parts)
        return ElementStatics(
            label=self.label,
            kind=self.kind,
            load_n=load,
            static_stiffness_n_per_m=self.static_stiffness(load),
            deflection_m=deflection,
            free_height_m=self.height_m,
            loaded_height_m=self.height_m - deflection,
            limit=worst.limit and f"{worst.label}: {worst.limit}",
            utilisation=worst.utilisation,
            within_limit=all(p.within_limit for p in parts),
            limit_source=worst.limit_source,
            note="; ".join(p.message() for p in parts),
        )

    def validity_limits(self, load_n: float = 0.0):
        return tuple(v for e, part in zip(self.elements, self._part_loads(load_n)) for v in e.validity_limits(part))

    def to_dict(self) -> dict:
        return {"kind": self.kind, "label": self.label, "elements": [e.to_dict() for e in self.elements]}

    def describe(self) -> str:
        return f"{self.label}: " + self._joiner.join(e.describe() for e in self.elements)


@dataclass(frozen=True, eq=False)
class Parallel(_Combination):
    """Elements side by side between the same two masses: z = Σ z_i, K = Σ K_i.

    A spring with an eddy-current damper, three pads under one plate, four air legs. The
    static load is shared in proportion to static stiffness (the two ends move together).
    """

    elements: tuple
    label: str = "in parallel"

    kind: ClassVar[str] = "parallel"
    _joiner: ClassVar[str] = " ∥ "

    def _dynamic_stiffness(self, omega, load_n):
        return sum(e._dynamic_stiffness(omega, part) for e, part in zip(self.elements, self._part_loads(load_n)))

    def _shares(self, load_n: float) -> list:
        ks = [e.static_stiffness(0.0) for e in self.elements]
        total = sum(ks)
        if total <= 0:  # only load-dependent parts (air springs): share equally
            return [1.0 / len(ks)] * len(ks)
        return [k / total for k in ks]

    def _part_loads(self, load_n: float) -> list:
        return [load_n * s for s in self._shares(load_n)]

    def _deflection(self, load_n: float, parts: list) -> float:
        k = self.static_stiffness(load_n)
        return load_n / k if k > 0 else math.inf

    def static_stiffness(self, load_n: float = 0.0) -> float:
        return float(sum(e.static_stiffness(part) for e, part in zip(self.elements, self._part_loads(load_n))))

    @property
    def height_m(self) -> float:
        return float(max(e.height_m for e in self.elements))


@dataclass(frozen=True, eq=False)
class Series(_Combination):
    """Elements stacked with no mass between them: 1/z = Σ 1/z_i, each carries the whole load.

    A chain joins two consecutive elements this way (e.g. a pad under an air leg). Their own
    masses are lumped with the chain's neighbouring masses like any element's.
    """

    elements: tuple
    label: str = "in series"

    kind: ClassVar[str] = "series"
    _joiner: ClassVar[str] = " + "

    def _dynamic_stiffness(self, omega, load_n):
        inv = sum(1.0 / e._dynamic_stiffness(omega, load_n) for e in self.elements)
        return 1.0 / inv

    def _part_loads(self, load_n: float) -> list:
        return [load_n] * len(self.elements)

    def _deflection(self, load_n: float, parts: list) -> float:
        return float(sum(p.deflection_m for p in parts))

    def static_stiffness(self, load_n: float = 0.0) -> float:
        ks = [e.static_stiffness(load_n) for e in self.elements]
        if any(k <= 0 for k in ks):
            return 0.0
        return float(1.0 / sum(1.0 / k for k in ks))

    @property
    def height_m(self) -> float:
        return float(sum(e.height_m for e in self.elements))
