"""Odd cases a person meets in the browser, without one: an empty file in every upload (Panel gives
an empty file's content as None, the value of "no file"), a file too large (its size written
as people write it), the measured fit's loss factor written η. Expected sentences are written
out by hand."""

from __future__ import annotations

import numpy as np
import panel as pn
import pytest

import vis_core as vc
from stm_vis_app import limits, persistence
from stm_vis_app.page import Page


def choose_file(widget, data: bytes, name: str) -> None:
    """What a browser's file choice does to a served FileInput: Panel's own conversion of the
    browser's base64 text, then the widget's parameters set together."""
    import base64

    widget.param.update(**widget._process_property_change(
        {"value": base64.b64encode(data).decode(), "filename": name, "mime_type": "text/csv"}))


def test_canary_panel_gives_an_empty_files_content_as_none():
    # stm_vis_app.bindings.watch_upload relies on it: if Panel one day gives b"", the value
    # watcher hears the empty file itself and the file-name branch is no longer needed
    out = pn.widgets.FileInput()._process_property_change({"value": "", "filename": "empty.csv"})
    assert out["value"] is None and out["filename"] == "empty.csv"


@pytest.fixture
def page():
    p = Page()
    yield p
    p.close()


@pytest.mark.parametrize(("tab", "view", "widget", "part", "words"), [
    ("measured", "measured", "csv_upload", "measured", "could not be used as a transmissibility csv: the file is empty"),
    ("measured", "measured", "uff_upload", "measured", "empty"),
    ("budget", "budget-inputs", "upload", "floor", "empty"),
    ("rubber", "rubber", "load_upload", "rubber", "empty"),
    ("rubber", "rubber", "ring_upload", "rubber", "empty"),
], ids=["measured-csv", "measured-uff", "floor", "rubber-load", "rubber-ring"])
def test_an_empty_file_is_refused_with_a_message(page, tab, view, widget, part, words):
    page.open_tab(tab)
    upload, p = getattr(page.views[view], widget), page.state.parts[part]
    errors = p.error_count
    choose_file(upload, b"", "empty.csv")
    assert p.error_count == errors + 1, "an empty file was silently ignored"
    assert "empty.csv" in p.error and words in p.error.lower(), p.error


def test_an_empty_design_file_is_refused_with_a_message(page):
    d = page.state.design
    errors = d.error_count
    choose_file(page.export.upload, b"", "design.json")
    assert d.error_count == errors + 1 and "design.json" in d.error, d.error


def test_clearing_a_file_input_is_not_an_empty_file(page):
    page.open_tab("budget")
    upload, floor = page.views["budget-inputs"].upload, page.state.floor
    choose_file(upload, b"frequency_Hz, velocity_um/s_rms\n1, 3\n2, 4\n4, 4\n", "floor.csv")
    errors = floor.error_count
    upload.param.update(**upload._process_property_change({"value": "", "filename": ""}))  # the input emptied
    assert floor.error_count == errors


def test_a_floor_file_too_large_says_its_size_as_people_write_it(page):
    page.open_tab("budget")
    floor = page.state.floor
    assert limits.MAX_UPLOAD_BYTES == 1 << 20  # the default this sentence is written for
    assert not floor.load_file(b"1, 1\n" * 420_000, "big.csv")  # 2 100 000 bytes
    assert floor.error == ("File 'big.csv' is too large: it has 2.1 MB, the limit is 1.05 MB (a floor spectrum CSV is "
                           "far smaller)."), floor.error


def test_a_measured_file_one_byte_too_large_is_counted_in_full(page):
    part = page.state.measured
    assert not part.load_file(b"1" * ((1 << 20) + 1), "big.csv", "csv")
    assert "it has 1,048,577 bytes, the limit is 1,048,576 bytes" in part.error, part.error  # not '1.05 MB, 1.05 MB'


def test_a_design_file_too_large_says_its_size(page):
    assert not persistence.load_json(page.state, "x" * (persistence.MAX_DESIGN_FILE_BYTES + 600_000), source="File 'd.json'")
    error = page.state.design.error
    assert error.startswith("File 'd.json' is 5.84 MB; design files up to 5.24 MB are accepted."), error  # 5 × 1 MiB


def test_the_fitted_loss_factor_is_written_eta(page):
    from stm_vis_app.wording import fit_parameter

    assert [fit_parameter(x) for x in ("eta", "eta3", "K2", "C", "beta")] == ["η", "η3", "K2", "C", "beta"]
    true = vc.Stack.uniform(2, 0.05, 6.0e4, 0.0, 0.25)  # hysteretic rubber: η 0.25
    m = vc.simulate_transmissibility_measurement(true, np.logspace(0.5, 3, 300), seed=3)
    body = "frequency_Hz, magnitude_dB, coherence\n" + "".join(
        f"{f:.6g}, {20 * np.log10(a):.6f}, {c:.6f}\n" for f, a, c in zip(m.freq_hz, m.magnitude, m.coherence))
    page.open_tab("measured")
    assert page.state.design.submit(n=2, mass=0.05, stiffness=9e4, damping=0.0, loss_factor=0.1)
    part = page.state.measured
    assert part.submit(fit_damping="hysteretic")
    assert part.load_file(body.encode(), "stack.csv", "csv"), part.error
    table = page.views["measured"].fit_table.object
    assert "<td>η</td>" in table and "eta" not in table, table
    assert "isolation frequency at −120 dB" in page.views["measured"].mc_summary.object


def test_a_gap_of_metres_and_a_negative_margin_are_written_as_people_write_them():
    from stm_vis_app.views.budget import fmt_len
    from stm_vis_app import wording

    # an undamped stack (C = 0, η = 0) on a broadband floor: the grid's gap rms reached 2.78 m,
    # written '2.78e+03 mm'
    assert fmt_len(2.78) == "2.78 m" and fmt_len(24.4e-12) == "24.4 pm" and fmt_len(7.64e-15) == "7.64 fm"
    assert wording.db(-107.7) == "−107.7 dB"  # the budget's margin with a real minus, as the key strip writes it


def test_an_undamped_stack_has_an_unbounded_gap_and_fails(page):
    """C = 0 and η = 0: the gain is infinite at each natural frequency, so the gap rms over a floor
    spectrum holding one is unbounded; the grid's sum (253 mm for n = 4, K = 20000 N/m) is no answer."""
    from stm_vis_app.views.budget import undamped_resonance_in_band
    from stm_vis_app.views.compare import compare_inputs, compare_table

    page.open_tab("budget")
    d = page.state.design
    assert d.submit(n=4, mass=0.03, stiffness=2e4, damping=0.0, loss_factor=0.0)
    verdict = page.views["budget"].verdict.object
    assert "FAILS" in verdict and "unbounded (undamped)" in verdict and "data-passes='false'" in verdict, verdict
    # 2√(K/M)·sin(π/18)/(2π) for n = 4 (the fixed–free chain's first mode): 45.1 Hz
    assert "at the natural frequency 45.1 Hz, inside the floor spectrum" in verdict, verdict
    floor = compare_inputs(page.state).budget.floor
    assert undamped_resonance_in_band(d.stack, floor) == pytest.approx(45.13, abs=0.01)  # the closed form, 4 digits
    assert page.state.pins.submit(pinned=[{"label": "damped", "stack": vc.Stack.uniform(4, 0.03, 2e4, 5.0).to_dict()}])
    columns, rows = compare_table(compare_inputs(page.state))
    gap = next(r for r in rows if r.label == "gap rms").cells
    assert gap[0] == "unbounded (undamped)" and gap[1].endswith(" pm"), gap  # the damped pin keeps its number
    verdicts = next(r for r in rows if r.label.startswith("verdict")).cells
    assert verdicts[0] == "fails"
    assert d.submit(damping=5.0)  # damped again: a number, and no word of unboundedness
    assert "unbounded" not in page.views["budget"].verdict.object
