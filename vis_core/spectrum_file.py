"""Read a measured floor spectrum from an uploaded CSV file.

Accepted layout (UTF-8 text, ``#`` starts a comment line)::

    # quantity: velocity; kind: third_octave_rms; unit: um/s
    # label: lab 2.14, night
    frequency_Hz, velocity_um/s_rms
    1.0, 3.1
    1.25, 2.9
    ...

* Two columns: frequency [Hz] (strictly increasing, > 0) and one value per row.
* ``quantity``: acceleration, velocity or displacement.
* ``kind``: ``psd`` (one-sided power spectral density, unit²/Hz) or
  ``third_octave_rms`` (rms in the one-third-octave band centred on each frequency).
* ``unit``: e.g. ``m``, ``um``, ``nm``; ``m/s``, ``mm/s``, ``um/s``; ``m/s^2``, ``g``, ``mg``;
  PSDs as ``(um/s)^2/Hz``, ``m^2/Hz``, ``g^2/Hz``, ``m^2/s^4/Hz``.
  ``µ``/``μ``/``u`` and ``²``/``^2``/``2`` are all understood.

Each of these may come from a ``# key: value`` comment, from the second column's
name (``velocity_um/s_rms``, ``displacement_psd_m^2/Hz``, ``acceleration_g^2/Hz``), or
from the caller; the caller's value wins, but a conflict with the file is an error.
Delimiters: comma, semicolon, tab or blanks (detected from the first data row).

Reading is atomic: the result is a complete :class:`~vis_core.floor.FloorSpectrum`
or a :class:`~vis_core.errors.DataFileError` naming what is wrong and where (line
number from 1, column name); never a half-read spectrum. Header text is kept only
as plain, length-limited text (``FloorSpectrum.notes``) and never interpreted.
"""

from __future__ import annotations

import re
import unicodedata

import numpy as np

from .constants import TWO_PI
from .errors import DataFileError, StackValueError
from .floor import (
    QUANTITY_ORDER,
    THIRD_OCTAVE_BANDWIDTH_RATIO,
    FloorSpectrum,
)
from .wording import number, size_and_limit

#: Default upper limit on an uploaded file [bytes]: a 1/3-octave or PSD file of even
#: 50 000 rows is < 2 MB; beyond that it is not a floor spectrum (and costs memory).
DEFAULT_MAX_BYTES = 2_000_000

#: At most this many header/comment lines, each cut to NOTE_MAX_CHARS, are kept as notes.
MAX_NOTES = 20
NOTE_MAX_CHARS = 200

#: Longest line accepted [characters]: a spectrum row is two numbers and a header two names;
#: every line is refused past this before any of it is parsed.
MAX_LINE_CHARS = 1000

#: Longest unit, quantity or kind a caller may pass [characters].
MAX_ARGUMENT_CHARS = 64

KINDS = ("psd", "third_octave_rms")

_G = 9.80665  # standard gravity [m/s²]
_PREFIX = {"": 1.0, "m": 1e-3, "u": 1e-6, "n": 1e-9, "p": 1e-12, "c": 1e-2}

# rms (amplitude) units → (quantity, scale to SI)
_AMPLITUDE_UNITS: dict[str, tuple[str, float]] = {}
for _p, _s in _PREFIX.items():
    _AMPLITUDE_UNITS[f"{_p}m"] = ("displacement", _s)
    _AMPLITUDE_UNITS[f"{_p}m/s"] = ("velocity", _s)
    _AMPLITUDE_UNITS[f"{_p}m/s^2"] = ("acceleration", _s)
_AMPLITUDE_UNITS["g"] = ("acceleration", _G)
_AMPLITUDE_UNITS["mg"] = ("acceleration", 1e-3 * _G)
_AMPLITUDE_UNITS["ug"] = ("acceleration", 1e-6 * _G)
_AMPLITUDE_UNITS["in/s"] = ("velocity", 0.0254)
_AMPLITUDE_UNITS["uin/s"] = ("velocity", 0.0254e-6)

# PSD units → (quantity, scale to SI) built from the amplitude units
_PSD_UNITS: dict[str, tuple[str, float]] = {}
for _u, (_q, _s) in _AMPLITUDE_UNITS.items():
    forms = {f"({_u})^2/hz"}
    if "/" not in _u:
        forms.add(f"{_u}^2/hz")
    elif _u.endswith("/s"):
        forms.add(f"{_u[:-2]}^2/s^2/hz")
    elif _u.endswith("/s^2"):
        forms.add(f"{_u[:-4]}^2/s^4/hz")
    for form in forms:
        _PSD_UNITS[form.lower()] = (_q, _s * _s)
del _p, _s, _u, _q, forms

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_QUANTITY_WORDS = {
    "displacement": "displacement",
    "disp": "displacement",
    "x": "displacement",
    "velocity": "velocity",
    "vel": "velocity",
    "v": "velocity",
    "acceleration": "acceleration",
    "accel": "acceleration",
    "acc": "acceleration",
    "a": "acceleration",
}
_KIND_WORDS = {
    "psd": "psd",
    "third_octave_rms": "third_octave_rms",
    "third-octave": "third_octave_rms",
    "third_octave": "third_octave_rms",
    "1/3_octave_rms": "third_octave_rms",
    "1/3-octave": "third_octave_rms",
    "1/3_octave": "third_octave_rms",
    "rms": "third_octave_rms",
}


def _normalise_unit(text: str) -> str:
    u = unicodedata.normalize("NFKC", text).strip().lower()
    u = u.replace("µ", "u").replace("μ", "u").replace("²", "^2").replace("⁴", "^4").replace("**", "^")
    u = u.replace(" ", "").replace("·", "").replace("sec", "s")
    u = re.sub(r"(?<=[a-z)])([24])(?![0-9])", r"^\1", u)  # m2/hz → m^2/hz
    return u


def _lookup_unit(unit: str, kind: str | None):
    """(quantity, kind, scale to SI) for a unit string, or None if unknown."""
    u = _normalise_unit(unit)
    if u.endswith("/hz") or (kind == "psd" and u in _PSD_UNITS):
        if u in _PSD_UNITS:
            q, s = _PSD_UNITS[u]
            return q, "psd", s
        return None
    if u in _AMPLITUDE_UNITS:
        q, s = _AMPLITUDE_UNITS[u]
        return q, "third_octave_rms", s
    return None


def _inert(text: str) -> str:
    """Plain text only: no control characters, bounded length (cut before it is looked at)."""
    return "".join(ch if (ch.isprintable() or ch == " ") else "\ufffd" for ch in text[:NOTE_MAX_CHARS])


class UniversalFileError(DataFileError):
    """A universal file (UFF) given to a reader of CSV tables; ``binary`` for dataset 58b."""

    def __init__(self, binary: bool):
        self.binary = binary
        form = "binary dataset 58b" if binary else "text"
        super().__init__(
            f"this is a universal file (UFF, {form}: its first line is -1, then a dataset number), not a CSV "
            f"table of columns; a universal file of a measured transfer function is read by "
            f"read_transmissibility_uff"
        )


def universal_file_form(raw: bytes) -> str | None:
    """'text' or 'binary' when ``raw`` starts like a universal file (a first non-blank line ``-1``,
    then a dataset number: 58, or 58b for the binary form), None otherwise."""
    lines = [ln.strip() for ln in raw[:512].splitlines() if ln.strip()]
    if len(lines) < 2 or lines[0] != b"-1":
        return None
    return "binary" if lines[1].split()[:1] == [b"58b"] or b"\x00" in raw[:4096] else "text"


def _decode(data, max_bytes: int, *, universal: bool = False) -> str:
    """The file's text, refused when it is too large, empty or not text. ``universal``: the caller
    reads universal files (a binary one is refused for being binary, with what to do); otherwise
    a universal file is refused for not being a CSV table, saying what it is."""
    if isinstance(data, str):
        try:
            raw = data.encode("utf-8")
        except UnicodeEncodeError as exc:  # lone surrogates
            raise DataFileError(f"text is not valid Unicode at character {exc.start}") from None
    elif isinstance(data, (bytes, bytearray, memoryview)):
        raw = bytes(data)
    else:
        raise DataFileError(f"expected the file's bytes or text, got {type(data).__name__}")
    if len(raw) > max_bytes:
        size, limit = size_and_limit(len(raw), max_bytes)
        raise DataFileError(f"file too large: {size}, the limit is {limit}")
    if not raw.strip():
        raise DataFileError("the file is empty: no data rows")
    form = universal_file_form(raw)
    if form is not None and not universal:
        raise UniversalFileError(binary=form == "binary")
    if form == "binary":
        raise DataFileError(
            "this universal file is binary (dataset 58b); the reader takes the text (ASCII) form of "
            "dataset 58: save or export the measurement as ASCII universal file",
            line=1,
        )
    nul = raw.find(b"\x00")
    if nul >= 0:
        line = raw.count(b"\n", 0, nul) + 1
        raise DataFileError("binary content (NUL byte): expected a text CSV file", line=line)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise DataFileError(
            f"not UTF-8 text (undecodable byte 0x{raw[exc.start]:02x}): expected a text CSV file", line=line
        ) from None
    bad = re.search(r"[\x01-\x08\x0b\x0e-\x1f\x7f]", text)
    if bad:
        line = text.count("\n", 0, bad.start()) + 1
        raise DataFileError(f"binary content (control character {bad.group()!r}): expected a text CSV file", line=line)
    return text


def _split(line: str, delimiter: str | None) -> list[str]:
    if delimiter is None:
        return line.split()
    return [cell.strip() for cell in line.split(delimiter)]


def _detect_delimiter(line: str) -> str | None:
    for d in (",", ";", "\t"):
        if d in line:
            return d
    return None


def _set(meta: dict, key: str, value: str, line: int | None, origin: str):
    same = (lambda a, b: _normalise_unit(a) == _normalise_unit(b)) if key == "unit" else (lambda a, b: a == b)
    if key in meta and not same(meta[key][0], value):
        raise DataFileError(
            f"{key} given twice with different values: {_inert(meta[key][0])[:40]!r} ({meta[key][1]}) and "
            f"{_inert(value)[:40]!r} ({origin})",
            line=line,
        )
    meta.setdefault(key, (value, origin, line))


def _parse_meta_comment(body: str, meta: dict, line: int):
    for part in re.split(r"[;,]", body):
        if ":" not in part:
            continue
        key, _, value = part.partition(":")
        key = key.strip().lower()
        value = value.strip()
        if key == "quantity":
            q = _QUANTITY_WORDS.get(value.lower())
            if q is None:
                raise DataFileError(
                    f"unknown quantity {_inert(value)!r}: expected one of {sorted(QUANTITY_ORDER)}", line=line
                )
            _set(meta, "quantity", q, line, f"line {line}")
        elif key == "kind":
            k = _KIND_WORDS.get(value.lower())
            if k is None:
                raise DataFileError(f"unknown kind {_inert(value)!r}: expected one of {KINDS}", line=line)
            _set(meta, "kind", k, line, f"line {line}")
        elif key in ("unit", "units"):
            _set(meta, "unit", value, line, f"line {line}")
        elif key == "label":
            meta.setdefault("label", (_inert(value), f"line {line}", line))


def _parse_column_name(name: str, meta: dict, line: int):
    """Read quantity / kind / unit from a second-column name like 'velocity_um/s_rms'."""
    text = unicodedata.normalize("NFKC", name).strip()
    tokens = [t for t in re.split(r"[ _\[\]]+", text) if t]
    if not tokens:
        return
    word = tokens[0].lower()
    rest = tokens
    if word in _QUANTITY_WORDS and len(word) > 1:
        _set(meta, "quantity", _QUANTITY_WORDS[word], line, "column name")
        rest = tokens[1:]
    unit_tokens = []
    for tok in rest:
        low = tok.lower()
        if low == "asd":
            raise DataFileError(
                "amplitude spectral densities (ASD) are not supported: give a PSD or band rms", line=line, column=name
            )
        if low == "psd":
            _set(meta, "kind", "psd", line, "column name")
        elif low in ("rms", "third_octave", "1/3oct", "third-octave", "1/3-octave"):
            _set(meta, "kind", "third_octave_rms", line, "column name")
        else:
            unit_tokens.append(tok)
    if not unit_tokens:
        return

    def strip_parens(t):
        return t[1:-1] if t.startswith("(") and t.endswith(")") and t.count("(") == 1 else t

    candidates = [strip_parens(t) for t in unit_tokens] + [strip_parens("".join(unit_tokens))]
    for candidate in candidates:
        if _lookup_unit(candidate, None) is not None:
            _set(meta, "unit", candidate, line, "column name")
            return
    meta.setdefault("unit_candidate", (candidates[-1], f"column name, line {line}", line))


def data_lines(text: str, notes: list, on_comment):
    """The non-blank, non-comment lines of a text file, as (line number, stripped line).

    One loop for every CSV reader (floor spectra, measured transmissibility, gap noise): a line
    longer than :data:`MAX_LINE_CHARS` is refused with its number; a ``#`` comment is kept,
    inert, in ``notes`` (at most :data:`MAX_NOTES`) and handed to ``on_comment(body, line)``.
    """
    for lineno, raw_line in enumerate(text.splitlines(), start=1):
        if len(raw_line) > MAX_LINE_CHARS:
            raise DataFileError(
                f"line too long: {len(raw_line)} characters, the limit is {MAX_LINE_CHARS}", line=lineno
            )
        line = raw_line.strip()
        if not line:
            continue
        if line.startswith("#"):
            body = line[1:].strip()
            if len(notes) < MAX_NOTES:
                notes.append(_inert(body))
            on_comment(body, lineno)
            continue
        yield lineno, line


def _parse_number(cell: str, line: int, column: str) -> float:
    if not _NUMBER.fullmatch(cell):
        shown = _inert(cell)[:40]
        raise DataFileError(f"expected a number, found {shown!r}", line=line, column=column)
    value = float(cell)
    if not np.isfinite(value):
        raise DataFileError(f"number {cell[:40]!r} is out of range", line=line, column=column)
    return value


def read_floor_spectrum(
    data,
    *,
    quantity: str | None = None,
    kind: str | None = None,
    unit: str | None = None,
    label: str | None = None,
    max_bytes: int = DEFAULT_MAX_BYTES,
    source: str = "uploaded file",
) -> FloorSpectrum:
    """Parse an uploaded floor spectrum (CSV) into a displacement-PSD :class:`FloorSpectrum`.

    Parameters
    ----------
    data : bytes or str
        The file's content.
    quantity : {"acceleration", "velocity", "displacement"}, optional
        What the value column measures; default from the file.
    kind : {"psd", "third_octave_rms"}, optional
        One-sided PSD [unit²/Hz] or one-third-octave band rms [unit]; default from the file.
    unit : str, optional
        Unit of the value column, e.g. ``"um/s"`` or ``"(m/s^2)^2/Hz"``; default from the file.
    label : str, optional
        Name for display (plain text); default the file's ``# label:`` or "uploaded spectrum".
    max_bytes : int
        Refuse larger inputs [bytes]; default :data:`DEFAULT_MAX_BYTES` (2 MB).
    source : str
        Provenance recorded in the result (e.g. the file name, as plain text).

    Returns
    -------
    FloorSpectrum
        Displacement PSD [m²/Hz] on the file's frequencies. Band rms values are
        converted with S = rms²/(0.2316 f) (flat within the band), then S_x = S/ω^(2k).

    Raises
    ------
    DataFileError
        For anything that is not a complete, valid spectrum (with line and column).
    """
    if isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes < 1:
        raise StackValueError("max_bytes", max_bytes, "an integer ≥ 1 [bytes]")
    meta: dict[str, tuple[str, str, int | None]] = {}  # key: (value, where it came from, its line)
    for key, value in (("quantity", quantity), ("kind", kind), ("unit", unit)):
        if value is None:
            continue
        if not isinstance(value, str):
            raise StackValueError(key, value, "a string")
        if len(value) > MAX_ARGUMENT_CHARS:
            raise StackValueError(key, f"{len(value)} characters", f"at most {MAX_ARGUMENT_CHARS} characters")
        if key == "quantity":
            if value not in QUANTITY_ORDER:
                raise StackValueError("quantity", value, f"one of {sorted(QUANTITY_ORDER)}")
        elif key == "kind" and value not in KINDS:
            raise StackValueError("kind", value, f"one of {KINDS}")
        meta[key] = (value, "caller", None)

    text = _decode(data, max_bytes)
    notes: list[str] = []
    freq_col, value_col = "frequency", "value"
    delimiter: str | None = ""  # "" = not yet detected
    header_seen = False
    freqs: list[float] = []
    values: list[float] = []
    lines: list[int] = []
    first_data_line = None
    for lineno, line in data_lines(text, notes, lambda body, at: _parse_meta_comment(body, meta, at)):
        if delimiter == "":
            delimiter = _detect_delimiter(line)
        cells = _split(line, delimiter)
        if not header_seen and not freqs and not _NUMBER.fullmatch(cells[0]):
            header_seen = True
            if len(cells) != 2:
                raise DataFileError(f"expected 2 columns (frequency, value), the header has {len(cells)}", line=lineno)
            freq_col, value_col = _inert(cells[0])[:60] or "frequency", _inert(cells[1])[:60] or "value"
            fname = _normalise_unit(cells[0])
            if "hz" not in fname and "freq" not in fname:
                raise DataFileError("the first column must be the frequency in Hz", line=lineno, column=freq_col)
            if "khz" in fname:
                raise DataFileError("frequency must be given in Hz (not kHz)", line=lineno, column=freq_col)
            if len(notes) < MAX_NOTES:
                notes.append(_inert(line))
            _parse_column_name(cells[1], meta, lineno)
            delimiter = _detect_delimiter(line)
            continue
        if len(cells) != 2:
            raise DataFileError(f"expected 2 values (frequency, value), found {len(cells)}", line=lineno)
        f = _parse_number(cells[0], lineno, freq_col)
        x = _parse_number(cells[1], lineno, value_col)
        if f <= 0:
            raise DataFileError(f"frequency must be > 0 Hz, found {cells[0][:40]}", line=lineno, column=freq_col)
        if freqs and f <= freqs[-1]:
            raise DataFileError(
                f"frequencies must increase strictly: {cells[0][:40]} Hz follows {number(freqs[-1], 6)} Hz",
                line=lineno,
                column=freq_col,
            )
        if x < 0:
            raise DataFileError(f"value must be ≥ 0, found {cells[1][:40]}", line=lineno, column=value_col)
        if first_data_line is None:
            first_data_line = lineno
        freqs.append(f)
        values.append(x)
        lines.append(lineno)

    if not freqs:
        raise DataFileError("no data rows: expected lines 'frequency, value'")
    if len(freqs) < 2:
        raise DataFileError("only one data row: a spectrum needs at least 2 frequencies", line=first_data_line)

    if "unit" not in meta and "unit_candidate" in meta:
        raise DataFileError(
            f"unknown unit {_inert(meta['unit_candidate'][0])[:40]!r} ({meta['unit_candidate'][1]})",
            line=meta["unit_candidate"][2],
            column=value_col,
        )
    if "unit" not in meta:
        raise DataFileError(
            "unit of the values not given: add '# unit: um/s' (or a column name like velocity_um/s_rms) or pass unit=",
            column=value_col,
        )
    unit_text, unit_origin, unit_line = meta["unit"]
    found = _lookup_unit(unit_text, meta["kind"][0] if "kind" in meta else None)
    if found is None:
        raise DataFileError(
            f"unknown unit {_inert(unit_text)[:40]!r} ({unit_origin})", line=unit_line, column=value_col
        )
    unit_quantity, unit_kind, scale = found
    if "quantity" in meta and meta["quantity"][0] != unit_quantity:
        raise DataFileError(
            f"unit {_inert(unit_text)[:40]!r} is a {unit_quantity} unit but the quantity is "
            f"{meta['quantity'][0]} ({meta['quantity'][1]})",
            line=meta["quantity"][2] or unit_line,
            column=value_col,
        )
    if "kind" in meta and meta["kind"][0] != unit_kind:
        raise DataFileError(
            f"unit {_inert(unit_text)[:40]!r} is a {'PSD' if unit_kind == 'psd' else 'band rms'} unit but the kind is "
            f"{meta['kind'][0]} ({meta['kind'][1]})",
            line=meta["kind"][2] or unit_line,
            column=value_col,
        )

    freq = np.asarray(freqs, dtype=float)
    x = np.asarray(values, dtype=float) * scale
    with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
        psd = x * x / (THIRD_OCTAVE_BANDWIDTH_RATIO * freq) if unit_kind == "third_octave_rms" else x
        sx = psd / (TWO_PI * freq) ** (2 * QUANTITY_ORDER[unit_quantity])
    if not np.all(np.isfinite(sx)):
        i = int(np.argmax(~np.isfinite(sx)))
        raise DataFileError(
            "value out of range once converted to a displacement PSD [m²/Hz]", line=lines[i], column=value_col
        )
    if label is None:
        label = meta["label"][0] if "label" in meta else "uploaded spectrum"
    kind_name = "PSD" if unit_kind == "psd" else "one-third-octave rms"
    try:
        return FloorSpectrum(
            freq_hz=freq,
            displacement_psd=sx,
            label=_inert(str(label)),
            source=_inert(f"{_inert(str(source))[:100]}: {unit_quantity} {kind_name} in {_inert(unit_text)[:40]}"),
            notes=tuple(notes),
        )
    except StackValueError as exc:  # should not happen after the checks above; keep the contract
        raise DataFileError(f"not a valid spectrum: {exc}") from None
