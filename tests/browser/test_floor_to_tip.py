"""The floor-to-tip tabs in a real browser: they render, a criterion change updates the verdict, a
bad CSV shows its message as text, the search's "load best" sets the design, and the README
worked example looks like the committed reference image.

Waiting: `.app-status-inner` (app/README_TESTING.md) counts accepted changes of any input
(data-revision), what each view has drawn (data-budget, data-damping …), refused inputs
(data-errors), the open tab (data-tab) and search runs; data-busy="false" once every view of the
open tab is current.

Refresh the reference after an intended visual change (look at it first):

    STM_VIS_UPDATE_SNAPSHOTS=1 .venv/bin/pytest tests/browser/test_floor_to_tip.py -k screenshot
"""

from __future__ import annotations

import time

import pytest

from stm_vis_testkit import browser as bh

pytestmark = pytest.mark.browser

TAB = {"design": 0, "budget": 1, "search": 2, "rubber": 3, "damping": 4}
FTT = ".app-status-inner"
# Same tolerance and reasoning as test_browser_screenshots.py: pixelmatch's default colour
# threshold; at most 0.2 % of the pixels may differ (font antialiasing, rasteriser rounding).
# A moved curve, a changed verdict colour or a missing plot differs by far more.
PIXEL_THRESHOLD = 0.1
MAX_DIFF_FRACTION = 0.002
SHOT_VIEWPORT = {"width": 1400, "height": 1320}  # the whole budget tab without scrolling


def ftt_status(page) -> dict:
    raw = page.locator(FTT).first.evaluate("(el) => Object.assign({}, el.dataset)")
    return {k: (int(v) if v.lstrip("-").isdigit() else v) for k, v in raw.items()}


def wait_ftt(page, condition_js: str, arg=None, timeout_ms: int = 60_000) -> dict:
    """Wait until ``condition_js`` (a function of the status element's dataset ``d`` and ``arg``) holds."""
    page.evaluate(bh._DEEP_QUERY_JS)
    page.wait_for_function(
        f"""(arg) => {{ const el = window.__stmDeepQuery('{FTT}'); if (!el) return false;
                        const d = el.dataset; return ({condition_js}); }}""",
        arg=arg, timeout=timeout_ms, polling=25,
    )
    bh.wait_for_quiet(page, quiet_ms=200)
    return ftt_status(page)


def wait_drawn(page, view: str = "budget") -> dict:
    return wait_ftt(page, f"d.busy === 'false' && Number(d.{view}) === Number(d.revision)")


def open_tab(page, name: str) -> dict:
    page.locator(".main-tabs .bk-tab").nth(TAB[name]).click()
    st = wait_ftt(page, "d.tab === arg && d.busy === 'false'", name)
    if name in ("budget", "damping"):
        st = wait_drawn(page, name)
    return st


def text_of(page, css: str) -> str:
    """Rendered text of a Panel pane, including what it draws inside its shadow root."""
    return page.locator(css).first.evaluate(
        "(el) => el.shadowRoot ? Array.from(el.shadowRoot.children, (c) => c.innerText || '').join('\\n') : el.innerText")


def verdict(page) -> dict:
    return page.locator(".budget-verdict .ftt").first.evaluate("(el) => Object.assign({}, el.dataset)")


@pytest.fixture
def ftt(dashboard):
    """The shared page; the Stack design tab is shown again afterwards (other tests expect it)."""
    yield dashboard
    page = dashboard.page
    if not page.is_closed():
        page.locator(".main-tabs .bk-tab").nth(0).click()
        wait_ftt(page, "d.tab === 'design' && d.busy === 'false'")


def choose_criterion(page, name: str) -> None:
    sel = page.locator(".ctl-floor-criterion select").first
    label = sel.evaluate("(el, v) => Array.from(el.options).find((o) => o.text.startsWith(v + ':')).text", name)
    sel.select_option(label=label)


def test_floor_to_tip_tabs_render(ftt):
    page = ftt.page
    labels = page.locator(".main-tabs .bk-tab").all_inner_texts()
    assert [t.strip() for t in labels][:5] == ["Stack design", "Floor to tip: noise budget", "Design search",
                                               "Rubber from measurements", "Hysteretic vs viscous"]
    open_tab(page, "budget")
    for css in (".plot-budget-spectra canvas", ".plot-budget-cumulative canvas"):
        assert page.locator(css).first.is_visible(), css
    spectra = ftt.source("budget-spectra-src")
    assert len(spectra["f"]) > 1000 and all(len(spectra[k]) == len(spectra["f"]) for k in ("floor", "top", "gap"))
    assert verdict(page)["passes"] in ("true", "false")
    assert "Fig. 6" in text_of(page, ".budget-fig6")
    open_tab(page, "search")
    assert page.locator(".plot-search canvas").first.is_visible()
    open_tab(page, "rubber")
    assert page.locator(".plot-rubber-load canvas").first.is_visible()
    open_tab(page, "damping")
    assert page.locator(".plot-damping canvas").first.is_visible()
    d = ftt.source("damping-src")
    assert len(d["viscous"]) == len(d["f"]) > 100
    assert "dB/decade" in text_of(page, ".damping-table")


def test_criterion_change_updates_the_verdict(ftt):
    page = ftt.page
    open_tab(page, "budget")
    if verdict(page)["floor"].split(" ")[0] != "VC-C":
        before = ftt_status(page)["revision"]
        choose_criterion(page, "VC-C")
        wait_ftt(page, "Number(d.revision) > arg && d.busy === 'false' && Number(d.budget) === Number(d.revision)", before)
    gap_c = float(verdict(page)["gapPm"])
    before = ftt_status(page)["revision"]
    choose_criterion(page, "VC-A")
    wait_ftt(page, "Number(d.revision) > arg && d.busy === 'false' && Number(d.budget) === Number(d.revision)", before)
    v = verdict(page)
    assert v["floor"].startswith("VC-A")
    # The budget is linear in the floor amplitude: VC-A and VC-C have the same (flat) shape,
    # 50 µm/s vs 12.5 µm/s (6 displayed digits). (The ISO curves are not flat below 8 Hz.)
    assert float(v["gapPm"]) == pytest.approx(gap_c * 50 / 12.5, rel=1e-5)
    assert v["passes"] == "false" and "FAILS" in text_of(page, ".budget-verdict")
    # ... and a generous target flips it.
    before = ftt_status(page)["revision"]
    bh.fill_entry(page, "ctl-gap-target", str(float(v["gapPm"]) * 2))
    wait_ftt(page, "Number(d.revision) > arg && d.busy === 'false' && Number(d.budget) === Number(d.revision)", before)
    assert verdict(page)["passes"] == "true"
    assert "PASSES" in text_of(page, ".budget-verdict")
    bh.fill_entry(page, "ctl-gap-target", "1")
    choose_criterion(page, "VC-C")
    wait_drawn(page)


def test_bad_csv_upload_shows_the_message_as_text(ftt):
    page = ftt.page
    open_tab(page, "budget")
    before_verdict = verdict(page)
    errors = ftt_status(page)["errors"]
    name = "<b>lab</b> <img src=x onerror=window.__pwned=1>.csv"
    body = b"frequency_Hz, velocity_um/s_rms\n1, 3\n2, <i>4</i>\n"
    page.locator(".upload-floor-csv input[type=file]").first.set_input_files(
        files=[{"name": name, "mimeType": "text/csv", "buffer": body}])
    wait_ftt(page, "Number(d.errors) > arg", errors)
    msg = page.locator(".msg-floor").first
    assert msg.is_visible()
    text = text_of(page, ".msg-floor")
    assert name in text, text  # the file name exactly as typed: shown as text
    assert "line 3" in text and "<i>4</i>" in text and "floor was not changed" in text
    assert msg.locator("b, img, i").count() == 0, "markup from the file reached the page"
    assert page.evaluate("() => window.__pwned === undefined")
    assert verdict(page) == before_verdict


def test_oversized_and_binary_files_are_refused(ftt):
    page = ftt.page
    open_tab(page, "budget")
    for name, body, words in (("big.csv", b"1, 1\n" * 420_000, "limit"), ("x.png", b"\x89PNG\r\n\x1a\n\x00\x00IHDR", "binary")):
        errors = ftt_status(page)["errors"]
        page.locator(".upload-floor-csv input[type=file]").first.set_input_files(
            files=[{"name": name, "mimeType": "application/octet-stream", "buffer": body}])
        wait_ftt(page, "Number(d.errors) > arg", errors)
        assert words in text_of(page, ".msg-floor")


def test_search_load_best_sets_the_design(ftt):
    page = ftt.page
    open_tab(page, "search")
    runs = ftt_status(page)["searchRuns"]
    page.locator(".btn-run-search button").first.click()
    wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs)
    summary = page.locator(".search-summary .ftt").first.evaluate("(el) => Object.assign({}, el.dataset)")
    best = ftt.source("search-best-src")
    assert len(best["mass"]) == 1
    pts = ftt.source("search-points-src")
    assert len(pts["mass"]) == 480
    ftt.change(lambda: page.locator(".btn-load-best button").first.click())
    line = bh.design_line(page)
    assert line["n"] == int(summary["bestN"])
    assert line["M"] == pytest.approx(float(summary["bestPlateKg"]), rel=1e-3)  # key numbers show 4 digits
    assert line["K"] == pytest.approx(8.12e4, rel=1e-3) and line["C"] == pytest.approx(3.5)


def test_screenshot_worked_example_matches_reference(ftt):
    """README: is a 6-stage viton stack with an 8 kHz head quiet enough on a VC-C floor? (No: 26 pm.)"""
    page = ftt.page
    open_tab(page, "budget")
    before = ftt_status(page)["revision"]
    ftt.change(lambda: page.locator(".btn-worked-example button").first.click())
    wait_ftt(page, "Number(d.revision) > arg && d.busy === 'false' && Number(d.budget) === Number(d.revision)", before)
    v = verdict(page)
    assert v["passes"] == "false" and 20 < float(v["gapPm"]) < 35  # examples/worked_example_vc_c.py: 26.4 pm
    page.set_viewport_size(SHOT_VIEWPORT)
    try:
        page.evaluate("() => document.querySelectorAll('*').forEach((el) => { if (el.scrollTop) el.scrollTop = 0; })")
        bh.settle_for_screenshot(page)
        # The main area only: the sidebar belongs to the design tab's tests (and changes with it).
        # The file inputs would show the last file an earlier test chose: cleared (no upload is sent).
        page.locator(".upload-floor-csv input[type=file]").first.set_input_files([])
        page.locator(".upload-gap-noise-csv input[type=file]").first.set_input_files([])
        actual = page.locator(".main-area").first.screenshot(animations="disabled", caret="hide", scale="css")
    finally:
        page.set_viewport_size(bh.VIEWPORT)
    bh.match_reference(actual, "worked-example-vc-c.png", artifact="screenshot-worked-example",
                       threshold=PIXEL_THRESHOLD, max_fraction=MAX_DIFF_FRACTION)


def timed_design_change(ftt, n: str) -> float:
    """Seconds from typing n to every design view having drawn it. Not ftt.change(): its final
    "quiet" wait would last as long as a running search's progress messages do."""
    page = ftt.page
    rev = ftt.status()["revision"]
    t0 = time.perf_counter()
    bh.fill_entry(page, "ctl-n-entry", n)
    page.wait_for_function(  # every view drawn at the new revision (data-busy also counts a running search)
        """(r0) => { const el = window.__stmDeepQuery('.app-status-inner');
                     return el && Number(el.dataset.revision) > r0 && Number(el.dataset.complete) >= Number(el.dataset.revision); }""",
        arg=rev, timeout=60_000, polling=25)
    return time.perf_counter() - t0


def test_long_search_keeps_the_page_responsive(ftt):
    """A search runs in a worker thread: a design change is drawn while it is still running."""
    page = ftt.page
    open_tab(page, "search")
    bh.fill_entry(page, "ctl-search-max-stages", "24")
    bh.fill_entry(page, "ctl-search-n-masses", "250")  # 6 000 designs: ~5 s of numpy work alone
    bh.wait_for_quiet(page, quiet_ms=300)
    idle = max(timed_design_change(ftt, "7"), timed_design_change(ftt, "6"))  # the same kind of change, no search
    try:
        runs = ftt_status(page)["searchRuns"]
        page.locator(".btn-run-search button").first.click()
        wait_ftt(page, "d.searchState === 'running'")
        page.locator(".search-progress progress").first.wait_for(state="visible", timeout=5_000)
        seconds = timed_design_change(ftt, "5")
        still_running = ftt_status(page)["searchState"] == "running"
        assert bh.design_line(page)["n"] == 5
        assert still_running, "the search finished before the design change was drawn: make it bigger"
        # Drawn while the search still runs: a search holding the event loop could not allow that.
        # Timing on this shared 2-core machine varies 1–5 s for the same change even when idle
        # (measured), and the search's child process takes one core: allow 3× the slower idle
        # change plus 2 s. A search in a GIL-holding thread measured 8.6 s here.
        print(f"design change: {idle:.2f} s idle, {seconds:.2f} s during the search")
        assert seconds < 3 * idle + 2.0, f"a design change took {seconds:.1f} s while the search ran ({idle:.1f} s idle)"
        wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs, timeout_ms=120_000)
        assert len(ftt.source("search-points-src")["mass"]) == 24 * 250
    finally:
        bh.fill_entry(page, "ctl-search-max-stages", "8")
        bh.fill_entry(page, "ctl-search-n-masses", "60")
        bh.wait_for_quiet(page, quiet_ms=300)
