"""The one place where the app relies on Panel behaviour that has no public API.

Each workaround cites its upstream source, is applied only to the Panel versions it was checked
with (:data:`CHECKED_PANEL`), and has a canary in ``tests/app/test_compat.py`` that fails when
Panel changes the behaviour it relies on. On a Panel outside the checked range the workaround is
skipped with one warning in the log, and the app keeps working (only slower), so an upgrade
never breaks the page; the canary then says what to recheck.

What is *not* here, because the app avoids it:

* ``value_throttled`` (holoviz/panel#2675, fixed by holoviz/panel PR #8712: Panel never sent
  ``value_throttled`` to the browser after the server set ``value``, so a release at the old
  value was lost). The sliders bind to ``value``: every step of a drag is a change, which the
  scheduler coalesces (only the newest design of a session is computed), so no throttling and
  no stale browser-side copy exist.
* Panel's template fonts (the FAST design's Google-Fonts stylesheet): the page uses no Panel
  template (:mod:`stm_vis_app.layout`), so nothing loads from outside the server.

Stylesheets from the server, never the CDN (:func:`serve_stylesheets_locally`): a lab server
often has no internet (holoviz/panel#7073, #5167).

Button clicks in a locked tick (:func:`on_click`): Panel may run a click through a coroutine
(``Reactive._event_coroutine``, when a widget change of the session is still pending), and
``pn.state.execute`` runs a coroutine with param's async executor, outside Bokeh's document lock
(holoviz/panel#5999, holoviz/panel#4324). A plain Bokeh model changed there (the status element, a
plot's data source) raises "_pending_writes should be non-None when we have a document lock" in
the page's callback, and the change never reaches the browser: a search said "Searching…"
forever. Running the handler in a next-tick callback is right on every Panel (Bokeh always runs
those with the document locked), so this one is not limited to :data:`CHECKED_PANEL`.

Writes queued behind a busy websocket are sent (:func:`deliver_queued_writes`): Panel writes the
model changes of a callback to the websocket itself (``panel.io.document.unlocked``). When the
socket is busy it queues them for a task (``schedule_write_events``, added by holoviz/panel
PR #6028) that finds them only while the document's write block is set. A task that finishes its
writes clears the block; a task queued just before that, which starts just after, sees no block and
returns, leaving its messages queued until some later change of the session queues more (the same
code in Panel 1.9.4 ``_WRITE_MSGS`` and 1.10.2 ``_WRITE_EVENTS``; no upstream issue was found). On
a busy server the page then waited for an answer that never came: a preset chosen after a refused
value left "revision 11" on the status element for as long as nobody touched the page (2 of 9 runs
of tests/browser/test_browser_errors.py at load 6-14; a loop of a refused value then two preset
choices stalled within 2-20 rounds in each of 6 runs, while the server had drawn the change and
its queued task had returned; with the workaround, 99 rounds at load 9-14 passed and it restarted
a task 11 times). The workaround sets the block again and starts a task
when one returns with messages still queued and no block set, so every queued message is written
in its order.

Every tab as tall as its own content (:data:`TABS_FIT_CSS`, a stylesheet of the page's Tabs):
BokehJS lays a Tabs' children out in one grid cell (``grid-area: stack``) and Panel hides the
inactive ones with ``visibility: hidden`` and ``aria-hidden="true"`` (holoviz/panel PR #3329;
Panel 1.9 and 1.10 alike), so the cell, and each tab, is as tall as the tallest tab: below a short
tab the page scrolled through a screen or more of white (3000 px on a phone under "Measured
transmissibility"). Panel's ``dynamic=True`` renders only the active tab, but it sends a tab's
whole model (every plot's data, the 3D surface) again at each visit and leaves the hidden tabs
without browser views. The stylesheet instead takes the hidden children out of the cell
(absolutely placed at its top, their own natural height: nothing inside is laid out again) and
clips what they reach below it (``overflow-y: clip``, which makes no scroll box). A Tabs with a
clipping overflow loses its content-sized minimum in its flex column, so it is kept from
shrinking (``flex-shrink: 0``) and uncapped (``max-height: none``; BokehJS caps children at their
parent's height). If Panel stops marking hidden tabs with ``aria-hidden`` the rule matches
nothing and the tabs are as before, so it is not limited to :data:`CHECKED_PANEL`; the canary in
tests/app/test_compat.py and tests/browser/test_tab_heights.py say so.
"""

from __future__ import annotations

import logging

import panel as pn
from packaging.version import Version
from panel.reactive import Syncable

from stm_vis_app.safety import safe

log = logging.getLogger("stm_vis.app")

PANEL_VERSION = Version(pn.__version__)
#: Panel versions on which every workaround below was checked (canaries: tests/app/test_compat.py).
CHECKED_PANEL = (Version("1.9.0"), Version("1.11"))

_warned: set[str] = set()


def _checked(what: str) -> bool:
    lo, hi = CHECKED_PANEL
    if lo <= PANEL_VERSION < hi:
        return True
    if what not in _warned:
        _warned.add(what)
        log.warning("Panel %s is outside the checked range %s–%s: %s is not applied (see stm_vis_app/compat.py)",
                    PANEL_VERSION, lo, hi, what)
    return False


def local_dist_url() -> str:
    """Where this server serves Panel's own CSS, relative to the page (what Panel's page uses)."""
    from panel.io.resources import LOCAL_DIST

    return f"{pn.state.rel_path}/{LOCAL_DIST}" if pn.state.rel_path else LOCAL_DIST


def serve_stylesheets_locally(doc) -> None:
    """Make every stylesheet Panel gives this session's models point at the server.

    Panel writes its component stylesheets (theme CSS, ``css/loading.css``, ...) with its CDN
    address and rewrites them to the server's ``dist_url`` from the document's template
    variables (``Reactive._get_properties``, ``_update_model``). Panel sets ``dist_url`` only
    when it renders the page, and then rewrites only the models that are in the page at that
    moment: a model built earlier and sent later, or a stylesheet added by a change such as
    ``loading = True``, keeps the CDN address, and the browser requests it from
    cdn.holoviz.org, which a lab server without internet cannot reach (holoviz/panel#7073,
    #5167). Setting ``dist_url`` (a public Bokeh ``Document.template_variables`` entry that Panel
    reads) before the page is built closes that window. Panel's page sets the same value.
    """
    if doc is None or not _checked("serve_stylesheets_locally (template_variables['dist_url'])"):
        return
    doc.template_variables.setdefault("dist_url", local_dist_url())


def commit_at_once(*widgets) -> None:
    """Handle these widgets' browser changes on the next tick of the loop, not 50 ms later.

    Panel holds every browser property change for ``Syncable._debounce`` (50 ms) before it
    processes it, so that a burst of changes becomes one event; Bokeh *events* are processed at
    once (the distinction holoviz/panel PR #8077 describes; holoviz/panel PR #3200 added the
    per-class ``_priority_changes`` escape hatch, which runs the change outside the document
    lock). For our inputs every change is already a commit (a slider step, Enter or blur in an
    entry, a choice) and the scheduler coalesces bursts itself, so the wait only added 50 ms to
    every update (a third of the Bode redraw). A zero debounce keeps Panel's own path: a
    document timeout callback, run with the document lock.
    """
    if not _checked("commit_at_once (Syncable._debounce = 0)"):
        return
    for widget in widgets:
        if isinstance(widget, Syncable):
            widget._debounce = 0


def on_click(session, button, part, fn, what: str) -> None:
    """``button`` runs ``fn()`` in a locked next tick of ``session``'s document (at once without a
    server; module docstring); an error is reported on ``part`` as ``what``."""
    handler = safe(part, lambda: fn(), what)
    button.on_click(lambda _event: session.scheduler.call_soon(handler))


def _write_queue():
    """Panel's per-document queue of messages for :func:`deliver_queued_writes` (None: unknown)."""
    import panel.io.document as pdoc

    for name in ("_WRITE_EVENTS", "_WRITE_MSGS"):  # Panel 1.10, Panel 1.9
        queue = getattr(pdoc, name, None)
        if queue is not None:
            return queue
    return None


def deliver_queued_writes() -> bool:
    """Make Panel write every message it queued behind a busy websocket (module docstring).

    Wraps ``panel.io.document._dispatch_msgs`` once per process; returns whether the wrapper is in
    place. Panel looks the function up by name each time it starts or restarts a task, so the
    wrapper runs for every task."""
    import panel.io.document as pdoc

    current = getattr(pdoc, "_dispatch_msgs", None)
    if getattr(current, "stm_vis_delivers_queued_writes", False):
        return True
    queue = _write_queue()
    if (current is None or queue is None or not hasattr(pdoc, "_WRITE_BLOCK")
            or not hasattr(pdoc, "_dispatch_write_task")
            or not _checked("deliver_queued_writes (panel.io.document._dispatch_msgs)")):
        return False

    async def dispatch_msgs(doc):
        await current(doc)
        if queue.get(doc) and doc not in pdoc._WRITE_BLOCK:  # returned and left messages queued
            pdoc._WRITE_BLOCK[doc] = True
            log.debug("Panel left writes queued with no task to write them: starting one")
            pdoc._dispatch_write_task(doc, pdoc._dispatch_msgs, doc)

    dispatch_msgs.stm_vis_delivers_queued_writes = True
    dispatch_msgs.__wrapped__ = current
    pdoc._dispatch_msgs = dispatch_msgs
    return True


#: Each tab of a ``pn.Tabs`` as tall as its own content (a stylesheet of the Tabs; module docstring).
TABS_FIT_CSS = """
:host { position: relative; overflow-y: clip; flex-shrink: 0; max-height: none; }
:host > [aria-hidden="true"] { position: absolute; left: 0; right: 0; top: 0; max-height: none; }
"""
