"""The STM head's own mechanical loop: how frame motion reaches the tunnel gap.

The tip and the sample are held by one mechanical loop (the "head") that sits on the
top plate of the isolation stack. Modelled as a single resonance f0 with quality
factor Q, motion X of the frame (the top plate) drives a relative tip–sample
displacement (the gap change) G with

    H(f) = G/X = r² / (1 − r² + j r/Q),    r = f/f0                      (Pohl 1986, [1])

i.e. the response of a base-excited oscillator measured relative to its base. Far
below resonance |H| ≈ (f/f0)² — a stiff head (high f0) rejects low-frequency frame
motion, which is why Oliva et al. ask for an 8 kHz head, ten times the 800 Hz at which
their stack reaches −120 dB. At resonance |H| = Q; far above it |H| → 1 (the tip and
sample no longer move together).

References
----------
.. [1] D. W. Pohl, "Some design criteria in scanning tunneling microscopy",
   IBM J. Res. Dev. 30, 417 (1986).
.. [2] A. I. Oliva et al., Rev. Sci. Instrum. 63, 3326 (1992), discussion of Fig. 6.
"""

from __future__ import annotations

import numpy as np

from . import validation as _v

#: Default head quality factor. A bolted metal/ceramic STM head with piezo tubes rings
#: with Q of order 10–50; Q = 10 is a moderately damped head. Below resonance, where a
#: head is meant to work (r ≤ 0.3), |H| depends on Q only through r²/Q² (< 0.1 % for
#: Q ≥ 10), so the choice matters little for the questions asked here.
DEFAULT_HEAD_Q = 10.0

#: The paper's head requirement: 10× the 800 Hz at which the Fig. 6 stack reaches −120 dB.
PAPER_HEAD_F0_HZ = 8000.0


def head_transfer(freq_hz, f0_hz: float = PAPER_HEAD_F0_HZ, q: float = DEFAULT_HEAD_Q) -> np.ndarray:
    """Complex frame-to-gap transfer H = r²/(1 − r² + j r/Q), r = f/f0 (Pohl 1986).

    Parameters
    ----------
    freq_hz : array_like
        Frequencies [Hz], > 0.
    f0_hz : float
        Head resonance frequency f0 [Hz], > 0.
    q : float
        Head quality factor Q [-], > 0.

    Returns
    -------
    ndarray, complex, same shape as ``freq_hz`` — gap displacement per frame displacement [-].
    """
    f = _v.frequencies("freq_hz", np.ravel(freq_hz)).reshape(np.shape(freq_hz))
    f0 = _v.positive_scalar("f0_hz", f0_hz)
    qq = _v.positive_scalar("q", q)
    r = f / f0
    r2 = r * r
    return r2 / (1.0 - r2 + 1j * r / qq)


def head_transfer_magnitude(freq_hz, f0_hz: float = PAPER_HEAD_F0_HZ, q: float = DEFAULT_HEAD_Q) -> np.ndarray:
    """|H| = r²/√((1 − r²)² + (r/Q)²) [-] (Pohl 1986); see :func:`head_transfer`."""
    return np.abs(head_transfer(freq_hz, f0_hz, q))


def head_transfer_db(freq_hz, f0_hz: float = PAPER_HEAD_F0_HZ, q: float = DEFAULT_HEAD_Q) -> np.ndarray:
    """20·log10|H| [dB]; ≈ 40·log10(f/f0) well below f0."""
    return 20.0 * np.log10(head_transfer_magnitude(freq_hz, f0_hz, q))
