"""The base of every piece of session state: validated parameters, atomic submits, URL keys.

A *part* is a small ``param.Parameterized`` class holding one concern: the design, the view
settings, the pins, or one tab's inputs. Each declares its user-settable parameters in
``FIELDS`` (label and unit for messages, URL key for links); :mod:`stm_vis_app.persistence`
writes and reads every part's fields, :mod:`stm_vis_app.scheduler` watches them, and the views
declare which of them they read (``"design.n"``, ``"floor"``...).

Two ways in, the same rules (:mod:`stm_vis_app.coerce`):

* Setting a parameter directly (``part.stiffness = 1e9``) is refused by param: hard bounds, and
  the parameter classes below also check list items, order and finiteness.
* :meth:`Part.submit` is the path for user input: it coerces (text, empty cells, NaN), checks
  every change, then applies all of them or none. A refusal keeps the last good values and sets
  ``error`` to a message naming the input, the value and what is valid.

A refusal belongs to the inputs that raised it (``refusals``: message → the fields it is about).
It stays while it applies and goes as soon as one of its inputs is accepted (even unchanged:
typing the old value again answers it) or changed by any other path (a preset, undo, a link); a
refusal that names no input (a file, a link, an action) goes with the part's next accepted
change. ``error`` is the text of every refusal still standing, oldest first, one a line.

No view or widget is imported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import param

from vis_core import wording
from stm_vis_app import coerce
from stm_vis_app.coerce import InputError, fmt, is_real


# --------------------------------------------------------------------------------------------
# Parameter classes that refuse what param's own classes would let through
# --------------------------------------------------------------------------------------------

class StrictInteger(param.Integer):
    """An Integer that also refuses bools (param accepts True as 1)."""

    def _validate_value(self, value, allow_None):
        if isinstance(value, bool):
            raise ValueError(f"Integer parameter {self.name!r} must be an integer, not a bool.")
        super()._validate_value(value, allow_None)


class BoundedList(param.List):
    """A list of finite reals, each within ``item_bounds`` (inclusive), at most ``max_items`` long."""

    __slots__ = ["item_bounds", "integer_items", "max_items"]

    def __init__(self, default=None, *, item_bounds=(-math.inf, math.inf), integer_items=False,
                 max_items=30, **params):
        self.item_bounds = item_bounds
        self.integer_items = integer_items
        self.max_items = max_items
        super().__init__(default=[] if default is None else default, **params)

    def _validate(self, val):
        super()._validate(val)
        if val is None:
            return
        if len(val) > self.max_items:
            raise ValueError(f"List parameter {self.name!r} takes at most {self.max_items} items, not {len(val)}.")
        lo, hi = self.item_bounds
        for i, item in enumerate(val):
            ok = is_real(item) and math.isfinite(float(item)) and lo <= float(item) <= hi
            if ok and self.integer_items:
                ok = float(item) == int(item)
            if not ok:
                raise ValueError(
                    f"List parameter {self.name!r} item {i} = {coerce.shown(item)} must be a finite "
                    f"{'integer' if self.integer_items else 'number'} from {fmt(lo)} to {fmt(hi)}.")


class OrderedRange(param.Range):
    """A (lo, hi) range of finite numbers with lo < hi inside the hard bounds."""

    def _validate(self, val):
        super()._validate(val)
        if val is None:
            return
        lo, hi = val
        if not (is_real(lo) and is_real(hi) and math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError(f"Range parameter {self.name!r} must hold two finite numbers, not {coerce.shown(val)}.")
        if not lo < hi:
            raise ValueError(f"Range parameter {self.name!r} needs lo < hi, not {coerce.shown(val)}.")


# --------------------------------------------------------------------------------------------
# Fields and parts
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Field:
    """A user-settable parameter: its name in messages, its unit and its key in links."""

    label: str
    unit: str = ""
    url: str | None = None  # query key; None = not carried by links (the design JSON still has it)
    max_chars: int = coerce.MAX_TEXT_CHARS  # text fields


#: Parameters of every part that are messages, not state.
MESSAGE_PARAMS = ("name", "error", "error_count", "refusals")


def coerce_field(p: param.Parameter, field: Field, value):
    """Coerce ``value`` for parameter ``p`` according to its type (the one dispatch of the app)."""
    label, unit = field.label, field.unit
    if isinstance(p, param.Selector):
        return coerce.choice(label, value, p.objects)
    if isinstance(p, param.Boolean):
        return coerce.boolean(label, value)
    if isinstance(p, OrderedRange):
        return coerce.ordered_pair(label, value, *p.bounds, unit)
    if isinstance(p, BoundedList):
        lo, hi = p.item_bounds
        return coerce.number_list(label, value, lo, hi, unit, integer=p.integer_items, max_items=p.max_items,
                                  unique_sorted=p.integer_items)
    if isinstance(p, param.String):
        return coerce.text(label, value, max_chars=field.max_chars).strip()
    if isinstance(p, param.Integer):
        lo, hi = p.bounds
        return coerce.number(label, value, lo, hi, unit, integer=True)
    if isinstance(p, param.Number):
        lo, hi = p.bounds
        return coerce.number(label, value, lo, hi, unit, allow_none=p.allow_None)
    raise TypeError(f"no coercion for {type(p).__name__} {p.name!r}")  # pragma: no cover - a programming error


def same(a, b) -> bool:
    """Equal values (objects whose == is not a plain bool, e.g. holding arrays, by identity)."""
    if a is b:
        return True
    try:
        return bool(a == b) and type(a) is type(b)
    except (TypeError, ValueError):
        return False


class Part(param.Parameterized):
    """Validated inputs. Subclasses set ``KEY`` (its name in reads and in the design JSON) and
    ``FIELDS`` {parameter: Field} for every user-settable parameter."""

    KEY: ClassVar[str] = ""
    FIELDS: ClassVar[dict[str, Field]] = {}
    #: Refusals end with this (the sidebar's parts say the plots keep the last valid design).
    REFUSAL_SUFFIX: ClassVar[str] = ""

    error = param.String("", doc="Every refusal still standing, one a line ('' when none).")
    error_count = param.Integer(0, doc="Number of refused inputs so far.")
    refusals = param.Dict({}, doc="Refusals still standing: message (without the suffix) -> the fields it is "
                                  "about (() = the part as a whole).")

    def __init__(self, **params):
        super().__init__(**params)
        # Whoever clears ``error`` directly (a search that starts) answers every standing refusal.
        self.param.watch(self._on_error_cleared, ["error"])

    def _on_error_cleared(self, event) -> None:
        if not event.new and self.refusals:
            self.refusals = {}

    # -- reading ------------------------------------------------------------------------------
    @classmethod
    def state_names(cls) -> tuple[str, ...]:
        """Parameters that hold state (everything but the message bookkeeping and param's name)."""
        return tuple(n for n in cls.param if n not in MESSAGE_PARAMS)

    def values(self) -> dict[str, Any]:
        return {n: getattr(self, n) for n in self.state_names()}

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        return {n: cls.param[n].default for n in cls.state_names()}

    # -- user input --------------------------------------------------------------------------
    def coerce(self, name: str, value):
        if name not in self.FIELDS:
            raise InputError(coerce.clip_text(repr(name), 40), value, f"one of {', '.join(sorted(self.FIELDS))}")
        return coerce_field(self.param[name], self.FIELDS[name], value)

    def submit(self, **changes) -> bool:
        """Apply user input atomically; on refusal keep the last good values and set ``error``."""
        clean = {}
        for name, value in changes.items():
            try:
                clean[name] = self.coerce(name, value)
            except InputError as exc:
                self.refuse(str(exc), fields=(name,))
                return False
        try:
            self.check(clean)
        except InputError as exc:
            self.refuse(str(exc), fields=tuple(changes))
            return False
        self.apply(clean)
        return True

    def submit_partial(self, changes: dict) -> list[str]:
        """Apply the valid subset of ``changes`` (a link); return the messages of the refused ones."""
        good, bad = {}, []
        for name, value in changes.items():
            try:
                good[name] = self.coerce(name, value)
            except InputError as exc:
                bad.append(str(exc))
        try:
            self.check(good)
        except InputError as exc:
            bad.append(str(exc))
            good = {}
        if good:
            self.apply(good)
        return bad

    def apply(self, clean: dict) -> None:
        """Set already checked values (one param batch: watchers see one event per change). The
        refusals about these inputs, and those about the part as a whole, no longer apply."""
        changed = {k: v for k, v in clean.items() if not same(getattr(self, k), v)}
        standing = {msg: fields for msg, fields in self.refusals.items() if fields and not set(fields) & set(clean)}
        self.param.update(**changed, refusals=standing, error=self._error_text(standing))

    def check(self, clean: dict) -> None:
        """Cross-field checks of the candidate values (override); raise InputError."""

    def refuse(self, message: str, fields: tuple[str, ...] = ()) -> None:
        """Show ``message`` until one of ``fields`` is accepted (``()``: until the next accepted change)."""
        fields = tuple(fields)
        # A refusal about an input replaces the earlier one about it (one message per input); one
        # about the part as a whole replaces the earlier one of that kind.
        standing = {m: f for m, f in self.refusals.items()
                    if m != message and (not set(f) & set(fields) if fields else bool(f))}
        standing[message] = fields  # newest last
        self.param.update(refusals=standing, error=self._error_text(standing), error_count=self.error_count + 1)

    def _error_text(self, standing: dict) -> str:
        if not standing:
            return ""
        text = "\n".join(standing)
        return text if not self.REFUSAL_SUFFIX else f"{text}\n{self.REFUSAL_SUFFIX}"


#: Longest file name shown or stored [characters] (a name is plain text: coerce.clip_text).
MAX_NAME_CHARS = 80


def inert(text, limit: int = MAX_NAME_CHARS) -> str:
    """Plain text for display: printable characters only, at most ``limit`` characters."""
    return coerce.clip_text(str(text), limit)


class FilePart(Part):
    """A part that takes uploaded files: the checks every upload gets before its content is read,
    and its values read once per change (every change of any part snapshots every part,
    stm_vis_app/session_state.py, and reading param values costs ~8 µs each: a session that never
    uses the file's tab would otherwise pay for its values on every change)."""

    def __init__(self, **params):
        super().__init__(**params)
        self._values = None
        self.param.watch(self._forget_values, list(self.state_names()))  # before the session's own watcher

    def _forget_values(self, *events) -> None:
        self._values = None

    def values(self) -> dict:
        if self._values is None:
            self._values = super().values()
        return dict(self._values)

    def received_file(self, data, filename, max_bytes: int | None = None, *, why_small: str = "", kept: str = "",
                      fields: tuple = ()) -> tuple[str, bytes] | None:
        """(plain-text name, bytes) of an upload before anything reads it, or None: no file (Panel's
        None), or a refusal (nothing arrived; more than ``max_bytes``, measured before parsing), whose
        message names the file and its size, ``why_small`` after the limit and ``kept`` at the end."""
        name = inert(filename or "uploaded file")
        if data is None:
            return None
        if not isinstance(data, (bytes, bytearray)):
            self.refuse(f"File {name!r} could not be read: no data arrived.", fields=fields)
            return None
        if max_bytes is not None and len(data) > max_bytes:
            size, limit = wording.size_and_limit(len(data), max_bytes)
            self.refuse(f"File {name!r} is too large: it has {size}, the limit is {limit}{why_small}.{kept}", fields=fields)
            return None
        return name, bytes(data)
