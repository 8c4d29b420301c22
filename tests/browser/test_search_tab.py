"""The design-search tab in a real browser: gap-noise mode over two rubbers.

"also search" ticked in the page, the requirement switched to gap noise, one run: the plotted x is
the gap rms (not the isolation frequency), every band of designs carries its "n = k" label, each
rubber has its own marker and table row, and the plot looks like the committed reference.

Refresh the reference after an intended visual change (look at it first):

    STM_VIS_UPDATE_SNAPSHOTS=1 .venv/bin/pytest tests/browser/test_search_tab.py
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app.views.search import percent
from stm_vis_testkit import browser as bh

from .test_floor_to_tip import MAX_DIFF_FRACTION, PIXEL_THRESHOLD, ftt_status, open_tab, text_of, wait_ftt

pytestmark = pytest.mark.browser


def test_gap_noise_search_over_two_rubbers(browser, dashboard_server):
    # A session of its own (the shared page's other tests expect the default search inputs),
    # opened by a link that already carries two search inputs.
    ctx = bh.new_context(browser, {"width": 1400, "height": 1100})
    try:
        page = ctx.new_page()
        page.set_default_timeout(60_000)
        console = bh.ConsoleLog(page)
        bh.open_dashboard(page, f"{dashboard_server.url}?preset=viton&s_np=25&s_n=6")
        open_tab(page, "search")
        page.locator(".ctl-search-requirement button", has_text="gap noise").first.click()
        page.locator(".ctl-search-materials input[type=checkbox]").nth(1).check()  # viton hysteretic (η 0.3)
        wait_ftt(page, "d.busy === 'false'")
        runs = ftt_status(page)["searchRuns"]
        page.locator(".btn-run-search button").first.click()
        wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs)
        pts = bh.source_data(page, "search-points-src")
        labels = bh.source_data(page, "search-band-labels-src")
        summary = page.locator(".search-summary .ftt").first.evaluate("(el) => Object.assign({}, el.dataset)")
        table = text_of(page, ".search-summary")
        bh.settle_for_screenshot(page)
        shot = page.locator(".plot-search").first.screenshot(animations="disabled", caret="hide", scale="css")
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
    assert len(pts["x"]) == 2 * 6 * 25 and sorted(set(pts["rubber"])) == ["viton (paper: K 81200, C 3.5)",
                                                                         "viton hysteretic (η 0.3)"]
    assert set(pts["marker"]) == {"circle", "triangle"} and summary["rubbers"] == "2"
    # x is the gap rms [pm] of each design: one design of each rubber against vis_core.noise_budget
    for i in (40, 150 + 40):
        rub = vc.MATERIALS["viton_toroidal_oliva1992" if i < 150 else "viton_ligo_hysteretic"]
        st = vc.Stack(np.full(int(pts["n"][i]), pts["plate"][i]), rub.stiffness, rub.damping, rub.loss_factor)
        rms = vc.noise_budget(st, "VC-C", 8000.0, 10.0).gap_rms * 1e12
        assert pts["x"][i] == pytest.approx(rms, rel=1e-4)  # the search's grid against the budget's own
    assert 2 <= len(labels["text"]) and all(t.startswith("n = ") for t in labels["text"])  # placement: tests/app
    assert "lightest passing" in table or "none passes" in table
    bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
    (bh.ARTIFACTS_DIR / "search-gap-two-rubbers.png").write_bytes(shot)  # to look at, pass or fail
    bh.match_reference(shot, "search-gap-two-rubbers.png", artifact="search-gap-two-rubbers",
                       threshold=PIXEL_THRESHOLD, max_fraction=MAX_DIFF_FRACTION)


#: The plot's state in the page: its frame's width, the x range (log axis), the best design's
#: label (text, anchor, alignment, offset) and the width its text takes in the label's font.
PLOT_STATE_JS = """() => {
  const doc = Bokeh.documents[0];
  const fig = doc.get_model_by_name('search-fig'), lab = doc.get_model_by_name('search-best-label');
  const c = document.createElement('canvas').getContext('2d');
  c.font = `${lab.text_font_style} ${lab.text_font_size} ${lab.text_font}`;
  return {inner_width: fig.inner_width, start: fig.x_range.start, end: fig.x_range.end, x: lab.x, text: lab.text,
          align: lab.text_align, x_offset: lab.x_offset, visible: lab.visible, text_px: c.measureText(lab.text).width};
}"""


def test_phone_search_plot_keeps_its_labels_inside(browser, dashboard_server):
    """On a 390 px phone: the search plot at the screen's width with no sideways scrolling, the best
    design's label inside the plot's frame (it ran off the right edge), and the rubbers' key in
    rows that fit."""
    ctx = bh.new_context(browser, {"width": 390, "height": 844}, mobile=True)
    try:
        page = ctx.new_page()
        page.set_default_timeout(60_000)
        console = bh.ConsoleLog(page)
        # gap noise under VC-C with a 5 pm target over both viton materials: some designs pass
        bh.open_dashboard(page, f"{dashboard_server.url}?preset=viton&s_np=25&s_n=8&s_req=gap%20noise&s_gap=5"
                                "&s_mat=viton_ligo_hysteretic")
        open_tab(page, "search")
        runs = ftt_status(page)["searchRuns"]
        page.locator(".btn-run-search button").first.click()
        wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs)
        page.locator(".plot-search").first.scroll_into_view_if_needed()
        bh.wait_for_quiet(page, quiet_ms=500)
        state = page.evaluate(PLOT_STATE_JS)
        widths = page.evaluate("() => [document.documentElement.scrollWidth, document.documentElement.clientWidth]")
        plot_w = page.locator(".plot-search").first.bounding_box()["width"]
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "search-phone.png"))  # to look at, pass or fail
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
    assert widths[0] <= widths[1], widths  # no sideways scrolling
    assert plot_w >= 390 - 40, plot_w  # the plot at the screen's width (less the tab's margins)
    assert state["visible"] and state["text"].startswith("n = "), state
    # views/search.py sizes the label for a plot frame of at least ≈ 235 px
    assert state["inner_width"] >= 225, state
    lo, hi = math.log10(state["start"]), math.log10(state["end"])
    anchor = (math.log10(state["x"]) - lo) / (hi - lo) * state["inner_width"]
    w = state["text_px"] + 8  # the label's text and its background's padding (Bokeh: 4 px a side)
    left, right = {"left": (anchor + state["x_offset"], anchor + state["x_offset"] + w),
                   "right": (anchor + state["x_offset"] - w, anchor + state["x_offset"]),
                   "center": (anchor - w / 2, anchor + w / 2)}[state["align"]]
    assert 0 <= left and right <= state["inner_width"], (left, right, state)


@pytest.mark.parametrize("size", [(390, 844), (1024, 768), (1400, 900)], ids=["phone", "laptop", "desktop"])
def test_robust_search_in_the_page(browser, dashboard_server, size):
    """"Rank by the probability of passing" ticked in the page: its inputs appear, one run gives
    the probabilities vis_core.robust_design_search gives for the same inputs (the link's), the
    legend and the summary say what passing means, and nothing is cut or scrolls sideways."""
    w, h = size
    ctx = bh.new_context(browser, {"width": w, "height": h}, mobile=w < 600)
    try:
        page = ctx.new_page()
        page.set_default_timeout(60_000)
        console = bh.ConsoleLog(page)
        bh.open_dashboard(page, f"{dashboard_server.url}?preset=viton&s_np=20&s_n=7&s_kp=15&s_cp=25&s_draws=200&s_pp=90")
        open_tab(page, "search")
        assert not page.locator(".ctl-search-k-spread").first.is_visible()  # hidden until ticked
        page.locator(".ctl-search-robust input[type=checkbox]").first.check()
        page.locator(".ctl-search-k-spread").first.wait_for(state="visible")
        wait_ftt(page, "d.busy === 'false'")
        runs = ftt_status(page)["searchRuns"]
        page.locator(".btn-run-search button").first.click()
        wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs)
        pts = bh.source_data(page, "search-points-src")
        summary = text_of(page, ".search-summary")
        widths = page.evaluate("() => [document.documentElement.scrollWidth, document.documentElement.clientWidth]")
        bh.settle_for_screenshot(page)
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.locator(".tab-search").first.screenshot(path=str(bh.ARTIFACTS_DIR / f"search-robust-{w}.png"),
                                                     animations="disabled", caret="hide", scale="css")  # to look at
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
    s_rubber = vc.MATERIALS["viton_toroidal_oliva1992"]
    ref = vc.robust_design_search(vc.RubberProperties(s_rubber.stiffness, s_rubber.damping, s_rubber.loss_factor),
                                  vc.ParameterSpread(15.0, 25.0), vc.AttenuationRequirement(800.0, 120.0),
                                  vc.DesignLimits(max_stages=7, n_plate_masses=20, plate_mass_range_kg=(0.01, 1.0),
                                                  max_total_mass_kg=5.0), draws=200, min_probability=0.9)
    assert np.array_equal(np.asarray(pts["status"]) == "passes", ref.meets)  # the browser's points are vis_core's
    i = ref.best_index
    assert f"P(pass) {percent(ref.probability[i])}" in summary
    assert "with P(pass) ≥ 90 % over 200 draws" in summary, summary
    assert widths[0] <= widths[1], widths  # no sideways scrolling
