"""The design search's table of rubbers on a phone (390×844, mobile emulation): one block per
rubber, each cell a line named by its column. As six columns in ~350 px, the rubbers' names
wrapped to four lines and "0.204 kg" broke at its space. No clipped text, no number broken across
lines, no sideways scroll.
"""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh
from tests.browser.test_browser_layout import BEYOND_JS, PHONE, clipped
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
