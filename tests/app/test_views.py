"""Views: the data that would be sent to the browser equals vis_core's results, updated in place.

Reference values are computed in each test with vis_core's public functions (often a different
function than the view uses, e.g. responses_for_n for compare mode) or with closed forms (the
undamped fixed–free chain), never by calling the view's own helper.
"""

import html
import math
import re

import numpy as np
import pytest
from bokeh.events import Tap

import vis_core as vc
from stm_vis_app import results
from stm_vis_app.encoding import NAN_CODE
from stm_vis_app.page import Page
from stm_vis_app.wording import number

# Curves go to the browser as float32: 24-bit mantissa, relative rounding ≤ 2^-24 ≈ 6e-8 of the
# value (≤ 2e-4 dB at −3000 dB). 1.2e-7 allows that rounding on both the value and the reference.
F32_RTOL = 1.2e-7
# Same solver, different call path (single stage vs stage list): far below the float32 rounding.
DB_ATOL = 1e-9


def top(page):
    return page.views["bode"].sources[0].data


def exact_grid(page):
    """The Bode frequencies in float64 (what the view computed at; it sends them as float32)."""
    lo, hi = page.state.view.freq_range
    n = int(np.clip(400 * np.log10(hi / lo), 400, 4000))  # 400 points per decade
    f = np.logspace(np.log10(lo), np.log10(hi), n)
    np.testing.assert_allclose(top(page)["f"], f, rtol=F32_RTOL)
    return f


def test_bode_top_curve_is_vis_core_transmissibility(page):
    s = page.state.design.stack
    f = np.logspace(0, 4, 1600)  # 400 points per decade over the default 1 Hz – 10 kHz
    data = top(page)
    np.testing.assert_allclose(data["f"], f, rtol=F32_RTOL)
    np.testing.assert_allclose(data["db"], vc.transmissibility_db(s, f), rtol=F32_RTOL, atol=DB_ATOL)
    np.testing.assert_allclose(data["phase"], vc.phase_deg(s, f), rtol=F32_RTOL, atol=1e-6)
    assert data["db"].dtype == np.float32  # binary typed arrays, half of float64
    bode = page.views["bode"]
    assert bode.mag_lines[0].visible and not bode.mag_lines[1].visible


def test_bode_follows_a_change_in_place(page):
    bode = page.views["bode"]
    mag, phase, src0, renderers = bode.mag, bode.phase, bode.sources[0], len(bode.mag.renderers)
    page.state.design.submit(stiffness=2.0e4, damping=0.0, n=3)
    assert bode.mag is mag and bode.phase is phase and bode.sources[0] is src0
    assert len(mag.renderers) == renderers  # no glyph added: data-only update
    s = vc.Stack.uniform(3, 0.03, 2.0e4, 0.0)
    f = exact_grid(page)
    np.testing.assert_allclose(top(page)["db"], vc.transmissibility_db(s, f), rtol=F32_RTOL, atol=DB_ATOL)
    assert mag.x_range is phase.x_range  # linked x axes


def test_natural_frequency_markers_match_the_closed_form(page):
    # Undamped uniform fixed-free chain: f_k = (1/π)·√(K/M)·sin((2k−1)π/(2(2n+1))).
    page.state.design.submit(n=5, mass=0.1, stiffness=1e4, damping=0.0)
    k = np.arange(1, 6)
    expected = np.sqrt(1e4 / 0.1) / np.pi * np.sin((2 * k - 1) * np.pi / (2 * 11))
    # eigen-solver vs closed form: relative 1e-10 covers LAPACK rounding of a 5x5 problem.
    np.testing.assert_allclose(np.sort(page.views["bode"].natural_src.data["x"]), expected, rtol=1e-10)


def test_isolation_marker_and_target_line(page):
    page.state.view.submit(target_db=-100.0)
    bode = page.views["bode"]
    iso = vc.isolation_frequency(page.state.design.stack, -100.0)
    assert bode.target_span.location == -100.0
    assert bode.iso_span.visible and bode.iso_span.location == iso
    page.state.view.submit(freq_range=(1.0, iso / 2))  # off the plot: hidden, not drawn at the edge
    assert not bode.iso_span.visible


def test_fig6_stages_4_to_6(page):
    page.state.apply_preset("fig6")
    stack = vc.PAPER_CASES["fig6"].stack
    st = page.views["bode"].stage_src.data
    assert st["label"] == ["stage 4", "stage 5"]
    f = exact_grid(page)
    for i, stage in enumerate((3, 4)):
        np.testing.assert_allclose(st["db"][i], vc.transmissibility_db(stack, f, stage=stage), rtol=F32_RTOL, atol=DB_ATOL)
    np.testing.assert_allclose(top(page)["db"], vc.transmissibility_db(stack, f, stage=5), rtol=F32_RTOL, atol=DB_ATOL)


def test_compare_mode_overlays_n_values_like_figs_2_and_3(page):
    page.state.apply_preset("fig2")  # n = 4, compare 4, 6, 8
    bode = page.views["bode"]
    f = exact_grid(page)
    expected = vc.responses_for_n([6, 8], 0.03, 8.1e4, 5.0, f)  # independent vis_core path
    labels = [r.name for r in bode.mag_lines if r.visible]
    assert labels[1:] == ["n = 6", "n = 8"]
    for i in range(2):
        # responses_for_n may use the Chebyshev closed form; its rounding differs from the
        # continued fraction by far less than 1e-6 dB even at -300 dB; float32 adds its own.
        np.testing.assert_allclose(bode.sources[1 + i].data["db"], expected[i], rtol=F32_RTOL, atol=1e-6)
    page.state.view.submit(compare="off")
    assert sum(r.visible for r in bode.mag_lines) == 1
    assert len(bode.sources[1].data["f"]) == 0


def test_pinned_design_is_overlaid(page):
    before = page.state.design.stack
    page.state.pin_current()
    page.state.design.submit(n=3)
    bode = page.views["bode"]
    f = exact_grid(page)
    assert bode.mag_lines[1].visible and bode.mag_lines[1].name.startswith("pin 1")
    np.testing.assert_allclose(bode.sources[1].data["db"], vc.transmissibility_db(before, f), rtol=F32_RTOL, atol=DB_ATOL)


def test_tapping_the_map_shows_that_k_in_the_bode_view(page):
    m = page.views["map"]
    m.map._trigger_event(Tap(model=m.map, x=10.0, y=1234.5))  # what Bokeh does with the browser's tap
    assert page.state.view.k_selected == 1230.0  # the pointer's K to 3 significant digits, as the link writes it
    bode = page.views["bode"]
    line = [r for r in bode.mag_lines if r.visible][-1]
    assert line.name.startswith("K = 1230")
    i = bode.mag_lines.index(line)
    f = exact_grid(page)
    expected = vc.transmissibility_db(vc.Stack.uniform(6, 0.03, 1230.0, 5.0), f)
    np.testing.assert_allclose(bode.sources[i].data["db"], expected, rtol=F32_RTOL, atol=DB_ATOL)
    assert m.k_span.visible and m.k_span.location == 1230.0
    page.views["controls"].clear_k.clicks += 1
    assert page.state.view.k_selected is None and not m.k_span.visible


def decoded(codes, lo, step):
    out = lo + np.asarray(codes, dtype=float) * step
    out[np.asarray(codes) == NAN_CODE] = np.nan
    return out


def test_surface_sends_vis_core_surface_db(page):
    plot = page.views["surface"].plot
    k, f = np.logspace(0, 5, 150), np.logspace(0, 4, 300)
    assert plot.z.shape == (300, 150) and plot.z.dtype == np.uint16
    # log10(K), log10(f) on linear axes, float32: plotly would resample the log-spaced grid ~10x
    np.testing.assert_allclose(10.0 ** plot.x.astype(float), k, rtol=1e-6)  # float32 of log10: ±1.2e-7 in the exponent
    np.testing.assert_allclose(10.0 ** plot.y.astype(float), f, rtol=1e-6)
    expected = vc.surface_db(page.state.design.stack, k, f)
    # 16-bit codes over the grid's whole range: at most half a step off (stm_vis_app/encoding.py)
    np.testing.assert_allclose(decoded(plot.z, plot.zlo, plot.zstep), expected.T, rtol=0, atol=plot.zstep / 2 + 1e-9)
    assert plot.zstep < 0.1  # the −3000 … +40 dB of this grid at better than 0.1 dB
    img = page.views["map"].image_src.data
    np.testing.assert_allclose(decoded(img["image"][0], img["lo"][0], img["step"][0]), expected, rtol=0,
                               atol=img["step"][0] / 2 + 1e-9)
    assert plot.xticks["ticktext"][0] == "1" and plot.xticks["tickvals"][0] == 0.0  # decade labels in K, not log10


def test_surface_update_keeps_axes_and_sends_only_the_changed_array(page):
    plot = page.views["surface"].plot
    x, y = plot.x, plot.y
    page.state.design.submit(damping=50.0, n=4)
    assert plot.x is x and plot.y is y  # the grids did not change: not sent again
    k, f = np.logspace(0, 5, 150), np.logspace(0, 4, 300)
    np.testing.assert_allclose(decoded(plot.z, plot.zlo, plot.zstep), vc.surface_db(vc.Stack.uniform(4, 0.03, 1.0, 50.0), k, f).T,
                               rtol=0, atol=plot.zstep / 2 + 1e-9)


def test_the_surface_does_not_depend_on_the_design_k(page):
    plot = page.views["surface"].plot
    z0 = plot.z
    page.state.design.submit(stiffness=123.0)
    assert plot.z is z0  # nothing recomputed or sent


def test_map_ridge_is_fig5_main_peaks(page):
    k = np.logspace(0, 5, 150)
    peaks = vc.main_peak_frequencies(page.state.design.stack, k)
    ok = np.isfinite(peaks)
    assert ok.sum() > 10
    src = page.views["map"].ridge_src.data
    np.testing.assert_allclose(src["k"], k[ok], rtol=1e-12)  # logspace of the same ends: float rounding only
    np.testing.assert_allclose(src["f"], peaks[ok], rtol=1e-12)  # same function, same inputs


def test_map_image_spans_the_log_grid_edges(page):
    d = page.views["map"].image_src.data
    k = np.logspace(0, 5, 150)
    step = np.log10(k[1] / k[0])
    # half a log step beyond each end, so cell centres sit on the grid points (float rounding only)
    assert math.log10(d["y"][0]) == pytest.approx(math.log10(k[0]) - step / 2, abs=1e-12)
    assert math.log10(d["y"][0] + d["dh"][0]) == pytest.approx(math.log10(k[-1]) + step / 2, abs=1e-12)


def test_peak_trend_matches_vis_core(page):
    page.state.apply_preset("fig5")
    k = np.logspace(np.log10(page.state.view.k_range[0]), np.log10(page.state.view.k_range[1]), 41)
    trend = vc.peak_trend(vc.PAPER_CASES["fig5"].stack, k, [1.0, 10.0, 100.0])
    peaks = page.views["peaks"]
    for i in range(3):
        f = trend.peak_frequencies_hz[i]
        np.testing.assert_allclose(peaks.point_src[i].data["f"], f[np.isfinite(f)], rtol=1e-12)  # same inputs
    # Line I of Eq. 8 has slope 1/2 (mass–spring): the fit must find it within 0.01.
    assert peaks.drawn.fits[0].b == pytest.approx(0.5, abs=0.01)
    assert "I: C = 1" in peaks.legend_items[0].label.value
    assert f"{trend.fits[0].b:.4f}" in peaks.current_pane.object


def test_fit_table_gives_the_reason_where_ours_differs(page):
    table = html.unescape(page.views["peaks"].paper_pane.object)
    for r in vc.PAPER_CASES["fig5"].evaluate():
        assert r.claim.quantity in table
        if r.agrees is False:
            assert r.claim.note in table


def test_key_numbers_are_vis_core_values(page):
    stack, text = page.state.design.stack, page.views["keys"].numbers.object
    f1 = vc.natural_frequencies(stack)[0]
    iso = vc.isolation_frequency(stack, -120.0)
    assert f"{f1:.3g} Hz" in text
    assert f"{iso:.3g} Hz" in text
    assert f"{10 * iso / 1000:.3g} kHz" in text  # the paper's 10x head rule
    assert f"{stack.total_mass:.4g} kg" in text
    assert not page.views["keys"].paper.visible


@pytest.mark.parametrize("preset", ["fig2", "fig6"])  # Fig. 2's claims are negative dB
def test_the_paper_says_when_a_preset_is_active(page, preset):
    page.state.apply_preset(preset)
    keys = page.views["keys"]
    assert keys.paper.visible
    text = html.unescape(keys.paper.object)
    for r in vc.PAPER_CASES[preset].evaluate():
        assert r.claim.quantity in text
        if r.ours is not None and r.claim.paper_value is not None:
            assert number(r.ours, 4) in text and number(r.claim.paper_value, 4) in text
    cells = re.sub(r"<[^>]*>", " ", text.split("</style>")[-1])
    assert not re.search(r"(?<![\w.^])-\d", cells), cells  # a real minus sign, as everywhere on the page
    page.state.design.submit(damping=1.0)
    assert not keys.paper.visible


def test_bad_input_shows_a_plain_text_message_and_keeps_the_plots(page):
    before = top(page)["db"]
    controls = page.views["controls"]
    controls.k_entry.value = "-5"
    assert page.messages.error.visible
    assert page.messages.error_text.startswith("K (stiffness) cannot be -5:")
    assert page.state.design.stiffness == 8.1e4  # the design is the last good one
    assert top(page)["db"] is before
    controls.k_entry.value = "1000"  # the session keeps working
    assert not page.messages.error.visible and page.state.design.stiffness == 1000.0


def test_message_text_is_never_markup(page):
    nasty = "K = <img src=x onerror=alert(1)> *bold* [link](http://x) # heading & `code`"
    page.messages.show_error(nasty)
    shown = page.messages.error.object
    assert "<img" not in shown and html.escape(nasty) in shown  # escaped text in an HTML pane, no Markdown


def test_no_traceback_reaches_the_page(monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("solver exploded")

    page = Page()
    monkeypatch.setattr(results, "surface", boom)
    page.state.design.submit(damping=7.0)  # must not raise
    assert page.messages.error.visible
    assert "RuntimeError: solver exploded" in page.messages.error_text and "Traceback" not in page.messages.error_text
    monkeypatch.undo()
    page.state.design.submit(damping=8.0)
    assert page.scheduler.slots["surface"].drawn_revision == page.scheduler.revision
    page.close()


def test_status_reports_every_view_current(page):
    page.state.design.submit(n=4)
    sch = page.scheduler
    el = page.status.current
    assert el["revision"] == sch.revision == 1 and el["complete"] == 1 and not el["busy"]
    assert set(el["views"]) >= {"bode", "surface", "peaks", "keys", "map", "markers", "controls", "url"}
    assert all(v == 1 for v in el["views"].values())
    text = page.status.element.text  # what the page shows (app/README_TESTING.md)
    assert text.startswith('<span class="app-status-inner" data-revision="1" data-complete="1" ')
    assert 'data-bode="1"' in text and text.endswith('data-busy="false">up to date · revision 1</span>')


def _doc_with(*viewables):
    import panel as pn
    from bokeh.document import Document

    doc = Document()
    doc.add_root(pn.Column(*viewables).get_root(doc))
    return doc


def test_updates_send_data_not_new_figures(page):
    doc = _doc_with(page.root)
    before = {m.id for m in doc.models}
    events = []
    doc.on_change(events.append)
    page.state.design.submit(n=5, damping=20.0)
    page.state.view.submit(stages=[2, 3], compare="n values")
    page.state.design.submit(mass=0.2)
    page.state.view.submit(target_db=-100.0)
    after = {m.id for m in doc.models}
    assert after == before  # every update reused the same Bokeh models
    kinds = {type(e).__name__ for e in events}
    assert kinds <= {"ColumnDataChangedEvent", "ModelChangedEvent", "ColumnsStreamedEvent", "ColumnsPatchedEvent"}


def test_a_new_design_sends_only_the_changed_columns(page):
    doc = _doc_with(page.root)
    events = []
    doc.on_change(events.append)
    page.state.design.submit(mass=0.05)
    top_events = [e for e in events if type(e).__name__ == "ColumnDataChangedEvent" and e.model.name == "bode-src-0"]
    assert [sorted(e.cols) for e in top_events] == [["db", "phase"]]  # not the unchanged frequencies


def test_a_drag_draws_the_k_sweeps_coarse_and_the_release_refines_them(page):
    # While a slider is dragged the map, its ridge, the peak trend and the 3D surface use a quarter
    # of their K points (results.coarser); the release draws the full grids again.
    sched = page.scheduler
    sched.drag_step()
    page.state.design.submit(mass=0.05)
    s = page.state.design.stack
    k_coarse = np.logspace(0, 5, 38)  # (150 - 1) // 4 + 1 points over the same K axis
    peaks = vc.main_peak_frequencies(s, k_coarse)
    src = page.views["map"].ridge_src.data
    np.testing.assert_allclose(src["k"], k_coarse[np.isfinite(peaks)], rtol=1e-12)  # same ends: float rounding
    np.testing.assert_allclose(src["f"], peaks[np.isfinite(peaks)], rtol=1e-12)
    assert page.views["surface"].plot.z.shape == (300, 38)
    assert page.views["map"].image_src.data["image"][0].shape == (38, 300)
    assert page.views["peaks"].drawn.stiffness.size == 11  # 41 points: (41 - 1) // 4 + 1
    np.testing.assert_allclose(top(page)["db"], vc.transmissibility_db(s, exact_grid(page)), rtol=F32_RTOL,
                               atol=DB_ATOL)  # the Bode view is never coarse
    assert sched.busy  # coarse is not complete
    sched.drag_end()
    assert not sched.busy
    assert page.views["surface"].plot.z.shape == (300, 150)
    assert page.views["peaks"].drawn.stiffness.size == 41
    full = vc.main_peak_frequencies(s, np.logspace(0, 5, 150))
    np.testing.assert_allclose(page.views["map"].ridge_src.data["f"], full[np.isfinite(full)], rtol=1e-12)
