"""Canaries: each fails when Panel changes what stm_vis_app/compat.py (or a documented Panel
extension point the app uses) relies on. Recheck compat.py when one fails."""

import inspect

import pytest
from packaging.version import Version

import panel as pn

from stm_vis_app import compat


class _RecordingDoc:
    """Stands in for a served Document: records how Panel schedules a browser change."""

    session_context = True  # Panel's server path

    def __init__(self):
        self.scheduled = []

    def add_timeout_callback(self, callback, timeout_ms):
        self.scheduled.append(("after", timeout_ms))

    def add_next_tick_callback(self, callback):
        self.scheduled.append(("next tick", 0))


def test_the_installed_panel_is_in_the_checked_range():
    lo, hi = compat.CHECKED_PANEL
    assert lo <= Version(pn.__version__) < hi, (
        f"Panel {pn.__version__}: recheck every workaround in stm_vis_app/compat.py, then widen CHECKED_PANEL")


@pytest.mark.parametrize("widget", [pn.widgets.FloatSlider(start=0, end=1), pn.widgets.FloatInput(), pn.widgets.Select(options=["a"])])
def test_commit_at_once_skips_panels_50_ms_debounce(widget):
    # Panel delays each browser change by Syncable._debounce (50 ms). This drives Panel's own entry
    # point for a browser change, so it fails if Panel drops or renames the mechanism.
    from panel.reactive import Syncable

    assert Syncable._debounce > 0  # what the workaround is for
    doc = _RecordingDoc()
    widget._events.clear()
    try:
        widget._server_change(doc, "ref", None, "value", None, widget.value)
        assert doc.scheduled == [("after", Syncable._debounce)]  # Panel's default: 50 ms later
        doc.scheduled.clear()
        widget._events.clear()
        compat.commit_at_once(widget)
        widget._server_change(doc, "ref", None, "value", None, widget.value)
    finally:
        widget._events.clear()
    assert doc.scheduled == [("after", 0)]  # a document timeout callback (run with the document lock), due at once


def test_the_pages_paint_report_reaches_the_scheduler():
    # The status element is a plain Bokeh Div; the page reports a painted message by setting its
    # ``tags`` to [seq] (public Bokeh: a property changed in the page is sent to the server and
    # runs the model's on_change callbacks). Anything else in ``tags`` is ignored.
    from bokeh.document import Document

    from stm_vis_app.page import Page

    page = Page()
    doc = Document()
    doc.add_root(page.status.element)
    page.scheduler.seq_sent = 7
    doc.apply_json_patch({"events": [{"kind": "ModelChanged", "model": {"id": page.status.element.id},
                                      "attr": "tags", "new": [7]}]})
    assert page.scheduler.seq_painted == 7
    page.status.element.tags = ["x" * 10, 99]  # not one number: ignored
    assert page.scheduler.seq_painted == 7
    page.close()


def test_value_throttled_is_still_not_needed():
    # The sliders bind to ``value`` (stm_vis_app/compat.py explains why holoviz/panel#2675 does not
    # touch the app). If Panel ever stops sending ``value`` on every step of a drag, the dashboard
    # would update only on release: this checks the widget still links ``value`` to the browser.
    s = pn.widgets.FloatSlider(start=0, end=1)
    assert "value" in s._linked_properties


def _stylesheet_urls(doc) -> set[str]:
    from bokeh.models import ImportedStyleSheet

    return {str(s.url) for s in doc.select({"type": ImportedStyleSheet})}


def _served_like(doc) -> None:
    """A pane that shows Panel's loading spinner after the page is up (what once made the page
    request cdn.holoviz.org/.../css/loading.css on a server without internet)."""
    md = pn.pane.Markdown("x")
    doc.add_root(pn.Column(md, pn.widgets.FloatSlider(), pn.Tabs(("a", pn.pane.HTML("y")))).get_root(doc))
    md.loading = True


def test_panel_still_points_stylesheets_at_its_cdn_without_dist_url():
    # What serve_stylesheets_locally works around (holoviz/panel#7073): if this fails, Panel no
    # longer writes CDN addresses into models before the page is rendered; recheck the workaround.
    from bokeh.document import Document

    doc = Document()
    _served_like(doc)
    assert any(u.startswith("https://cdn.holoviz.org/") for u in _stylesheet_urls(doc))


def test_serve_stylesheets_locally_leaves_no_off_host_stylesheet():
    from bokeh.document import Document

    doc = Document()
    compat.serve_stylesheets_locally(doc)
    _served_like(doc)
    urls = _stylesheet_urls(doc)
    assert any("css/loading.css" in u for u in urls)  # the spinner's stylesheet is there ...
    assert urls and all(u.startswith(compat.local_dist_url()) for u in urls), urls  # ... from this server


def test_canary_panel_runs_coroutines_unlocked():
    """compat.on_click runs button handlers in a locked next tick because Panel's
    ``State.execute`` hands a coroutine (a click behind a pending widget change) to param's async
    executor, outside Bokeh's document lock (holoviz/panel#5999). When this fails, Panel changed
    that path: check whether the workaround is still needed."""
    assert "async_executor" in inspect.getsource(type(pn.state).execute)
    assert "_event_coroutine" in inspect.getsource(pn.reactive.Reactive._server_event)


def test_canary_panel_hides_inactive_tabs_in_one_grid_cell_with_aria_hidden():
    """compat.TABS_FIT_CSS takes the tabs Panel marks ``aria-hidden="true"`` (and hides with
    ``visibility: hidden``, holoviz/panel PR #3329) out of the grid cell BokehJS stacks every tab
    in. Read from the bundles the browser runs: when this fails, Panel hides tabs another way (the
    rule then matches nothing, and tests/browser/test_tab_heights.py fails) or BokehJS no longer
    stacks them (the rule may be unneeded): recheck compat.py."""
    import re
    from pathlib import Path

    import bokeh

    panel_js = (Path(pn.__file__).parent / "dist" / "panel.min.js").read_text(encoding="utf-8")
    assert re.search(r'visibility\s*=\s*"hidden"[^}]{0,200}setAttribute\(\s*"aria-hidden"\s*,\s*"true"\s*\)', panel_js)
    bokeh_js = (Path(bokeh.__file__).parent / "server" / "static" / "js" / "bokeh.min.js").read_text(encoding="utf-8")
    assert re.search(r'grid_area\s*:\s*"stack"', bokeh_js)


def test_the_pages_tabs_carry_the_fit_stylesheet():
    from stm_vis_app.page import Page

    page = Page()
    try:
        assert compat.TABS_FIT_CSS in page.tabs.stylesheets
    finally:
        page.close()


# -- deliver_queued_writes: Panel's queue of writes behind a busy websocket ----------------------


def _write_race(dispatch) -> list:
    """Drive Panel's own write queue through the order that stranded a message on a busy server:
    a queued write finishes (its task resumes next) just as another message is queued (its task
    starts after). The transport is Panel's ``extra_socket_handlers`` hook, so nothing but the
    queue is stood in for. Returns the messages written, in order."""
    import asyncio
    from types import SimpleNamespace
    from unittest import mock

    import panel.io.document as pdoc
    from bokeh.document import Document

    written, in_flight = [], []

    class Socket:
        pass

    class Connection:  # a ServerConnection as Panel's queue uses it (a dict key)
        _socket = Socket()
        protocol = SimpleNamespace(create=lambda kind, events: (kind, *events))

    def write(conn, msg=None, events=None):
        done = asyncio.get_running_loop().create_future()
        written.append(msg)
        in_flight.append(done)
        return [done]

    conn = Connection()
    doc = Document()

    async def race():
        pdoc.schedule_write_events(doc, [conn], ["first"])  # its task writes; the write is in flight
        for _ in range(10):
            await asyncio.sleep(0)
        assert written == [("PATCH-DOC", "first")], written
        in_flight[0].set_result(None)  # the first task resumes on the next turn of the loop ...
        pdoc.schedule_write_events(doc, [conn], ["second"])  # ... and this one's task starts after it
        for _ in range(50):  # a task that writes needs 3-4 turns; 50 leave room for a restarted one
            await asyncio.sleep(0)
            for done in in_flight:
                if not done.done():
                    done.set_result(None)

    with mock.patch.dict(pdoc.extra_socket_handlers, {Socket: write}), mock.patch.object(pdoc, "_dispatch_msgs", dispatch):
        asyncio.run(race())
        left = pdoc._WRITE_BLOCK.get(doc), bool(compat._write_queue().get(doc))
    return written, left


def _panels_dispatch():
    import panel.io.document as pdoc

    return getattr(pdoc._dispatch_msgs, "__wrapped__", pdoc._dispatch_msgs)


def test_canary_panel_strands_a_write_queued_as_another_finishes():
    # The bug compat.deliver_queued_writes works around: Panel's own task returns without writing
    # the second message, which stays queued. When this fails Panel writes it itself: drop the
    # workaround (and this canary).
    written, (block, queued) = _write_race(_panels_dispatch())
    assert written == [("PATCH-DOC", "first")] and queued and not block, (written, block, queued)


def test_deliver_queued_writes_writes_the_stranded_message_in_order():
    import panel.io.document as pdoc

    assert compat.deliver_queued_writes() and compat.deliver_queued_writes()  # installed once
    wrapped = pdoc._dispatch_msgs
    assert wrapped.stm_vis_delivers_queued_writes and wrapped.__wrapped__ is _panels_dispatch()
    written, (block, queued) = _write_race(wrapped)
    assert written == [("PATCH-DOC", "first"), ("PATCH-DOC", "second")], written
    assert not queued and not block, "the queue and its block must be empty once everything is written"
