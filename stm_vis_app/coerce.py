"""Every value from a user or a client, turned into a checked Python value, or refused.

Values arrive from widgets, the URL, a design file, a table cell, or a raw websocket message
that ignores every widget bound (holoviz/panel#6963: widget bounds are enforced in the browser
only). Every state part (:mod:`stm_vis_app.parts`) coerces through the functions here, so the
rules are the same everywhere:

* Size first. A string longer than :data:`MAX_TEXT_CHARS` (1 KiB) is refused before it is parsed,
  split, escaped or logged; a list longer than its limit is refused before its items are looked at.
* Messages quote at most :data:`QUOTE_CHARS` characters of what was typed (:func:`shown`), so a
  refusal is short whatever was sent.
* A refusal is an :class:`InputError` (a ``ValueError``) naming the input, the value and what is
  valid, written for a person: ``"<label> cannot be <value>: it takes <valid>."`` (``"<label>
  cannot be empty: …"`` for an empty box).

Pure: no UI imports.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable

import numpy as np

from vis_core import wording

#: Longest text accepted from a user or client, in characters. The longest legitimate text is a
#: list of 30 per-stage numbers (~400 characters); anything longer is refused unread.
MAX_TEXT_CHARS = 1024
#: At most this many characters of a refused value are quoted in a message.
QUOTE_CHARS = 80
#: Longest list accepted before its items are looked at.
MAX_LIST_ITEMS = 200


def too_long(valid: str) -> str:
    """What is valid, for a text refused unread because it is longer than :data:`MAX_TEXT_CHARS`."""
    return f"{valid}, as a text of at most {MAX_TEXT_CHARS} characters"


class InputError(ValueError):
    """A refused input: ``label`` (user-facing name), ``value`` (as typed), ``valid``."""

    def __init__(self, label: str, value, valid: str, *, sentence: str | None = None):
        self.label = label
        self.value = value
        self.valid = valid
        what = shown(value)
        what = "empty" if what == "(empty)" else what
        # ``sentence``: where "<label> cannot be <value>" would not read well (a choice that is
        # valid later, once something else is done), the whole message in the caller's words.
        super().__init__(sentence or f"{label} cannot be {what}: it takes {valid}.")


def clip_text(text: str, limit: int = QUOTE_CHARS) -> str:
    """``text`` cut to ``limit`` characters (with an ellipsis), non-printable characters replaced."""
    s = str(text)
    cut = len(s) > limit
    s = s[: limit - 1] if cut else s
    s = "".join(ch if ch.isprintable() else "\ufffd" for ch in s)
    return s + "…" if cut else s


def shown(value) -> str:
    """A short, printable rendering of ``value`` for a message (at most ~80 characters)."""
    if isinstance(value, str):
        if len(value) > MAX_TEXT_CHARS:
            return f"a text of {len(value)} characters"
        return repr(clip_text(value)) if value.strip() else "(empty)"
    if isinstance(value, (bytes, bytearray)):
        return f"{len(value)} bytes"
    if value is None:
        return "(empty)"
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value)).lower()
    if isinstance(value, float) or isinstance(value, np.floating):
        # every digit it has, no 'e+09' (1e9 reads 1×10⁹, 123456789 not 1.23457e+08), the minus
        # as it was typed
        return wording.exact(float(value)).replace(wording.MINUS, "-")
    if isinstance(value, (list, tuple)) and len(value) > MAX_LIST_ITEMS:
        return f"a list of {len(value)} values"
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001 - a hostile __repr__ still gives a message
        text = f"a {type(value).__name__}"
    return clip_text(text)


def fmt(x: float) -> str:
    """A bound as a person writes it: 1,000,000 rather than 1e+06; 1×10⁻⁵ and 1×10⁸ stay short."""
    if x == 0 or 1e-3 <= abs(x) < 1e7:
        return f"{x:,.10g}"
    return wording.exact(x).replace(wording.MINUS, "-")


#: Significant digits of a number the app makes rather than a person types: a slider's position
#: (10**x), a value a preset derives (√2 Hz), the best point of a search. One slider step (0.01 in
#: log10) is 2.3 %, so 3 digits still tell every step apart, and the paper and the literature
#: presets state their inputs to 2 or 3 digits. Typed values are kept as typed.
READABLE_DIGITS = 3


def round_sig(x: float, digits: int = READABLE_DIGITS) -> float:
    """``x`` rounded to ``digits`` significant digits (10**0.3 → 2.0, not 1.9952623149688795)."""
    if x == 0 or not math.isfinite(x):
        return x
    return float(f"{x:.{digits}g}")


def readable(data, digits: int = READABLE_DIGITS):
    """``data`` (a number, or a dict or list holding numbers, e.g. a chain's JSON) with every float
    rounded by :func:`round_sig`; integers, bools and texts unchanged."""
    if isinstance(data, dict):
        return {k: readable(v, digits) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return type(data)(readable(v, digits) for v in data)
    if isinstance(data, (float, np.floating)):
        return round_sig(float(data), digits)
    return data


def significant_digits(text: str) -> int:
    """How many significant digits a number's text shows ('0.0263' 3, '81200' 3, '1.7742957942003377e-05'
    17); 0 for a text that is not a number. Trailing zeros of a whole number are not counted."""
    mantissa = text.strip().lower().replace("\u2212", "-").lstrip("+-").split("e")[0]
    if not mantissa or not mantissa.replace(".", "", 1).isdigit():
        return 0
    digits = mantissa.replace(".", "").lstrip("0")
    if "." not in mantissa:
        digits = digits.rstrip("0")
    return len(digits) or 1


def entry_text(x) -> str:
    """A number as an entry box shows it: exact and short ('81200', '0.026', '1e-05', '6.89e10';
    '' for None)."""
    if x is None:
        return ""
    if isinstance(x, numbers.Integral) and not isinstance(x, (bool, np.bool_)):
        return str(int(x))
    x = float(x)
    if x.is_integer() and abs(x) < 1e7:
        return str(int(x))
    # the shortest text that reads back as the same float, its exponent short: a modulus of
    # 68900000000 Pa reads 6.89e10 (as the page writes bounds, coerce.fmt), 1.77e-05 stays
    text = repr(x)
    if x.is_integer() and "e" not in text:
        text = np.format_float_scientific(x, unique=True, trim="-")
    return text.replace("e+0", "e").replace("e+", "e")


def is_real(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def text(label: str, value, *, max_chars: int = MAX_TEXT_CHARS, valid: str = "text") -> str:
    """A string of at most ``max_chars`` characters (checked before anything else)."""
    if not isinstance(value, str):
        raise InputError(label, value, valid)
    if len(value) > max_chars:
        raise InputError(label, value, f"{valid} of at most {max_chars} characters")
    return value


def real(label: str, value, valid: str) -> float:
    """A float from a number or its text (the size checked first; '−' read as '-'), not yet
    checked for range or finiteness; InputError(label, value, valid) when it is no number."""
    if isinstance(value, str):
        if len(value) > MAX_TEXT_CHARS:
            raise InputError(label, value, too_long(valid))
        try:
            return float(value.strip().replace("\u2212", "-"))
        except ValueError:
            raise InputError(label, value, valid) from None
    if value is None or not is_real(value):
        raise InputError(label, value, valid)
    return float(value)


def number(label: str, value, lo: float, hi: float, unit: str = "", *, integer: bool = False,
           allow_none: bool = False):
    """A finite number in [lo, hi] from a number or its text; an int when ``integer``."""
    valid = f"{'an integer' if integer else 'a number'} from {fmt(lo)} to {fmt(hi)}{' ' + unit if unit else ''}"
    if value is None and allow_none:
        return None
    if allow_none and isinstance(value, str) and len(value) <= MAX_TEXT_CHARS and value.strip() == "":
        return None
    x = real(label, value, valid)
    if not math.isfinite(x) or not lo <= x <= hi or (integer and x != int(x)):
        raise InputError(label, x, valid)  # the number read, as the person wrote it: -3, not '-3'
    return int(x) if integer else x


def _items(label: str, value, max_items: int) -> list:
    """The items of a list, a tuple, an array or a text of comma/semicolon/blank separated values."""
    if isinstance(value, str):
        if len(value) > MAX_TEXT_CHARS:
            raise InputError(label, value, too_long(f"at most {max_items} values"))
        value = [v for v in value.replace(";", ",").replace(",", " ").split() if v]
    elif isinstance(value, np.ndarray):
        if value.ndim != 1 or value.size > MAX_LIST_ITEMS:
            raise InputError(label, f"an array of shape {value.shape}", f"at most {max_items} values")
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise InputError(label, value, "a list of numbers")
    if len(value) > max_items:
        raise InputError(label, f"{len(value)} values", f"at most {max_items} values")
    return list(value)


def number_list(label: str, value, lo: float, hi: float, unit: str = "", *, integer: bool = False,
                max_items: int = 30, unique_sorted: bool = False) -> list:
    """A list of numbers, each in [lo, hi]; text like ``"4, 6, 8"`` or ``"4 6 8"`` is split."""
    items = _items(label, value, max_items)
    out = [number(f"{label} (value {i + 1})" if len(items) > 1 else label, v, lo, hi, unit, integer=integer)
           for i, v in enumerate(items)]
    return sorted(set(out)) if unique_sorted else out


def ordered_pair(label: str, value, lo: float, hi: float, unit: str = "") -> tuple[float, float]:
    """(low, high) with low < high, both in [lo, hi]."""
    try:
        items = _items(label, value, 2)
        a, b = items
    except (InputError, TypeError, ValueError):
        valid = f"two values low < high from {fmt(lo)} to {fmt(hi)} {unit}".rstrip()
        if isinstance(value, str) and len(value) > MAX_TEXT_CHARS:
            valid = too_long(valid)
        raise InputError(label, value, valid) from None
    a = number(f"lower end of the {label}", a, lo, hi, unit)
    b = number(f"upper end of the {label}", b, lo, hi, unit)
    if not a < b:
        given = f"{fmt(a)} to {fmt(b)}{' ' + unit if unit else ''}"
        raise InputError(label, given, "a lower end below the upper end",
                         sentence=f"The {label} cannot be {given}: its lower end must be below its upper end.")
    return (a, b)


def choice(label: str, value, options: Iterable):
    """One of ``options`` (compared after the size check, so a huge value costs nothing)."""
    options = list(options)
    if isinstance(value, str) and len(value) > MAX_TEXT_CHARS:
        raise InputError(label, value, too_long("one of " + ", ".join(map(str, options))))
    try:
        ok = value in options
    except TypeError:
        ok = False
    if not ok:
        raise InputError(label, value, "one of " + ", ".join(map(str, options)))
    return value


def boolean(label: str, value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, str) and value.strip().lower() in ("1", "true", "yes", "on", "0", "false", "no", "off"):
        return value.strip().lower() in ("1", "true", "yes", "on")
    if isinstance(value, numbers.Integral) and value in (0, 1):
        return bool(value)
    raise InputError(label, value, "true or false")
