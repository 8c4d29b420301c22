"""The design-search plot in odd cases (no browser): its log ticks over many decades and narrow
frames, the "n = k" labels when the requirement's line stands far from the designs, and the
summary's sentences when nothing passes.

The ticks are views/search.py's :func:`log_ticks`, the Python twin of the browser's ticker
(tests/browser/test_tick_labels.py checks that the browser draws the same labels, and that
Bokeh's own label boxes do not overlap). The odd case: a gap target of 0.0001 pm, the smallest
the box takes, on VC-C: the designs' gap rms are 20-110 pm, six decades right of the target.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from stm_vis_app.page import Page
from stm_vis_app.views import search as sv

#: The plot's x range in the odd case, as Bokeh pads it (5 % of the log span a side): 0.0001 pm
#: to 110 pm.
EXTREME = (10 ** (-4 - 0.3), 10 ** (2.04 + 0.3))
#: Plot frames [px]: a 390 px phone's (≈ 235), a 1024 px laptop's and a 1400 px desktop's (≈ 700).
FRAMES = (225.0, 235.0, 600.0, 700.0)


def shown(ticks, start, end):
    lo, hi = math.log10(start), math.log10(end)
    return [v for v in ticks if lo - 1e-9 <= math.log10(v) <= hi + 1e-9]


def check_fits(t, start, end, px):
    """Neighbouring labels are apart by at least their estimated half widths and the gap."""
    s = shown(t["ticks"], start, end)
    per_decade = px / math.log10(end / start)
    for p, q in zip(s, s[1:]):
        need = (sv.tick_label_px(sv.tick_text(p)) + sv.tick_label_px(sv.tick_text(q))) / 2 + sv.TICK_GAP_PX[0]
        assert math.log10(q / p) * per_decade >= need, (p, q, px)


@pytest.mark.parametrize("px", FRAMES)
def test_many_decades_have_labels_that_fit(px):
    start, end = EXTREME
    t = sv.log_ticks(start, end, px)
    s = shown(t["ticks"], start, end)
    exps = [math.log10(v) for v in s]
    assert all(e == pytest.approx(round(e), abs=1e-12) for e in exps)  # decades only over 6.6 decades
    check_fits(t, start, end, px)
    decades = range(math.ceil(math.log10(start)), math.floor(math.log10(end)) + 1)
    # every decade shown is within one decade of a label: no stretch of the axis goes unlabelled
    assert all(min(abs(d - round(e)) for e in exps) <= 1 for d in decades), (px, s)
    if px >= 600:  # room for every decade
        assert [round(e) for e in exps] == list(decades)
    else:  # a phone: every other decade ("0.0001" and "0.001" need ≈ 45 px, a decade has 35)
        assert [round(e) for e in exps] == [-4, -2, 0, 2]
    # minor ticks mark the decades left unlabelled; majors and minors never coincide
    assert not set(t["ticks"]) & set(t["minor_ticks"])
    assert all(10.0 ** d in t["ticks"] + t["minor_ticks"] for d in decades)


def test_the_labels_of_the_odd_case_are_the_pages_numbers():
    t = sv.log_ticks(*EXTREME, 700.0)
    assert [sv.tick_text(v) for v in shown(t["ticks"], *EXTREME)] == ["0.0001", "0.001", "0.01", "0.1", "1", "10", "100"]
    assert sv.tick_text(1e-5) == "1×10⁻⁵" and sv.tick_text(1e4) == "10000"  # no "10,000", no "1e-05"


@pytest.mark.parametrize("start, end", [(1e-6, 1e6), (1e-3, 1e9), (0.5, 2e5)])
def test_a_phone_takes_fewer_decades_as_the_span_grows(start, end):
    """12 decades on a phone: every 3rd or so decade, evenly, each label clear of the next."""
    t = sv.log_ticks(start, end, 225.0)
    s = shown(t["ticks"], start, end)
    assert len(s) >= 2
    steps = {round(math.log10(q / p)) for p, q in zip(s, s[1:])}
    assert len(steps) == 1, s  # evenly spaced
    check_fits(t, start, end, 225.0)
    wide = shown(sv.log_ticks(start, end, 1200.0)["ticks"], start, end)
    assert len(wide) > len(s)  # a wider plot labels more of them


def test_one_or_two_decades_get_1_2_5_and_a_zoom_inside_a_decade_1_to_9():
    t = sv.log_ticks(20.0, 110.0, 700.0)  # a normal attenuation search's isolation frequencies
    assert shown(t["ticks"], 20.0, 110.0) == [20.0, 50.0, 100.0]
    assert 30.0 in t["minor_ticks"]  # 60 px or more a decade: minor ticks at 2…9
    t = sv.log_ticks(12.0, 48.0, 700.0)  # 1-2-5 would leave one label (20): 1…9 fit
    assert shown(t["ticks"], 12.0, 48.0) == [20.0, 30.0, 40.0]


def test_the_mass_axis_needs_a_line_per_label():
    t = sv.log_ticks(0.008, 10.0, 300.0, vertical=True)  # 3.1 decades up a phone's plot: every decade
    s = shown(t["ticks"], 0.008, 10.0)
    assert s == [0.01, 0.1, 1.0, 10.0]
    t = sv.log_ticks(0.05, 2.0, 300.0, vertical=True)  # 1.6 decades: 1-2-5, 28 px or more apart
    assert shown(t["ticks"], 0.05, 2.0) == [0.05, 0.1, 0.2, 0.5, 1.0, 2.0]


@pytest.mark.parametrize("frame", [None, math.nan, 0.0])
def test_before_layout_the_narrowest_frame_is_assumed(frame):
    assert sv.log_ticks(*EXTREME, frame) == sv.log_ticks(*EXTREME, sv.NARROWEST_FRAME_PX[0])


@pytest.mark.parametrize("start, end", [(math.nan, 10.0), (0.0, 10.0), (-1.0, 10.0), (1.0, math.inf)])
def test_no_range_no_ticks(start, end):
    assert sv.log_ticks(start, end, 300.0) == dict(ticks=[], minor_ticks=[])


# -- the odd case through the page -------------------------------------------------------------

@pytest.fixture
def extreme():
    p = Page()
    p.open_tab("search")
    s = p.views["search"]
    assert s.inputs_part.submit(requirement="gap noise", target_pm=1e-4)
    assert s.run()
    yield s
    p.close()


def test_band_labels_stay_in_the_frame_that_reaches_the_target(extreme):
    """The designs fill the right tenth of a frame that reaches the 0.0001 pm line: each band's
    label goes left of its design (right of it ran past the plot's edge), inside the frame."""
    s = extreme
    r, d = s.result, s.band_src.data
    assert d["text"] == [f"n = {n}" for n in range(1, 9)]  # every band labelled
    assert set(d["align"]) == {"right"} and set(d["dx"]) == {-6}
    x = np.asarray(s.src.data["x"])
    lo, hi = math.log10(1e-4), math.log10(np.nanmax(x))
    w = sv.BAND_LABEL_BOX[0]
    for lx in d["x"]:
        u = (math.log10(lx) - lo) / (hi - lo)
        assert u - w >= 0.0 and u <= 1.0
    assert s.req_src.data["x"] == [pytest.approx(1e-4)] * 2
    assert s.req_item.label.value == "required: gap rms ≤ 0.0001 pm"
    assert s.fig.xaxis[0].axis_label.startswith("gap rms [pm] on VC-C") and s.fig.xaxis[0].axis_label.endswith("(target 0.0001 pm)")
    assert r.best_index is None and not s.best_label.visible


def test_the_summary_of_a_search_nothing_passes(extreme):
    text = re.sub(r"<[^>]+>", "", extreme.summary.object)
    assert "with a head resonance of 8000 Hz, Q = 10" in text  # not "with a 8000 Hz, Q = 10 head"
    assert "with K = 81200 N/m, C = 3.5 N·s/m, η = 0." in text and "81,200" not in text and ") (" not in text
    assert "none passes." in text and "0 pass" not in text
    m = re.search(r"margin (\S+) dB; gap rms (\S+) pm", text)
    assert m and m.group(1).startswith("\u2212"), text  # a real minus, and what the closest design reaches
    assert float(m.group(2)) > 1e-4
    assert "-" not in text.replace("VC-C", "").replace("−", ""), text  # no hyphen for a minus


def test_the_rubber_table_writes_k_as_the_page_does():
    p = Page()
    try:
        p.open_tab("search")
        s = p.views["search"]
        assert s.inputs_part.submit(requirement="gap noise", target_pm=1e-4, max_stages=3, n_plate_masses=6,
                                    materials="viton_ligo_hysteretic")
        assert s.run()
        text = re.sub(r"<[^>]+>", " ", s.summary.object)
        assert "K 81200 N/m, C 3.5 N·s/m, η 0;" in text and "81,200" not in text
        assert "none passes" in text and "\u2212" in text
        assert re.search(r"Closest within the mass limit: n = \d+, [\d.]+ g plates on [^;]+, total [\d.]+ kg; margin", text), text
        assert ") (" not in text  # "on viton hysteretic (η 0.3) (4.63 kg)" read as two asides
    finally:
        p.close()


def test_passing_counts_read_as_words():
    assert [sv.passing(n) for n in (0, 1, 2, 480)] == ["none passes", "1 passes", "2 pass", "480 pass"]
