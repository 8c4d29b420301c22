"""The measured-transmissibility tab (no browser): upload, overlay, fit table, robustness histogram.

The measurement is synthetic, made from a known stack (vis_core.simulate_transmissibility_measurement)
and written as a CSV, so what the tab fits has a known answer; vis_core's own tests check the fit's
statistics, these check that the tab reads, fits, shows and hands on what it should.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app import persistence, wording
from stm_vis_app.page import Page
from vis_core.robustness import pass_probability

TRUE = vc.Stack.uniform(4, 0.05, 6.0e4, 0.0, 0.25)  # hysteretic rubber: K 6e4 N/m, η 0.25


def csv_of(m) -> bytes:
    rows = ["frequency_Hz, magnitude_dB, coherence"]
    rows += [f"{f:.6g}, {20 * np.log10(a):.6f}, {c:.6f}" for f, a, c in zip(m.freq_hz, m.magnitude, m.coherence)]
    return ("\n".join(rows) + "\n").encode()


@pytest.fixture(scope="module")
def measured_csv() -> bytes:
    m = vc.simulate_transmissibility_measurement(TRUE, np.logspace(0.3, 3, 600), seed=3)
    return csv_of(m)


@pytest.fixture
def tab():
    p = Page()
    p.open_tab("measured")
    # the design as built: the true masses, a rubber guessed 50 % too stiff and viscous
    assert p.state.design.submit(n=4, mass=0.05, stiffness=9.0e4, damping=3.0, loss_factor=0.0)
    yield p, p.views["measured"], p.state.measured
    p.close()


def test_upload_overlays_the_measurement_and_fits_the_known_rubber(tab, measured_csv):
    p, v, part = tab
    assert part.load_file(measured_csv, "stack.csv", "csv"), part.error
    assert len(v.meas_src.data["f"]) == 600
    np.testing.assert_allclose(v.meas_src.data["f"], part.measurement.freq_hz)
    assert len(v.design_src.data["f"]) == len(v.fit_src.data["f"]) > 100
    fit = v._fit
    assert fit is not None and fit.damping_model == "hysteretic"  # chosen by AIC over the viscous guess
    k, eta = fit.values
    k_se, eta_se = fit.stderr
    # within 4 standard errors of the truth (a synthetic measurement of realistic noise; the
    # fraction of trials within 1σ is vis_core's test, here one seed must not be 4σ off)
    assert abs(k - 6.0e4) < 4 * k_se + 1e-3 * 6.0e4, (k, k_se)
    assert abs(eta - 0.25) < 4 * eta_se + 1e-3 * 0.25, (eta, eta_se)
    table = v.fit_table.object
    assert "±" in table and "ΔAIC" in table and "hysteretic" in table and "reduced χ²" in table
    for rec in fit.to_records():  # as a person writes them: 60300, not 6.03e+04; a real minus sign
        assert f"{wording.number(rec['value'], 4)} ± {wording.number(rec['stderr'], 2)}" in table
    assert "e+" not in table and "e-" not in table and "nan" not in table, table
    assert "reduced χ²</td><td class='num'>not known" in table  # this file has none: χ² cannot be told
    assert f"the file gives no number of averages ({fit.n_points} points, {fit.dof} degrees of freedom)" in table
    assert "measured-misfit" not in table  # the design is the stack measured: no word against the fit


def test_a_design_that_is_not_the_stack_measured_is_named(tab, measured_csv):
    """Fitted against a design of other masses and another n, the model cannot follow the
    measurement whatever K and η are: the table says so, and what to check."""
    p, v, part = tab
    assert p.state.design.submit(n=8, mass=0.21)
    assert part.load_file(measured_csv, "stack.csv", "csv"), part.error
    miss = float(re.search(r"data-miss-db='([^']+)'", v.fit_table.object).group(1))
    assert miss > 3.0, miss  # MISFIT_DB: beyond the scatter of a measured transfer function
    assert "measured-misfit" in v.fit_table.object and "number of stages and plate masses" in v.fit_table.object
    assert p.state.design.submit(n=4, mass=0.05)  # the stack as built: the fit follows it again
    assert "measured-misfit" not in v.fit_table.object
    assert float(re.search(r"data-miss-db='([^']+)'", v.fit_table.object).group(1)) < 1.0


def test_the_fitted_values_go_into_the_design(tab, measured_csv):
    p, v, part = tab
    assert part.load_file(measured_csv, "stack.csv", "csv")
    assert v.use_fit()
    s, f = p.state.design.stack, v._fit.to_stack()
    # the fit to 3 significant digits, what the per-stage table then shows (half a unit of the
    # third digit: 0.5 %); the masses are the design's own
    np.testing.assert_array_equal(s.stiffnesses, [float(f"{k:.3g}") for k in f.stiffnesses])
    np.testing.assert_array_equal(s.loss_factors, [float(f"{e:.3g}") for e in f.loss_factors])
    np.testing.assert_array_equal(s.masses, TRUE.masses)


def test_histogram_holds_every_draw_and_the_probability_is_their_pass_fraction(tab):
    p, v, part = tab
    assert part.submit(draws=400, stiffness_pct=15.0, distribution="uniform")
    counts, left, right = (np.asarray(v.hist_src.data[k]) for k in ("top", "left", "right"))
    assert np.all(right > left) and counts.sum() > 0
    prob = float(re.search(r"data-probability='([^']*)'", v.mc_summary.object).group(1))
    assert "400 draws" in v.mc_summary.object and "K ±15 %" in v.mc_summary.object
    # the page's default requirement is the paper's: 120 dB (the sidebar's target) at and above
    # 800 Hz (a tenth of the budget tab's 8 kHz head), vis_core's default requirement
    mc = vc.monte_carlo(p.state.design.stack, vc.ParameterSpread(15.0, 20.0, "uniform"), draws=400, seed=0, floor=None)
    # the same seed: the same draws, so the same numbers (not a tolerance)
    assert prob == pytest.approx(float(np.mean(mc.passes)), abs=1e-6)
    assert counts.sum() == np.isfinite(mc.isolation_frequency_hz).sum()
    assert "attenuation ≥ 120 dB at and above 800 Hz" in v.mc_summary.object


def test_the_residual_plot_draws_the_fits_residual_and_the_lines_left_out(tab, measured_csv):
    p, v, part = tab
    assert len(v.resid_src.data["f"]) == 0 and len(v.left_out_src.data["f"]) == 0
    assert v.resid_note.text == "Nothing measured yet."  # an empty plot says why
    assert part.load_file(measured_csv, "stack.csv", "csv"), part.error
    fit, m = v._fit, part.measurement
    assert v.resid_note.text == "" and v.resid.x_range is v.bode.x_range  # one frequency axis
    np.testing.assert_array_equal(v.resid_src.data["f"], fit.freq_hz)
    np.testing.assert_array_equal(v.resid_src.data["db"], fit.residual_db)
    # measured − fitted, computed here from the file and the fitted stack by another path
    # (transmissibility_db, not the fit's own model): the same to rounding (1e-6 dB, far below
    # the file's 6 decimals of dB, which both read alike)
    fitted = vc.transmissibility_db(fit.to_stack(), fit.freq_hz, -1)
    used = np.isin(m.freq_hz, fit.freq_hz)
    np.testing.assert_allclose(v.resid_src.data["db"], 20 * np.log10(m.magnitude[used]) - fitted, atol=1e-6)
    # the lines of coherence below 0.5 (25 in this synthetic file) are the ones drawn apart
    low = m.coherence < 0.5
    assert low.sum() == 25 and np.array_equal(used, ~low)
    np.testing.assert_array_equal(v.left_out_src.data["f"], m.freq_hz[low])
    np.testing.assert_allclose(v.left_out_src.data["db"], 20 * np.log10(m.magnitude[low])
                               - vc.transmissibility_db(fit.to_stack(), m.freq_hz[low], -1), atol=1e-6)
    legend = [item.label["value"] for item in v.resid.legend[0].items]
    assert legend == ["lines fitted", "left out: γ² < 0.5"]
    part.clear_file()
    assert len(v.resid_src.data["f"]) == 0 and v.resid_note.text == "Nothing measured yet."


def metric_of(v) -> str:
    return re.search(r"data-metric='([^']*)'", v.mc_summary.object).group(1)


@pytest.mark.parametrize("metric, attr, scale, title, axis", [
    ("isolation", "isolation_frequency_hz", 1.0, "Monte Carlo: isolation frequency", "isolation frequency [Hz]"),
    ("peak", "main_peak_hz", 1.0, "Monte Carlo: main peak frequency", "main peak frequency [Hz]"),
    ("gap", "gap_rms_m", 1e12, "Monte Carlo: gap rms", "gap rms [pm]"),
])
def test_the_metric_chosen_sets_the_histograms_title_axis_data_and_requirement(tab, metric, attr, scale, title, axis):
    """Each metric is judged by the page's own requirement: the budget tab's floor, head and gap
    target for the gap rms, the sidebar's target at a tenth of that head for the others. The
    settings put the probability between 0 and 1, so that a wrong requirement shows."""
    p, v, part = tab
    assert p.state.floor.submit(criterion="VC-E", target_pm=6.8, head_f0_hz=12500.0, head_q=20.0)
    assert p.state.view.submit(target_db=-120.0)
    assert part.submit(draws=500, metric=metric)
    assert v.hist.title.text == title and v.hist.xaxis.axis_label == axis and metric_of(v) == metric
    stack, spread = p.state.design.stack, vc.ParameterSpread(10.0, 20.0, "normal")
    if metric == "gap":
        need = vc.GapNoiseRequirement("VC-E", head_f0_hz=12500.0, head_q=20.0, target_m=6.8e-12)
    else:
        need = vc.AttenuationRequirement(freq_hz=1250.0, attenuation_db=120.0)
    mc = vc.monte_carlo(stack, spread, need, draws=500, seed=0, floor="VC-E", head_f0_hz=12500.0, head_q=20.0)
    prob = float(re.search(r"data-probability='([^']*)'", v.mc_summary.object).group(1))
    assert 0 < mc.probability < 1 and prob == pytest.approx(mc.probability, abs=1e-6)  # the same draws
    lo, hi = pass_probability(mc.passes)[2]
    assert f"(Wilson 95 %: {wording.number(100 * lo, 3)}–{wording.number(100 * hi, 3)} %)" in v.mc_summary.object
    assert f"P(meets {need.describe()})" in v.mc_summary.object
    values = np.asarray(getattr(mc, attr)) * scale
    counts, left, right = (np.asarray(v.hist_src.data[k]) for k in ("top", "left", "right"))
    assert counts.sum() == np.isfinite(values).sum() == 500
    # equal bins from the least to the greatest draw (rounding of the edges only: 1e-9 relative)
    assert left[0] == pytest.approx(values.min(), rel=1e-9) and right[-1] == pytest.approx(values.max(), rel=1e-9)
    assert v.nominal_src.data["x"] == [pytest.approx(mc.nominal[attr] * scale, rel=1e-12)]
    line = {"gap": [6.8], "isolation": [1250.0], "peak": []}[metric]  # the main peak has no requirement
    assert v.required_src.data["x"] == line and v.required_item.visible == bool(line)
    quantiles = re.findall(r"<td class='num'>([^<]*)</td>", v.mc_summary.object.split("measured-quantiles")[1])
    assert len(quantiles) == 12  # 5 / 50 / 95 % of four metrics (the main peak's frequency and height)
    for i, (name, sc) in enumerate((("isolation_frequency_hz", 1.0), ("main_peak_hz", 1.0), ("main_peak_db", 1.0),
                                    ("gap_rms_m", 1e12))):
        assert quantiles[3 * i:3 * i + 3] == [wording.number(x * sc, 4) for x in np.percentile(getattr(mc, name), (5, 50, 95))]


@pytest.mark.parametrize("body, words", [
    (b"\x00\x01\x02binary", ["binary", "line 1"]),
    (b"frequency_Hz, magnitude_dB\n10, -3\n5, -4\n20, -6\n", ["increase", "line 3"]),  # non-monotonic
    (b"", ["empty"]),
    (b"frequency_Hz, magnitude_dB, coherence\n10, -3, -0.5\n20, -6, 0.9\n30, -9, 0.9\n", ["coherence", "line 2"]),
    (b"frequency_Hz, weight_kg\n1, 2\n2, 3\n", ["unknown column", "line 1", "weight_kg"]),  # wrong columns
    (b"frequency_Hz, magnitude_dB\n1, 0, 5\n2, 0\n", ["expected 2 values", "line 2"]),  # a row too long
], ids=["binary", "non-monotonic", "empty", "negative-coherence", "wrong-columns", "ragged-row"])
def test_bad_files_are_refused_with_the_line_and_keep_the_measurement(tab, measured_csv, body, words):
    p, v, part = tab
    assert part.load_file(measured_csv, "good.csv", "csv")
    before = part.measurement
    assert not part.load_file(body, "<i>bad</i>.csv", "csv")
    assert part.measurement is before
    msg = v.message.pane.object
    for w in words:
        assert w in msg.lower(), msg
    assert "<i>" not in msg and "&lt;i&gt;" in msg  # the file name is text, not markup


def test_an_oversized_file_is_refused_unread(tab):
    p, v, part = tab
    from stm_vis_app import limits

    assert not part.load_file(b"1" * (limits.MAX_UPLOAD_BYTES + 1), "big.csv", "csv")
    assert f"the limit is {limits.MAX_UPLOAD_BYTES:,} bytes" in part.error  # 1 byte over: counted in full


def test_settings_are_in_the_link_and_come_back():
    p = Page()
    try:
        assert p.state.measured.submit(stiffness_pct=12.5, damping_pct=5.0, distribution="uniform", draws=250,
                                       fit_damping="viscous", stage=2, metric="gap")
        query = persistence.query_of(p.state)
        for key in ("mc_k=12.5", "mc_c=5", "mc_dist=uniform", "mc_n=250", "m_damp=viscous", "m_stage=2", "mc_metric=gap"):
            assert key in query, query
    finally:
        p.close()
    q = Page()
    try:
        assert persistence.apply_query(q.state, query) == []
        m = q.state.measured
        assert (m.stiffness_pct, m.damping_pct, m.distribution, m.draws, m.fit_damping, m.stage, m.metric) == \
            (12.5, 5.0, "uniform", 250, "viscous", 2, "gap")
    finally:
        q.close()


def test_bad_settings_are_refused_with_their_range():
    p = Page()
    try:
        m = p.state.measured
        assert not m.submit(stiffness_pct=50)
        assert "K spread" in m.error and "33" in m.error
        assert not m.submit(draws="<" * 5_000_000)
        assert "Monte Carlo draws" in m.error and "1024 characters" in m.error
        assert not m.submit(stage=0)
        assert not m.submit(metric="<b>rms</b>")
        assert "histogram metric" in m.error and "gap" in m.error and m.metric == "isolation"
    finally:
        p.close()


def test_a_universal_file_is_read_through_its_own_upload(tab, tmp_path):
    """Dataset 58 written with pyuff (the library the reader uses), from the same known stack."""
    import pyuff  # a dependency of vis_core (pyproject), never skipped
    p, v, part = tab
    m = vc.simulate_transmissibility_measurement(TRUE, np.arange(2.0, 600.0, 2.0), seed=5)
    h = m.magnitude * np.exp(1j * np.radians(m.phase_deg))
    path = tmp_path / "stack.uff"
    pyuff.UFF(str(path)).write_sets(pyuff.prepare_58(
        func_type=4, rsp_node=3, rsp_dir=3, ref_node=0, ref_dir=3, x=m.freq_hz, data=h, abscissa_spacing=0,
        abscissa_spec_data_type=18, ordinate_spec_data_type=12, orddenom_spec_data_type=12, id1="stack"), mode="overwrite")
    assert part.load_file(path.read_bytes(), "stack.uff", "uff"), part.error
    # E20.12 in the file: 12 significant digits
    np.testing.assert_allclose(v.meas_src.data["f"], m.freq_hz, rtol=1e-11)
    assert v._fit is not None and "stack.uff" in v.fit_table.object
    # a CSV sent to the universal-file upload is refused as one, naming the kind it expected
    assert not part.load_file(b"frequency_Hz, magnitude_dB\n1, 0\n2, 0\n", "x.csv", "uff")
    assert "universal file" in part.error and part.measurement is not None


# -- the measurement on the main Bode view ------------------------------------------------------

def test_the_measurement_is_drawn_on_the_main_bode_view_and_cleared_when_removed(tab, measured_csv):
    p, v, part = tab
    assert part.load_file(measured_csv, "stack.csv", "csv")
    p.open_tab("design")  # the Bode view's tab: its measurement view is due now
    b = p.views["bode"]
    m = part.measurement
    np.testing.assert_array_equal(b.meas_src.data["f"], m.freq_hz.astype(np.float32))
    # float32 on the wire: 7 significant digits (bode.sent)
    np.testing.assert_allclose(b.meas_src.data["db"], 20 * np.log10(m.magnitude), rtol=1e-6)
    assert b.meas_mag.visible and b.meas_item.visible and b.meas_item.label.value == "measured: stack.csv"
    assert not b.meas_phase.visible  # this CSV has no phase column
    assert b.meas_mag in b.mag.y_range.renderers  # the axis makes room for it
    p.open_tab("measured")
    v.remove.clicks += 1  # the tab's "Remove the measurement"
    assert part.measurement is None and part.file_bytes is None and v.remove.disabled
    assert len(v.meas_src.data["f"]) == 0
    p.open_tab("design")
    assert len(b.meas_src.data["f"]) == 0 and not b.meas_mag.visible and not b.meas_item.visible


def test_a_measured_phase_is_drawn_on_the_phase_figure(tab):
    p, v, part = tab
    m = vc.simulate_transmissibility_measurement(TRUE, np.logspace(0.5, 2.5, 80), seed=4)
    rows = ["frequency_Hz, magnitude_dB, phase_deg"]
    rows += [f"{f:.8g}, {20 * np.log10(a):.8f}, {ph:.6f}" for f, a, ph in zip(m.freq_hz, m.magnitude, m.phase_deg)]
    assert part.load_file(("\n".join(rows) + "\n").encode(), "with-phase.csv", "csv"), part.error
    p.open_tab("design")
    b = p.views["bode"]
    assert b.meas_phase.visible
    np.testing.assert_allclose(b.meas_src.data["phase"], part.measurement.phase_deg, atol=1e-4)  # float32 of ±1000°


# -- the measurement and its settings in design files and links ---------------------------------

def fitted_state(page):
    v, part = page.views["measured"], page.state.measured
    return (part.file_name, part.file_bytes, part.measurement.freq_hz.tolist(), part.measurement.magnitude.tolist(),
            part.fit_damping, part.fit_elements, part.stage, part.stiffness_pct, part.damping_pct, part.distribution,
            part.draws, part.metric, v.fit_table.object, v.mc_summary.object)


def test_the_design_file_carries_the_measurement_and_its_settings(tab, measured_csv):
    p, v, part = tab
    assert part.load_file(measured_csv, "stack.csv", "csv")
    assert part.submit(fit_damping="hysteretic", stiffness_pct=7.5, damping_pct=12.0, distribution="uniform", draws=300,
                       metric="peak")
    saved = persistence.to_json(p.state)
    before = fitted_state(p)
    q = Page()
    try:
        q.open_tab("measured")
        assert persistence.load_json(q.state, saved), q.state.design.error
        assert fitted_state(q) == before  # the same file, settings, fit table and Monte Carlo
        # and a design saved without a measurement removes the one on the page
        assert q.state.measured.measurement is not None
        assert persistence.load_json(q.state, persistence.to_json(Page(build_layout=False).state))
        assert q.state.measured.measurement is None and q.state.measured.file_bytes is None
    finally:
        q.close()


def test_an_embedded_measurement_is_bounded_like_an_upload(tab):
    from stm_vis_app import limits

    p, v, part = tab
    doc = json.loads(persistence.to_json(p.state))
    doc["measured"]["file:file_bytes"] = {"name": "big.csv", "text": "1" * (limits.MAX_UPLOAD_BYTES + 1)}
    persistence.load_json(p.state, json.dumps(doc))
    assert part.measurement is None
    assert "big.csv" in p.state.design.error and "could not be read" in p.state.design.error
    assert f"the limit is {limits.MAX_UPLOAD_BYTES:,} bytes" in part.error  # 1 byte over: counted in full


def test_a_file_that_is_not_utf8_is_saved_byte_for_byte():
    state = Page(build_layout=False).state
    blob = bytes(range(256))  # no UTF-8 text: base64 in the JSON
    state.measured.apply({"file_bytes": blob, "file_name": "binary.uff"})
    saved = json.loads(persistence.to_json(state))["measured"]["file:file_bytes"]
    assert set(saved) == {"name", "base64"}
    assert persistence._embedded_file(saved) == blob


def small_csv(lines: int) -> bytes:
    m = vc.simulate_transmissibility_measurement(TRUE, np.logspace(0.3, 3, lines), seed=7)
    return csv_of(m)


def test_a_small_measurement_travels_in_the_link(tab):
    p, v, part = tab
    data = small_csv(60)
    assert part.load_file(data, "small.csv", "csv")
    assert part.submit(draws=200)
    query = persistence.query_of(p.state)
    assert "m_name=small.csv" in query and "m_file=" in query and len(query) < persistence.MAX_QUERY_CHARS
    q = Page(query=query)
    try:
        assert q.state.measured.file_bytes == data and q.state.measured.file_name == "small.csv"
        np.testing.assert_array_equal(q.state.measured.measurement.freq_hz, part.measurement.freq_hz)
        assert q.state.measured.draws == 200 and q.state.design.error == ""
    finally:
        q.close()


def test_a_large_measurement_is_named_in_the_link_and_the_page_says_where_it_is(tab, measured_csv):
    p, v, part = tab
    assert part.load_file(measured_csv, "stack.csv", "csv")  # 600 noisy lines: far over a link's room
    query = persistence.query_of(p.state)
    assert "m_name=stack.csv" in query and "m_file=" not in query
    q = Page(query=query)
    try:
        assert q.state.measured.measurement is None
        assert "stack.csv" in q.state.design.error and "design JSON" in q.state.design.error
    finally:
        q.close()


def test_a_link_cannot_inflate_a_file_beyond_the_upload_limit():
    import base64
    import zlib

    from stm_vis_app import limits

    bomb = base64.urlsafe_b64encode(zlib.compress(b"1" * (2 * limits.MAX_UPLOAD_BYTES), 9)).decode().rstrip("=")
    assert len(bomb) <= persistence.MAX_LINK_FILE_CHARS  # small in the link, twice the limit inflated
    q = Page(query=f"m_name=bomb.csv&m_file={bomb}")
    try:
        assert q.state.measured.measurement is None
        assert f"a file of at most {limits.MAX_UPLOAD_BYTES:,} bytes" in q.state.design.error
    finally:
        q.close()
    q = Page(query="m_name=x.csv&m_file=%25%25not-base64")
    try:
        assert q.state.measured.measurement is None and "a file saved by this app" in q.state.design.error
    finally:
        q.close()


def test_the_parts_cached_values_follow_every_change(tab, measured_csv):
    """MeasuredInputs reads its values once per change of its own (snapshots of every change of
    any part read them): they must still follow each change."""
    p, v, part = tab
    assert part.values()["draws"] == 1000
    assert part.submit(draws=321)
    assert part.values()["draws"] == 321 and p.state.snapshot()["measured.draws"] == 321
    assert part.load_file(measured_csv, "stack.csv", "csv")
    assert p.state.snapshot()["measured.measurement"] is part.measurement
    part.clear_file()
    assert p.state.snapshot()["measured.measurement"] is None
    part.values()["draws"] = 5  # a copy: the cache cannot be changed from outside
    assert part.values()["draws"] == 321


def test_number_boxes_are_text_entries_that_name_a_refused_value(tab):
    """'2.5' in the integer box of draws, or text, is refused with a message (a NumericInput
    dropped such keys silently); the box keeps it, marked; the last good value stays."""
    p, v, part = tab
    box = v.widgets["draws"]
    assert box.value == "1000"
    for typed, said in (("2.5", "2.5"), ("abc", "'abc'")):
        box.value = typed
        assert part.draws == 1000 and box.value == typed and "entry-refused" in box.css_classes
        assert f"Monte Carlo draws cannot be {said}: it takes an integer from 10 to 5,000." in part.error
        assert v.message.pane.visible
    box.value = "500"
    assert part.draws == 500 and "entry-refused" not in box.css_classes and not part.error
