"""Odd cases walked in a real browser: an empty file chosen in an upload (Panel gives its content
as None, the value of "no file", so the page once said nothing), and the greyed uniform boxes in
per-stage mode, which say what the stage table holds (its value, or 'per stage') (they kept the last uniform value: K 81000
beside a table of 81200). Screenshots go to test-artifacts/ to be looked at."""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh
from tests.browser.test_browser_measured import wait_until

pytestmark = pytest.mark.browser


@pytest.mark.parametrize(("tab", "upload", "message"), [
    ("measured", "upload-transmissibility-csv", "msg-measured"), ("budget", "upload-floor-csv", "msg-floor"),
], ids=["measured", "floor"])
def test_an_empty_file_gets_a_message(browser, dashboard_server, tab, upload, message):
    with bh.dashboard_page(browser, f"{dashboard_server.url}?tab={tab}",
                          {"width": 1400, "height": 900}) as (page, console):
        page.locator(f".{upload} input[type=file]").first.set_input_files(
            files=[{"name": "empty.csv", "mimeType": "text/csv", "buffer": b""}])
        msg = wait_until(lambda: "empty.csv" in bh.pane_text(page, f".{message}") and bh.pane_text(page, f".{message}"),
                         what="the message about the empty file")
        assert "empty.csv" in msg and "empty" in msg.replace("empty.csv", ""), msg
        assert page.locator(f".{message}").first.is_visible()
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.locator(f".{message}").first.screenshot(path=str(bh.ARTIFACTS_DIR / f"empty-file-{tab}.png"))
        assert console.errors() == [], console.errors()


def test_greyed_uniform_boxes_say_what_the_table_holds(browser, dashboard_server):
    with bh.dashboard_page(browser, dashboard_server.url, {"width": 1400, "height": 900}) as (page, _console):
        bh.wait_for_revision(page, lambda: page.locator(".ctl-mode button", has_text="per stage").first.click())
        cell = page.locator(".table-stages .tabulator-row").nth(0).locator('.tabulator-cell[tabulator-field="K [N/m]"]')
        cell.click()
        box = page.locator(".table-stages .tabulator-cell input").first
        box.fill("81200")
        bh.wait_for_revision(page, lambda: box.press("Enter"))
        wait_until(lambda: bh.entry_value(page, "ctl-k-entry") == "per stage", 30, "the K box's 'per stage'")
        assert bh.entry_input(page, "ctl-k-entry").is_disabled()  # greyed, and not editable
        assert bh.entry_value(page, "ctl-mass-entry") == "0.03"  # every stage agrees: the table's value
        page.mouse.move(5, 5)
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "per-stage-greyed-boxes.png"))
        bh.wait_for_revision(page, lambda: page.locator(".ctl-mode button", has_text="uniform").first.click())
        wait_until(lambda: bh.entry_value(page, "ctl-k-entry") == "81000", 30, "the uniform K again")
        assert not bh.entry_input(page, "ctl-k-entry").is_disabled()


#: [text, scrollWidth, clientWidth, right edge, viewport width] of every key-strip value.
KEY_VALUES_JS = """() => {
  const out = [];
  const walk = (n) => { for (const c of [...(n.shadowRoot ? n.shadowRoot.children : []), ...n.children]) {
      if (c.classList && c.classList.contains('kn-value')) { const r = c.getBoundingClientRect();
        out.push([c.innerText, c.scrollWidth, c.clientWidth, r.right, window.innerWidth]); }
      walk(c); } };
  walk(document.body);
  return out;
}"""


@pytest.mark.parametrize(("viewport", "mobile"), [({"width": 390, "height": 844}, True),
                                                  ({"width": 1024, "height": 768}, False)], ids=["phone", "1024"])
def test_undamped_key_numbers_are_not_cut(browser, dashboard_server, viewport, mobile):
    """C = 0: 'unbounded (undamped)' wraps in its key card; on a phone it was cut at 'unbounded (und'."""
    with bh.dashboard_page(browser, f"{dashboard_server.url}?C=0", viewport, mobile=mobile) as (page, _console):
        values = wait_until(lambda: [v for v in page.evaluate(KEY_VALUES_JS) if v[0] == "unbounded (undamped)"]
                            and page.evaluate(KEY_VALUES_JS), 30, "the undamped key numbers")
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / f"undamped-keys-{viewport['width']}.png"))
        for text, scroll, client, right, width in values:
            assert scroll <= client + 1, f"{text!r} is cut: {scroll} px of text in {client} px"
            assert right <= width + 1, f"{text!r} runs off the screen ({right:.0f} > {width} px)"


#: [label, top, left, right, width] of every key-strip card.
KEY_CARDS_JS = """() => {
  const out = [];
  const walk = (n) => { for (const c of [...(n.shadowRoot ? n.shadowRoot.children : []), ...n.children]) {
      if (c.classList && c.classList.contains('kn-card')) { const r = c.getBoundingClientRect();
        out.push([c.querySelector('.kn-label').innerText, r.top, r.left, r.right, r.width]); }
      walk(c); } };
  walk(document.body);
  return out;
}"""


def test_undamped_key_strip_stays_one_row_at_1400(browser, dashboard_server):
    """C = 0 at 1400×900: the words of the unbounded peak pushed "total mass" onto a second row."""
    with bh.dashboard_page(browser, f"{dashboard_server.url}?C=0", {"width": 1400, "height": 900}) as (page, _console):
        wait_until(lambda: [v for v in page.evaluate(KEY_VALUES_JS) if v[0].startswith("unbounded")], 30,
                   "the undamped key numbers")
        cards, values = page.evaluate(KEY_CARDS_JS), page.evaluate(KEY_VALUES_JS)
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "undamped-keys-1400.png"))
    assert len(cards) == 6, cards
    tops = {round(top) for _, top, *_ in cards}
    assert len(tops) == 1, f"the key strip takes {len(tops)} rows: {cards}"
    for text, scroll, client, right, width in values:
        assert scroll <= client + 1, f"{text!r} is cut: {scroll} px of text in {client} px"
        assert right <= width + 1, f"{text!r} runs off the screen ({right:.0f} > {width} px)"
