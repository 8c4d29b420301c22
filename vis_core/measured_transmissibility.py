"""A measured transmissibility of a built stack: read it, check it, or simulate one.

Builders measure the stack they built with two accelerometers (base and top plate) or an
accelerometer and a shaker, and a spectrum analyser that gives, per frequency line, the
magnitude of the transfer function, often its phase, and the (magnitude-squared)
coherence γ² between the two channels. :class:`MeasuredTransmissibility` holds that; the
readers below take it from a CSV file or from a universal file (UFF dataset 58, via
``pyuff``) and :func:`simulate_transmissibility_measurement` makes a synthetic one from a
known stack with the random error of a real H1 estimate.

CSV layout (UTF-8 text, ``#`` starts a comment line)::

    # label: stack B on the shaker, 2024-05-02
    # averages: 64
    frequency_Hz, magnitude_dB, phase_deg, coherence
    2.00, 0.011, -0.04, 0.998
    2.05, 0.012, -0.04, 0.998
    ...

* The header row is required: it names the columns. The first is the frequency [Hz]
  (strictly increasing, > 0). A magnitude column is required: ``magnitude_dB`` (any name
  with ``dB``) or a linear ``magnitude`` (``mag``, ``ratio``, ``linear``, ``|T|``, > 0).
  Optional: ``phase_deg`` or ``phase_rad``, and ``coherence`` (``coh``, ``gamma2``, γ²,
  each within 0–1). Any order after the frequency; each at most once.
* ``# averages: N`` (optional) is the number of averages of the estimate; with it the fit
  can compare its residual with the random error it expects.
* Delimiters: comma, semicolon, tab or blanks.

Reading is atomic and bounded, exactly as for floor spectra (:mod:`vis_core.spectrum_file`,
whose text checks are shared): the result is a complete measurement or a
:class:`~vis_core.errors.DataFileError` naming the line (from 1) and the column — wrong
columns, a frequency that does not increase, a coherence outside 0–1, NaN, an empty,
binary or oversized file — never half a measurement.

Random error of a measured transfer function
--------------------------------------------
For an H1 estimate averaged over n_d records, the normalised random error of the
magnitude is ε = √(1 − γ²) / (|γ| √(2 n_d)) (Bendat and Piersol, *Random Data*, 4th ed.,
Wiley 2010, Sec. 9.3, Eq. 9.73), so the standard deviation of ln|H| is ε. This is what
makes the coherence the weight of a fit (:mod:`vis_core.model_fit`).
"""

from __future__ import annotations

import os
import re
import tempfile
import unicodedata
from dataclasses import dataclass, field

import numpy as np

from . import validation as _v
from .errors import DataFileError, StackValueError
from .spectrum_file import (
    _NUMBER,
    DEFAULT_MAX_BYTES,
    MAX_NOTES,
    _decode,
    _detect_delimiter,
    _inert,
    _parse_number,
    _split,
    data_lines,
)
from .stack import Stack
from .transmissibility import _check_stack, frequency_response
from .wording import count, number

#: Coherence is capped at 1 − COHERENCE_CAP_GAP when turned into a random error: a
#: coherence of exactly 1 would claim a point with no error at all and take the whole fit.
#: With the cap, no point weighs more than 100× one at γ² = 0.99.
COHERENCE_CAP_GAP = 1e-4

#: The most averages a file may claim (any real analyser stays far below).
MAX_AVERAGES = 1_000_000

_COLUMN_KINDS = ("frequency", "magnitude_db", "magnitude", "phase_deg", "phase_rad", "coherence")


@dataclass(frozen=True, eq=False)
class MeasuredTransmissibility:
    """A measured transmissibility |X/Y0| of one stage, with optional phase and coherence.

    Attributes
    ----------
    freq_hz : ndarray, shape (m,)
        Frequencies [Hz], > 0, strictly increasing, m ≥ 2.
    magnitude : ndarray, shape (m,)
        |X/Y0| [-], > 0 (linear).
    phase_deg : ndarray, shape (m,)
        Phase [deg] as given; NaN everywhere when the measurement has none (``has_phase``).
    coherence : ndarray, shape (m,)
        Magnitude-squared coherence γ² [-] within 0–1; 1 everywhere when none was given
        (``has_coherence``).
    has_phase, has_coherence : bool
        Whether the measurement carried a phase and a coherence.
    averages : int or None
        Number of averages n_d of the estimate, if known.
    label : str
        Name for display (plain text, never markup).
    source : str
        Provenance: the file and what it said.
    notes : tuple of str
        Inert header text of the file (plain text, for display only).
    lines : ndarray of int, shape (m,)
        Line of the file holding each point (0 when made from arrays).
    """

    freq_hz: np.ndarray
    magnitude: np.ndarray
    phase_deg: np.ndarray
    coherence: np.ndarray
    has_phase: bool = False
    has_coherence: bool = False
    averages: int | None = None
    label: str = "measured transmissibility"
    source: str = ""
    notes: tuple = field(default=())
    lines: np.ndarray | None = None

    def __post_init__(self):
        f = _v.as_float_array("freq_hz", self.freq_hz, ndim=1)
        if f.size < 2:
            raise StackValueError("freq_hz", self.freq_hz, "at least 2 frequencies")
        if np.any(f <= 0) or np.any(np.diff(f) <= 0):
            raise StackValueError("freq_hz", self.freq_hz, "frequencies > 0 in strictly increasing order [Hz]")
        _v.at_most("freq_hz", f, _v.MAX_FREQUENCY_HZ, self.freq_hz, "Hz")
        _v.check_grid_size("freq_hz", f.size)
        mag = _v.as_float_array("magnitude", self.magnitude, ndim=1)
        if mag.shape != f.shape:
            raise StackValueError("magnitude", count(mag.size, "value"), f"one value per frequency ({f.size})")
        if np.any(mag <= 0):
            raise StackValueError("magnitude", self.magnitude, "values > 0 (a linear |X/Y0|)")
        phase = np.asarray(self.phase_deg, dtype=float)
        if phase.shape != f.shape:
            raise StackValueError("phase_deg", count(phase.size, "value"), f"one value per frequency ({f.size})")
        if self.has_phase and not np.all(np.isfinite(phase)):
            raise StackValueError("phase_deg", self.phase_deg, "finite numbers [deg]")
        coh = _v.as_float_array("coherence", self.coherence, ndim=1)
        if coh.shape != f.shape:
            raise StackValueError("coherence", count(coh.size, "value"), f"one value per frequency ({f.size})")
        if np.any(coh < 0) or np.any(coh > 1):
            raise StackValueError("coherence", self.coherence, "values within 0–1 (magnitude-squared coherence)")
        if self.averages is not None:
            _v.as_positive_int("averages", self.averages, maximum=MAX_AVERAGES)
        lines = np.zeros(f.size, dtype=int) if self.lines is None else np.asarray(self.lines, dtype=int)
        if lines.shape != f.shape:
            raise StackValueError("lines", count(lines.size, "value"), f"one line number per frequency ({f.size})")
        for name, arr in (
            ("freq_hz", f),
            ("magnitude", mag),
            ("phase_deg", phase),
            ("coherence", coh),
            ("lines", lines),
        ):
            arr = np.array(arr, copy=True)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "has_phase", bool(self.has_phase))
        object.__setattr__(self, "has_coherence", bool(self.has_coherence))
        object.__setattr__(self, "averages", None if self.averages is None else int(self.averages))
        object.__setattr__(self, "label", _inert(str(self.label)))
        object.__setattr__(self, "source", _inert(str(self.source)))
        object.__setattr__(self, "notes", tuple(_inert(str(x)) for x in self.notes))

    # -- construction from arrays -----------------------------------------------------
    @classmethod
    def from_arrays(
        cls,
        freq_hz,
        *,
        magnitude_db=None,
        magnitude=None,
        phase_deg=None,
        coherence=None,
        averages=None,
        label="measured transmissibility",
        source="arrays",
    ) -> MeasuredTransmissibility:
        """A measurement from arrays: give exactly one of ``magnitude_db`` [dB] or ``magnitude`` [-]."""
        f = _v.as_float_array("freq_hz", freq_hz, ndim=1)
        if (magnitude_db is None) == (magnitude is None):
            raise StackValueError("magnitude_db/magnitude", (magnitude_db, magnitude), "exactly one of the two")
        if magnitude_db is not None:
            db = _v.as_float_array("magnitude_db", magnitude_db, ndim=1)
            if db.shape != f.shape:
                raise StackValueError("magnitude_db", count(db.size, "value"), f"one value per frequency ({f.size})")
            with np.errstate(under="ignore", over="ignore"):
                mag = 10.0 ** (db / 20.0)
            if not np.all((mag > 0) & np.isfinite(mag)):
                raise StackValueError("magnitude_db", magnitude_db, "dB values within ±6000 dB (representable)")
        else:
            mag = magnitude
        has_phase = phase_deg is not None
        has_coh = coherence is not None
        n = f.size
        return cls(
            freq_hz=f,
            magnitude=mag,
            phase_deg=np.full(n, np.nan) if not has_phase else _v.as_float_array("phase_deg", phase_deg, ndim=1),
            coherence=np.ones(n) if not has_coh else coherence,
            has_phase=has_phase,
            has_coherence=has_coh,
            averages=averages,
            label=label,
            source=source,
        )

    # -- derived ----------------------------------------------------------------------
    @property
    def magnitude_db(self) -> np.ndarray:
        """20·log10|X/Y0| [dB]."""
        return 20.0 * np.log10(self.magnitude)

    def __len__(self) -> int:
        return int(self.freq_hz.size)

    def log_magnitude_sigma(self, averages: int | None = None) -> np.ndarray:
        """Standard deviation of ln|H| per point [-] (Bendat and Piersol, Eq. 9.73).

        σ = √(1 − γ²) / (γ √(2 n_d)), with γ² capped at 1 − :data:`COHERENCE_CAP_GAP`;
        inf where γ² = 0 (the point carries no information). ``averages`` (n_d) defaults to
        the file's; without either, n_d = 1 (only the relative sizes then mean anything).
        Without a coherence, every point has the same σ.
        """
        nd = self.averages if averages is None else _v.as_positive_int("averages", averages, maximum=MAX_AVERAGES)
        nd = 1 if nd is None else nd
        g2 = np.minimum(self.coherence, 1.0 - COHERENCE_CAP_GAP) if self.has_coherence else np.full(len(self), 0.5)
        with np.errstate(divide="ignore"):
            return np.sqrt((1.0 - g2) / (2.0 * nd * g2))

    def to_records(self) -> list[dict]:
        """One plain dict per point (for tables, JSON and the page's overlay)."""
        db = self.magnitude_db
        return [
            {
                "freq_hz": float(self.freq_hz[i]),
                "magnitude_db": float(db[i]),
                "phase_deg": float(self.phase_deg[i]) if self.has_phase else None,
                "coherence": float(self.coherence[i]) if self.has_coherence else None,
            }
            for i in range(len(self))
        ]


# -- CSV --------------------------------------------------------------------------------
def _column_kind(name: str, line: int) -> str:
    text = unicodedata.normalize("NFKC", name).strip().lower()
    text = text.replace("γ", "gamma").replace("²", "2").replace(" ", "_")
    if not text:
        raise DataFileError("empty column name in the header", line=line)
    if "khz" in text:
        raise DataFileError("frequency must be given in Hz (not kHz)", line=line, column=_inert(name)[:60])
    if "phase" in text or text.startswith(("arg", "phi")):
        if "deg" in text or "°" in text:
            return "phase_deg"
        if "rad" in text:
            return "phase_rad"
        raise DataFileError(
            "the phase column needs its unit: name it phase_deg or phase_rad", line=line, column=_inert(name)[:60]
        )
    if "coh" in text or "gamma" in text:
        return "coherence"
    if "db" in text:
        return "magnitude_db"
    if any(word in text for word in ("mag", "ratio", "lin", "|t|", "abs", "transmissib", "amplitude")):
        return "magnitude"
    if "freq" in text or text in ("f", "f_hz", "hz") or text.endswith("_hz") or text.endswith("[hz]"):
        return "frequency"
    raise DataFileError(
        "unknown column: expected frequency_Hz, magnitude_dB (or a linear magnitude), "
        "phase_deg or phase_rad, coherence",
        line=line,
        column=_inert(name)[:60],
    )


def _meta_comment(body: str, meta: dict, line: int) -> None:
    for part in re.split(r"[;,]", body):
        key, sep, value = part.partition(":")
        if not sep:
            continue
        key, value = key.strip().lower(), value.strip()
        if key == "label":
            meta.setdefault("label", _inert(value))
        elif key in ("averages", "average", "n_averages"):
            if not re.fullmatch(r"\d{1,7}", value) or int(value) < 1 or int(value) > MAX_AVERAGES:
                raise DataFileError(
                    f"averages must be a whole number from 1 to {MAX_AVERAGES}, found {_inert(value)[:40]!r}", line=line
                )
            if "averages" in meta and meta["averages"] != int(value):
                raise DataFileError(
                    f"averages given twice with different values: {meta['averages']} and {value}", line=line
                )
            meta["averages"] = int(value)


def read_transmissibility_csv(
    data, *, max_bytes: int = DEFAULT_MAX_BYTES, label: str | None = None, source: str = "uploaded file"
) -> MeasuredTransmissibility:
    """Parse a measured transmissibility from CSV text or bytes (layout in the module docstring).

    Parameters
    ----------
    data : bytes or str
        The file's content.
    max_bytes : int
        Refuse larger inputs [bytes]; default 2 MB (:data:`vis_core.spectrum_file.DEFAULT_MAX_BYTES`).
    label : str, optional
        Name for display; default the file's ``# label:`` or "measured transmissibility".
    source : str
        Provenance recorded in the result (e.g. the file name), as plain text.

    Returns
    -------
    MeasuredTransmissibility

    Raises
    ------
    DataFileError
        For anything that is not a complete, valid measurement, with line and column.
    """
    if isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes < 1:
        raise StackValueError("max_bytes", max_bytes, "an integer ≥ 1 [bytes]")
    text = _decode(data, max_bytes)
    meta: dict = {}
    notes: list[str] = []
    names: list[str] = []
    kinds: list[str] = []
    delimiter: str | None = None
    columns: dict[str, list[float]] = {}
    lines: list[int] = []
    for lineno, line in data_lines(text, notes, lambda body, at: _meta_comment(body, meta, at)):
        if not kinds:
            delimiter = _detect_delimiter(line)
            cells = _split(line, delimiter)
            if _NUMBER.fullmatch(cells[0]):
                raise DataFileError(
                    "a header row naming the columns must come first, e.g. "
                    "'frequency_Hz, magnitude_dB, phase_deg, coherence'",
                    line=lineno,
                )
            kinds = [_column_kind(c, lineno) for c in cells]
            names = [_inert(c)[:60] for c in cells]
            if kinds[0] != "frequency":
                raise DataFileError("the first column must be the frequency in Hz", line=lineno, column=names[0])
            for kind in set(kinds):
                if kinds.count(kind) > 1:
                    raise DataFileError(
                        f"two {kind} columns: give each at most once",
                        line=lineno,
                        column=names[kinds.index(kind, kinds.index(kind) + 1)],
                    )
            if "magnitude_db" in kinds and "magnitude" in kinds:
                raise DataFileError(
                    "both a dB and a linear magnitude column: give one",
                    line=lineno,
                    column=names[kinds.index("magnitude")],
                )
            if "magnitude_db" not in kinds and "magnitude" not in kinds:
                raise DataFileError("no magnitude column: add magnitude_dB (or a linear magnitude)", line=lineno)
            if "phase_deg" in kinds and "phase_rad" in kinds:
                raise DataFileError("two phase columns: give one", line=lineno, column=names[kinds.index("phase_rad")])
            columns = {k: [] for k in kinds}
            if len(notes) < MAX_NOTES:
                notes.append(_inert(line))
            continue
        cells = _split(line, delimiter)
        if len(cells) != len(kinds):
            raise DataFileError(f"expected {len(kinds)} values ({', '.join(names)}), found {len(cells)}", line=lineno)
        row = {}
        for cell, kind, name in zip(cells, kinds, names):
            row[kind] = _parse_number(cell, lineno, name)
        f = row["frequency"]
        name_f = names[0]
        if f <= 0:
            raise DataFileError(f"frequency must be > 0 Hz, found {cells[0][:40]}", line=lineno, column=name_f)
        if f > _v.MAX_FREQUENCY_HZ:
            raise DataFileError(f"frequency must be ≤ {number(_v.MAX_FREQUENCY_HZ, 6)} Hz", line=lineno, column=name_f)
        if columns["frequency"] and f <= columns["frequency"][-1]:
            raise DataFileError(
                f"frequencies must increase strictly: {cells[0][:40]} Hz follows {number(columns['frequency'][-1], 6)} Hz",
                line=lineno,
                column=name_f,
            )
        if "magnitude" in row and row["magnitude"] <= 0:
            raise DataFileError(
                f"a linear magnitude must be > 0, found {cells[kinds.index('magnitude')][:40]}",
                line=lineno,
                column=names[kinds.index("magnitude")],
            )
        if "magnitude_db" in row and abs(row["magnitude_db"]) > 6000:
            raise DataFileError(
                "a magnitude beyond ±6000 dB is not a measurement",
                line=lineno,
                column=names[kinds.index("magnitude_db")],
            )
        if "coherence" in row and not 0.0 <= row["coherence"] <= 1.0:
            raise DataFileError(
                f"coherence must be within 0–1 (magnitude-squared coherence), found "
                f"{cells[kinds.index('coherence')][:40]}",
                line=lineno,
                column=names[kinds.index("coherence")],
            )
        for kind, value in row.items():
            columns[kind].append(value)
        lines.append(lineno)
    if not kinds:
        raise DataFileError("no header and no data rows: expected 'frequency_Hz, magnitude_dB, ...' and rows")
    if not lines:
        raise DataFileError("no data rows after the header")
    if len(lines) < 2:
        raise DataFileError("only one data row: a measurement needs at least 2 frequencies", line=lines[0])
    freq = np.asarray(columns["frequency"])
    if "magnitude_db" in columns:
        mag = 10.0 ** (np.asarray(columns["magnitude_db"]) / 20.0)
        mag_name = names[kinds.index("magnitude_db")]
    else:
        mag = np.asarray(columns["magnitude"])
        mag_name = names[kinds.index("magnitude")]
    phase = np.full(freq.size, np.nan)
    if "phase_deg" in columns:
        phase = np.asarray(columns["phase_deg"])
    elif "phase_rad" in columns:
        phase = np.degrees(np.asarray(columns["phase_rad"]))
    has_coh = "coherence" in columns
    coh = np.asarray(columns["coherence"]) if has_coh else np.ones(freq.size)
    described = ", ".join(names)
    return MeasuredTransmissibility(
        freq_hz=freq,
        magnitude=mag,
        phase_deg=phase,
        coherence=coh,
        has_phase="phase_deg" in columns or "phase_rad" in columns,
        has_coherence=has_coh,
        averages=meta.get("averages"),
        label=label if label is not None else meta.get("label", "measured transmissibility"),
        source=f"{source}: CSV columns {described} (magnitude from {mag_name})",
        notes=tuple(notes),
        lines=np.asarray(lines),
    )


# -- UFF dataset 58 -----------------------------------------------------------------------
#: UFF 58 record 6, field 1 (function type): the kinds read as a transmissibility, and coherence.
UFF_TRANSFER_TYPES = {4: "frequency response function", 5: "transmissibility"}
UFF_COHERENCE_TYPE = 6
#: UFF "specific data type" codes of kinematic quantities (records 9 and 10).
_UFF_KINEMATIC = {8: "displacement", 11: "velocity", 12: "acceleration"}
_UFF_UNKNOWN = {0, 1}
_UFF_NAMES = {
    2: "stress",
    3: "strain",
    5: "temperature",
    6: "heat flux",
    8: "displacement",
    9: "reaction force",
    11: "velocity",
    12: "acceleration",
    13: "excitation force",
    15: "pressure",
    16: "mass",
    17: "time",
    18: "frequency",
    19: "rpm",
    20: "order",
}


def _uff_block_lines(text: str) -> list[int]:
    """1-based line numbers of the '    -1' line opening each block, as pyuff pairs them."""
    tags = [i for i, line in enumerate(text.splitlines(), start=1) if line.rstrip() == "    -1"]
    return tags[0::2][: len(tags) // 2]


def _points_per_line(ord_type: int, even: bool) -> tuple[int, int]:
    """(values per point, values per line) of an ASCII dataset 58 body."""
    complex_ = ord_type in (5, 6)
    per_point = (2 if complex_ else 1) + (0 if even else 1)
    if ord_type in (2, 5):
        return per_point, 6  # 6E13.5
    if not even and complex_:
        return per_point, 3  # E13.5, 2E20.12
    return per_point, 4  # 4E20.12 or 2(E13.5, E20.12)


def read_transmissibility_uff(
    data,
    *,
    index: int | None = None,
    max_bytes: int = DEFAULT_MAX_BYTES,
    label: str | None = None,
    source: str = "uploaded file",
) -> MeasuredTransmissibility:
    """Read a transmissibility from a universal file (ASCII UFF, dataset 58) with ``pyuff``.

    The first dataset 58 of function type 4 (frequency response function) or 5
    (transmissibility) is taken, or the ``index``-th of them (0-based); its ordinate and
    denominator must be the same kinematic quantity (displacement, velocity or acceleration,
    or unspecified), so that it is a transmissibility and not, say, an accelerance. A
    coherence dataset (type 6) on the same frequencies is attached when present. The phase
    is unwrapped along frequency from the first line (the file holds principal values). A 0 Hz
    line, which carries no transmissibility, is left out and said so in ``notes``.

    Parameters
    ----------
    data : bytes or str
        The file's content.
    index : int, optional
        Which transfer-function dataset to read (0-based, among types 4 and 5).
    max_bytes, label, source
        As :func:`read_transmissibility_csv`.

    Raises
    ------
    DataFileError
        With the line where the offending dataset or value sits.
    """
    if isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes < 1:
        raise StackValueError("max_bytes", max_bytes, "an integer ≥ 1 [bytes]")
    if index is not None and (isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0):
        raise StackValueError("index", index, "None or an integer ≥ 0 (which dataset 58 of type 4 or 5)")
    text = _decode(data, max_bytes, universal=True)
    import pyuff  # imported here: only UFF reading needs it

    starts = _uff_block_lines(text)
    with tempfile.TemporaryDirectory(prefix="stm-vis-uff-") as tmp:
        path = os.path.join(tmp, "upload.uff")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
        try:
            uff = pyuff.UFF(path)
            types = [int(t) for t in uff.get_set_types()]
        except Exception as exc:  # pyuff raises bare Exception for any malformed file
            raise DataFileError(f"not a readable universal file: {_inert(str(exc))[:120]}") from None
        if 58 not in types:
            raise DataFileError(
                "no dataset 58 (function at nodal DOF) in the universal file"
                + (f"; found datasets {sorted(set(types))[:10]}" if types else ""),
                line=1,
            )
        sets = []
        for i, t in enumerate(types):
            if t != 58:
                continue
            start = starts[i] if i < len(starts) else None
            try:
                dset = uff.read_sets(i)
            except Exception as exc:  # pyuff: bare Exception on a malformed dataset
                raise DataFileError(f"dataset 58 cannot be read: {_inert(str(exc))[:120]}", line=start) from None
            sets.append((start, dset))
    transfers = [(s, d) for s, d in sets if int(d.get("func_type", -1)) in UFF_TRANSFER_TYPES]
    if not transfers:
        found = sorted({int(d.get("func_type", -1)) for _, d in sets})
        raise DataFileError(
            f"no dataset 58 of function type 4 (FRF) or 5 (transmissibility); found types {found}", line=sets[0][0]
        )
    k = 0 if index is None else int(index)
    if k >= len(transfers):
        raise StackValueError(
            "index", index, f"0 to {len(transfers) - 1} (the file has {len(transfers)} transfer-function datasets)"
        )
    start, dset = transfers[k]
    f, h = _uff_values(dset, start, "transfer function")
    ord_t = int(dset.get("ordinate_spec_data_type", 0))
    den_t = int(dset.get("orddenom_spec_data_type", 0))
    if not (
        (ord_t in _UFF_UNKNOWN and den_t in _UFF_UNKNOWN)
        or (ord_t == den_t and ord_t in _UFF_KINEMATIC)
        or (ord_t in _UFF_KINEMATIC and den_t in _UFF_UNKNOWN)
        or (den_t in _UFF_KINEMATIC and ord_t in _UFF_UNKNOWN)
    ):
        raise DataFileError(
            f"not a transmissibility: {_UFF_NAMES.get(ord_t, f'type {ord_t}')} per "
            f"{_UFF_NAMES.get(den_t, f'type {den_t}')} (records 9–10 must be the same motion quantity)",
            line=None if start is None else start + 10,
        )
    abs_t = int(dset.get("abscissa_spec_data_type", 0))
    if abs_t not in _UFF_UNKNOWN | {18}:
        raise DataFileError(
            f"the abscissa is {_UFF_NAMES.get(abs_t, f'type {abs_t}')}, not frequency",
            line=None if start is None else start + 9,
        )
    notes = [
        _inert(str(dset.get(key, "")))
        for key in ("id1", "id2", "id3", "id4", "id5")
        if str(dset.get(key, "")).strip() not in ("", "NONE")
    ]
    keep = f > 0
    if not keep[0] and f.size > 1:
        notes.append("the 0 Hz line was left out (a transmissibility is defined for f > 0)")
    lines = _uff_lines(dset, start, f.size)
    f, h, lines = f[keep], h[keep], lines[keep]
    if np.any(f <= 0):
        i = int(np.argmax(f <= 0))
        raise DataFileError(f"frequency must be > 0 Hz, found {number(f[i], 6)}", line=lines[i], column="abscissa")
    mag = np.abs(h)
    if np.any(mag <= 0):
        i = int(np.argmax(mag <= 0))
        raise DataFileError(
            f"magnitude 0 at {number(f[i], 6)} Hz: a transmissibility must be > 0 to be shown in dB",
            line=lines[i],
            column="ordinate",
        )
    coh = np.ones(f.size)
    has_coh = False
    for c_start, c in sets:
        if int(c.get("func_type", -1)) != UFF_COHERENCE_TYPE:
            continue
        cf, cv = _uff_values(c, c_start, "coherence")
        c_lines = _uff_lines(c, c_start, cf.size)
        ck = cf > 0
        cf, cv, c_lines = cf[ck], cv[ck].real, c_lines[ck]
        if cf.shape != f.shape or not np.allclose(cf, f, rtol=1e-6, atol=0):
            raise DataFileError(
                f"the coherence dataset has {count(cf.size, 'line')} at other frequencies than the transfer function's {f.size}",
                line=c_start,
            )
        bad = (cv < 0) | (cv > 1)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise DataFileError(
                f"coherence must be within 0–1, found {number(cv[i], 6)} at {number(cf[i], 6)} Hz",
                line=c_lines[i],
                column="ordinate",
            )
        coh, has_coh = cv, True
        break
    kind = UFF_TRANSFER_TYPES[int(dset["func_type"])]
    return MeasuredTransmissibility(
        freq_hz=f,
        magnitude=mag,
        phase_deg=np.degrees(np.unwrap(np.angle(h))) if np.iscomplexobj(h) else np.full(f.size, np.nan),
        coherence=coh,
        has_phase=bool(np.iscomplexobj(h)),
        has_coherence=has_coh,
        averages=None,
        label=label if label is not None else (notes[0] if notes else "measured transmissibility"),
        source=f"{source}: UFF dataset 58 ({kind}) at line {start}",
        notes=tuple(notes[:MAX_NOTES]),
        lines=lines,
    )


def _uff_values(dset: dict, start: int | None, what: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        f = np.asarray(dset["x"], dtype=float)
        h = np.asarray(dset["data"])
    except (KeyError, TypeError, ValueError):
        raise DataFileError(f"the {what} dataset has no readable values", line=start) from None
    n_header = int(dset.get("num_pts", f.size))
    if f.size < 2 or h.shape != f.shape:
        raise DataFileError(
            f"the {what} dataset holds {count(f.size, 'value')}: a measurement needs at least 2", line=start
        )
    if n_header != f.size:
        raise DataFileError(
            f"the {what} dataset says {n_header} points (record 7) but holds {f.size}",
            line=None if start is None else start + 8,
        )
    lines = _uff_lines(dset, start, f.size)
    finite = np.isfinite(f) & np.isfinite(h)
    if not np.all(finite):
        i = int(np.argmax(~finite))
        raise DataFileError(f"{what}: value at point {i + 1} is not a finite number", line=lines[i])
    if np.any(np.diff(f) <= 0):
        i = int(np.argmax(np.diff(f) <= 0)) + 1
        raise DataFileError(
            f"frequencies must increase strictly: {number(f[i], 6)} Hz follows {number(f[i - 1], 6)} Hz",
            line=lines[i],
            column="abscissa",
        )
    return f, h


def _uff_lines(dset: dict, start: int | None, n: int) -> np.ndarray:
    """Line of each point of an ASCII dataset 58 (data start 13 lines after the opening '-1')."""
    if start is None:
        return np.zeros(n, dtype=int)
    per_point, per_line = _points_per_line(int(dset.get("ord_data_type", 4)), bool(dset.get("abscissa_spacing", 0)))
    return start + 13 + (np.arange(n) * per_point) // per_line


def read_transmissibility(data, *, file_format: str = "auto", **kwargs) -> MeasuredTransmissibility:
    """Read a measured transmissibility, CSV or UFF (``file_format="auto"``: a file whose
    first non-blank line is ``-1`` is a universal file). Keywords as the two readers."""
    if file_format not in ("auto", "csv", "uff"):
        raise StackValueError("file_format", file_format, "one of 'auto', 'csv', 'uff'")
    if file_format == "auto":
        head = data[:4096] if isinstance(data, (bytes, bytearray, str)) else b""
        head = head.decode("utf-8", "replace") if isinstance(head, (bytes, bytearray)) else head
        first = next((ln.strip() for ln in head.splitlines() if ln.strip()), "")
        file_format = "uff" if first == "-1" else "csv"
    reader = read_transmissibility_uff if file_format == "uff" else read_transmissibility_csv
    return reader(data, **kwargs)


# -- synthetic measurements -------------------------------------------------------------------
def simulate_transmissibility_measurement(
    stack: Stack,
    freq_hz,
    *,
    averages: int = 64,
    noise_floor_db: float = -100.0,
    relative_noise_db: float = -30.0,
    stage: int = -1,
    seed=None,
    label: str = "simulated measurement",
) -> MeasuredTransmissibility:
    """A synthetic measured transmissibility of ``stack``: an H1 estimate from simulated records.

    Each frequency line of each of ``averages`` records carries a base motion X ~ CN(0, 1)
    (a broadband shaker) and a top-sensor signal Y = T·(X + √ρ_rel·N₁) + √ρ_out·N₂, with
    N₁, N₂ ~ CN(0, 1) independent of X: ``noise_floor_db`` = 10·log10 ρ_out is the top
    sensor's own noise relative to the base motion, ``relative_noise_db`` = 10·log10 ρ_rel
    motion the stack passes on from sources the base sensor does not see (ambient vibration),
    which keeps the coherence below 1/(1 + ρ_rel) where the response is strong. The analyser's estimates follow from the
    averaged spectra, H1 = G_xy/G_xx and γ² = |G_xy|²/(G_xx G_yy) (Bendat and Piersol,
    *Random Data*, 4th ed., Wiley 2010, Sec. 9.1): so the magnitude scatters by
    √((1 − γ²)/(2 n_d γ²)) (their Eq. 9.73), the coherence has its own estimation error and
    bias, and where the response sinks below the sensor noise the "measurement" is that
    noise, with a coherence near 1/n_d. Only random errors: the base sensor is exact, the
    sensors are calibrated and the lines resolve every peak (no bias errors).

    Parameters
    ----------
    stack : Stack
        The true stack.
    freq_hz : array_like, shape (m,)
        Frequency lines [Hz], strictly increasing, > 0.
    averages : int
        n_d, the number of averaged records (default 64; averages × lines ≤ 2e7).
    noise_floor_db : float
        Top-sensor noise relative to the base motion [dB] (default −100 dB: a good seismic
        accelerometer on a shaker table).
    relative_noise_db : float
        Unseen base motion relative to the excitation [dB] (default −30 dB: coherence ≤ 0.999).
    stage : int
        Which stage the top sensor sits on (default −1, the top).
    seed : int, numpy SeedSequence or Generator, optional
        For a reproducible measurement.
    """
    stack = _check_stack(stack)
    f = _v.frequencies("freq_hz", freq_hz)
    if f.size < 2 or np.any(np.diff(f) <= 0):
        raise StackValueError("freq_hz", freq_hz, "at least 2 frequencies in strictly increasing order [Hz]")
    nd = _v.as_positive_int("averages", averages, maximum=MAX_AVERAGES)
    _v.check_grid_size("averages × freq_hz", nd * f.size)
    out_db = _v.finite_scalar("noise_floor_db", noise_floor_db)
    rel_db = _v.finite_scalar("relative_noise_db", relative_noise_db)
    rng = np.random.default_rng(seed)
    resp = frequency_response(stack, f, stage)
    log_t = resp.magnitude_db[0] / 20.0 * np.log(10.0)  # ln|T|, exact below underflow

    def cn(shape):
        return (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2.0)

    x = cn((nd, f.size))
    # everything relative to T (Y/T), so that −300 dB stays exact; the sensor noise over |T|
    # is capped at 1e150 where the line is nothing but noise anyway (γ² ≈ 1/n_d)
    noise_over_t = np.exp(np.minimum(out_db / 20.0 * np.log(10.0) - log_t, np.log(1e150)))
    y_over_t = x + 10.0 ** (rel_db / 20.0) * cn((nd, f.size)) + noise_over_t * cn((nd, f.size))
    gxx = np.mean(np.abs(x) ** 2, axis=0)
    gyy = np.mean(np.abs(y_over_t) ** 2, axis=0)
    gxy = np.mean(np.conj(x) * y_over_t, axis=0)
    h1_over_t = gxy / gxx
    g2 = np.clip(np.abs(gxy) ** 2 / (gxx * gyy), 0.0, 1.0)
    return MeasuredTransmissibility(
        freq_hz=f,
        magnitude=np.exp(log_t + np.log(np.abs(h1_over_t))),
        phase_deg=resp.phase_deg[0] + np.degrees(np.angle(h1_over_t)),
        coherence=g2,
        has_phase=True,
        has_coherence=True,
        averages=nd,
        label=label,
        source=(
            f"simulated H1 estimate of {stack!r}, {nd} averages, top-sensor noise {number(out_db, 6)} dB re base motion, "
            f"relative noise {number(rel_db, 6)} dB (vis_core.measured_transmissibility)"
        ),
    )
