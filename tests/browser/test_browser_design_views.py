"""The design tab's other views (modes, sag, 3D surface, map, peak trend, Eq. 8 table, designs side
by side) at every size of screen: a phone (390×844, mobile emulation), a 1024×768 laptop and a
1400×900 desktop. No legend over the data or beside a plot that a phone's card cannot spare, no
title longer than its plot, no clipped word, no table squeezed into a strip, no 3D tick label cut
at the card's edge.

Each screen is a fresh session opened at the paper's Fig. 5 case (its peak trend has the three C
lines of Eq. 8, the longest legend). What a plot draws on its canvas is read from BokehJS's own
layout (the frame, the legend's box) and measured with the canvas's own font metrics.
"""

from __future__ import annotations

import io

import pytest

from stm_vis_testkit import browser as bh
from tests.browser.canvas_fit import canvases
from tests.browser.test_browser_layout import BEYOND_JS, DESKTOP, LAPTOP, PHONE, clipped, open_at

pytestmark = pytest.mark.browser

SCREENS = {"phone": (PHONE, True), "laptop": (LAPTOP, False), "desktop": (DESKTOP, False)}

#: Bokeh figures of these views, by model name.
FIGURES = ("modes-fig", "peaks-fig", "map-fig")

def _wait_for_design_views(page) -> None:
    """The design tab's later views are built after the first paint: wait until they are drawn."""
    for sel in (".plot-modes-fig", ".plot-peaks-fig", ".plot-map-fig", ".table-peaks", ".card-sag"):
        page.locator(sel).first.wait_for(state="visible")
    page.wait_for_function(
        """() => { const g = window.__stmDeepQuery('.js-plotly-plot');
                   return g && g.data && g.data[0] && g.data[0].z && g.data[0].z.length > 0; }""", polling=100)
    bh.wait_for_quiet(page, quiet_ms=500)


@pytest.fixture(scope="module")
def screens(browser, dashboard_server):
    opened = {}
    try:
        for key, (viewport, mobile) in SCREENS.items():
            ctx, page, console = open_at(browser, dashboard_server, viewport, mobile=mobile, case="fig5")
            opened[key] = (ctx, page, console)
            _wait_for_design_views(page)
        yield {k: v[1] for k, v in opened.items()}
        for key, (_ctx, _page, console) in opened.items():
            assert console.errors() == [], (key, console.errors())
    finally:
        for ctx, _page, _console in opened.values():
            ctx.close()


def plot_layout(page, name: str) -> dict:
    page.locator(f".plot-{name}").first.scroll_into_view_if_needed()
    layout = canvases(page, [name])[name]
    assert layout is not None, f"no drawn figure named {name!r}"
    return layout


@pytest.mark.parametrize("screen", list(SCREENS))
def test_legends_sit_under_their_plots_and_leave_the_data_alone(screens, screen):
    page = screens[screen]
    for name in ("modes-fig", "peaks-fig"):
        lay = plot_layout(page, name)
        frame, plot = lay["frame"], lay["plot"]
        [legend] = lay["legends"]
        assert legend["side"] == "below" and legend["visible"] and legend["entries"] >= 3, (name, legend)
        box = legend
        # under the data frame (not over the curves, the points or the axis labels beside them) ...
        assert box["top"] >= frame["bottom"], (name, box, frame)
        # ... and every entry inside the plot: a legend wider than the card would be cut
        assert box["left"] >= plot["left"] - 0.5 and box["right"] <= plot["right"] + 0.5, (name, box, plot)
        assert box["bottom"] <= plot["bottom"] + 0.5, (name, box, plot)
        # The data get the plot's width but for the axis labels and the toolbar: on the phone the
        # legend beside the mode shapes left the frame 170 of 370 px (46 %); without it the frame is
        # ~270 px (73 %: 60 px of y labels, 30 px of toolbar). 65 % fails the former layout.
        assert frame["w"] >= 0.65 * plot["w"], (name, screen, frame, plot)


@pytest.mark.parametrize("screen", list(SCREENS))
def test_plot_titles_fit_their_plots(screens, screen):
    # A Bokeh title does not wrap: one wider than the frame ran under the toolbar and was cut
    # ("Top stage dB; tap to pick K (white line: main pea" on a phone).
    page = screens[screen]
    for name in FIGURES:
        lay = plot_layout(page, name)
        assert lay["title"] and lay["titleWidth"] <= lay["frame"]["w"], (name, screen, lay["title"],
                                                                        lay["titleWidth"], lay["frame"])


def test_phone_eq8_table_gives_each_note_the_screens_width(screens):
    # As columns, the notes had ~100 px and the table grew 1300 px tall; on a phone each claim
    # is a block and each cell a line named by its column.
    page = screens["phone"]
    host = page.locator(".table-peaks").first
    host.scroll_into_view_if_needed()
    cells = host.evaluate("""(h) => { const root = h.shadowRoot || h; const t = root.querySelector('table.peaks-paper');
      const notes = [...t.querySelectorAll('td[data-label^="why"]')].filter((td) => td.textContent.trim());
      const before = notes.length ? getComputedStyle(notes[0], '::before').content : '';
      return {table: t.getBoundingClientRect().width, scroll: t.scrollWidth, client: t.clientWidth,
              notes: notes.map((td) => td.getBoundingClientRect().width), before,
              header: getComputedStyle(t.querySelector('tr')).display}; }""")
    assert len(cells["notes"]) >= 3, cells
    # 90 %: the block's own 2 px padding on each side of a ~350 px table
    assert min(cells["notes"]) >= 0.9 * cells["table"], cells
    assert cells["scroll"] <= cells["client"] + 1, cells
    assert cells["header"] == "none" and "why they differ" in cells["before"], cells


def test_wider_screens_keep_eq8_as_a_table(screens):
    for screen in ("laptop", "desktop"):
        host = screens[screen].locator(".table-peaks").first
        header = host.evaluate("(h) => getComputedStyle((h.shadowRoot || h).querySelector('table.peaks-paper tr')).display")
        assert header == "table-row", (screen, header)


@pytest.mark.parametrize("screen", list(SCREENS))
def test_design_tab_views_show_no_clipped_words_and_stay_on_screen(screens, screen):
    page = screens[screen]
    for sel in (".table-modes", ".card-sag", ".table-peaks", ".table-peaks-current"):
        page.locator(sel).first.scroll_into_view_if_needed()
        assert clipped(page, sel) == [], (screen, sel)
    assert clipped(page, ".main-tabs") == [], screen  # the cards' titles too, once every view is built
    widths = page.evaluate(BEYOND_JS, [])
    assert widths["scroll"] <= widths["client"] and widths["beyond"] == [], (screen, widths)


def _scene_png(page) -> bytes:
    host = page.locator(".plot-surface3d").first
    host.scroll_into_view_if_needed()
    bh.settle_for_screenshot(page)
    host.scroll_into_view_if_needed()
    return host.screenshot(animations="disabled", caret="hide")


@pytest.mark.parametrize("screen", ["phone", "laptop"])
def test_3d_scene_draws_nothing_up_to_the_cards_edges(screens, screen):
    # A tick label or axis title cut at the card's edge leaves its pixels in the card's first or
    # last columns; a scene that fits leaves them the page's white.
    from PIL import Image

    img = Image.open(io.BytesIO(_scene_png(screens[screen]))).convert("L")
    w, h = img.size
    edge = 3  # px: the outermost columns on each side
    # Below plotly's modebar (its icons end ~40 px down, right-aligned but ~10 px from the edge).
    # Not the last row: a scene whose box starts at a fractional y is shot one row taller, and that
    # row is the card's bottom border.
    dark = [(x, y) for x in [*range(edge), *range(w - edge, w)] for y in range(40, h - 1) if img.getpixel((x, y)) < 235]
    assert dark == [], (screen, img.size, dark[:10])


def _pin(page, stiffness: str | None = None) -> None:
    """Pin the current design (from the drawer: the phone's sidebar), then type another K."""
    page.locator(".btn-pin button").first.evaluate("(b) => b.click()")
    bh.wait_for_quiet(page, quiet_ms=400)
    if stiffness is not None:
        box = bh.entry_input(page, "ctl-k-entry")
        bh.wait_for_revision(page, lambda: (box.fill(stiffness), box.press("Enter")))


#: The phone's designs-side-by-side blocks, read from the page: the table's and its box's widths,
#: each number's block (its name and, per design, the name before the value, the value's lines
#: and whether the line fits its block).
COMPARE_JS = """(h) => { const root = h.shadowRoot || h;
  const wrap = root.querySelector('.pc-wrap'), t = root.querySelector('table.pc');
  const lines = (el) => { const r = document.createRange(); r.selectNodeContents(el);
    return new Set([...r.getClientRects()].filter((q) => q.width > 0).map((q) => Math.round(q.top))).size; };
  const rows = [...t.querySelectorAll('tbody tr:not(.sect)')].map((tr) => ({
    name: tr.querySelector('th').innerText,
    cells: [...tr.querySelectorAll('td')].map((td) => ({
      label: getComputedStyle(td, '::before').content, value: td.innerText, lines: lines(td.lastChild || td),
      fits: td.scrollWidth <= td.clientWidth + 1, left: td.getBoundingClientRect().left, right: td.getBoundingClientRect().right}))}));
  const heads = [...t.querySelectorAll('thead th')].map((th) => th.innerText);
  const w = wrap.getBoundingClientRect();
  return {scroll: wrap.scrollWidth, client: wrap.clientWidth, wrap: {left: w.left, right: w.right}, rows, heads,
          head_row: getComputedStyle(t.querySelector('thead tr')).display}; }"""


def test_phone_compares_pinned_designs_up_to_the_limit_without_scrolling_sideways(screens):
    # Three designs fitted 390 px as columns; a fourth did not, and the table scrolled sideways in
    # its box, hiding the designs being compared. As one block per number, each design a line named
    # by the design, any number of pins reads down the screen.
    from stm_vis_app.pins import MAX_PINNED

    page = screens["phone"]
    drawer = page.locator(".btn-drawer button").first
    drawer.tap()
    page.locator(".sidebar").first.wait_for(state="visible")
    try:
        for k in range(MAX_PINNED):
            _pin(page, str(10000 * (k + 2)))
    finally:
        drawer.tap()
        page.locator(".sidebar").first.wait_for(state="hidden")
    card = page.locator(".card-compare").first
    card.wait_for(state="visible")
    card.scroll_into_view_if_needed()
    bh.wait_for_quiet(page, quiet_ms=500)
    fit = page.locator(".table-compare").first.evaluate(COMPARE_JS)
    names = ["current", *(f"pin {i}" for i in range(1, MAX_PINNED + 1))]
    assert fit["head_row"] == "block" and len(fit["heads"]) == MAX_PINNED + 2, fit["heads"]  # "number" + 7 designs
    assert all(h.startswith(n) for h, n in zip(fit["heads"][1:], ["current design", *names[1:]])), fit["heads"]
    assert fit["scroll"] <= fit["client"] + 1, fit  # nothing to scroll to inside the card
    assert len(fit["rows"]) >= 12, fit["rows"]
    for row in fit["rows"]:
        # every design in every number's block, named, its value on one line inside the block
        assert [c["label"].strip('"') for c in row["cells"]] == names, row
        bad = [c for c in row["cells"] if c["lines"] != 1 or not c["fits"]
               or c["left"] < fit["wrap"]["left"] - 0.5 or c["right"] > fit["wrap"]["right"] + 0.5]
        assert bad == [], (row["name"], bad)
    assert clipped(page, ".card-compare") == []
    widths = page.evaluate(BEYOND_JS, [])
    assert widths["scroll"] <= widths["client"] and widths["beyond"] == [], widths


@pytest.mark.parametrize("screen", ["laptop", "desktop"])
def test_wider_screens_compare_any_number_of_pins_without_scrolling_sideways(screens, screen):
    # A 1024 px laptop's card (~670 px beside the sidebar) held four designs as columns; with six
    # or seven the table scrolled sideways in its box, the last pin out of sight and the caption cut
    # at the card's edge. The table switches to blocks by its card's width and its number of
    # designs (stm_vis_app/views/compare.py): columns while they fit, blocks beyond; a 1400 px
    # desktop's card holds all seven as columns.
    from stm_vis_app.pins import MAX_PINNED

    page = screens[screen]
    page.locator(".btn-pin button").first.wait_for(state="visible")
    layouts = {}
    for k in range(1, MAX_PINNED + 1):
        _pin(page, str(10000 * (k + 2)))
        card = page.locator(".card-compare").first
        card.wait_for(state="visible")
        card.scroll_into_view_if_needed()
        bh.wait_for_quiet(page, quiet_ms=300)
        fit = page.locator(".table-compare").first.evaluate(COMPARE_JS)
        layouts[k] = fit["head_row"]
        assert len(fit["heads"]) == k + 2, (k, fit["heads"])  # "number", the current design and k pins
        assert fit["scroll"] <= fit["client"] + 1, (k, fit["scroll"], fit["client"])
        assert clipped(page, ".card-compare") == [], k
    # up to three pins as columns, as before; at the page's limit as blocks on a laptop
    assert [layouts[k] for k in (1, 2, 3)] == ["table-row"] * 3, layouts
    assert layouts[MAX_PINNED] == ("block" if screen == "laptop" else "table-row"), layouts


#: A card that pairs a table with its plot, and the two inside it: their boxes on the page.
PAIRED_JS = """([card, first, second]) => { const box = (sel) => { const e = window.__stmDeepQuery(sel);
    if (!e) return null; const r = e.getBoundingClientRect(); return {left: r.left, right: r.right, top: r.top, bottom: r.bottom}; };
  return {card: box(card), first: box(first), second: box(second)}; }"""


@pytest.mark.parametrize("screen", list(SCREENS))
def test_tables_and_their_plots_share_one_card(screens, screen):
    # The modes table beside the mode shapes, the power-law fits beside the peak trend: as two
    # cards in a row, the table's card ended 150-250 px above the plot's at 1400 px and left white
    # under it. In one card they sit side by side on a desktop and one under the other below 1200 px.
    page = screens[screen]
    # each card's two parts in the order they are laid out (left to right, or top to bottom)
    for sel, parts in {".card-modes": (".table-modes", ".plot-modes-fig"),
                       ".card-peaks": (".plot-peaks-fig", ".table-peaks-current")}.items():
        page.locator(sel).first.scroll_into_view_if_needed()
        lay = page.evaluate(PAIRED_JS, [sel, *parts])
        assert None not in lay.values(), (sel, lay)
        first, second, card = lay["first"], lay["second"], lay["card"]
        assert card["left"] <= min(first["left"], second["left"]) and card["right"] >= max(first["right"], second["right"]), lay
        if screen == "desktop":
            # side by side, tops level (6 px: an HTML pane's 5 px margin that the plot pane has not)
            assert second["left"] >= first["right"] - 1 and abs(second["top"] - first["top"]) <= 6, (sel, lay)
        else:
            assert second["top"] >= first["bottom"] - 1, (sel, screen, lay)
        # the card ends under its taller part (16 px: the card's padding and border, and the plot
        # pane's margin)
        assert card["bottom"] <= max(first["bottom"], second["bottom"]) + 16, (sel, screen, lay)
