"""The page's address always reproduces the page (stm_vis_app/persistence.py writes the query).

The query travels as the text of a hidden plain Bokeh ``Div``; a ``CustomJS`` on that text puts
it into the address bar in place (``history.replaceState``), so a drag does not fill the browser
history and nothing is echoed back to the server. One update is one string property of one
Bokeh model, like the status element (stm_vis_app/views/status.py): no Panel component, whose
per-message bookkeeping (``ReactiveESM._update_model``) cost about 5 ms of server time per change.
The same callback runs once when the document is ready, so a page opened without a query shows
its whole design in the address from the start.
"""

from __future__ import annotations

from bokeh.models import CustomJS, Div

from stm_vis_app import persistence
from stm_vis_app.views.registry import View, register_view

#: Put the Div's text (the query) into the address without a new history entry.
APPLY_JS = """
const q = div.text;
const loc = window.location;
const url = loc.pathname + (q ? '?' + q : '') + loc.hash;
if (url !== loc.pathname + loc.search + loc.hash) {
  window.history.replaceState(window.history.state, '', url);
}
"""


@register_view
class UrlView(View):
    name = "url"
    tab = None
    stage = 0
    order = 90
    reads = ("*",)

    @staticmethod
    def inputs(s):
        return persistence.query_of_values(*s.everything())

    def __init__(self, session):
        super().__init__(session)
        self.element = Div(text=persistence.query_of(self.state), render_as_text=True, visible=False,
                           css_classes=["page-address"], name="page-address")
        apply = CustomJS(args=dict(div=self.element), code=APPLY_JS)
        self.element.js_on_change("text", apply)
        doc = getattr(session, "doc", None)
        if doc is not None:
            doc.js_on_event("document_ready", apply)

    @property
    def query(self) -> str:
        return self.element.text

    def draw(self, query: str) -> None:
        if self.element.text != query:
            self.element.text = query

    def panel(self):
        return self.element
