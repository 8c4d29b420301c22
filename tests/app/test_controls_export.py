"""Widgets submit to the state and mirror it; exports parse back to what is drawn; sessions clean up."""

import csv
import gc
import subprocess
import sys
import weakref
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app.page import Page
from stm_vis_app.views import export
from stm_vis_app.views.controls import preset_options

REPO = Path(__file__).resolve().parents[2]


def controls(page):
    return page.views["controls"]


def test_log_slider_steps_set_the_value(page):
    c, d, v = controls(page), page.state.design, page.state.view
    c.k.value = 3.0  # a slider step (a drag is a stream of these; each one is a change)
    assert d.stiffness == pytest.approx(1e3, rel=1e-12)  # 10**3.0: float rounding only
    assert c.k_entry.value == "1000"  # the entry shows the exact value as text
    c.freq.value = (0.0, 2.0)
    assert v.freq_range == pytest.approx((1.0, 100.0), rel=1e-12)  # 10**0, 10**2: float rounding only
    assert float(c.fmin_entry.value) == pytest.approx(1.0, rel=1e-12)  # same value mirrored back


def test_a_drag_is_not_echoed_back_to_the_slider(page):
    c = controls(page)
    c.mass.value = -1.2345  # 10**x rounded to the label's 3 digits: within half a step of the handle
    assert page.state.design.mass == 0.0583  # 10**-1.2345 = 0.0582774; the label reads 0.0583
    assert c.mass.value == -1.2345  # untouched: nothing is sent back to a handle being dragged


@pytest.mark.parametrize("exponent, value", [(-0.3, 0.501), (0.3, 2.0), (4.91, 81300.0), (-2.0, 0.01), (3.0, 1000.0)])
def test_log_sliders_give_the_value_their_label_shows(page, exponent, value):
    c, d = controls(page), page.state.design
    c.k.value = min(max(exponent, c.k.start), c.k.end)
    if c.k.start <= exponent <= c.k.end:
        assert d.stiffness == value
    c.c.value = min(max(exponent, c.c.start), c.c.end)
    if c.c.start <= exponent <= c.c.end:
        assert d.damping == value


def test_dragging_one_end_of_the_frequency_range_keeps_the_other_exact(page):
    c, v = controls(page), page.state.view
    c.fmin_entry.value = "0.5"  # log10(0.5) = -0.30103: not a slider step
    assert v.freq_range[0] == 0.5
    lo_pos = c.freq.value[0]
    c.freq.value = (lo_pos, 3.3)  # drag f max only
    assert v.freq_range == (0.5, 2000.0)  # 10**3.3 = 1995.26 reads 2.00e3 on the label
    c.freq.value = (-0.1, 3.3)  # now drag f min
    assert v.freq_range == (0.794, 2000.0)


def test_entries_give_exact_values_including_zero_damping(page):
    c, d = controls(page), page.state.design
    c.c_entry.value = "0"
    assert d.damping == 0.0
    assert c.c.value == c.c.start  # log slider parks at its left end
    c.n_entry.value = "12"
    assert d.n == 12 and c.n.value == 12


@pytest.mark.parametrize("widget, bad, words", [
    ("k_entry", "", "K (stiffness) cannot be empty"), ("k_entry", "-3", "K (stiffness) cannot be -3:"),
    ("n_entry", "99", "an integer from 1 to"), ("n_entry", "2.5", "n (number of stages) cannot be 2.5:"),
    ("mass_entry", "0", "a number from 0.0001 to 1,000 kg"), ("mass_entry", "abc", "M (mass per stage) cannot be 'abc'"),
    ("fmin_entry", "1e5", "frequency range"), ("target_entry", "20", "target"), ("compare_n", "4, x", "'x'"),
    ("k_entry", "9" * 5000, "a text of 5000 characters"),
])
def test_a_refused_entry_keeps_what_was_typed_until_it_is_corrected(page, widget, bad, words):
    w = getattr(controls(page), widget)
    good = w.value
    revision = page.scheduler.revision
    w.value = bad
    msg = page.messages.error_text
    assert page.messages.error.visible and words in msg and "The plots keep the last valid design." in msg, msg
    assert len(msg) < 400  # a 5000-character entry is never quoted whole
    assert w.value == bad and "entry-refused" in w.css_classes  # the box shows what the message is about
    assert page.scheduler.revision == revision
    w.value = good  # typing the old value again answers the refusal, although nothing changes
    assert not page.messages.error.visible and "entry-refused" not in w.css_classes
    assert page.scheduler.revision == revision


def test_choosing_a_preset_sets_every_widget(page):
    options = preset_options()
    label = {v: k for k, v in options.items()}["fig6"]
    c = controls(page)
    assert c.preset.options[label] == "fig6"
    c.preset.value = "fig6"
    assert c.n.value == 6 and c.mode.value == "per stage" and c.table.visible
    assert c.table.value["M [kg]"].tolist() == [0.026] * 5 + [0.636]
    assert c.stages.value == [4, 5]
    assert c.k_entry.disabled and c.k.disabled  # per-stage: the table is the source
    c.preset.value = "fig2"
    assert c.compare.value == "n values" and c.compare_n.value == "4, 6, 8" and not c.table.visible
    assert c.k_entry.value == "81000" and c.c_entry.value == "5" and c.n_entry.value == "4"


def test_table_edits_validate_and_revert(page):
    c, d = controls(page), page.state.design
    c.mode.value = "per stage"
    c._on_cell(SimpleNamespace(row=5, column="M [kg]", value=0.5))
    assert d.stack.masses[-1] == 0.5
    for bad in (float("nan"), None, "abc", -1.0):
        c.table.value.loc[1, "K [N/m]"] = -99.0  # what the browser already shows
        c._on_cell(SimpleNamespace(row=1, column="K [N/m]", value=bad))
        assert "K of stage 2" in d.error
        assert c.table.value.loc[1, "K [N/m]"] == 8.1e4  # reverted to the last good value


@pytest.mark.parametrize("typed", ["", "abc", "-1"])
def test_an_emptied_or_text_cell_reaches_the_validation(page, typed):
    # Panel writes the browser's edit into the DataFrame before on_edit runs; with float
    # columns pandas refuses '' and the user would get no message at all.
    c, d = controls(page), page.state.design
    c.mode.value = "per stage"
    table = c.table
    column = table.value["K [N/m]"].to_numpy().copy()
    column[2] = typed
    table._update_column("K [N/m]", column)  # what Panel does with the edit
    c._on_cell(SimpleNamespace(row=2, column="K [N/m]", value=typed))
    assert d.error.startswith("K of stage 3 cannot be ")
    assert table.value.loc[2, "K [N/m]"] == 8.1e4
    assert d.stack.stiffnesses[2] == 8.1e4


def test_pin_button_switches_to_pinned_compare(page):
    c = controls(page)
    c.pin.clicks += 1
    assert page.state.view.compare == "pinned" and len(page.state.pins.pinned) == 1
    assert not c.clear_pins.disabled
    c.clear_pins.clicks += 1
    assert page.state.pins.pinned == [] and c.clear_pins.disabled


def test_every_stage_and_top_only_buttons(page):
    page.state.design.submit(n=5)
    c = controls(page)
    c.all_stages.clicks += 1
    assert page.state.view.stages == [1, 2, 3, 4]
    assert page.views["bode"].stage_src.data["label"] == ["stage 1", "stage 2", "stage 3", "stage 4"]
    c.top_only.clicks += 1
    assert page.state.view.stages == [] and page.views["bode"].stage_src.data["label"] == []


def _read_csv(text):
    lines = [ln for ln in text.splitlines() if not ln.startswith("#")]
    return list(csv.reader(lines))


def test_curves_csv_holds_every_drawn_curve(page):
    page.state.apply_preset("fig2")
    rows = _read_csv(export.curves_csv(page.state))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    curves = page.views["bode"].drawn_curves
    assert header[0] == "f [Hz]" and len(header) == 1 + 2 * len(curves)
    assert header[1] == f"{curves[0].label} [dB]"
    # CSV keeps 10 significant digits: relative 1e-9 of the value (full precision, not the float32 sent).
    np.testing.assert_allclose(body[:, 0], curves[0].freq_hz, rtol=1e-9)
    np.testing.assert_allclose(body[:, 1], vc.transmissibility_db(page.state.design.stack, curves[0].freq_hz), rtol=1e-9)


def test_surface_csv_is_the_matrix(page):
    rows = _read_csv(export.surface_csv(page.state))
    f = np.array(rows[0][1:], dtype=float)
    k = np.array([r[0] for r in rows[1:]], dtype=float)
    z = np.array([r[1:] for r in rows[1:]], dtype=float)
    assert z.shape == (150, 300)
    # CSV keeps 10 significant digits (relative 1e-9). Compare at the exact grids: recomputing at
    # the rounded ones would move a sharp resonance by more than the rounding.
    k_exact, f_exact = np.logspace(0, 5, 150), np.logspace(0, 4, 300)
    np.testing.assert_allclose(k, k_exact, rtol=1e-9)
    np.testing.assert_allclose(f, f_exact, rtol=1e-9)
    np.testing.assert_allclose(z, vc.surface_db(page.state.design.stack, k_exact, f_exact), rtol=1e-9, atol=1e-9)


def test_design_json_download_and_upload_round_trip(page):
    page.state.apply_preset("fig6")
    page.state.view.submit(target_db=-110.0)
    page.state.floor.submit(criterion="VC-E")
    text = page.export.design.callback().getvalue()
    other = Page()
    try:
        other.export.upload.filename = "my design.json"
        other.export.upload.value = text.encode("utf-8")
        assert other.state.design.stack == page.state.design.stack and other.state.view.target_db == -110.0
        assert other.state.floor.criterion == "VC-E"
        assert other.views["bode"].sources[0].data["db"].tolist() == page.views["bode"].sources[0].data["db"].tolist()
        other.export.upload.filename = "<b>evil</b>.json"
        other.export.upload.value = b"{broken"
        assert "File '<b>evil</b>.json' is not valid UTF-8 JSON" in other.state.design.error
        assert "<b>" not in other.messages.error.object  # shown as text (escaped)
    finally:
        other.close()


def test_closed_sessions_are_released():
    # holoviz/panel#8580: watchers and callbacks that are bound methods keep a page alive; close()
    # must drop them.
    p = Page()
    ref = weakref.ref(p)
    p.state.design.submit(n=3)
    p.open_tab("budget")
    p.close()
    del p
    gc.collect()
    assert ref() is None


def test_main_builds_a_page_outside_the_server():
    code = "import runpy; runpy.run_path('app/main.py', run_name='__main__')"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]


def test_every_paper_case_has_a_short_preset_name_and_its_description_below():
    from stm_vis_app.views.controls import PRESET_LABELS, preset_description

    options = preset_options()
    assert set(options.values()) == {"custom", *vc.PAPER_CASES}
    assert set(PRESET_LABELS) == set(vc.PAPER_CASES)  # a new case needs a short name
    # 34 characters of 14 px system-ui fit the sidebar's select (the browser test measures it).
    assert max(len(label) for label in options) <= 34
    for cid, case in vc.PAPER_CASES.items():
        assert case.figure in preset_description(cid) and case.title in preset_description(cid)


def test_the_preset_description_follows_the_preset(page):
    c = controls(page)
    assert not c.preset_about.visible
    c.preset.value = "fig6"
    assert c.preset_about.visible and "five 0.026 kg plates under a 0.636 kg top mass" in c.preset_about.object
    page.state.design.submit(damping=2.0)  # the design is no longer the paper's
    assert not c.preset_about.visible
