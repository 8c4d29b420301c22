"""The paper's design question (Oliva et al. 1992, Sec. III and Fig. 6).

A 1 µm floor perturbation and a 1 pm target at the tunnel junction require the stack
to reach −120 dB. Above which frequency does the response stay below that, and what
STM head resonance follows (the paper's 10× rule: 800 Hz → 8 kHz in Fig. 6)?
"""

from __future__ import annotations

import numpy as np
from scipy import optimize

from . import validation as _v
from .constants import MAX_FREQUENCY_HZ
from .errors import StackValueError
from .stack import Stack
from .transmissibility import _check_stack, frequency_response, stage_index
from .wording import number

#: Sampling density of the search for the last crossing [points per decade]; the
#: natural frequencies are added to the grid, so a resonance is never stepped over.
_POINTS_PER_DECADE = 400


def required_attenuation_db(floor_amplitude_m=1e-6, target_amplitude_m=1e-12) -> float:
    """Attenuation [dB] that takes a floor amplitude [m] to a target amplitude [m].

    20·log10(target/floor): −120 dB for the paper's 1 µm floor and 1 pm junction.
    """
    floor = _v.positive_scalar("floor_amplitude_m", floor_amplitude_m)
    target = _v.positive_scalar("target_amplitude_m", target_amplitude_m)
    return float(20.0 * np.log10(target / floor))


def _db(stack: Stack, f, stage: int) -> np.ndarray:
    return frequency_response(stack, np.atleast_1d(f), stage).magnitude_db[0]


def isolation_frequency(stack: Stack, target_db=-120.0, stage=-1) -> float:
    """Frequency [Hz] above which the stage's response never again rises above ``target_db``.

    Parameters
    ----------
    stack : Stack
    target_db : float
        Target transmissibility [dB], < 0 (−120 dB: 1 µm floor → 1 pm junction).
    stage : int
        0-based stage, −1 = top (the tunnel junction).

    Returns
    -------
    float
        The last frequency [Hz] where 20·log10|X/Y0| = target_db. Above the highest
        natural frequency the response falls monotonically (−20n dB/decade viscous,
        −40n undamped), so the last crossing is found on a grid that extends past it
        and is refined with Brent's method (relative tolerance 1e-12).

    Examples
    --------
    The paper's Fig. 6 stack reaches −120 dB at "800 Hz":

    >>> import vis_core as vc
    >>> round(vc.isolation_frequency(vc.Stack([0.026] * 5 + [0.636], 81200, 3.5), -120.0), 1)
    785.9
    """
    stack = _check_stack(stack)
    target = _v.finite_scalar("target_db", target_db)
    if target >= 0:
        raise StackValueError("target_db", target_db, "a target below 0 dB (the response is 0 dB at low frequency)")
    idx = stage_index(stack, stage)
    from .modes import damped_modes, natural_frequencies

    fn = natural_frequencies(stack)
    extra = np.concatenate([fn, damped_modes(stack).damped_frequencies_hz])
    extra = extra[extra > 0]
    lo = fn[0] / 100.0
    hi = fn[-1] * 10.0
    while _db(stack, hi, idx)[0] >= target:
        hi *= 10.0
        if hi > MAX_FREQUENCY_HZ:
            raise StackValueError(
                "target_db", target_db, f"a target this stack reaches below {number(MAX_FREQUENCY_HZ, 6)} Hz"
            )
    points = int(np.ceil(np.log10(hi / lo) * _POINTS_PER_DECADE)) + 1
    grid = np.unique(np.concatenate([np.logspace(np.log10(lo), np.log10(hi), points), extra]))
    db = _db(stack, grid, idx)
    above = np.nonzero(db >= target)[0]
    if above.size == 0:
        return float(lo)
    j = above[-1]
    f_a, f_b = grid[j], grid[j + 1]

    def g(logf):
        return _db(stack, np.exp(logf), idx)[0] - target

    return float(np.exp(optimize.brentq(g, np.log(f_a), np.log(f_b), xtol=1e-14, rtol=1e-13)))


def head_resonance_requirement(stack: Stack, target_db=-120.0, factor=10.0) -> float:
    """STM head resonance [Hz] the paper asks for: ``factor`` × the isolation frequency.

    Oliva et al. 1992: −120 dB reached at 800 Hz in Fig. 6, "then, the resonant
    mechanical frequency of the STM needs to be 8 kHz" (factor 10).
    """
    fac = _v.positive_scalar("factor", factor)
    return fac * isolation_frequency(stack, target_db)
