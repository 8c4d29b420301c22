"""Measured tip–sample noise on the noise-budget tab: the file, how to read it, the rms band.

A builder records the noise of the tunnel current (feedback off) or of the z signal and uploads
its spectrum. :func:`vis_core.read_gap_noise` reads it (strict and atomic, with line and column
on every refusal) and converts it to gap motion: a current PSD S_I [A²/Hz] becomes
S_gap = S_I/(2κ I0)² [m²/Hz] with the set-point current I0 and the decay constant 2κ (entered, or
from the barrier height φ by :func:`vis_core.decay_constant_from_barrier`); a z-signal PSD
[m²/Hz] is taken as gap motion. The budget view then overlays it on the predicted gap spectrum
and gives the rms of both over one band (:func:`vis_core.compare_gap_noise`).

Units on the page: I0 in nA, φ in eV, 2κ in 1/nm (20.5 1/nm at φ = 4 eV), the band in Hz; SI
inside the measurement. The settings are fields (links carry them); the file goes into the
design JSON, not into a link (a link made with one says so when opened). A refused file, or a
setting with which the file cannot be read, leaves the previous measurement untouched.
"""

from __future__ import annotations

import param

import vis_core as vc
from stm_vis_app import coerce, limits
from stm_vis_app.coerce import InputError
from stm_vis_app.parts import Field, FilePart, inert
from vis_core import wording

#: The units offered when the file states none (``read_gap_noise`` reads these and more).
UNITS = ("from file", "pA/sqrt(Hz)", "nA/sqrt(Hz)", "fA/sqrt(Hz)", "A^2/Hz", "pA^2/Hz", "nA^2/Hz",
         "fm/sqrt(Hz)", "pm/sqrt(Hz)", "nm/sqrt(Hz)", "m^2/Hz", "pm^2/Hz", "nm^2/Hz")
SETPOINT_NA_BOUNDS = (1e-6, 1e6)  # [nA] 1 fA to 1 mA: every tunnel current
BARRIER_EV_BOUNDS = (0.1, 100.0)  # [eV] vis_core.decay_constant_from_barrier takes ≤ 100 eV
DECAY_PER_NM_BOUNDS = (1.0, 1000.0)  # [1/nm] 0.1 eV gives 3.2, 100 eV gives 102
BAND_HZ_BOUNDS = (1e-3, 1e7)  # [Hz] the widest spectrum any file can hold here
#: Fields with which the file is read: a change re-reads it (refused as a whole if that fails).
READING = ("unit", "setpoint_na", "barrier_ev", "decay_per_nm")
DEFAULT_LABEL = "measured gap noise"  # read_gap_noise's label of a file that gives none


class GapNoiseInputs(FilePart):
    """The measured tip–sample noise file and how to read it (units in the module docstring)."""

    KEY = "gapnoise"
    FIELDS = {
        "unit": Field("unit of the noise file's values", url="gn_u"),
        "setpoint_na": Field("set-point current I0", "nA", url="gn_i0"),
        "barrier_ev": Field("barrier height φ", "eV", url="gn_phi"),
        "decay_per_nm": Field("decay constant 2κ", "1/nm", url="gn_2k"),
        "band_low_hz": Field("rms band, low end", "Hz", url="gn_lo"),
        "band_high_hz": Field("rms band, high end", "Hz", url="gn_hi"),
    }

    unit = param.Selector(default="from file", objects=list(UNITS), doc="Unit when the file states none.")
    setpoint_na = param.Number(None, allow_None=True, bounds=SETPOINT_NA_BOUNDS,
                               doc="Set-point current I0 [nA]; needed for a current spectrum (no default: it is the "
                                   "measurement's own).")
    barrier_ev = param.Number(4.0, bounds=BARRIER_EV_BOUNDS, doc="Barrier height φ [eV] (metals 3–5 eV) giving 2κ.")
    decay_per_nm = param.Number(None, allow_None=True, bounds=DECAY_PER_NM_BOUNDS,
                                doc="Decay constant 2κ [1/nm]; None = from the barrier height.")
    band_low_hz = param.Number(None, allow_None=True, bounds=BAND_HZ_BOUNDS, doc="Low end of the rms band [Hz]; "
                               "None = where the measurement and the budget first overlap.")
    band_high_hz = param.Number(None, allow_None=True, bounds=BAND_HZ_BOUNDS, doc="High end [Hz]; None = the overlap's.")
    file_name = param.String("", doc="Name of the file (plain text).")
    file_bytes = param.Bytes(None, allow_None=True, doc="Its content (re-read when a reading setting changes).")
    #: the measurement read from the file (derived; never set by a user)
    measurement = param.ClassSelector(class_=vc.MeasuredGapNoise, default=None, allow_None=True)

    def check(self, clean: dict) -> None:
        lo = clean.get("band_low_hz", self.band_low_hz)
        hi = clean.get("band_high_hz", self.band_high_hz)
        if lo is not None and hi is not None and not lo < hi:
            name = "band_high_hz" if "band_high_hz" in clean else "band_low_hz"
            raise InputError(self.FIELDS[name].label, clean.get(name), f"a band with low < high (now "
                             f"{wording.number(lo, 6)} Hz to {wording.number(hi, 6)} Hz) [Hz]")
        if set(READING) & set(clean) and self.file_bytes is not None:
            settings = {k: clean.get(k, getattr(self, k)) for k in READING}
            clean["measurement"] = self._read(self.file_bytes, self.file_name, **settings)

    @property
    def band_hz(self) -> tuple:
        """(low, high) [Hz], either None for the overlap's end."""
        return self.band_low_hz, self.band_high_hz

    @property
    def decay_constant_per_m(self) -> float:
        """2κ [1/m]: the one entered, else the barrier height's."""
        return two_kappa_per_m(self.barrier_ev, self.decay_per_nm)

    def _read(self, data: bytes, name: str, unit, setpoint_na, barrier_ev, decay_per_nm) -> vc.MeasuredGapNoise:
        two_kappa = two_kappa_per_m(barrier_ev, decay_per_nm)
        try:
            m = vc.read_gap_noise(data, unit=None if unit == "from file" else unit,
                                  setpoint_current_a=None if setpoint_na is None else setpoint_na * 1e-9,
                                  decay_constant_per_m=two_kappa, max_bytes=limits.MAX_UPLOAD_BYTES, source=f"file {name}")
        except vc.DataFileError as exc:
            # the page has no unit= argument: its unit is the choice under the upload
            why = coerce.clip_text(str(exc).replace(" or pass unit=", ", or choose the unit under the upload"), 300)
            raise InputError(f"noise file {name!r}", "its content", f"a noise spectrum CSV — {why.rstrip('.')}") from None
        except vc.StackValueError as exc:
            if setpoint_na is None and "setpoint" in exc.parameter:
                raise InputError(f"noise file {name!r}", "a current spectrum", (
                    "a noise spectrum CSV — it is a tunnel-current spectrum: enter the set-point current I0 [nA] "
                    "(and the barrier height φ or 2κ) to convert it to gap motion")) from None
            raise InputError(f"noise file {name!r}", "its content",
                             f"a noise spectrum CSV — {coerce.clip_text(str(exc), 300).rstrip('.')}") from None
        label = m.label if m.label != DEFAULT_LABEL else name
        return vc.MeasuredGapNoise(m.freq_hz, m.gap_psd, m.quantity, m.raw_psd, m.conversion, label=inert(label, 60),
                                   source=m.source, notes=m.notes, lines=m.lines)

    def load_file(self, data, filename) -> bool:
        """Read an uploaded noise spectrum; use it only if it was read completely."""
        got = self.received_file(data, filename, limits.MAX_UPLOAD_BYTES, why_small=" (a noise spectrum CSV is far smaller)",
                                 kept=" The previous measurement is kept.")
        if got is None:
            return False
        name, data = got
        try:
            m = self._read(data, name, **{k: getattr(self, k) for k in READING})
        except InputError as exc:
            self.refuse(f"File {name!r} could not be used: {exc.valid.split(' — ', 1)[-1]}. "
                        "The previous measurement is kept.")
            return False
        self.apply({"measurement": m, "file_name": name, "file_bytes": data})
        return True

    def load_saved(self, data, filename) -> bool:
        """A file saved in a design JSON."""
        return self.load_file(data, filename)

    def clear_file(self) -> None:
        """Forget the measurement (the budget then shows the prediction alone)."""
        self.apply({"measurement": None, "file_name": "", "file_bytes": None})


def two_kappa_per_m(barrier_ev: float, decay_per_nm: float | None) -> float:
    """2κ [1/m]: ``decay_per_nm`` [1/nm] when given, else that of a barrier of ``barrier_ev`` [eV]."""
    return decay_per_nm * 1e9 if decay_per_nm is not None else vc.decay_constant_from_barrier(barrier_ev)
