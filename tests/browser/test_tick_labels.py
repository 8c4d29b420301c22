"""Tick labels of every Bokeh plot on every tab, at every size of screen: no two labels of one
axis overlap, and none reaches past its canvas (a label cut at the plot's edge). The 3D surface's
axis ticks, which plotly draws in WebGL, are checked from the scene's own layout at 1024 px.

Bokeh paints tick labels inside the canvas, so neither a DOM test nor a screenshot diff finds two
labels drawn over each other ("10²10³" reads as one number): the label boxes are read from BokehJS's
own axis layout (tests/browser/canvas_fit.py); the 3D scene's from plotly's ticks and camera.
Each screen is a fresh session at the paper's
Fig. 5 case (the map's and the trend's K axes span the widest range, 10 to 1e5 N/m).
"""

from __future__ import annotations

import math

import pytest

from stm_vis_testkit import browser as bh
from tests.browser.canvas_fit import canvases, tick_label_problems
from tests.browser.test_browser_design_views import _wait_for_design_views
from tests.browser.test_browser_layout import DESKTOP, LAPTOP, PHONE, open_at
from tests.browser.test_floor_to_tip import ftt_status, wait_ftt

pytestmark = pytest.mark.browser

SCREENS = {"phone": (PHONE, True), "laptop": (LAPTOP, False), "desktop": (DESKTOP, False)}


def open_tab(page, index: int, tab_id: str) -> None:
    page.locator(".main-tabs .bk-tab").nth(index).click()
    wait_ftt(page, "d.tab === arg && d.busy === 'false'", tab_id)
    bh.wait_for_quiet(page, quiet_ms=500)


#: Scrolls each named figure into sight, one after the other (through its BokehJS view's element).
SCROLL_TO_JS = """
(names) => { for (const name of names) for (const d of Bokeh.documents) {
  const m = d.get_model_by_name(name); const v = m && Bokeh.index.find_one(m);
  if (v) v.el.scrollIntoView({block: 'center'}); } }
"""


def drawn_tick_problems(page) -> tuple[list[str], list[str]]:
    """The figures shown on the current tab with tick labels, and what is wrong with their labels.
    Each figure is scrolled into sight first (Bokeh lays out a plot once it has a size)."""
    shown = [name for name, c in canvases(page).items() if c is not None and c["shown"]]
    page.evaluate(SCROLL_TO_JS, shown)
    bh.wait_for_quiet(page, quiet_ms=300)
    found, labelled = [], []
    for name, c in canvases(page, shown).items():
        if c is None:
            found.append(f"{name}: not drawn")
            continue
        if any(axis["labels"] for axis in c["axes"]):  # a plot with no data yet has no ticks
            labelled.append(name)
        found += tick_label_problems(c, name)
    return labelled, found


#: The 3D scene's tick labels on screen [CSS px]: plotly draws them in WebGL (gl-axes3d), so there
#: is no SVG text to measure. What plotly exposes: the ticks it computed (``axesOptions.ticks``,
#: value and text), their font and size, the axes' bounds and the camera's matrices
#: (``glplot.cameraParams``). Each tick is projected onto each of its axis's four parallel cube
#: edges (plotly picks one of them as the camera turns, and which one is not in its layout), and
#: its label is a box of the text's width (measureText in the tick font) and the font's size,
#: centred there. Upright text: gl-axes3d draws tick labels facing the screen.
SCENE_TICKS_JS = """() => { const gd = window.__stmDeepQuery('.js-plotly-plot'); const sc = gd._fullLayout.scene._scene;
  const gl = sc.glplot, cp = gl.cameraParams, ao = sc.axesOptions, bd = gl.bounds;
  const mul = (m, v) => [0, 1, 2, 3].map((r) => m[r] * v[0] + m[4 + r] * v[1] + m[8 + r] * v[2] + m[12 + r] * v[3]);
  const box = sc.container.getBoundingClientRect();
  const onScreen = (p) => { const c = mul(cp.projection, mul(cp.view, mul(cp.model, [...p, 1])));
    return [(c[0] / c[3] + 1) / 2 * box.width, (1 - c[1] / c[3]) / 2 * box.height]; };
  const ctx = document.createElement('canvas').getContext('2d');
  const axes = [];
  for (let a = 0; a < 3; a++) {
    const u = (a + 1) % 3, v = (a + 2) % 3;
    ctx.font = `${ao.tickSize[a]}px ${ao.tickFont[a]}`;
    const edges = [[0, 0], [0, 1], [1, 0], [1, 1]].map(([eu, ev]) => ao.ticks[a].map((t) => {
      const p = [0, 0, 0]; p[a] = t.x; p[u] = bd[eu][u]; p[v] = bd[ev][v];
      const [x, y] = onScreen(p), w = ctx.measureText(t.text).width, h = ao.tickSize[a];
      return {text: t.text, left: x - w / 2, right: x + w / 2, top: y - h / 2, bottom: y + h / 2}; }));
    axes.push({label: ao.labels[a], edges});
  }
  return axes; }"""


def scene_tick_problems(page) -> list[str]:
    found = []
    axes = page.evaluate(SCENE_TICKS_JS)
    assert all(len(edge) >= 3 for axis in axes for edge in axis["edges"]), axes  # ticks were read
    for axis in axes:
        for e, labels in enumerate(axis["edges"]):
            canvas = {"width": 1e9, "height": 1e9, "axes": [{"side": f"3D edge {e}", "label": axis["label"], "labels": labels}]}
            found += tick_label_problems(canvas, "surface3d")
    return found


@pytest.mark.parametrize("screen", list(SCREENS))
def test_no_tick_labels_collide_or_are_cut_on_any_tab(browser, dashboard_server, screen):
    from stm_vis_app.views import registry

    viewport, mobile = SCREENS[screen]
    ctx, page, console = open_at(browser, dashboard_server, viewport, mobile=mobile, case="fig5")
    try:
        if mobile:
            page.locator(".btn-drawer button").first.wait_for(state="visible")
        problems, seen = {}, {}
        for i, tab in enumerate(registry.tabs()):
            open_tab(page, i, tab.id)
            if tab.id == "design":
                _wait_for_design_views(page)
            if tab.id == "search":  # with a search's points: gap noise over two rubbers, the log x axis of gap rms
                page.locator(".ctl-search-requirement button", has_text="gap noise").first.click()
                page.locator(".ctl-search-materials input[type=checkbox]").nth(1).check()
                wait_ftt(page, "d.busy === 'false'")
                runs = ftt_status(page)["searchRuns"]
                page.locator(".btn-run-search button").first.click()
                wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs, timeout_ms=120_000)
                bh.wait_for_quiet(page, quiet_ms=500)
            seen[tab.id], found = drawn_tick_problems(page)
            if tab.id == "design" and screen == "laptop":  # the 3D scene, where its ticks once collided
                page.locator(".plot-surface3d").first.scroll_into_view_if_needed()
                bh.wait_for_quiet(page, quiet_ms=500)
                found += scene_tick_problems(page)
            if found:
                problems[tab.id] = found
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
    # the labels were read (a reading that finds no label would pass vacuously)
    assert {"bode-mag", "bode-phase", "map-fig", "peaks-fig", "modes-fig"} <= set(seen["design"]), seen
    assert all(seen[t] for t in ("budget", "search", "damping")), seen
    assert problems == {}, problems


#: The search plot as drawn: its x range, frame, and each "n = k" label's box [CSS px in the canvas]
#: as the LabelSet's own view paints it (its background's corners, noted from the path it draws
#: on a canvas of its own, not the page's).
BAND_BOXES_JS = """() => {
  let fig = null, ls = null;
  for (const d of Bokeh.documents) { fig = fig || d.get_model_by_name('search-fig'); ls = ls || d.get_model_by_name('search-band-labels'); }
  const view = Bokeh.index.find_one(fig), fr = view.frame.bbox, lv = view.renderer_views.get(ls);
  const real = document.createElement('canvas').getContext('2d');
  let pts = [];
  const ctx = new Proxy(real, {
    get(t, k) { if (k === 'moveTo' || k === 'lineTo') return (x, y) => { pts.push([x, y]); };
                const v = t[k]; return typeof v === 'function' ? v.bind(t) : v; },
    set(t, k, v) { t[k] = v; return true; }});
  const boxes = [], orig = lv._paint_text;
  lv._paint_text = function (c, i, text, ...rest) {
    pts = []; orig.call(this, ctx, i, text, ...rest);
    const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
    boxes.push({text, left: Math.min(...xs), right: Math.max(...xs), top: Math.min(...ys), bottom: Math.max(...ys)});
  };
  try { lv._paint_data(ctx); } finally { delete lv._paint_text; }
  return {start: fig.x_range.start, end: fig.x_range.end, inner_width: fig.inner_width, inner_height: fig.inner_height,
          frame: {left: fr.left, right: fr.right, top: fr.top, bottom: fr.bottom}, boxes};
}"""


def _tick_value(text: str) -> float:
    """A tick label's number: '0.0001', '100', '1×10⁻⁵' (the page's number rule)."""
    text = text.replace("\u2212", "-")
    if "×10" in text:
        mantissa, exp = text.split("×10")
        exp = exp.translate(str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789"))
        return float(mantissa) * 10.0 ** int(exp)
    return float(text)


@pytest.mark.parametrize("screen", list(SCREENS))
def test_search_plot_with_an_extreme_gap_target(browser, dashboard_server, screen):
    """Gap noise with the smallest target the box takes (0.0001 pm; the designs reach 20-100 pm on
    VC-C): the x axis spans 6.6 decades, the designs fill its right tenth. Every decade shown has
    a labelled decade within one decade of it (on a wide screen every decade is labelled), no two
    labels overlap or are cut, the labels are the ones views/search.py's log_ticks chooses for
    this frame, and each "n = k" label lies inside the plot's frame, clear of the others. On
    main before this change the decades left of 1 pm had no labels, and at 390 px the labels
    overlapped and the n labels ran past the frame's right edge."""
    from stm_vis_app.views import search as search_view
    from tests.browser.test_floor_to_tip import open_tab as open_named_tab

    viewport, mobile = SCREENS[screen]
    with bh.dashboard_page(browser, f"{dashboard_server.url}?s_req=gap%20noise&s_gap=0.0001", viewport,
                           mobile=mobile) as (page, console):
        open_named_tab(page, "search")
        runs = ftt_status(page)["searchRuns"]
        page.locator(".btn-run-search button").first.click()
        wait_ftt(page, "Number(d.searchRuns) > arg && d.searchState === 'done'", runs, timeout_ms=120_000)
        page.evaluate(SCROLL_TO_JS, ["search-fig"])
        bh.wait_for_quiet(page, quiet_ms=500)
        canvas = canvases(page, ["search-fig"])["search-fig"]
        drawn = page.evaluate(BAND_BOXES_JS)
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.locator(".plot-search").first.screenshot(path=str(bh.ARTIFACTS_DIR / f"search-extreme-target-{screen}.png"),
                                                      animations="disabled", caret="hide", scale="css")
        assert console.errors() == [], console.errors()
    assert tick_label_problems(canvas, "search-fig") == []
    x_axis = next(a for a in canvas["axes"] if a["side"] == "below")
    values = [_tick_value(lb["text"]) for lb in x_axis["labels"]]
    lo, hi = math.log10(drawn["start"]), math.log10(drawn["end"])
    assert lo < -4 + 1e-9 and hi > 2, drawn  # the target's line and the designs are both in view
    labelled = [round(math.log10(v)) for v in values]
    shown = range(math.ceil(lo), math.floor(hi) + 1)
    assert all(min(abs(e - k) for k in labelled) <= 1 for e in shown), (labelled, list(shown))
    if viewport["width"] >= 1024:  # room for every decade's label
        assert labelled == list(shown), (labelled, list(shown))
    assert all(math.log10(v) == pytest.approx(e, abs=1e-9) for v, e in zip(values, labelled))  # decades only
    boxes, fr = drawn["boxes"], drawn["frame"]
    assert len(boxes) >= 4, boxes  # the 8 bands (n = 1…8) lie at different masses
    slack = 1.0  # px: sub-pixel text metrics and the 9pt line's rounding
    for b in boxes:
        assert fr["left"] - slack <= b["left"] and b["right"] <= fr["right"] + slack, (b, fr)
        assert fr["top"] - slack <= b["top"] and b["bottom"] <= fr["bottom"] + slack, (b, fr)
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            overlap = min(a["right"], b["right"]) - max(a["left"], b["left"]), min(a["bottom"], b["bottom"]) - max(a["top"], b["top"])
            assert not (overlap[0] > slack and overlap[1] > slack), (a, b)
    # the ticker's choice is log_ticks's for this range and frame (the Python twin the unit tests read)
    want = search_view.log_ticks(drawn["start"], drawn["end"], drawn["inner_width"])["ticks"]
    assert values == pytest.approx([v for v in want if lo - 1e-9 <= math.log10(v) <= hi + 1e-9], rel=1e-9)
