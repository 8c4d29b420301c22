"""What the views draw, computed from a design with vis_core and memoised.

Pure functions of hashable inputs (vis_core.Stack is hashable; grids are passed as
(lo, hi, points) tuples), so a result is shared between sessions and between views and
recomputed only when its inputs change. Returned arrays are read-only: callers must not
mutate them. No UI imports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

import vis_core as vc


def logspace(spec: tuple) -> np.ndarray:
    lo, hi, points = spec
    return np.logspace(math.log10(lo), math.log10(hi), int(points))


def grid_spec(grid: np.ndarray) -> tuple:
    """The (lo, hi, points) spec of a log-spaced grid made by :func:`logspace`."""
    return (float(grid[0]), float(grid[-1]), int(grid.size))


#: While a slider is dragged, the K sweeps (map, ridge, peak trend, 3D surface) use every
#: DRAG_COARSENING-th point of their K axis: a quarter of the main-peak searches and surface rows
#: per step of the drag; the full axis is computed when the drag ends (stm_vis_app/scheduler.py).
DRAG_COARSENING = 4
#: A drag grid keeps at least this many points (a trend fit needs several; 11 ~ Fig. 5's lines).
DRAG_MIN_POINTS = 11


def coarser(spec: tuple, factor: int = DRAG_COARSENING, min_points: int = DRAG_MIN_POINTS) -> tuple:
    """The (lo, hi, points) spec of a log grid over the same range with about 1/``factor`` of the
    points (the same ends; never fewer than ``min_points``, never more than the grid has)."""
    lo, hi, points = spec
    points = int(points)
    return (lo, hi, min(points, max(min_points, (points - 1) // factor + 1)))


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


def _finite_or_nan(a) -> np.ndarray:
    """Copy with ±inf (an undamped resonance hit exactly by the grid) as NaN: plots draw a gap."""
    a = np.array(a, dtype=float, copy=True)
    a[~np.isfinite(a)] = np.nan
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Curve:
    """One Bode curve: frequencies [Hz], magnitude [dB], unwrapped phase [deg]."""

    label: str
    role: str  # "top", "stage", "compare", "pinned", "selected-k"
    freq_hz: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray


@lru_cache(maxsize=64)
def stage_curves(stack: vc.Stack, freq: tuple, stages: tuple) -> tuple:
    """(magnitude_db (s, m), phase_deg (s, m)) of 0-based ``stages``; Eq. 7."""
    with np.errstate(divide="ignore", invalid="ignore"):
        resp = vc.frequency_response(stack, logspace(freq), stages=list(stages))
    return _finite_or_nan(resp.magnitude_db), _finite_or_nan(resp.phase_deg)


@dataclass(frozen=True)
class KeyNumbers:
    first_resonance_hz: float
    main_peak_hz: float
    main_peak_db: float
    isolation_hz: float
    head_resonance_hz: float
    total_mass_kg: float
    natural_frequencies_hz: np.ndarray


@lru_cache(maxsize=64)
def key_numbers(stack: vc.Stack, target_db: float) -> KeyNumbers:
    """First resonance, main peak, isolation frequency at the target and the 10x head rule."""
    nat = vc.natural_frequencies(stack)
    peak_f, peak_db = vc.main_peak(stack)
    try:
        iso = vc.isolation_frequency(stack, target_db)
        head = vc.head_resonance_requirement(stack, target_db)
    except vc.StackValueError:  # target not reached below vis_core's frequency limit
        iso = head = math.nan
    return KeyNumbers(
        first_resonance_hz=float(nat[0]),
        main_peak_hz=float(peak_f),
        main_peak_db=float(peak_db),
        isolation_hz=float(iso),
        head_resonance_hz=float(head),
        total_mass_kg=stack.total_mass,
        natural_frequencies_hz=_frozen(nat),
    )


@lru_cache(maxsize=16)
def surface(stack: vc.Stack, k: tuple, freq: tuple) -> np.ndarray:
    """Top-stage dB on the (K, f) grid, shape (len K, len f) (Fig. 4)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return _finite_or_nan(vc.surface_db(stack, logspace(k), logspace(freq)))


@lru_cache(maxsize=16)
def ridge(stack: vc.Stack, k: tuple) -> np.ndarray:
    """Main-peak frequency [Hz] at every K of the axis (nan where there is no peak); Fig. 5's points."""
    return _frozen(vc.main_peak_frequencies(stack, logspace(k)))


@lru_cache(maxsize=16)
def trend(stack: vc.Stack, k: tuple, dampings: tuple):
    """Main-peak frequency vs K for each C, with power-law fits (Fig. 5, Eq. 8)."""
    return vc.peak_trend(stack, logspace(k), list(dampings))


def evaluated_claims(case_id: str) -> tuple:
    """The paper's claims about a case with our values (vis_core memoises these)."""
    return vc.PAPER_CASES[case_id].evaluate()


def without_stiffness(stack: vc.Stack) -> vc.Stack:
    """``stack`` with every K set to 1 N/m: the cache key of sweeps that set K themselves."""
    return stack.with_stiffness(1.0)


def uniform_stack(n: int, mass: float, stiffness: float, damping: float, loss_factor: float) -> vc.Stack:
    return vc.Stack.uniform(n, mass, stiffness, damping, loss_factor)
