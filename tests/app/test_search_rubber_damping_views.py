"""Design search, rubber-from-measurements and damping-model views (no browser).

Search results are checked against an independent scan of the plotted points (the lightest
passing one) and the loaded design against the search result's own stack; rubber fits
against synthetic records with known K, C; damping against closed forms (the hysteretic single
stage peaks at √(1+η²)/η; the asymptotes are −20n and −40n dB/decade).
"""

from __future__ import annotations

import inspect
import math
import re
import threading

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app import scheduler as sch
from stm_vis_app.coerce import entry_text
from stm_vis_app.page import Page
from stm_vis_app.search_inputs import NO_MEASURED_RUBBER, RUBBER_CHOICES
from stm_vis_app.views import search as search_module
from stm_vis_app.views.registry import tabs
from stm_vis_app.views.rubber import use_in_design

RUBBER_PAPER = RUBBER_CHOICES[0]


def attr(html_text, name):
    m = re.search(rf"data-{name}='([^']*)'", html_text)
    assert m, html_text[:300]
    return m.group(1)


# -- search ------------------------------------------------------------------------------

@pytest.fixture
def page():
    p = Page()
    yield p
    p.close()


@pytest.fixture
def search(page):
    page.open_tab("search")
    return page.views["search"]


def test_search_points_and_lightest_passing(search):
    assert not search.best_item.visible  # no search yet: no star, no legend entry for it
    assert search.run()
    d = search.src.data
    assert len(d["mass"]) == 8 * 60  # default limits: 1..8 stages × 60 plate masses
    mass, status = np.asarray(d["mass"]), np.asarray(d["status"])
    passing = status == "passes"
    assert passing.any() and (status == "fails").any()
    lightest = mass[passing].min()  # independent of best_index: scan of what is plotted
    assert search.best_src.data["mass"] == [pytest.approx(lightest, rel=1e-12)]
    assert not search.load_best.disabled and search.best_item.visible
    # every passing point meets 120 dB at and above 800 Hz: check one with vis_core's Bode.
    r = search.result
    st = r.stack(r.best_index)
    f = np.geomspace(800.0, 1e5, 2000)
    assert vc.transmissibility_db(st, f).max() <= -120.0 + 1e-6  # 1e-6 dB: grid vs refined grid


def test_load_best_sets_the_design(search):
    search.run()
    r = search.result
    assert search.load_best_design()
    st = search.state.design.stack
    expected = r.stack(r.best_index)
    assert st.n == expected.n
    np.testing.assert_allclose(st.masses, expected.masses, rtol=1e-12)
    np.testing.assert_allclose(st.stiffnesses, 8.12e4)
    np.testing.assert_allclose(st.dampings, 3.5)


def test_head_mass_loads_per_stage(search):
    assert search.inputs_part.submit(head_mass_kg=0.5, max_stages=6, n_plate_masses=20)
    search.run()
    assert search.load_best_design()
    st = search.state.design.stack
    r = search.result
    assert search.state.design.mode == "per stage"
    assert st.masses[-1] == pytest.approx(r.plate_mass_kg[r.best_index] + 0.5, rel=1e-12)
    assert st.total_mass == pytest.approx(r.total_mass_kg[r.best_index], rel=1e-12)


def test_gap_noise_requirement_with_measured_rubber(search):
    s = search
    assert s.inputs_part.submit(rubber="measured")
    assert not s.run()  # nothing measured yet
    assert s.inputs_part.error == NO_MEASURED_RUBBER and s.run_state == "idle"  # a sentence, not "rubber cannot be 'measured'"
    assert s.inputs_part.submit(rubber="custom", stiffness=2e4, damping=1.0, requirement="gap noise", criterion="VC-E",
                           target_pm=10.0, max_stages=5, n_plate_masses=15)
    assert s.run()
    req = vc.GapNoiseRequirement("VC-E", 8000.0, 10.0, 10e-12)
    ref = vc.design_search(vc.RubberProperties(2e4, 1.0), req, vc.DesignLimits(max_stages=5, n_plate_masses=15))
    assert s.result.best_index == ref.best_index
    np.testing.assert_allclose(s.src.data["margin"], ref.margin_db, rtol=1e-12)


def test_search_inputs_are_validated(search):
    assert not search.inputs_part.submit(plate_min_kg=2.0, plate_max_kg=1.0)
    assert "lightest plate below the heaviest" in search.inputs_part.error
    box = search.widgets["max_stages"]  # a text entry: what was typed reaches the check and is named
    for typed, said in (("0", "0"), ("2.5", "2.5"), ("abc", "'abc'")):
        box.value = typed
        assert search.inputs_part.max_stages == 8  # the last good value is kept
        assert box.value == typed and "entry-refused" in box.css_classes  # the box keeps the text, marked
        assert f"max stages cannot be {said}: it takes an integer from 1 to 30." in search.inputs_part.error
        assert search.message.pane.visible
    box.value = "5"
    assert search.inputs_part.max_stages == 5 and "entry-refused" not in box.css_classes
    assert not search.load_best_design()  # nothing searched yet


def check_band_labels(r, labels, x, at_least, requirement_x=None):
    """Each "n = k" label sits on a plotted design with that n, at most one per band, and no two
    overlap in the plot's log–log frame (the label box of views/search.py, right or left of its
    design; the frame spans the designs and the requirement's line at ``requirement_x``)."""
    x = np.asarray(x, dtype=float)
    assert len(labels["text"]) >= at_least
    bands = []
    for lx, lm, text in zip(labels["x"], labels["mass"], labels["text"]):
        j = np.nonzero((x == lx) & (r.total_mass_kg == lm))[0]
        assert j.size == 1 and text == f"n = {int(r.n_stages[j[0]])}"
        bands.append((int(r.rubber_index[j[0]]), int(r.n_stages[j[0]])))
    assert len(set(bands)) == len(bands)
    ok = np.isfinite(x)
    lx, lm = np.log10(x[ok]), np.log10(r.total_mass_kg[ok])
    x_lo, x_hi = lx.min(), lx.max()
    if requirement_x is not None:
        x_lo, x_hi = min(x_lo, np.log10(requirement_x)), max(x_hi, np.log10(requirement_x))
    u = (np.log10(labels["x"]) - x_lo) / (x_hi - x_lo)
    v = (np.log10(labels["mass"]) - lm.min()) / (lm.max() - lm.min())
    w, h = search_module.BAND_LABEL_BOX
    left = np.where(np.asarray(labels["align"]) == "right", u - w, u)  # a right-aligned label ends at its design
    assert set(labels["align"]) <= {"left", "right"}
    for a in range(len(u)):
        assert -1e-12 <= left[a] and left[a] + w <= 1.0 + 1e-12 and v[a] + h <= 1.0 + 1e-12  # within the plot
        for b in range(a):
            assert abs(left[a] - left[b]) >= w - 1e-12 or abs(v[a] - v[b]) >= h - 1e-12


def test_search_over_several_rubbers(search):
    """The rubber and "also search" materials: one search, every design on each rubber, the points
    marked by rubber, each band labelled with its n, a row per rubber, and "load" takes the best's rubber."""
    s = search
    assert s.inputs_part.submit(rubber="custom", stiffness=3e4, damping=2.0, max_stages=6, n_plate_masses=10)
    s.widgets["materials"].value = ["viton_ligo_hysteretic", "viton_toroidal_oliva1992"]
    assert s.inputs_part.materials == "viton_toroidal_oliva1992,viton_ligo_hysteretic"  # the list's own order
    assert s.run()
    r = s.result
    assert [vc.design_space.rubber_label(x) for x in r.rubbers] == ["custom", RUBBER_CHOICES[0], RUBBER_CHOICES[1]]
    ref = vc.design_search([vc.RubberProperties(3e4, 2.0), vc.MATERIALS["viton_toroidal_oliva1992"],
                            vc.MATERIALS["viton_ligo_hysteretic"]], vc.AttenuationRequirement(),
                           vc.DesignLimits(max_stages=6, n_plate_masses=10))
    np.testing.assert_array_equal(r.margin_db, ref.margin_db)  # the same search through vis_core
    d = s.src.data
    assert len(d["x"]) == 3 * 6 * 10 and set(d["marker"]) == set(search_module.RUBBER_MARKERS)
    assert d["rubber"][0] == "custom" and d["rubber"][-1] == RUBBER_CHOICES[1]
    np.testing.assert_array_equal(d["x"], r.isolation_frequency_hz)  # attenuation: x is the isolation frequency
    labels = s.band_src.data
    check_band_labels(r, labels, d["x"], at_least=12, requirement_x=800.0)
    assert [i.visible for i in s.rubber_items] == [True, True, True]
    assert [getattr(i.label, "value", i.label) for i in s.rubber_items] == ["custom", RUBBER_CHOICES[0], RUBBER_CHOICES[1]]
    assert s.req_src.data["x"] == [800.0, 800.0] and "800 Hz" in s.req_item.label.value
    html_text = s.summary.object
    assert html_text.count("<tr>") == 1 + 3 and "3 rubbers" in html_text and attr(html_text, "rubbers") == "3"
    best = r.best_index
    assert attr(html_text, "best-rubber") == r.rubber_labels[best]
    lightest = min(r.total_mass_kg[r.passes])  # the best of all rubbers, by an independent scan
    assert r.total_mass_kg[best] == lightest
    assert s.load_best_design()
    rub = r.rubber_of(best)
    st = s.state.design.stack
    assert st.stiffnesses[0] == rub.stiffness and st.dampings[0] == rub.damping and st.loss_factors[0] == rub.loss_factor
    # the rubber also ticked under "also search" counts once
    assert s.inputs_part.submit(rubber=RUBBER_CHOICES[1])
    assert [x.name for x in s.inputs_part.rubbers()] == [RUBBER_CHOICES[1], RUBBER_CHOICES[0]]


def test_gap_noise_plot_shows_the_gap_rms(search):
    s = search
    assert s.inputs_part.submit(requirement="gap noise", criterion="VC-E", target_pm=10.0, max_stages=5, n_plate_masses=8)
    assert s.run()
    r = s.result
    rms = np.array([vc.noise_budget(r.stack(i), "VC-E", 8000.0, 10.0).gap_rms for i in range(0, len(r), 7)]) * 1e12
    # the plotted x is the gap rms: the design search's against vis_core.noise_budget's own grid (≤ 1e-4)
    np.testing.assert_allclose(np.asarray(s.src.data["x"])[::7], rms, rtol=1e-4)
    assert s.fig.xaxis[0].axis_label.startswith("gap rms [pm] on VC-E") and "isolation" not in s.fig.xaxis[0].axis_label
    assert s.req_src.data["x"] == [pytest.approx(10.0)] * 2 and "10 pm" in s.req_item.label.value
    check_band_labels(r, s.band_src.data, s.src.data["x"], at_least=1, requirement_x=10.0)
    assert not any(i.visible for i in s.rubber_items)  # one rubber: no marker key
    assert "gap rms" in s.summary.object


def test_materials_in_links_and_design_files():
    from stm_vis_app import persistence
    from stm_vis_app.session_state import SessionState

    a = SessionState()
    assert a.search.submit(materials="viton_ligo_hysteretic")
    query = persistence.query_of(a)
    assert "s_mat=viton_ligo_hysteretic" in query
    b = SessionState()
    assert persistence.apply_query(b, query) == [] and b.search.materials == "viton_ligo_hysteretic"
    c = SessionState()
    assert persistence.load_json(c, persistence.to_json(a)) and c.search.materials == "viton_ligo_hysteretic"
    bad = SessionState()
    messages = persistence.apply_query(bad, "s_mat=viton_ligo_hysteretic,granite")
    assert len(messages) == 1 and "also search" in messages[0] and "granite" in messages[0]
    assert bad.search.materials == ""  # refused: the last good value (the default) is kept
    assert not bad.search.submit(materials="x" * 500) and "also search" in bad.search.error


class FakeDoc:
    """Records next-tick callbacks like a Bokeh Document, and the threads that added callbacks other
    than the view runner (a coroutine, added on the event loop's thread by every change)."""

    def __init__(self):
        self.callbacks, self.threads = [], set()
        self.lock = threading.Lock()

    def add_next_tick_callback(self, cb):
        with self.lock:
            self.callbacks.append(cb)
            if not inspect.iscoroutinefunction(cb):
                self.threads.add(threading.get_ident())

    def run_all(self):
        while self.callbacks:
            with self.lock:
                cb = self.callbacks.pop(0)
            result = cb()
            if inspect.iscoroutine(result):  # the view runner (tested in test_scheduler.py), not run here
                result.close()


def served_search(pool):
    """A page's search tab as served: a stand-in document, the given worker pool."""
    p = Page()
    p.open_tab("search")
    doc = FakeDoc()
    p.doc = p.scheduler.doc = doc
    p.scheduler.pool = pool
    return p, p.views["search"], doc


def wait_for(cond, doc, seconds=60.0):
    deadline = threading.Event()
    for _ in range(int(seconds / 0.05)):
        doc.run_all()
        if cond():
            return True
        deadline.wait(0.05)
    return False


def test_threaded_search_reports_back_through_next_tick():
    p, search, doc = served_search(sch.WorkerPool(threads=1))
    try:
        assert search.inputs_part.submit(n_plate_masses=200)  # big enough for several progress steps
        assert search.run()
        assert search.run_state == "running" and search.run_button.disabled
        assert not search.run()  # a second search is refused while one runs
        assert wait_for(lambda: search.run_state != "running", doc)
        doc.run_all()
        assert search.run_state == "done" and search.runs == 1
        assert threading.get_ident() not in doc.threads  # callbacks came from the worker thread
        assert search.progress.value == 100 and not search.progress.visible
        assert attr(search.summary.object, "state") == "done"
    finally:
        p.close()


# -- rubber --------------------------------------------------------------------------------

K_TRUE, C_TRUE, M_RING = 8.12e4, 3.5, 0.1


def load_csv(noise=0.0, seed=1):
    rng = np.random.default_rng(seed)
    force = np.linspace(1.0, 12.0, 12)  # the paper's loads up to 12 N
    defl_mm = (force / K_TRUE + 5e-6) * 1e3 + rng.normal(0, noise, force.size)
    rows = "\n".join(f"{f:.6g}, {d:.9g}" for f, d in zip(force, defl_mm))
    return f"# viton ring\nforce_N, deflection_mm\n{rows}\n".encode(), force, defl_mm * 1e-3


def ringdown_csv():
    sigma = C_TRUE / (2 * M_RING)
    wn = math.sqrt(K_TRUE / M_RING)
    wd = math.sqrt(wn**2 - sigma**2)
    t = np.arange(0, 0.15, 1 / 50_000)  # 50 kHz sampling, ~21 cycles of 143 Hz
    x = 20.0 * np.exp(-sigma * t) * np.cos(wd * t) + 3.0  # µm, with an offset
    rows = "\n".join(f"{a:.8g}, {b:.8g}" for a, b in zip(t, x))
    return f"time_s, displacement_um\n{rows}\n".encode()


def rubber_tab(page):
    page.open_tab("rubber")
    return page.views["rubber"], page.state.rubber


def test_stiffness_from_upload_and_fit_line(page):
    v, r = rubber_tab(page)
    # before any file, the plots say what they wait for, with no legend of empty series
    for fig in (v.load_fig, v.ring_fig):
        assert not fig.legend[0].visible and v.placeholders[fig].visible and "No " in v.placeholders[fig].text
    body, force, defl = load_csv(noise=2e-5)
    assert r.load_file(body, "ring.csv")
    assert v.load_fig.legend[0].visible and not v.placeholders[v.load_fig].visible
    assert v.placeholders[v.ring_fig].visible  # the ring-down still waits for its file
    # independent least squares of the noisy deflection on the exact loads: δ = δ0 + F/K
    d_slope, d0 = np.polyfit(force, defl, 1)
    k = 1.0 / d_slope
    assert r.stiffness_fit.stiffness == pytest.approx(k, rel=1e-9)
    assert attr(v.results.object, "k") and float(attr(v.results.object, "k")) == pytest.approx(k, rel=1e-7)
    # the drawn line is F = K(δ − δ0), the same line as δ = δ0 + F/K
    xs = np.asarray(v.load_fit_src.data["x"]) * 1e-3
    # scipy's linregress vs numpy's polyfit: two least-squares solvers, agreeing to ~1e-8 N on 1–12 N.
    np.testing.assert_allclose(v.load_fit_src.data["y"], k * (xs - d0), rtol=1e-7, atol=1e-6)
    assert "±" in v.results.object


def test_ringdown_gives_c_and_eta_and_use_in_design(page):
    design = page.state.design
    v, r = rubber_tab(page)
    assert r.ring_file(ringdown_csv(), "ring-down.csv")
    fit = r.ringdown_fit
    # Exact record: the damped-sine fit recovers C = 2Mσ (to 0.5 % asserted; peak picking on 50 kHz
    # samples), and the paper's two-point formula too.
    assert fit.damping == pytest.approx(C_TRUE, rel=5e-3)
    assert r.paper_c == pytest.approx(C_TRUE, rel=5e-3)
    zeta = C_TRUE / (2 * math.sqrt(K_TRUE * M_RING))
    assert fit.loss_factor == pytest.approx(2 * zeta, rel=5e-3)
    # envelope drawn over the data: at each fitted cycle the upper envelope is offset + amplitude
    t_env, up = np.asarray(v.ring_env_src.data["t"]), np.asarray(v.ring_env_src.data["upper"])
    for tp, a in zip(fit.peak_times[:3], fit.peak_amplitudes[:3]):
        # drawn in the file's unit (µm, offset 3 µm); 2 %: a cycle's amplitude scatters about the fit
        assert np.interp(tp, t_env, up) == pytest.approx(3.0 + a * 1e6, rel=0.02)
    assert not v.use.disabled
    body, *_ = load_csv()
    r.load_file(body, "ring.csv")
    assert use_in_design(page.state)
    # the fit to 3 significant digits, what the sidebar's boxes then show: within half a unit of
    # the third digit (0.5 %)
    assert design.stiffness == pytest.approx(r.stiffness_fit.stiffness, rel=5e-3) and design.stiffness == float(
        f"{r.stiffness_fit.stiffness:.3g}")
    assert design.damping == pytest.approx(fit.damping, rel=5e-3) and design.loss_factor == 0.0
    v.damping_model.value = "hysteretic"
    assert use_in_design(page.state)
    assert design.damping == 0.0 and design.loss_factor == float(f"{fit.loss_factor:.3g}")


@pytest.mark.parametrize(
    "body, words",
    [
        (b"force_N, deflection_mm\n1, 0.01\n2, zero\n3, 0.03\n", ["line 3", "zero"]),
        (b"force, deflection\n1, 0.01\n2, 0.02\n3, 0.03\n", ["unit of the force column"]),
        (b"force_lb, deflection_mm\n1, 0.01\n2, 0.02\n3, 0.03\n", ["unknown unit"]),
        (b"force_N, deflection_mm\n1, 0.01\n", ["at least 3"]),
        (b"\x00\x01\x02binary", ["binary"]),
    ],
    ids=["text", "no-unit", "bad-unit", "too-few", "binary"],
)
def test_bad_rubber_files_keep_the_previous_measurement(page, body, words):
    v, r = rubber_tab(page)
    good, *_ = load_csv()
    r.load_file(good, "good.csv")
    before = r.stiffness_fit
    assert not r.load_file(body, "<i>bad</i>.csv")
    assert r.stiffness_fit is before and r.error_count == 1
    msg = v.message.pane.object
    for w in words:
        assert w in msg, msg
    assert "<i>" not in msg and "&lt;i&gt;" in msg  # markup escaped


def test_a_refused_rubber_file_is_one_sentence_also_when_new_units_reread_it(page):
    v, r = rubber_tab(page)
    body = b"force, deflection\n1, 12.3\n2, 24.6\n3, 36.9\n"
    assert not r.load_file(body, "x.csv")  # no units in the header, none chosen
    first = r.error
    assert first.startswith("File 'x.csv' could not be used: ") and first.endswith("The previous measurement is kept.")
    assert ".." not in first and "cannot be" not in first, first
    good, *_ = load_csv()
    assert r.load_file(good, "good.csv")
    assert r.error == ""  # the file that was refused is answered by the next one read
    r.load_bytes, r.load_name = body, "x.csv"  # a file kept, then a unit that cannot read it
    assert not r.submit(force_unit="N")
    assert r.error.startswith("File 'x.csv' could not be used: ") and r.error.endswith("kept.") and ".." not in r.error, r.error


def test_an_unknown_material_in_a_link_is_named_with_the_list(search):
    assert not search.inputs_part.submit(materials="viton,nope")
    err = search.inputs_part.error
    assert err.startswith("also search cannot be 'viton':")
    for key, label in search_module.MATERIAL_CHOICES.items():  # every key with the name the page shows for it
        assert f"{key} for {label}" in err, err


def test_the_best_design_label_fits_beside_its_star_on_a_phone(monkeypatch):
    """The star's label is placed where it fits in the plot's width (estimated for a phone's
    ≈ 235 px plot area): right of the star, left of it, or centred above it when it is too long
    for either side."""
    r = type("R", (), dict(best_index=1, n_stages=np.array([3, 4, 5]), total_mass_kg=np.array([1.0, 1.68, 3.0]),
                          rubbers=[None], rubber_labels=["a"] * 3))()
    assert search_module.best_label_text(r) == "n = 4, 1.68 kg"
    for u_best, char_width, place in ((0.05, None, "right"), (0.97, None, "left"), (0.5, 0.05, "above")):
        x = np.array([1.0, 10 ** (2 * u_best), 100.0])  # two decades: u = log10(x) / 2
        monkeypatch.setattr(search_module, "x_of", lambda result, req, x=x: (x, ""))
        if char_width:  # a label longer than half the plot (0.03 + 14 × 0.05 of its width)
            monkeypatch.setattr(search_module, "LABEL_CHAR_WIDTH", char_width)
        box, where = search_module.best_label_box(r)
        assert where == place, (u_best, box, where)
        assert -1e-12 <= box[0] and box[1] <= 1 + 1e-12, (u_best, box, where)  # inside the plot


def test_unit_chosen_in_page_rereads(page):
    v, r = rubber_tab(page)
    body = b"force, deflection\n1, 12.3\n2, 24.6\n3, 36.9\n4, 49.3\n"
    assert not r.load_file(body, "x.csv")
    v.force_unit.value = "N"
    v.defl_unit.value = "um"
    assert r.load_file(body, "x.csv")
    # deflection (the noisy reading) on force: K = 1/slope
    assert r.stiffness_fit.stiffness == pytest.approx(1 / np.polyfit([1, 2, 3, 4], [12.3e-6, 24.6e-6, 36.9e-6, 49.3e-6], 1)[0], rel=1e-9)
    v.defl_unit.value = "mm"  # re-read: 1000× the deflection → K / 1000
    assert r.stiffness_fit.stiffness == pytest.approx(1 / np.polyfit([1, 2, 3, 4], [12.3e-3, 24.6e-3, 36.9e-3, 49.3e-3], 1)[0], rel=1e-9)


# -- damping -------------------------------------------------------------------------------

def test_damping_single_stage_hysteretic_peak_closed_form(page):
    page.state.design.submit(n=1, mass=0.1, stiffness=1e4, damping=0.0, loss_factor=0.1)
    page.open_tab("damping")
    v = page.views["damping"]
    # hysteretic single stage: peak √(1+η²)/η = 10.05 (20.04 dB) at r = 1.
    assert float(attr(v.table.object, "hysteretic-peak-db")) == pytest.approx(20 * math.log10(math.sqrt(1.01) / 0.1), abs=1e-3)
    f = np.asarray(v.src.data["f"])
    hyst = vc.Stack.uniform(1, 0.1, 1e4, 0.0, 0.1)
    np.testing.assert_allclose(v.src.data["hysteretic"], vc.transmissibility_db(hyst, f), atol=1e-9)


def test_damping_slopes_of_the_default_design(page):
    page.open_tab("damping")  # n = 6, viscous C = 5
    v = page.views["damping"]
    # Top decade far above K/(2πC): viscous −20n, hysteretic −40n, within 1 dB/decade.
    assert float(attr(v.table.object, "viscous-slope")) == pytest.approx(-120.0, abs=1.0)
    assert float(attr(v.table.object, "hysteretic-slope")) == pytest.approx(-240.0, abs=1.0)
    f = np.asarray(v.src.data["f"])
    visc = vc.Stack.uniform(6, 0.03, 8.1e4, 5.0)
    np.testing.assert_allclose(v.src.data["viscous"], vc.transmissibility_db(visc, f), atol=1e-9)
    assert v.crossover.visible and v.crossover.location == pytest.approx(8.1e4 / (2 * math.pi * 5.0))

    # what the table shows writes negative numbers with a real minus sign, as the key strip does
    shown = re.sub(r"<[^>]*>", " ", v.table.object.split(">", 1)[1])  # the cells, not the data-* attributes
    assert not re.search(r"(?<![\w.])-\d", shown), shown
    assert "−120 dB/decade (−20n)" in shown and "−240 dB/decade (−40n)" in shown, shown


# -- the tabs together ----------------------------------------------------------------------

def test_tabs_are_registered_in_order():
    assert [t.title for t in tabs()] == ["Stack design", "Floor to tip: noise budget", "Design search",
                                          "Rubber from measurements", "Hysteretic vs viscous",
                                          "Whole instrument: chain and feedback", "Measured transmissibility"]


def test_a_hidden_tab_is_not_computed_until_it_is_opened(page):
    page.scheduler.doc = None  # as without a server: every due view drawn at once
    page.state.design.submit(n=4)
    assert "budget" not in page.views  # never opened: never built
    page.open_tab("budget")
    assert page.scheduler.slots["budget"].drawn_revision == page.scheduler.revision
    assert page.views["budget"].drawn.stack_transmissibility.size > 0
    page.open_tab("design")
    page.state.design.submit(n=5)
    assert page.scheduler.slots["budget"].drawn_revision < page.scheduler.revision  # hidden again: not redrawn
    assert not page.scheduler.busy  # and not waited for


def test_search_shows_the_rubber_it_will_use_and_the_closest_design(search):
    s = search
    d = s.state.design
    s.widgets["rubber"].value = "current design"
    assert s.widgets["stiffness"].value == entry_text(d.stiffness) and s.widgets["damping"].value == entry_text(d.damping)
    assert s.inputs_part.stiffness == 8.12e4  # the custom values are untouched
    s.widgets["rubber"].value = "custom"
    assert s.widgets["stiffness"].value == "81200"
    # VC-C with an 8 kHz head: no viton stack within 5 kg passes (README); the summary names the closest.
    assert s.inputs_part.submit(rubber=RUBBER_PAPER, requirement="gap noise", n_plate_masses=12)
    s.run()
    assert s.result.best_index is None and "Closest within the mass limit" in s.summary.object
    assert not s.best_item.visible  # nothing passes: the legend names no "lightest passing" star
    r = s.result
    best_margin = max(m for m, ok in zip(r.margin_db, r.feasible) if ok)
    assert f"{best_margin:+.1f} dB".replace("-", "\u2212") in s.summary.object  # a real minus, as the page writes


def test_large_search_runs_in_a_child_process(search, monkeypatch):
    sv = search_module
    from stm_vis_app import search_worker

    calls = []
    real = search_worker.search_in_process
    monkeypatch.setattr(search_worker, "search_in_process", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(sv, "PROCESS_COST", 0)  # every search counts as large
    doc = FakeDoc()
    search.session.doc = doc
    search.session.scheduler.pool = sch.WorkerPool(threads=1)
    assert search.inputs_part.submit(max_stages=4, n_plate_masses=10)
    assert search.run()
    for _ in range(1200):  # up to 60 s: the first child process starts the forkserver
        doc.run_all()
        if search.run_state != "running":
            break
        threading.Event().wait(0.05)
    doc.run_all()
    assert calls == [1] and search.run_state == "done"
    ref = vc.design_search(vc.RubberProperties(8.12e4, 3.5), vc.AttenuationRequirement(),
                           vc.DesignLimits(max_stages=4, n_plate_masses=10))
    np.testing.assert_array_equal(search.result.margin_db, ref.margin_db)  # same code, same inputs: bit-equal
    assert search.result.best_index == ref.best_index


# -- work bounded per session and per worker ------------------------------------------------

def test_one_search_per_session_and_a_bounded_number_per_worker():
    pool = sch.WorkerPool(threads=1, max_searches=1)
    a, sa, da = served_search(pool)
    b, sb, db = served_search(pool)
    try:
        assert sa.inputs_part.submit(n_plate_masses=200, max_stages=12)  # long enough to overlap
        assert sa.run()
        assert not sa.run() and "already running" in sa.inputs_part.error  # one per session
        assert not sb.run()  # the worker's only search slot is taken: refused at once, no queue
        assert "busy" in sb.inputs_part.error and "try again" in sb.inputs_part.error
        assert sb.run_state == "idle"
        assert wait_for(lambda: sa.run_state == "done", da)
        assert wait_for(lambda: not pool.searches, da)  # the slot is free again
        assert sb.run()
        assert wait_for(lambda: sb.run_state == "done", db)
    finally:
        a.close()
        b.close()


def test_a_search_is_cancelled_when_its_session_ends(caplog):
    pool = sch.WorkerPool(threads=1, max_searches=1)
    p, s, doc = served_search(pool)
    assert s.inputs_part.submit(n_plate_masses=400, max_stages=20)  # seconds of work (cost < PROCESS_COST: a thread)
    progress = []
    real = s._progress
    s._progress = lambda done, total: progress.append(done) or real(done, total)
    assert s.run()
    assert wait_for(lambda: progress, doc)  # it is running
    with caplog.at_level("INFO", logger="stm_vis.app"):
        p.close()
        assert wait_for(lambda: not pool.searches, doc, seconds=30)  # the slot is given back ...
    # ... because the search stopped (a search that ran to its end would log no cancellation)
    assert any("cancelled" in r.getMessage() for r in caplog.records)
    assert s.runs == 0 and s.result is None  # and nothing was drawn for the closed session


def test_a_search_in_a_child_process_is_terminated_when_its_session_ends(monkeypatch):
    import multiprocessing

    monkeypatch.setattr(search_module, "PROCESS_COST", 0)  # every search in a child process
    pool = sch.WorkerPool(threads=1, max_searches=1)
    p, s, doc = served_search(pool)
    assert s.inputs_part.submit(n_plate_masses=400, max_stages=30)
    assert s.run()
    assert wait_for(lambda: any(c.is_alive() for c in multiprocessing.active_children()), doc, seconds=60)
    p.close()
    assert wait_for(lambda: not pool.searches, doc, seconds=20)
    assert wait_for(lambda: not any(c.is_alive() for c in multiprocessing.active_children()), doc, seconds=20)




def test_button_handlers_run_in_a_tick_of_the_document(page, monkeypatch):
    """A click queues its handler with SessionScheduler.call_soon (a locked tick when served)
    instead of running it inside Panel's event callback."""
    queued = []
    monkeypatch.setattr(page.scheduler, "call_soon", queued.append)
    for tab in ("search", "rubber", "measured"):
        page.open_tab(tab)
    s = page.views["search"]
    buttons = [s.run_button, s.load_best, page.views["rubber"].use, page.views["measured"].use,
               page.views["measured"].remove, page.views["controls"].undo, page.views["controls"].pin]
    for b in buttons:
        b.clicks += 1
    assert len(queued) == len(buttons) and s.run_state == "idle"  # nothing ran inside the click
    queued[0]()  # the tick: the search runs (synchronously here, without a server)
    assert s.run_state == "done" and s.result is not None


def test_rubber_and_measured_legends_sit_below_their_plots(page):
    """Inside the plot area a legend covered the ring-down record (it fills its frame) and the
    histogram's bars: each legend of these tabs is laid out below its plot."""
    for tab in ("rubber", "measured"):
        page.open_tab(tab)
    figs = [page.views["rubber"].load_fig, page.views["rubber"].ring_fig, page.views["measured"].bode, page.views["measured"].resid,
            page.views["measured"].hist]
    for fig in figs:
        legends = [r for r in fig.renderers + fig.center + fig.below if type(r).__name__ == "Legend"]
        assert legends and all(lg in fig.below for lg in legends), fig.name
        assert all(item.label for lg in legends for item in lg.items)
    assert len(page.views["measured"].hist.title.text) <= 40  # a longer title was cut on a phone


# -- robust search: ranked by the probability of passing with real rubber ------------------------

def test_robust_search_on_the_page_is_vis_cores(search):
    """Ticked, the search runs vis_core.robust_design_search with the page's spread: its
    probabilities exactly (same seed, same draws), "passes" = P(pass) ≥ the required probability,
    the star on the lightest such design, and the legend, hover and summary saying so."""
    s = search.inputs_part
    for name in search_module.ROBUST_FIELDS:  # hidden until ticked
        assert not search.widgets[name].visible
    assert s.submit(robust=True, k_spread_pct=15.0, c_spread_pct=25.0, spread_distribution="uniform", draws=200,
                    min_probability_pct=90.0, n_plate_masses=20, max_stages=7)
    assert all(search.widgets[name].visible for name in search_module.ROBUST_FIELDS)
    assert search.run()
    rr = search.robust
    ref = vc.robust_design_search(s.rubbers(), vc.ParameterSpread(15.0, 25.0, "uniform"), s.requirement_object(),
                                  s.limits(), draws=200, min_probability=0.9)
    assert np.array_equal(rr.probability, ref.probability, equal_nan=True)  # the same computation: exact
    r = search.result
    assert np.array_equal(r.passes, ref.meets) and r.best_index == ref.best_index is not None
    assert np.any(ref.search.passes & ~ref.meets)  # a design passing nominally fails the 90 % rule (seeded draws)
    status = np.asarray(search.src.data["status"])
    assert np.array_equal(status == "passes", ref.meets)
    assert [i.label.value for i in search.status_items] == ["P(pass) ≥ 90 %", "P(pass) < 90 %", "too heavy"]
    i = ref.best_index
    assert search.src.data["p_text"][i] == search_module.percent(ref.probability[i])
    assert ("P(pass)", "@p_text") in search.hover.tooltips
    text = re.sub(r"<[^>]+>", " ", search.summary.object)
    assert f"P(pass) {search_module.percent(ref.probability[i])}" in text and "K ±15 %, C/η ±25 %, uniform" in text
    assert search.best_src.data["mass"] == [pytest.approx(float(r.total_mass_kg[i]), rel=1e-12)]
    # untick: the nominal search again, and the legend says "passes"
    assert s.submit(robust=False) and search.run()
    assert search.robust is None and [i.label.value for i in search.status_items][0] == "passes"
    assert "P(pass)" not in search.summary.object and ("P(pass)", "@p_text") not in search.hover.tooltips


def test_a_robust_search_too_large_is_refused_before_it_starts(search):
    s = search.inputs_part
    assert s.submit(robust=True, draws=2000, n_plate_masses=400, max_stages=30)
    assert not search.run() and search.run_state == "idle" and search.result is None
    assert ("Monte Carlo draws a design cannot be 2000: it takes at most 1666 for 12000 designs"
            in s.error)  # 400 masses × 30 stages; 2e7 // 12000 = 1666
    for typed in ("0", "5000", "abc"):  # the box names what was typed and keeps the last good value
        search.widgets["draws"].value = typed
        assert s.draws == 2000 and "Monte Carlo draws a design cannot be" in s.error


@pytest.mark.parametrize("p, text", [(0.0, "0 %"), (1.0, "100 %"), (0.95, "95 %"), (0.9725, "97.2 %"),
                                     (0.9995, "99.95 %"), (0.0005, "0.05 %")])
def test_probabilities_are_written_as_percent(p, text):
    assert search_module.percent(p) == text
