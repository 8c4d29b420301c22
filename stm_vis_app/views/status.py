"""The machine-readable update status, and the page's "I painted it" acknowledgement.

A plain Bokeh ``Div`` whose text is one element (app/README_TESTING.md)::

    <span class="app-status-inner" data-revision=… data-complete=… data-<view>=… … data-seq=…
          data-ack=… data-busy=…>up to date · revision R</span>

One status update is one string property of one Bokeh model: no Panel component, so none of
Panel's per-update bookkeeping (a ``JSComponent`` re-serialised its parameters through
``ReactiveESM._update_model`` on every message, about 5 ms of server time each, measured by
benchmarks/bench_cost.py).

The acknowledgement is plain Bokeh too: a ``CustomJS`` on the text waits two animation frames
after the page applied a message that asks for one (``data-ack`` = its sequence number; the frame
that shows the message has then been produced) and writes that number into the Div's ``tags``,
which BokehJS sends to the server like any property the page changes; ``on_change("tags")`` hands it to
the scheduler, which waits for it before it sends a heavier message (stm_vis_app/scheduler.py).
Only a message that a later stage waits for asks (``data-ack`` grows); the others are not
acknowledged, so the page sends nothing back for them.
"""

from __future__ import annotations

import html

from bokeh.models import CustomJS, Div

#: Two frames after a message that asks for it (``data-ack`` larger than the last one answered),
#: report its number back; a newer request that arrived meanwhile is answered in turn.
ACK_JS = """
const asked = (t) => { const m = /data-ack="(\\d+)"/.exec(t); return m ? Number(m[1]) : 0; };
const st = cb_obj.__stm_ack || (cb_obj.__stm_ack = {pending: false, answered: 0});
const arm = () => {
  const seq = asked(cb_obj.text);
  if (st.pending || seq <= st.answered) return;
  st.pending = true;
  requestAnimationFrame(() => requestAnimationFrame(() => {
    st.pending = false; st.answered = seq; cb_obj.tags = [seq];
    arm();
  }));
};
arm();
"""

#: The loading skeleton of app/templates/index.html goes once the page is live.
SKELETON_JS = """
requestAnimationFrame(() => { const sk = document.getElementById('stm-skeleton'); if (sk) sk.remove(); });
"""

#: Fixed keys, in their attribute order (views come between ``complete`` and ``errors``).
HEAD = ("revision", "complete")
TAIL = ("errors", "tab", "search_state", "search_runs", "seq", "ack", "busy")


def status_html(values: dict) -> str:
    """The status element's markup (every value escaped)."""
    def attr(name, value):
        text = ("true" if value else "false") if isinstance(value, bool) else str(value)
        return f' data-{name.replace("_", "-")}="{html.escape(text, quote=True)}"'

    attrs = "".join(attr(k, values[k]) for k in HEAD)
    attrs += "".join(attr(k, v) for k, v in values["views"].items())
    attrs += "".join(attr(k, values[k]) for k in TAIL)
    label = f"{'updating…' if values['busy'] else 'up to date'} · revision {values['revision']}"
    return f'<span class="app-status-inner"{attrs}>{label}</span>'


class StatusView:
    """Keeps the status element equal to the scheduler's bookkeeping (sends only when it changed)."""

    def __init__(self, session):
        self.session = session
        #: what the element shows now (tests and notebooks read it)
        self.current: dict = self.values()
        self.element = Div(text=status_html(self.current), css_classes=["app-status"], sizing_mode="stretch_width",
                           margin=(8, 8), height=18, styles={"font-size": "11px", "color": "#57606a"})
        self.element.js_on_change("text", CustomJS(code=ACK_JS))
        self.element.on_change("tags", self._on_tags)
        self._listening = True

    def values(self) -> dict:
        sch = self.session.scheduler
        views = {name: slot.drawn_revision for name, slot in sch.slots.items()}
        # views of the open tab that the first page went without: not built, so nothing drawn
        pending = getattr(self.session, "pending_views", ())
        views.update(dict.fromkeys(pending, -1))
        search = self.session.views.get("search")
        return dict(revision=sch.revision, complete=-1 if pending else sch.complete, views=views,
                    errors=self.session.state.error_count, tab=sch.active_tab or "design",
                    search_state=getattr(search, "run_state", "idle"), search_runs=getattr(search, "runs", 0),
                    seq=sch.seq_sent, ack=sch.seq_asked,
                    busy=sch.busy or bool(pending) or getattr(search, "run_state", "") == "running")

    def render(self) -> None:
        values = self.values()
        if values != self.current:
            self.current = values
            self.element.text = status_html(values)

    def _on_tags(self, _attr, _old, new) -> None:
        """The page's acknowledgement: ``tags == [seq]`` (anything else a client sends is ignored)."""
        if isinstance(new, list) and len(new) == 1:
            self.session.scheduler.painted(new[0])

    def close(self) -> None:
        """Drop the acknowledgement callback (the Div would otherwise keep the session alive); twice is fine."""
        if self._listening:
            self._listening = False
            self.element.remove_on_change("tags", self._on_tags)
