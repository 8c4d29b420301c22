"""Measured tip–sample noise against the noise budget's predicted gap spectrum.

A builder records the noise of the tunnel current (with the feedback off) or of the z
signal and wants to know how much of it the floor explains. :func:`read_gap_noise` takes
that spectrum from a CSV file and converts it to gap motion; :func:`compare_gap_noise`
puts it beside :func:`vis_core.noise_budget`'s predicted gap PSD, with the rms of both over
one stated band.

From current to gap
-------------------
The tunnel current falls exponentially with the gap d, I = I0·exp(−2κ(d − d0)), with
2κ = 2√(2 m_e φ)/ħ for a barrier of height φ (≈ 2.05e10 1/m at φ = 4 eV: an order of
magnitude per ångström; Chen, *Introduction to Scanning Tunneling Microscopy*, 2nd ed.,
OUP 2008, Sec. 1.2). A small gap change δd gives δI = −2κ I0 δd, so the current's PSD
maps to the gap's as S_d = S_I / (2κ I0)². A z-signal PSD [m²/Hz] is taken as gap motion
as it is: below the loop's bandwidth the z feedback follows the gap, and with the loop
off the current says it directly; what lies between is the loop's business.

File layout (UTF-8 text, ``#`` comments)::

    # unit: pA/sqrt(Hz)
    # label: STM head B, feedback off, 1 nA, 2024-05-02
    frequency_Hz, current_asd
    1.0, 12.5
    ...

Units: PSDs ``A^2/Hz``, ``nA^2/Hz``, ``pA^2/Hz``, ``fA^2/Hz``, ``m^2/Hz``, ``nm^2/Hz``,
``pm^2/Hz``, ``fm^2/Hz``; amplitude spectral densities the same over ``sqrt(Hz)``
(``pA/sqrt(Hz)``, ``fm/rtHz``, ``pm/√Hz``). From ``# unit:``, the second column's name
(``current_psd_A^2/Hz``) or the caller. Reading is atomic and bounded, with line and
column on every refusal, exactly as :mod:`vis_core.spectrum_file`, whose checks it shares.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass, field

import numpy as np

from . import validation as _v
from .budget import NoiseBudget, band_rms
from .errors import DataFileError, StackValueError
from .spectrum_file import (
    _NUMBER,
    DEFAULT_MAX_BYTES,
    _decode,
    _detect_delimiter,
    _inert,
    _parse_number,
    _split,
    data_lines,
)
from .wording import number

#: ħ [J·s] and the electron mass [kg] (CODATA 2018, exact ħ from the SI definition of h).
HBAR = 1.054571817e-34
ELECTRON_MASS = 9.1093837015e-31
ELECTRON_VOLT = 1.602176634e-19

_PREFIX = {"": 1.0, "m": 1e-3, "u": 1e-6, "n": 1e-9, "p": 1e-12, "f": 1e-15}
#: unit → (quantity, scale of the PSD to SI [A²/Hz or m²/Hz])
_UNITS: dict[str, tuple[str, float]] = {}
for _p, _s in _PREFIX.items():
    for _base, _q in (("a", "current"), ("m", "displacement")):
        if _p == "m" and _base == "m":
            continue  # "mm" is not a noise unit here; "m" alone is metres
        _UNITS[f"{_p}{_base}^2/hz"] = (_q, _s * _s)
        for root in ("sqrt(hz)", "rthz", "hz^0.5", "hz^(1/2)", "√hz"):
            _UNITS[f"{_p}{_base}/{root}"] = (_q, _s * _s)  # ASD: squared when read
del _p, _s, _base, _q, root


def decay_constant_from_barrier(barrier_ev: float) -> float:
    """2κ = 2√(2 m_e φ)/ħ [1/m] of a tunnel barrier of height φ [eV] (≈ 2.05e10 at 4 eV)."""
    phi = _v.positive_scalar("barrier_ev", barrier_ev)
    if phi > 100:
        raise StackValueError("barrier_ev", barrier_ev, "a barrier height in eV, > 0 and ≤ 100 (metals: 3–5 eV)")
    return float(2.0 * np.sqrt(2.0 * ELECTRON_MASS * phi * ELECTRON_VOLT) / HBAR)


def _unit(text: str):
    u = unicodedata.normalize("NFKC", text).strip().lower()
    u = u.replace("µ", "u").replace("μ", "u").replace("²", "^2").replace("**", "^").replace(" ", "")
    u = re.sub(r"(?<=[a-z)])2(?=/)", "^2", u)  # A2/Hz → a^2/hz
    u = u.replace("(", "").replace(")", "") if u.count("(") == 1 and u.startswith("(") else u
    return _UNITS.get(u), u


@dataclass(frozen=True, eq=False)
class MeasuredGapNoise:
    """A measured tip–sample noise spectrum converted to gap motion.

    Attributes
    ----------
    freq_hz : ndarray, shape (m,)
        Frequencies [Hz], strictly increasing, > 0.
    gap_psd : ndarray, shape (m,)
        One-sided PSD of the gap [m²/Hz].
    quantity : str
        "current" or "displacement": what the file measured.
    raw_psd : ndarray, shape (m,)
        The file's PSD in SI [A²/Hz or m²/Hz] (squared if the file gave an ASD).
    conversion : str
        How raw_psd became gap_psd (plain text).
    label, source : str
    notes : tuple of str
    lines : ndarray of int, shape (m,)
    """

    freq_hz: np.ndarray
    gap_psd: np.ndarray
    quantity: str
    raw_psd: np.ndarray
    conversion: str
    label: str = "measured gap noise"
    source: str = ""
    notes: tuple = field(default=())
    lines: np.ndarray | None = None

    def rms(self, band_hz=None) -> float:
        """Gap rms [m] over ``band_hz`` (default the whole file), the budget's integration rule."""
        return float(band_rms(self.freq_hz, self.gap_psd, band_hz))


def _meta_comment(body: str, meta: dict, lineno: int) -> None:
    """``# unit: …`` and ``# label: …`` in a comment line (several may share a line, split by ';')."""
    for part in body.split(";"):
        key, sep, value = part.partition(":")
        key = key.strip().lower()
        if sep and key in ("unit", "units"):
            if "unit" in meta and meta["unit"][1] != "caller" and _unit(meta["unit"][0])[1] != _unit(value)[1]:
                raise DataFileError(f"unit given twice: {meta['unit'][0]!r} and {_inert(value)[:40]!r}", line=lineno)
            meta.setdefault("unit", (value.strip(), f"line {lineno}"))
        elif sep and key == "label":
            meta.setdefault("label", (_inert(value.strip()), f"line {lineno}"))


def read_gap_noise(
    data,
    *,
    unit: str | None = None,
    setpoint_current_a: float | None = None,
    decay_constant_per_m: float | None = None,
    label: str | None = None,
    max_bytes: int = DEFAULT_MAX_BYTES,
    source: str = "uploaded file",
) -> MeasuredGapNoise:
    """Read a tunnel-current or z-signal noise spectrum and convert it to gap motion.

    Parameters
    ----------
    data : bytes or str
        The file (layout in the module docstring).
    unit : str, optional
        Unit of the values (``"pA/sqrt(Hz)"``, ``"A^2/Hz"``, ``"fm/rtHz"``, ``"m^2/Hz"``);
        default from the file.
    setpoint_current_a : float, optional
        The set-point current I0 [A]; needed for a current spectrum.
    decay_constant_per_m : float, optional
        2κ [1/m], the current's decay constant (d ln I/dd); needed for a current spectrum
        (:func:`decay_constant_from_barrier` gives it from a barrier height).
    label, max_bytes, source
        As :func:`vis_core.spectrum_file.read_floor_spectrum`.

    Raises
    ------
    DataFileError
        For a broken file (with line and column), an unknown or missing unit.
    StackValueError
        For a current spectrum without set-point or decay constant, or bad arguments.
    """
    if isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes < 1:
        raise StackValueError("max_bytes", max_bytes, "an integer ≥ 1 [bytes]")
    if unit is not None and not isinstance(unit, str):
        raise StackValueError("unit", unit, "a unit string such as 'pA/sqrt(Hz)' or 'm^2/Hz'")
    text = _decode(data, max_bytes)
    notes: list[str] = []
    meta: dict[str, tuple[str, str]] = {}
    if unit is not None:
        meta["unit"] = (unit, "caller")
    freqs: list[float] = []
    values: list[float] = []
    lines: list[int] = []
    delimiter: str | None = ""
    value_col = "value"
    header = False
    for lineno, line in data_lines(text, notes, lambda body, at: _meta_comment(body, meta, at)):
        if delimiter == "":
            delimiter = _detect_delimiter(line)
        cells = _split(line, delimiter)
        if not header and not freqs and not _NUMBER.fullmatch(cells[0]):
            header = True
            if len(cells) != 2:
                raise DataFileError(f"expected 2 columns (frequency, noise), the header has {len(cells)}", line=lineno)
            fname = cells[0].lower()
            if "hz" not in fname and "freq" not in fname:
                raise DataFileError(
                    "the first column must be the frequency in Hz", line=lineno, column=_inert(cells[0])[:60]
                )
            if "khz" in fname:
                raise DataFileError(
                    "frequency must be given in Hz (not kHz)", line=lineno, column=_inert(cells[0])[:60]
                )
            value_col = _inert(cells[1])[:60] or "value"
            for token in re.split(r"[ _\[\]]+", cells[1]):
                if token and _unit(token)[0] is not None:
                    meta.setdefault("unit", (token, "column name"))
            continue
        if len(cells) != 2:
            raise DataFileError(f"expected 2 values (frequency, noise), found {len(cells)}", line=lineno)
        f = _parse_number(cells[0], lineno, "frequency")
        x = _parse_number(cells[1], lineno, value_col)
        if f <= 0:
            raise DataFileError(f"frequency must be > 0 Hz, found {cells[0][:40]}", line=lineno, column="frequency")
        if freqs and f <= freqs[-1]:
            raise DataFileError(
                f"frequencies must increase strictly: {cells[0][:40]} Hz follows {number(freqs[-1], 6)} Hz",
                line=lineno,
                column="frequency",
            )
        if x < 0:
            raise DataFileError(f"a noise spectrum must be ≥ 0, found {cells[1][:40]}", line=lineno, column=value_col)
        freqs.append(f)
        values.append(x)
        lines.append(lineno)
    if not freqs:
        raise DataFileError("no data rows: expected lines 'frequency, noise'")
    if len(freqs) < 2:
        raise DataFileError("only one data row: a spectrum needs at least 2 frequencies", line=lines[0])
    if "unit" not in meta:
        raise DataFileError(
            "unit of the values not given: add '# unit: pA/sqrt(Hz)' (or A^2/Hz, fm/rtHz, m^2/Hz) or pass unit=",
            column=value_col,
        )
    unit_text, origin = meta["unit"]
    found, _ = _unit(unit_text)
    if found is None:
        raise DataFileError(
            f"unknown unit {_inert(unit_text)[:40]!r} ({origin}): expected a current or gap PSD "
            "(A^2/Hz, m^2/Hz, with n/p/f prefixes) or ASD (pA/sqrt(Hz), fm/rtHz)",
            column=value_col,
        )
    quantity, scale = found
    vals = np.asarray(values)
    is_asd = "^2" not in _unit(unit_text)[1]
    raw = (vals * vals if is_asd else vals) * scale
    freq = np.asarray(freqs)
    if quantity == "current":
        if setpoint_current_a is None or decay_constant_per_m is None:
            raise StackValueError(
                "setpoint_current_a/decay_constant_per_m",
                (setpoint_current_a, decay_constant_per_m),
                "both, for a current spectrum: the set-point I0 [A] and 2κ [1/m] "
                "(e.g. decay_constant_from_barrier(4.0) = 2.05e10)",
            )
        i0 = _v.positive_scalar("setpoint_current_a", setpoint_current_a)
        two_kappa = _v.positive_scalar("decay_constant_per_m", decay_constant_per_m)
        gap = raw / (two_kappa * i0) ** 2
        conversion = f"S_gap = S_I/(2κ I0)², I0 = {number(i0, 6)} A, 2κ = {number(two_kappa, 6)} 1/m"
    else:
        gap = raw
        conversion = "z signal taken as gap motion"
    if not np.all(np.isfinite(gap)):
        i = int(np.argmax(~np.isfinite(gap)))
        raise DataFileError("value out of range once converted to a gap PSD [m²/Hz]", line=lines[i], column=value_col)
    return MeasuredGapNoise(
        freq_hz=freq,
        gap_psd=gap,
        quantity=quantity,
        raw_psd=raw,
        conversion=conversion,
        label=_inert(label if label is not None else meta.get("label", ("measured gap noise", ""))[0]),
        source=_inert(f"{source}: {quantity} {'ASD' if is_asd else 'PSD'} in {unit_text}"),
        notes=tuple(notes),
        lines=np.asarray(lines),
    )


@dataclass(frozen=True, eq=False)
class GapNoiseComparison:
    """Measured and predicted gap noise side by side.

    Attributes
    ----------
    freq_hz : ndarray, shape (m,)
        The measurement's frequencies [Hz].
    measured_psd : ndarray, shape (m,)
        Measured gap PSD [m²/Hz].
    predicted_psd : ndarray, shape (m,)
        The budget's gap PSD at the same frequencies [m²/Hz] (log–log interpolation of its
        own, mode-resolved grid; 0 outside it).
    band_hz : tuple of float
        The band of both rms values [Hz].
    measured_rms, predicted_rms : float
        Gap rms over ``band_hz`` [m]: the measurement on its own lines, the prediction on the
        budget's grid (which resolves every resonance).
    ratio_db : float
        20·log10(measured/predicted): how far the measurement lies above the floor's share.
    predicted_freq_hz, predicted_curve_psd : ndarray
        The budget's own grid and gap PSD, for the overlay.
    """

    freq_hz: np.ndarray
    measured_psd: np.ndarray
    predicted_psd: np.ndarray
    band_hz: tuple
    measured_rms: float
    predicted_rms: float
    ratio_db: float
    predicted_freq_hz: np.ndarray
    predicted_curve_psd: np.ndarray


def compare_gap_noise(measured: MeasuredGapNoise, budget: NoiseBudget, band_hz=None) -> GapNoiseComparison:
    """The measured gap noise beside the budget's prediction, with the rms of both over one band.

    ``band_hz`` = (low, high) [Hz]; default the overlap of the measurement's and the
    budget's frequency ranges.
    """
    if not isinstance(measured, MeasuredGapNoise):
        raise StackValueError("measured", measured, "a vis_core.MeasuredGapNoise (see read_gap_noise)")
    if not isinstance(budget, NoiseBudget):
        raise StackValueError("budget", budget, "a vis_core.NoiseBudget (see noise_budget)")
    fb, sb = budget.freq_hz, budget.gap_psd
    lo = max(measured.freq_hz[0], fb[0])
    hi = min(measured.freq_hz[-1], fb[-1])
    if band_hz is None:
        if not hi > lo:
            raise StackValueError(
                "budget",
                f"{number(fb[0], 6)}–{number(fb[-1], 6)} Hz",
                f"a budget whose grid overlaps the measurement's {number(measured.freq_hz[0], 6)}–{number(measured.freq_hz[-1], 6)} Hz",
            )
        band = (float(lo), float(hi))
    else:
        try:
            b_lo, b_hi = band_hz
        except (TypeError, ValueError):
            raise StackValueError("band_hz", band_hz, "(low, high) [Hz]") from None
        b_lo, b_hi = _v.positive_scalar("band_hz", b_lo), _v.positive_scalar("band_hz", b_hi)
        if not (lo <= b_lo < b_hi <= hi):
            raise StackValueError(
                "band_hz", band_hz, f"low < high within the common range {number(lo, 6)}–{number(hi, 6)} Hz"
            )
        band = (b_lo, b_hi)
    f = measured.freq_hz
    inside = (f >= fb[0]) & (f <= fb[-1])
    pred = np.zeros(f.size)
    positive = sb > 0
    with np.errstate(divide="ignore"):
        logs = np.where(positive, np.log(np.where(positive, sb, 1.0)), -np.inf)
    pred[inside] = np.exp(np.interp(np.log(f[inside]), np.log(fb), logs))
    m_rms = float(band_rms(f, measured.gap_psd, band))
    p_rms = float(band_rms(fb, sb, band))
    with np.errstate(divide="ignore"):
        ratio = float(20.0 * np.log10(m_rms / p_rms)) if p_rms > 0 else float("inf")
    return GapNoiseComparison(
        freq_hz=f,
        measured_psd=measured.gap_psd,
        predicted_psd=pred,
        band_hz=band,
        measured_rms=m_rms,
        predicted_rms=p_rms,
        ratio_db=ratio,
        predicted_freq_hz=fb,
        predicted_curve_psd=sb,
    )
