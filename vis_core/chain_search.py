"""Design search inside a chain: hold every item of the chain but one fixed, and search that one.

Two ways in:

* :func:`search_chain_element` tries a list of candidates (elements, masses or whole stacks)
  in place of one item of a :class:`vis_core.Chain`;
* :func:`vis_core.design_search` with ``within=(chain, position)`` searches the paper's kind of
  stack — n identical plates on a rubber, every n and plate mass within
  :class:`vis_core.design_space.DesignLimits` — at that position of the chain (the rest of the
  chain, e.g. an air table below and the head above, stays as it is).

Every candidate chain is evaluated by the one kernel (:mod:`vis_core._kernel`), all candidates
with the same number of nodes at once, each on its own grid refined across its own modes, and
scored against the requirements of :mod:`vis_core.design_space`: attenuation of the whole chain
at and above a frequency, or the gap rms on a floor through the head (and, optionally, the z
feedback loop: the gap the current sees, |S|²·S_d). The result has the shape of
:class:`vis_core.design_space.DesignSearchResult` (the same names, one entry per candidate)
and also gives each candidate's whole chain.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from . import _kernel
from . import validation as _v
from .budget import MODAL_POINTS, POINTS_PER_DECADE, band_power, modal_refinement
from .chain import Chain
from .constants import TWO_PI
from .design_space import (
    SEARCH_RECORD_COLUMNS,
    AttenuationRequirement,
    DesignLimits,
    GapNoiseRequirement,
    _isolation_and_peak,
    as_rubber,
    search_records,
)
from .errors import StackValueError
from .feedback import FeedbackLoop
from .floor import default_frequency_grid
from .head import gain_squared
from .stack import Stack
from .wording import number

#: Most candidates one search evaluates (each is a whole chain).
MAX_CANDIDATES = 20_000


@dataclass(frozen=True, eq=False)
class ChainSearchResult:
    """Every candidate tried at one position of a chain, with its metrics (arrays of shape (N,)).

    Attributes
    ----------
    candidates : tuple
        The items tried (an element, a mass or a :class:`vis_core.Stack` each).
    labels : tuple of str
        A plain-text description of each.
    n_stages, plate_mass_kg : ndarray
        For stack candidates their n and plate mass [kg] (0 and NaN for other items).
    total_mass_kg : ndarray
        Mass of the candidate item itself [kg] (a stack's plates, an element's own mass).
    chain_mass_kg : ndarray
        Mass of the whole chain with the candidate [kg].
    feasible : ndarray of bool
        Within the mass limit.
    passes : ndarray of bool
        Feasible and meets the requirement.
    margin_db : ndarray
        Margin to the requirement [dB] (≥ 0 meets it).
    isolation_frequency_hz, resonance_hz : ndarray
        Where the chain's |T| stays below ``isolation_db`` [Hz], and its largest peak [Hz].
    isolation_db : float
    best_index : int or None
        The lightest passing candidate (by its own mass; ties → fewer stages, then order).
    requirement : str
    position : int
        The index in ``base_chain.items`` that the candidates replace.
    base_chain : Chain
    """

    candidates: tuple
    labels: tuple
    n_stages: np.ndarray
    plate_mass_kg: np.ndarray
    total_mass_kg: np.ndarray
    chain_mass_kg: np.ndarray
    feasible: np.ndarray
    passes: np.ndarray
    margin_db: np.ndarray
    isolation_frequency_hz: np.ndarray
    isolation_db: float
    resonance_hz: np.ndarray
    best_index: int | None
    requirement: str
    position: int
    base_chain: Chain

    def __len__(self) -> int:
        return len(self.candidates)

    def _index(self, index) -> int:
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= int(index) < len(self):
            raise StackValueError("index", index, f"an integer from 0 to {len(self) - 1}")
        return int(index)

    def chain(self, index: int) -> Chain:
        """The whole chain with candidate ``index`` in place."""
        i = self._index(index)
        return _replace(self.base_chain, self.position, self.candidates[i])

    def stack(self, index: int) -> Stack:
        """Candidate ``index`` when it is a stack."""
        item = self.candidates[self._index(index)]
        if not isinstance(item, Stack):
            raise StackValueError("index", index, "the index of a stack candidate")
        return item

    @property
    def best_chain(self) -> Chain | None:
        return None if self.best_index is None else self.chain(self.best_index)

    @property
    def best_stack(self) -> Stack | None:
        if self.best_index is None or not isinstance(self.candidates[self.best_index], Stack):
            return None
        return self.candidates[self.best_index]

    def to_records(self) -> list:
        """One plain dict per candidate (for tables, CSV, JSON)."""
        cols = SEARCH_RECORD_COLUMNS
        return search_records(
            self, (("candidate", "labels", str),) + cols[:3] + (("chain_mass_kg", "chain_mass_kg", float),) + cols[3:]
        )


def _replace(chain: Chain, position: int, item) -> Chain:
    items = list(chain.items)
    items[position] = item
    return Chain(items, lump_element_mass=chain.lump_element_mass, label=chain.label)


def _position(chain: Chain, position) -> int:
    n = len(chain.items)
    if isinstance(position, bool) or not isinstance(position, (int, np.integer)) or not -n <= int(position) < n:
        raise StackValueError("position", position, f"an index into the chain's {n} items, from {-n} to {n - 1}")
    return int(position) % n


def _item_mass(item) -> float:
    if isinstance(item, Stack):
        return item.total_mass
    return float(item.mass_kg)


def _describe(item) -> str:
    if isinstance(item, Stack):
        return f"{item.n} stages × {number(item.masses[0], 4)} kg" + (
            "" if item.masses[-1] == item.masses[0] else f" (top {number(item.masses[-1], 4)} kg)"
        )
    return item.describe()


def _grids(chains: list, req, loop) -> np.ndarray:
    """Per-candidate sorted grids (p, m) [Hz]: the shared base grid plus each chain's modal refinement."""
    modes = [ch.modes() for ch in chains]
    n = chains[0].n
    if isinstance(req, AttenuationRequirement):
        f1 = min(float(m.natural_frequencies_hz[0]) if m.natural_frequencies_hz.size else req.freq_hz for m in modes)
        fmax = max(float(m.natural_frequencies_hz[-1]) if m.natural_frequencies_hz.size else req.freq_hz for m in modes)
        lo, hi = min(f1, req.freq_hz) / 3.0, max(fmax, req.freq_hz) * 3.0
        base = np.unique(np.append(default_frequency_grid(lo, hi, POINTS_PER_DECADE), req.freq_hz))
    else:
        floor = req.floor
        lo, hi = float(floor.freq_hz[0]), float(floor.freq_hz[-1])
        base = np.unique(np.concatenate([default_frequency_grid(lo, hi, POINTS_PER_DECADE), floor.freq_hz]))
    extra = [req.head_f0_hz] if isinstance(req, GapNoiseRequirement) else []
    zeta_extra = [0.5 / req.head_q] if isinstance(req, GapNoiseRequirement) else []
    if loop is not None:
        extra.append(loop.piezo_resonance_hz)
        zeta_extra.append(0.5 / loop.piezo_q)
    rows = []
    for m in modes:
        fk = np.zeros(n)
        zk = np.full(n, 0.05)
        k = min(n, m.natural_frequencies_hz.size)
        fk[:k] = m.natural_frequencies_hz[:k]
        zk[:k] = m.damping_ratios[:k]
        fk[k:] = base[0]  # overdamped modes: no refinement needed, repeat the grid's first point
        ref = modal_refinement(np.concatenate([fk, extra]), np.concatenate([zk, zeta_extra]))
        rows.append(np.sort(np.concatenate([base, np.clip(ref, base[0], base[-1])])))
    return np.array(rows)


def _evaluate_group(chains: list, req, loop) -> tuple:
    """(margin_db, isolation_hz, resonance_hz) for chains with the same number of nodes."""
    f = _grids(chains, req, loop)
    omega = TWO_PI * f
    masses = np.array([ch.node_masses_kg for ch in chains])
    z = np.array([ch._z(omega[i]) for i, ch in enumerate(chains)])
    log_t = _kernel.top_log10_magnitude(masses, z, omega)
    db = 20.0 * log_t
    level = -req.attenuation_db if isinstance(req, AttenuationRequirement) else -120.0
    if isinstance(req, AttenuationRequirement):
        check = f >= req.freq_hz if req.at_and_above else np.isclose(f, req.freq_hz, rtol=1e-12, atol=0)
        margin = level - np.where(check, db, -np.inf).max(axis=1)
    else:
        margin = np.empty(len(chains))
        for i in range(len(chains)):
            s_floor = req.floor.resample(f[i], outside="zero")
            with np.errstate(under="ignore"):
                psd = gain_squared(f[i] / req.head_f0_hz, req.head_q) * s_floor * 10.0 ** (2.0 * log_t[i])
                if loop is not None:
                    psd = psd * np.abs(loop.sensitivity(f[i])) ** 2
            fu, first = np.unique(f[i], return_index=True)  # rows share a length: clipped points repeat
            rms = math.sqrt(float(band_power(fu, psd[first])))
            margin[i] = 20.0 * math.log10(req.target_m / rms) if rms > 0 else math.inf
    iso, peak = _isolation_and_peak(f, db, level)
    return margin, iso, peak


def search_chain_element(
    chain: Chain,
    position: int,
    candidates: Sequence,
    requirement=None,
    *,
    max_total_mass_kg: float = math.inf,
    loop: FeedbackLoop | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> ChainSearchResult:
    """Try each candidate in place of ``chain.items[position]`` with the rest of the chain fixed.

    Parameters
    ----------
    chain : Chain
        The chain; its other items stay as they are.
    position : int
        Index into ``chain.items`` (negative counts from the top).
    candidates : sequence
        Elements, masses or stacks to try there (1 to 20 000). A candidate that makes an
        invalid chain (e.g. a damper that would carry the load alone) is refused with the
        reason and its index.
    requirement : AttenuationRequirement or GapNoiseRequirement, optional
        Default ``AttenuationRequirement()``: 120 dB at and above 800 Hz, for the whole chain.
    max_total_mass_kg : float
        Candidates heavier than this (their own mass) are infeasible [kg].
    loop : FeedbackLoop, optional
        With a GapNoiseRequirement: score the gap with the feedback on (|S|²·S_d). It must be
        stable (:meth:`FeedbackLoop.check_stable`).
    progress : callable(done, total), optional

    Returns
    -------
    ChainSearchResult
    """
    if not isinstance(chain, Chain):
        raise StackValueError("chain", chain, "a vis_core.Chain")
    pos = _position(chain, position)
    try:
        cands = tuple(candidates)
    except TypeError:
        raise StackValueError("candidates", candidates, "a sequence of elements, masses or stacks") from None
    if not 1 <= len(cands) <= MAX_CANDIDATES:
        raise StackValueError("candidates", f"{len(cands)} candidates", f"1 to {MAX_CANDIDATES} candidates")
    req = AttenuationRequirement() if requirement is None else requirement
    if not isinstance(req, (AttenuationRequirement, GapNoiseRequirement)):
        raise StackValueError("requirement", requirement, "an AttenuationRequirement or a GapNoiseRequirement")
    if loop is not None:
        if not isinstance(loop, FeedbackLoop):
            raise StackValueError("loop", loop, "None or a vis_core.FeedbackLoop")
        if not isinstance(req, GapNoiseRequirement):
            raise StackValueError(
                "loop", loop.describe(), "a loop only with a GapNoiseRequirement (it acts on the gap)"
            )
        loop.check_stable()
    mass_limit = (
        math.inf if max_total_mass_kg == math.inf else _v.positive_scalar("max_total_mass_kg", max_total_mass_kg)
    )
    if progress is not None and not callable(progress):
        raise StackValueError("progress", progress, "None or a callable(done, total)")
    chains = []
    for i, c in enumerate(cands):
        try:
            chains.append(_replace(chain, pos, c))
        except StackValueError as exc:
            raise StackValueError(
                f"candidates[{i}]", _describe_safe(c), f"an item that makes a valid chain ({exc.valid})"
            ) from None
    _v.check_grid_size("candidates × grid", len(cands) * (2 * POINTS_PER_DECADE * 6 + 20 * MODAL_POINTS))
    p = len(cands)
    margin = np.empty(p)
    iso = np.empty(p)
    peak = np.empty(p)
    by_n: dict[int, list[int]] = {}
    for i, ch in enumerate(chains):
        by_n.setdefault(ch.n, []).append(i)
    done = 0
    for n in sorted(by_n):
        idx = by_n[n]
        for start in range(0, len(idx), 256):  # blocks of candidates keep the work arrays small
            part = idx[start : start + 256]
            m, a, b = _evaluate_group([chains[i] for i in part], req, loop)
            margin[part], iso[part], peak[part] = m, a, b
            done += len(part)
            if progress is not None:
                progress(done, p)
    own = np.array([_item_mass(c) for c in cands])
    feasible = own <= mass_limit * (1 + 1e-12)
    passes = feasible & (margin >= 0)
    n_stages = np.array([c.n if isinstance(c, Stack) else 0 for c in cands], dtype=int)
    plate = np.array([float(c.masses[0]) if isinstance(c, Stack) else math.nan for c in cands])
    best = None
    if passes.any():
        ok = np.nonzero(passes)[0]
        best = int(ok[np.lexsort((ok, n_stages[ok], own[ok]))[0]])
    level = -req.attenuation_db if isinstance(req, AttenuationRequirement) else -120.0
    text = req.describe() + (f", feedback on ({loop.describe()})" if loop is not None else "")
    return ChainSearchResult(
        candidates=cands,
        labels=tuple(_describe(c) for c in cands),
        n_stages=n_stages,
        plate_mass_kg=plate,
        total_mass_kg=own,
        chain_mass_kg=np.array([ch.total_mass_kg for ch in chains]),
        feasible=feasible,
        passes=passes,
        margin_db=margin,
        isolation_frequency_hz=iso,
        isolation_db=float(level),
        resonance_hz=peak,
        best_index=best,
        requirement=f"{text}, for the whole chain with item {pos + 1} searched",
        position=pos,
        base_chain=chain,
    )


def _describe_safe(item) -> str:
    from .element import IsolationElement
    from .rigid_mass import ChainMass

    return _describe(item) if isinstance(item, (IsolationElement, ChainMass, Stack)) else type(item).__name__


def stack_candidates(rubber, limits: DesignLimits | None = None) -> list:
    """The paper's kind of stacks within ``limits``: every n × plate mass, head mass on the top plate.

    Parameters
    ----------
    rubber : RubberProperties, vis_core Rubber or mapping
        The element under every plate (K [N/m], C [N·s/m], η [-]).
    limits : DesignLimits, optional
    """
    rub = as_rubber(rubber)
    lim = DesignLimits() if limits is None else limits
    if not isinstance(lim, DesignLimits):
        raise StackValueError("limits", limits, "a DesignLimits")
    out = []
    for n in range(lim.min_stages, lim.max_stages + 1):
        for m in lim.plate_masses():
            masses = np.full(n, float(m))
            masses[-1] += lim.head_mass_kg
            out.append(Stack(masses, rub.stiffness, rub.damping, rub.loss_factor))
    return out


def stack_search_in_chain(rubber, requirement, limits, within, progress=None) -> ChainSearchResult:
    """What :func:`vis_core.design_search` does with ``within=(chain, position)`` (module docstring)."""
    try:
        chain, position = within
    except (TypeError, ValueError):
        raise StackValueError(
            "within", within, "(chain, position): a vis_core.Chain and the index of the item to search"
        ) from None
    lim = DesignLimits() if limits is None else limits
    cands = stack_candidates(rubber, lim)
    return search_chain_element(
        chain, position, cands, requirement, max_total_mass_kg=lim.max_total_mass_kg, progress=progress
    )
