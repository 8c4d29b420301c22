"""The first page of a served session carries only the sidebar, the key strip and the Bode view;
the rest of the first tab is built once the browser reports the first page drawn (Panel's
onload: :meth:`stm_vis_app.page.Page.after_first_paint`), and the status element says "busy"
until every view of the open tab exists and has drawn."""

from __future__ import annotations

import panel as pn
import pytest
from bokeh.document import Document

from stm_vis_app.page import Page
from stm_vis_app.views import registry

#: The design tab's views below the Bode view (registered in stm_vis_app/views/*.py).
LATER = {"map", "surface", "peaks", "modes", "sag", "compare"}


@pytest.fixture
def served():
    """A page built the way the server builds it (a document), before the browser drew it."""
    doc = Document()
    page = Page(doc=doc)
    started = []
    page.scheduler.start = lambda: started.append(True)  # the runner needs the server's loop
    page.started = started
    yield page
    page.close()


def design_column(page) -> pn.Column:
    (column,) = page.tab_holder("design").objects
    return column


def test_the_first_page_has_only_the_stage_0_views_of_the_first_tab(served):
    design = {cls.name for cls in registry.views_of_tab("design")}
    assert LATER <= design  # what this test is about exists
    built = set(served.views)
    assert "bode" in built and not (LATER & built)
    assert {cls.name for cls in registry.views_of_tab("design") if cls.stage == 0} <= built
    assert {cls.name for cls in registry.views_of_tab(None)} <= built  # sidebar, key strip, address
    first = design_column(served).objects
    assert len(first) == 2 and "tab-later-note" in first[1].css_classes  # the Bode card, and what is coming
    assert served.scheduler.slots["bode"].ever_drawn  # drawn into the first page


def test_the_status_is_busy_until_the_rest_is_built_and_drawn(served):
    status = served.status.current
    assert status["busy"] and status["complete"] == -1
    assert set(served.pending_views) == set(status["views"]) - set(served.scheduler.slots)
    assert all(status["views"][name] == -1 for name in served.pending_views)
    assert LATER <= set(served.pending_views)

    served.after_first_paint()
    assert served.started == [True]  # then the scheduler brings every view up to date
    assert served.pending_views == [] and LATER <= set(served.views)
    later = design_column(served).objects
    assert len(later) > 2 and not any("tab-later-note" in o.css_classes for o in later)  # the note went
    assert served.status.current["busy"]  # built, not drawn yet
    served.scheduler.run_now()
    status = served.status.current
    assert not status["busy"] and status["complete"] == status["revision"]
    assert all(rev == status["revision"] for rev in status["views"].values())


def test_without_a_server_the_whole_tab_is_built_at_once():
    page = Page()
    try:
        assert LATER <= set(page.views) and page.pending_views == []
        column = design_column(page).objects
        assert len(column) > 2 and not any("tab-later-note" in o.css_classes for o in column)
        assert not page.status.current["busy"]
    finally:
        page.close()


def test_a_link_to_another_tab_defers_the_first_tab_too_and_is_not_busy_for_it():
    page = Page(doc=Document(), query="tab=budget")
    page.scheduler.start = lambda: None
    try:
        assert page.state.page.tab == "budget"
        assert "budget" in page.views and not (LATER & set(page.views))
        assert page.pending_views == []  # the open tab has nothing pending
        page.after_first_paint()
        assert LATER <= set(page.views)
    finally:
        page.close()
