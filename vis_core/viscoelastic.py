"""Complex Young's modulus of an elastomer against frequency: E*(ω) = E′(ω) (1 + j η(ω)).

Rubber is stiffer and lossier the faster it is deformed; its dynamic stiffness can be several
times its static one. Four descriptions are offered, each with ``modulus(freq_hz)`` [Pa]
(complex) and ``static_modulus_pa`` (its low-frequency limit, for static deflections):

* :class:`ConstantModulus` — E′ and η independent of frequency (a hysteretic solid);
* :class:`TabulatedModulus` — measured E′ and η against frequency (DMA data), interpolated
  log–log for E′ and linearly in log f for η, held constant beyond the table (and saying so);
* :class:`StandardLinearSolid` — the three-parameter (Zener) solid
  E* = E_r + (E_u − E_r)·jωτ/(1 + jωτ), whose loss factor peaks at
  (E_u − E_r)/(2√(E_r E_u)) where ωτ = √(E_r/E_u) (Zener, Elasticity and Anelasticity of
  Metals, 1948; Nashif, Jones and Henderson, Vibration Damping, 1985, Ch. 3);
* :class:`FractionalZener` — the four-parameter fractional-derivative model
  E* = (E_r + E_u (jωτ)^α)/(1 + (jωτ)^α), 0 < α ≤ 1 (Bagley and Torvik, J. Rheol. 30, 133
  (1986); Pritz, J. Sound Vib. 195, 103 (1996)), which fits real elastomers over decades with
  four numbers; α = 1 is the standard linear solid.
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
from .wording import count, number

#: Moduli accepted [Pa]: from a very soft gel to a metal.
MAX_MODULUS_PA = 1e12


def _modulus_value(name: str, value) -> float:
    v = _v.positive_scalar(name, value)
    _v.at_most(name, np.asarray(v), MAX_MODULUS_PA, value, "Pa")
    return v


class ComplexModulus(abc.ABC):
    """Interface: a complex Young's modulus E*(ω) [Pa]."""

    kind: ClassVar[str] = "modulus"

    @abc.abstractmethod
    def _modulus(self, omega: np.ndarray) -> np.ndarray:
        """E*(ω) [Pa] on a validated ω grid [rad/s]."""

    @property
    @abc.abstractmethod
    def static_modulus_pa(self) -> float:
        """E at ω → 0 [Pa] (for static deflection)."""

    @abc.abstractmethod
    def to_dict(self) -> dict:
        """Plain-JSON description."""

    def modulus(self, freq_hz) -> np.ndarray:
        """Complex Young's modulus E*(f) [Pa] at ``freq_hz`` [Hz]; same shape as the input."""
        f = np.asarray(freq_hz, dtype=float)
        flat = _v.frequencies("freq_hz", f.ravel())
        return self._modulus(TWO_PI * flat).reshape(f.shape)

    def storage_and_loss(self, freq_hz):
        """(E′ [Pa], η [-]) at ``freq_hz`` [Hz]."""
        e = self.modulus(freq_hz)
        return e.real, e.imag / e.real

    @property
    def valid_range_hz(self) -> tuple:
        """Frequency range [Hz] where the description rests on data ((0, inf) for a model)."""
        return (0.0, math.inf)


@dataclass(frozen=True)
class ConstantModulus(ComplexModulus):
    """E* = E′(1 + jη), the same at every frequency (hysteretic damping).

    Parameters
    ----------
    storage_pa : float
        E′ [Pa], > 0.
    loss_factor : float
        η [-], ≥ 0.
    source : str
    """

    storage_pa: float
    loss_factor: float = 0.0
    source: str = ""

    kind: ClassVar[str] = "constant"

    def __post_init__(self):
        object.__setattr__(self, "storage_pa", _modulus_value("storage_pa", self.storage_pa))
        eta = _v.nonnegative_scalar("loss_factor", self.loss_factor)
        _v.at_most("loss_factor", np.asarray(eta), _v.MAX_LOSS_FACTOR, self.loss_factor, "", "≥ 0")
        object.__setattr__(self, "loss_factor", eta)

    def _modulus(self, omega):
        return np.full(omega.shape, self.storage_pa * (1.0 + 1j * self.loss_factor))

    @property
    def static_modulus_pa(self) -> float:
        return self.storage_pa

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "storage_pa": self.storage_pa,
            "loss_factor": self.loss_factor,
            "source": self.source,
        }


@dataclass(frozen=True, eq=False)
class TabulatedModulus(ComplexModulus):
    """Measured E′(f) and η(f), e.g. from dynamic mechanical analysis.

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        Frequencies [Hz], strictly increasing, m ≥ 2, at most 10 000 rows.
    storage_pa : array_like, shape (m,)
        E′ [Pa], > 0.
    loss_factor : array_like, shape (m,)
        η [-], ≥ 0.
    source : str
        Where the table comes from.

    Between rows E′ is interpolated log–log and η linearly in log f. Beyond the table both
    are held at the end values (an assumption: the data say nothing there);
    :attr:`valid_range_hz` returns the table's range so that callers can say so.
    """

    freq_hz: np.ndarray
    storage_pa: np.ndarray
    loss_factor: np.ndarray
    source: str = ""

    kind: ClassVar[str] = "tabulated"
    MAX_ROWS: ClassVar[int] = 10_000

    def __post_init__(self):
        f = _v.frequencies("freq_hz", self.freq_hz)
        if f.size < 2 or f.size > self.MAX_ROWS or np.any(np.diff(f) <= 0):
            raise StackValueError(
                "freq_hz", self.freq_hz, f"2 to {self.MAX_ROWS} frequencies in strictly increasing order [Hz]"
            )
        e = _v.positive_array("storage_pa", self.storage_pa)
        eta = _v.nonnegative_array("loss_factor", self.loss_factor)
        for name, arr in (("storage_pa", e), ("loss_factor", eta)):
            if arr.shape != f.shape:
                raise StackValueError(name, count(arr.size, "value"), f"one value per frequency ({f.size})")
        _v.at_most("storage_pa", e, MAX_MODULUS_PA, self.storage_pa, "Pa")
        _v.at_most("loss_factor", eta, _v.MAX_LOSS_FACTOR, self.loss_factor, "", "≥ 0")
        for name, arr in (("freq_hz", f), ("storage_pa", e), ("loss_factor", eta)):
            arr = np.array(arr, dtype=float, copy=True)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def _modulus(self, omega):
        logf = np.log(omega / TWO_PI)
        logf_table = np.log(self.freq_hz)
        storage = np.exp(np.interp(logf, logf_table, np.log(self.storage_pa)))
        eta = np.interp(logf, logf_table, self.loss_factor)
        return storage * (1.0 + 1j * eta)

    @property
    def static_modulus_pa(self) -> float:
        """E′ at the table's lowest frequency [Pa]: the closest the data come to static (an upper bound)."""
        return float(self.storage_pa[0])

    @property
    def valid_range_hz(self) -> tuple:
        return (float(self.freq_hz[0]), float(self.freq_hz[-1]))

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "freq_hz": self.freq_hz.tolist(),
            "storage_pa": self.storage_pa.tolist(),
            "loss_factor": self.loss_factor.tolist(),
            "source": self.source,
        }


def _relaxed_unrelaxed(relaxed, unrelaxed) -> tuple:
    er = _modulus_value("relaxed_modulus_pa", relaxed)
    eu = _modulus_value("unrelaxed_modulus_pa", unrelaxed)
    if eu < er:
        raise StackValueError("unrelaxed_modulus_pa", unrelaxed, f"a modulus ≥ relaxed_modulus_pa={number(er, 6)} Pa")
    return er, eu


@dataclass(frozen=True)
class StandardLinearSolid(ComplexModulus):
    """Zener's three-parameter solid: E* = E_r + (E_u − E_r)·jωτ/(1 + jωτ).

    Parameters
    ----------
    relaxed_modulus_pa : float
        E_r = E*(ω → 0) [Pa].
    unrelaxed_modulus_pa : float
        E_u = E*(ω → ∞) [Pa], ≥ E_r.
    relaxation_time_s : float
        τ [s], > 0.
    source : str
    """

    relaxed_modulus_pa: float
    unrelaxed_modulus_pa: float
    relaxation_time_s: float
    source: str = ""

    kind: ClassVar[str] = "standard_linear_solid"

    def __post_init__(self):
        er, eu = _relaxed_unrelaxed(self.relaxed_modulus_pa, self.unrelaxed_modulus_pa)
        object.__setattr__(self, "relaxed_modulus_pa", er)
        object.__setattr__(self, "unrelaxed_modulus_pa", eu)
        object.__setattr__(self, "relaxation_time_s", _v.positive_scalar("relaxation_time_s", self.relaxation_time_s))

    def _modulus(self, omega):
        x = 1j * omega * self.relaxation_time_s
        return self.relaxed_modulus_pa + (self.unrelaxed_modulus_pa - self.relaxed_modulus_pa) * x / (1.0 + x)

    @property
    def static_modulus_pa(self) -> float:
        return self.relaxed_modulus_pa

    @property
    def peak_loss_factor(self) -> float:
        """η_max = (E_u − E_r)/(2√(E_r E_u)) [-], reached at ωτ = √(E_r/E_u)."""
        er, eu = self.relaxed_modulus_pa, self.unrelaxed_modulus_pa
        return (eu - er) / (2.0 * math.sqrt(er * eu))

    @property
    def peak_loss_frequency_hz(self) -> float:
        """f where η peaks [Hz]: ωτ = √(E_r/E_u)."""
        return math.sqrt(self.relaxed_modulus_pa / self.unrelaxed_modulus_pa) / (TWO_PI * self.relaxation_time_s)

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "relaxed_modulus_pa": self.relaxed_modulus_pa,
            "unrelaxed_modulus_pa": self.unrelaxed_modulus_pa,
            "relaxation_time_s": self.relaxation_time_s,
            "source": self.source,
        }


@dataclass(frozen=True)
class FractionalZener(ComplexModulus):
    """Four-parameter fractional-derivative solid: E* = (E_r + E_u (jωτ)^α)/(1 + (jωτ)^α).

    Parameters
    ----------
    relaxed_modulus_pa : float
        E_r [Pa] (ω → 0).
    unrelaxed_modulus_pa : float
        E_u [Pa] (ω → ∞), ≥ E_r.
    relaxation_time_s : float
        τ [s], > 0.
    order : float
        α, the fractional order, 0 < α ≤ 1 (α = 1: :class:`StandardLinearSolid`).
    source : str

    The loss factor peaks where (ωτ)^α = √(E_r/E_u), at
    η_max = (E_u − E_r) sin(απ/2) / (2√(E_r E_u) + (E_u + E_r) cos(απ/2)) (Pritz 1996; it
    follows from maximising Im E*/Re E* over r = |(jωτ)^α|).
    """

    relaxed_modulus_pa: float
    unrelaxed_modulus_pa: float
    relaxation_time_s: float
    order: float
    source: str = ""

    kind: ClassVar[str] = "fractional_zener"

    def __post_init__(self):
        er, eu = _relaxed_unrelaxed(self.relaxed_modulus_pa, self.unrelaxed_modulus_pa)
        object.__setattr__(self, "relaxed_modulus_pa", er)
        object.__setattr__(self, "unrelaxed_modulus_pa", eu)
        object.__setattr__(self, "relaxation_time_s", _v.positive_scalar("relaxation_time_s", self.relaxation_time_s))
        a = _v.positive_scalar("order", self.order)
        if a > 1.0:
            raise StackValueError("order", self.order, "a fractional order 0 < α ≤ 1")
        object.__setattr__(self, "order", a)

    def _modulus(self, omega):
        x = (1j * omega * self.relaxation_time_s) ** self.order  # principal branch: arg = απ/2
        return (self.relaxed_modulus_pa + self.unrelaxed_modulus_pa * x) / (1.0 + x)

    @property
    def static_modulus_pa(self) -> float:
        return self.relaxed_modulus_pa

    @property
    def peak_loss_factor(self) -> float:
        """η_max [-] (Pritz 1996; see the class docstring)."""
        er, eu, a = self.relaxed_modulus_pa, self.unrelaxed_modulus_pa, self.order
        return (eu - er) * math.sin(a * math.pi / 2) / (2 * math.sqrt(er * eu) + (eu + er) * math.cos(a * math.pi / 2))

    @property
    def peak_loss_frequency_hz(self) -> float:
        """f where η peaks [Hz]: (ωτ)^α = √(E_r/E_u)."""
        x = math.sqrt(self.relaxed_modulus_pa / self.unrelaxed_modulus_pa) ** (1.0 / self.order)
        return x / (TWO_PI * self.relaxation_time_s)

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "relaxed_modulus_pa": self.relaxed_modulus_pa,
            "unrelaxed_modulus_pa": self.unrelaxed_modulus_pa,
            "relaxation_time_s": self.relaxation_time_s,
            "order": self.order,
            "source": self.source,
        }


MODULUS_KINDS = {c.kind: c for c in (ConstantModulus, TabulatedModulus, StandardLinearSolid, FractionalZener)}


def modulus_from_dict(data) -> ComplexModulus:
    """Inverse of ``to_dict`` for every modulus kind."""
    if not isinstance(data, dict) or data.get("kind") not in MODULUS_KINDS:
        raise StackValueError("modulus", data, f"a mapping with 'kind' one of {sorted(MODULUS_KINDS)}")
    cls = MODULUS_KINDS[data["kind"]]
    fields = {k: v for k, v in data.items() if k != "kind"}
    try:
        return cls(**fields)
    except TypeError as exc:
        raise StackValueError("modulus", data, f"the fields of {cls.__name__}: {exc}") from None
