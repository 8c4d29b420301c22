"""Search for the lightest stack that meets a requirement.

Designs are uniform stacks of the paper's kind: n identical plates of mass m on n
identical rubber elements (K, C, η), optionally with the STM head's own mass on the
top plate. For every n from ``min_stages`` to ``max_stages`` and every plate mass on a
log grid the search evaluates, at once for all plate masses and frequencies, the
top-stage transmissibility with the kernel (:mod:`vis_core._kernel`, the continuant of
identical elements, in the log domain), then

* an :class:`AttenuationRequirement`: |T| ≤ −A dB at f_req (and, by default, at every
  higher frequency of the grid), margin = −A − max dB [dB]; or
* a :class:`GapNoiseRequirement`: gap rms on a floor spectrum with a given head
  (:mod:`vis_core.budget`) ≤ target, margin = 20·log10(target/rms) [dB].

Only the loop over n (and, inside it, over the n stages of the recurrence) is a
Python loop; masses × frequencies are numpy arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from . import _kernel
from . import validation as _v
from .budget import DEFAULT_TARGET_M, MODAL_POINTS, POINTS_PER_DECADE, _segment_integrals, modal_refinement
from .constants import TWO_PI
from .errors import StackValueError
from .floor import FloorSpectrum, criterion_spectrum, default_frequency_grid
from .head import DEFAULT_HEAD_Q, PAPER_HEAD_F0_HZ, gain_squared
from .modes import uniform_chain_modes
from .rubber import Rubber
from .stack import Stack
from .wording import number

if TYPE_CHECKING:  # chain_search imports this module
    from .chain_search import ChainSearchResult

#: The element constants of a search: the same class as :class:`vis_core.Rubber` (its
#: stiffness, damping and loss factor come first, so ``RubberProperties(K, C, η)`` works).
RubberProperties = Rubber


def as_rubber(rubber) -> Rubber:
    """Accept a :class:`~vis_core.Rubber` (alias RubberProperties), any object with
    ``stiffness``/``damping``/``loss_factor`` attributes, or a mapping with those keys."""
    if isinstance(rubber, Rubber):
        return rubber
    if isinstance(rubber, dict):
        if "stiffness" not in rubber:
            raise StackValueError(
                "rubber", rubber, "a mapping with 'stiffness' (and optional 'damping', 'loss_factor')"
            )
        return Rubber(rubber["stiffness"], rubber.get("damping", 0.0), rubber.get("loss_factor", 0.0))
    if hasattr(rubber, "stiffness"):
        return Rubber(
            rubber.stiffness, getattr(rubber, "damping", 0.0) or 0.0, getattr(rubber, "loss_factor", 0.0) or 0.0
        )
    raise StackValueError("rubber", rubber, "a vis_core Rubber (RubberProperties), or a mapping with 'stiffness'")


#: Most rubbers one search compares (each multiplies the designs).
MAX_RUBBERS = 12

#: Significant digits of the plate masses the search tries (:meth:`DesignLimits.plate_masses`).
_READABLE_DIGITS = 3


def as_rubbers(rubber) -> tuple[Rubber, ...]:
    """One rubber (anything :func:`as_rubber` takes) or a list/tuple of them, as a tuple."""
    if isinstance(rubber, (list, tuple)):
        if not 1 <= len(rubber) <= MAX_RUBBERS:
            raise StackValueError("rubber", f"{len(rubber)} rubbers", f"1 to {MAX_RUBBERS} rubbers")
        return tuple(as_rubber(r) for r in rubber)
    return (as_rubber(rubber),)


def rubber_label(rubber: Rubber) -> str:
    """The rubber's name, or its constants when it has none."""
    if rubber.name:
        return rubber.name
    return f"K {number(rubber.stiffness, 4)} N/m, C {number(rubber.damping)} N·s/m, η {number(rubber.loss_factor)}"


#: The columns every search result's records share: (key, attribute, type).
SEARCH_RECORD_COLUMNS = (
    ("n_stages", "n_stages", int),
    ("plate_mass_kg", "plate_mass_kg", float),
    ("total_mass_kg", "total_mass_kg", float),
    ("feasible", "feasible", bool),
    ("passes", "passes", bool),
    ("margin_db", "margin_db", float),
    ("isolation_frequency_hz", "isolation_frequency_hz", float),
    ("resonance_hz", "resonance_hz", float),
)


def search_records(result, columns=SEARCH_RECORD_COLUMNS) -> list[dict]:
    """One plain dict per design of a search result (for tables, CSV, JSON): every
    ``(key, attribute, type)`` of ``columns`` read from the result's arrays (or sequences),
    then ``best``: whether it is the result's ``best_index``."""
    cols = [(key, cast, getattr(result, attr)) for key, attr, cast in columns]
    return [
        {**{key: cast(values[i]) for key, cast, values in cols}, "best": i == result.best_index}
        for i in range(len(result))
    ]


@dataclass(frozen=True)
class DesignLimits:
    """Bounds of the search.

    Attributes
    ----------
    max_stages : int
        Largest n (≥ min_stages).
    max_total_mass_kg : float
        Designs heavier than this (plates + head) are infeasible [kg].
    plate_mass_range_kg : tuple of float
        (lightest, heaviest) plate [kg].
    n_plate_masses : int
        Plate masses tried, log-spaced over the range.
    head_mass_kg : float
        Mass of the STM head on the top plate [kg] (counts in the total mass).
    min_stages : int
        Smallest n.
    """

    max_stages: int = 8
    max_total_mass_kg: float = 5.0
    plate_mass_range_kg: tuple = (0.01, 1.0)
    n_plate_masses: int = 60
    head_mass_kg: float = 0.0
    min_stages: int = 1

    def __post_init__(self):
        mx = _v.as_positive_int("max_stages", self.max_stages, maximum=_v.MAX_STAGES)
        mn = _v.as_positive_int("min_stages", self.min_stages, maximum=_v.MAX_STAGES)
        if mn > mx:
            raise StackValueError("min_stages", self.min_stages, f"≤ max_stages={mx}")
        try:
            lo, hi = self.plate_mass_range_kg
        except (TypeError, ValueError):
            raise StackValueError(
                "plate_mass_range_kg", self.plate_mass_range_kg, "(lightest, heaviest) [kg]"
            ) from None
        lo = _v.positive_scalar("plate_mass_range_kg", lo)
        hi = _v.positive_scalar("plate_mass_range_kg", hi)
        if hi < lo:
            raise StackValueError(
                "plate_mass_range_kg", self.plate_mass_range_kg, "(lightest, heaviest) with heaviest ≥ lightest"
            )
        npm = _v.as_positive_int("n_plate_masses", self.n_plate_masses, maximum=100_000)
        object.__setattr__(self, "max_stages", mx)
        object.__setattr__(self, "min_stages", mn)
        object.__setattr__(self, "plate_mass_range_kg", (lo, hi))
        object.__setattr__(self, "n_plate_masses", npm)
        object.__setattr__(self, "max_total_mass_kg", _v.positive_scalar("max_total_mass_kg", self.max_total_mass_kg))
        object.__setattr__(self, "head_mass_kg", _v.nonnegative_scalar("head_mass_kg", self.head_mass_kg))

    def plate_masses(self) -> np.ndarray:
        """The plate masses tried [kg]: ``n_plate_masses`` log-spaced over the range, each inner
        one rounded to the fewest significant digits (at least 3) that keep the grid strictly
        increasing, so that a design found is one a person can read and a workshop can make
        (0.0108 kg, not 0.010811249380...); the range's ends are kept as given."""
        lo, hi = self.plate_mass_range_kg
        if hi == lo:
            return np.array([lo])
        grid = np.geomspace(lo, hi, self.n_plate_masses)
        for digits in range(_READABLE_DIGITS, 18):
            readable = np.array([lo] + [float(f"{m:.{digits}g}") for m in grid[1:-1]] + [hi])
            if np.all(np.diff(readable) > 0):
                return readable
        return grid  # pragma: no cover (17 significant digits round-trip every double)


@dataclass(frozen=True)
class AttenuationRequirement:
    """|X_n/Y0| ≤ −attenuation_db at freq_hz (and above it, if ``at_and_above``).

    Default: the paper's 120 dB (1 µm → 1 pm) at 800 Hz.
    """

    freq_hz: float = 800.0
    attenuation_db: float = 120.0
    at_and_above: bool = True

    def __post_init__(self):
        object.__setattr__(self, "freq_hz", _v.positive_scalar("freq_hz", self.freq_hz))
        object.__setattr__(self, "attenuation_db", _v.positive_scalar("attenuation_db", self.attenuation_db))
        object.__setattr__(self, "at_and_above", bool(self.at_and_above))

    def describe(self) -> str:
        where = (
            f"at and above {number(self.freq_hz, 6)} Hz" if self.at_and_above else f"at {number(self.freq_hz, 6)} Hz"
        )
        return f"attenuation ≥ {number(self.attenuation_db, 6)} dB {where}"


@dataclass(frozen=True, eq=False)
class GapNoiseRequirement:
    """Gap rms ≤ target_m on a floor spectrum (or named criterion) with a given head."""

    floor: Any = "VC-C"
    head_f0_hz: float = PAPER_HEAD_F0_HZ
    head_q: float = DEFAULT_HEAD_Q
    target_m: float = DEFAULT_TARGET_M

    def __post_init__(self):
        floor = self.floor
        if isinstance(floor, str):
            floor = criterion_spectrum(floor)
        if not isinstance(floor, FloorSpectrum):
            raise StackValueError("floor", self.floor, "a FloorSpectrum or a criterion name such as 'VC-C'")
        object.__setattr__(self, "floor", floor)
        object.__setattr__(self, "head_f0_hz", _v.positive_scalar("head_f0_hz", self.head_f0_hz))
        object.__setattr__(self, "head_q", _v.positive_scalar("head_q", self.head_q))
        object.__setattr__(self, "target_m", _v.positive_scalar("target_m", self.target_m))

    def describe(self) -> str:
        return (
            f"gap rms ≤ {number(self.target_m * 1e12, 6)} pm on {self.floor.label} with a head resonance of "
            f"{number(self.head_f0_hz, 6)} Hz, Q = {number(self.head_q, 6)}"
        )


@dataclass(frozen=True, eq=False)
class DesignSearchResult:
    """Every design tried, flattened over (n, plate mass), with its metrics.

    Attributes
    ----------
    n_stages : ndarray of int, shape (N,)
    plate_mass_kg : ndarray, shape (N,)
        Mass of each plate [kg] (the head's mass is added on the top plate).
    total_mass_kg : ndarray, shape (N,)
        n·m + head mass [kg].
    feasible : ndarray of bool, shape (N,)
        Total mass within the limit.
    passes : ndarray of bool, shape (N,)
        Feasible and meets the requirement.
    margin_db : ndarray, shape (N,)
        How far below the requirement [dB] (≥ 0 meets it).
    isolation_frequency_hz : ndarray, shape (N,)
        Frequency above which |T| stays below −isolation_db on the grid [Hz] (nan if never).
    isolation_db : float
        The level used for ``isolation_frequency_hz`` [dB] (the requirement's, or −120).
    resonance_hz : ndarray, shape (N,)
        Frequency of the largest |T| on the grid: the main peak [Hz].
    best_index : int or None
        Index of the lightest passing design (ties → fewer stages, then the rubber listed
        first), None if none passes.
    requirement : str
        Description of the requirement.
    rubber : RubberProperties
        The rubber searched (the first, when several were).
    head_mass_kg : float
    rubbers : tuple of RubberProperties
        Every rubber searched (default: ``(rubber,)``).
    rubber_index : ndarray of int, shape (N,)
        Which of ``rubbers`` each design sits on (default: all 0).
    """

    n_stages: np.ndarray
    plate_mass_kg: np.ndarray
    total_mass_kg: np.ndarray
    feasible: np.ndarray
    passes: np.ndarray
    margin_db: np.ndarray
    isolation_frequency_hz: np.ndarray
    isolation_db: float
    resonance_hz: np.ndarray
    best_index: int | None
    requirement: str
    rubber: RubberProperties
    head_mass_kg: float
    rubbers: tuple = ()
    rubber_index: Any = None

    def __post_init__(self):
        if not self.rubbers:
            object.__setattr__(self, "rubbers", (self.rubber,))
        if self.rubber_index is None:
            object.__setattr__(self, "rubber_index", np.zeros(self.n_stages.size, dtype=int))

    def __len__(self):
        return int(self.n_stages.size)

    @property
    def rubber_labels(self) -> tuple[str, ...]:
        """The rubber of each design, as :func:`rubber_label` names it."""
        names = [rubber_label(r) for r in self.rubbers]
        return tuple(names[int(i)] for i in self.rubber_index)

    def rubber_of(self, index: int) -> Rubber:
        """The rubber of design ``index``."""
        return self.rubbers[int(self.rubber_index[self._index(index)])]

    def _index(self, index) -> int:
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= int(index) < len(self):
            raise StackValueError("index", index, f"an integer from 0 to {len(self) - 1}")
        return int(index)

    def stack(self, index: int) -> Stack:
        """The :class:`Stack` of design ``index``."""
        i = self._index(index)
        n = int(self.n_stages[i])
        m = np.full(n, float(self.plate_mass_kg[i]))
        m[-1] += self.head_mass_kg
        r = self.rubber_of(i)
        return Stack(m, r.stiffness, r.damping, r.loss_factor)

    @property
    def best_stack(self) -> Stack | None:
        return None if self.best_index is None else self.stack(self.best_index)

    def to_records(self) -> list[dict]:
        """One plain dict per design (for CSV/JSON/tables), its rubber named."""
        return search_records(self, (("rubber", "rubber_labels", str),) + SEARCH_RECORD_COLUMNS)


def top_log10_magnitude(n: int, plate_masses, head_mass_kg: float, rubber: RubberProperties, freq_hz) -> np.ndarray:
    """log10|X_n/Y0| for uniform n-stage stacks, all plate masses × all frequencies at once.

    The kernel's continuant for identical elements (:mod:`vis_core._kernel`), with
    z = K(1+jη) + jωC and the head's mass on the top plate; exact in the log domain.

    Parameters
    ----------
    n : int
        Stages.
    plate_masses : ndarray, shape (p,)
        Plate mass of each design [kg].
    head_mass_kg : float
        Added to the top plate [kg].
    rubber : RubberProperties
    freq_hz : ndarray, shape (m,) or (p, m)
        One grid for all designs, or one row per design [Hz].

    Returns
    -------
    ndarray, shape (p, m)
    """
    m = np.asarray(plate_masses, dtype=float)
    masses = np.repeat(m[:, None], n, axis=1)
    masses[:, -1] += head_mass_kg
    omega = TWO_PI * np.asarray(freq_hz, dtype=float)
    k_term = np.array([[rubber.stiffness * (1.0 + 1j * rubber.loss_factor)]])  # (1, 1): every element
    c_term = 1j * rubber.damping * omega[..., None, :]  # (1 or p, 1, m)
    out = _kernel.top_log10_magnitude(masses, (k_term, c_term), omega)
    return np.broadcast_to(out, (m.size, omega.shape[-1]))


def _isolation_and_peak(f: np.ndarray, db: np.ndarray, level_db: float):
    """Per row: frequency above which db stays < level (log-interpolated), and argmax frequency.

    ``f`` has shape (p, m) (one sorted grid per row), ``db`` the same.
    """
    above = db >= level_db
    any_above = above.any(axis=1)
    last = np.where(any_above, f.size - 1 - np.argmax(above[:, ::-1], axis=1), -1)
    iso = np.full(db.shape[0], np.nan)
    m = f.shape[1]
    last = np.where(any_above, m - 1 - np.argmax(above[:, ::-1], axis=1), -1)
    rows = np.nonzero(any_above & (last < m - 1))[0]
    j = last[rows]
    d1, d2 = db[rows, j], db[rows, j + 1]
    t = np.clip((d1 - level_db) / np.where(d1 != d2, d1 - d2, 1.0), 0.0, 1.0)
    f1, f2 = f[rows, j], f[rows, j + 1]
    iso[rows] = np.exp(np.log(f1) + t * (np.log(f2) - np.log(f1)))
    iso[~any_above] = f[~any_above, 0]  # below the level everywhere on the grid
    peak = np.take_along_axis(f, np.argmax(db, axis=1)[:, None], axis=1)[:, 0]
    return iso, peak


def _row_grids(base: np.ndarray, mode_hz: np.ndarray, zeta: np.ndarray, extra=()) -> np.ndarray:
    """Per-design sorted grids: the shared base grid plus each design's modal refinement."""
    lo, hi = base[0], base[-1]
    refine = np.clip(modal_refinement(mode_hz, zeta), lo, hi)
    p = refine.shape[0]
    parts = [np.broadcast_to(base, (p, base.size)), refine]
    if len(extra):
        parts.append(np.broadcast_to(np.asarray(extra, dtype=float), (p, len(extra))))
    return np.sort(np.concatenate(parts, axis=1), axis=1)


def _attenuation_grid(rubber: RubberProperties, limits: DesignLimits, req: AttenuationRequirement) -> np.ndarray:
    m_lo, m_hi = limits.plate_mass_range_kg
    k = rubber.stiffness
    heaviest = limits.max_stages * m_hi + limits.head_mass_kg
    # the fundamental is above √(K/M_total)/(2π)/… ; the highest mode below 2√(K/m)/(2π)
    f_lo = min(np.sqrt(k / heaviest) / TWO_PI / (2.0 * limits.max_stages), req.freq_hz) / 3.0
    f_hi = max(2.0 * np.sqrt(k / m_lo) / TWO_PI, req.freq_hz) * 3.0
    grid = default_frequency_grid(f_lo, f_hi, POINTS_PER_DECADE)
    return np.unique(np.append(grid, req.freq_hz))


@overload
def design_search(
    rubber,
    requirement=None,
    limits: DesignLimits | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    within: None = None,
) -> DesignSearchResult: ...


@overload
def design_search(
    rubber,
    requirement=None,
    limits: DesignLimits | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    within: tuple[Any, int],
) -> ChainSearchResult: ...


def design_search(
    rubber,
    requirement=None,
    limits: DesignLimits | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    within: tuple[Any, int] | None = None,
) -> DesignSearchResult | ChainSearchResult:
    """Evaluate every uniform design within ``limits`` against ``requirement``.

    Parameters
    ----------
    rubber : RubberProperties, vis_core Rubber or mapping, or a list of them
        The element: stiffness [N/m], damping [N·s/m], loss factor [-]. A list (up to
        :data:`MAX_RUBBERS`, e.g. ``list(vc.MATERIALS.values())``) searches every n × plate
        mass on each rubber; the result's ``rubber_index`` and ``rubber_labels`` say which.
    requirement : AttenuationRequirement or GapNoiseRequirement, optional
        Default ``AttenuationRequirement()``: 120 dB at and above 800 Hz.
    limits : DesignLimits, optional
        Default ``DesignLimits()``: 1–8 stages, ≤ 5 kg, plates 10 g – 1 kg.
    progress : callable(done, total), optional
        Called after each n (of each rubber) with the number of designs evaluated so far and
        the total.
    within : (Chain, int), optional
        Search the stack at that position of a whole isolation chain, every other item held
        fixed (:func:`vis_core.chain_search.stack_search_in_chain`); the requirement then
        applies to the whole chain. Returns a :class:`vis_core.chain_search.ChainSearchResult`.

    Returns
    -------
    DesignSearchResult
    """
    rubs = as_rubbers(rubber)
    if within is not None:
        from .chain_search import stack_search_in_chain

        if len(rubs) > 1:
            raise StackValueError("rubber", f"{len(rubs)} rubbers", "one rubber with within=(chain, position)")
        return stack_search_in_chain(rubs[0], requirement, limits, within, progress)
    req = AttenuationRequirement() if requirement is None else requirement
    lim = DesignLimits() if limits is None else limits
    if not isinstance(lim, DesignLimits):
        raise StackValueError("limits", limits, "a DesignLimits")
    if progress is not None and not callable(progress):
        raise StackValueError("progress", progress, "None or a callable(done, total)")
    if not isinstance(req, (AttenuationRequirement, GapNoiseRequirement)):
        raise StackValueError("requirement", requirement, "an AttenuationRequirement or a GapNoiseRequirement")
    masses = lim.plate_masses()
    n_values = np.arange(lim.min_stages, lim.max_stages + 1)
    total = len(rubs) * n_values.size * masses.size
    parts = []
    for r_i, rub in enumerate(rubs):
        done = r_i * n_values.size * masses.size
        step = None if progress is None else (lambda d, _t, done=done: progress(done + d, total))
        parts.append(_search_one_rubber(rub, req, lim, masses, n_values, step))
    n_arr, m_arr, margin, iso, peak = (np.concatenate([p[j] for p in parts]) for j in range(5))
    n_arr = n_arr.astype(int)
    rubber_index = np.repeat(np.arange(len(rubs)), n_values.size * masses.size)
    level = parts[0][5]
    total_mass = n_arr * m_arr + lim.head_mass_kg
    feasible = total_mass <= lim.max_total_mass_kg * (1 + 1e-12)
    passes = feasible & (margin >= 0)
    best = None
    if passes.any():
        idx = np.nonzero(passes)[0]
        order = np.lexsort((rubber_index[idx], n_arr[idx], total_mass[idx]))
        best = int(idx[order[0]])
    return DesignSearchResult(
        n_stages=n_arr,
        plate_mass_kg=m_arr,
        total_mass_kg=total_mass,
        feasible=feasible,
        passes=passes,
        margin_db=margin,
        isolation_frequency_hz=iso,
        isolation_db=float(level),
        resonance_hz=peak,
        best_index=best,
        requirement=req.describe(),
        rubber=rubs[0],
        head_mass_kg=lim.head_mass_kg,
        rubbers=rubs,
        rubber_index=rubber_index,
    )


def _search_one_rubber(rub: Rubber, req, lim: DesignLimits, masses: np.ndarray, n_values: np.ndarray, progress):
    """(n, plate mass, margin, isolation frequency, main peak) arrays over n × masses, and the
    isolation level, for one rubber (:func:`design_search`)."""
    extra: tuple[float, ...]
    if isinstance(req, AttenuationRequirement):
        base = _attenuation_grid(rub, lim, req)
        level = -req.attenuation_db
        extra = (req.freq_hz,)
    else:
        floor = req.floor
        base = default_frequency_grid(floor.freq_hz[0], floor.freq_hz[-1], POINTS_PER_DECADE)
        base = np.unique(np.concatenate([base, floor.freq_hz]))
        level = -120.0
        extra = ()
    _v.check_grid_size(
        "plate masses × frequencies", masses.size * (base.size + lim.max_stages * MODAL_POINTS + len(extra))
    )
    total = n_values.size * masses.size
    out_n, out_m, out_margin, out_iso, out_peak = [], [], [], [], []
    done = 0
    for n_value in n_values:
        n = int(n_value)
        mode_hz, zeta = uniform_chain_modes(n, masses, lim.head_mass_kg, rub)
        f = _row_grids(base, mode_hz, zeta, extra)
        log_t = top_log10_magnitude(n, masses, lim.head_mass_kg, rub, f)
        db = 20.0 * log_t
        if isinstance(req, AttenuationRequirement):
            check = f >= req.freq_hz if req.at_and_above else f == req.freq_hz
            margin = level - np.where(check, db, -np.inf).max(axis=1)
        else:
            s_floor = floor.resample(f.ravel(), outside="zero").reshape(f.shape)
            with np.errstate(under="ignore"):
                h2 = gain_squared(f / req.head_f0_hz, req.head_q)
                gap_psd = h2 * s_floor * 10.0 ** (2.0 * log_t)
            rms = np.sqrt(_segment_integrals(f, gap_psd).sum(axis=1))
            with np.errstate(divide="ignore"):
                margin = 20.0 * np.log10(req.target_m / rms)
        iso, peak = _isolation_and_peak(f, db, level)
        out_n.append(np.full(masses.size, n))
        out_m.append(masses)
        out_margin.append(margin)
        out_iso.append(iso)
        out_peak.append(peak)
        done += masses.size
        if progress is not None:
            progress(done, total)
    cat = [np.concatenate(x) for x in (out_n, out_m, out_margin, out_iso, out_peak)]
    return (*cat, level)
