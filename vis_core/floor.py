"""Floor vibration: generic criteria, spectra and the conversions between them.

The generic vibration criteria (VC curves) of Ungar and Gordon, adopted by the IEST
(IEST-RP-CC012), give a floor's allowed vibration as the rms *velocity* in each
one-third-octave band. This module holds those criteria as data with their sources
(:data:`CRITERIA_TABLE`), turns a criterion or a measured spectrum into the one-sided
displacement power spectral density S_x(f) [m²/Hz] that the noise budget
(:mod:`vis_core.budget`) propagates through the stack and the STM head, and gives a
measured floor's one-third-octave band rms (:func:`third_octave_bands`), the bars that are
drawn over the criterion curves.

Relations used (f the frequency [Hz], ω = 2πf):

* One-third-octave band around a centre f_c: f_1 = f_c·2^(−1/6), f_2 = f_c·2^(1/6),
  bandwidth B = (2^(1/6) − 2^(−1/6))·f_c ≈ 0.2316·f_c. For a spectrum smooth over a band,
  band rms² = ∫_{f_1}^{f_2} S df ≈ S(f_c)·B  (docs/MODEL.md, "Floors").
* Derivatives of a sinusoid: v = jω x, a = jω v, so PSDs scale by ω² per derivative:
  S_v = ω² S_x, S_a = ω² S_v = ω⁴ S_x; amplitudes (rms, peak) scale by ω.

Criterion forms
---------------
Each criterion is a piecewise curve of one-third-octave band rms over its band, each piece
holding displacement, velocity or acceleration constant:

* VC-A … VC-G (default): flat in velocity from 1 to 80 Hz, the form of Amick et al. (2005)
  and IEST-RP-CC012.2 [2, 3].
* VC-A and VC-B in their original form (``"VC-A-Gordon1991"``, ``"VC-B-Gordon1991"``) [1]:
  flat in velocity from 8 to 80 Hz and constant acceleration below 8 Hz, like the ISO curves
  (VC-A's 50 µm/s is half the ISO operating-theatre level). They allow more motion below
  8 Hz than the flat forms (8× the velocity at 1 Hz).
* ISO 2631-2 (1989) workshop and office curves [4], as drawn on the VC charts: constant
  acceleration from 1 to 8 Hz, flat velocity (800 and 400 µm/s) from 8 to 80 Hz. (They were
  taken flat in velocity before, which understated the floor below 8 Hz.)
* NIST-A [5]: 25 nm rms displacement from 1 to 20 Hz, 3.1 µm/s rms velocity from 20 to
  100 Hz, per one-third-octave band.

Outside the band where a criterion is defined
---------------------------------------------
A criterion says nothing outside its band. :func:`criterion_spectrum` lets the caller choose
(``outside=``):

* ``"constant_velocity"`` (default): keep the band rms velocity of the band's end beyond
  it. Above 80 Hz real floors usually fall faster than this, so the default is
  *conservative* (it overstates the floor where the stack and the head matter most, which
  is the safe side for an isolation design).
* ``"zero"``: no floor motion outside the band (optimistic: what the criterion literally
  guarantees nothing about).
* ``"error"``: refuse frequencies outside the defined band.

Either way a spectrum records its ``valid_band_hz`` and the budget quotes floor rms over it.

References
----------
.. [1] C. G. Gordon, "Generic criteria for vibration-sensitive equipment",
   Proc. SPIE 1619, 71 (1991); E. E. Ungar, D. H. Sturz and H. Amick, "Vibration control
   design of high technology facilities", Sound and Vibration 24(7), 20 (1990).
.. [2] H. Amick, M. Gendreau, T. Busch and C. G. Gordon, "Evolving criteria for research
   facilities: vibration", Proc. SPIE 5933, 59330M (2005).
.. [3] IEST-RP-CC012.2, "Considerations in cleanroom design" (2007): VC-A … VC-G, VC-F and
   VC-G added.
.. [4] ISO 2631-2:1989, "Evaluation of human exposure to whole-body vibration — Part 2:
   Continuous and shock-induced vibrations in buildings (1 to 80 Hz)"; workshop and office
   are 8× and 4× the base curve (≈ 100 µm/s above 8 Hz), as on the charts of [1].
.. [5] A. Soueid, H. Amick and T. Zsirai, "Addressing the environmental challenges of the
   NIST Advanced Measurement Laboratory", Proc. SPIE 5933 (2005): "vibration to be
   controlled to amplitudes no greater than 25 nm rms displacement and 3.1 µm/s".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import validation as _v
from ._integration import segment_integrals
from .constants import TWO_PI
from .errors import StackValueError
from .wording import count, number

#: One-third-octave bandwidth as a fraction of the centre frequency,
#: B/f_c = 2^(1/6) − 2^(−1/6) = 0.23156 (often rounded to 0.2316).
THIRD_OCTAVE_BANDWIDTH_RATIO = 2.0 ** (1.0 / 6.0) - 2.0 ** (-1.0 / 6.0)

#: Derivative order of each kinematic quantity (displacement → velocity → acceleration).
QUANTITY_ORDER = {"displacement": 0, "velocity": 1, "acceleration": 2}

#: SI unit of each quantity's band rms.
QUANTITY_UNIT = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}


@dataclass(frozen=True)
class CriterionSegment:
    """One piece of a criterion curve: a constant one-third-octave band rms of one quantity.

    Attributes
    ----------
    from_hz, to_hz : float
        Frequency range [Hz] of the piece (band centres).
    quantity : {"displacement", "velocity", "acceleration"}
        What is held constant.
    rms : float
        Its one-third-octave band rms in SI units ([m], [m/s] or [m/s²]).
    """

    from_hz: float
    to_hz: float
    quantity: str
    rms: float

    def velocity_rms(self, freq_hz: np.ndarray) -> np.ndarray:
        """Band rms velocity [m/s] this piece allows at ``freq_hz`` (v = ω x, a = ω v)."""
        return self.rms * (TWO_PI * np.asarray(freq_hz, dtype=float)) ** (1 - QUANTITY_ORDER[self.quantity])


@dataclass(frozen=True)
class VibrationCriterion:
    """A floor criterion: allowed one-third-octave band rms over a band, piece by piece.

    Attributes
    ----------
    name : str
        Short name, e.g. ``"VC-C"`` or ``"VC-A-Gordon1991"``.
    velocity_rms : float
        The criterion's headline band rms velocity [m/s]: that of its constant-velocity
        piece (e.g. 12.5e-6 for VC-C, 3.1e-6 for NIST-A).
    band_hz : tuple of float
        (low, high) [Hz] where the criterion is defined.
    description : str
        What the class is meant for.
    source : str
        Where the numbers come from.
    segments : tuple of CriterionSegment
        The pieces, in increasing frequency, covering ``band_hz``.
    form : str
        Which published form this is (e.g. "Amick et al. 2005 (IEST-RP-CC012.2)").
    default_form : bool
        True for the form a bare name means when several forms exist.
    checked : str
        What of it has been checked against which source, and what has not.
    """

    name: str
    velocity_rms: float
    band_hz: tuple
    description: str
    source: str
    segments: tuple = ()
    form: str = ""
    default_form: bool = True
    checked: str = ""

    def velocity_rms_at(self, freq_hz) -> np.ndarray:
        """Allowed one-third-octave band rms velocity [m/s] at each frequency [Hz] (band
        centres); NaN outside ``band_hz``. Where two pieces meet, the lower one's value."""
        f = _v.frequencies("freq_hz", freq_hz)
        out = np.full(f.shape, np.nan)
        for seg in reversed(self.segments):
            inside = (f >= seg.from_hz) & (f <= seg.to_hz)
            out[inside] = seg.velocity_rms(f[inside])
        return out


def _criterion(rec: dict) -> VibrationCriterion:
    """Build a criterion from a record of :data:`CRITERIA_TABLE`; a piece whose ``rms`` is
    ``"continuous"`` takes the value that joins it to its neighbour without a step."""
    pieces = [dict(p) for p in rec["segments"]]
    for i, p in enumerate(pieces):
        if p["rms"] == "continuous":
            other = pieces[i + 1] if i + 1 < len(pieces) else pieces[i - 1]
            edge = p["to_hz"] if i + 1 < len(pieces) else p["from_hz"]
            v_edge = other["rms"] * (TWO_PI * edge) ** (1 - QUANTITY_ORDER[other["quantity"]])
            p["rms"] = v_edge / (TWO_PI * edge) ** (1 - QUANTITY_ORDER[p["quantity"]])
    segments = tuple(CriterionSegment(p["from_hz"], p["to_hz"], p["quantity"], float(p["rms"])) for p in pieces)
    headline = next(s.rms for s in segments if s.quantity == "velocity")
    return VibrationCriterion(
        name=rec["name"],
        velocity_rms=headline,
        band_hz=(segments[0].from_hz, segments[-1].to_hz),
        description=rec["description"],
        source=rec["source"],
        segments=segments,
        form=rec["form"],
        default_form=rec.get("default_form", True),
        checked=rec["checked"],
    )


_VC_2005 = "Amick et al. 2005 (IEST-RP-CC012.2)"
_VC_2005_SOURCE = (
    "Amick, Gendreau, Busch and Gordon, Proc. SPIE 5933 (2005); IEST-RP-CC012.2 (2007); "
    "originally Ungar and Gordon, after Gordon, Proc. SPIE 1619, 71 (1991)"
)
_VC_CHECKED = (
    "Values as published in metric form (each class half the one before); the imperial forms "
    "VC-A 2000, VC-B 1000, VC-C 500 µin/s agree (E. E. Ungar, acentech.com). Flat 1–80 Hz."
)
_GORDON_1991 = "Gordon 1991 (original)"
_GORDON_CHECKED = (
    "Flat part (8–80 Hz) as published. The constant-acceleration part, dropped in the later "
    "IEST/Amick et al. (2005) form, is taken here from 1 to 8 Hz like the ISO curves; its extent "
    "has not been checked against the figure of Gordon (1991) itself."
)
_ISO_FORM = "ISO 2631-2:1989 base-curve multiple, as on the VC charts of Gordon (1991)"
_ISO_SOURCE = "ISO 2631-2:1989 (1 to 80 Hz), base-curve multiples as drawn on the VC charts of Gordon (1991)"
_ISO_CHECKED = (
    "The 1–80 Hz band is the standard's title. 800 and 400 µm/s above 8 Hz and constant "
    "acceleration below are the VC charts' ISO curves; not checked against the standard's own "
    "tables, which give separate z-axis, x–y and combined-direction base curves."
)

#: The criteria as data, with their sources: one record per named form. Values are SI
#: one-third-octave band rms ([m], [m/s], [m/s²]) held constant from ``from_hz`` to ``to_hz``.
CRITERIA_TABLE: tuple[dict, ...] = (
    *(
        {
            "name": f"ISO-{room}",
            "form": _ISO_FORM,
            "source": _ISO_SOURCE,
            "checked": _ISO_CHECKED,
            "description": f"{room.capitalize()}s (ISO 2631-2, {mult}× base curve)",
            "segments": (
                {"from_hz": 1.0, "to_hz": 8.0, "quantity": "acceleration", "rms": "continuous"},
                {"from_hz": 8.0, "to_hz": 80.0, "quantity": "velocity", "rms": v},
            ),
        }
        for room, mult, v in (("workshop", 8, 800e-6), ("office", 4, 400e-6))
    ),
    *(
        {
            "name": name,
            "form": _VC_2005,
            "source": _VC_2005_SOURCE,
            "checked": _VC_CHECKED,
            "description": desc,
            "segments": ({"from_hz": 1.0, "to_hz": 80.0, "quantity": "velocity", "rms": v},),
        }
        for name, v, desc in (
            ("VC-A", 50e-6, "Optical microscopes to 400×, microbalances"),
            ("VC-B", 25e-6, "Optical microscopes to 1000×, 3 µm lithography"),
            ("VC-C", 12.5e-6, "Most lithography and inspection to 1 µm"),
            ("VC-D", 6.25e-6, "Most demanding: electron microscopes (TEM/SEM)"),
            ("VC-E", 3.12e-6, "Hard-to-achieve: long-path laser systems"),
            ("VC-F", 1.56e-6, "Research spaces difficult to reach (IEST 2007)"),
            ("VC-G", 0.78e-6, "Extremely quiet research spaces (IEST 2007)"),
        )
    ),
    *(
        {
            "name": f"{name}-Gordon1991",
            "form": _GORDON_1991,
            "default_form": False,
            "source": "Gordon, Proc. SPIE 1619, 71 (1991)",
            "checked": _GORDON_CHECKED,
            "description": f"{name} in its original form (constant acceleration below 8 Hz)",
            "segments": (
                {"from_hz": 1.0, "to_hz": 8.0, "quantity": "acceleration", "rms": "continuous"},
                {"from_hz": 8.0, "to_hz": 80.0, "quantity": "velocity", "rms": v},
            ),
        }
        for name, v in (("VC-A", 50e-6), ("VC-B", 25e-6))
    ),
    {
        "name": "NIST-A",
        "form": "NIST Advanced Measurement Laboratory (2005)",
        "description": "NIST's most demanding laboratories (metrology, nanoscale research)",
        "source": "Soueid, Amick and Zsirai, Proc. SPIE 5933 (2005): 25 nm rms displacement and 3.1 µm/s",
        "checked": (
            "25 nm and 3.1 µm/s as in the abstract of Soueid et al. (2005). The split at 20 Hz, the "
            "1–100 Hz range and the one-third-octave bandwidth are as the criterion is usually "
            "quoted and were not found in a source we could read; the two published values meet "
            "at 3.1e-6/(2π·25e-9) = 19.7 Hz, so the curve steps by 1.3 % at 20 Hz."
        ),
        "segments": (
            {"from_hz": 1.0, "to_hz": 20.0, "quantity": "displacement", "rms": 25e-9},
            {"from_hz": 20.0, "to_hz": 100.0, "quantity": "velocity", "rms": 3.1e-6},
        ),
    },
)

#: Every named criterion, by name. A bare ``"VC-A"`` or ``"VC-B"`` is the default (2005,
#: flat) form; ``"VC-A-Gordon1991"`` and ``"VC-B-Gordon1991"`` are the original forms.
FLOOR_CRITERIA: dict[str, VibrationCriterion] = {rec["name"]: _criterion(rec) for rec in CRITERIA_TABLE}

#: The default-form VC classes, least to most stringent.
VC_CLASSES = ("VC-A", "VC-B", "VC-C", "VC-D", "VC-E", "VC-F", "VC-G")

_OUTSIDE_CHOICES = ("constant_velocity", "zero", "error")


def _quantity(name: str, value: str) -> int:
    if value not in QUANTITY_ORDER:
        raise StackValueError(name, value, f"one of {sorted(QUANTITY_ORDER)}")
    return QUANTITY_ORDER[value]


def _freq_and_values(freq_hz, values, values_name: str):
    f = _v.frequencies("freq_hz", freq_hz)
    x = _v.as_float_array(values_name, values, ndim=1)
    if x.shape != f.shape:
        raise StackValueError(values_name, count(x.size, "value"), f"one value per frequency ({f.size})")
    return f, x


# -- conversions ----------------------------------------------------------------------
def convert_psd(freq_hz, psd, from_quantity: str, to_quantity: str) -> np.ndarray:
    """Convert a one-sided PSD between displacement, velocity and acceleration.

    S_to = S_from · ω^(2(k_to − k_from)) with ω = 2πf and k the derivative order
    (0 displacement, 1 velocity, 2 acceleration): S_v = ω² S_x, S_a = ω⁴ S_x.

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        Frequencies [Hz], > 0.
    psd : array_like, shape (m,)
        PSD in SI units: [m²/Hz], [(m/s)²/Hz] or [(m/s²)²/Hz].
    from_quantity, to_quantity : {"displacement", "velocity", "acceleration"}

    Returns
    -------
    ndarray, shape (m,) — the PSD of ``to_quantity`` in SI units.
    """
    f, s = _freq_and_values(freq_hz, psd, "psd")
    order = _quantity("to_quantity", to_quantity) - _quantity("from_quantity", from_quantity)
    return s * (TWO_PI * f) ** (2 * order)


def convert_amplitude(freq_hz, amplitude, from_quantity: str, to_quantity: str) -> np.ndarray:
    """Convert an amplitude (peak or rms of a narrow band) between kinematic quantities.

    A_to = A_from · ω^(k_to − k_from), ω = 2πf, e.g. v = ω x, a = ω² x (magnitudes).

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        Frequencies [Hz], > 0.
    amplitude : array_like, shape (m,)
        Amplitude in SI units [m], [m/s] or [m/s²].
    from_quantity, to_quantity : {"displacement", "velocity", "acceleration"}
    """
    f, a = _freq_and_values(freq_hz, amplitude, "amplitude")
    order = _quantity("to_quantity", to_quantity) - _quantity("from_quantity", from_quantity)
    return a * (TWO_PI * f) ** order


def third_octave_rms_from_psd(freq_hz, psd) -> np.ndarray:
    """One-third-octave band rms centred on each frequency: √(S(f_c)·0.2316·f_c).

    Exact when S is constant across the band; for S ∝ f^b the error is
    below 1 % for |b| ≤ 2 (the band is only 0.23 f_c wide).

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        Band centre frequencies f_c [Hz], > 0.
    psd : array_like, shape (m,)
        One-sided PSD at f_c, ≥ 0, in [unit²/Hz].

    Returns
    -------
    ndarray, shape (m,) — band rms in [unit].
    """
    f, s = _freq_and_values(freq_hz, psd, "psd")
    if np.any(s < 0):
        raise StackValueError("psd", psd, "values ≥ 0 (a power spectral density)")
    return np.sqrt(s * THIRD_OCTAVE_BANDWIDTH_RATIO * f)


def psd_from_third_octave_rms(freq_hz, band_rms) -> np.ndarray:
    """PSD equivalent to one-third-octave band rms values: S(f_c) = rms²/(0.2316·f_c).

    Inverse of :func:`third_octave_rms_from_psd`; the PSD is taken flat within each band.

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        Band centre frequencies f_c [Hz], > 0.
    band_rms : array_like, shape (m,)
        Band rms [unit], ≥ 0.

    Returns
    -------
    ndarray, shape (m,) — one-sided PSD [unit²/Hz].
    """
    f, r = _freq_and_values(freq_hz, band_rms, "band_rms")
    if np.any(r < 0):
        raise StackValueError("band_rms", band_rms, "values ≥ 0 (rms amplitudes)")
    return r * r / (THIRD_OCTAVE_BANDWIDTH_RATIO * f)


def third_octave_centres(f_min_hz: float = 1.0, f_max_hz: float = 80.0) -> np.ndarray:
    """Exact base-2 one-third-octave centres f = 1000·2^(k/3) [Hz] of the bands in [f_min, f_max].

    A band counts when its centre lies within half a band (1/6 octave) of the range, so
    that the nominal 1 Hz band (exact centre 0.977 Hz) belongs to 1–80 Hz: 20 bands.
    (The nominal band names 1, 1.25, 1.6, 2, … Hz are within 2.5 % of these.)
    """
    lo = _v.positive_scalar("f_min_hz", f_min_hz)
    hi = _v.positive_scalar("f_max_hz", f_max_hz)
    if hi < lo:
        raise StackValueError("f_max_hz", f_max_hz, f"a frequency ≥ f_min_hz={number(lo, 6)}")
    k = np.arange(np.ceil(3 * np.log2(lo / 1000.0) - 0.5), np.floor(3 * np.log2(hi / 1000.0) + 0.5) + 1)
    return 1000.0 * 2.0 ** (k / 3.0)


# -- spectra --------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class FloorSpectrum:
    """A floor's vertical displacement spectrum.

    Attributes
    ----------
    freq_hz : ndarray, shape (m,)
        Frequencies [Hz], strictly increasing, > 0, m ≥ 2.
    displacement_psd : ndarray, shape (m,)
        One-sided displacement PSD S_x [m²/Hz], ≥ 0.
    label : str
        Short name for display (plain text, never markup).
    source : str
        Provenance: a criterion's reference, or "file" plus what the file said.
    notes : tuple of str
        Inert header text kept from an uploaded file (plain text, for display only).
    valid_band_hz : tuple of float, optional
        (low, high) [Hz] where the spectrum is data or a criterion's definition, not an
        extrapolation. Default: the spectrum's own frequency range (a measurement).
        :func:`criterion_spectrum` sets the criterion's band (1–80 Hz for VC curves).

    Raises
    ------
    StackValueError
        On construction with arrays that violate the above.
    """

    freq_hz: np.ndarray
    displacement_psd: np.ndarray
    label: str = "floor"
    source: str = ""
    notes: tuple = field(default=())
    valid_band_hz: tuple | None = None

    def __post_init__(self):
        f = _v.as_float_array("freq_hz", self.freq_hz, ndim=1)
        s = _v.as_float_array("displacement_psd", self.displacement_psd, ndim=1)
        if f.size < 2:
            raise StackValueError("freq_hz", self.freq_hz, "at least 2 frequencies")
        if np.any(f <= 0) or np.any(np.diff(f) <= 0):
            raise StackValueError("freq_hz", self.freq_hz, "frequencies > 0 in strictly increasing order")
        if s.shape != f.shape:
            raise StackValueError("displacement_psd", count(s.size, "value"), f"one value per frequency ({f.size})")
        if np.any(s < 0):
            raise StackValueError("displacement_psd", self.displacement_psd, "values ≥ 0 [m²/Hz]")
        for name, arr in (("freq_hz", f), ("displacement_psd", s)):
            arr = np.array(arr, dtype=float, copy=True)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "label", str(self.label))
        object.__setattr__(self, "source", str(self.source))
        object.__setattr__(self, "notes", tuple(str(x) for x in self.notes))
        band = (float(f[0]), float(f[-1])) if self.valid_band_hz is None else self.valid_band_hz
        try:
            lo, hi = (float(x) for x in band)
        except (TypeError, ValueError):
            raise StackValueError("valid_band_hz", self.valid_band_hz, "(low, high) [Hz]") from None
        if not (0 < lo < hi and np.isfinite(hi)):
            raise StackValueError("valid_band_hz", self.valid_band_hz, "(low, high) with 0 < low < high [Hz]")
        object.__setattr__(self, "valid_band_hz", (lo, hi))

    @property
    def velocity_psd(self) -> np.ndarray:
        """S_v = (2πf)² S_x [(m/s)²/Hz]."""
        return self.displacement_psd * (TWO_PI * self.freq_hz) ** 2

    @property
    def acceleration_psd(self) -> np.ndarray:
        """S_a = (2πf)⁴ S_x [(m/s²)²/Hz]."""
        return self.displacement_psd * (TWO_PI * self.freq_hz) ** 4

    def third_octave_velocity_rms(self) -> np.ndarray:
        """Band rms velocity [m/s] centred on each of ``freq_hz`` (the VC charts' axis)."""
        return np.sqrt(self.velocity_psd * THIRD_OCTAVE_BANDWIDTH_RATIO * self.freq_hz)

    def resample(self, freq_hz, outside: str = "zero") -> np.ndarray:
        """Displacement PSD [m²/Hz] at ``freq_hz`` by log–log (power-law) interpolation.

        Parameters
        ----------
        freq_hz : array_like
            Frequencies [Hz], > 0.
        outside : {"zero", "constant_velocity", "error"}
            Beyond the spectrum's own range: no motion (default: a measured file says
            nothing there), the end point's velocity PSD held constant, or an error.
        """
        f = _v.frequencies("freq_hz", freq_hz)
        if outside not in _OUTSIDE_CHOICES:
            raise StackValueError("outside", outside, f"one of {_OUTSIDE_CHOICES}")
        lo, hi = self.freq_hz[0], self.freq_hz[-1]
        beyond = (f < lo) | (f > hi)
        if outside == "error" and np.any(beyond):
            raise StackValueError(
                "freq_hz", freq_hz, f"frequencies within the spectrum's {number(lo, 6)}–{number(hi, 6)} Hz"
            )
        s = self.displacement_psd
        out = np.empty_like(f)
        positive = s > 0
        inside = ~beyond
        if np.all(positive):
            out[inside] = np.exp(np.interp(np.log(f[inside]), np.log(self.freq_hz), np.log(s)))
        else:  # zeros cannot be interpolated in the log domain: linear in log f instead
            out[inside] = np.interp(np.log(f[inside]), np.log(self.freq_hz), s)
        if outside == "zero":
            out[beyond] = 0.0
        else:
            sv_lo = s[0] * (TWO_PI * lo) ** 2
            sv_hi = s[-1] * (TWO_PI * hi) ** 2
            below, above = f < lo, f > hi
            out[below] = sv_lo / (TWO_PI * f[below]) ** 2
            out[above] = sv_hi / (TWO_PI * f[above]) ** 2
        return out


# -- one-third-octave bands of a measured floor ----------------------------------------
_SIXTH_OCTAVE = 2.0 ** (1.0 / 6.0)


def third_octave_band_edges(centre_hz) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper edges [Hz] of the one-third-octave bands centred on ``centre_hz``:
    f_c·2^(−1/6) and f_c·2^(1/6)."""
    fc = _v.frequencies("centre_hz", centre_hz)
    return fc / _SIXTH_OCTAVE, fc * _SIXTH_OCTAVE


@dataclass(frozen=True, eq=False)
class ThirdOctaveBands:
    """A floor's band rms in one-third-octave bands: the bars drawn over criterion curves.

    Attributes
    ----------
    centre_hz, lower_hz, upper_hz : ndarray, shape (k,)
        Exact base-2 band centres 1000·2^(j/3) and edges f_c·2^(∓1/6) [Hz] (the nominal
        names 1, 1.25, 1.6, 2 … Hz are within 2.5 % of these centres).
    velocity_rms : ndarray, shape (k,)
        Band rms velocity [m/s]: √∫ S_v df over each band, the quantity of VC curves.
    displacement_rms : ndarray, shape (k,)
        Band rms displacement [m].
    acceleration_rms : ndarray, shape (k,)
        Band rms acceleration [m/s²].
    coverage : ndarray, shape (k,)
        Fraction [0, 1] of each band (in log frequency) inside the spectrum's own frequency
        range; the rest is filled by holding the end point's velocity PSD constant.
    label, source : str
        The spectrum's label and provenance (plain text).
    """

    centre_hz: np.ndarray
    lower_hz: np.ndarray
    upper_hz: np.ndarray
    velocity_rms: np.ndarray
    displacement_rms: np.ndarray
    acceleration_rms: np.ndarray
    coverage: np.ndarray
    label: str
    source: str

    def allowed_velocity_rms(self, criterion) -> np.ndarray:
        """The criterion's band rms velocity [m/s] for each band, shape (k,); NaN for bands
        outside its band (a band belongs to it when its centre is within 1/6 octave of it,
        so that the 0.977 Hz band is the nominal 1 Hz one)."""
        crit = get_criterion(criterion)
        lo, hi = crit.band_hz
        inside = (self.centre_hz >= lo / _SIXTH_OCTAVE) & (self.centre_hz <= hi * _SIXTH_OCTAVE)
        out = np.full(self.centre_hz.shape, np.nan)
        if np.any(inside):
            out[inside] = crit.velocity_rms_at(np.clip(self.centre_hz[inside], lo, hi))
        return out

    def ratio_to(self, criterion) -> np.ndarray:
        """Measured over allowed band rms velocity [-] per band (> 1 exceeds); NaN outside."""
        return self.velocity_rms / self.allowed_velocity_rms(criterion)

    def meets(self, criterion, min_coverage: float = 0.5) -> bool:
        """True when every band of the criterion's band that the data cover by at least
        ``min_coverage`` is at or under the criterion (and at least one band is)."""
        cover = _v.nonnegative_scalar("min_coverage", min_coverage)
        ratio = self.ratio_to(criterion)
        judged = np.isfinite(ratio) & (self.coverage >= cover)
        return bool(np.any(judged) and np.all(ratio[judged] <= 1.0))

    def strictest_met(self, names=VC_CLASSES, min_coverage: float = 0.5) -> str | None:
        """The most stringent of ``names`` (ordered least to most stringent) the floor meets,
        or None; by default among VC-A … VC-G."""
        met = None
        for name in names:
            if not self.meets(name, min_coverage):
                break
            met = get_criterion(name).name
        return met


def third_octave_bands(spectrum, f_min_hz: float | None = None, f_max_hz: float | None = None) -> ThirdOctaveBands:
    """One-third-octave band rms of a floor spectrum, integrated over exact band edges.

    Each band's mean square is ∫ S df over [f_c·2^(−1/6), f_c·2^(1/6)] of the spectrum's own
    log–log interpolant (:meth:`FloorSpectrum.resample`), integrated exactly; where a band
    reaches past the spectrum's range the end point's velocity PSD is held constant. For a
    file given as band rms at the band centres, this returns the given values within 0.11 %
    (a flat-velocity band holds ln(2^(1/3))/0.2316 = 0.9979 of S(f_c)·B).

    Parameters
    ----------
    spectrum : FloorSpectrum
    f_min_hz, f_max_hz : float, optional
        Range of band centres [Hz]; default the spectrum's frequency range (bands whose
        centre lies within 1/6 octave of it, see :func:`third_octave_centres`).

    Returns
    -------
    ThirdOctaveBands
    """
    if not isinstance(spectrum, FloorSpectrum):
        raise StackValueError("spectrum", spectrum, "a FloorSpectrum")
    data = spectrum.freq_hz
    lo = data[0] if f_min_hz is None else _v.positive_scalar("f_min_hz", f_min_hz)
    hi = data[-1] if f_max_hz is None else _v.positive_scalar("f_max_hz", f_max_hz)
    fc = third_octave_centres(lo, hi)
    if fc.size == 0:
        raise StackValueError(
            "f_max_hz", hi, f"a range holding at least one band centre (from f_min_hz={number(lo, 6)})"
        )
    f1, f2 = third_octave_band_edges(fc)
    nodes = np.unique(np.concatenate([f1, f2, data[(data > f1[0]) & (data < f2[-1])]]))
    sx = spectrum.resample(nodes, outside="constant_velocity")
    w2 = (TWO_PI * nodes) ** 2
    psd = np.vstack([sx, sx * w2, sx * w2 * w2])  # displacement, velocity, acceleration
    cum = np.concatenate([np.zeros((3, 1)), np.cumsum(segment_integrals(nodes, psd), axis=-1)], axis=-1)
    i1, i2 = np.searchsorted(nodes, f1), np.searchsorted(nodes, f2)
    rms = np.sqrt(np.clip(cum[:, i2] - cum[:, i1], 0.0, None))
    log_width = np.log(f2 / f1)
    covered = np.log(np.minimum(f2, data[-1]) / np.maximum(f1, data[0]))
    return ThirdOctaveBands(
        centre_hz=fc,
        lower_hz=f1,
        upper_hz=f2,
        velocity_rms=rms[1],
        displacement_rms=rms[0],
        acceleration_rms=rms[2],
        coverage=np.clip(covered / log_width, 0.0, 1.0),
        label=spectrum.label,
        source=spectrum.source,
    )


def get_criterion(name) -> VibrationCriterion:
    """Look up a criterion by name (case-insensitive, e.g. ``"vc-c"``) or pass one through."""
    if isinstance(name, VibrationCriterion):
        return name
    if isinstance(name, str):
        for key, crit in FLOOR_CRITERIA.items():
            if key.lower() == name.strip().lower():
                return crit
    raise StackValueError("criterion", name, f"one of {list(FLOOR_CRITERIA)}")


def criterion_displacement_psd(criterion, freq_hz, outside: str = "constant_velocity") -> np.ndarray:
    """Displacement PSD S_x [m²/Hz] of a floor exactly at a criterion's limit.

    Each frequency is taken as the centre of its own one-third-octave band:
    S_v(f) = v(f)²/(0.2316 f) with v(f) the criterion's band rms velocity there
    (:meth:`VibrationCriterion.velocity_rms_at`), and S_x = S_v/(2πf)²; on a flat-velocity
    piece S_x ∝ f⁻³ (docs/MODEL.md, "Floors").

    Parameters
    ----------
    criterion : str or VibrationCriterion
        A key of :data:`FLOOR_CRITERIA` (e.g. ``"VC-C"``) or a criterion.
    freq_hz : array_like
        Frequencies [Hz], > 0.
    outside : {"constant_velocity", "zero", "error"}
        Treatment outside the criterion's band (see the module docstring).
    """
    crit = get_criterion(criterion)
    f = _v.frequencies("freq_hz", freq_hz)
    if outside not in _OUTSIDE_CHOICES:
        raise StackValueError("outside", outside, f"one of {_OUTSIDE_CHOICES}")
    lo, hi = crit.band_hz
    below, above = f < lo, f > hi
    if outside == "error" and np.any(below | above):
        raise StackValueError(
            "freq_hz", freq_hz, f"frequencies within {crit.name}'s {number(lo, 6)}–{number(hi, 6)} Hz"
        )
    v = crit.velocity_rms_at(f)
    if outside == "constant_velocity":
        v[below] = crit.segments[0].velocity_rms(lo)
        v[above] = crit.segments[-1].velocity_rms(hi)
    else:
        v[below | above] = 0.0
    sv = v**2 / (THIRD_OCTAVE_BANDWIDTH_RATIO * f)
    return sv / (TWO_PI * f) ** 2


#: Edges [Hz] of the default budget grid. Below 0.5 Hz the head passes frame motion as
#: (f/f0)², so the gap rms does not depend on the lower edge (README example: 26.43 pm from
#: 0.5 Hz and from 0.1 Hz, to 1e-6); 20 kHz lies far above where a stack reaches −120 dB.
#: A rms of the *floor* does depend on the lower edge, which is why budgets quote the
#: floor over its valid band (vis_core.budget, "Bands").
DEFAULT_GRID_MIN_HZ = 0.5
DEFAULT_GRID_MAX_HZ = 20_000.0
#: Default grid density [points per decade]: 0.58 % steps.
DEFAULT_POINTS_PER_DECADE = 400


def default_frequency_grid(
    f_min_hz: float = DEFAULT_GRID_MIN_HZ,
    f_max_hz: float = DEFAULT_GRID_MAX_HZ,
    points_per_decade: int = DEFAULT_POINTS_PER_DECADE,
) -> np.ndarray:
    """Log-spaced grid [Hz] for budgets, by default 0.5 Hz – 20 kHz at 400 points per
    decade (0.58 % steps; budgets add points around every resonance)."""
    lo = _v.positive_scalar("f_min_hz", f_min_hz)
    hi = _v.positive_scalar("f_max_hz", f_max_hz)
    if hi <= lo:
        raise StackValueError("f_max_hz", f_max_hz, f"a frequency > f_min_hz={number(lo, 6)}")
    ppd = _v.as_positive_int("points_per_decade", points_per_decade, maximum=100_000)
    npts = max(2, int(np.ceil(np.log10(hi / lo) * ppd)) + 1)
    _v.check_grid_size("frequency grid", npts)
    return np.geomspace(lo, hi, npts)


def criterion_spectrum(criterion, freq_hz=None, outside: str = "constant_velocity") -> FloorSpectrum:
    """A :class:`FloorSpectrum` for a floor exactly at a named criterion.

    Parameters
    ----------
    criterion : str or VibrationCriterion
        E.g. ``"VC-C"`` (12.5 µm/s one-third-octave rms velocity).
    freq_hz : array_like, optional
        Grid [Hz]; default :func:`default_frequency_grid` (0.5 Hz – 20 kHz,
        :data:`DEFAULT_GRID_MIN_HZ` – :data:`DEFAULT_GRID_MAX_HZ`) plus the frequencies where
        the criterion's pieces meet.
    outside : {"constant_velocity", "zero", "error"}
        Outside the criterion's band (module docstring); default conservative constant velocity.

    Returns
    -------
    FloorSpectrum
        With ``valid_band_hz`` the criterion's band.
    """
    crit = get_criterion(criterion)
    if freq_hz is None:  # the default grid, with the criterion's corners (8 Hz, 20 Hz, …) on it
        f = default_frequency_grid()
        corners = [x for seg in crit.segments for x in (seg.from_hz, seg.to_hz)]
        f = np.unique(np.concatenate([f, [x for x in corners if f[0] < x < f[-1]]]))
    else:
        f = np.sort(_v.frequencies("freq_hz", freq_hz))
    sx = criterion_displacement_psd(crit, f, outside=outside)
    where = {
        "constant_velocity": "band rms velocity held constant outside",
        "zero": "zero outside",
        "error": "no extrapolation",
    }[outside]
    return FloorSpectrum(
        freq_hz=f,
        displacement_psd=sx,
        label=f"{crit.name} ({number(crit.velocity_rms * 1e6, 6)} µm/s)",
        source=f"{crit.source}; {crit.form}; defined {number(crit.band_hz[0], 6)}–{number(crit.band_hz[1], 6)} Hz, {where}",
        valid_band_hz=crit.band_hz,
    )
