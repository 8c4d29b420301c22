"""One browser session's page: its state, its views, its scheduler, its layout.

``app/main.py`` (the directory app ``panel serve app`` runs once per session) calls
:func:`serve_page`. Without a server (tests, notebooks) :class:`Page` works the same, with every
update drawn at once.
"""

from __future__ import annotations

import logging

import panel as pn
from bokeh.model import Model
from bokeh.models import CustomJS

from stm_vis_app import compat, layout, persistence, scheduler
from stm_vis_app.session_state import SessionState
from stm_vis_app.views import registry
from stm_vis_app.views.export import ExportView
from stm_vis_app.views.messages import MessagesView
from stm_vis_app.views import status, surface3d
from stm_vis_app.views.status import StatusView

log = logging.getLogger("stm_vis.app")

#: Shown below the first tab's first views until the rest of the tab is built (after the first paint).
LATER_NOTE = ("<div role='status' style='color:#57606a;font-size:13px'>Loading the modes, the static sag, the 3D surface, "
              "the map and the peak trend…</div>")

#: Once the first page is drawn, the browser fetches and runs plotly.js (the 3D surface's 3.5 MB
#: library) while the server builds the rest of the first tab, instead of after it.
PLOTLY_EARLY_JS = surface3d.LOAD_PLOTLY_JS + """
requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(() => loadPlotly(url).catch(() => {}), 0)));
"""


def session_doc():
    doc = pn.state.curdoc
    return doc if doc is not None and getattr(doc, "session_context", None) is not None else None


class Page:
    """The state, views and scheduler of one session; ``root`` is the page to serve."""

    def __init__(self, *, doc=None, query: str | None = None, worker_pool: scheduler.WorkerPool | None = None,
                 build_layout: bool = True):
        self.doc = doc
        self.state = SessionState()
        if query:
            persistence.apply_query(self.state, query)  # before anything is drawn: the first page is the link's
            self.state.design.forget_history()
        self.scheduler = scheduler.SessionScheduler(
            self.state, doc=doc, worker_pool=worker_pool if worker_pool is not None else (scheduler.pool() if doc else None),
            on_status=self._status, on_error=self._view_error)
        self.views: dict[str, registry.View] = {}
        self.tab_specs = registry.tabs()
        self._holders: dict[str, pn.Column] = {}
        #: tab id -> its views that the first page goes without (built by after_first_paint)
        self._later: dict[str, list[str]] = {}
        self.tabs = None
        self.messages = MessagesView(self)
        self.status = StatusView(self)
        self.export = ExportView(self)
        for cls in registry.views_of_tab(None):
            self._add(cls)
        self.scheduler.active_tab = self.state.page.tab
        self._build_tab("design", first_paint=doc is not None)
        self.root = layout.build(self) if build_layout else None
        if self.state.page.tab != "design":
            self._build_tab(self.state.page.tab)
        if self.tabs is not None:
            self.tabs.active = self._tab_index(self.state.page.tab)
            self._tab_watcher = self.tabs.param.watch(self._on_tab_widget, "active")
        self.state.on_change(self._on_state_change)
        self._error_watchers = [(p, p.param.watch(lambda *e: self.status.render(), ["error_count"]))
                                for p in self.state.parts.values()]  # a refusal shows in the status at once
        self.scheduler.set_active_tab(self.state.page.tab)  # without a server: draws everything now
        if doc is not None:
            self.scheduler.run_now(max_stage=0)  # the first page carries the Bode view; the rest follows onload
            self.status.render()

    # -- views and tabs ------------------------------------------------------------------------------
    def _add(self, cls) -> None:
        view = cls(self)
        self.views[cls.name] = view
        self.scheduler.add_view(view)

    def tab_holder(self, tab_id: str) -> pn.Column:
        if tab_id not in self._holders:
            self._holders[tab_id] = pn.Column(sizing_mode="stretch_width", margin=0)
        return self._holders[tab_id]

    def _tab_index(self, tab_id: str) -> int:
        return [t.id for t in self.tab_specs].index(tab_id)

    def _build_tab(self, tab_id: str, *, first_paint: bool = False) -> None:
        """Build a tab's views and content (once: when it is first opened). For the first paint
        of a served page, only its stage-0 views and its ``layout``: its ``later`` part waits
        for :meth:`after_first_paint`."""
        holder = self.tab_holder(tab_id)
        if holder.objects:
            return
        tab = next(t for t in self.tab_specs if t.id == tab_id)
        first_paint = first_paint and tab.later is not None
        for cls in registry.views_of_tab(tab_id):
            if cls.name not in self.views and (not first_paint or cls.stage == 0):
                self._add(cls)
        if tab.layout is not None:
            holder.objects = [layout.phone_stacked(tab.layout(dict(self.views), self))]
        if first_paint:
            self._later[tab_id] = [cls.name for cls in registry.views_of_tab(tab_id) if cls.name not in self.views]
            holder.objects[0].append(pn.pane.HTML(LATER_NOTE, css_classes=["tab-later-note"], sizing_mode="stretch_width",
                                                  margin=(6, 12)))
        elif tab.later is not None:
            self._finish_tab(tab)

    def _finish_tab(self, tab: registry.Tab) -> None:
        """Build the rest of a tab's views and append its ``later`` part to its layout's column."""
        for cls in registry.views_of_tab(tab.id):
            if cls.name not in self.views:
                self._add(cls)
        column = self.tab_holder(tab.id).objects[0]
        keep = [obj for obj in column.objects if "tab-later-note" not in getattr(obj, "css_classes", ())]
        column.objects = [*keep, *tab.later(dict(self.views), self)]

    @property
    def pending_views(self) -> list[str]:
        """Views of the open tab that the first page went without and that are not built yet."""
        return list(self._later.get(self.state.page.tab, ()))

    def after_first_paint(self) -> None:
        """The browser rendered the first page (Panel's onload): build what it went without (in
        one message), then let the scheduler bring every due view up to date."""
        with self.scheduler.held():
            while self._later:
                tab_id, _names = self._later.popitem()
                self._finish_tab(next(t for t in self.tab_specs if t.id == tab_id))
            self.scheduler.set_active_tab(self.state.page.tab)  # the views just built are due and stale
            self.status.render()
        self.scheduler.start()

    def _on_tab_widget(self, event) -> None:
        tab_id = self.tab_specs[int(event.new)].id
        if not self.state.page.submit(tab=tab_id):
            self.tabs.active = self._tab_index(self.state.page.tab)

    def _on_state_change(self, names: set[str]) -> None:
        if "page.tab" in names:
            tab_id = self.state.page.tab
            self._build_tab(tab_id)
            if self.tabs is not None and self.tabs.active != self._tab_index(tab_id):
                self.tabs.active = self._tab_index(tab_id)
            self.scheduler.set_active_tab(tab_id)

    def open_tab(self, tab_id: str) -> bool:
        return self.state.page.submit(tab=tab_id)

    # -- scheduler callbacks -------------------------------------------------------------------------
    def _status(self) -> None:
        self.status.render()

    def _view_error(self, view, exc: BaseException) -> None:
        from stm_vis_app.safety import report

        part = self.state.design if type(view).tab in (None, "design") else next(
            (self.state.parts[p.KEY] for t in self.tab_specs if t.id == type(view).tab for p in t.parts), self.state.design)
        report(part, exc, f"drawing the {view.name} view")

    # -- lifetime ------------------------------------------------------------------------------------
    def connection_lost(self, event) -> None:
        """The page's websocket closed (Bokeh's public ``connection_lost`` document event, sent by
        the server as the socket closes): stop the work that nobody can see now, at once. Bokeh
        keeps the session until --unused-session-lifetime later (so that a page that reconnects
        finds its design), and :meth:`close` runs only then; a search must not hold a search slot
        of the worker (and a child process) for that long. Never raises: Bokeh calls this inside
        its connection cleanup."""
        for view in list(self.views.values()):
            stop = getattr(view, "stop_work", None)
            if stop is None:
                continue
            try:
                stop()
            except Exception:  # noqa: BLE001 - Bokeh's cleanup of the connection must go on
                log.exception("stopping %s's work failed", view.name)

    def close(self, *_) -> None:
        """The session ended: cancel its work and drop every callback (nothing keeps it alive)."""
        self.scheduler.close()
        for part, w in getattr(self, "_error_watchers", []):
            part.param.unwatch(w)
        self._error_watchers = []
        self.status.close()
        self.messages.close()
        self.state.close()


def serve_page():
    """Build this session's page and make it servable (called by app/main.py)."""
    from stm_vis_app import memory
    from stm_vis_app.safety import bound_log_records

    bound_log_records()
    memory.freeze_imports()
    # reconnect=True: after a server restart the page reconnects by itself (Panel ≥ 1.8) and, the
    # session being new, the state comes back from the page's address.
    pn.extension("tabulator", notifications=False, reconnect=True)
    # Callbacks report their own errors as one sentence (stm_vis_app.safety); anything that still
    # escapes is logged on the server and never shown as a traceback in the page.
    pn.config.exception_handler = lambda exc: log.error("unhandled callback error", exc_info=exc)
    doc = session_doc()
    compat.serve_stylesheets_locally(doc)  # before any model exists: nothing points at the CDN
    compat.deliver_queued_writes()  # once per process: no change waits behind a busy socket
    query = pn.state.location.search if pn.state.location is not None else ""
    if doc is not None:
        with doc.models.freeze():  # one model-graph walk for the whole page, not one per root
            page = Page(doc=doc, query=query)
            page.root.servable(title="stm-vis")
            for extra in layout.extra_roots(page):
                _servable(extra, doc)
        doc.js_on_event("document_ready", CustomJS(code=status.SKELETON_JS))
        doc.js_on_event("document_ready", CustomJS(args=dict(url=surface3d.PLOTLY_JS), code=PLOTLY_EARLY_JS))
        doc.on_event("connection_lost", page.connection_lost)  # searches stop when the tab goes
        pn.state.on_session_destroyed(page.close)
        pn.state.on_session_destroyed(memory.on_session_destroyed)  # give the closed session's memory back
        pn.state.onload(page.after_first_paint)  # the rest of the first tab, then every view's data
    else:
        page = Page(query=query)
        page.root.servable(title="stm-vis")
        for extra in layout.extra_roots(page):
            _servable(extra, None)
    return page


def _servable(obj, doc) -> None:
    """A root of the page: a Panel object, or a plain Bokeh model (the status element)."""
    if isinstance(obj, Model):
        if doc is not None:
            doc.add_root(obj)
        else:
            pn.pane.Bokeh(obj).servable(title="stm-vis")
    else:
        obj.servable(title="stm-vis")
