"""Widgets submit to the state and mirror it; exports parse back to what is drawn; sessions clean up."""

import csv
import gc
import io
import json
import subprocess
import sys
import weakref
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import param
import pytest

import vis_core as vc
from app.dashboard import Dashboard
from app.theme import use_offline_fonts
from app.views import export
from app.views.controls import preset_options

REPO = Path(__file__).resolve().parents[2]


def release(slider, value):
    """What the browser sends when a slider is released."""
    with param.edit_constant(slider):
        slider.value = value
        slider.value_throttled = value


def test_log_slider_release_sets_the_value(dash):
    release(dash.controls.k, 3.0)
    assert dash.state.stiffness == pytest.approx(1e3, rel=1e-12)  # 10**3.0: float rounding only
    assert dash.controls.k_entry.value == dash.state.stiffness
    release(dash.controls.freq, (0.0, 2.0))
    assert dash.state.freq_range == pytest.approx((1.0, 100.0), rel=1e-12)  # 10**0, 10**2: float rounding only
    assert dash.controls.fmin_entry.value == pytest.approx(1.0, rel=1e-12)  # same value mirrored back


def test_dragging_without_release_changes_nothing(dash):
    dash.controls.k.value = 2.0  # value moves while dragging; value_throttled only on release
    assert dash.state.stiffness == 8.1e4 and dash.state.revision == 0


def test_entries_give_exact_values_including_zero_damping(dash):
    dash.controls.c_entry.value = 0.0
    assert dash.state.damping == 0.0
    assert dash.controls.c.value == dash.controls.c.start  # log slider parks at its left end
    dash.controls.n_entry.value = 12
    assert dash.state.n == 12 and dash.controls.n.value == 12


@pytest.mark.parametrize("widget, bad", [("k_entry", None), ("k_entry", -3.0), ("n_entry", 99), ("mass_entry", 0.0),
                                         ("fmin_entry", 1e5), ("target_entry", 20.0), ("compare_n", "4, x")])
def test_a_refused_entry_reverts_to_the_last_good_value(dash, widget, bad):
    w = getattr(dash.controls, widget)
    good = w.value
    w.value = bad
    assert dash.state.error and dash.messages.error.visible
    assert w.value == good
    assert dash.state.revision == 0


def test_choosing_a_preset_sets_every_widget(dash):
    options = preset_options()
    label = {v: k for k, v in options.items()}["fig6"]
    assert dash.controls.preset.options[label] == "fig6"
    dash.controls.preset.value = "fig6"
    c = dash.controls
    assert c.n.value == 6 and c.mode.value == "per stage" and c.table.visible
    assert c.table.value["M [kg]"].tolist() == [0.026] * 5 + [0.636]
    assert c.stages.value == [4, 5]
    assert c.k_entry.disabled and c.k.disabled  # per-stage: the table is the source
    c.preset.value = "fig2"
    assert c.compare.value == "n values" and c.compare_n.value == "4, 6, 8" and not c.table.visible
    assert c.k_entry.value == 8.1e4 and c.c_entry.value == 5.0 and c.n_entry.value == 4


def test_table_edits_validate_and_revert(dash):
    dash.controls.mode.value = "per stage"
    dash.controls._on_cell(SimpleNamespace(row=5, column="M [kg]", value=0.5))
    assert dash.state.stack.masses[-1] == 0.5
    assert dash.bode.sources[0].data["db"] is not None
    for bad in (float("nan"), None, "abc", -1.0):
        dash.controls.table.value.loc[1, "K [N/m]"] = -99.0  # what the browser already shows
        dash.controls._on_cell(SimpleNamespace(row=1, column="K [N/m]", value=bad))
        assert "K of stage 2" in dash.state.error
        assert dash.controls.table.value.loc[1, "K [N/m]"] == 8.1e4  # reverted to the last good value


def test_pin_button_switches_to_pinned_compare(dash):
    dash.controls.pin.clicks += 1
    assert dash.state.compare == "pinned" and len(dash.state.pinned) == 1
    dash.controls.clear_pins.clicks += 1
    assert dash.state.pinned == []


def _read_csv(text):
    lines = [ln for ln in text.splitlines() if not ln.startswith("#")]
    return list(csv.reader(lines))


def test_curves_csv_holds_every_drawn_curve(dash):
    dash.state.apply_preset("fig2")
    rows = _read_csv(export.curves_csv(dash.state))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    curves = dash.bode.drawn_curves
    assert header[0] == "f [Hz]" and len(header) == 1 + 2 * len(curves)
    assert header[1] == f"{curves[0].label} [dB]"
    # CSV keeps 10 significant digits: relative 1e-9 of the value.
    np.testing.assert_allclose(body[:, 0], curves[0].freq_hz, rtol=1e-9)
    np.testing.assert_allclose(body[:, 1], vc.transmissibility_db(dash.state.stack, curves[0].freq_hz), rtol=1e-9)


def test_surface_csv_is_the_matrix(dash):
    rows = _read_csv(export.surface_csv(dash.state))
    f = np.array(rows[0][1:], dtype=float)
    k = np.array([r[0] for r in rows[1:]], dtype=float)
    z = np.array([r[1:] for r in rows[1:]], dtype=float)
    assert z.shape == (150, 300)
    # CSV keeps 10 significant digits (relative 1e-9). Compare at the exact grids: recomputing
    # at the rounded ones would move a sharp resonance by more than the rounding.
    k_exact, f_exact = dash.state.k_grid(), dash.state.surface_freq_grid()
    np.testing.assert_allclose(k, k_exact, rtol=1e-9)
    np.testing.assert_allclose(f, f_exact, rtol=1e-9)
    np.testing.assert_allclose(z, vc.surface_db(dash.state.stack, k_exact, f_exact), rtol=1e-9, atol=1e-9)


def test_design_json_download_and_upload_round_trip(dash):
    dash.state.apply_preset("fig6")
    dash.state.submit(target_db=-110.0)
    text = dash.export.design.callback().getvalue()
    other = Dashboard()
    try:
        other.export.upload.filename = "my design.json"
        other.export.upload.value = text.encode("utf-8")
        assert other.state.stack == dash.state.stack and other.state.target_db == -110.0
        assert other.bode.sources[0].data["db"].tolist() == dash.bode.sources[0].data["db"].tolist()
        other.export.upload.filename = "<b>evil</b>.json"
        other.export.upload.value = b"{broken"
        assert "File '<b>evil</b>.json' is not valid UTF-8 JSON" in other.state.error
        assert "<b>" not in other.messages.error.object  # shown as text (escaped Markdown)
    finally:
        other.cleanup()


def test_closed_sessions_are_released(dash):
    # panel #8580: watchers that are bound methods keep a page alive; cleanup() must drop them.
    d = Dashboard()
    ref = weakref.ref(d)
    d.state.submit(n=3)
    d.cleanup()
    del d
    gc.collect()
    assert ref() is None


def test_template_loads_nothing_from_the_internet(dash):
    use_offline_fonts()
    tmpl = dash.template()
    resources = tmpl.resolve_resources(cdn=False)
    urls = []
    for kind in ("css", "js", "js_modules"):
        entry = resources.get(kind) or {}
        urls += list(entry.values()) if isinstance(entry, dict) else list(entry)
    assert urls
    external = [u for u in urls if isinstance(u, str) and (u.startswith(("http:", "https:", "//")))]
    assert external == []


def test_main_builds_a_page_outside_the_server():
    code = "import runpy; runpy.run_path('app/main.py', run_name='__main__')"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]


def test_app_is_imported_from_the_repository_not_site_packages():
    import app

    assert Path(app.__file__).resolve().parent == REPO / "app"


@pytest.mark.parametrize("typed", ["", "abc", "-1"])
def test_an_emptied_or_text_cell_reaches_the_validation(dash, typed):
    # Panel writes the browser's edit into the DataFrame before on_edit runs; with float
    # columns pandas refuses '' and the user would get no message at all.
    dash.controls.mode.value = "per stage"
    table = dash.controls.table
    column = table.value["K [N/m]"].to_numpy().copy()
    column[2] = typed
    table._update_column("K [N/m]", column)  # what Panel does with the edit
    dash.controls._on_cell(SimpleNamespace(row=2, column="K [N/m]", value=typed))
    assert dash.state.error.startswith("K of stage 3 = ")
    assert table.value.loc[2, "K [N/m]"] == 8.1e4
    assert dash.state.stack.stiffnesses[2] == 8.1e4


def test_every_stage_and_top_only_buttons(dash):
    dash.state.submit(n=5)
    dash.controls.all_stages.clicks += 1
    assert dash.state.stages == [1, 2, 3, 4]
    assert dash.bode.stage_src.data["label"] == ["stage 1", "stage 2", "stage 3", "stage 4"]
    dash.controls.top_only.clicks += 1
    assert dash.state.stages == [] and dash.bode.stage_src.data["label"] == []


def test_server_moves_reach_the_browser_throttled_value(dash):
    # Panel never sends value_throttled to the browser; after a preset the browser kept the
    # value typed before it, and typing that value again was silently lost (browser test
    # test_entry_accepts_a_value_typed_before_a_preset). The controls now push it.
    import panel as pn
    from bokeh.document import Document

    doc = Document()
    doc.add_root(dash.controls.panel().get_root(doc))
    n_model = next(iter(dash.controls.n_entry._models.values()))[0]
    k_model = next(iter(dash.controls.k._models.values()))[0]
    with pn.config.set(throttled=True):  # as app/main.py serves it
        n_model.set_from_json("value_throttled", 9)  # what the browser sends on Enter
        k_model.set_from_json("value_throttled", 3.0)  # a slider release
        assert dash.state.n == 9 and dash.state.stiffness == pytest.approx(1e3, rel=1e-12)  # 10**3.0
        dash.controls.preset.value = "fig4a"
    assert dash.state.n == 6
    assert n_model.value == 6 and n_model.value_throttled == 6
    assert k_model.value_throttled == pytest.approx(np.log10(8.1e4), abs=1e-9)  # slider over log10 K
    assert dash.state.preset == "fig4a"  # pushing the value was not taken for user input


class _RecordingDoc:
    """Stands in for a served Document: records how Panel schedules a browser change."""

    session_context = True  # Panel's server path

    def __init__(self):
        self.scheduled = []

    def add_timeout_callback(self, callback, timeout_ms):
        self.scheduled.append(("after", timeout_ms))

    def add_next_tick_callback(self, callback):
        self.scheduled.append(("next tick", 0))


@pytest.mark.parametrize("widget, attr", [("mass", "value_throttled"), ("k_entry", "value"), ("preset", "value")])
def test_committed_inputs_skip_panels_50_ms_debounce(dash, widget, attr):
    # Panel delays each browser change by Syncable._debounce (50 ms); the sidebar widgets set it
    # to 0 (controls.process_at_once). This drives Panel's own entry point for a browser change,
    # so it fails if Panel drops or renames the mechanism.
    from panel.reactive import Syncable

    w = getattr(dash.controls, widget)
    assert Syncable._debounce > 0  # what the override is for
    doc = _RecordingDoc()
    w._events.clear()
    try:
        w._server_change(doc, "ref", None, attr, None, w.value)
    finally:
        w._events.clear()
    # a document timeout callback (run with the document lock, as before), due at once
    assert doc.scheduled == [("after", 0)]
