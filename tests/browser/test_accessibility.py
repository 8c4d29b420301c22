"""Accessibility: axe-core over every tab, and every control reached and used with keys alone.

axe-core (its ``axe.min.js`` ships in the axe-playwright-python wheel, so CI needs no npm) runs
on the live page with each tab open. The test fails on any *serious* or *critical* finding that
is not one of :data:`LIBRARY_FINDINGS`: those come from Bokeh's own widget markup, which the
project cannot change from its side (docs/ACCESSIBILITY.md gives each its upstream issue). Each
of those must still be seen, so the list cannot outlive the library's fix: when Bokeh names its
slider handles, this test says to delete that entry.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from stm_vis_testkit import browser as bh
from tests.browser.test_floor_to_tip import wait_ftt

pytestmark = pytest.mark.browser

#: The tab ids in the order of their headers (stm_vis_app/views/*: register_tab).
TABS = ("design", "budget", "search", "rubber", "damping", "instrument")
SEVERE = ("serious", "critical")


@dataclass(frozen=True)
class LibraryFinding:
    rule: str  # axe rule id
    marker: str  # text that the offending element's HTML starts with or contains
    why: str
    upstream: str

    def matches(self, rule: str, html: str) -> bool:
        return rule == self.rule and (html.startswith(self.marker) or f'class="{self.marker}' in html)


LIBRARY_FINDINGS = (
    LibraryFinding("aria-input-field-name", "noUi-handle",
                   "Bokeh's Slider and RangeSlider draw noUiSlider handles (role=slider) without aria-label or "
                   "aria-labelledby; the slider's title is a plain div beside them", "bokeh/bokeh#12259"),
    LibraryFinding("label", '<input type="checkbox">',
                   "Bokeh's Checkbox puts its label text in a sibling element, not a <label> around or for the input",
                   "bokeh/bokeh#14336"),
)


def severe_findings(page) -> list[tuple[str, str, str, str]]:
    """(rule, impact, html, target) of every serious or critical axe finding on the page as it is."""
    from axe_playwright_python.sync_playwright import Axe

    result = Axe().run(page, options={"resultTypes": ["violations"]})
    out = []
    for v in result.response["violations"]:
        if v["impact"] not in SEVERE:
            continue
        for node in v["nodes"]:
            target = " > ".join(str(t) for t in node["target"])
            out.append((v["id"], v["impact"], node["html"], target))
    return out


def open_tab(page, index: int, tab_id: str) -> None:
    page.locator(".main-tabs .bk-tab").nth(index).click()
    wait_ftt(page, "d.tab === arg && d.busy === 'false'", tab_id)
    bh.wait_for_quiet(page, quiet_ms=500)


def test_axe_finds_nothing_serious_of_ours_on_any_tab(browser, dashboard_server):
    with bh.dashboard_page(browser, dashboard_server.url) as (page, console):
        ours, seen = [], set()
        for i, tab in enumerate(TABS):
            if i:
                open_tab(page, i, tab)
            for rule, impact, html, target in severe_findings(page):
                known = next((k for k in LIBRARY_FINDINGS if k.matches(rule, html)), None)
                if known is None:
                    ours.append(f"[{tab}] {rule} ({impact}): {html[:160]} at {target[-200:]}")
                else:
                    seen.add(known)
        assert ours == [], "serious or critical axe findings of the project's own markup:\n" + "\n".join(ours)
        for k in LIBRARY_FINDINGS:
            assert k in seen, (f"axe no longer reports {k.rule} on {k.marker!r} ({k.upstream} fixed?): delete it from "
                               "LIBRARY_FINDINGS and docs/ACCESSIBILITY.md")
        assert console.errors() == [], console.errors()


# ----------------------------------------------------------------------------------------------
# Keyboard only
# ----------------------------------------------------------------------------------------------

_FOCUSED_JS = """
() => {
  let a = document.activeElement;
  while (a && a.shadowRoot && a.shadowRoot.activeElement) a = a.shadowRoot.activeElement;
  if (!a) return null;
  const classes = [];
  for (let e = a; e; ) {
    if (e.classList) classes.push(...e.classList);
    e = e.parentElement || (e.getRootNode && e.getRootNode().host) || null;
  }
  return {tag: a.tagName.toLowerCase(), role: a.getAttribute('role'), classes};
}
"""


def focused(page) -> dict | None:
    return page.evaluate(_FOCUSED_JS)


def tab_to(page, css_class: str, *, tag: str | None = None, role: str | None = None, max_presses: int = 120) -> list:
    """Press Tab until the focused element lies in ``css_class`` (and is a ``tag``/``role``); the
    classes of every control passed on the way."""
    passed = []
    for _ in range(max_presses):
        page.keyboard.press("Tab")
        f = focused(page)
        if f is None:
            continue
        passed.append(f)
        if css_class in f["classes"] and (tag is None or f["tag"] == tag) and (role is None or f["role"] == role):
            return passed
    raise AssertionError(f"{css_class} not reached with {max_presses} Tab presses; focus went through "
                         f"{[next((c for c in p['classes'] if c.startswith(('ctl-', 'btn-', 'dl-'))), p['tag']) for p in passed]}")


def test_keys_alone_reach_the_controls_and_change_a_slider_and_a_select(dashboard):
    page = dashboard.page
    page.locator("body").click(position={"x": 5, "y": 5})  # focus starts at the top of the page, nothing else clicked
    before = bh.status(page)["revision"]
    # Tab order: the preset select first, then the design sliders and their boxes, in reading order
    passed = tab_to(page, "ctl-preset", tag="select")
    passed += tab_to(page, "ctl-mass", role="slider")
    names = [next((c for c in p["classes"] if c.startswith("ctl-")), None) for p in passed]
    order = [n for i, n in enumerate(names) if n and n not in names[:i]]
    for a, b in (("ctl-preset", "ctl-n"), ("ctl-n", "ctl-n-entry"), ("ctl-n-entry", "ctl-mass")):
        assert a in order and b in order and order.index(a) < order.index(b), order
    mass = bh.design_line(page)["M"]
    st = dashboard.change(lambda: page.keyboard.press("ArrowRight"))  # the focused M slider, one step
    assert st["revision"] > before
    assert bh.design_line(page)["M"] > mass
    # the target box by keys: type a value into it and press Enter
    tab_to(page, "ctl-target-entry", tag="input")
    page.keyboard.press("Control+A")
    dashboard.change(lambda: (page.keyboard.type("-110"), page.keyboard.press("Enter")))
    assert bh.entry_value(page, "ctl-target-entry") in ("-110", "−110")
    # back to the preset select with Shift+Tab, and choose another paper case with the arrow keys
    for _ in range(120):
        page.keyboard.press("Shift+Tab")
        f = focused(page)
        if f and "ctl-preset" in f["classes"] and f["tag"] == "select":
            break
    else:
        raise AssertionError("Shift+Tab did not go back to the preset select")
    preset = bh.current_preset(page)
    dashboard.change(lambda: page.keyboard.press("ArrowDown"))
    assert bh.current_preset(page) != preset
