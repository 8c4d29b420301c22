"""Numbers and counts in messages, written as a person writes them (pure, no dependencies).

One rule for every sentence the package and the app build (the app's page wording,
``stm_vis_app.wording``, uses these): no ``1e+09`` and no ``1.23457e+08``, a real minus sign,
and a count agrees with its noun ("1 pair", "2 pairs").

* :func:`written` - Python's `:g` text (1e+09) as a person writes it (1×10⁹).
* :func:`number` - ``x`` to a few significant digits: 81200, 0.026, 1.2×10⁻⁵, 1×10⁹.
* :func:`exact` - ``x`` as read, every digit it has (up to 15): 123456789, 2.5, 1×10⁹ (for a
  refused value, which the message must not round into a valid one).
* :func:`in_units` - ``x`` in the unit a person would pick: 0.9995 m reads '1 m', not '1000 mm'.
* :func:`count` - "1 load–deflection pair", "3 load–deflection pairs".
* :func:`data_size`, :func:`byte_count`, :func:`size_and_limit` - "2.1 MB", "2,000,000 bytes" (a file
  too large and its limit).
"""

from __future__ import annotations

import math

MINUS = "\u2212"
TIMES = "×"
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
#: Whole numbers below this are written out (81200, 1000000); larger ones as ×10ⁿ.
WRITTEN_OUT_BELOW = 1e7


def written(text: str) -> str:
    """Python's '3e+04' / '1.2e-05' / '1e+09' as a person writes them: 30000, 1.2×10⁻⁵, 1×10⁹."""
    body = text.lstrip("-")
    if "e" in body and body.replace(".", "").replace("e", "").replace("+", "").replace("-", "").isdigit():
        mantissa, exp = text.split("e")
        e = int(exp)
        if 0 <= e and abs(float(text)) < WRITTEN_OUT_BELOW:  # 3e+04 -> 30000
            text = f"{float(text):.0f}"
        else:
            text = f"{mantissa}{TIMES}10{str(e).translate(_SUPERSCRIPT)}"
    return text.replace("-", MINUS)


def number(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits, with a real minus sign and no 'e+04'
    ('—' for NaN or ∞: a caller that can meet them says what they mean)."""
    x = float(x)
    if not math.isfinite(x):
        return "—"
    return written(f"{x:.{digits}g}")


def exact(x: float) -> str:
    """``x`` with every digit it has (its shortest round-trip form, at most 15 digits), written
    like :func:`number`: 1000000000.5 reads '1000000000.5', 1e9 '1×10⁹', 1e-5 '1×10⁻⁵'."""
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "∞" if x > 0 else f"{MINUS}∞"
    for digits in range(1, 16):
        if float(f"{x:.{digits}g}") == x:
            break
    if x.is_integer() and abs(x) < WRITTEN_OUT_BELOW:
        return written(f"{x:.0f}")
    text = f"{x:.{digits}g}"
    if "e" not in text and abs(x) >= WRITTEN_OUT_BELOW:  # a long whole part (1000000000.5): keep it
        return text.replace("-", MINUS)
    return written(text)


def in_units(x: float, units, digits: int = 3) -> str:
    """``x`` (in the base unit, scale 1) written in one of ``units`` ((name, scale) pairs, any
    order), to ``digits`` significant digits: the largest unit in which the *rounded* number is at
    least 1. Choosing by the rounded number, not by ``x`` itself, is what keeps a value that
    rounds up across a unit boundary out of '1000 mm' (0.9995 m reads '1 m', 999.96 Hz '1 kHz',
    9.9996 mm '1 cm'): below the largest unit the number shown is always under the next unit's
    scale. Below the smallest unit (and 0) the smallest unit is used ('0.5 fm'); '—' for NaN or ∞."""
    x = float(x)
    if not math.isfinite(x):
        return "—"
    ordered = sorted(units, key=lambda unit: -unit[1])
    for name, scale in ordered:
        if abs(float(f"{x / scale:.{digits}g}")) >= 1:
            return f"{number(x / scale, digits)} {name}"
    name, scale = ordered[-1]
    return f"{number(x / scale, digits)} {name}"


def count(n: int, singular: str, plural: str | None = None) -> str:
    """'1 pair' / '0 pairs' / '3 pairs' (``plural`` defaults to ``singular + 's'``; a compound
    noun gives its own: count(1, 'load–deflection pair'))."""
    word = singular if n == 1 else (plural or f"{singular}s")
    return f"{n} {word}"


def byte_count(n: int) -> str:
    """Bytes counted in full, grouped as the page writes its bounds: '1 byte', '2,000,000 bytes'."""
    return count(int(n), "byte").replace(str(int(n)), f"{int(n):,}", 1)


def data_size(n: int) -> str:
    """A file's size as people write it: '512 bytes', '1.5 kB', '2.1 MB', '1.2 GB' (decimal units,
    as file managers show them; 3 significant digits)."""
    n = int(n)
    if n < 1000:
        return byte_count(n)
    for unit, scale in (("kB", 1e3), ("MB", 1e6), ("GB", 1e9), ("TB", 1e12)):
        if round(float(f"{n / scale:.3g}")) < 1000 or unit == "TB":  # 999,999 bytes is 1 MB, not 1000 kB
            return f"{number(n / scale)} {unit}"
    raise AssertionError("unreachable")


def size_and_limit(size: int, limit: int) -> tuple[str, str]:
    """A refused file's size and the limit it broke, each as :func:`data_size` unless the two would
    read the same ('2 MB' and '2 MB' for 2,000,001 against 2,000,000 bytes): then in full bytes."""
    a, b = data_size(size), data_size(limit)
    return (a, b) if a != b else (byte_count(size), byte_count(limit))
