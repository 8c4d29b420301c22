"""A bad value (negative, empty, text) shows the error message; the plots keep the last design."""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh

pytestmark = pytest.mark.browser


def snapshot(dash) -> dict:
    return {"curve": dash.source("bode-src-0"), "keys": bh.key_numbers(dash.page),
            "surface_z0": dash.plotly()["data"][0]["z"][0][:20], "design": bh.design_line(dash.page)["text"]}


def type_keys(page, css, text):
    """Type like a user, key by key, then Enter (a NumericInput would drop the letters here)."""
    box = bh.entry_input(page, css)
    box.click()
    box.fill("")
    box.type(text)
    box.press("Enter")


def refused_mark(page, css) -> bool:
    """Whether the entry is marked as refused (the class on its widget's host element)."""
    return page.locator(f".{css}").first.evaluate("(el) => el.classList.contains('entry-refused')")


def wait_for_message(page, pred, timeout_s: float = 20.0) -> str | None:
    """Poll the visible error message until ``pred(text)`` holds (a refusal answered without any
    change to the design sends no new revision to wait for)."""
    import time

    deadline = time.monotonic() + timeout_s
    while True:
        text = bh.error_text(page)
        if pred(text) or time.monotonic() > deadline:
            return text
        page.wait_for_timeout(100)


@pytest.mark.parametrize(
    "i, action, words",
    [
        (0, lambda p: bh.fill_entry(p, "ctl-k-entry", "-5"), "K"),
        (1, lambda p: bh.fill_entry(p, "ctl-mass-entry", ""), "M"),
        (2, lambda p: type_keys(p, "ctl-c-entry", "abc"), "C"),
        (3, lambda p: bh.fill_entry(p, "ctl-n-entry", "0"), "n"),
        (4, lambda p: bh.fill_entry(p, "ctl-fmin-entry", "20000"), "frequency"),  # above f max
        (5, lambda p: bh.fill_entry(p, "ctl-compare-n", "four, six"), "n values"),
    ],
    ids=["negative-K", "empty-M", "text-C", "zero-n", "fmin-above-fmax", "text-compare-n"],
)
def test_bad_value_shows_message_and_keeps_last_design(dashboard, i, action, words):
    page = dashboard.page
    before = snapshot(dashboard)
    rev = dashboard.status()["revision"]
    st = dashboard.refuse(lambda: action(page))
    assert st["revision"] == rev, "a refused value must not count as a design change"
    msg = bh.error_text(page)
    assert msg, "no visible .msg-error after a refused value"
    assert words in msg and "cannot be" in msg and ("it takes" in msg or "must be" in msg), msg
    assert snapshot(dashboard) == before, "the plots or numbers changed after a refused value"
    # The refused box keeps what was typed, marked, so that it can be corrected; the others show
    # the design that is drawn.
    if i == 0:
        assert bh.entry_value(page, "ctl-k-entry") == "-5" and refused_mark(page, "ctl-k-entry")
    else:
        assert bh.entry_value(page, "ctl-k-entry") == "81200" and not refused_mark(page, "ctl-k-entry")
    if i == 0:  # once: a good value afterwards is drawn and clears the message
        dashboard.change(lambda: bh.fill_entry(page, "ctl-k-entry", "90000"))
        assert bh.error_text(page) is None
        assert bh.design_line(page)["K"] == 9e4


def test_bad_table_cell_is_refused(dashboard):
    page = dashboard.page
    dashboard.change(lambda: page.locator(".ctl-mode .bk-btn", has_text="per stage").first.click())
    before = snapshot(dashboard)

    def edit():
        cell = page.locator(".table-stages .tabulator-row").nth(2).locator('.tabulator-cell[tabulator-field="M [kg]"]')
        cell.click()
        box = cell.locator("input")
        box.fill("-1")
        box.press("Enter")

    dashboard.refuse(edit)
    msg = bh.error_text(page)
    assert msg and "stage 3" in msg, msg
    assert snapshot(dashboard) == before
    masses = [float(t) for t in page.locator('.table-stages .tabulator-cell[tabulator-field="M [kg]"]').all_inner_texts()]
    assert masses == pytest.approx([0.03] * 6), "the table should show the last good masses again"


def test_text_in_number_boxes_is_explained_until_corrected(dashboard):
    """"2.5" into n and "abc" into M reach the server (no keystroke filter), are refused with what
    was wrong and what is valid, and keep the last good design; "4 6 8" is a list of n values.
    Each message goes when its own box is corrected, even to the value it kept."""
    page = dashboard.page
    before = snapshot(dashboard)
    dashboard.refuse(lambda: type_keys(page, "ctl-n-entry", "2.5"))
    dashboard.refuse(lambda: type_keys(page, "ctl-mass-entry", "abc"))
    msg = bh.error_text(page)
    assert "n (number of stages) cannot be 2.5: it takes an integer from 1 to" in msg, msg
    assert "M (mass per stage) cannot be 'abc': it takes a number from 0.0001 to 1,000 kg." in msg, msg
    assert "The plots keep the last valid design." in msg
    assert snapshot(dashboard) == before, "a refused value changed the plots or the numbers"
    assert bh.entry_value(page, "ctl-n-entry") == "2.5" and refused_mark(page, "ctl-n-entry")
    assert bh.entry_value(page, "ctl-mass-entry") == "abc" and refused_mark(page, "ctl-mass-entry")

    dashboard.change(lambda: type_keys(page, "ctl-compare-n", "2, 3"))
    dashboard.change(lambda: type_keys(page, "ctl-compare-n", "4 6 8"))  # blanks separate values too
    assert bh.entry_value(page, "ctl-compare-n") == "4, 6, 8"
    msg = bh.error_text(page)
    assert "n values" not in msg and "cannot be 2.5" in msg and "'abc'" in msg, msg  # other inputs' messages stay

    type_keys(page, "ctl-n-entry", "6")  # n corrected to the value it kept: no design change
    msg = wait_for_message(page, lambda t: t is not None and "cannot be 2.5" not in t)
    assert msg is not None and "cannot be 2.5" not in msg and "'abc'" in msg, msg
    assert not refused_mark(page, "ctl-n-entry")
    type_keys(page, "ctl-mass-entry", "0.03")
    assert wait_for_message(page, lambda t: t is None) is None, "the message stayed after every box was corrected"
    assert not refused_mark(page, "ctl-mass-entry")
    assert bh.design_line(page)["M"] == 0.03 and bh.design_line(page)["n"] == 6
