"""The measured-transmissibility tab (no browser): upload, overlay, fit table, robustness histogram.

The measurement is synthetic, made from a known stack (vis_core.simulate_transmissibility_measurement)
and written as a CSV, so what the tab fits has a known answer; vis_core's own tests check the fit's
statistics, these check that the tab reads, fits, shows and hands on what it should.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app import persistence
from stm_vis_app.page import Page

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
    for rec in fit.to_records():
        assert f"{rec['value']:.4g} ± {rec['stderr']:.2g}" in table


def test_the_fitted_values_go_into_the_design(tab, measured_csv):
    p, v, part = tab
    assert part.load_file(measured_csv, "stack.csv", "csv")
    assert v.use_fit()
    s, f = p.state.design.stack, v._fit.to_stack()
    np.testing.assert_array_equal(s.stiffnesses, f.stiffnesses)
    np.testing.assert_array_equal(s.loss_factors, f.loss_factors)
    np.testing.assert_array_equal(s.masses, TRUE.masses)


def test_histogram_holds_every_draw_and_the_probability_is_their_pass_fraction(tab):
    p, v, part = tab
    assert part.submit(draws=400, stiffness_pct=15.0, distribution="uniform")
    counts, left, right = (np.asarray(v.hist_src.data[k]) for k in ("top", "left", "right"))
    assert np.all(right > left) and counts.sum() > 0
    prob = float(re.search(r"data-probability='([^']*)'", v.mc_summary.object).group(1))
    assert "400 draws" in v.mc_summary.object and "K ±15 %" in v.mc_summary.object
    mc = vc.monte_carlo(p.state.design.stack, vc.ParameterSpread(15.0, 20.0, "uniform"), draws=400, seed=0, floor=None)
    # the same seed: the same draws, so the same numbers (not a tolerance)
    assert prob == pytest.approx(float(np.mean(mc.passes)), abs=1e-6)
    assert counts.sum() == np.isfinite(mc.isolation_frequency_hz).sum()


@pytest.mark.parametrize("body, words", [
    (b"\x00\x01\x02binary", ["binary"]),
    (b"frequency_Hz, magnitude_dB\n10, -3\n5, -4\n20, -6\n", ["line"]),
    (b"", ["empty"]),
    (b"frequency_Hz, magnitude_dB, coherence\n10, -3, -0.5\n20, -6, 0.9\n30, -9, 0.9\n", ["coherence"]),
])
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
    assert f"at most {limits.MAX_UPLOAD_BYTES} bytes" in part.error


def test_settings_are_in_the_link_and_come_back():
    p = Page()
    try:
        assert p.state.measured.submit(stiffness_pct=12.5, damping_pct=5.0, distribution="uniform", draws=250,
                                       fit_damping="viscous", stage=2)
        query = persistence.query_of(p.state)
        for key in ("mc_k=12.5", "mc_c=5", "mc_dist=uniform", "mc_n=250", "m_damp=viscous", "m_stage=2"):
            assert key in query, query
    finally:
        p.close()
    q = Page()
    try:
        assert persistence.apply_query(q.state, query) == []
        m = q.state.measured
        assert (m.stiffness_pct, m.damping_pct, m.distribution, m.draws, m.fit_damping, m.stage) == \
            (12.5, 5.0, "uniform", 250, "viscous", 2)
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
