"""Number boxes on the search, instrument and rubber tabs are text entries, as on the sidebar:
text, a fraction in an integer box or a value out of range gets a message that names the input,
the value and what is valid; the box keeps what was typed, marked; the tab keeps its last good
result; typing a good value again clears both. (A Bokeh NumericInput dropped such keys without
a word: "2.5" arrived as 25, "abc" as nothing.)"""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh

from .test_browser_errors import refused_mark, type_keys
from .test_floor_to_tip import text_of, wait_ftt

pytestmark = pytest.mark.browser

#: tab -> (its message pane, the box, [(typed, the message's words)], the good value it holds,
#: the element whose text is the tab's result)
CASES = {
    "search": (".msg-search", "ctl-search-max-stages",
               [("abc", "max stages cannot be 'abc': it takes an integer from 1 to 30."),
                ("2.5", "max stages cannot be 2.5: it takes an integer from 1 to 30.")],
               "8", ".search-summary"),
    "instrument": (".msg-instrument", "ctl-loop-crossover-hz",
                   [("abc", "loop crossover cannot be 'abc': it takes a number from 1 to 1,000,000 Hz."),
                    ("-5", "loop crossover cannot be -5: it takes a number from 1 to 1,000,000 Hz.")],
                   "300", ".instrument-verdict"),
    "rubber": (".msg-rubber", "ctl-ringdown-mass",
               [("abc", "oscillating mass M cannot be 'abc': it takes a number from 0.0001 to 1,000 kg."),
                ("0", "oscillating mass M cannot be 0: it takes a number from 0.0001 to 1,000 kg.")],
               "0.1", ".rubber-results"),
}


#: Tab order (the registered tabs' ``order``).
TAB_INDEX = {"design": 0, "search": 2, "rubber": 3, "instrument": 5}


def open_tab(page, name: str) -> None:
    page.locator(".main-tabs .bk-tab").nth(TAB_INDEX[name]).click()
    wait_ftt(page, "d.tab === arg && d.busy === 'false'", name)


@pytest.fixture
def on_tab(dashboard, request):
    """The shared page with one tab open; afterwards the Stack design tab again."""
    page = dashboard.page
    open_tab(page, request.param)
    yield dashboard, request.param
    if not page.is_closed():
        open_tab(page, "design")


@pytest.mark.parametrize("on_tab", list(CASES), indirect=True)
def test_text_and_bad_numbers_in_a_tab_box_are_refused_and_named(on_tab):
    dash, tab = on_tab
    page = dash.page
    message, box, bad, good, result = CASES[tab]
    assert bh.entry_value(page, box) == good
    before = (dash.status()["revision"], text_of(page, result))
    for typed, words in bad:
        dash.refuse(lambda: type_keys(page, box, typed))  # typed key by key, as a user does
        assert words in text_of(page, message)
        assert bh.entry_value(page, box) == typed and refused_mark(page, box)  # kept, marked
        assert (dash.status()["revision"], text_of(page, result)) == before  # the last good result stays
    # the good value again (no change of the design): the mark and the message go
    bh.fill_entry(page, box, good)
    for _ in range(200):  # no revision to wait for: poll the mark (at most 20 s)
        if not refused_mark(page, box):
            break
        page.wait_for_timeout(100)
    bh.wait_for_quiet(page, quiet_ms=200)
    assert bh.entry_value(page, box) == good and not refused_mark(page, box)
    assert not any(words in text_of(page, message) for _, words in bad)
    assert dash.status()["revision"] == before[0]


#: Every tab in order (the registered tabs' ``order``), as the tab bar shows them.
ALL_TABS = ("design", "budget", "search", "rubber", "damping", "instrument", "measured")


def test_no_box_on_any_tab_shows_more_than_three_significant_digits(dashboard):
    """Every text box of every tab, as the browser shows it, after the Fig. 6 preset (the sidebar's
    numbers) and with the instrument tab's literature chain (derived values such as √2 Hz)."""
    page = dashboard.page
    dashboard.change(lambda: bh.choose_preset(page, "fig6"))
    seen = {}
    instrument = "instrument"

    def instrument_preset(name: str) -> None:
        dashboard.change(lambda: bh.select_option(page, "ctl-instrument-preset", name))
        wait_ftt(page, "d.busy === 'false'")

    try:
        for i, tab in enumerate(ALL_TABS):
            page.locator(".main-tabs .bk-tab").nth(i).click()
            wait_ftt(page, "d.tab === arg && d.busy === 'false'", tab)
            if tab == instrument:
                instrument_preset("oliva1998")
            seen[tab] = page.locator("input").evaluate_all(  # Playwright's CSS pierces the shadow roots
                "(els) => els.filter((el) => el.type === 'text' && el.checkVisibility()).map((el) => el.value)")
            if tab == instrument:
                instrument_preset("paper stack (Fig. 6)")  # what the other tests start from
    finally:
        if page.locator(".ctl-instrument-preset select").first.input_value() != "paper stack (Fig. 6)":
            open_tab(page, instrument)
            instrument_preset("paper stack (Fig. 6)")
        open_tab(page, "design")
    assert all(seen.values()), seen  # every tab has boxes, and they were read
    for tab, values in seen.items():
        for text in values:
            for word in text.replace(",", " ").split():
                mantissa = word.lower().split("e")[0].lstrip("+-\u2212")
                if mantissa.replace(".", "", 1).isdigit():
                    digits = mantissa.replace(".", "").lstrip("0")
                    digits = digits if "." in mantissa else digits.rstrip("0")
                    assert len(digits) <= 3, (tab, text)
    assert "1.41" in seen["instrument"]  # the air stage's √2 Hz
