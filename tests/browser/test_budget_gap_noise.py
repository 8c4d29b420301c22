"""Measured tip–sample noise on the budget tab in a real browser: the example file uploaded (after
its set-point current is typed) draws its curve and the rms line reads right; a bad file shows its
message and keeps the curve and the verdict; at 390, 1024 and 1400 px nothing of the spectra plot
is cut or covered (the screenshots are kept as artifacts to look at).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from stm_vis_testkit import browser as bh

from .canvas_fit import canvas_problems
from .test_floor_to_tip import ftt_status, open_tab, text_of, verdict, wait_ftt

pytestmark = pytest.mark.browser

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "measured_gap_noise.csv"
UPLOAD = ".upload-gap-noise-csv input[type=file]"


def expected_rms_pm() -> float:
    """The example's gap rms over its whole range (1–2000 Hz, inside the budget's grid): the
    current ASD read with numpy, converted by S_gap = S_I/(2κ I0)² (2κ of 4 eV from the closed
    form with CODATA constants) and integrated as the budget's rule states (a power law through
    each interval's end values), written out here."""
    f, asd_pa = np.loadtxt(EXAMPLE, delimiter=",", comments="#", skiprows=7, unpack=True)
    two_kappa = 2 * np.sqrt(2 * 9.1093837015e-31 * 4.0 * 1.602176634e-19) / 1.054571817e-34
    s = (asd_pa * 1e-12) ** 2 / (two_kappa * 1e-9) ** 2
    a = np.log(s[1:] / s[:-1]) / np.log(f[1:] / f[:-1])
    seg = s[:-1] * f[:-1] * ((f[1:] / f[:-1]) ** (a + 1) - 1) / (a + 1)  # no interval has a = −1 exactly
    return float(np.sqrt(seg.sum())) * 1e12


def upload(page, name: str, body: bytes) -> None:
    page.locator(UPLOAD).first.set_input_files(files=[{"name": name, "mimeType": "text/csv", "buffer": body}])


def load_example(page) -> dict:
    """Type I0 = 1 nA, upload the example and wait until the budget has drawn it."""
    rev = ftt_status(page)["revision"]
    bh.fill_entry(page, "ctl-gap-noise-i0", "1")
    wait_ftt(page, "Number(d.revision) > arg && d.busy === 'false'", rev)
    rev = ftt_status(page)["revision"]
    upload(page, EXAMPLE.name, EXAMPLE.read_bytes())
    return wait_ftt(page, "Number(d.revision) > arg && d.busy === 'false' && Number(d.budget) === Number(d.revision)", rev)


@pytest.fixture
def budget(dashboard):
    """The budget tab of the shared page; afterwards the noise file is removed and I0 cleared."""
    page = dashboard.page
    open_tab(page, "budget")
    yield dashboard
    if not page.is_closed():
        page.locator(UPLOAD).first.set_input_files([])
        if not page.locator(".btn-remove-gap-noise button").first.is_disabled():
            dashboard.change(lambda: page.locator(".btn-remove-gap-noise button").first.click())
        bh.fill_entry(page, "ctl-gap-noise-i0", "")
        wait_ftt(page, "d.busy === 'false'")
        page.locator(".main-tabs .bk-tab").nth(0).click()
        wait_ftt(page, "d.tab === 'design' && d.busy === 'false'")


def test_the_example_file_draws_its_curve_and_the_rms_line(budget):
    page = budget.page
    assert not page.locator(".budget-gap-noise").first.is_visible()
    assert len(budget.source("budget-measured-src")["f"]) == 0
    load_example(page)
    measured = budget.source("budget-measured-src")
    assert len(measured["f"]) == 2000 and measured["f"][0] == 1.0 and measured["f"][-1] == 2000.0
    assert page.locator(".budget-gap-noise").first.is_visible()
    text = text_of(page, ".budget-gap-noise")
    m = re.search(r"measured ([\d.]+) pm, predicted ([\d.]+) pm over 1–2000 Hz: the measurement is ([\d.]+) dB "
                  r"(above|below) the floor's share", text)
    assert m, text
    # the page writes 3 significant digits: half a unit of the last one is at most 0.5 %
    assert float(m.group(1)) == pytest.approx(expected_rms_pm(), rel=5e-3)
    assert "STM head B, feedback off, 1 nA (synthetic)" in text
    assert "S_gap = S_I/(2κ·I0)², I0 = 1 nA" in text_of(page, ".gap-noise-file-info")
    assert canvas_problems(page, ["budget-spectra-fig"]) == []


def test_a_bad_file_shows_its_message_and_keeps_the_curve(budget):
    page = budget.page
    load_example(page)
    before = verdict(page)
    measured = budget.source("budget-measured-src")
    errors = ftt_status(page)["errors"]
    name = "<b>z</b>.csv"
    upload(page, name, b"# unit: fm/sqrt(Hz)\nfrequency_Hz, z_asd\n1, 10\n3, 10\n2, 10\n")
    wait_ftt(page, "Number(d.errors) > arg", errors)
    text = text_of(page, ".msg-gap-noise")
    assert name in text and "line 5" in text and "increase strictly" in text and "previous measurement is kept" in text
    assert page.locator(".msg-gap-noise").first.locator("b").count() == 0
    assert budget.source("budget-measured-src") == measured
    assert verdict(page) == before
    assert "measured 16.3 pm" in text_of(page, ".budget-gap-noise")


@pytest.mark.parametrize("width, height, mobile", [(390, 844, True), (1024, 900, False), (1400, 1320, False)])
def test_nothing_of_the_spectra_plot_is_cut(browser, dashboard_server, width, height, mobile):
    """A page of its own at each width, the example loaded: the legend (or the phone's key) with the
    measured entry stays inside its canvas and off the curves. The screenshot is kept to look at."""
    with bh.dashboard_page(browser, dashboard_server.url, {"width": width, "height": height},
                           mobile=mobile) as (page, _console):
        page.locator(".main-tabs .bk-tab").nth(1).click()
        wait_ftt(page, "d.tab === 'budget' && d.busy === 'false'")
        load_example(page)
        assert canvas_problems(page, ["budget-spectra-fig"]) == []
        key = page.locator(".budget-spectra-key").first
        if key.is_visible():  # the phone's list under the plot
            assert "measured gap: STM head B" in text_of(page, ".budget-spectra-key")
        plot = page.locator(".plot-budget-spectra").first
        plot.scroll_into_view_if_needed()
        box = plot.bounding_box()
        assert box["x"] >= 0 and box["x"] + box["width"] <= width + 1, box  # not wider than the screen
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        plot.screenshot(path=str(bh.ARTIFACTS_DIR / f"budget-gap-noise-{width}.png"), animations="disabled")
