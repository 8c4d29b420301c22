"""The page at every size of screen: a phone (390×844, mobile emulation), a 1024×768 laptop and a
1400×900 desktop. No horizontal scrolling on any tab, no clipped word, every tab header in
sight, and on a phone the Bode legend as a list under the plot instead of over the curves.

Each size is a fresh session in a context of that size (the layout is CSS media queries:
stm_vis_app/layout.py), opened at the paper's Fig. 6 case (its "paper says" strip and its
per-stage design are the longest texts the page shows by default).
"""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh

pytestmark = pytest.mark.browser

PHONE = {"width": 390, "height": 844}
LAPTOP = {"width": 1024, "height": 768}
DESKTOP = {"width": 1400, "height": 900}

#: Elements under ``host`` (through shadow roots) whose text is cut: content wider than the box
#: (more than 1 px: sub-pixel rounding) where the box does not let it show (overflow other than
#: visible, or an ellipsis).
CLIPPED_JS = """
(host) => {
  const out = [];
  const visit = (root) => {
    for (const el of root.querySelectorAll('*')) {
      if (el.shadowRoot) visit(el.shadowRoot);
      if (['STYLE', 'LINK', 'SCRIPT', 'CANVAS', 'svg'].includes(el.tagName) || !el.clientWidth) continue;
      const cs = getComputedStyle(el);
      const clips = cs.overflowX !== 'visible' || cs.textOverflow === 'ellipsis';
      if (clips && el.scrollWidth - el.clientWidth > 1 && (el.innerText || '').trim()) {
        out.push(`${el.tagName}.${el.className}: scrollWidth ${el.scrollWidth} > clientWidth ${el.clientWidth}: `
                 + (el.innerText || '').trim().slice(0, 60));
      }
    }
  };
  visit(host.shadowRoot || host);
  return out;
}
"""


def clipped(page, selector: str) -> list[str]:
    loc = page.locator(selector)
    found = []
    for i in range(loc.count()):
        if loc.nth(i).is_visible():
            found += loc.nth(i).evaluate(CLIPPED_JS)
    return found


def open_at(browser, server, viewport: dict, *, mobile: bool = False, case: str = "fig6"):
    ctx = bh.new_context(browser, viewport, mobile=mobile)
    page = ctx.new_page()
    page.set_default_timeout(60_000)
    console = bh.ConsoleLog(page)
    bh.open_dashboard(page, f"{server.url}?preset={case}")
    return ctx, page, console


@pytest.fixture(scope="module")
def phone(browser, dashboard_server):
    ctx, page, console = open_at(browser, dashboard_server, PHONE, mobile=True)
    yield page
    assert console.errors() == [], console.errors()
    ctx.close()


@pytest.fixture(scope="module")
def laptop(browser, dashboard_server):
    ctx, page, console = open_at(browser, dashboard_server, LAPTOP)
    yield page
    assert console.errors() == [], console.errors()
    ctx.close()


def test_page_declares_a_viewport_for_phones(phone):
    # Without it a phone draws the page as a 980 px desktop and shrinks it.
    content = phone.evaluate("() => { const m = document.querySelector('meta[name=viewport]'); return m && m.content; }")
    assert content is not None and "width=device-width" in content
    assert phone.evaluate("() => window.innerWidth") == PHONE["width"]


#: Elements (outside the closed drawer) that reach beyond the right edge of the screen. Bokeh's
#: ``bk-GlyphRenderer`` divs are empty placeholders that BokehJS positions in the plot frame's
#: coordinates (they paint nothing; the canvas draws the glyphs): not counted.
BEYOND_JS = """
(skip) => { const d = document.documentElement; const found = []; const skipped = ['sidebar', ...(skip || [])];
  const walk = (root, inSidebar) => root.querySelectorAll('*').forEach((el) => {
    const side = inSidebar || (el.classList && skipped.some((c) => el.classList.contains(c)));
    if (el.shadowRoot) walk(el.shadowRoot, side);
    const r = el.getBoundingClientRect();
    if (!side && r.width > 0 && r.height > 0 && r.right > d.clientWidth + 1 && el.className !== 'bk-GlyphRenderer')
      found.push(el.tagName + '.' + el.className + ' right=' + Math.round(r.right)); });
  walk(document, false);
  return {scroll: d.scrollWidth, client: d.clientWidth, beyond: found.slice(0, 8)}; }
"""


#: The Bode view's two legends: the canvas one (shown beside the curves on wide screens) and the
#: list under the magnitude plot (phones): {"canvas": visible?, "key": displayed?, "text": ...}.
LEGENDS_JS = """
() => { let legend = null;
  for (const d of Bokeh.documents) for (const m of d._all_models.values()) if (m.name === 'bode-legend') legend = m;
  const find = (root) => { const hit = root.querySelector('.bode-key'); if (hit) return hit;
    for (const e of root.querySelectorAll('*')) { if (e.shadowRoot) { const r = find(e.shadowRoot); if (r) return r; } }
    return null; };
  const key = find(document);
  return {canvas: legend && legend.visible, key: !!key && getComputedStyle(key).display !== 'none',
          text: key && key.shadowRoot && key.shadowRoot.querySelector('.bk-key')
                ? key.shadowRoot.querySelector('.bk-key').innerText : ''}; }
"""


def test_phone_shows_the_bode_legend_under_the_plot_not_over_the_curves(phone):
    legends = phone.evaluate(LEGENDS_JS)
    assert legends["canvas"] is False and legends["key"] is True, legends
    key, text = phone.locator(".bode-key").first, legends["text"]
    assert "stage 6 (top), current design" in text and "model not valid > 5.06 kHz: plates bend" in text, text
    box, mag = key.bounding_box(), phone.locator(".plot-bode-mag").first.bounding_box()
    assert box["y"] >= mag["y"] + mag["height"] - 1, (box, mag)  # below the magnitude plot
    assert box["x"] >= 0 and box["x"] + box["width"] <= PHONE["width"], box


def test_laptop_and_desktop_keep_the_legend_in_the_plot(laptop, dashboard):
    for page in (laptop, dashboard.page):
        legends = page.evaluate(LEGENDS_JS)
        assert legends["canvas"] is True and legends["key"] is False, (page.viewport_size, legends)


def test_phone_has_no_horizontal_scrolling(phone):
    widths = phone.evaluate(BEYOND_JS, [])
    assert widths["scroll"] <= widths["client"], widths
    assert widths["beyond"] == [], widths["beyond"]


def test_phone_draws_the_bode_view_at_full_width(phone):
    box = phone.locator(".plot-bode").first.bounding_box()
    # The card's margins and border take ~20 px of the 390: the plot is the screen's width.
    assert box["width"] >= PHONE["width"] - 30, box
    assert box["x"] >= 0 and box["x"] + box["width"] <= PHONE["width"], box


def test_phone_sidebar_is_a_drawer(phone):
    sidebar = phone.locator(".sidebar").first
    assert not sidebar.is_visible(), "the sidebar covers the plots on a phone"
    button = phone.locator(".btn-drawer button").first
    assert button.is_visible()
    button.tap()
    phone.wait_for_function("() => true")
    sidebar.wait_for(state="visible")
    box = sidebar.bounding_box()
    assert box["x"] >= -1 and box["x"] + box["width"] <= PHONE["width"] + 1, box
    assert phone.locator(".ctl-n-entry input").first.is_visible()
    assert "Close" in button.inner_text()
    button.tap()
    sidebar.wait_for(state="hidden")
    assert "Controls" in button.inner_text()


def test_phone_shows_no_clipped_words(phone):
    assert clipped(phone, ".key-strip") == []
    assert clipped(phone, ".main-tabs") == []
    assert clipped(phone, ".page-header-row") == []


def test_laptop_shows_every_tab_header(laptop):
    from stm_vis_app.views import registry

    tabs = laptop.locator(".main-tabs .bk-tab")
    assert tabs.count() == len(registry.tabs())
    for i in range(tabs.count()):
        tab = tabs.nth(i)
        assert tab.is_visible()
        box = tab.bounding_box()
        assert box["x"] >= 0 and box["x"] + box["width"] <= LAPTOP["width"], (tab.inner_text(), box)
    assert clipped(laptop, ".main-tabs") == []


def test_laptop_shows_no_clipped_words_in_the_key_strip(laptop):
    assert clipped(laptop, ".key-strip") == []


def test_desktop_shows_no_clipped_words(dashboard):
    page = dashboard.page
    assert page.viewport_size == DESKTOP
    assert clipped(page, ".key-strip") == []
    assert clipped(page, ".main-tabs") == []
    assert page.locator(".btn-drawer").first.is_hidden()
    assert page.locator(".sidebar").first.is_visible()


def open_tab(page, index: int, tab_id: str) -> None:
    from tests.browser.test_floor_to_tip import wait_ftt

    page.locator(".main-tabs .bk-tab").nth(index).tap()
    wait_ftt(page, "d.tab === arg && d.busy === 'false'", tab_id)
    bh.wait_for_quiet(page, quiet_ms=500)


def test_phone_every_tab_fits_the_screen(phone):
    # Each tab's inputs and results go one below the other at the screen's width: side by side,
    # the inputs' fixed width left the results a 50 px strip past the screen's edge.
    from stm_vis_app.views import registry

    tabs = registry.tabs()
    problems = {}
    try:
        for i, tab in enumerate(tabs):
            open_tab(phone, i, tab.id)
            widths = phone.evaluate(BEYOND_JS, [])
            content = phone.locator(".main-tabs").first.bounding_box()
            found = []
            if widths["scroll"] > widths["client"]:
                found.append(f"scrolls sideways: {widths}")
            if widths["beyond"]:
                found.append(f"beyond the right edge: {widths['beyond']}")
            if content["width"] < PHONE["width"] - 12 or content["x"] + content["width"] > PHONE["width"]:
                found.append(f"tab content not at the screen's width: {content}")
            if found:
                problems[tab.id] = found
    finally:
        open_tab(phone, 0, tabs[0].id)
    assert problems == {}, problems


def test_phone_reads_every_curve_where_the_plot_is_tapped(phone):
    # A touch screen sends no pointer moves: the read-out follows a tap, and says so.
    readout = phone.locator(".bode-readout").first
    hint = readout.evaluate("(e) => (e.shadowRoot || e).querySelector('.ro').innerText")
    assert hint.startswith("Tap the plot"), hint
    mag = phone.locator(".plot-bode-mag").first
    mag.scroll_into_view_if_needed()
    box = mag.bounding_box()
    phone.touchscreen.tap(box["x"] + box["width"] * 0.6, box["y"] + box["height"] * 0.5)
    phone.wait_for_function(
        """(el) => { const ro = (el.shadowRoot || el).querySelector('.ro'); return ro && ro.dataset.f; }""",
        arg=readout.element_handle(), timeout=10_000)
    items = readout.evaluate("""(e) => Array.from((e.shadowRoot || e).querySelectorAll('.ro-item'),
                                                  (i) => [i.dataset.label, Number(i.dataset.db)])""")
    labels = [label for label, _ in items]
    assert labels[0] == "stage 6 (top), current design" and all(db == db for _, db in items), items  # numbers, not NaN

