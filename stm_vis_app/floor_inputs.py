"""Inputs of the noise budget ("from floor to tip"): the floor, the STM head and the gap target.

The floor is a named criterion (VC-A … VC-G, ISO workshop/office: vis_core.FLOOR_CRITERIA) or an
uploaded spectrum CSV read by :func:`vis_core.read_floor_spectrum` (strict and atomic): only a
completely read spectrum replaces the floor. File names and header text are kept as plain,
length-limited text (never markup).

Units: SI inside (m, Hz); the gap target is entered in pm.
"""

from __future__ import annotations

import param

import vis_core as vc
from vis_core.spectrum_file import UniversalFileError
from stm_vis_app import coerce, limits
from stm_vis_app.coerce import InputError
from stm_vis_app.parts import Field, FilePart, inert

#: Largest floor file accepted [bytes]: the server-wide upload limit (stm_vis_app/limits.py).
MAX_FLOOR_FILE_BYTES = limits.MAX_UPLOAD_BYTES

HEAD_F0_BOUNDS = (10.0, 1e7)  # [Hz] a floppy fixture to a MHz MEMS head
HEAD_Q_BOUNDS = (0.5, 1e4)  # [-] overdamped to a very sharp ring
TARGET_PM_BOUNDS = (1e-4, 1e7)  # [pm] 0.1 fm to 10 µm
CRITERIA = tuple(vc.FLOOR_CRITERIA)  # VC-A..G, ISO workshop/office
QUANTITIES = ("from file", "acceleration", "velocity", "displacement")
KINDS = ("from file", "psd", "third_octave_rms")
#: What a refused file is about: it goes when a file is read or the floor source is chosen again.
FILE_FIELDS = ("file_bytes", "floor_source")


_CRITERION_CACHE: dict = {}


def floor_for_criterion(name: str) -> vc.FloorSpectrum:
    """The criterion's spectrum (shared between sessions: FloorSpectrum is immutable)."""
    if name not in _CRITERION_CACHE:
        _CRITERION_CACHE[name] = vc.criterion_spectrum(name)
    return _CRITERION_CACHE[name]


class FloorInputs(FilePart):
    """Floor spectrum, STM head and gap target of the noise budget."""

    KEY = "floor"
    FIELDS = {
        "floor_source": Field("floor source", url="floorsrc"),
        "criterion": Field("floor criterion", url="floor"),
        "head_f0_hz": Field("head resonance f0", "Hz", url="f0"),
        "head_q": Field("head Q", url="Q"),
        "target_pm": Field("gap-noise target", "pm", url="gap"),
        "file_quantity": Field("quantity of the file's values", url="fq"),
        "file_kind": Field("kind of the file's values", url="fk"),
        "file_unit": Field("unit of the file's values", url="fu", max_chars=40),
    }

    floor_source = param.Selector(default="criterion", objects=["criterion", "file"])
    criterion = param.Selector(default="VC-C", objects=list(CRITERIA), doc="Named floor criterion.")
    head_f0_hz = param.Number(vc.budget.PAPER_HEAD_F0_HZ, bounds=HEAD_F0_BOUNDS, doc="Head resonance f0 [Hz].")
    head_q = param.Number(vc.head.DEFAULT_HEAD_Q, bounds=HEAD_Q_BOUNDS, doc="Head quality factor Q [-].")
    target_pm = param.Number(1.0, bounds=TARGET_PM_BOUNDS, doc="Gap rms target [pm] (paper: 1 pm).")
    file_quantity = param.Selector(default="from file", objects=list(QUANTITIES))
    file_kind = param.Selector(default="from file", objects=list(KINDS))
    file_unit = param.String("", doc="Unit of the file's values ('' = from the file's header).")
    floor_file = param.ClassSelector(class_=vc.FloorSpectrum, default=None, allow_None=True,
                                     doc="The last uploaded spectrum that was read completely.")
    file_name = param.String("", doc="Name of that file (plain text).")
    file_bytes = param.Bytes(None, allow_None=True, doc="Its content (re-read when the chosen units change).")

    def check(self, clean: dict) -> None:
        source = clean.get("floor_source", self.floor_source)
        if source == "file" and self.floor_file is None and "floor_file" not in clean:
            raise InputError("floor source", "measured file", "a criterion until a spectrum file has been read",
                             sentence="There is no measured floor file yet: upload a spectrum CSV below, and the budget "
                                      "will use it. Until then it uses the floor criterion.")
        reading = {"file_quantity", "file_kind", "file_unit"} & set(clean)
        if reading and self.file_bytes is not None:
            # New reading options re-read the last file: refused as a whole if that fails.
            clean["floor_file"] = self._read(self.file_bytes, self.file_name, **{
                k: clean.get(k, getattr(self, k)) for k in ("file_quantity", "file_kind", "file_unit")})

    @property
    def target_m(self) -> float:
        return self.target_pm * 1e-12

    def floor(self) -> vc.FloorSpectrum:
        """The floor the budget uses now."""
        return floor_of(self.values())

    def _read(self, data: bytes, name: str, file_quantity, file_kind, file_unit) -> vc.FloorSpectrum:
        try:
            spectrum = vc.read_floor_spectrum(
                data, quantity=None if file_quantity == "from file" else file_quantity,
                kind=None if file_kind == "from file" else file_kind, unit=file_unit or None,
                max_bytes=MAX_FLOOR_FILE_BYTES, source=f"file {name}")
        except UniversalFileError:  # a measured transfer function, not a floor: say where it goes
            raise InputError(f"floor file {name!r}", "its content", (
                "a floor spectrum CSV — it is a universal file (UFF: its first line is -1, then a dataset number), "
                "not a floor spectrum: a universal file of a measured transmissibility goes to the Measured tab; "
                "the floor takes a CSV of frequency and PSD or one-third-octave rms")) from None
        except (vc.DataFileError, vc.StackValueError) as exc:
            raise InputError(f"floor file {name!r}", "its content",
                             f"a floor spectrum CSV — {coerce.clip_text(str(exc), 300)}") from None
        label = spectrum.label if spectrum.label != "uploaded spectrum" else name
        return vc.FloorSpectrum(spectrum.freq_hz, spectrum.displacement_psd, label=inert(label, 60),
                                source=spectrum.source, notes=spectrum.notes)

    def load_file(self, data, filename) -> bool:
        """Read an uploaded floor spectrum; use it only if it was read completely."""
        got = self.received_file(data, filename, MAX_FLOOR_FILE_BYTES, why_small=" (a floor spectrum CSV is far smaller)",
                                 fields=FILE_FIELDS)
        if got is None:
            return False
        name, data = got
        try:
            spectrum = self._read(data, name, self.file_quantity, self.file_kind, self.file_unit)
        except InputError as exc:
            self.refuse(f"File {name!r} could not be used: {exc.valid.split(' — ', 1)[-1]}. The floor was not changed.",
                        fields=FILE_FIELDS)
            return False
        self.apply(dict(floor_file=spectrum, file_name=name, file_bytes=data, floor_source="file"))
        return True


def floor_of(values: dict) -> vc.FloorSpectrum:
    if values["floor_source"] == "file" and values["floor_file"] is not None:
        return values["floor_file"]
    return floor_for_criterion(values["criterion"])
