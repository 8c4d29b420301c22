"""Widgets hold no state: each submits to a state part and mirrors it back (one mechanism for all).

A :class:`Binding` joins one widget property to one value of the state. A change in the browser
is submitted (:meth:`stm_vis_app.parts.Part.submit`: coerced and checked there, never in the
widget); a refusal puts the last good value back into the widget. :meth:`Binding.sync` mirrors
the state into the widget only where the two differ (within ``same``), so a value the user is
dragging is never sent back to them.

Number entries are text boxes (:func:`number_entry`), not Bokeh's NumericInput: a NumericInput
drops every keystroke that is not part of a number ("2.5" into an integer box arrives as 25,
"abc" as nothing), so the server never hears what was typed and cannot say what was wrong. A
text box sends the text; :mod:`stm_vis_app.coerce` bounds its size, parses it and explains a
refusal. A refused entry keeps what was typed, marked, until it is corrected (typing the old
value again counts), so the message beside it is about what the box shows.
"""

from __future__ import annotations

import logging
import operator
from collections.abc import Callable
from typing import Any

from stm_vis_app.coerce import entry_text
from stm_vis_app.compat import commit_at_once
from stm_vis_app.safety import safe

log = logging.getLogger("stm_vis.app")


class Binding:
    def __init__(self, widget, submit: Callable[[Any], bool], read: Callable[[], Any], *,
                 to_state: Callable[[Any], Any] = lambda v: v, from_state: Callable[[Any], Any] = lambda v: v,
                 same: Callable[[Any, Any], bool] = operator.eq, prop: str = "value", report=None, what: str = "that input",
                 refused: Callable[[], bool] | None = None):
        self.widget, self.prop = widget, prop
        self._submit, self._read = submit, read
        self.to_state, self.from_state, self.same = to_state, from_state, same
        self.syncing = False
        #: For an entry that keeps refused text: whether the state still refuses its input.
        self._refused = refused
        self._holding = False  # the widget shows text that was refused
        commit_at_once(widget)
        handler = self._on_widget if report is None else safe(report, self._on_widget, what)
        self._watcher = widget.param.watch(handler, prop)

    def _on_widget(self, event) -> None:
        if self.syncing:
            return
        ok = self._submit(self.to_state(event.new))
        if self._refused is not None:
            self._holding = not ok
            self.sync()  # keep and mark the refused text, or unmark an accepted one
        elif not ok:
            self.sync()  # show the last good value again

    def sync(self) -> None:
        if self._refused is not None:
            self._holding = self._holding and self._refused()
            mark_refused(self.widget, self._holding)
            if self._holding:
                return  # the box keeps what was typed while its refusal stands
        value = self.from_state(self._read())
        current = getattr(self.widget, self.prop)
        try:
            equal = self.same(current, value)
        except Exception:  # noqa: BLE001 - e.g. None against a number
            equal = False
        if not equal:
            self.syncing = True
            try:
                setattr(self.widget, self.prop, value)
            finally:
                self.syncing = False

    def close(self) -> None:
        try:
            self.widget.param.unwatch(self._watcher)
        except Exception:  # noqa: BLE001
            pass


def field_binding(widget, part, name: str, **kw) -> Binding:
    """A widget bound to ``part.<name>``."""
    return Binding(widget, lambda v: part.submit(**{name: v}), lambda: getattr(part, name), report=part, **kw)


def refused_field(part, name: str) -> Callable[[], bool]:
    """True while ``part`` has a standing refusal about its field ``name``."""
    return lambda: any(name in fields for fields in part.refusals.values())


def entry_binding(widget, part, name: str, **kw) -> Binding:
    """A :func:`number_entry` bound to ``part.<name>``: the part parses the text."""
    kw.setdefault("from_state", entry_text)
    return field_binding(widget, part, name, refused=refused_field(part, name), **kw)


#: A refused entry: red border and tint, so the box the message is about is plain to see.
ENTRY_CSS = """
:host(.entry-refused) input { border-color: #cf222e; background: #fff5f5; box-shadow: 0 0 0 1px #cf222e inset; }
"""


def number_entry(value, **kw):
    """A text box for a number (see the module docstring for why not a NumericInput)."""
    import panel as pn

    kw["stylesheets"] = [*kw.get("stylesheets", []), ENTRY_CSS]
    kw["css_classes"] = [*kw.get("css_classes", []), "num-entry"]
    return pn.widgets.TextInput(value=entry_text(value), **kw)


def mark_refused(widget, refused: bool) -> None:
    classes = [c for c in widget.css_classes if c != "entry-refused"] + (["entry-refused"] if refused else [])
    if classes != list(widget.css_classes):
        widget.css_classes = classes


def close_all(bindings) -> None:
    for b in bindings:
        b.close()


def watch_upload(widget, load: Callable[[bytes, str | None], Any]):
    """Call ``load(data, filename)`` for every file chosen in the FileInput ``widget``, an empty
    file included (``data`` b""): Panel turns an empty file's content into ``None``, the value of
    "no file" (``FileInput._process_property_change``: ``b64decode(value) if value else None``), so a
    watcher of ``value`` alone never heard of it and the page said nothing. Here a file name
    without content is an empty file; clearing the input (no name, no content) is nothing."""
    def on_change(*events):
        data = widget.value
        if data is not None:
            if any(e.name == "value" for e in events):
                load(data, widget.filename)
        elif widget.filename:
            load(b"", widget.filename)

    return widget.param.watch(on_change, ["value", "filename"])
