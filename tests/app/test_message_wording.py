"""Messages with numbers and counts, in their odd cases: a huge number is written as a person
writes it (no 1e+09, no 1.23457e+08), a count agrees with its noun, and a universal file put into
a CSV input says what it is and where it goes. The expected sentences are written out by hand."""

from __future__ import annotations

import re

import numpy as np
import pytest

from stm_vis_app import measurement_files as mf
from stm_vis_app.session_state import SessionState
from vis_core import DataFileError

#: A text universal file as analysers write it: '-1', a dataset number, the records, '-1'.
UFF_TEXT = b"    -1\n    58\nstack B\nNONE\n" + b"   1.0   0.0\n" * 4 + b"    -1\n"
#: The binary form: dataset 58b, then raw doubles (NUL bytes among them).
UFF_BINARY = b"    -1\n    58b     2     2           11         1604         0\n" + np.ones(8).tobytes() + b"\n    -1\n"


@pytest.fixture
def state():
    return SessionState()


@pytest.mark.parametrize(("typed", "said"), [
    (1e9, "1×10⁹"), ("1e9", "1×10⁹"), (123456789, "123456789"), (1e9 + 0.5, "1000000000.5"), (1e20, "1×10²⁰"),
    (-3, "-3"),
])
def test_a_huge_number_is_written_out_in_its_refusal(state, typed, said):
    part = state.parts["measured"]
    assert not part.submit(draws=typed)
    assert part.error == f"Monte Carlo draws cannot be {said}: it takes an integer from 10 to 5,000.", part.error
    assert "e+" not in part.error


@pytest.mark.parametrize(("rows", "said"), [(1, "only 1 load–deflection pair:"), (2, "only 2 load–deflection pairs:")])
def test_too_few_pairs_agree_with_their_count(rows, said):
    data = ("force_N, deflection_mm\n" + "".join(f"{i + 1}, {0.1 * (i + 1)}\n" for i in range(rows))).encode()
    with pytest.raises(DataFileError) as err:
        mf.read_load_deflection(data)
    assert said in str(err.value), str(err.value)


def test_one_sample_of_a_ring_down_is_one_sample():
    with pytest.raises(DataFileError, match="only 1 sample: a ring-down needs at least 16"):
        mf.read_ringdown(b"time_s, displacement_um\n0, 1\n")


@pytest.mark.parametrize(("data", "form"), [(UFF_TEXT, "text"), (UFF_BINARY, "binary dataset 58b")])
def test_a_universal_file_in_the_rubber_inputs_says_where_it_goes(state, data, form):
    rubber = state.parts["rubber"]
    for load in (rubber.load_file, rubber.ring_file):
        assert not load(data, "frf.uff")
        msg = rubber.error
        assert f"this is a universal file (UFF, {form}), not a CSV of two columns" in msg, msg
        assert "the Measured tab's “universal file (dataset 58)” input" in msg, msg
        assert "expected a text CSV file" not in msg and "binary content" not in msg


@pytest.mark.parametrize(("data", "form"), [(UFF_TEXT, "a universal file"), (UFF_BINARY, "a binary universal file")])
def test_a_universal_file_in_the_measured_csv_input_says_to_use_the_uff_input(state, data, form):
    part = state.parts["measured"]
    assert not part.load_file(data, "frf.uff", "csv")
    assert part.error == (f"File 'frf.uff' is {form} (UFF: its first line is -1, then a dataset number), not a CSV "
                          "table: load it with the “universal file (dataset 58)” input below the CSV one. The previous "
                          "measurement is kept."), part.error


def test_a_binary_universal_file_in_the_uff_input_says_to_export_it_as_text(state):
    part = state.parts["measured"]
    assert not part.load_file(UFF_BINARY, "frf.uff", "uff")
    assert "this universal file is binary (dataset 58b)" in part.error, part.error
    assert "export the measurement as ASCII universal file" in part.error and "CSV" not in part.error


def test_a_universal_file_as_the_floor_says_it_is_no_floor_spectrum(state):
    floor = state.parts["floor"]
    assert not floor.load_file(UFF_TEXT, "frf.uff")
    assert floor.error.startswith("File 'frf.uff' could not be used: it is a universal file (UFF"), floor.error
    assert "goes to the Measured tab" in floor.error and "expected a text CSV" not in floor.error


def test_the_budget_design_line_writes_numbers_as_the_page_does():
    import vis_core as vc
    from stm_vis_app.views.budget import design_line

    assert design_line(vc.Stack.uniform(6, 0.03, 81200.0, 3.5, 0.0)) == (
        "n = 6, total mass 0.18 kg, K = 81200 N/m, C = 3.5 N·s/m, η = 0")
    assert design_line(vc.Stack.uniform(1, 0.5, 2.5e7, 0.0, 0.25)) == (
        "n = 1, total mass 0.5 kg, K = 2.5×10⁷ N/m, C = 0 N·s/m, η = 0.25")
    per_stage = vc.Stack([0.026] * 2 + [0.636], [81200.0, 90000.0, 81200.0], [0.0] * 3, [0.3] * 3)
    assert design_line(per_stage) == ("n = 3 (per stage), masses 0.026, 0.026, 0.636 kg (base first), "
                                      "K = 81200, 90000, 81200 N/m (base first), C = 0 N·s/m, η = 0.3")


class _Fit:
    def __init__(self, chi2, n=3993, dof=3990, rms=1.0):
        self.normalised_residual = np.full(n, rms)
        self.reduced_chi_square, self.n_points, self.dof = chi2, n, dof


def test_the_residual_rows_say_what_each_number_means():
    from stm_vis_app.views.measured import residual_rows

    rms, chi2 = residual_rows(_Fit(88.5))
    assert "<td>normalised residual (rms)</td><td class='num'>1.00<div" in rms and "about 1 by construction" in rms
    assert "<td>reduced χ²</td><td class='num'>88.5<div" in chi2
    assert "1 when the model fits to within that noise (3993 points, 3990 degrees of freedom)" in chi2
    _, unknown = residual_rows(_Fit(float("nan"), n=4, dof=1))
    assert "not known" in unknown and "(4 points, 1 degree of freedom)" in unknown and "nan" not in unknown.lower()
    assert "; " not in rms.split("<div")[0]  # one number a row, no "1; 88.5"


def test_the_budget_dotted_line_is_named_on_both_plots():
    """The dotted line at the dominant frequency says what it is, the same words on the spectra
    and the cumulative plot, at the frequency the verdict's "most gap noise at" card gives."""
    from stm_vis_app.page import Page

    page = Page()
    try:
        page.open_tab("budget")
        b = page.views["budget"]
        fd = b.drawn.dominant_frequency_hz
        spectra, cumulative = b.dominant_labels
        card = re.search(r"most gap noise at</[^>]+>\s*<[^>]+>([^<]+)<", b.verdict.object)
        assert card, b.verdict.object[:400]
        assert spectra.text == cumulative.text == f"most gap noise at {card.group(1).strip()}"
        assert spectra.visible and cumulative.visible and spectra.x == cumulative.x == fd == b.dominant_span.location
        assert spectra.y == b.spectra.y_range.start and cumulative.y == b.cumulative.y_range.start  # from the bottom
    finally:
        page.close()
