"""Views: the data that would be sent to the browser equals vis_core's results, updated in place.

Reference values are computed in each test with vis_core's public functions (often a
different function than the view uses, e.g. responses_for_n for compare mode) or with
closed forms from GUIDE §1, never by calling the view's own helper.
"""

import html
import math

import numpy as np
import pytest
from bokeh.events import Tap

import vis_core as vc
from app import results
from app.dashboard import Dashboard
from app.views.messages import as_plain_markdown

# Same solver, different call path (single stage vs stage list): results agree to float
# rounding of a sum of ~n logarithms, far below 1e-9 dB.
DB_ATOL = 1e-9
# Unwrapped phase: same rounding argument, in degrees.
PHASE_ATOL = 1e-7


def top_source(dash):
    return dash.bode.sources[0].data


def test_bode_top_curve_is_vis_core_transmissibility(dash):
    s = dash.state.stack
    f = dash.state.freq_grid()
    data = top_source(dash)
    np.testing.assert_array_equal(data["f"], f)
    np.testing.assert_allclose(data["db"], vc.transmissibility_db(s, f), rtol=0, atol=DB_ATOL)
    np.testing.assert_allclose(data["phase"], vc.phase_deg(s, f), rtol=0, atol=PHASE_ATOL)
    assert dash.bode.mag_lines[0].visible and not dash.bode.mag_lines[1].visible


def test_bode_follows_a_change_in_place(dash):
    mag, phase, src0, renderers = dash.bode.mag, dash.bode.phase, dash.bode.sources[0], len(dash.bode.mag.renderers)
    dash.state.submit(stiffness=2.0e4, damping=0.0, n=3)
    assert dash.bode.mag is mag and dash.bode.phase is phase and dash.bode.sources[0] is src0
    assert len(mag.renderers) == renderers  # no glyph added: data-only update
    s = vc.Stack.uniform(3, 0.03, 2.0e4, 0.0)
    f = dash.state.freq_grid()
    np.testing.assert_allclose(top_source(dash)["db"], vc.transmissibility_db(s, f), rtol=0, atol=DB_ATOL)
    assert mag.x_range is phase.x_range  # linked x axes


def test_natural_frequency_markers_match_the_closed_form(dash):
    # Undamped uniform fixed-free chain (GUIDE §1): f_k = (1/π)·√(K/M)·sin((2k−1)π/(2(2n+1))).
    dash.state.submit(n=5, mass=0.1, stiffness=1e4, damping=0.0)
    k = np.arange(1, 6)
    expected = np.sqrt(1e4 / 0.1) / np.pi * np.sin((2 * k - 1) * np.pi / (2 * 11))
    # eigen-solver vs closed form: relative 1e-10 covers LAPACK rounding of a 5x5 problem.
    np.testing.assert_allclose(np.sort(dash.bode.natural_src.data["x"]), expected, rtol=1e-10)


def test_isolation_marker_and_target_line(dash):
    dash.state.submit(target_db=-100.0)
    iso = vc.isolation_frequency(dash.state.stack, -100.0)
    assert dash.bode.target_span.location == -100.0
    assert dash.bode.iso_span.visible and dash.bode.iso_span.location == iso
    dash.state.submit(freq_range=(1.0, iso / 2))  # off the plot: hidden, not drawn at the edge
    assert not dash.bode.iso_span.visible


def test_fig6_stages_4_to_6(dash):
    dash.state.apply_preset("fig6")
    stack = vc.PAPER_CASES["fig6"].stack
    f = dash.state.freq_grid()
    st = dash.bode.stage_src.data
    assert st["label"] == ["stage 4", "stage 5"]
    for i, stage in enumerate((3, 4)):
        np.testing.assert_allclose(st["db"][i], vc.transmissibility_db(stack, f, stage=stage), rtol=0, atol=DB_ATOL)
    np.testing.assert_allclose(top_source(dash)["db"], vc.transmissibility_db(stack, f, stage=5), rtol=0, atol=DB_ATOL)


def test_compare_mode_overlays_n_values_like_figs_2_and_3(dash):
    dash.state.apply_preset("fig2")  # n = 4, compare 4, 6, 8
    f = dash.state.freq_grid()
    expected = vc.responses_for_n([6, 8], 0.03, 8.1e4, 5.0, f)  # independent vis_core path
    labels = [r.name for r in dash.bode.mag_lines if r.visible]
    assert labels[1:] == ["n = 6", "n = 8"]
    for i in range(2):
        # responses_for_n may use the Chebyshev closed form; its rounding differs from the
        # continued fraction by far less than 1e-6 dB even at -300 dB.
        np.testing.assert_allclose(dash.bode.sources[1 + i].data["db"], expected[i], rtol=0, atol=1e-6)
    dash.state.submit(compare="off")
    assert sum(r.visible for r in dash.bode.mag_lines) == 1
    assert len(dash.bode.sources[1].data["f"]) == 0


def test_pinned_design_is_overlaid(dash):
    before = dash.state.stack
    dash.state.pin_current()
    dash.state.submit(n=3, compare="pinned")
    f = dash.state.freq_grid()
    assert dash.bode.mag_lines[1].visible and dash.bode.mag_lines[1].name.startswith("pin 1")
    np.testing.assert_allclose(dash.bode.sources[1].data["db"], vc.transmissibility_db(before, f), rtol=0, atol=DB_ATOL)


def test_tapping_the_map_shows_that_k_in_the_bode_view(dash):
    dash.surface._tap(Tap(model=dash.surface.map, x=10.0, y=1234.5))
    assert dash.state.k_selected == 1234.5
    line = [r for r in dash.bode.mag_lines if r.visible][-1]
    assert line.name.startswith("K = 1234")
    i = dash.bode.mag_lines.index(line)
    f = dash.state.freq_grid()
    expected = vc.transmissibility_db(vc.Stack.uniform(6, 0.03, 1234.5, 5.0), f)
    np.testing.assert_allclose(dash.bode.sources[i].data["db"], expected, rtol=0, atol=DB_ATOL)
    assert dash.surface.k_span.visible and dash.surface.k_span.location == 1234.5
    dash.controls.clear_k.clicks += 1
    assert dash.state.k_selected is None and not dash.surface.k_span.visible


def test_surface_sends_vis_core_surface_db(dash):
    fig = dash.surface.figure
    trace = fig["data"][0]
    k, f = dash.state.k_grid(), dash.state.surface_freq_grid()
    assert trace["z"].shape == (300, 150)
    # log10(K), log10(f) on linear axes: plotly would resample the log-spaced grid ~10x (surface.py)
    np.testing.assert_allclose(10 ** trace["x"], k, rtol=1e-12)
    np.testing.assert_allclose(10 ** trace["y"], f, rtol=1e-12)
    expected = vc.surface_db(dash.state.stack, k, f)
    np.testing.assert_allclose(trace["z"], expected.T, rtol=0, atol=DB_ATOL)
    np.testing.assert_allclose(dash.surface.image_src.data["image"][0], expected, rtol=0, atol=DB_ATOL)
    x_ax, y_ax = fig["layout"]["scene"]["xaxis"], fig["layout"]["scene"]["yaxis"]
    assert x_ax["type"] == "linear" and y_ax["type"] == "linear"
    assert x_ax["ticktext"][0] == "1" and x_ax["tickvals"][0] == 0.0  # decade labels in K, not log10


def test_surface_update_keeps_figure_and_camera(dash):
    fig, uirev = dash.surface.figure, dash.surface.figure["layout"]["uirevision"]
    pane = dash.surface.plotly
    dash.state.submit(damping=50.0, n=4)
    assert dash.surface.figure is fig and pane.object is fig
    assert fig["layout"]["uirevision"] == uirev
    k, f = dash.state.k_grid(), dash.state.surface_freq_grid()
    np.testing.assert_allclose(fig["data"][0]["z"], vc.surface_db(vc.Stack.uniform(4, 0.03, 1.0, 50.0), k, f).T,
                               rtol=0, atol=DB_ATOL)


def test_the_surface_does_not_depend_on_the_design_k(dash):
    # Each surface row sets every element's K, so moving K must not change the surface.
    z0 = dash.surface.figure["data"][0]["z"]
    dash.state.submit(stiffness=123.0)
    np.testing.assert_array_equal(dash.surface.figure["data"][0]["z"], z0)
    k, f = dash.state.k_grid(), dash.state.surface_freq_grid()
    np.testing.assert_allclose(z0, vc.surface_db(dash.state.stack, k, f).T, rtol=0, atol=DB_ATOL)


def test_map_ridge_is_fig5_main_peaks(dash):
    k = dash.state.k_grid()
    peaks = vc.main_peak_frequencies(dash.state.stack, k)
    ok = np.isfinite(peaks)
    assert ok.sum() > 10
    np.testing.assert_array_equal(dash.surface.ridge_src.data["k"], k[ok])
    np.testing.assert_allclose(dash.surface.ridge_src.data["f"], peaks[ok], rtol=1e-12)  # same function, same inputs


def test_map_image_spans_the_log_grid_edges(dash):
    d = dash.surface.image_src.data
    k = dash.state.k_grid()
    step = np.log10(k[1] / k[0])
    # half a log step beyond each end, so cell centres sit on the grid points (float rounding only)
    assert math.log10(d["y"][0]) == pytest.approx(math.log10(k[0]) - step / 2, abs=1e-12)
    assert math.log10(d["y"][0] + d["dh"][0]) == pytest.approx(math.log10(k[-1]) + step / 2, abs=1e-12)


def test_peak_trend_matches_vis_core(dash):
    dash.state.apply_preset("fig5")
    k = dash.state.trend_k_grid()
    trend = vc.peak_trend(vc.PAPER_CASES["fig5"].stack, k, [1.0, 10.0, 100.0])
    for i in range(3):
        f = trend.peak_frequencies_hz[i]
        np.testing.assert_allclose(dash.peaks.point_src[i].data["f"], f[np.isfinite(f)], rtol=1e-12)  # same inputs
    # Line I of Eq. 8 has slope 1/2 (mass–spring): the fit must find it within 0.01.
    assert dash.peaks.drawn.fits[0].b == pytest.approx(0.5, abs=0.01)
    assert "I: C = 1" in dash.peaks.legend_items[0].label.value


def test_fit_table_gives_the_reason_where_ours_differs():
    table = Dashboard().peaks.paper_pane.value
    claims = vc.PAPER_CASES["fig5"].evaluate()
    assert len(table) == len(claims)
    for (_, row), r in zip(table.iterrows(), claims):
        assert row["quantity"] == r.claim.quantity
        if r.agrees is False:
            assert row["agrees"] == "no" and row["why they differ / note"] == r.claim.note and r.claim.note


def test_key_numbers_are_vis_core_values(dash):
    stack, html_text = dash.state.stack, dash.keys.numbers.object
    f1 = vc.natural_frequencies(stack)[0]
    iso = vc.isolation_frequency(stack, -120.0)
    assert f"{f1:.3g} Hz" in html_text
    assert f"{iso:.3g} Hz" in html_text
    assert f"{10 * iso / 1000:.3g} kHz" in html_text  # the paper's 10x head rule
    assert f"{stack.total_mass:.4g} kg" in html_text
    assert not dash.keys.paper.visible


def test_the_paper_says_when_a_preset_is_active(dash):
    dash.state.apply_preset("fig6")
    assert dash.keys.paper.visible
    text = html.unescape(dash.keys.paper.object)
    for r in vc.PAPER_CASES["fig6"].evaluate():
        assert r.claim.quantity in text
        assert f"{r.ours:.4g}" in text and f"{r.claim.paper_value:.4g}" in text
    dash.state.submit(damping=1.0)
    assert not dash.keys.paper.visible


def test_bad_input_shows_a_plain_text_message_and_keeps_the_plots(dash):
    before = top_source(dash)["db"]
    dash.controls.k_entry.value = -5.0
    assert dash.messages.error.visible
    assert dash.messages.error_text.startswith("K (stiffness) = -5 was refused")
    assert dash.controls.k_entry.value == 8.1e4  # the entry shows the last good value again
    assert top_source(dash)["db"] is before
    dash.controls.k_entry.value = 1000.0  # the session keeps working
    assert not dash.messages.error.visible and dash.state.stiffness == 1000.0


def test_message_text_is_never_markup():
    nasty = "K = <img src=x onerror=alert(1)> *bold* [link](http://x) # heading & `code`"
    rendered = pn_render(as_plain_markdown(nasty))
    assert "<img" not in rendered and "<em>" not in rendered and "<a " not in rendered and "<h1" not in rendered
    assert html.unescape(rendered.replace("<p>", "").replace("</p>", "").strip()) == nasty


def pn_render(markdown_text: str) -> str:
    import panel as pn

    pane = pn.pane.Alert(markdown_text)
    return html.unescape(pane._transform_object(markdown_text)["object"])  # the HTML the browser will insert


def test_no_traceback_reaches_the_page(dash, monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(results, "surface", boom)
    dash.state.submit(damping=7.0)  # must not raise
    assert dash.messages.error.visible
    assert "RuntimeError: solver exploded" in dash.messages.error_text and "Traceback" not in dash.messages.error_text
    monkeypatch.undo()
    dash.state.submit(damping=8.0)
    assert dash.status.drawn["surface"] == dash.state.revision


def test_status_reports_every_view_current(dash):
    dash.state.submit(n=4)
    r = dash.state.revision
    obj = dash.status.pane.object
    for v in ("bode", "surface", "peaks", "keys"):
        assert f'data-{v}="{r}"' in obj
    assert f'data-revision="{r}"' in obj and 'data-busy="false"' in obj
    assert obj.index("data-revision") < obj.index("data-busy")  # benchmarks/load.py reads them in this order


def _doc_with(*viewables):
    from bokeh.document import Document

    import panel as pn

    doc = Document()
    doc.add_root(pn.Column(*viewables).get_root(doc))
    return doc


def test_updates_send_data_not_new_figures(dash):
    doc = _doc_with(*dash.main())
    before = {m.id for m in doc.models}
    events = []
    doc.on_change(events.append)
    dash.state.submit(n=5, damping=20.0, stages=[2, 3], compare="n values")
    dash.state.submit(mass=0.2, target_db=-100.0)
    after = {m.id for m in doc.models}
    assert after == before  # every update reused the same Bokeh models
    kinds = {type(e).__name__ for e in events}
    assert kinds <= {"ColumnDataChangedEvent", "ModelChangedEvent", "ColumnsStreamedEvent", "ColumnsPatchedEvent"}


def test_surface_update_sends_only_the_changed_array(dash):
    doc = _doc_with(dash.surface.plotly)
    events = []
    doc.on_change(events.append)
    dash.state.submit(damping=9.0)
    columns = [c for e in events if type(e).__name__ == "ColumnDataChangedEvent" for c in e.cols]
    assert columns == ["z"]  # x and y (the grids) did not change, so they are not re-sent
    assert {e.attr for e in events if type(e).__name__ == "ModelChangedEvent"} <= {"data", "_render_count"}


def test_loading_indicator_only_after_a_slow_computation(dash):
    dash._seconds = {"surface": 0.01, "peaks": 0.01}  # fast last time: no indicator
    dash._mark_loading()
    assert not dash.surface.plotly.loading and not dash.peaks.plot_pane.loading
    dash._seconds = {"surface": 2.0, "peaks": 2.0}  # slow last time: show it while recomputing
    dash._mark_loading()
    assert dash.surface.plotly.loading and dash.surface.map_pane.loading and dash.peaks.plot_pane.loading
    dash._refresh_surface()
    dash._refresh_peaks()
    assert not dash.surface.plotly.loading and not dash.peaks.plot_pane.loading
