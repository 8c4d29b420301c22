"""Button clicks handled in a locked tick of their session's document.

Panel may run a click through a coroutine (``Reactive._event_coroutine``, when a widget change of
the session is still pending), and ``pn.state.execute`` runs a coroutine with param's async
executor, outside Bokeh's document lock (holoviz/panel#5999, holoviz/panel#4324). A plain Bokeh
model changed there (the status element, a plot's data source) raises "_pending_writes should be
non-None when we have a document lock" in the page's callback, and the change never reaches the
browser: a search said "Searching…" forever. :meth:`SessionScheduler.call_soon` runs the handler
in a next-tick callback, which Bokeh always runs with the document locked (at once without a
server). The canary test is ``tests/app/test_search_rubber_damping_views.py::test_canary_panel_runs_coroutines_unlocked``.
"""

from __future__ import annotations

from stm_vis_app.safety import safe


def on_click(session, button, part, fn, what: str) -> None:
    """``button`` runs ``fn()`` in a locked tick; an error is reported on ``part`` as ``what``."""
    handler = safe(part, lambda: fn(), what)
    button.on_click(lambda _event: session.scheduler.call_soon(handler))
