"""The whole isolation chain from the floor up: masses and elements of any kind, in any order.

A chain is a sequence, from the floor up, of isolation elements (:mod:`vis_core.element`,
:mod:`vis_core.elastomer`, :mod:`vis_core.springs`, :mod:`vis_core.pneumatic`), rigid masses
(:mod:`vis_core.rigid_mass`) and whole plate stacks (:class:`vis_core.Stack`, the paper's
case), for example

    floor → air legs → granite block → springs ∥ eddy damper → plate → viton stack → STM head.

It is solved by the same model as the paper's stack (Oliva et al. 1992, Eqs. 4–6): n masses
M_i joined by n elements of dynamic stiffness z_i(ω), element 0 standing on the floor,

    −ω² M_r X_r + z_r (X_r − X_{r−1}) + z_{r+1} (X_r − X_{r+1}) = 0,   X_0 = Y0,

only now each z_i(ω) comes from its element model (frequency-dependent for rubber, load-
dependent for air springs), and the chain hands the (n, nf) array of z_i(ω) to the one kernel
of vis_core (:mod:`vis_core._kernel`: the top-down continued fraction, docs/MODEL.md). A
:class:`vis_core.Stack` expressed as a chain gives the identical answer
(tests/vis_core/test_chain.py).

Building the nodes
------------------
* Consecutive masses move together: they are added into one node.
* Consecutive elements with no mass between them act in series: 1/z = Σ 1/z_k
  (:class:`vis_core.element.Series`).
* A chain must start with an element (it stands on the floor) and end with a mass (the head):
  a chain with no mass has nothing to isolate and is refused.
* An element's own mass is shared half and half with the masses below and above it (the
  lower half of the first element rests on the floor); ``lump_element_mass=False`` ignores
  it. Its distributed nature shows up as its standing-wave frequency (:meth:`Chain.validity`).
* Static loads: element i carries g·(everything above it + half its own mass).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _kernel
from . import validation as _v
from .constants import TWO_PI
from .element import STANDARD_GRAVITY, ElementStatics, IsolationElement, Series, SpringDamper, ValidityLimit
from .errors import StackValueError
from .rigid_mass import ChainMass, RigidMass
from .stack import Stack
from .transmissibility import FrequencyResponse
from .wording import number

#: Largest number of items (elements, masses, stacks' stages counted singly) in a chain.
MAX_CHAIN_ITEMS = 400


@dataclass(frozen=True)
class ChainNode:
    """One mass of the solved chain and the element under it.

    Attributes
    ----------
    index : int
        0 = on the floor's element, n−1 = top.
    element : IsolationElement
        The element between node index−1 (or the floor) and this node.
    masses : tuple of ChainMass
        The rigid masses added into this node.
    mass_kg : float
        The node's mass for the dynamics [kg] (rigid masses + lumped element halves).
    load_n : float
        Static load on ``element`` [N].
    label : str
        The node's name (its masses' labels).
    """

    index: int
    element: IsolationElement
    masses: tuple
    mass_kg: float
    load_n: float
    label: str


@dataclass(frozen=True)
class ChainStatics:
    """Every element under its static load, and the chain's heights.

    Attributes
    ----------
    elements : tuple of ElementStatics
        One per node, from the floor up.
    node_heights_m : ndarray, shape (n,)
        Height of the top of each node's mass above the floor, loaded [m].
    total_height_free_m, total_height_loaded_m : float
        Top of the chain above the floor, unloaded and loaded [m].
    total_mass_kg : float
        Everything the floor carries [kg].
    warnings : tuple of str
        One sentence per element beyond its limit.
    ok : bool
        True when every element is within its limit.
    """

    elements: tuple
    node_heights_m: np.ndarray
    total_height_free_m: float
    total_height_loaded_m: float
    total_mass_kg: float
    warnings: tuple
    ok: bool

    def to_records(self) -> list:
        """One plain dict per element (for tables, CSV, JSON)."""
        return [
            {
                "node": i + 1,
                "element": s.label,
                "kind": s.kind,
                "load_n": s.load_n,
                "static_stiffness_n_per_m": s.static_stiffness_n_per_m,
                "deflection_m": s.deflection_m,
                "limit": s.limit,
                "utilisation": s.utilisation,
                "within_limit": s.within_limit,
                "limit_source": s.limit_source,
                "note": s.note,
            }
            for i, s in enumerate(self.elements)
        ]


@dataclass(frozen=True)
class ChainValidity:
    """Where the lumped chain model stops being trustworthy.

    Attributes
    ----------
    limits : tuple of ValidityLimit
        Every plate's first flexural mode and every element's standing-wave frequency,
        ascending.
    lowest_hz : float
        The lowest of them [Hz] (inf when nothing states one).
    lowest : ValidityLimit or None
        The limit that sets ``lowest_hz``.
    """

    limits: tuple
    lowest_hz: float
    lowest: ValidityLimit | None

    def describe(self) -> str:
        if self.lowest is None:
            return "no element or mass states a frequency limit"
        lo = self.lowest
        return f"lumped model trusted below {number(lo.frequency_hz, 4)} Hz ({lo.what}: {lo.label})"


def _check_item(item, i: int):
    if isinstance(item, (IsolationElement, ChainMass, Stack)):
        return item
    raise StackValueError(
        f"items[{i}]",
        item,
        "an isolation element (SpringDamper, ElastomerPad, CoilSpring, PneumaticIsolator, Parallel, …), "
        "a mass (RigidMass, Plate) or a vis_core.Stack",
    )


def _expand(items) -> list:
    """Stacks become their elements and masses (base up), each element massless as in the paper."""
    out: list = []
    for i, item in enumerate(items):
        item = _check_item(item, i)
        if isinstance(item, Stack):
            for s in range(item.n):
                out.append(
                    SpringDamper(
                        float(item.stiffnesses[s]),
                        float(item.dampings[s]),
                        float(item.loss_factors[s]),
                        label=f"stack element {s + 1}",
                    )
                )
                out.append(RigidMass(float(item.masses[s]), label=f"stack plate {s + 1}"))
        else:
            out.append(item)
    if len(out) > MAX_CHAIN_ITEMS:
        raise StackValueError("items", f"{len(out)} items", f"at most {MAX_CHAIN_ITEMS} elements and masses")
    return out


@dataclass(frozen=True, eq=False)
class Chain:
    """An isolation chain from the floor up (module docstring).

    Parameters
    ----------
    items : sequence
        Isolation elements, masses and stacks, from the floor up; starts with an element,
        ends with a mass.
    lump_element_mass : bool
        Share each element's own mass with its neighbours (default True).
    label : str

    Raises
    ------
    StackValueError
        For an empty chain, one with no mass, one that does not start with an element or
        end with a mass, an element that carries no static load (a damper on its own), or
        more than 200 nodes.
    """

    items: Sequence[Any]
    lump_element_mass: bool = True
    label: str = "chain"
    _nodes: tuple = field(init=False, repr=False)
    _masses: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        try:
            raw = tuple(self.items)
        except TypeError:
            raise StackValueError("items", self.items, "a sequence of elements and masses, floor first") from None
        if not raw:
            raise StackValueError("items", raw, "at least one element and one mass")
        flat = _expand(raw)
        if not any(isinstance(x, ChainMass) for x in flat):
            raise StackValueError(
                "items",
                [type(x).__name__ for x in raw][:20],
                "a chain with at least one mass: elements alone isolate nothing",
            )
        if not isinstance(flat[0], IsolationElement):
            raise StackValueError(
                "items[0]", raw[0], "an isolation element: the chain stands on the floor through an element"
            )
        if not isinstance(flat[-1], ChainMass):
            raise StackValueError("items[-1]", raw[-1], "a mass: the top of the chain carries the head")
        groups: list = []  # [(elements, masses)]
        for x in flat:
            if isinstance(x, IsolationElement):
                if groups and not groups[-1][1]:
                    groups[-1][0].append(x)
                else:
                    groups.append(([x], []))
            else:
                groups[-1][1].append(x)
        if len(groups) > _v.MAX_STAGES:
            raise StackValueError(
                "items", f"{len(groups)} nodes", f"at most {_v.MAX_STAGES} masses with elements between"
            )
        elements = [g[0][0] if len(g[0]) == 1 else Series(tuple(g[0])) for g in groups]
        rigid = np.array([sum(m.mass_kg for m in g[1]) for g in groups])
        elem_mass = np.array([e.mass_kg for e in elements])
        lump = bool(self.lump_element_mass)
        node_mass = rigid.copy()
        if lump:
            node_mass += 0.5 * elem_mass  # upper half of the element under each node
            node_mass[:-1] += 0.5 * elem_mass[1:]  # lower half of the element above
        # static load on element i: everything above its top face plus half its own mass
        above = np.cumsum((rigid + np.append(elem_mass[1:], 0.0))[::-1])[::-1]
        loads = STANDARD_GRAVITY * (above + 0.5 * elem_mass)
        nodes = []
        for i, (e, g) in enumerate(zip(elements, groups)):
            k = e.static_stiffness(float(loads[i]))
            if not k > 0:
                raise StackValueError(
                    f"element under node {i + 1}",
                    e.name,
                    "an element that carries the static load (static stiffness > 0); a damper alone "
                    "cannot hold a mass: put it in Parallel with a spring",
                )
            label = " + ".join(m.label for m in g[1])
            nodes.append(ChainNode(i, e, tuple(g[1]), float(node_mass[i]), float(loads[i]), label))
        object.__setattr__(self, "items", raw)
        object.__setattr__(self, "lump_element_mass", lump)
        object.__setattr__(self, "label", str(self.label)[:200])
        object.__setattr__(self, "_nodes", tuple(nodes))
        masses = np.array([nd.mass_kg for nd in nodes])
        masses.setflags(write=False)
        object.__setattr__(self, "_masses", masses)

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def from_stack(cls, stack: Stack, label: str = "stack") -> Chain:
        """The paper's stack as a chain: element i (K_i, C_i, η_i), then plate i, from the base up."""
        if not isinstance(stack, Stack):
            raise StackValueError("stack", stack, "a vis_core.Stack")
        return cls((stack,), label=label)

    # -- structure ---------------------------------------------------------------------------
    @property
    def nodes(self) -> tuple:
        """The solved nodes, floor first (:class:`ChainNode`)."""
        return self._nodes

    @property
    def n(self) -> int:
        """Number of nodes (masses with an element under each)."""
        return len(self._nodes)

    @property
    def node_masses_kg(self) -> np.ndarray:
        """M_i [kg] of each node, floor first (read-only)."""
        return self._masses

    @property
    def element_loads_n(self) -> np.ndarray:
        """Static load on each node's element [N]."""
        return np.array([nd.load_n for nd in self._nodes])

    @property
    def total_mass_kg(self) -> float:
        """Everything the floor carries [kg]: rigid masses and every element's own mass."""
        return float(
            sum(m.mass_kg for nd in self._nodes for m in nd.masses) + sum(nd.element.mass_kg for nd in self._nodes)
        )

    @property
    def elements(self) -> tuple:
        return tuple(nd.element for nd in self._nodes)

    # -- dynamics ----------------------------------------------------------------------------
    def _z(self, omega: np.ndarray) -> np.ndarray:
        """(n, nf) complex element stiffnesses on a validated ω grid."""
        z = np.empty((self.n, omega.size), dtype=complex)
        for i, nd in enumerate(self._nodes):
            z[i] = nd.element._dynamic_stiffness(omega, nd.load_n)
        return z

    def element_dynamic_stiffness(self, freq_hz) -> np.ndarray:
        """z_i(f) [N/m] of each node's element, shape (n, m), complex."""
        f = _v.frequencies("freq_hz", freq_hz)
        _v.check_grid_size("nodes × freq_hz", self.n * f.size)
        return self._z(TWO_PI * f)

    def stage_responses(self, freq_hz) -> _kernel.StageResponses:
        """Every node's X_r/Y0, dB and phase [rad] from the kernel (shapes (n, m))."""
        f = _v.frequencies("freq_hz", freq_hz)
        _v.check_grid_size("nodes × freq_hz", self.n * f.size)
        omega = TWO_PI * f
        return _kernel.stage_responses(self._masses, self._z(omega), omega)

    def frequency_response(self, freq_hz, nodes=None) -> FrequencyResponse:
        """X_r/Y0, dB and phase of the chosen nodes (default all), like :func:`vis_core.frequency_response`.

        Parameters
        ----------
        freq_hz : array_like, shape (m,)
            Frequencies [Hz], > 0.
        nodes : None, int or sequence of int
            0-based node indices (negative counts from the top); None = every node.

        Returns
        -------
        FrequencyResponse
            ``stages`` holds the node indices; shapes (s, m).
        """
        f = _v.frequencies("freq_hz", freq_hz)
        idx = self._node_indices(nodes)
        resp = self.stage_responses(f)
        return FrequencyResponse(
            freq_hz=f,
            stages=idx,
            complex_response=resp.response[idx],
            magnitude_db=resp.db[idx],
            phase_deg=np.degrees(resp.phase_rad[idx]),
        )

    def transmissibility(self, freq_hz) -> np.ndarray:
        """Complex X_top/Y0 [-] at ``freq_hz`` [Hz], shape (m,)."""
        return self.frequency_response(freq_hz, -1).complex_response[0]

    def transmissibility_db(self, freq_hz) -> np.ndarray:
        """20·log10|X_top/Y0| [dB] at ``freq_hz`` [Hz], shape (m,) (exact far below float underflow)."""
        return self.frequency_response(freq_hz, -1).magnitude_db[0]

    def _node_indices(self, nodes) -> np.ndarray:
        n = self.n
        if nodes is None:
            return np.arange(n)
        seq = [nodes] if isinstance(nodes, (int, np.integer)) and not isinstance(nodes, bool) else nodes
        try:
            seq = list(seq)
        except TypeError:
            raise StackValueError("nodes", nodes, "None, an integer, or a sequence of integers") from None
        if not seq:
            raise StackValueError("nodes", nodes, "at least one node index")
        out = []
        for s in seq:
            if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not -n <= int(s) < n:
                raise StackValueError("nodes", nodes, f"integers from {-n} to {n - 1} for a {n}-node chain")
            out.append(int(s) % n)
        return np.array(out)

    def equivalent_stack(self, freq_hz: float | None = None) -> Stack:
        """A :class:`Stack` with each element's K, C, η, exact for frequency-independent elements.

        Every element's z(ω) = K(1 + jη) + jωC is read at two frequencies (``freq_hz`` and
        twice it; default 1 Hz), which recovers K, C and η exactly for spring–dampers, coil
        springs, eddy dampers and air legs; for rubber with a frequency-dependent modulus it
        is the local fit at ``freq_hz``.
        """
        f1 = 1.0 if freq_hz is None else _v.positive_scalar("freq_hz", freq_hz)
        omega = TWO_PI * np.array([f1, 2.0 * f1])
        z = self._z(omega)
        k = z[:, 0].real
        # Im z = K η + ω C at two ω: C from the slope, K η from the intercept
        c = (z[:, 1].imag - z[:, 0].imag) / (omega[1] - omega[0])
        keta = z[:, 0].imag - omega[0] * c
        c = np.clip(c, 0.0, None)
        eta = np.clip(keta / k, 0.0, None)
        return Stack(self._masses, np.maximum(k, 1e-300), c, eta)

    def modes(self):
        """Damped modes (:class:`vis_core.DampedModes`), each element read near its mode's frequency.

        For frequency-independent elements this is exact (:func:`vis_core.damped_modes` of
        :meth:`equivalent_stack`); with rubber whose modulus depends on frequency each mode
        is recomputed with the elements read at that mode's own natural frequency (a fixed
        point, usually reached in a few steps): an approximation good for placing the
        budget's refined grid, not an exact complex eigenvalue of the frequency-dependent
        problem.
        """
        from .modes import DampedModes, damped_modes

        first = damped_modes(self.equivalent_stack())
        if not any(_frequency_dependent(nd.element) for nd in self._nodes) or first.eigenvalues.size == 0:
            return first
        lam = []
        for fk in first.natural_frequencies_hz:
            f_read = float(max(fk, 1e-3))
            for _ in range(30):  # fixed point: read the elements at the mode's own frequency
                again = damped_modes(self.equivalent_stack(f_read))
                j = int(np.argmin(np.abs(again.natural_frequencies_hz - f_read)))
                f_new = float(max(again.natural_frequencies_hz[j], 1e-3))
                done = abs(f_new - f_read) <= 1e-9 * f_read
                f_read = f_new
                if done:
                    break
            lam.append(again.eigenvalues[j])
        lam = np.array(lam)
        lam = lam[np.argsort(lam.imag)]
        wn = np.abs(lam)
        return DampedModes(
            eigenvalues=lam,
            natural_frequencies_hz=wn / TWO_PI,
            damped_frequencies_hz=lam.imag / TWO_PI,
            damping_ratios=-lam.real / wn,
            overdamped_eigenvalues=first.overdamped_eigenvalues,
        )

    # -- checks ------------------------------------------------------------------------------
    def statics(self) -> ChainStatics:
        """Static deflection of every element under its load, the limits, and the heights.

        Warns
        -----
        RuntimeWarning
            Once, naming every element loaded beyond its linear range or travel.
        """
        result = chain_statics(self)
        if result.warnings:
            warnings.warn("; ".join(result.warnings), RuntimeWarning, stacklevel=2)
        return result

    def validity(self) -> ChainValidity:
        """Every plate's first flexural mode and every element's standing-wave frequency."""
        limits = []
        for nd in self._nodes:
            limits.extend(nd.element.validity_limits(nd.load_n))
            for m in nd.masses:
                limits.extend(m.validity_limits())
        limits.sort(key=lambda v: v.frequency_hz)
        lowest = limits[0] if limits else None
        return ChainValidity(tuple(limits), lowest.frequency_hz if lowest else math.inf, lowest)

    # -- serialisation -----------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain JSON (SI units): ``{"label", "lump_element_mass", "items": [...]}``."""
        items = []
        for x in self.items:
            if isinstance(x, Stack):
                items.append({"kind": "stack", **x.to_dict()})
            else:
                items.append(x.to_dict())
        return {"label": self.label, "lump_element_mass": self.lump_element_mass, "items": items}

    @classmethod
    def from_dict(cls, data) -> Chain:
        """Inverse of :meth:`to_dict` (see :func:`item_from_dict` for each item)."""
        if not isinstance(data, dict) or not isinstance(data.get("items"), list):
            raise StackValueError(
                "chain",
                data if not isinstance(data, dict) else sorted(data),
                "a mapping with an 'items' list (floor first)",
            )
        if len(data["items"]) > MAX_CHAIN_ITEMS:
            raise StackValueError("items", f"{len(data['items'])} items", f"at most {MAX_CHAIN_ITEMS}")
        items = [item_from_dict(x, f"items[{i}]") for i, x in enumerate(data["items"])]
        return cls(
            items, lump_element_mass=bool(data.get("lump_element_mass", True)), label=str(data.get("label", "chain"))
        )

    def describe(self) -> str:
        """Plain text, one line per node from the top down."""
        lines = []
        for nd in reversed(self._nodes):
            lines.append(
                f"node {nd.index + 1}: {nd.label or 'mass'} ({number(nd.mass_kg, 4)} kg) on {nd.element.describe()}"
            )
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"Chain(label={self.label!r}, nodes={self.n}, total_mass_kg={number(self.total_mass_kg, 4)})"


def _frequency_dependent(element) -> bool:
    from .elastomer import ElastomerPad
    from .element import Parallel
    from .viscoelastic import ConstantModulus

    if isinstance(element, ElastomerPad):
        return not isinstance(element.modulus, ConstantModulus)
    if isinstance(element, (Parallel, Series)):
        return any(_frequency_dependent(e) for e in element.elements)
    return False


def chain_statics(chain: Chain) -> ChainStatics:
    """:meth:`Chain.statics` without the warning (for callers that report it themselves)."""
    if not isinstance(chain, Chain):
        raise StackValueError("chain", chain, "a vis_core.Chain")
    parts: list[ElementStatics] = [nd.element.statics(nd.load_n) for nd in chain.nodes]
    heights = []
    top = 0.0
    free_top = 0.0
    for nd, s in zip(chain.nodes, parts):
        mass_height = sum(m.height_m for m in nd.masses)
        top += max(s.loaded_height_m, 0.0) + mass_height
        free_top += s.free_height_m + mass_height
        heights.append(top)
    warn = tuple(s.message() for s in parts if not s.within_limit)
    return ChainStatics(
        elements=tuple(parts),
        node_heights_m=np.array(heights),
        total_height_free_m=float(free_top),
        total_height_loaded_m=float(top),
        total_mass_kg=chain.total_mass_kg,
        warnings=warn,
        ok=not warn,
    )


# -- serialisation of items -----------------------------------------------------------------
#: Parallel and Series nested deeper than this are refused (a real element nests 2 or 3 levels).
MAX_ITEM_NESTING = 8


def item_from_dict(data, where: str = "item", _depth: int = 0):
    """An element, mass or stack from its ``to_dict`` form (``"kind"`` says which).

    Fields left out take their defaults, so hand-written data can be short, e.g.
    ``{"kind": "pneumatic_isolator", "natural_frequency_hz": 1.5, "quality_factor": 10}``;
    ``{"kind": "viton_oliva1992"}`` is :meth:`SpringDamper.viton_oliva1992`.
    """
    from .elastomer import ElastomerPad
    from .element import Parallel
    from .pneumatic import PneumaticIsolator
    from .rigid_mass import Plate
    from .springs import CoilSpring, EddyCurrentDamper

    if not isinstance(data, dict) or "kind" not in data:
        raise StackValueError(where, data, "a mapping with a 'kind'")
    kind = data["kind"]
    d = {k: v for k, v in data.items() if k != "kind"}
    try:
        if kind == "stack":
            return Stack.from_dict(d)
        if kind == "viton_oliva1992":
            return SpringDamper.viton_oliva1992(**d)
        if kind == "spring_damper":
            return SpringDamper(d.pop("stiffness_n_per_m"), d.pop("damping_ns_per_m", 0.0), **d)
        if kind == "rigid_mass":
            return RigidMass(d.pop("mass_kg"), d.pop("height_m", 0.0), **d)
        if kind in ("parallel", "series"):
            if _depth >= MAX_ITEM_NESTING:
                raise StackValueError(
                    where,
                    f"{kind} nested {_depth + 1} levels deep",
                    f"parallel and series items nested at most {MAX_ITEM_NESTING} levels",
                )
            parts = tuple(
                item_from_dict(x, f"{where}.elements[{i}]", _depth + 1) for i, x in enumerate(d.pop("elements", []))
            )
            return (Parallel if kind == "parallel" else Series)(parts, **d)
        cls = {
            "elastomer_pad": ElastomerPad,
            "coil_spring": CoilSpring,
            "eddy_current_damper": EddyCurrentDamper,
            "pneumatic_isolator": PneumaticIsolator,
            "plate": Plate,
        }.get(kind)
        if cls is None:
            raise StackValueError(
                f"{where}.kind",
                kind,
                "one of stack, spring_damper, viton_oliva1992, elastomer_pad, coil_spring, "
                "eddy_current_damper, pneumatic_isolator, parallel, series, rigid_mass, plate",
            )
        return cls(**d)
    except (TypeError, KeyError) as exc:
        raise StackValueError(where, sorted(data), f"the fields of a {kind!r} item ({exc})") from None
