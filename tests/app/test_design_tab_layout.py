"""The design tab's figures as they are built for the browser: legends under the plots (beside one,
a phone's card had 170 px left for the data; inside, they covered it), titles short enough for a
phone's plot, the Eq. 8 table's cells named for a phone's one-block-per-claim layout. The browser
side (what BokehJS lays out at each screen size) is tests/browser/test_browser_design_views.py."""

from __future__ import annotations

import html
import re

import pytest
from bokeh.models import Legend

from stm_vis_app.page import Page
from stm_vis_app.views import surface_map


@pytest.fixture
def page():
    p = Page()
    yield p
    p.close()


def legends(fig) -> dict[str, list]:
    return {side: [r for r in getattr(fig, side) if isinstance(r, Legend)]
            for side in ("center", "left", "right", "above", "below")}


def test_mode_shape_legend_is_under_the_plot_in_rows_of_three(page):
    fig = page.views["modes"].fig
    found = legends(fig)
    assert [len(v) for k, v in found.items() if k != "below"] == [0, 0, 0, 0]
    [legend] = found["below"]
    assert legend.orientation == "horizontal" and legend.ncols == 3
    assert page.state.design.submit(n=6)
    labels = [i.label["value"] for i in legend.items if i.visible]
    assert len(labels) == 6 and all(re.fullmatch(r"\d: [0-9.]+ k?Hz", s) for s in labels), labels


def test_peak_trend_legend_is_under_the_plot_and_the_frame_keeps_its_height(page):
    from stm_vis_app.views.peaks import FRAME_HEIGHT, LEGEND_ROW_PX

    view = page.views["peaks"]
    found = legends(view.fig)
    assert found["center"] == [] and len(found["below"]) == 1
    page.state.apply_preset("fig5")
    three = view.fig.height
    assert three >= FRAME_HEIGHT + 3 * LEGEND_ROW_PX
    assert page.state.view.submit(trend_dampings=[1.0, 3.0, 10.0, 30.0, 100.0])
    assert sum(i.visible for i in view.legend_items) == 5
    assert view.fig.height == three + 2 * LEGEND_ROW_PX  # two more rows, the frame's height unchanged


def test_map_title_is_short_and_the_card_says_the_rest(page):
    assert page.views["map"].map.title.text == surface_map.MAP_TITLE
    # ~7.5 px a character at Bokeh's bold 13 px: 24 characters fit a phone's ~250 px frame
    assert len(surface_map.MAP_TITLE) <= 24
    from stm_vis_app.views import design_tab

    cards = design_tab.design_later(page.views, page)
    titles = [getattr(o, "title", "") for o in cards] + [getattr(c, "title", "") for o in cards for c in getattr(o, "objects", [])]
    assert any("white line is the main peak" in t and "tap a K" in t for t in titles), titles


def test_eq8_table_names_every_cell_for_a_phone(page):
    table = page.views["peaks"].paper_pane.object
    heads = [html.unescape(h) for h in re.findall(r"<th>(.*?)</th>", table)]
    for row in re.findall(r"<tr>(<td.*?)</tr>", table):
        assert [html.unescape(x) for x in re.findall(r"data-label='(.*?)'", row)] == heads


def test_compare_section_titles_are_wrappable_spans(page):
    from stm_vis_app.views.compare import compare_html, compare_inputs, compare_table

    columns, rows = compare_table(compare_inputs(page.state))
    out = compare_html(columns, rows)
    sections = re.findall(r'<th scope="rowgroup" colspan="\d+">(.*?)</th>', out)
    assert sections and all(s.startswith("<span>") and s.endswith("</span>") for s in sections)
