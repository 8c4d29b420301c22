"""The dashboard loads in a real browser without errors."""

import re

import pytest

from stm_vis_testkit import browser as bh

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
    assert "e+" not in title and not any(f"{d}e" in title for d in "0123456789"), title  # 81200, not 8.12e4


def test_slider_labels_say_the_designs_value(dashboard):
    """A value a fit or a search sets a tenth of a step away (81000 -> 81200) moves the handle and
    its label; a typed value with more digits is the label at the handle; the loss factor between
    its 0.01 steps; the labels written as the boxes write numbers (81200, not 8.12e4)."""
    page = dashboard.page

    def title(css):
        return page.locator(f".{css} .bk-slider-title").first.inner_text()

    for typed in ("81000", "81200", "81234"):
        dashboard.change(lambda typed=typed: bh.fill_entry(page, "ctl-k-entry", typed))
        assert title("ctl-k") == f"K [N/m]: {typed}"
    dashboard.change(lambda: bh.fill_entry(page, "ctl-mass-entry", "0.0108"))
    assert title("ctl-mass") == "M per stage [kg]: 0.0108"
    dashboard.change(lambda: bh.fill_entry(page, "ctl-eta-entry", "0.123"))
    assert title("ctl-eta") == "loss factor η: 0.123"
    dashboard.change(lambda: bh.fill_entry(page, "ctl-c-entry", "0.005"))
    assert title("ctl-c") == "C [N·s/m] = 0.005: below the slider's 0.01"
    dashboard.change(lambda: bh.fill_entry(page, "ctl-fmax-entry", "20000"))
    assert title("ctl-freq") == "frequency range [Hz]: 1 .. 20000"
    dashboard.change(lambda: bh.press_slider(page, "ctl-k", "ArrowRight"))  # a step: 3 digits again
    k = title("ctl-k")  # where noUiSlider's keyboard step lands (81300 or so): 3 digits, as submitted
    assert re.fullmatch(r"K \[N/m\]: 8[1-3]\d00", k), k
    assert k == f"K [N/m]: {bh.design_line(page)['K']:.0f}"
