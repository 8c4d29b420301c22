"""Every tab as tall as its own content, on a 1400 × 900 desktop and a 390 × 844 phone.

Panel's Tabs stack every tab in one grid cell and hide the inactive ones with
``visibility: hidden``, so each tab kept the height of the tallest (the Stack design tab, about
4300 px on a phone): below "Measured transmissibility" the phone's page scrolled through some
3000 px of white. stm_vis_app/compat.py (``TABS_FIT_CSS``) takes the hidden tabs out of the
cell's height. These tests read the heights from the page's own layout (the scrolled main area
and the active tab's content) for every tab, after switching back to the design tab, and after a
resize.
"""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh

from .test_floor_to_tip import wait_ftt

pytestmark = pytest.mark.browser

#: The tabs in their registered order (stm_vis_app/views/registry.py ``order``).
TABS = ["design", "budget", "search", "rubber", "damping", "instrument", "measured"]

#: How far the main area scrolls past the active tab's content [CSS px]: the page's own
#: 24 px spacer under the tabs (room above the fixed status line) and the tabs' 4 px margin make
#: 28 px; 12 px more cover the holders' margins and sub-pixel rounding. Far less than the
#: shortest card (so a tab kept taller than its content by any card fails), and than the 600+ px
#: a hidden tab used to add on both screens.
MAX_BLANK_PX = 40

#: For the open tab: the main area's scroll height, the bottom of the active tab's content in
#: the main area's scroll coordinates (the lowest part of the tab's holder, through its shadow
#: root), the tabs' own bottom there, and every tab holder's height.
HEIGHTS_JS = """() => {
  const main = window.__stmDeepQuery('.main-area'); const tabs = window.__stmDeepQuery('.main-tabs');
  const top = main.getBoundingClientRect().top - main.scrollTop;
  const holders = [...tabs.shadowRoot.children].filter((c) => c.tagName === 'DIV' && !c.classList.contains('bk-header'));
  const active = holders.find((h) => h.getAttribute('aria-hidden') !== 'true');
  const parts = [...active.shadowRoot.children].filter((c) => c.tagName === 'DIV');
  const bottom = Math.max(...parts.map((c) => c.getBoundingClientRect().bottom));
  return {scroll: main.scrollHeight, client: main.clientHeight, content_bottom: bottom - top,
          tabs_bottom: tabs.getBoundingClientRect().bottom - top, active: holders.indexOf(active),
          holder_heights: holders.map((h) => h.getBoundingClientRect().height), width: main.clientWidth,
          content_width: Math.max(...parts.map((c) => c.getBoundingClientRect().width))};
}"""


def heights(page) -> dict:
    page.evaluate(bh._DEEP_QUERY_JS)
    return page.evaluate(HEIGHTS_JS)


def open_tab(page, index: int) -> dict:
    page.locator(".main-tabs .bk-tab").nth(index).click()
    wait_ftt(page, "d.tab === arg && d.busy === 'false'", TABS[index])
    bh.wait_for_quiet(page, quiet_ms=400)
    return heights(page)


def check_fits(name: str, h: dict) -> None:
    # White one can scroll into below the content (a tab shorter than the screen leaves the rest
    # of the screen, but the main area then does not scroll).
    blank = h["scroll"] - max(h["content_bottom"], h["client"])
    assert blank <= MAX_BLANK_PX, f"{name}: the page scrolls {blank:.0f} px past the tab's content ({h})"
    # ... and none of the tab cut: the tabs reach the bottom of the open tab's content.
    assert h["tabs_bottom"] >= h["content_bottom"] - 1, f"{name}: the tab's content is cut ({h})"


def shot_of_end(page, path: str) -> None:
    """The main area scrolled to its end (to look at: the tab's last card, then the page's end)."""
    page.evaluate("() => { const m = window.__stmDeepQuery('.main-area'); m.scrollTop = m.scrollHeight; }")
    page.wait_for_timeout(200)
    page.screenshot(path=path)
    bh.scroll_to_top(page)


@pytest.mark.parametrize("viewport, mobile, resized", [
    ({"width": 1400, "height": 900}, False, {"width": 1024, "height": 768}),
    ({"width": 390, "height": 844}, True, {"width": 360, "height": 740}),
], ids=["1400", "phone"])
def test_every_tab_is_as_tall_as_its_content(browser, dashboard_server, viewport, mobile, resized):
    ctx = bh.new_context(browser, viewport, mobile=mobile)
    seen = {}
    try:
        page = ctx.new_page()
        page.set_default_timeout(60_000)
        console = bh.ConsoleLog(page)
        bh.open_dashboard(page, dashboard_server.url)
        assert page.locator(".main-tabs .bk-tab").count() == len(TABS)
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        for i, name in enumerate(TABS):
            seen[name] = h = open_tab(page, i) if i else (bh.wait_for_quiet(page, quiet_ms=400) or heights(page))
            assert h["active"] == i, (name, h)
            check_fits(name, h)
            shot_of_end(page, str(bh.ARTIFACTS_DIR / f"tab-end-{name}-{viewport['width']}.png"))
        # Hidden, each tab keeps its own size (nothing inside re-laid out): the design tab's holder
        # while "Measured" is open is as tall as when it was open itself.
        design_hidden = seen["measured"]["holder_heights"][0]
        back = open_tab(page, 0)
        check_fits("design, opened again", back)
        assert abs(back["content_bottom"] - seen["design"]["content_bottom"]) <= 2, (seen["design"], back)
        assert abs(design_hidden - back["holder_heights"][0]) <= 2, (design_hidden, back["holder_heights"])
        # A short tab open while the window changes size: still as tall as its content, at the new width.
        open_tab(page, TABS.index("damping"))
        page.set_viewport_size(resized)
        page.wait_for_timeout(500)
        bh.wait_for_quiet(page, quiet_ms=400)
        after = heights(page)
        check_fits("damping, resized", after)
        assert after["width"] < seen["damping"]["width"], (seen["damping"], after)
        assert after["content_width"] <= after["width"] + 1, after  # laid out again at the new width
        shot_of_end(page, str(bh.ARTIFACTS_DIR / f"tab-end-damping-resized-{resized['width']}.png"))
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
