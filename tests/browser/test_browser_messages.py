"""The sidebar and the design tab as a person reads them: preset names that fit their select, slider
labels that say where per-stage values are, and the static-sag card with its strain warning."""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh

pytestmark = pytest.mark.browser

#: Width of what a native <select> draws inside its box besides the text: Bokeh's select keeps the
#: arrow in its right padding, so the text gets clientWidth minus both paddings.
OPTION_WIDTHS_JS = """
(host) => {
  const sel = (host.shadowRoot || host).querySelector('select');
  const cs = getComputedStyle(sel);
  const ctx = document.createElement('canvas').getContext('2d');
  ctx.font = `${cs.fontStyle} ${cs.fontWeight} ${cs.fontSize} ${cs.fontFamily}`;
  const room = sel.clientWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight);
  return {room, options: Array.from(sel.options).map((o) => [o.text, ctx.measureText(o.text).width])};
}
"""


@pytest.mark.parametrize("viewport", [{"width": 1400, "height": 900}, {"width": 1024, "height": 768}],
                         ids=["1400", "1024"])
def test_no_preset_option_is_wider_than_its_select(dashboard, viewport):
    page = dashboard.page
    page.set_viewport_size(viewport)
    try:
        page.wait_for_timeout(300)  # the layout follows the resize
        widths = page.locator(".ctl-preset").first.evaluate(OPTION_WIDTHS_JS)
        assert widths["room"] > 100, widths
        cut = [(text, round(w)) for text, w in widths["options"] if w > widths["room"]]
        assert not cut, f"options wider than the select's {widths['room']:.0f} px: {cut}"
    finally:
        page.set_viewport_size(bh.VIEWPORT)


def test_the_preset_description_shows_the_whole_case(dashboard):
    page = dashboard.page
    dashboard.change(lambda: bh.choose_preset(page, "fig6"))
    text = bh.pane_text(page, ".preset-description")
    assert "Fig. 6: The paper's STM: five 0.026 kg plates under a 0.636 kg top mass" in text, text
    box = page.locator(".preset-description").first.evaluate(
        "(el) => { const r = el.shadowRoot || el; const d = r.querySelector('div');"
        " return [d.scrollWidth, d.clientWidth]; }")
    assert box[0] <= box[1], f"the description is cut: {box}"  # it wraps instead


def test_per_stage_sliders_say_where_the_values_are_and_look_disabled(dashboard):
    page = dashboard.page
    sliders = ("ctl-mass", "ctl-k", "ctl-c", "ctl-eta")

    def titles():
        return [page.locator(f".{c} .bk-slider-title").first.inner_text() for c in sliders]

    dashboard.change(lambda: page.locator(".ctl-mode .bk-btn", has_text="per stage").first.click())
    page.wait_for_timeout(300)
    assert titles() == ["M [kg] (per stage): in the table below", "K [N/m] (per stage): in the table below",
                        "C [N·s/m] (per stage): in the table below", "loss factor η (per stage): in the table below"]
    for c in sliders:
        look = page.locator(f".{c}").first.evaluate(
            "(el) => { const t = (el.shadowRoot || el).querySelector('.noUi-target');"
            " return [t.hasAttribute('disabled'), parseFloat(getComputedStyle(t).opacity)]; }")
        assert look[0] and look[1] < 0.6, f"{c} does not look disabled: {look}"
    dashboard.change(lambda: page.locator(".ctl-mode .bk-btn", has_text="uniform").first.click())
    page.wait_for_timeout(300)
    back = titles()  # the design's values again
    assert back[0] == "M per stage [kg]: 0.03" and back[1] == "K [N/m]: 81200", back
    assert back[2] == "C [N·s/m]: 3.5" and back[3] == "loss factor η: 0", back
    assert bh.error_text(page) is None, bh.error_text(page)  # going back draws without a failure


def test_static_sag_card_checks_the_strain_once_the_height_is_known(dashboard):
    page = dashboard.page
    note = bh.pane_text(page, ".sag-note")
    assert "needs the rubber's geometry" in note and "1.3 mm cross-section" in note, note
    dashboard.change(lambda: bh.fill_entry(page, "ctl-rubber-height", "1.3"))
    assert "strain x/h" in bh.pane_text(page, ".table-sag")
    assert "inside the 15 % linear range" in bh.pane_text(page, ".sag-note")
    assert not page.locator(".msg-sag").first.is_visible()
    dashboard.change(lambda: bh.fill_entry(page, "ctl-k-entry", "1000"))  # 1.77 N on 1 kN/m: a crushed ring
    warning = page.locator(".msg-sag").first
    assert warning.is_visible()
    assert "element 1 is compressed by more than its whole height" in bh.pane_text(page, ".msg-sag")
    card = page.locator(".card-sag").first
    card.scroll_into_view_if_needed()
    bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
    card.screenshot(path=str(bh.ARTIFACTS_DIR / "sag-card-warning.png"))  # looked at when it was written
