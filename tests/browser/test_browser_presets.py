"""Choosing a paper case sets every control; the per-stage table edits one stage.

The expected values are the paper's own numbers (Oliva et al. 1992, captions of Figs. 2, 4, 6 and
Sec. II), not the app's preset table: Fig. 2 "M = 0.03 kg, K = 80,000 [8.1 × 10⁴ in the text] N/m,
C = 5 Ns/m", 4, 6 and 8 stages; Fig. 4(b) six stages as Fig. 2 but C = 10 Ns/m, K from 1 to 10⁵ N/m,
f from 1 to 10³ Hz; Fig. 6 five 0.026 kg masses and a 0.636 kg top, K = 81 200 N/m, C = 3.5 Ns/m,
the fourth and fifth stages shown too.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from stm_vis_testkit import browser as bh
from tests.browser import reference_model as ref

pytestmark = pytest.mark.browser


def controls(page) -> dict:
    """What every control shows, read from the DOM."""
    def num(css):
        text = bh.entry_value(page, css).replace(",", "")
        try:
            return float(text) if text.strip() else None
        except ValueError:  # a greyed box in per-stage mode says 'per stage' where the stages differ
            return text

    def handles(css):
        return bh.slider_values(page, css)

    def active(css):
        return page.locator(f".{css} .bk-btn.bk-active").first.inner_text().strip()

    chosen = page.locator(".ctl-stages .choices__list--multiple .choices__item")
    return {
        "preset": bh.current_preset(page),
        "n": num("ctl-n-entry"), "n_slider": handles("ctl-n")[0],
        "M": num("ctl-mass-entry"), "M_slider": handles("ctl-mass")[0],
        "K": num("ctl-k-entry"), "K_slider": handles("ctl-k")[0],
        "C": num("ctl-c-entry"), "C_slider": handles("ctl-c")[0],
        "eta": num("ctl-eta-entry"), "eta_slider": handles("ctl-eta")[0],
        "fmin": num("ctl-fmin-entry"), "fmax": num("ctl-fmax-entry"), "f_slider": handles("ctl-freq"),
        "target": num("ctl-target-entry"), "target_slider": handles("ctl-target")[0],
        "mode": active("ctl-mode"), "compare": active("ctl-compare"),
        "compare_n": bh.entry_value(page, "ctl-compare-n"),
        "stages": sorted(int(re.match(r"\s*stage (\d+)", t).group(1)) for t in chosen.all_inner_texts() if t.strip()),
        "kmin": num("ctl-kmin-entry"), "kmax": num("ctl-kmax-entry"),
    }


def table(page) -> dict:
    """Columns of the per-stage table as floats (only when it is shown)."""
    rows = page.locator(".table-stages .tabulator-row")
    out: dict = {}
    for i in range(rows.count()):
        for cell in rows.nth(i).locator(".tabulator-cell").all():
            field, text = cell.get_attribute("tabulator-field"), cell.inner_text().strip()
            if field and text:
                out.setdefault(field, []).append(float(text))
    return out


def scramble(dash, *what: str) -> None:
    """Move controls away from any preset so that choosing one has to set them back.

    Values differ between tests: typing again a value typed before a preset is the subject of
    its own test (test_entry_accepts_a_value_typed_before_a_preset)."""
    page = dash.page
    values = {"n": ("ctl-n-entry", "3"), "n2": ("ctl-n-entry", "5"), "target": ("ctl-target-entry", "-90"),
              "target2": ("ctl-target-entry", "-91"), "fmin": ("ctl-fmin-entry", "20"),
              "fmin2": ("ctl-fmin-entry", "21"), "eta": ("ctl-eta-entry", "0.25"), "eta2": ("ctl-eta-entry", "0.26")}
    for key in what:
        css, text = values[key]
        dash.change(lambda css=css, text=text: bh.fill_entry(page, css, text))


def assert_uniform_controls(c, *, n, M, K, C, eta=0.0):
    assert c["n"] == n and c["n_slider"] == pytest.approx(n), c
    assert c["mode"] == "uniform"
    for name, v in (("M", M), ("K", K), ("C", C)):
        assert c[name] == pytest.approx(v, rel=1e-6), (name, c)
        assert c[f"{name}_slider"] == pytest.approx(math.log10(v), abs=0.006), (name, c)
    assert c["eta"] == pytest.approx(eta) and c["eta_slider"] == pytest.approx(eta)


def assert_view_controls(c, *, fmin, fmax, target=-120.0):
    assert (c["fmin"], c["fmax"]) == (pytest.approx(fmin), pytest.approx(fmax)), c
    assert c["f_slider"] == pytest.approx([math.log10(fmin), math.log10(fmax)], abs=0.006), c
    # −120 dB: 1e-6 m floor motion to 1e-12 m at the junction (Sec. III).
    assert c["target"] == pytest.approx(target) and c["target_slider"] == pytest.approx(target), c


def test_fig2_preset_sets_every_control(dashboard):
    scramble(dashboard, "n", "target")
    dashboard.change(lambda: bh.choose_preset(dashboard.page, "fig2"))
    c = controls(dashboard.page)
    assert c["preset"] == "fig2"
    assert c["n"] in (4, 6, 8), c  # Fig. 2 shows 4, 6 and 8 stages; the design is one of them
    assert_uniform_controls(c, n=c["n"], M=0.03, K=8.1e4, C=5.0)
    assert_view_controls(c, fmin=1, fmax=1e4)
    assert c["compare"] == "n values" and [int(x) for x in c["compare_n"].split(",")] == [4, 6, 8], c
    assert c["stages"] == []
    # The Bode view overlays the three stacks of Fig. 2.
    f = dashboard.source("bode-src-0")["f"]
    drawn = [dashboard.source(f"bode-src-{i}")["db"] for i in range(3)]
    for n in (4, 6, 8):
        expected = ref.stage_db(ref.uniform(n, 0.03, 8.1e4, 5.0), f)
        ok = expected > ref.DEEPEST_RELIABLE_DB
        assert any(np.max(np.abs(np.asarray(d)[ok] - expected[ok])) < 0.02 for d in drawn if len(d) == len(f)), \
            f"no drawn curve is the {n}-stage stack of Fig. 2"


def test_fig4b_preset_sets_every_control(dashboard):
    scramble(dashboard, "fmin", "eta")
    dashboard.change(lambda: bh.choose_preset(dashboard.page, "fig4b"))
    c = controls(dashboard.page)
    assert c["preset"] == "fig4b"
    assert_uniform_controls(c, n=6, M=0.03, K=8.1e4, C=10.0)
    assert_view_controls(c, fmin=1, fmax=1e3)
    assert (c["kmin"], c["kmax"]) == (pytest.approx(1.0), pytest.approx(1e5)), c
    assert c["compare"] == "off" and c["stages"] == []
    fig = dashboard.plotly()
    k, f, _ = bh.surface_grid(fig)
    assert k[0] == pytest.approx(1.0) and k[-1] == pytest.approx(1e5) and f[-1] == pytest.approx(1e3)


def test_fig6_preset_sets_every_control_and_the_table(dashboard):
    scramble(dashboard, "n2", "target2", "fmin2", "eta2")
    dashboard.change(lambda: bh.choose_preset(dashboard.page, "fig6"))
    page = dashboard.page
    c = controls(page)
    assert c["preset"] == "fig6" and c["n"] == 6 and c["n_slider"] == pytest.approx(6)
    assert c["mode"] == "per stage"
    assert c["M"] == "per stage" and c["K"] == 81200 and c["C"] == 3.5  # the greyed boxes say what the table holds
    assert_view_controls(c, fmin=1, fmax=1e4)
    assert c["stages"] == [4, 5], c  # "Responses of the fourth and fifth stages are also shown"
    assert c["compare"] == "off"
    t = table(page)
    assert t["M [kg]"] == pytest.approx([0.026] * 5 + [0.636])
    assert t["K [N/m]"] == pytest.approx([81200.0] * 6)
    assert t["C [N·s/m]"] == pytest.approx([3.5] * 6)
    assert t["eta"] == pytest.approx([0.0] * 6)
    f = dashboard.source("bode-src-0")["f"]
    x = ref.stage_responses([0.026] * 5 + [0.636], [81200.0] * 6, [3.5] * 6, [0.0] * 6, f)
    ref.assert_curve_matches(f, dashboard.source("bode-src-0")["db"], 20 * np.log10(np.abs(x[5])), what="Fig. 6 top")
    stages = dashboard.source("bode-stages-src")
    assert [lab.split(" (")[0] for lab in stages["label"]] == ["stage 4", "stage 5"], stages["label"]
    for db, stage in zip(stages["db"], (3, 4)):
        ref.assert_curve_matches(f, db, 20 * np.log10(np.abs(x[stage])), what=f"Fig. 6 stage {stage + 1}")


def test_the_other_presets_can_be_chosen(dashboard):
    # fig2, fig4b, fig6 are checked control by control above and viton is every test's start.
    for case_id in ("fig3", "fig4a", "fig4c", "fig5"):
        dashboard.change(lambda case_id=case_id: bh.choose_preset(dashboard.page, case_id))
        assert bh.current_preset(dashboard.page) == case_id
        assert bh.design_line(dashboard.page)["preset"] == case_id
        assert bh.error_text(dashboard.page) is None


def test_per_stage_table_edit_changes_one_stage(dashboard):
    page = dashboard.page
    dashboard.change(lambda: page.locator(".ctl-mode .bk-btn", has_text="per stage").first.click())
    t = table(page)
    assert t["K [N/m]"] == pytest.approx([81200.0] * 6), "per-stage mode should start from the uniform design"

    def edit():
        cell = page.locator(".table-stages .tabulator-row").nth(1).locator('.tabulator-cell[tabulator-field="K [N/m]"]')
        cell.click()
        box = cell.locator("input")
        box.fill("40000")
        box.press("Enter")

    dashboard.change(edit)
    t = table(page)
    assert t["K [N/m]"] == pytest.approx([81200.0, 40000.0] + [81200.0] * 4)
    d = bh.design_line(page)
    assert d["per_stage"], d["text"]
    f = dashboard.source("bode-src-0")["f"]
    expected = ref.stage_db({"masses": [0.03] * 6, "stiffnesses": [81200.0, 4e4] + [81200.0] * 4,
                             "dampings": [3.5] * 6, "loss_factors": [0.0] * 6}, f)
    ref.assert_curve_matches(f, dashboard.source("bode-src-0")["db"], expected, what="K2 = 40000 N/m")


def test_entry_accepts_a_value_typed_before_a_preset(dashboard):
    # A user types n = 9, picks a paper case (n becomes 6), then types 9 again: it must apply.
    page = dashboard.page
    dashboard.change(lambda: bh.fill_entry(page, "ctl-n-entry", "9"))
    dashboard.change(lambda: bh.choose_preset(page, "fig4a"))
    assert bh.entry_value(page, "ctl-n-entry") == "6"
    dashboard.change(lambda: bh.fill_entry(page, "ctl-n-entry", "9"), timeout_ms=10_000)
    assert bh.design_line(page)["n"] == 9
