"""Each control changes the right curve or number, checked against an independent solve.

Every test starts from the 'viton' paper case (n = 6, M = 0.03 kg, K = 81 200 N/m,
C = 3.5 N·s/m, η = 0, 1 Hz – 10 kHz, target −120 dB, top stage only), see conftest.BASE_PRESET.
The design the page claims to show is read from the key numbers' design line; the curve it draws
(`bode-src-0`, top stage) must equal reference_model's dense solve of that design.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from stm_vis_testkit import browser as bh
from tests.browser import reference_model as ref

pytestmark = pytest.mark.browser

BASE = dict(n=6, M=0.03, K=81200.0, C=3.5, eta=0.0)


def shown_design(dash) -> dict:
    d = bh.design_line(dash.page)
    assert not d["per_stage"], d["text"]
    return d


def assert_top_curve_is(dash, design: dict, *, what: str) -> dict:
    """bode-src-0 equals the reference for ``design`` (a design_line dict); returns the source."""
    src = dash.source("bode-src-0")
    assert src is not None and len(src["f"]) > 100, "no top-stage curve in the Bode view"
    expected = ref.stage_db(ref.uniform(design["n"], design["M"], design["K"], design["C"], design["eta"]), src["f"])
    ref.assert_curve_matches(src["f"], src["db"], expected, what=what)
    return src


def test_base_design_is_drawn_correctly(dashboard):
    d = shown_design(dashboard)
    assert {k: d[k] for k in BASE} == BASE, d["text"]
    src = assert_top_curve_is(dashboard, d, what="viton preset, top stage")
    assert src["f"][0] == pytest.approx(1.0) and src["f"][-1] == pytest.approx(1e4)


@pytest.mark.parametrize(
    "css, key, field, check",
    [
        ("ctl-n", "ArrowRight", "n", lambda old, new: new == old + 1),
        ("ctl-mass", "ArrowRight", "M", lambda old, new: 10**0.004 < new / old < 10**0.02),
        ("ctl-k", "ArrowLeft", "K", lambda old, new: 10**-0.02 < new / old < 10**-0.004),
        ("ctl-c", "ArrowRight", "C", lambda old, new: 10**0.004 < new / old < 10**0.02),
        ("ctl-eta", "ArrowRight", "eta", lambda old, new: new == pytest.approx(0.01)),
    ],
    ids=["n", "M", "K", "C", "eta"],
)
def test_slider_changes_its_parameter_and_the_curve(dashboard, css, key, field, check):
    before = shown_design(dashboard)
    old_curve = dashboard.source("bode-src-0")["db"]
    dashboard.change(lambda: bh.press_slider(dashboard.page, css, key))
    after = shown_design(dashboard)
    assert check(before[field], after[field]), f"{field}: {before[field]} -> {after[field]} ({after['text']})"
    others = {k: after[k] for k in BASE if k != field}
    assert others == {k: before[k] for k in BASE if k != field}, f"{css} also changed other parameters: {after['text']}"
    src = assert_top_curve_is(dashboard, after, what=f"after moving {css}")
    assert not np.allclose(src["db"], old_curve), f"{css}: the curve did not change"


@pytest.mark.parametrize(
    "css, text, field, value",
    [
        ("ctl-n-entry", "2", "n", 2),
        ("ctl-mass-entry", "0.3", "M", 0.3),
        ("ctl-k-entry", "20000", "K", 2e4),
        ("ctl-c-entry", "0", "C", 0.0),  # undamped: only through the entry
        ("ctl-eta-entry", "0.3", "eta", 0.3),  # LIGO's viton stacks were modelled with Q ≈ 3.3, η ≈ 0.3
    ],
    ids=["n", "M", "K", "C=0", "eta"],
)
def test_entry_sets_exact_value_and_curve(dashboard, css, text, field, value):
    dashboard.change(lambda: bh.fill_entry(dashboard.page, css, text))
    after = shown_design(dashboard)
    assert after[field] == pytest.approx(value), after["text"]
    assert_top_curve_is(dashboard, after, what=f"after typing {text} into {css}")


def test_mass_lowers_the_first_resonance_as_one_over_sqrt_m(dashboard):
    # Uniform chain: every natural frequency scales as sqrt(K/M), so 9x M -> f1/3.
    f1 = bh.parse_hz(bh.key_numbers(dashboard.page)["first resonance"])
    dashboard.change(lambda: bh.fill_entry(dashboard.page, "ctl-mass-entry", "0.27"))
    f1_heavy = bh.parse_hz(bh.key_numbers(dashboard.page)["first resonance"])
    n, m, k = 6, 0.03, 81200.0
    exact = 2 * math.sqrt(k / m) * math.sin(math.pi / (2 * (2 * n + 1))) / (2 * math.pi)
    assert f1 == pytest.approx(exact, rel=5e-3)  # shown with 3 significant digits
    assert f1_heavy == pytest.approx(exact / math.sqrt(9), rel=5e-3)


def test_frequency_range_entries_and_slider_set_the_bode_grid(dashboard):
    page = dashboard.page
    dashboard.change(lambda: bh.press_slider(page, "ctl-freq", "ArrowLeft", handle=1))
    src = dashboard.source("bode-src-0")
    assert src["f"][0] == pytest.approx(1.0)
    assert 10 ** 3.97 < src["f"][-1] < 10 ** 3.996, src["f"][-1]
    assert float(bh.entry_value(page, "ctl-fmax-entry").replace(",", "")) == pytest.approx(src["f"][-1])
    dashboard.change(lambda: bh.fill_entry(page, "ctl-fmin-entry", "10"))
    dashboard.change(lambda: bh.fill_entry(page, "ctl-fmax-entry", "2000"))
    src = assert_top_curve_is(dashboard, shown_design(dashboard), what="10 Hz - 2 kHz")
    assert src["f"][0] == pytest.approx(10) and src["f"][-1] == pytest.approx(2000)
    x_range = page.evaluate(
        "() => { const r = Bokeh.documents[0].get_model_by_name('bode-x-range'); return [r.start, r.end]; }")
    assert x_range == pytest.approx([10, 2000])


def _isolation(dash, target):
    keys = bh.key_numbers(dash.page)
    label = f"isolation at {target:g} dB".replace("-", "−")  # the page writes a real minus sign
    assert label in keys, f"no key number {label!r}: {sorted(keys)}"
    return bh.parse_hz(keys[label])


def test_target_moves_the_isolation_frequency_and_line(dashboard):
    page = dashboard.page
    iso = {-120: _isolation(dashboard, -120)}
    dashboard.change(lambda: bh.press_slider(page, "ctl-target", "ArrowRight"))
    iso[-119] = _isolation(dashboard, -119)
    dashboard.change(lambda: bh.fill_entry(page, "ctl-target-entry", "-80"))
    iso[-80] = _isolation(dashboard, -80)
    src = dashboard.source("bode-src-0")
    db = ref.stage_db(ref.uniform(6, 0.03, 81200.0, 3.5), src["f"])
    for target, shown in iso.items():
        # 3 significant digits shown and a 400-per-decade grid (0.6 % steps).
        assert shown == pytest.approx(ref.isolation_frequency(src["f"], db, target), rel=1.2e-2), target
    assert iso[-80] < iso[-119] < iso[-120]
    span = page.evaluate(
        "() => Array.from(Bokeh.documents[0].all_models).filter((m) => m.type === 'Span' && m.dimension === 'width')"
        ".map((m) => m.location)")
    assert -80 in span, f"no horizontal target line at -80 dB: {span}"


def test_stage_selection_draws_intermediate_stages(dashboard):
    page = dashboard.page
    for label in ("stage 4", "stage 5"):
        def pick(label=label):
            page.locator(".ctl-stages .choices").first.click()
            page.locator(".ctl-stages .choices__list--dropdown .choices__item--choice", has_text=label).first.click()
        dashboard.change(pick)
    page.keyboard.press("Escape")
    chosen = page.locator(".ctl-stages .choices__list--multiple .choices__item").all_inner_texts()
    assert [t.split("Remove")[0].strip() for t in chosen] == ["stage 4", "stage 5"]
    f = dashboard.source("bode-src-0")["f"]
    x = ref.stage_responses([0.03] * 6, [81200.0] * 6, [3.5] * 6, [0.0] * 6, f)
    ref.assert_curve_matches(f, dashboard.source("bode-src-0")["db"], 20 * np.log10(np.abs(x[5])), what="top")
    stages = dashboard.source("bode-stages-src")
    assert [lab.split(" (")[0] for lab in stages["label"]] == ["stage 4", "stage 5"], stages["label"]
    for xs, db, stage in zip(stages["xs"], stages["db"], (3, 4)):
        assert xs == pytest.approx(f)
        ref.assert_curve_matches(f, db, 20 * np.log10(np.abs(x[stage])), what=f"stage {stage + 1}")
    assert len(dashboard.source("bode-src-1")["f"]) == 0, "a second single-line curve is drawn"


def test_compare_n_values_overlays_other_stacks(dashboard):
    page = dashboard.page
    dashboard.change(lambda: bh.fill_entry(page, "ctl-compare-n", "2, 6, 9"))
    dashboard.change(lambda: page.locator(".ctl-compare button", has_text="n values").first.click())
    f = dashboard.source("bode-src-0")["f"]
    # n = 6 is the current design (source 0); 2 and 9 follow in order.
    for i, n in ((1, 2), (2, 9)):
        ref.assert_curve_matches(f, dashboard.source(f"bode-src-{i}")["db"],
                                 ref.stage_db(ref.uniform(n, 0.03, 81200.0, 3.5), f), what=f"n = {n}")
    assert len(dashboard.source("bode-src-3")["f"]) == 0


def test_a_mouse_drag_draws_the_k_sweeps_coarse_and_the_release_refines_them(dashboard):
    # While the handle is held the map's ridge (and the surface, the peak trend) use a quarter of
    # their K points (150 -> 38); the release (value_throttled) brings the full grid back.
    page = dashboard.page
    full = len(dashboard.source("map-ridge-src")["k"])
    assert full > 38, full  # the viton case has a main peak at most of the 150 K values
    box = bh.slider_handle(page, "ctl-mass").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    seen_coarse = None
    try:
        for i in range(120):  # keep dragging (a step every 250 ms) until a coarse draw arrives
            page.mouse.move(x + (6 if i % 2 == 0 else -6) + 0.5 * i, y, steps=2)
            page.wait_for_timeout(250)
            st = dashboard.status()
            ridge = len(dashboard.source("map-ridge-src")["k"])
            if ridge <= 38 and st["map"] > 0:
                seen_coarse = (ridge, st["busy"])
                break
    finally:
        page.mouse.up()
    assert seen_coarse is not None, "no coarse map was drawn during the drag"
    assert seen_coarse[1] == "true", "a coarse draw must not count as every view drawn"
    for _ in range(600):  # the release's refinement: every view drawn in full (at most 30 s)
        if dashboard.status()["busy"] == "false":
            break
        page.wait_for_timeout(50)
    assert dashboard.status()["busy"] == "false", dashboard.status()
    assert len(dashboard.source("map-ridge-src")["k"]) > 38  # refined on release
    fig = dashboard.plotly()
    assert len(fig["data"][0]["x"]) == 150  # the surface at its full K grid again
    d = shown_design(dashboard)
    assert_top_curve_is(dashboard, d, what="after a mouse drag of M")
