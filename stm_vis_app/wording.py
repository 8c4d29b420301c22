"""Every number and sentence the page builds, for a person to read, in every case.

The odd cases have words of their own instead of symbols: an undamped peak is *unbounded*
(C = 0 and η = 0: the model's gain at a natural frequency is infinite), a target the stack never
reaches is *not reached*, a head requirement of 0 Hz means *any head resonance will do*, one of
∞ Hz means *no head resonance is high enough*. Nothing here prints "inf", "nan" or "any" into a
sentence. Pure (no UI imports): tests/app/test_wording.py reads every case.
"""

from __future__ import annotations

import math

from vis_core.wording import MINUS, byte_count, count, data_size, exact, in_units, number, size_and_limit, written  # noqa: F401 - the one number rule, re-exported

#: The units the page writes frequencies [Hz] and lengths [m] in ((name, scale), largest first).
FREQUENCY_UNITS = (("MHz", 1e6), ("kHz", 1e3), ("Hz", 1.0))
#: A static sag: a rubber pad's compression, from a fraction of a µm to a crushed metre-high pad.
SAG_UNITS = (("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("µm", 1e-6))
#: A displacement of the noise budget: a floor's µm down to a gap's fm (an undamped gap: metres).
DISPLACEMENT_UNITS = (("m", 1.0), ("mm", 1e-3), ("µm", 1e-6), ("nm", 1e-9), ("pm", 1e-12), ("fm", 1e-15))


def plain(x: float) -> str:
    """``x`` as Python's shortest ``:g`` (6 digits), its exponent written ×10ⁿ (1e+07 -> 1×10⁷)."""
    if not math.isfinite(x):
        return "—"
    return written(f"{x:g}")


def hz(x: float, digits: int = 3) -> str:
    """A finite frequency [Hz] as '63 Hz' / '9.25 kHz' / '1.2 MHz' (999.96 Hz is '1 kHz', never
    '1000 Hz'); '—' for anything else (callers that can meet 0, ∞ or NaN say what those mean: see
    the functions below)."""
    return in_units(x, FREQUENCY_UNITS, digits)


def db(x: float, digits: int = 1) -> str:
    """A gain in dB with its sign ('+34.2 dB', '−120 dB'); one that rounds to zero is '0 dB' (a
    person writes no sign on nothing: '+0.0 dB' and '−0.0 dB' both meant it); '—' for NaN or ∞."""
    if not math.isfinite(x):
        return "—"
    text = f"{x:+.{digits}f}"
    if float(text) == 0:
        return "0 dB"
    return f"{text} dB".replace("-", MINUS)


def target_label(target_db: float) -> str:
    """'−120 dB' (the target as written in labels)."""
    return f"{plain(target_db)} dB"


# ----------------------------------------------------------------------------------------------
# Key numbers
# ----------------------------------------------------------------------------------------------

def main_peak_frequency(f_hz: float) -> str:
    return hz(f_hz) if math.isfinite(f_hz) else "none above 0 dB"


def main_peak_gain(gain_db: float, f_hz: float) -> str:
    """The main peak's gain. Undamped (C = 0 and η = 0) the model's gain at a natural frequency
    is infinite: the word says so instead of a number the grid happened to hit."""
    if gain_db == math.inf:
        return "unbounded (undamped)"
    if not math.isfinite(f_hz) or not math.isfinite(gain_db):
        return "none above 0 dB"
    return db(gain_db)


def isolation(f_hz: float) -> str:
    return hz(f_hz) if math.isfinite(f_hz) and f_hz > 0 else "not reached"


def head_rule(f_hz: float) -> str:
    return hz(f_hz) if math.isfinite(f_hz) and f_hz > 0 else "— (target not reached)"


def off_plot(f_hz: float, freq_range: tuple[float, float]) -> str:
    """'' when ``f_hz`` is on the plotted range, else where it lies ('beyond the plot's 1 kHz')."""
    lo, hi = freq_range
    if not math.isfinite(f_hz) or lo <= f_hz <= hi:
        return ""
    return f"above the plot's {hz(hi)}" if f_hz > hi else f"below the plot's {hz(lo)}"


def extended_range(freq_range: tuple[float, float], *frequencies: float) -> tuple[float, float]:
    """The smallest range of whole decades (×2 room) holding ``freq_range`` and ``frequencies``."""
    lo, hi = freq_range
    finite = [f for f in frequencies if math.isfinite(f) and f > 0]
    if finite:
        lo = min(lo, 10.0 ** math.floor(math.log10(min(finite) / 2)))
        hi = max(hi, 10.0 ** math.ceil(math.log10(max(finite) * 2)))
    return (lo, hi)


# ----------------------------------------------------------------------------------------------
# Head resonance: the 10× rule and the budget's requirement
# ----------------------------------------------------------------------------------------------

def head_f0_needed(f0_min_hz: float) -> str:
    """The lowest head resonance that keeps the gap under the target, in words for 0 and ∞."""
    if f0_min_hz == 0:
        return "any head resonance"
    if f0_min_hz == math.inf:
        return "no head resonance is high enough"
    return hz(f0_min_hz)


def fig6_rule_sentence(*, target_pm: float, head_q: float, f0_min_hz: float) -> str:
    """What the paper's 10× rule (8 kHz for its Fig. 6 stack) is worth for one floor sinusoid
    (1 µm at 800 Hz), given the lowest head f0 that keeps the gap under ``target_pm``."""
    head = "With the head model H = r²/(1 − r² + jr/Q) (Pohl 1986)"
    target = f"{plain(target_pm)} pm"
    if f0_min_hz == 0:
        return (f"{head} and Q = {plain(head_q)}, the Fig. 6 stack alone keeps the gap under {target} for this "
                f"sinusoid whatever the head's resonance, even one at 800 Hz: for this target the 10× rule is "
                f"not needed. A broadband floor (above) is harder.")
    if f0_min_hz == math.inf or not math.isfinite(f0_min_hz):
        return (f"{head} and Q = {plain(head_q)}, no head resonance keeps the gap of the Fig. 6 stack under {target} "
                f"for this sinusoid: the 10× rule's 8 kHz is not enough, nor is any higher head.")
    ratio = 8000.0 / f0_min_hz
    if ratio >= 1:
        verdict = f"so for a single sinusoid the rule asks {number(ratio)}× more than needed"
    else:
        verdict = f"so for a single sinusoid the rule's 8 kHz is {number(1 / ratio)}× too low"
    return (f"{head} and Q = {plain(head_q)}, the Fig. 6 stack keeps the gap under {target} with any head resonance "
            f"above {hz(f0_min_hz)}, {verdict}. A broadband floor (above) is harder.")


def two_head_figures(*, rule_hz: float, target_db: float, floor_f0_hz: float, floor_label: str, target_pm: float,
                     head_q: float) -> str:
    """The key strip's 10× rule and the budget's lowest head f0, side by side in one sentence each."""
    rule = (f"The key strip's “head resonance needed (10×)”, {hz(rule_hz)}, is the paper's rule of thumb: ten "
            f"times the frequency where the stack reaches {target_label(target_db)}."
            if math.isfinite(rule_hz) and rule_hz > 0 else
            f"The key strip's “head resonance needed (10×)” is not defined: the stack does not reach "
            f"{target_label(target_db)}.")
    if floor_f0_hz == 0:
        need = f"any head resonance keeps the gap under {plain(target_pm)} pm"
    elif not math.isfinite(floor_f0_hz):
        need = f"no head resonance keeps the gap under {plain(target_pm)} pm"
    else:
        need = f"the head must resonate above {hz(floor_f0_hz)} to keep the gap under {plain(target_pm)} pm"
    budget = (f"The budget's “lowest head f0” asks the same question of the whole floor spectrum: on {floor_label}, "
              f"with Q = {plain(head_q)}, {need}.")
    return f"{rule} {budget}"


# ----------------------------------------------------------------------------------------------
# Static sag
# ----------------------------------------------------------------------------------------------

def length(x_m: float, digits: int = 3) -> str:
    """A length [m] as '92.5 µm' / '1.23 mm' / '4.5 cm' / '981 m' (9.9996 mm is '1 cm', never
    '10 mm'; 0.9995 m '1 m')."""
    if x_m == 0:
        return "0 m"
    return in_units(x_m, SAG_UNITS, digits)


def displacement(x_m: float, digits: int = 3) -> str:
    """A displacement [m] as '2.78 m' / '253 mm' / '0.42 pm' (0.9995 m is '1 m', never '1000 mm')."""
    return in_units(x_m, DISPLACEMENT_UNITS, digits)


def percent(x: float) -> str:
    """A fraction as a percentage with at most 3 digits ('7.1 %', '150 %')."""
    return f"{number(100 * x, 3 if x < 10 else 4)} %"


def sag_sentence(*, n: int, load_n: float, deflection_m: float, total_m: float) -> str:
    """What the static load does to the stack, in one sentence."""
    bottom = "the only element" if n == 1 else "element 1 (on the floor)"
    top = "its plate sits" if n == 1 else "the top plate sits"
    return (f"Under the weight above it, {bottom} carries {number(load_n)} N and is compressed by "
            f"{length(deflection_m)}; {top} {length(total_m)} lower than on unloaded rubber.")


def strain_verdict(*, worst_strain: float, worst_element: int, limit: float, n: int, beyond: int = 1) -> str:
    """'' when every element stays inside the linear range, else what is wrong and what to do
    (``beyond``: how many of the n elements are past the limit)."""
    if worst_strain <= limit:
        return ""
    which = "The rubber" if n == 1 else f"Element {worst_element}"
    if n > 1 and beyond > 1:
        every = "All" if beyond == n else f"{beyond} of the"
        which = f"{every} {n} elements are beyond the {percent(limit)} linear range; element {worst_element}"
    if worst_strain >= 1:
        how = "by more than its whole height: the static load would crush it"
    elif n > 1 and beyond > 1:
        how = f"by {percent(worst_strain)} of its height"
    else:
        how = f"by {percent(worst_strain)} of its height, beyond the {percent(limit)} linear range of rubber pads"
    return (f"{which} is compressed {how}. Beyond the linear range K is no longer constant (the rubber "
            f"stiffens), so the curves above, which assume a constant K, do not hold. Use a stiffer or taller "
            f"rubber, or lighter plates.")


#: vis_core's ASCII names of fitted constants (K2, C, eta3: keys of its records, its CLI's CSV and
#: JSON) -> how the page writes the symbol.
_SYMBOLS = {"eta": "η"}


def fit_parameter(name: str) -> str:
    """A fitted constant's name as the page writes it: 'eta3' -> 'η3', 'eta' -> 'η', 'K2' stays."""
    for ascii_, symbol in _SYMBOLS.items():
        rest = name[len(ascii_):]
        if name.startswith(ascii_) and (rest == "" or rest.isdigit()):
            return symbol + rest
    return name
