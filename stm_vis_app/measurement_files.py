"""Read rubber measurements uploaded as CSV: force–deflection pairs and ring-down records.

Layout (UTF-8 text; ``#`` starts a comment line; comma, semicolon, tab or blanks)::

    # viton ring 3.6 mm, loads 1–12 N
    force_N, deflection_mm          time_s, displacement_um
    1.0, 0.0123                     0.0000, 12.1
    ...                             ...

* The header names the two columns and their units after an underscore or in brackets:
  ``force_N``, ``force [mN]``, ``deflection_mm``, ``time_ms``, ``displacement_um``.
  A unit chosen in the page wins over the header; a missing unit with none chosen is an error.
* Ring-down displacement may be in any unit (also ``V`` of a sensor): only ratios matter.

Reading is atomic and strict, like :func:`vis_core.read_floor_spectrum`: the result is complete
or a :class:`vis_core.DataFileError` says what is wrong and where (line from 1, column name).
Header text is returned only as inert, length-limited plain text. Pure: no UI imports.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from vis_core import DataFileError
from vis_core.spectrum_file import universal_file_form
from vis_core.wording import count, size_and_limit

from stm_vis_app import limits

MAX_BYTES = limits.MAX_UPLOAD_BYTES  # STM_VIS_MAX_UPLOAD_BYTES, 1 MiB: a 40 000-sample ring-down
MAX_ROWS = 200_000
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")

FORCE_UNITS = {"N": 1.0, "mN": 1e-3, "kN": 1e3}
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9}
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
ANY_UNITS = {**LENGTH_UNITS, "V": 1.0, "mV": 1e-3, "a.u.": 1.0}


@dataclass(frozen=True)
class TwoColumns:
    """Two SI columns read from a file, with their (inert) header names and comment lines."""

    x: np.ndarray
    y: np.ndarray
    names: tuple
    units: tuple
    notes: tuple


def _inert(text: str, limit: int = 80) -> str:
    s = "".join(ch if ch.isprintable() else "\ufffd" for ch in text)
    return s[:limit]


def _decode(data) -> str:
    if isinstance(data, str):
        data = data.encode("utf-8", "surrogatepass")
    if not isinstance(data, (bytes, bytearray)):
        raise DataFileError(f"expected the file's bytes, got {type(data).__name__}")
    if len(data) > MAX_BYTES:
        size, limit = size_and_limit(len(data), MAX_BYTES)
        raise DataFileError(f"file too large: {size}, the limit is {limit}")
    raw = bytes(data)
    if not raw.strip():
        raise DataFileError("the file is empty: no data rows")
    form = universal_file_form(raw)
    if form is not None:  # a measured transfer function: it belongs to the Measured tab
        raise DataFileError(f"this is a universal file (UFF, {'binary dataset 58b' if form == 'binary' else 'text'}), "
                            "not a CSV of two columns: a universal file holds a measured transmissibility, which the "
                            "Measured tab's “universal file (dataset 58)” input reads; this input takes a CSV table")
    if b"\x00" in raw:
        raise DataFileError("binary content (NUL byte): expected a text CSV file", line=raw.count(b"\n", 0, raw.find(b"\x00")) + 1)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataFileError("not UTF-8 text: expected a text CSV file", line=raw.count(b"\n", 0, exc.start) + 1) from None
    bad = re.search(r"[\x01-\x08\x0b\x0e-\x1f\x7f]", text)
    if bad:
        raise DataFileError("binary content (control character): expected a text CSV file",
                            line=text.count("\n", 0, bad.start()) + 1)
    return text


def _unit_of(name: str, table: dict) -> str | None:
    """The unit named in a column header ('force_N', 'force [mN]', 'time (ms)'), or None."""
    m = re.search(r"[\[(]\s*([^\])]+?)\s*[\])]\s*$", name) or re.search(r"[_ ]([A-Za-zµμ.]+)\s*$", name)
    if not m:
        return None
    u = m.group(1).replace("µ", "u").replace("μ", "u")
    if u in table:
        return u
    folded = [k for k in table if k.lower() == u.lower()]
    return folded[0] if len(folded) == 1 else u


def read_two_columns(data, *, columns, units=(None, None), what="file") -> TwoColumns:
    """Parse a two-column CSV.

    Parameters
    ----------
    columns : ((word, unit table), (word, unit table))
        Expected column words (``"force"``) and their unit → SI factor tables.
    units : (str or None, str or None)
        Units chosen in the page (win over the header).
    """
    text = _decode(data)
    notes, names, header_units = [], None, (None, None)
    delimiter = ""
    xs, ys = [], []
    for lineno, raw_line in enumerate(text.splitlines(), start=1):
        line = raw_line.strip()
        if not line:
            continue
        if line.startswith("#"):
            if len(notes) < 20:
                notes.append(_inert(line[1:].strip(), 200))
            continue
        if delimiter == "":
            delimiter = next((d for d in (",", ";", "\t") if d in line), None)
        cells = line.split() if delimiter is None else [c.strip() for c in line.split(delimiter)]
        if names is None and not xs and not _NUMBER.fullmatch(cells[0]):
            if len(cells) != 2:
                raise DataFileError(f"expected 2 columns ({columns[0][0]}, {columns[1][0]}), the header has {len(cells)}", line=lineno)
            names = tuple(_inert(c, 60) for c in cells)
            for (word, table), name in zip(columns, names):
                if word not in name.lower():
                    raise DataFileError(f"expected a '{word}' column here", line=lineno, column=name)
            header_units = tuple(_unit_of(n, t) for n, (_, t) in zip(names, columns))
            continue
        if len(cells) != 2:
            raise DataFileError(f"expected 2 values, found {len(cells)}", line=lineno)
        if len(xs) >= MAX_ROWS:
            raise DataFileError(f"more than {MAX_ROWS} data rows", line=lineno)
        row = []
        for cell, col in zip(cells, names or (columns[0][0], columns[1][0])):
            if not _NUMBER.fullmatch(cell):
                raise DataFileError(f"expected a number, found {_inert(cell, 40)!r}", line=lineno, column=col)
            v = float(cell)
            if not np.isfinite(v):
                raise DataFileError(f"number {_inert(cell, 40)!r} is out of range", line=lineno, column=col)
            row.append(v)
        xs.append(row[0])
        ys.append(row[1])
    if not xs:
        raise DataFileError(f"no data rows: expected lines '{columns[0][0]}, {columns[1][0]}'")
    names = names or (columns[0][0], columns[1][0])
    chosen = []
    for i, ((word, table), page_unit, file_unit) in enumerate(zip(columns, units, header_units)):
        u = page_unit or file_unit
        if u is None:
            raise DataFileError(
                f"unit of the {word} column not given: name it like '{word}_{next(iter(table))}' "
                f"or choose the unit in the page (one of {', '.join(table)})", column=names[i])
        if u not in table:
            raise DataFileError(f"unknown unit {_inert(u, 20)!r} for {word} (one of {', '.join(table)})", column=names[i])
        chosen.append(u)
    x = np.asarray(xs) * columns[0][1][chosen[0]]
    y = np.asarray(ys) * columns[1][1][chosen[1]]
    return TwoColumns(x=x, y=y, names=names, units=tuple(chosen), notes=tuple(notes))


def read_load_deflection(data, *, force_unit=None, deflection_unit=None) -> TwoColumns:
    """Force [N] (x) and deflection [m] (y) pairs; at least 3, deflections not all equal."""
    t = read_two_columns(data, columns=(("force", FORCE_UNITS), ("deflection", LENGTH_UNITS)),
                         units=(force_unit, deflection_unit))
    if t.x.size < 3:
        raise DataFileError(f"only {count(t.x.size, 'load–deflection pair')}: a fit with an uncertainty needs at least 3")
    if np.ptp(t.y) == 0:
        raise DataFileError("every deflection is the same: nothing to fit", column=t.names[1])
    return t


def read_ringdown(data, *, time_unit=None, displacement_unit=None) -> TwoColumns:
    """Time [s] (x, strictly increasing) and displacement (y, any unit) of a free decay."""
    t = read_two_columns(data, columns=(("time", TIME_UNITS), ("displacement", ANY_UNITS)),
                         units=(time_unit, displacement_unit))
    if t.x.size < 16:
        raise DataFileError(f"only {count(t.x.size, 'sample')}: a ring-down needs at least 16")
    bad = np.nonzero(np.diff(t.x) <= 0)[0]
    if bad.size:
        raise DataFileError(f"times must increase strictly (sample {bad[0] + 2} is not later than sample {bad[0] + 1})",
                            column=t.names[0])
    return t
