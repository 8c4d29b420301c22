"""The Bode view's crosshair read-out in a real browser: the pointer over either figure gives every
shown curve's gain and phase at the pointer's frequency, computed in the page (no server round
trip), equal to vis_core's values there; the range where the lumped model stops holding is
shaded. Screenshots (1400 × 900) go to test-artifacts/ to be looked at."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app import results
from stm_vis_app.view_settings import bode_grid
from stm_vis_testkit import browser as bh
from vis_core.validity import stack_validity

pytestmark = pytest.mark.browser

STACK = vc.Stack.uniform(6, 0.03, 8.1e4, 5.0)  # the link below: n 6, M 30 g, K 8.1e4 N/m, C 5 N·s/m
FREQ = (1.0, 1e5)
LINK = "n=6&M=0.03&K=81000.0&C=5.0&f=1.0%2C100000.0&stages=4%2C5"

ITEMS_JS = """() => { const roots = [];
  const walk = (root) => { for (const el of root.querySelectorAll('*')) if (el.shadowRoot) { roots.push(el.shadowRoot); walk(el.shadowRoot); } };
  roots.push(document); walk(document);
  return roots.flatMap(r => [...r.querySelectorAll('.ro')]).map(ro => ({f: parseFloat(ro.dataset.f),
    items: [...ro.querySelectorAll('.ro-item')].map(i => ({label: i.dataset.label, db: parseFloat(i.dataset.db),
                                                          phase: parseFloat(i.dataset.phase), text: i.textContent}))})); }"""


def readout(page, timeout: float = 20.0) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        found = [r for r in page.evaluate(ITEMS_JS) if math.isfinite(r["f"])]
        if found:
            return found[0]
        assert time.monotonic() < deadline, "no read-out after moving the pointer"
        time.sleep(0.1)


def expected(stack, stage: int, f: float) -> tuple[float, float, float, float]:
    """vis_core at ``f`` exactly, and interpolated (linearly in log f) between the page's grid
    points as float32, which is what the page holds: (dB exact, dB interpolated, phase interpolated,
    the interpolation's own error in dB)."""
    grid = results.logspace(bode_grid(FREQ))
    resp = vc.frequency_response(stack, grid, stages=[stage])
    db, ph = resp.magnitude_db[0].astype(np.float32), resp.phase_deg[0].astype(np.float32)
    lx = np.log10(grid.astype(np.float32).astype(float))
    db_i = float(np.interp(math.log10(f), lx, db.astype(float)))
    ph_i = float(np.interp(math.log10(f), lx, ph.astype(float)))
    exact = float(vc.transmissibility_db(stack, np.array([f]), stage)[0])
    return exact, db_i, ph_i, abs(db_i - exact)


@pytest.mark.slow
def test_the_pointer_reads_every_curve_on_both_figures(browser, dashboard_server):
    with bh.dashboard_page(browser, f"{dashboard_server.url}?{LINK}",
                          {"width": 1400, "height": 900}) as (page, console):
        bh.wait_for_quiet(page, quiet_ms=500)
        sent = []  # websocket frames the page sends while the pointer moves: none, it is all in the page
        page.on("websocket", lambda ws: ws.on("framesent", lambda payload: sent.append(payload)))
        mag = page.locator(".plot-bode-mag").first.bounding_box()
        for frac in (0.2, 0.45, 0.62):
            page.mouse.move(mag["x"] + frac * mag["width"], mag["y"] + 0.5 * mag["height"], steps=4)
            r = readout(page)
            f = r["f"]
            labels = [i["label"] for i in r["items"]]
            assert labels == ["stage 6 (top), current design", "stage 4", "stage 5"], labels
            for item, stage in zip(r["items"], (5, 3, 4)):
                exact, db_i, ph_i, interp_err = expected(STACK, stage, f)
                # The page interpolates float32 samples as this test does; both in double
                # precision: equal to far below a display digit (float32 rounding of the
                # interpolation weights, 1e-7 relative of ~300 dB).
                assert item["db"] == pytest.approx(db_i, abs=1e-3), (f, item)
                assert item["phase"] == pytest.approx(ph_i, abs=1e-3), (f, item)
                # And vis_core at f itself: within the linear interpolation's own error between two
                # grid points 0.6 % apart (2000 points over 5 decades), plus float32 (1e-7 × 300 dB).
                assert abs(item["db"] - exact) <= interp_err + 1e-3, (f, item, exact)
                assert f"{item['db']:.2f} dB" in item["text"]
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "bode-readout-mag.png"))
        # The phase figure gives the same read-out: gain and phase of every curve at its frequency.
        ph = page.locator(".plot-bode-phase").first.bounding_box()
        page.mouse.move(ph["x"] + 0.5 * ph["width"], ph["y"] + 0.5 * ph["height"], steps=4)
        r2 = readout(page)
        assert r2["f"] != r["f"] and len(r2["items"]) == 3
        exact, db_i, ph_i, _ = expected(STACK, 5, r2["f"])
        assert r2["items"][0]["db"] == pytest.approx(db_i, abs=1e-3)
        assert r2["items"][0]["phase"] == pytest.approx(ph_i, abs=1e-3)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "bode-readout-phase.png"))
        # No server round trip for any of it (the crosshair and the read-out are the page's own).
        assert not [s for s in sent if "ModelChanged" in str(s)], sent[:3]
        # The shaded range: from the first bending mode of the assumed plates to the plot's end.
        limit = stack_validity(STACK).lowest_hz
        shade = bh.source_data(page, "bode-invalid-src")
        assert shade["x0"] == [pytest.approx(limit)] and shade["x1"] == [FREQ[1]], shade
        assert not console.errors(), console.errors()
