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
