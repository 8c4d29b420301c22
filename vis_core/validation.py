"""Boundary checks shared by every public function of vis_core.

Each check either returns a clean float64 array or raises :class:`StackValueError`
naming the parameter, the value received and what is valid.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

# The limits are defined once, in vis_core.constants; they are re-exported here, where
# callers have always found them (vis_core.validation.MAX_STAGES, MAX_GRID_POINTS, ...).
from .constants import (  # noqa: F401
    MAX_DAMPING_NS_PER_M,
    MAX_FREQUENCY_HZ,
    MAX_GRID_POINTS,
    MAX_LOSS_FACTOR,
    MAX_MASS_KG,
    MAX_STAGES,
    MAX_STIFFNESS_N_PER_M,
)
from .errors import GridTooLargeError, StackValueError
from .wording import exact


def as_positive_int(name: str, value, *, maximum: int | None = None) -> int:
    """Return ``value`` as an int ≥ 1, rejecting bools, floats with a fraction, NaN."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, numbers.Real)):
        raise StackValueError(name, value, "an integer ≥ 1")
    if isinstance(value, numbers.Real) and not isinstance(value, numbers.Integral):
        real = float(value)
        if not math.isfinite(real) or real != math.floor(real):
            raise StackValueError(name, value, "an integer ≥ 1")
    ivalue = int(value)  # type: ignore[call-overload]  # an Integral, or a Real with no fraction
    if ivalue < 1:
        raise StackValueError(name, value, "an integer ≥ 1")
    if maximum is not None and ivalue > maximum:
        raise StackValueError(name, value, f"an integer from 1 to {maximum}")
    return ivalue


def _not_a_number(value) -> bool:
    """True for a bool or a text, or a list, tuple or array holding one: numpy would read
    True as 1.0 and "3" as 3.0, but neither is a number a caller meant."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        return True
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "bUS":
            return True
        return value.dtype.kind == "O" and any(_not_a_number(v) for v in value.flat)
    if isinstance(value, (list, tuple)):
        return any(_not_a_number(v) for v in value)
    return False


def as_float_array(
    name: str, value, *, ndim: int | None = None, allow_empty: bool = False, allow_nan: bool = False
) -> np.ndarray:
    """Convert to a finite float64 array or raise (bools and texts are refused, not converted).

    ``allow_nan`` lets NaN through (as "no value"); inf is refused either way.
    """
    if _not_a_number(value):
        raise StackValueError(name, value, "real numbers (not True/False or text)")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise StackValueError(name, value, "real numbers") from None
    if ndim is not None and arr.ndim != ndim:
        if ndim == 1 and arr.ndim == 0:
            arr = arr.reshape(1)
        else:
            raise StackValueError(name, value, f"a {ndim}-dimensional array of real numbers")
    if arr.size == 0 and not allow_empty:
        raise StackValueError(name, value, "a non-empty array")
    if allow_nan:
        if np.any(np.isinf(arr)):
            raise StackValueError(name, value, "finite numbers or NaN (no inf)")
    elif not np.all(np.isfinite(arr)):
        raise StackValueError(name, value, "finite numbers (no NaN or inf)")
    return arr


def positive_array(name: str, value, *, ndim: int | None = 1) -> np.ndarray:
    arr = as_float_array(name, value, ndim=ndim)
    if np.any(arr <= 0):
        raise StackValueError(name, value, "values > 0")
    return arr


def nonnegative_array(name: str, value, *, ndim: int | None = 1) -> np.ndarray:
    arr = as_float_array(name, value, ndim=ndim)
    if np.any(arr < 0):
        raise StackValueError(name, value, "values ≥ 0")
    return arr


def positive_scalar(name: str, value) -> float:
    arr = as_float_array(name, value)
    if arr.size != 1:
        raise StackValueError(name, value, "a single number > 0")
    v = float(arr.reshape(()))
    if v <= 0:
        raise StackValueError(name, value, "a number > 0")
    return v


def nonnegative_scalar(name: str, value) -> float:
    arr = as_float_array(name, value)
    if arr.size != 1:
        raise StackValueError(name, value, "a single number ≥ 0")
    v = float(arr.reshape(()))
    if v < 0:
        raise StackValueError(name, value, "a number ≥ 0")
    return v


def finite_scalar(name: str, value) -> float:
    arr = as_float_array(name, value)
    if arr.size != 1:
        raise StackValueError(name, value, "a single finite number")
    return float(arr.reshape(()))


def at_most(name: str, arr: np.ndarray, limit: float, value, unit: str, lower: str = "> 0") -> np.ndarray:
    if np.any(arr > limit):
        raise StackValueError(name, value, f"values {lower} and ≤ {exact(limit)} {unit}".rstrip())
    return arr


def stiffness_array(name: str, value, *, ndim: int | None = 1) -> np.ndarray:
    """Stiffnesses K [N/m]: finite, > 0 and ≤ MAX_STIFFNESS_N_PER_M."""
    return at_most(name, positive_array(name, value, ndim=ndim), MAX_STIFFNESS_N_PER_M, value, "N/m")


def mass_scalar(name: str, value) -> float:
    """One mass M [kg]: finite, > 0 and ≤ MAX_MASS_KG."""
    v = positive_scalar(name, value)
    at_most(name, np.asarray(v), MAX_MASS_KG, value, "kg")
    return v


def stiffness_scalar(name: str, value) -> float:
    """One stiffness K [N/m]: finite, > 0 and ≤ MAX_STIFFNESS_N_PER_M."""
    v = positive_scalar(name, value)
    at_most(name, np.asarray(v), MAX_STIFFNESS_N_PER_M, value, "N/m")
    return v


def damping_scalar(name: str, value) -> float:
    """One viscous damping C [N·s/m]: finite, ≥ 0 and ≤ MAX_DAMPING_NS_PER_M."""
    v = nonnegative_scalar(name, value)
    at_most(name, np.asarray(v), MAX_DAMPING_NS_PER_M, value, "N·s/m", "≥ 0")
    return v


def loss_factor_scalar(name: str, value) -> float:
    """One loss factor η [-]: finite, ≥ 0 and ≤ MAX_LOSS_FACTOR."""
    v = nonnegative_scalar(name, value)
    at_most(name, np.asarray(v), MAX_LOSS_FACTOR, value, "", "≥ 0")
    return v


def frequencies(name: str, value) -> np.ndarray:
    """A 1-D array of frequencies [Hz], each finite, > 0 and ≤ MAX_FREQUENCY_HZ (any order)."""
    arr = positive_array(name, value, ndim=1)
    at_most(name, arr, MAX_FREQUENCY_HZ, value, "Hz")
    check_grid_size(name, arr.size)
    return arr


def check_grid_size(name: str, points: int) -> None:
    if points > MAX_GRID_POINTS:
        raise GridTooLargeError(
            name, f"{points} points", f"at most {MAX_GRID_POINTS} grid points (vis_core.validation.MAX_GRID_POINTS)"
        )
