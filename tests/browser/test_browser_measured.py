"""The measured-transmissibility tab in a real browser: upload the worked example's measurement,
see it over the model with the fit and its table, and the robustness histogram; a bad file is
refused with a message. Screenshots (1400 × 900) go to test-artifacts/ to be looked at."""

from __future__ import annotations

import time

import numpy as np
import pytest

from stm_vis_testkit import browser as bh
from stm_vis_testkit.env import REPO
from tests.browser.test_browser_bode_readout import readout

pytestmark = pytest.mark.browser

FTT = ".app-status-inner"
EXAMPLE = REPO / "examples" / "measured_stack.csv"
#: The stack the example measured, as built (README's worked example): five 26 g plates and a
#: 636 g top, viton guessed at the paper's K with η 0.3; opened as a link.
AS_BUILT = ("mode=per%20stage&Ms=0.026%2C0.026%2C0.026%2C0.026%2C0.026%2C0.636&Ks=" + "%2C".join(["81200"] * 6)
            + "&Cs=" + "%2C".join(["0"] * 6) + "&etas=" + "%2C".join(["0.3"] * 6))


def dataset(page) -> dict:
    page.evaluate(bh._DEEP_QUERY_JS)
    return page.evaluate(f"() => Object.assign({{}}, window.__stmDeepQuery('{FTT}').dataset)")


def wait_until(condition, timeout: float = 90.0, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.25)


#: The text of an element and of every shadow root below it (Bokeh renders panes in shadow DOM).
DEEP_TEXT = """el => { const walk = n => n ? [...(n.shadowRoot ? n.shadowRoot.childNodes : []),
    ...n.childNodes].map(c => c.nodeType === 3 ? c.textContent : walk(c)).join('') : '';
    return walk(el); }"""


def text_of(page, css: str) -> str:
    return page.locator(css).first.evaluate(DEEP_TEXT)


@pytest.mark.slow
def test_measured_tab_overlays_fits_and_shows_the_histogram(browser, dashboard_server):
    with bh.dashboard_page(browser, f"{dashboard_server.url}?tab=measured&{AS_BUILT}",
                          {"width": 1400, "height": 900}) as (page, console):
        wait_until(lambda: dataset(page).get("tab") == "measured" and dataset(page).get("busy") == "false",
                   what="the measured tab")
        hist = wait_until(lambda: (bh.source_data(page, "measured-hist-src") or {}).get("top"), what="the histogram")
        assert sum(hist) > 0  # the design's robustness before any file
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "measured-tab-empty.png"))

        page.locator(".upload-transmissibility-csv input[type=file]").first.set_input_files(
            files=[{"name": EXAMPLE.name, "mimeType": "text/csv", "buffer": EXAMPLE.read_bytes()}])
        points = wait_until(lambda: (bh.source_data(page, "measured-points-src") or {}).get("f"), 120,
                            "the measured points")
        assert len(points) == 3993  # every line of the example file
        fitted = wait_until(lambda: (bh.source_data(page, "measured-fit-src") or {}).get("f"), 120, "the fitted curve")
        assert len(fitted) > 100
        wait_until(lambda: dataset(page).get("busy") == "false", what="idle")
        table = text_of(page, ".measured-fit-table")
        assert "±" in table and "ΔAIC" in table and EXAMPLE.name in table, table
        assert "hysteretic" in table, table  # the example's rubber is hysteretic (README: decisively)
        summary = text_of(page, ".measured-mc-summary")
        assert "Monte Carlo around the fitted stack" in summary and "1000 draws" in summary, summary
        assert page.locator(".btn-use-fit button").first.is_enabled()
        bh.wait_for_quiet(page, quiet_ms=300)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "measured-tab-fitted.png"))

        errors = int(dataset(page)["errors"])
        page.locator(".upload-transmissibility-csv input[type=file]").first.set_input_files(
            files=[{"name": "<b>bad</b>.csv", "mimeType": "text/csv",
                    "buffer": b"frequency_Hz, magnitude_dB\n10, -3\n5, -4\n20, -6\n"}])
        wait_until(lambda: int(dataset(page)["errors"]) > errors, what="the refusal")
        msg = wait_until(lambda: text_of(page, ".msg-measured").strip(), what="the message")
        assert "<b>bad</b>.csv" in msg and "line" in msg and "previous measurement is kept" in msg, msg
        assert page.locator(".msg-measured b").count() == 0, "markup from the file name reached the page"
        assert len((bh.source_data(page, "measured-points-src") or {}).get("f")) == 3993  # kept
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "measured-tab-refused.png"))

        # The measurement on the main Bode view, named in its legend; removed, it is gone there too.
        page.locator(".main-tabs .bk-tab").nth(0).click()
        overlay = wait_until(lambda: (bh.source_data(page, "bode-measured-src") or {}).get("f"), what="the overlay")
        assert len(overlay) == 3993
        legend = page.evaluate("""() => { for (const d of Bokeh.documents) for (const m of d._all_models.values())
            if (m.type === 'LegendItem' && m.visible && String(m.label && (m.label.value ?? m.label)).startsWith('measured: '))
              return String(m.label.value ?? m.label); return null; }""")
        assert legend == f"measured: {EXAMPLE.name}", legend
        wait_until(lambda: dataset(page).get("busy") == "false", what="idle")
        bh.wait_for_quiet(page, quiet_ms=300)
        # The read-out names the measurement and reads it at the pointer like any curve.
        mag = page.locator(".plot-bode-mag").first.bounding_box()
        page.mouse.move(mag["x"] + 0.55 * mag["width"], mag["y"] + 0.5 * mag["height"], steps=4)
        r = readout(page)
        item = next(i for i in r["items"] if i["label"] == f"measured: {EXAMPLE.name}")
        data = bh.source_data(page, "bode-measured-src")
        f, db = np.asarray(data["f"], dtype=float), np.asarray(data["db"], dtype=float)
        # linear in log f between the two measured lines around the pointer, as the page does
        assert item["db"] == pytest.approx(float(np.interp(np.log10(r["f"]), np.log10(f), db)), abs=1e-3), (r["f"], item)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "measured-on-the-bode-view.png"))
        page.locator(".main-tabs .bk-tab").nth(6).click()
        page.locator(".btn-remove-measurement button").first.click()
        wait_until(lambda: not (bh.source_data(page, "measured-points-src") or {}).get("f"), what="the removal")
        page.locator(".main-tabs .bk-tab").nth(0).click()
        wait_until(lambda: not (bh.source_data(page, "bode-measured-src") or {}).get("f"), what="the overlay removed")
        assert not console.errors(), console.errors()


#: The example's lines of coherence γ² below 0.5, which the fit leaves out (counted from the file).
EXAMPLE_LEFT_OUT = 721
METRICS = (("isolation frequency [Hz]", "Monte Carlo: isolation frequency"),
           ("main peak frequency [Hz]", "Monte Carlo: main peak frequency"),
           ("gap rms [pm]", "Monte Carlo: gap rms"))
FIGURES = ("measured-bode-fig", "measured-resid-fig", "measured-hist-fig")


def hist_title(page) -> str:
    return page.evaluate("""() => { for (const d of Bokeh.documents) { const f = d.get_model_by_name('measured-hist-fig');
        if (f) return [f.title.text, f.below.find(a => a.axis_label !== undefined).axis_label].join('|'); } return null; }""")


@pytest.mark.slow
@pytest.mark.parametrize("viewport, mobile", [({"width": 390, "height": 844}, True), ({"width": 1024, "height": 768}, False),
                                              ({"width": 1400, "height": 900}, False)], ids=["390", "1024", "1400"])
def test_the_residual_plot_and_each_metric_of_the_histogram(browser, dashboard_server, viewport, mobile):
    """The residual plot draws the example's fit (the lines left out apart), and each metric of
    the selector redraws the histogram with its title and axis; no title cut, no legend over the
    data, no tick labels overlapping, at a phone's, a laptop's and a desktop's width."""
    from tests.browser.canvas_fit import canvas_problems, canvases, tick_label_problems

    w = viewport["width"]
    with bh.dashboard_page(browser, f"{dashboard_server.url}?tab=measured&{AS_BUILT}", viewport,
                          mobile=mobile) as (page, console):
        wait_until(lambda: dataset(page).get("tab") == "measured" and dataset(page).get("busy") == "false",
                   what="the measured tab")
        page.locator(".upload-transmissibility-csv input[type=file]").first.set_input_files(
            files=[{"name": EXAMPLE.name, "mimeType": "text/csv", "buffer": EXAMPLE.read_bytes()}])
        resid = wait_until(lambda: (bh.source_data(page, "measured-resid-src") or {}).get("f"), 120, "the residual")
        left_out = (bh.source_data(page, "measured-left-out-src") or {}).get("f")
        assert len(resid) == 3993 - EXAMPLE_LEFT_OUT and len(left_out) == EXAMPLE_LEFT_OUT
        db = np.asarray(bh.source_data(page, "measured-resid-src")["db"], dtype=float)
        # the example is the stack as built, fitted: its residual is noise, well under 3 dB rms
        assert np.isfinite(db).all() and float(np.sqrt(np.mean(db ** 2))) < 3.0
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.locator(".plot-measured-resid").first.evaluate("el => el.scrollIntoView({block: 'center'})")
        bh.wait_for_quiet(page, quiet_ms=300)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / f"measured-residual-{w}.png"))
        for label, title in METRICS:
            wait_until(lambda: dataset(page).get("busy") == "false", what="idle")
            page.locator(".ctl-mc-metric select").first.select_option(label=label)
            want = f"{title}|{label}"
            wait_until(lambda want=want: hist_title(page) == want, 60, f"the histogram of {label}")
            wait_until(lambda: dataset(page).get("busy") == "false", what="idle")
            bh.wait_for_quiet(page, quiet_ms=300)
            hist = bh.source_data(page, "measured-hist-src")
            assert sum(hist["top"]) == 1000, label  # every draw of the fitted stack has a value
            summary = text_of(page, ".measured-mc-summary")
            assert ("gap rms ≤ 1 pm on VC-C" in summary) == (label == "gap rms [pm]"), summary
            problems = canvas_problems(page, FIGURES)
            for name, c in canvases(page, FIGURES).items():
                problems += tick_label_problems(c, name)
            assert problems == [], problems
            key = label.split(" [")[0].replace(" ", "-")
            # what a user sees scrolled to the histogram: the summary above it, the histogram, its legend
            # (centred: the status line covers the foot of the screen)
            page.locator(".plot-measured-hist").first.evaluate("el => el.scrollIntoView({block: 'center'})")
            bh.wait_for_quiet(page, quiet_ms=300)
            page.screenshot(path=str(bh.ARTIFACTS_DIR / f"measured-{key}-{w}.png"))
        assert not console.errors(), console.errors()
