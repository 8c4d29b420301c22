"""Issue 4's inputs ("from floor to tip"): the floor, the head, the target and the design search.

Same rules as :mod:`app.state`: every value may come from a widget, a test or a raw websocket
message that ignores the widget's bounds (panel #6963), so validation lives here. Parameters
carry hard bounds (param refuses a direct out-of-range set); :meth:`Inputs.submit` coerces
text/NaN/None, validates every change first and applies all or none, and on refusal keeps the
last good values and sets ``error`` to a message naming the input, the value and what is valid.

An uploaded floor spectrum is read with :func:`vis_core.read_floor_spectrum` (strict and
atomic); only a complete spectrum replaces the floor, and file names and header text are kept
as plain text (never markup). No view or widget is imported here.

Units: SI inside (m, Hz, kg, N/m, N·s/m); the gap target is entered in pm.
"""

from __future__ import annotations

import math

import param

import vis_core as vc
from app import limits
from app.state import DesignValueError, _fmt, _is_real, _show

#: Largest floor file accepted [bytes]: the server-wide upload limit (app/limits.py).
MAX_FLOOR_FILE_BYTES = limits.MAX_UPLOAD_BYTES  # STM_VIS_MAX_UPLOAD_BYTES
#: File names are shown cut to this many characters (plain text).
MAX_NAME_CHARS = 80

HEAD_F0_BOUNDS = (10.0, 1e7)  # [Hz] a floppy fixture to a MHz MEMS head
HEAD_Q_BOUNDS = (0.5, 1e4)  # [-] overdamped to a very sharp ring
TARGET_PM_BOUNDS = (1e-4, 1e7)  # [pm] 0.1 fm to 10 µm
CRITERIA = tuple(vc.FLOOR_CRITERIA)  # VC-A..G, ISO workshop/office
QUANTITIES = ("from file", "acceleration", "velocity", "displacement")
KINDS = ("from file", "psd", "third_octave_rms")


def inert(text, limit: int = MAX_NAME_CHARS) -> str:
    """Plain text for display: printable characters only, at most ``limit`` characters."""
    s = "".join(ch if ch.isprintable() else "\ufffd" for ch in str(text))
    return s if len(s) <= limit else s[: limit - 1] + "…"


def coerce_number(label, value, lo, hi, unit="", *, integer=False):
    """A finite number in [lo, hi] from text or a number; DesignValueError otherwise."""
    valid = f"{'an integer' if integer else 'a number'} from {_fmt(lo)} to {_fmt(hi)}{' ' + unit if unit else ''}"
    if isinstance(value, str):
        try:
            value = float(value.strip().replace("−", "-"))
        except ValueError:
            raise DesignValueError(label, value, valid) from None
    if value is None or isinstance(value, bool) or not _is_real(value):
        raise DesignValueError(label, value, valid)
    x = float(value)
    if not math.isfinite(x) or not lo <= x <= hi or (integer and x != int(x)):
        raise DesignValueError(label, value, valid)
    return int(x) if integer else x


class Inputs(param.Parameterized):
    """Validated inputs: subclasses list ``SPEC = {name: (label, unit)}`` of user-settable parameters."""

    SPEC: dict = {}

    error = param.String("", doc="Message of the last refused input ('' after an accepted one).")
    error_count = param.Integer(0, doc="Number of refused inputs so far.")
    revision = param.Integer(0, doc="Number of accepted changes; views watch this.")

    def submit(self, **changes) -> bool:
        """Apply user input atomically; on refusal keep the last good values and set ``error``."""
        try:
            clean = {name: self._coerce(name, value) for name, value in changes.items()}
            self._check(clean)
        except DesignValueError as exc:
            self.refuse(str(exc))
            return False
        self._apply(clean)
        return True

    def _apply(self, clean: dict) -> None:
        changed = {k: v for k, v in clean.items() if getattr(self, k) != v}
        self.param.update(**changed, error="")
        self.revision += 1

    def refuse(self, message: str) -> None:
        self.param.update(error=message, error_count=self.error_count + 1)

    def _coerce(self, name, value):
        if name not in self.SPEC:
            raise DesignValueError(repr(name), value, f"one of {sorted(self.SPEC)}")
        label, unit = self.SPEC[name]
        p = self.param[name]
        if isinstance(p, param.Selector):
            if value not in p.objects:
                raise DesignValueError(label, value, "one of " + ", ".join(map(str, p.objects)))
            return value
        if isinstance(p, param.Boolean):
            if not isinstance(value, bool):
                raise DesignValueError(label, value, "true or false")
            return value
        integer = isinstance(p, param.Integer)
        return coerce_number(label, value, *p.bounds, unit, integer=integer)

    def _check(self, clean: dict) -> None:
        """Cross-field checks of the candidate values (override)."""


class FloorInputs(Inputs):
    """Floor spectrum, STM head and gap target of the noise budget."""

    SPEC = {
        "floor_source": ("floor source", ""),
        "criterion": ("floor criterion", ""),
        "head_f0_hz": ("head resonance f0", "Hz"),
        "head_q": ("head Q", ""),
        "target_pm": ("gap-noise target", "pm"),
        "file_quantity": ("quantity of the file's values", ""),
        "file_kind": ("kind of the file's values", ""),
        "file_unit": ("unit of the file's values", ""),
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

    def _coerce(self, name, value):
        if name == "file_unit":
            if not isinstance(value, str) or len(value) > 40:
                raise DesignValueError("unit of the file's values", value, "a unit such as um/s, (m/s^2)^2/Hz (≤ 40 characters)")
            return value.strip()
        return super()._coerce(name, value)

    def _check(self, clean: dict) -> None:
        source = clean.get("floor_source", self.floor_source)
        if source == "file" and self.floor_file is None and "floor_file" not in clean:
            raise DesignValueError("floor source", "file", "a criterion until a spectrum file has been read")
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
        if self.floor_source == "file" and self.floor_file is not None:
            return self.floor_file
        return floor_for_criterion(self.criterion)

    def floor_key(self):
        """Hashable identity of the floor (for caches)."""
        if self.floor_source == "file" and self.floor_file is not None:
            return ("file", id(self.floor_file))
        return ("criterion", self.criterion)

    def _read(self, data: bytes, name: str, file_quantity, file_kind, file_unit) -> vc.FloorSpectrum:
        try:
            return vc.read_floor_spectrum(
                data,
                quantity=None if file_quantity == "from file" else file_quantity,
                kind=None if file_kind == "from file" else file_kind,
                unit=file_unit or None,
                max_bytes=MAX_FLOOR_FILE_BYTES,
                source=f"file {name}",
                label=None,
            )
        except (vc.DataFileError, vc.StackValueError) as exc:
            raise DesignValueError(f"floor file {name!r}", "its content", f"a floor spectrum CSV — {exc}") from None

    def load_file(self, data, filename) -> bool:
        """Read an uploaded floor spectrum; use it only if it was read completely."""
        name = inert(filename or "uploaded file")
        if data is None:
            return False
        if not isinstance(data, (bytes, bytearray)):
            self.refuse(f"File {name!r} was refused: expected the file's bytes.")
            return False
        if len(data) > MAX_FLOOR_FILE_BYTES:
            self.refuse(f"File {name!r} was refused: it has {len(data)} bytes, the limit is "
                        f"{MAX_FLOOR_FILE_BYTES} bytes (a floor spectrum CSV is far smaller).")
            return False
        try:
            spectrum = vc.read_floor_spectrum(
                bytes(data),
                quantity=None if self.file_quantity == "from file" else self.file_quantity,
                kind=None if self.file_kind == "from file" else self.file_kind,
                unit=self.file_unit or None,
                max_bytes=MAX_FLOOR_FILE_BYTES,
                source=f"file {name}",
            )
        except (vc.DataFileError, vc.StackValueError) as exc:
            self.refuse(f"File {name!r} was refused: {exc}. The floor was not changed.")
            return False
        label = spectrum.label if spectrum.label != "uploaded spectrum" else name
        spectrum = vc.FloorSpectrum(spectrum.freq_hz, spectrum.displacement_psd, label=inert(label, 60),
                                    source=spectrum.source, notes=spectrum.notes)
        self.param.update(floor_file=spectrum, file_name=name, file_bytes=bytes(data), floor_source="file", error="")
        self.revision += 1
        return True

    def describe(self) -> str:
        return self.floor().label


_CRITERION_CACHE: dict = {}


def floor_for_criterion(name: str) -> vc.FloorSpectrum:
    """The criterion's spectrum (shared between sessions: FloorSpectrum is immutable)."""
    if name not in _CRITERION_CACHE:
        _CRITERION_CACHE[name] = vc.criterion_spectrum(name)
    return _CRITERION_CACHE[name]


#: Rubber choices of the design search (measured = from the Rubber tab).
RUBBER_CHOICES = ("viton (paper: K 8.12e4, C 3.5)", "viton hysteretic (η 0.3)", "current design", "measured", "custom")
REQUIREMENTS = ("attenuation", "gap noise")
MAX_SEARCH_POINTS = 400  # plate masses tried (the search is masses × stages × ~4000 frequencies)


class SearchInputs(Inputs):
    """Inputs of the design search (vis_core.design_search)."""

    SPEC = {
        "rubber": ("rubber", ""),
        "stiffness": ("K of the rubber", "N/m"),
        "damping": ("C of the rubber", "N·s/m"),
        "loss_factor": ("η of the rubber", ""),
        "max_stages": ("max stages", ""),
        "max_total_mass_kg": ("max total mass", "kg"),
        "plate_min_kg": ("lightest plate", "kg"),
        "plate_max_kg": ("heaviest plate", "kg"),
        "n_plate_masses": ("plate masses tried", ""),
        "head_mass_kg": ("head mass on the top plate", "kg"),
        "requirement": ("requirement", ""),
        "attenuation_db": ("attenuation required", "dB"),
        "attenuation_hz": ("at frequency", "Hz"),
        "criterion": ("floor class", ""),
        "head_f0_hz": ("head resonance f0", "Hz"),
        "head_q": ("head Q", ""),
        "target_pm": ("gap-noise target", "pm"),
    }

    rubber = param.Selector(default=RUBBER_CHOICES[0], objects=list(RUBBER_CHOICES))
    stiffness = param.Number(8.12e4, bounds=(1.0, 1e6), doc="K [N/m] (custom rubber).")
    damping = param.Number(3.5, bounds=(0.0, 1e5), doc="C [N·s/m] (custom rubber).")
    loss_factor = param.Number(0.0, bounds=(0.0, 10.0), doc="η [-] (custom rubber).")
    max_stages = param.Integer(8, bounds=(1, 30))
    max_total_mass_kg = param.Number(5.0, bounds=(1e-3, 1e3))
    plate_min_kg = param.Number(0.01, bounds=(1e-4, 1e3))
    plate_max_kg = param.Number(1.0, bounds=(1e-4, 1e3))
    n_plate_masses = param.Integer(60, bounds=(2, MAX_SEARCH_POINTS))
    head_mass_kg = param.Number(0.0, bounds=(0.0, 1e2))
    requirement = param.Selector(default="attenuation", objects=list(REQUIREMENTS))
    attenuation_db = param.Number(120.0, bounds=(1.0, 600.0))
    attenuation_hz = param.Number(800.0, bounds=(0.1, 1e6))
    criterion = param.Selector(default="VC-C", objects=list(CRITERIA))
    head_f0_hz = param.Number(8000.0, bounds=HEAD_F0_BOUNDS)
    head_q = param.Number(10.0, bounds=HEAD_Q_BOUNDS)
    target_pm = param.Number(1.0, bounds=TARGET_PM_BOUNDS)

    def _check(self, clean: dict) -> None:
        lo = clean.get("plate_min_kg", self.plate_min_kg)
        hi = clean.get("plate_max_kg", self.plate_max_kg)
        if not lo < hi:
            raise DesignValueError("plate mass range", f"{_show(lo)} to {_show(hi)} kg", "a lightest plate below the heaviest")

    def rubber_properties(self, design_stack=None, measured=None) -> vc.RubberProperties:
        """The rubber searched with: a material, the design's element, a measurement, or custom."""
        choice = self.rubber
        if choice == RUBBER_CHOICES[0]:
            r = vc.MATERIALS["viton_toroidal_oliva1992"]
            return vc.RubberProperties(r.stiffness, r.damping, r.loss_factor)
        if choice == RUBBER_CHOICES[1]:
            r = vc.MATERIALS["viton_ligo_hysteretic"]
            return vc.RubberProperties(r.stiffness, r.damping, r.loss_factor)
        if choice == "current design":
            if design_stack is None:
                raise DesignValueError("rubber", choice, "a design to take the rubber from")
            s = design_stack
            return vc.RubberProperties(float(s.stiffnesses[-1]), float(s.dampings[-1]), float(s.loss_factors[-1]))
        if choice == "measured":
            if not measured:
                raise DesignValueError("rubber", "measured", "a measurement: upload force–deflection and ring-down "
                                       "files in the Rubber tab first")
            return vc.RubberProperties(measured["stiffness"], measured.get("damping", 0.0), measured.get("loss_factor", 0.0))
        return vc.RubberProperties(self.stiffness, self.damping, self.loss_factor)

    def limits(self) -> vc.DesignLimits:
        return vc.DesignLimits(
            max_stages=self.max_stages, max_total_mass_kg=self.max_total_mass_kg,
            plate_mass_range_kg=(self.plate_min_kg, self.plate_max_kg), n_plate_masses=self.n_plate_masses,
            head_mass_kg=self.head_mass_kg,
        )

    def requirement_object(self):
        if self.requirement == "attenuation":
            return vc.AttenuationRequirement(freq_hz=self.attenuation_hz, attenuation_db=self.attenuation_db)
        return vc.GapNoiseRequirement(floor=floor_for_criterion(self.criterion), head_f0_hz=self.head_f0_hz,
                                      head_q=self.head_q, target_m=self.target_pm * 1e-12)
