"""Issue 4's tabs ("from floor to tip") and how they join the page.

:func:`add_tabs` takes the dashboard's main-area items, keeps the sticky key strip on top and
puts the rest into a first tab ("Stack design"), followed by the noise budget, the design
search, the rubber measurements and the damping comparison. That keeps the edit to
``app/dashboard.py`` to one call.

Update order: after an accepted change (of the design or of the floor inputs) only the view of
the *visible* tab is redrawn, on the next server tick (after the Bode message has gone out);
hidden views are redrawn when their tab is opened. Without a server document (tests) every
view is redrawn at once.

``.ftt-status-inner`` tells tests when an update finished (app/README_TESTING.md, section
"Floor to tip").
"""

from __future__ import annotations

import logging

import panel as pn
from panel.io import hold

from app.budget_state import FloorInputs, SearchInputs
from app.views.budget import BudgetView
from app.views.damping import DampingView
from app.views.rubber import RubberView
from app.views.search import SearchView

log = logging.getLogger("stm_vis.app")

TAB_NAMES = ("Stack design", "Floor to tip: noise budget", "Design search", "Rubber from measurements",
             "Hysteretic vs viscous")
#: Tab index -> view key of the views redrawn on changes.
DRAWN_TABS = {1: "budget", 4: "damping"}


def _session_doc():
    doc = pn.state.curdoc
    return doc if doc is not None and doc.session_context is not None else None


class FloorToTip:
    """The four issue-4 views of one session, their inputs and their status element."""

    def __init__(self, design, floor_inputs: FloorInputs | None = None, search_inputs: SearchInputs | None = None):
        self.design = design
        self.floor_inputs = floor_inputs or FloorInputs()
        self.budget = BudgetView(design, self.floor_inputs)
        self.rubber = RubberView(design)
        self.search = SearchView(design, measured=self.rubber.measured, inputs=search_inputs)
        self.damping = DampingView(design)
        self.changes = 0
        self.drawn = {"budget": -1, "damping": -1}
        self.active = 0
        self.status = pn.pane.HTML("", css_classes=["ftt-status"], sizing_mode="stretch_width", margin=(2, 8),
                                   styles={"font-size": "11px", "color": "#57606a"})
        self._doc = _session_doc()
        self.search._doc = self._doc
        self._pending = False
        self.tabs = None
        self._watchers = [
            (design, design.param.watch(self._on_change, "revision")),
            (self.floor_inputs, self.floor_inputs.param.watch(self._on_change, "revision")),
            (self.floor_inputs, self.floor_inputs.param.watch(self._render_status, "error_count")),
            (self.search.inputs, self.search.inputs.param.watch(self._render_status, "error_count")),
        ]
        self.rubber.notify = self._render_status
        self.search.notify = self._render_status
        self.budget.sync()
        self._refresh(force_all=self._doc is None)

    # -- updates -----------------------------------------------------------------------------
    def _on_change(self, *_) -> None:
        self.changes += 1
        if self._doc is None:
            self._refresh(force_all=True)
        else:
            self._schedule()

    def _schedule(self) -> None:
        self._render_status()
        if not self.busy:  # the visible tab draws nothing of this change: no tick needed
            return
        if not self._pending and self._doc is not None:
            self._pending = True
            self._doc.add_next_tick_callback(self._tick)

    def _tick(self) -> None:
        self._pending = False
        self._refresh()

    def _refresh(self, force_all: bool = False) -> None:
        keys = list(self.drawn) if force_all else [DRAWN_TABS[self.active]] if self.active in DRAWN_TABS else []
        with hold():
            for key in keys:
                if self.drawn[key] == self.changes:
                    continue
                view = self.budget if key == "budget" else self.damping
                try:
                    view.update()
                except Exception as exc:  # noqa: BLE001 - a message, never a traceback
                    log.exception("%s update failed", key)
                    self.floor_inputs.refuse(f"Something went wrong drawing the {key} view ({type(exc).__name__}: {exc}).")
                self.drawn[key] = self.changes
            self._render_status()

    def _on_tab(self, event) -> None:
        self.active = int(event.new)
        if self.active == 2:  # the search shows the rubber it would use (the measured one may be new)
            self.search._render_visibility()
        if self.active in DRAWN_TABS and self.drawn[DRAWN_TABS[self.active]] != self.changes:
            if self._doc is None:
                self._refresh()
            else:
                self._schedule()
        else:
            self._render_status()

    @property
    def errors(self) -> int:
        return self.floor_inputs.error_count + self.search.inputs.error_count + self.rubber.errors

    @property
    def busy(self) -> bool:
        behind = self.active in DRAWN_TABS and self.drawn[DRAWN_TABS[self.active]] != self.changes
        return behind or self.search.state == "running"

    def _render_status(self, *_) -> None:
        busy = "true" if self.busy else "false"
        self.status.object = (
            f'<span class="ftt-status-inner" data-changes="{self.changes}" data-budget="{self.drawn["budget"]}" '
            f'data-damping="{self.drawn["damping"]}" data-errors="{self.errors}" data-tab="{self.active}" '
            f'data-search-state="{self.search.state}" data-search-runs="{self.search.runs}" data-busy="{busy}">'
            f'floor to tip: {"updating…" if self.busy else "up to date"} · change {self.changes}</span>'
        )

    # -- layout and lifetime -----------------------------------------------------------------
    def make_tabs(self, first_tab) -> pn.Tabs:
        self.tabs = pn.Tabs(
            (TAB_NAMES[0], first_tab),
            (TAB_NAMES[1], self.budget.panel()),
            (TAB_NAMES[2], self.search.panel()),
            (TAB_NAMES[3], self.rubber.panel()),
            (TAB_NAMES[4], self.damping.panel()),
            dynamic=True, sizing_mode="stretch_width", css_classes=["main-tabs"], margin=(4, 4),
        )
        self._watchers.append((self.tabs, self.tabs.param.watch(self._on_tab, "active")))
        return self.tabs

    def cleanup(self, *_) -> None:
        """Drop watchers and callbacks so nothing keeps the session alive (panel #8580)."""
        for obj, w in self._watchers:
            try:
                obj.param.unwatch(w)
            except Exception:  # noqa: BLE001
                pass
        self._watchers = []
        self.rubber.notify = self.search.notify = None
        self._doc = self.search._doc = None


def add_tabs(dashboard, main_items: list) -> list:
    """The main area with issue 4's tabs: sticky key strip, then tabs (first: ``main_items``)."""
    ftt = getattr(dashboard, "floor_to_tip", None) or FloorToTip(dashboard.state)
    dashboard.floor_to_tip = ftt
    sticky = [item for item in main_items if "key-strip" in getattr(item, "css_classes", [])]
    rest = [item for item in main_items if all(item is not s for s in sticky)]
    tabs = ftt.make_tabs(pn.Column(*rest, sizing_mode="stretch_width"))
    if ftt._doc is not None:
        pn.state.on_session_destroyed(ftt.cleanup)
    return [*sticky, tabs, ftt.status]
