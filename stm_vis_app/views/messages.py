"""Messages in the page: refused input (``msg-error``) and notes (``msg-info``), as plain text.

Each message is at most ~1 KB of text built by the app (a refusal quotes at most 80 characters of
what was typed: stm_vis_app/coerce.py) and is shown HTML-escaped in an HTML pane: nothing typed
by a user is ever rendered as Markdown or markup.
"""

from __future__ import annotations

import html

import panel as pn

from stm_vis_app.coerce import clip_text

#: Longest message shown [characters] (refusals are far shorter; this bounds a library's text).
MAX_MESSAGE_CHARS = 1000

CSS = """
.msg { border-radius: 6px; padding: 6px 10px; font-family: system-ui, sans-serif; font-size: 13px; line-height: 1.35;
       white-space: pre-line; overflow-wrap: anywhere; }
.msg.danger { background: #ffebe9; border: 1px solid #ff818266; color: #82071e; }
.msg.info { background: #ddf4ff; border: 1px solid #54aeff66; color: #0a3069; }
"""


def message_html(text: str, kind: str) -> str:
    """One message box; each line of ``text`` (one refusal a line) printable and escaped."""
    lines, room = [], MAX_MESSAGE_CHARS
    for line in text.split("\n"):
        if room <= 1:
            break
        lines.append(clip_text(line, room))
        room -= len(lines[-1]) + 1
    text = "\n".join(lines)
    return f'<div class="msg {kind}" role="{"alert" if kind == "danger" else "status"}">{html.escape(text)}</div>'


class MessagePane:
    """One message area: an HTML pane shown only while it has text."""

    def __init__(self, css_class: str, kind: str = "danger", **kw):
        self.kind = kind
        self.text = ""
        self.pane = pn.pane.HTML("", css_classes=[css_class], stylesheets=[CSS], visible=False,
                                 sizing_mode="stretch_width", margin=kw.pop("margin", (4, 8)), **kw)

    def show(self, text: str) -> None:
        text = text or ""
        if text == self.text:
            return
        self.text = text
        self.pane.param.update(object=message_html(text, self.kind) if text else "", visible=bool(text))


class MessagesView:
    """The key strip's messages: every refused design/view/pins input still standing, and notes.

    A refusal belongs to the inputs it is about (:class:`stm_vis_app.parts.Part`): it is shown
    while it stands and goes when one of its inputs is accepted, whatever else changes meanwhile.
    The note about the last accepted design change lasts until the next change; the info line is
    a condition of the design (no peak above 0 dB), redrawn with it."""

    def __init__(self, session):
        self.error_pane = MessagePane("msg-error", "danger")
        self.info_pane = MessagePane("msg-info", "info")
        self.note_pane = MessagePane("msg-note", "info")
        self.error, self.info, self.note = self.error_pane.pane, self.info_pane.pane, self.note_pane.pane
        state = session.state
        self._design = state.parts.get("design")
        self._parts = [state.parts[k] for k in ("design", "view", "pins", "page") if k in state.parts]
        self._watchers = [(p, p.param.watch(self._on_error, ["error", "error_count"])) for p in self._parts]
        state.on_change(self._on_accepted, first=True)  # before the redraw reports
        self._on_error()  # what a link refused before the page was built

    @property
    def error_text(self) -> str:
        return self.error_pane.text

    @property
    def note_text(self) -> str:
        return self.note_pane.text

    @property
    def info_text(self) -> str:
        return self.info_pane.text

    def _on_error(self, *_events) -> None:
        """Every part's standing refusals, design first, then once what the plots keep."""
        lines, suffixes = [], []
        for p in self._parts:
            for line in p.error.splitlines():
                target = suffixes if line == p.REFUSAL_SUFFIX else lines
                if line and line not in target:
                    target.append(line)
        self.show_error("\n".join(lines + suffixes))

    def _on_accepted(self, names: set[str]) -> None:
        if any(n.startswith("design.") for n in names) and self._design is not None:
            self.note_pane.show(getattr(self._design, "notice", ""))  # a note lasts until the next change

    def show_error(self, text: str) -> None:
        self.error_pane.show(text)

    def show_info(self, text: str) -> None:
        self.info_pane.show(text)

    def close(self) -> None:
        for p, w in self._watchers:
            p.param.unwatch(w)
        self._watchers = []
