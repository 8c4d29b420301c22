"""The whole-instrument tab in a real browser: it draws, a preset sets chain and loop, an edit of
an element is drawn, an unstable loop and bad chain entries are refused with what is wrong named
and the last good design kept, and the page looks like the committed reference image.

Waiting: the status element's data-instrument counts what the tab's budget view has drawn
(as data-budget does for the budget tab); data-errors counts refused inputs.

Refresh the reference after an intended visual change (look at it first):

    STM_VIS_UPDATE_SNAPSHOTS=1 .venv/bin/pytest tests/browser/test_instrument_tab.py -k screenshot
"""

from __future__ import annotations

import pytest

import vis_core as vc
from stm_vis_testkit import browser as bh

from .test_browser_errors import refused_mark, type_keys
from .test_floor_to_tip import FTT, ftt_status, text_of, wait_ftt

pytestmark = pytest.mark.browser

TAB_INDEX = 5  # after design, budget, search, rubber, damping (tab order 50)
# As test_floor_to_tip.py: pixelmatch's default colour threshold; at most 0.2 % of the pixels
# may differ (antialiasing, rasteriser rounding). A moved curve, a different verdict colour or
# a missing shade differs by far more.
PIXEL_THRESHOLD = 0.1
MAX_DIFF_FRACTION = 0.002
SHOT_VIEWPORT = {"width": 1400, "height": 1700}


def verdict(page) -> dict:
    return page.locator(".instrument-verdict .ftt").first.evaluate("(el) => Object.assign({}, el.dataset)")


def wait_drawn(page) -> dict:
    return wait_ftt(page, "d.busy === 'false' && Number(d.instrument) === Number(d.revision)")


@pytest.fixture
def tab(dashboard):
    """The instrument tab open with the paper's stack; afterwards the paper's stack and the design tab again."""
    page = dashboard.page
    page.locator(".main-tabs .bk-tab").nth(TAB_INDEX).click()
    wait_ftt(page, "d.tab === 'instrument' && d.busy === 'false'")
    wait_drawn(page)
    yield dashboard
    if not page.is_closed():
        if page.locator(".ctl-instrument-preset select").first.input_value() != "paper stack (Fig. 6)":
            dashboard.change(lambda: bh.select_option(page, "ctl-instrument-preset", "paper stack (Fig. 6)"))
        page.locator(".main-tabs .bk-tab").nth(0).click()
        wait_ftt(page, "d.tab === 'design' && d.busy === 'false'")


def choose_preset(dash, preset_id: str) -> dict:
    page = dash.page
    dash.change(lambda: bh.select_option(page, "ctl-instrument-preset", preset_id))
    return wait_drawn(page)


def test_the_tab_draws_the_papers_stack_with_the_loop(tab):
    page = tab.page
    labels = [t.strip() for t in page.locator(".main-tabs .bk-tab").all_inner_texts()]
    assert labels[TAB_INDEX] == "Whole instrument: chain and feedback"
    for css in (".plot-instrument-cumulative canvas", ".plot-instrument-spectra canvas", ".plot-instrument-loop canvas"):
        assert page.locator(css).first.is_visible(), css
    v = verdict(page)
    assert v["nodes"] == "6" and float(v["gapOffPm"]) > float(v["gapOnPm"]) > 0  # the loop removes the slow part
    cum = tab.source("instrument-cum-src")
    assert len(cum["f"]) > 1000 and all(len(cum[k]) == len(cum["f"]) for k in ("off", "on", "topo"))
    assert "Crossover" in text_of(page, ".instrument-loop-text") and "phase margin" in text_of(page, ".instrument-loop-text")
    items = page.locator(".ctl-chain-items select option").all_inner_texts()
    assert items[0].startswith("1. viton 1") and len(items) == 12


def test_a_preset_sets_the_chain_and_the_shading(tab):
    page = tab.page
    choose_preset(tab, "oliva1998")
    v = verdict(page)
    p = vc.chain_preset("oliva1998")
    b = p.budget()
    # the page's floor is the budget tab's VC-C on its own grid; the preset's on 0.5 Hz–20 kHz:
    # both are the same criterion, so the gap rms agree to the integration rule's accuracy
    assert float(v["gapOffPm"]) == pytest.approx(b.gap_rms_loop_off_m * 1e12, rel=2e-2)
    assert float(v["validityHz"]) == pytest.approx(p.chain.validity().lowest_hz, rel=1e-5)
    assert v["passes"] == "true"
    assert page.locator(".ctl-chain-items select option").first.inner_text().startswith("1. pneumatic tube stage")
    assert "lumped model trusted below" in text_of(page, ".instrument-verdict").lower()


def test_an_element_edit_is_drawn(tab):
    page = tab.page
    before = float(verdict(page)["gapOffPm"])
    page.locator(".ctl-chain-items select").first.select_option(index=0)
    wait_ftt(page, "d.busy === 'false'")
    field = page.locator(".ctl-chain-field-stiffness_n_per_m input").first
    tab.change(lambda: (field.fill("20000"), field.press("Enter")))
    wait_drawn(page)
    after = float(verdict(page)["gapOffPm"])
    assert after != before  # a softer bottom ring moves the first mode down


def test_an_unstable_loop_is_refused_naming_the_margin(tab):
    page = tab.page
    before = verdict(page)
    tab.refuse(lambda: bh.fill_entry(page, "ctl-loop-crossover-hz", "20000"))
    msg = text_of(page, ".msg-instrument")
    assert "gain margin" in msg and "cannot be" in msg
    assert verdict(page) == before  # the last good design stays drawn
    # the box keeps what was typed, marked, until it is corrected (as on the sidebar)
    assert bh.entry_value(page, "ctl-loop-crossover-hz") == "20000"
    assert page.locator(".ctl-loop-crossover-hz").first.evaluate("(el) => el.classList.contains('entry-refused')")
    bh.fill_entry(page, "ctl-loop-crossover-hz", "300")  # the old value again: the refusal no longer stands
    wait_ftt(page, "d.busy === 'false'")


def test_screenshot_matches_reference(tab):
    """The literature chain with the air stage: verdict, shaded validity range, loop, statics."""
    page = tab.page
    choose_preset(tab, "oliva1998")
    page.set_viewport_size(SHOT_VIEWPORT)
    try:
        page.evaluate("() => document.querySelectorAll('*').forEach((el) => { if (el.scrollTop) el.scrollTop = 0; })")
        bh.settle_for_screenshot(page)
        actual = page.locator(".main-area").first.screenshot(animations="disabled", caret="hide", scale="css")
    finally:
        page.set_viewport_size(bh.VIEWPORT)
    bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
    (bh.ARTIFACTS_DIR / "screenshot-instrument.actual.png").write_bytes(actual)  # to look at, pass or fail
    bh.match_reference(actual, "instrument-oliva1998.png", artifact="screenshot-instrument",
                       threshold=PIXEL_THRESHOLD, max_fraction=MAX_DIFF_FRACTION)
    assert ftt_status(page)["tab"] == "instrument" and FTT


def chain_fields(page) -> dict[str, str]:
    """{box css class: its text} of the chain editor's boxes."""
    return page.locator(".ctl-chain-field").evaluate_all(
        "(els) => Object.fromEntries(els.map((el) => [[...el.classList].find((c) => c.startsWith('ctl-chain-field-')),"
        " ((el.shadowRoot || el).querySelector('input') || {}).value]))")


def wait_message(page, words: str) -> str:
    """The tab's message once it holds ``words`` (at most 20 s): each key typed is a refusal of
    its own ('', 'a', 'ab'...), so the last one counted may not be the whole text's yet."""
    for _ in range(200):
        msg = text_of(page, ".msg-instrument")
        if words in msg:
            return msg
        page.wait_for_timeout(100)
    raise AssertionError(f"{words!r} not in {msg[-300:]!r}")


def test_chain_boxes_are_readable_text_entries_that_name_what_was_refused(tab):
    """A preset's derived values read as 3 digits (√2 Hz as 1.41); text, a negative or huge stiffness
    and a fraction where a count is due are refused with a message naming the item, the parameter,
    the value and what is valid, the box keeps what was typed, and the drawn design stays."""
    page = tab.page
    choose_preset(tab, "oliva1998")
    page.locator(".ctl-chain-items select").first.select_option(index=0)
    wait_ftt(page, "d.busy === 'false'")
    assert chain_fields(page)["ctl-chain-field-natural_frequency_hz"] == "1.41"  # not 1.4142135623730951
    for i in range(len(page.locator(".ctl-chain-items select option").all_inner_texts())):
        page.locator(".ctl-chain-items select").first.select_option(index=i)
        wait_ftt(page, "d.busy === 'false'")
        for css, text in chain_fields(page).items():
            mantissa = text.lower().split("e")[0].replace(".", "").replace("-", "").strip("0")
            assert len(mantissa) <= 3, (i, css, text)  # at most 3 significant digits
    page.locator(".ctl-chain-items select").first.select_option(index=2)  # the bottom viton ring
    wait_ftt(page, "d.busy === 'false'")
    title = page.locator(".ctl-chain-items select option").nth(2).inner_text()
    label = title.split(". ", 1)[1].rsplit(" (", 1)[0]
    box = "ctl-chain-field-stiffness_n_per_m"
    good = bh.entry_value(page, box)
    before = (tab.status()["revision"], verdict(page))
    for typed, words in (("abc", "cannot be 'abc': it takes a number, in N/m."),
                         ("-5", "cannot be -5: it takes a number > 0, in N/m."),
                         ("1e300", "cannot be 1×10³⁰⁰: it takes values > 0 and ≤ 1×10¹² N/m.")):
        # typed key by key, each key is sent: wait for the message about the whole text
        tab.refuse(lambda typed=typed: type_keys(page, box, typed))
        wait_message(page, f"stiffness of item 3 ({label}) {words}")
        assert bh.entry_value(page, box) == typed and refused_mark(page, box)  # kept, marked
        assert (tab.status()["revision"], verdict(page)) == before  # the last good design stays drawn
    bh.fill_entry(page, box, good)  # the good value again: the mark and the message go
    for _ in range(200):
        if not refused_mark(page, box):
            break
        page.wait_for_timeout(100)
    assert not refused_mark(page, box) and "cannot be" not in text_of(page, ".msg-instrument")
    # a count takes an integer: add an elastomer pad (3 pads) above the ring and type 2.5
    bh.select_option(page, "ctl-chain-kind", "elastomer pad (geometry)")
    tab.change(lambda: page.locator(".btn-chain-add button").first.click())
    wait_drawn(page)
    assert chain_fields(page)["ctl-chain-field-count"] == "3"
    before = (tab.status()["revision"], verdict(page))
    tab.refuse(lambda: type_keys(page, "ctl-chain-field-count", "2.5"))
    wait_message(page, "count of item 4 (pad) cannot be 2.5: it takes an integer ≥ 1.")
    assert bh.entry_value(page, "ctl-chain-field-count") == "2.5" and refused_mark(page, "ctl-chain-field-count")
    assert (tab.status()["revision"], verdict(page)) == before
    bh.settle_for_screenshot(page)
    bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
    page.locator(".instrument-inputs").first.screenshot(path=str(bh.ARTIFACTS_DIR / "instrument-chain-refused.png"))


# --------------------------------------------------------------------------------------------
# Every screen: nothing cut or covered inside the plots of this tab and the budget tab
# --------------------------------------------------------------------------------------------

#: The screens of the layout tests (tests/browser/test_browser_layout.py): a phone in portrait
#: with mobile emulation, a 1024 px laptop, a 1400 px desktop.
SCREENS = {"phone-390x844": ({"width": 390, "height": 844}, True), "laptop-1024x768": ({"width": 1024, "height": 768}, False),
           "desktop-1400x900": ({"width": 1400, "height": 900}, False)}
#: Each plot of the two tabs and the list that stands for its legend on a narrow plot (None: no legend).
BUDGET_PLOTS = {"budget-spectra-fig": "budget-spectra-key", "budget-cumulative-fig": None}
INSTRUMENT_PLOTS = {"instrument-cumulative-fig": "instrument-cumulative-key", "instrument-spectra-fig": "instrument-spectra-key",
                    "instrument-loop-fig": "instrument-loop-key", "instrument-phase-fig": None, "instrument-scan-fig": None}
BUDGET_TAB = 1


@pytest.fixture(scope="module")
def screens(browser, dashboard_server):
    """``get(screen)``: a page of its own at that screen (a session each), opened once per module."""
    opened = {}

    def get(screen: str):
        if screen not in opened:
            viewport, mobile = SCREENS[screen]
            ctx = bh.new_context(browser, viewport, mobile=mobile)
            page = ctx.new_page()
            page.set_default_timeout(60_000)
            opened[screen] = (ctx, page, bh.ConsoleLog(page))
            bh.open_dashboard(page, dashboard_server.url)
        return opened[screen][1]

    yield get
    for ctx, _page, console in opened.values():
        assert console.errors() == [], console.errors()
        ctx.close()


def open_tab_at(page, index: int, tab_id: str) -> None:
    page.locator(".main-tabs .bk-tab").nth(index).click()
    wait_ftt(page, "d.tab === arg && d.busy === 'false'", tab_id)
    bh.wait_for_quiet(page, quiet_ms=500)


def show_oliva1998_with_a_search(page) -> None:
    """The air-stage chain (its validity band is shown) and a search of its first item drawn."""
    open_tab_at(page, TAB_INDEX, "instrument")
    if page.locator(".ctl-instrument-preset select").first.input_value() != "oliva1998":
        bh.wait_for_revision(page, lambda: bh.select_option(page, "ctl-instrument-preset", "oliva1998"))
        wait_drawn(page)
    if not page.locator(".plot-instrument-scan").first.is_visible():
        page.locator(".ctl-chain-items select").first.select_option(index=0)
        wait_ftt(page, "d.busy === 'false'")
        bh.wait_for_revision(page, lambda: page.locator(".btn-scan button").first.click(), timeout_ms=60_000)
        page.locator(".plot-instrument-scan canvas").first.wait_for(state="visible")
    bh.wait_for_quiet(page, quiet_ms=800)


def plot_problems(page, width: int, plots: dict) -> tuple[list[str], dict]:
    """Cut titles, legends past the canvas or over the curves, and for each plot with a legend
    exactly one of its two forms shown (the canvas legend or the list under the plot), the list
    inside the screen with no word cut."""
    from .canvas_fit import canvas_problems, canvases
    from .test_browser_layout import clipped

    found = canvas_problems(page, plots)
    drawn = canvases(page, plots)
    if width < 700:  # a phone: every plot at the screen's width (the card's margins take ~10 px)
        found += [f"{fig}: {c['width']} px wide on a {width} px screen" for fig, c in drawn.items()
                  if c is not None and c["width"] < width - 20]
    forms = {}
    for fig, key in plots.items():
        if key is None or drawn[fig] is None:
            continue
        on_canvas = any(lg["visible"] for lg in drawn[fig]["legends"])
        listed = page.locator(f".{key}").first.is_visible()
        forms[fig] = "canvas" if on_canvas and not listed else "list" if listed and not on_canvas else "both or neither"
        if listed:
            box = page.locator(f".{key}").first.bounding_box()
            if box["x"] < 0 or box["x"] + box["width"] > width:
                found.append(f"{key}: {box} is not inside the {width} px screen")
            found += [f"{key}: {c}" for c in clipped(page, f".{key}")]
            if not page.locator(f".{key} .bk-key span").count():
                found.append(f"{key}: shown with no entry")
    return found, forms


@pytest.mark.parametrize("screen", list(SCREENS))
def test_no_title_or_legend_is_cut_or_over_the_curves(screens, screen):
    """The Floor-to-tip and the Whole-instrument plots at each screen: every title fits over its
    frame, every legend is inside its canvas and off the frame, or, on a narrow plot (a phone, or
    beside the tab's inputs at 1024 px), a list under it; nothing reaches past a phone's edge."""
    from .test_browser_layout import BEYOND_JS

    page = screens(screen)
    width = SCREENS[screen][0]["width"]
    narrow = width < 1200  # the plots' frames there: ~280 px (phone), ~260 px (1024 px, beside the inputs)
    problems, forms = {}, {}
    open_tab_at(page, BUDGET_TAB, "budget")
    problems["budget"], forms["budget"] = plot_problems(page, width, BUDGET_PLOTS)
    show_oliva1998_with_a_search(page)
    problems["instrument"], forms["instrument"] = plot_problems(page, width, INSTRUMENT_PLOTS)
    key = page.locator(".instrument-spectra-key")
    text = key.first.evaluate("(el) => (el.shadowRoot || el).textContent") if key.count() else ""
    beyond = page.evaluate(BEYOND_JS, [])
    open_tab_at(page, 0, "design")
    assert problems == {"budget": [], "instrument": []}, problems
    expected = "list" if narrow else "canvas"
    assert set(forms["budget"].values()) | set(forms["instrument"].values()) == {expected}, forms
    if narrow:
        assert "shaded: lumped model not trusted above 811 Hz" in text, text  # the band is named in the list too
    assert beyond["scroll"] <= beyond["client"] and beyond["beyond"] == [], beyond


PHONE_SHOT = {"width": 390, "height": 4200}  # the whole tab, stacked, without scrolling


def test_phone_screenshot_matches_reference(screens):
    """The whole tab as a phone shows it, stacked: chain editor, verdict, the plots with their
    keys under them, the loop, the statics and a search (the air-stage chain)."""
    page = screens("phone-390x844")
    show_oliva1998_with_a_search(page)
    page.set_viewport_size(PHONE_SHOT)
    try:
        bh.scroll_to_top(page)
        bh.settle_for_screenshot(page)
        tab_el = page.locator(".tab-instrument").first
        box = tab_el.bounding_box()
        assert box["y"] + box["height"] < PHONE_SHOT["height"] - 40, box  # clear of the status line at the bottom
        actual = tab_el.screenshot(animations="disabled", caret="hide", scale="css",
                                   mask=[page.locator(m) for m in bh.SCREENSHOT_MASKS])
    finally:
        page.set_viewport_size(SCREENS["phone-390x844"][0])
        open_tab_at(page, 0, "design")
    bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
    (bh.ARTIFACTS_DIR / "screenshot-instrument-phone.actual.png").write_bytes(actual)  # to look at, pass or fail
    bh.match_reference(actual, "instrument-oliva1998-phone.png", artifact="screenshot-instrument-phone",
                       threshold=PIXEL_THRESHOLD, max_fraction=MAX_DIFF_FRACTION)
