"""The design search's table of rubbers on a phone (390×844, mobile emulation): one block per
rubber, each cell a line named by its column. As six columns in ~350 px, the rubbers' names
wrapped to four lines and "0.204 kg" broke at its space. No clipped text, no number broken across
lines, no sideways scroll.
"""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh
from tests.browser.test_browser_layout import BEYOND_JS, PHONE, clipped
from tests.browser.test_browser_measured import wait_until
from tests.browser.test_floor_to_tip import ftt_status, wait_ftt

pytestmark = pytest.mark.browser

#: The rubbers' table: each cell's column name (shown before it), its text, how many lines the
#: text takes (a Range's line boxes) and whether it fits its box.
TABLE_JS = """(h) => { const root = h.shadowRoot || h; const t = root.querySelector('table.search-rubbers');
  const lines = (el) => { const r = document.createRange(); r.selectNodeContents(el);
    return new Set([...r.getClientRects()].filter((q) => q.width > 0).map((q) => Math.round(q.top))).size; };
  const rows = [...t.querySelectorAll('tr')].slice(1).map((tr) => [...tr.querySelectorAll('td')].map((td) => ({
    before: getComputedStyle(td, '::before').content, text: td.innerText, num: td.classList.contains('num'),
    lines: lines(td), fits: td.scrollWidth <= td.clientWidth + 1})));
  return {scroll: t.scrollWidth, client: t.clientWidth, header: getComputedStyle(t.querySelector('tr')).display, rows}; }"""


def test_phone_search_table_gives_each_rubber_a_block(browser, dashboard_server):
    # a small search (25 plate masses, up to 6 stages) over two rubbers: the table has two rows
    with bh.dashboard_page(browser, f"{dashboard_server.url}?preset=viton&s_np=25&s_n=6",
                          PHONE, mobile=True) as (page, console):
        page.locator(".main-tabs .bk-tab").nth(2).tap()
        wait_ftt(page, "d.tab === 'search' && d.busy === 'false'")
        page.locator(".ctl-search-materials input[type=checkbox]").nth(1).check()  # viton hysteretic (η 0.3)
        wait_ftt(page, "d.busy === 'false'")
        runs = ftt_status(page)["searchRuns"]
        page.locator(".btn-run-search button").first.click()
        wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs)
        host = page.locator(".search-summary").first
        host.scroll_into_view_if_needed()
        table = host.evaluate(TABLE_JS)
        cut = clipped(page, ".search-summary")
        widths = page.evaluate(BEYOND_JS, [])
        assert console.errors() == [], console.errors()
    assert table["header"] == "none" and len(table["rows"]) == 2, table
    for row in table["rows"]:
        names = [c["before"] for c in row if c["num"]]
        assert names == ['"n: "', '"plates: "', '"total: "', '"margin, isolation: "'], row
        # every number on one line ("0.204 kg", "+2.2 dB, 791 Hz"), every cell inside its box
        assert all(c["lines"] == 1 for c in row if c["num"]) and all(c["fits"] for c in row), row
    assert table["scroll"] <= table["client"] + 1 and cut == [], (table, cut)
    assert widths["scroll"] <= widths["client"] and widths["beyond"] == [], widths


#: The peak fits' "a [Hz·(N/m)^−b]" header: its text, and how many lines its unit (from "[" to the
#: end) takes: line boxes of a Range, those that overlap vertically (a superscript's raised box
#: and its line) counted as one.
UNIT_LINES_JS = """(h) => { const root = h.shadowRoot || h;
  const th = [...root.querySelectorAll('table.peaks-current th')].find((t) => t.textContent.startsWith('a ['));
  const walker = document.createTreeWalker(th, NodeFilter.SHOW_TEXT); let node;
  while ((node = walker.nextNode()) && !node.data.includes('[')) {}
  const r = document.createRange(); r.setStart(node, node.data.indexOf('[')); r.setEnd(th, th.childNodes.length);
  const rects = [...r.getClientRects()].filter((q) => q.width > 0).sort((a, b) => a.top - b.top);
  let lines = 0, bottom = -Infinity;
  for (const q of rects) { if (q.top >= bottom - 1) { lines += 1; bottom = q.bottom; } else { bottom = Math.max(bottom, q.bottom); } }
  return {text: th.innerText, lines, width: th.clientWidth}; }"""


def test_phone_peak_fit_header_keeps_its_unit_on_one_line(browser, dashboard_server):
    # At 390 px the fits table's columns are narrow: "a [Hz·(N/m)^-b]" broke after "^-", leaving
    # "b]" alone on a line. The unit now stays whole (the header may break only before it).
    ctx = bh.new_context(browser, PHONE, mobile=True)
    try:
        page = ctx.new_page()
        page.set_default_timeout(60_000)
        console = bh.ConsoleLog(page)
        bh.open_dashboard(page, dashboard_server.url)
        host = page.locator(".table-peaks-current").first
        host.scroll_into_view_if_needed()
        head = wait_until(lambda: host.evaluate("(h) => !!(h.shadowRoot || h).querySelector('table.peaks-current')")
                          and host.evaluate(UNIT_LINES_JS), 30, "the peak fits table")
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        host.screenshot(path=str(bh.ARTIFACTS_DIR / "peaks-table-phone.png"))
        widths = page.evaluate(BEYOND_JS, [])
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
    assert head["text"].replace("\n", " ").startswith("a [Hz·(N/m)"), head
    assert head["lines"] == 1, head
    assert widths["scroll"] <= widths["client"] and widths["beyond"] == [], widths
