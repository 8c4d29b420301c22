"""The search and measured tabs on a 1024 × 768 laptop: their tables whole on the screen.

Beside their 320–330 px inputs, a 1024 px screen left the results about 370 px: the rubbers'
table of a two-rubber search and the measured fit table ran past the tab's edge, their last
column cut. Up to 1200 px the inputs now sit above the results.
"""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh
from stm_vis_testkit.env import REPO

from .test_floor_to_tip import ftt_status, open_tab, wait_ftt

pytestmark = pytest.mark.browser

EXAMPLE = REPO / "examples" / "measured_stack.csv"

#: For the pane ``sel``: its width, the widest table inside it, and the main area's right edge
#: against the pane's.
FIT_JS = """(sel) => {
  const pane = window.__stmDeepQuery(sel); const main = window.__stmDeepQuery('.main-area');
  const tables = [...pane.shadowRoot.querySelectorAll('table')];
  const r = pane.getBoundingClientRect(), m = main.getBoundingClientRect();
  return {pane: pane.clientWidth, widest: Math.max(0, ...tables.map((t) => t.scrollWidth)), tables: tables.length,
          right: r.right, main_right: m.right};
}"""


def fits(page, sel: str) -> dict:
    page.evaluate(bh._DEEP_QUERY_JS)
    return page.evaluate(FIT_JS, sel)


def test_laptop_search_and_fit_tables_are_whole(browser, dashboard_server):
    with bh.dashboard_page(browser, f"{dashboard_server.url}?s_np=20&s_n=6&s_req=gap%20noise&s_gap=5&s_mat=viton_ligo_hysteretic",
                          {"width": 1024, "height": 768}) as (page, console):
        open_tab(page, "search")
        runs = ftt_status(page)["searchRuns"]
        page.locator(".btn-run-search button").first.click()
        wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs)
        search = fits(page, ".search-summary")
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.locator(".search-summary").first.screenshot(path=str(bh.ARTIFACTS_DIR / "search-table-1024.png"))
        page.locator(".main-tabs .bk-tab").nth(6).click()  # Measured transmissibility
        wait_ftt(page, "d.tab === 'measured' && d.busy === 'false'")
        page.locator(".upload-transmissibility-csv input[type=file]").first.set_input_files(
            files=[{"name": EXAMPLE.name, "mimeType": "text/csv", "buffer": EXAMPLE.read_bytes()}])
        page.wait_for_function("""() => { const d = Bokeh.documents[0].get_model_by_name('measured-fit-src');
                                          return d && d.data.f && d.data.f.length > 0; }""", timeout=120_000)
        wait_ftt(page, "d.busy === 'false'")
        fit = fits(page, ".measured-fit-table")
        page.locator(".measured-fit-table").first.screenshot(path=str(bh.ARTIFACTS_DIR / "measured-table-1024.png"))
        assert console.errors() == [], console.errors()
    for name, f in (("search", search), ("measured fit", fit)):
        assert f["tables"] >= 1, (name, f)
        assert f["widest"] <= f["pane"] + 1, f"{name}: a table {f['widest']} px wide in a {f['pane']} px pane"
        assert f["right"] <= f["main_right"] + 1, f"{name}: the pane ends {f['right'] - f['main_right']:.0f} px past the screen"
