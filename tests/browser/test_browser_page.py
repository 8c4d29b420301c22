"""The dashboard loads in a real browser without errors."""

import pytest

pytestmark = pytest.mark.browser


def test_page_loads_without_console_errors(dashboard):
    page = dashboard.page
    assert dashboard.console.saw("Websocket connection 0 is now open"), dashboard.console.messages
    # At least one Bokeh figure with a drawn canvas and one plotly graph.
    assert page.locator(".bk-Canvas, .bk-canvas, canvas").count() > 0
    assert page.locator(".js-plotly-plot").count() > 0
    assert dashboard.console.errors() == []


@pytest.mark.parametrize("css", ["ctl-n", "ctl-mass", "ctl-k", "ctl-c", "ctl-eta", "ctl-freq", "ctl-target"])
def test_slider_titles_show_their_values(dashboard, css):
    title = dashboard.page.locator(f".{css} .bk-slider-title").first.inner_text()
    assert "undefined" not in title and "NaN" not in title, title
    assert any(ch.isdigit() for ch in title.split(":")[-1]), title
