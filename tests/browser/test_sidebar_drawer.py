"""The sidebar (a drawer on a phone) in a real browser: its parts one below the other, none drawn
over the next, none cut below its content.

Bokeh caps a layout child's height at its parent's (``max-height: 100%``): the controls' column,
taller than the sidebar, was cut at the sidebar's height and "Export and import" was drawn over
its last sections ("Remove K picked on the map", the surface's K range, the peak trend's C).
"""

from __future__ import annotations

import time

import pytest

from stm_vis_testkit import browser as bh

pytestmark = pytest.mark.browser

#: [top, bottom, content height] of each part of the sidebar (the children of its shadow root).
PARTS_JS = """() => {
  const find = (n) => { for (const c of [...(n.shadowRoot ? n.shadowRoot.children : []), ...n.children]) {
      if (c.classList && c.classList.contains('sidebar')) return c; const f = find(c); if (f) return f; } return null; };
  const sb = find(document.body);
  return [...sb.shadowRoot.children].filter((c) => c.tagName === 'DIV' && c.getBoundingClientRect().height > 0)
    .map((c) => { const r = c.getBoundingClientRect(); return [r.top, r.bottom, c.scrollHeight, c.className]; });
}"""


def check_parts(parts):
    assert len(parts) >= 3, parts  # the controls, the export heading, the export
    for top, bottom, content, name in parts:
        assert content <= bottom - top + 1, f"{name}: {content} px of content cut at {bottom - top:.0f} px"
    for (_t0, b0, _c0, n0), (t1, _b1, _c1, n1) in zip(parts, parts[1:]):
        assert t1 >= b0 - 1, f"{n1} starts at {t1:.0f} px, over {n0} that ends at {b0:.0f} px"


@pytest.mark.parametrize("viewport, mobile", [({"width": 1400, "height": 900}, False),
                                              ({"width": 1024, "height": 768}, False),
                                              ({"width": 390, "height": 844}, True)], ids=["1400", "1024", "phone"])
def test_sidebar_parts_do_not_overlap(browser, dashboard_server, viewport, mobile):
    with bh.dashboard_page(browser, dashboard_server.url, viewport, mobile=mobile) as (page, console):
        bh.wait_for_quiet(page, quiet_ms=300)
        if mobile:
            page.locator(".drawer-toggle").first.click()
            time.sleep(0.5)  # the drawer's 0.2 s slide
        parts = page.evaluate(PARTS_JS)
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.mouse.move(100, viewport["height"] / 2)
        page.mouse.wheel(0, 3000)  # the sidebar's end, where the parts overlapped
        time.sleep(0.5)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / f"sidebar-end-{viewport['width']}.png"))  # to look at
        assert console.errors() == [], console.errors()
    check_parts(parts)
