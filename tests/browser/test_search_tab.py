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
from stm_vis_testkit import browser as bh

from .test_floor_to_tip import MAX_DIFF_FRACTION, PIXEL_THRESHOLD, UPDATE, ftt_status, open_tab, text_of, wait_ftt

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
    assert len(pts["x"]) == 2 * 6 * 25 and sorted(set(pts["rubber"])) == ["viton (paper: K 8.12e4, C 3.5)",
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
    reference = bh.REFERENCE_DIR / "search-gap-two-rubbers.png"
    if UPDATE:
        if bh.in_ci():
            pytest.fail("STM_VIS_UPDATE_SNAPSHOTS is refused in CI", pytrace=False)
        reference.write_bytes(shot)
        return
    assert reference.is_file(), f"no reference {reference}; create it with STM_VIS_UPDATE_SNAPSHOTS=1, look, commit"
    diff = bh.compare_images(shot, reference, threshold=PIXEL_THRESHOLD)
    if not diff.size_matches or diff.fraction > MAX_DIFF_FRACTION:
        (bh.ARTIFACTS_DIR / "search-gap-two-rubbers.actual.png").write_bytes(shot)
        if diff.diff_image is not None:
            diff.diff_image.save(bh.ARTIFACTS_DIR / "search-gap-two-rubbers.diff.png")
        pytest.fail(f"{diff.differing_pixels} pixels ({diff.fraction:.3%}) differ from {reference.name}; "
                    "kept test-artifacts/search-gap-two-rubbers.*.png", pytrace=False)
    assert not math.isnan(diff.fraction)
