"""Messages in the page: refused input (``msg-error``) and notes (``msg-info``), shown as plain text.

pn.pane.Alert renders Markdown, so user-supplied text (a typed value, a file name) is
escaped first: every ASCII punctuation character gets a backslash (CommonMark renders an
escaped punctuation character literally) and ``<``/``&`` cannot open HTML.
"""

from __future__ import annotations

import string

import panel as pn

_PUNCT = set(string.punctuation)


def as_plain_markdown(text: str) -> str:
    """Markdown that renders exactly ``text`` (no emphasis, links, HTML or headings)."""
    out = []
    for ch in str(text):
        if ch in _PUNCT:
            out.append("\\" + ch)
        elif ch in "\r\n":
            out.append(" ")
        else:
            out.append(ch)
    return "".join(out)


class MessagesView:
    def __init__(self, state):
        self.error = pn.pane.Alert("", alert_type="danger", css_classes=["msg-error"], visible=False,
                                   sizing_mode="stretch_width", margin=(4, 8))
        self.info = pn.pane.Alert("", alert_type="info", css_classes=["msg-info"], visible=False,
                                  sizing_mode="stretch_width", margin=(4, 8))
        self.error_text = ""
        self.info_text = ""

    def show_error(self, text: str) -> None:
        self.error_text = text
        self.error.object = as_plain_markdown(text) if text else ""
        self.error.visible = bool(text)

    def show_info(self, text: str) -> None:
        self.info_text = text
        self.info.object = as_plain_markdown(text) if text else ""
        self.info.visible = bool(text)
