"""Measured tip–sample noise on the budget tab: the part that reads the file, the overlay and the rms line.

Reference values come from the example file read with numpy and converted by the closed form
S_gap = S_I/(2κ I0)², 2κ = 2√(2 m_e φ)/ħ (CODATA constants written here), and from band rms
integrals computed here with the trapezoid rule, never from the page's own helpers.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app import help as helptext
from stm_vis_app import limits, persistence
from stm_vis_app.gap_noise_inputs import GapNoiseInputs
from stm_vis_app.page import Page
from stm_vis_app.session_state import SessionState

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "measured_gap_noise.csv"
DATA = EXAMPLE.read_bytes()
NAME = "measured_gap_noise.csv"
HBAR, M_E, E = 1.054571817e-34, 9.1093837015e-31, 1.602176634e-19  # CODATA 2018 [J·s], [kg], [C]
# The file writes 6 significant digits and the conversion is a product of a few doubles: the
# arrays agree to double precision; 1e-12 leaves room for the order of the multiplications.
CONVERT_RTOL = 1e-12
# Displayed numbers in data-* attributes carry 6 significant digits.
DISPLAY_RTOL = 2e-6


def example_gap_psd(setpoint_a=1e-9, barrier_ev=4.0):
    f, asd_pa = np.loadtxt(EXAMPLE, delimiter=",", comments="#", skiprows=7, unpack=True)
    two_kappa = 2 * np.sqrt(2 * M_E * barrier_ev * E) / HBAR
    return f, (asd_pa * 1e-12) ** 2 / (two_kappa * setpoint_a) ** 2


def power_law_rms(f, psd, lo, hi):
    """rms over [lo, hi] (grid points) with each interval integrated as the power law through its
    end values, ∫ S1 (f/f1)^a df = S1 f1 ((f2/f1)^(a+1) − 1)/(a + 1): the rule the budget states
    for its integrals (vis_core/budget.py docstring), written out here independently."""
    keep = (f >= lo) & (f <= hi)
    f, s = f[keep], psd[keep]
    f1, f2, s1, s2 = f[:-1], f[1:], s[:-1], s[1:]
    a = np.log(s2 / s1) / np.log(f2 / f1)
    ratio = f2 / f1
    with np.errstate(divide="ignore", invalid="ignore"):
        seg = np.where(np.abs(a + 1) > 1e-9, s1 * f1 * (ratio ** (a + 1) - 1) / (a + 1), s1 * f1 * np.log(ratio))
    return float(np.sqrt(seg.sum()))


@pytest.fixture
def part():
    return GapNoiseInputs()


@pytest.fixture
def page():
    p = Page()
    p.open_tab("budget")
    yield p
    p.close()


# ---------------------------------------------------------------------------------------------
# The part
# ---------------------------------------------------------------------------------------------

def test_a_current_file_needs_the_setpoint_and_then_reads_as_gap_motion(part):
    assert not part.load_file(DATA, NAME)
    assert part.measurement is None and part.file_bytes is None
    assert NAME in part.error and "set-point current I0 [nA]" in part.error
    assert part.submit(setpoint_na="1")
    assert part.load_file(DATA, NAME) and part.error == ""
    f, gap = example_gap_psd()
    m = part.measurement
    np.testing.assert_array_equal(m.freq_hz, f)
    np.testing.assert_allclose(m.gap_psd, gap, rtol=CONVERT_RTOL)
    assert m.quantity == "current" and m.label == "STM head B, feedback off, 1 nA (synthetic)"
    assert part.file_name == NAME and part.file_bytes == DATA


def test_a_setting_rereads_the_file_and_a_refused_one_keeps_it(part):
    part.submit(setpoint_na="1")
    part.load_file(DATA, NAME)
    first = part.measurement
    assert part.submit(setpoint_na="2", decay_per_nm="10")
    f, gap = example_gap_psd()
    # 2κ = 10/nm instead of 20.49/nm and I0 doubled: S_gap scales by (20.49e9·1e-9 / (10e9·2e-9))²
    scale = (2 * np.sqrt(2 * M_E * 4.0 * E) / HBAR * 1e-9 / (10e9 * 2e-9)) ** 2
    np.testing.assert_allclose(part.measurement.gap_psd, gap * scale, rtol=CONVERT_RTOL)
    second = part.measurement
    assert not part.submit(setpoint_na="")  # a current file cannot be read without I0
    assert part.measurement is second and part.setpoint_na == 2.0 and "I0" in part.error
    assert first is not second


BAD_FILES = [
    ("empty.csv", b"", "empty", None),
    ("three.csv", b"# unit: m^2/Hz\nfrequency_Hz, a, b\n1, 2, 3\n", "2 columns", 2),
    ("order.csv", b"# unit: m^2/Hz\nfrequency_Hz, gap\n1, 1e-24\n3, 1e-24\n2, 1e-24\n", "increase strictly", 5),
    ("negative.csv", b"# unit: m^2/Hz\nfrequency_Hz, gap\n1, 1e-24\n2, -1e-24\n", "≥ 0", 4),
    ("nan.csv", b"# unit: m^2/Hz\nfrequency_Hz, gap\n1, 1e-24\n2, nan\n", "expected a number", 4),
    ("unitless.csv", b"frequency_Hz, noise\n1, 1\n2, 1\n", "choose the unit under the upload", None),
    ("x.png", b"\x89PNG\r\n\x1a\n\x00\x00IHDR", "binary", None),
]


@pytest.mark.parametrize("name, body, words, line", BAD_FILES)
def test_a_bad_file_is_refused_with_its_line_and_the_old_one_kept(part, name, body, words, line):
    part.submit(setpoint_na="1")
    assert part.load_file(DATA, NAME)
    kept = part.measurement
    assert not part.load_file(body, name)
    assert part.measurement is kept and part.file_name == NAME and part.file_bytes == DATA
    assert repr(name) in part.error and words in part.error and "previous measurement is kept" in part.error
    if line is not None:
        assert f"line {line}" in part.error


def test_the_unit_chosen_reads_a_file_that_gives_none(part):
    body = b"frequency_Hz, z\n1, 10\n2, 20\n"
    assert not part.load_file(body, "z.csv")
    assert part.submit(unit="fm/sqrt(Hz)") and part.load_file(body, "z.csv")
    m = part.measurement
    assert m.quantity == "displacement"
    np.testing.assert_allclose(m.gap_psd, [1e-28, 4e-28], rtol=1e-15)  # (10 fm/√Hz)² = 1e-28 m²/Hz
    assert part.submit(unit="pm^2/Hz")  # re-read: now a PSD in pm²/Hz
    np.testing.assert_allclose(part.measurement.gap_psd, [1e-23, 2e-23], rtol=1e-15)


def test_a_too_large_file_is_refused_before_it_is_read(part, monkeypatch):
    def never(*a, **k):  # pragma: no cover - the point is that it is not called
        raise AssertionError("parsed a file over the limit")

    monkeypatch.setattr(vc, "read_gap_noise", never)
    assert not part.load_file(b"1, 1\n" * (limits.MAX_UPLOAD_BYTES // 5 + 1), "big.csv")
    assert "too large" in part.error and part.measurement is None


def test_no_data_is_nothing_and_a_non_bytes_upload_is_refused(part):
    assert not part.load_file(None, "x.csv") and part.error == ""
    assert not part.load_file("text", "x.csv") and "no data arrived" in part.error


@pytest.mark.parametrize("name, good, bad", [
    ("setpoint_na", ["0.000001", "1000000", "0.1", ""], ["0", "-1", "1e7", "nan", "inf", "x"]),
    ("barrier_ev", ["0.1", "100", "4.5"], ["0.05", "101", "", "nan"]),
    ("decay_per_nm", ["1", "1000", ""], ["0.5", "1001", "nan"]),
    ("band_low_hz", ["0.001", "", "2"], ["0", "-1", "1e8", "nan"]),
    ("band_high_hz", ["10000000", "", "1000"], ["0.0001", "2e7", "inf"]),
])
def test_every_number_is_bounded(part, name, good, bad):
    for text in good:
        assert part.submit(**{name: text}), (name, text, part.error)
    for text in bad:
        before = getattr(part, name)
        assert not part.submit(**{name: text}), (name, text)
        assert getattr(part, name) == before
        assert part.FIELDS[name].label in part.error


def test_the_band_must_run_upwards(part):
    assert part.submit(band_low_hz="100")
    assert not part.submit(band_high_hz="50")
    assert part.band_high_hz is None and "low < high" in part.error
    assert part.submit(band_low_hz="2", band_high_hz="1000")


def test_settings_ride_in_a_link_and_the_file_is_named(page):
    g = page.state.gapnoise
    g.submit(setpoint_na="0.5", barrier_ev="4.5", band_low_hz="2", band_high_hz="1000", unit="pA/sqrt(Hz)")
    assert g.load_file(DATA, NAME)
    query = persistence.query_of(page.state)
    for item in ("gn_i0=0.5", "gn_phi=4.5", "gn_lo=2", "gn_hi=1000", "gn_u=pA%2Fsqrt%28Hz%29", f"gn_file={NAME}"):
        assert item in query, query
    fresh = SessionState()
    bad = persistence.apply_query(fresh, query)
    h = fresh.gapnoise
    assert (h.setpoint_na, h.barrier_ev, h.band_low_hz, h.band_high_hz, h.unit) == (0.5, 4.5, 2.0, 1000.0, "pA/sqrt(Hz)")
    assert h.measurement is None
    assert len(bad) == 1 and NAME in bad[0] and "design JSON" in bad[0]
    # the page that has the file keeps it; a link without one clears it
    assert persistence.apply_query(page.state, query) == [] and g.measurement is not None
    persistence.apply_query(page.state, "tab=budget")
    assert g.measurement is None and g.setpoint_na is None


def test_a_link_without_the_file_sets_its_settings_on_a_page_that_has_one(page):
    """The file goes first: the link's settings (here no I0) could not re-read the page's file."""
    g = page.state.gapnoise
    g.submit(setpoint_na="1")
    g.load_file(DATA, NAME)
    assert persistence.apply_query(page.state, "tab=budget&gn_phi=3") == []
    assert g.measurement is None and g.barrier_ev == 3.0 and g.setpoint_na is None


def test_a_design_file_carries_the_noise_file(page):
    g = page.state.gapnoise
    g.submit(setpoint_na="1", band_low_hz="2")
    g.load_file(DATA, NAME)
    text = persistence.to_json(page.state)
    fresh = SessionState()
    assert persistence.load_json(fresh, text)
    h = fresh.gapnoise
    assert h.file_name == NAME and h.file_bytes == DATA and h.setpoint_na == 1.0 and h.band_low_hz == 2.0
    np.testing.assert_array_equal(h.measurement.gap_psd, g.measurement.gap_psd)
    g.clear_file()
    assert persistence.load_json(fresh, persistence.to_json(page.state))
    assert h.measurement is None and h.file_bytes is None


# ---------------------------------------------------------------------------------------------
# The view
# ---------------------------------------------------------------------------------------------

def loaded(page, **settings):
    g = page.state.gapnoise
    assert g.submit(setpoint_na="1", **settings), g.error
    assert g.load_file(DATA, NAME), g.error
    return page.views["budget"]


def test_no_file_no_curve_and_no_rms_line(page):
    b = page.views["budget"]
    assert list(b.measured_src.data["f"]) == [] and not b.measured_line.visible and not b.measured_item.visible
    assert not b.gap_noise.visible and b.gap_noise.object == ""
    assert "measured" not in b.spectra_key.div.text
    loaded(page)
    assert b.measured_line.visible and b.measured_item.visible and b.gap_noise.visible
    page.state.gapnoise.clear_file()
    assert list(b.measured_src.data["f"]) == [] and not b.measured_line.visible and not b.gap_noise.visible
    assert page.views["gapnoise-inputs"].remove.disabled


def test_the_overlay_is_the_measured_gap_asd(page):
    b = loaded(page)
    f, gap = example_gap_psd()
    np.testing.assert_array_equal(b.measured_src.data["f"], f)
    np.testing.assert_allclose(b.measured_src.data["asd"], np.sqrt(gap), rtol=CONVERT_RTOL)
    label = b.measured_item.label
    text = label.get("value") if isinstance(label, dict) else label.value
    assert text.startswith("measured gap: STM head B") and len(text) <= len("measured gap: ") + 28
    assert "measured gap" in b.spectra_key.div.text


def test_the_rms_line_gives_both_values_over_the_band(page):
    b = loaded(page, band_low_hz="2", band_high_hz="1000")
    html = b.gap_noise.object
    assert re.search(r"data-band='2,1000'", html)
    f, gap = example_gap_psd()
    measured = float(re.search(r"data-measured-pm='([^']*)'", html).group(1)) * 1e-12
    assert measured == pytest.approx(power_law_rms(f, gap, 2, 1000), rel=DISPLAY_RTOL)
    bud = b.drawn
    predicted = float(re.search(r"data-predicted-pm='([^']*)'", html).group(1)) * 1e-12
    # The budget's own grid (mode-resolved, 400 points a decade or finer) is cut at 2 and 1000 Hz
    # between its points; the trapezoid on it, from the first to the last point inside the band,
    # misses at most one grid step at each end (< 0.6 % of a decade): 1 % says "the same band".
    keep = (bud.freq_hz >= 2) & (bud.freq_hz <= 1000)
    trapezoid = float(np.sqrt(np.trapezoid(bud.gap_psd[keep], bud.freq_hz[keep])))
    assert predicted == pytest.approx(trapezoid, rel=1e-2)
    cmp = vc.compare_gap_noise(page.state.gapnoise.measurement, bud, band_hz=(2.0, 1000.0))
    assert measured == pytest.approx(cmp.measured_rms, rel=DISPLAY_RTOL)
    assert predicted == pytest.approx(cmp.predicted_rms, rel=DISPLAY_RTOL)
    side = "above" if cmp.ratio_db > 0 else "below"
    words = re.sub(r"<[^>]*>", "", html).replace("&#x27;", "'")
    assert f"over 2–1000 Hz: the measurement is {abs(cmp.ratio_db):.1f} dB {side} the floor's share." in words
    assert re.search(r"measured \d+(\.\d+)? pm, predicted \d+(\.\d+)? pm over", words), words


def test_a_band_outside_the_common_range_uses_the_overlap_and_says_so(page):
    b = loaded(page, band_low_hz="0.5", band_high_hz="5000")
    html = b.gap_noise.object
    assert "data-band='1,2000'" in html and "not inside the range both spectra cover, 1–2000 Hz" in html


def test_the_help_gives_the_conversion_and_units():
    text = helptext.CONTROLS["gap_noise"]
    for words in ("[A²/Hz]", "[m²/Hz]", "[nA]", "[1/nm]", "[eV]", "[Hz]", "2κ"):
        assert words in text
