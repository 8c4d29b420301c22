"""Floor inputs and the noise-budget view: what would be sent to the browser, bad files, validation.

References come from vis_core functions other than the one the view calls (transmissibility,
head_transfer, criterion_spectrum) or from closed forms and scaling laws, never from the
view's own helpers.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import vis_core as vc
from types import SimpleNamespace

from stm_vis_app.floor_inputs import MAX_FLOOR_FILE_BYTES, FloorInputs
from stm_vis_app.page import Page
from stm_vis_app.views.budget import WORKED_EXAMPLE_MASSES, load_worked_example

# The view integrates with vis_core's exact power-law rule; the test integrates the same
# PSD with the linear trapezoid, which agrees to < 0.1 % on the 400-per-decade grid
# (vis_core.budget docstring); 0.5 % leaves room for the modal refinement's fine steps.
TRAPEZOID_RTOL = 5e-3
# Displayed numbers in data-* attributes carry 6 significant digits.
DISPLAY_RTOL = 2e-6


@pytest.fixture
def view():
    """The budget tab of a page, opened, with the README's worked example loaded."""
    page = Page()
    page.open_tab("budget")
    load_worked_example(page.state)
    b, i = page.views["budget"], page.views["budget-inputs"]
    v = SimpleNamespace(page=page, design=page.state.design, inputs=page.state.floor, spectra_src=b.spectra_src,
                        cum_src=b.cum_src, verdict=b.verdict, fig6=b.fig6, target_span=b.target_span,
                        criterion=i.criterion, head_f0=i.head_f0, message=i.message.pane, file_info=i.file_info,
                        source=i.source, upload=i.upload)
    yield v
    page.close()


def data_attr(html_text: str, name: str) -> str:
    m = re.search(rf"data-{name}='([^']*)'", html_text)
    assert m, f"no data-{name} in {html_text[:200]}"
    return m.group(1)


def test_worked_example_sets_the_readme_design(view):
    st = view.design.stack
    np.testing.assert_array_equal(st.masses, WORKED_EXAMPLE_MASSES)
    assert set(st.stiffnesses) == {8.12e4} and set(st.dampings) == {3.5}
    assert view.inputs.criterion == "VC-C" and view.inputs.head_f0_hz == 8000.0 and view.inputs.target_pm == 1.0


def test_spectra_are_floor_times_stack_times_head(view):
    d = view.spectra_src.data
    f = np.asarray(d["f"])
    stack = vc.Stack([0.1] * 5 + [0.6], 8.12e4, 3.5)
    floor = vc.criterion_spectrum("VC-C", freq_hz=f)  # evaluated on the view's grid directly
    t = np.abs(vc.transmissibility(stack, f))
    h = np.abs(vc.head_transfer(f, 8000.0, 10.0))
    floor_asd = np.sqrt(floor.displacement_psd)
    # criterion on the grid vs log-log resampling of the default criterion grid: 1e-9 relative.
    np.testing.assert_allclose(d["floor"], floor_asd, rtol=1e-9)
    np.testing.assert_allclose(d["top"], t * floor_asd, rtol=1e-9)
    np.testing.assert_allclose(d["gap"], h * t * floor_asd, rtol=1e-9)


def test_cumulative_rms_and_verdict(view):
    d = view.cum_src.data
    f = np.asarray(d["f"])
    gap_psd = np.asarray(view.spectra_src.data["gap"]) ** 2
    trap = np.sqrt(np.concatenate([[0.0], np.cumsum(0.5 * (gap_psd[1:] + gap_psd[:-1]) * np.diff(f))])) * 1e12
    np.testing.assert_allclose(np.asarray(d["pm"])[1:], trap[1:], rtol=TRAPEZOID_RTOL)
    total = trap[-1]
    html = view.verdict.object
    assert data_attr(html, "passes") == "false"  # README: 26 pm on VC-C, far above 1 pm
    assert float(data_attr(html, "gap-pm")) == pytest.approx(total, rel=TRAPEZOID_RTOL)
    assert float(data_attr(html, "margin-db")) == pytest.approx(20 * math.log10(1.0 / total), abs=0.05)
    assert "FAILS" in html
    assert view.target_span.location == 1.0


def test_target_and_criterion_change_the_verdict(view):
    gap_c = float(data_attr(view.verdict.object, "gap-pm"))
    assert view.inputs.submit(target_pm=100.0)
    assert data_attr(view.verdict.object, "passes") == "true" and "PASSES" in view.verdict.object
    assert view.target_span.location == 100.0
    # The budget is linear in the floor amplitude: VC-G (0.78 µm/s) / VC-C (12.5 µm/s).
    view.criterion.value = "VC-G"
    assert view.inputs.criterion == "VC-G"
    gap_g = float(data_attr(view.verdict.object, "gap-pm"))
    assert gap_g == pytest.approx(gap_c * 0.78 / 12.5, rel=1e-9 + DISPLAY_RTOL)
    assert "VC-G" in data_attr(view.verdict.object, "floor")


def test_head_controls_change_the_gap(view):
    before = float(data_attr(view.verdict.object, "gap-pm"))
    view.head_f0.value = "16000"  # twice as stiff: below resonance |H| ≈ (f/f0)², so the gap ≈ /4
    after = float(data_attr(view.verdict.object, "gap-pm"))
    # (f/f0)² holds to r²/Q² ≈ 1e-5 at the 21 Hz fundamental, where almost all the noise is.
    assert after == pytest.approx(before / 4, rel=0.01)


def test_fig6_question_closed_form(view):
    html = view.fig6.object
    stack = vc.Stack([0.026] * 5 + [0.636], 81_200.0, 3.5)  # Fig. 6
    top = 1e-6 * abs(vc.transmissibility(stack, [800.0])[0])
    r = 800.0 / 8000.0
    gain = r * r / math.sqrt((1 - r * r) ** 2 + (r / 10.0) ** 2)  # Pohl's head, Q = 10
    assert float(data_attr(html, "gap-pm")) == pytest.approx(top * gain * 1e12, rel=DISPLAY_RTOL)
    f0 = float(data_attr(html, "f0-min-hz"))
    r1 = 800.0 / f0
    gain1 = r1 * r1 / math.sqrt((1 - r1 * r1) ** 2 + (r1 / 10.0) ** 2)
    assert top * gain1 == pytest.approx(1e-12, rel=1e-5)  # at f0_min the gap is exactly the target
    assert "10× rule" in html and "8 kHz" in html


def test_refused_head_value_keeps_last_and_resets_widget(view):
    errors = view.inputs.error_count
    view.head_f0.value = "-5"
    assert view.inputs.head_f0_hz == 8000.0 and view.head_f0.value == "-5"  # kept, marked, until corrected
    assert view.inputs.error_count == errors + 1
    assert "head resonance f0" in view.inputs.error and "-5" in view.inputs.error
    assert view.message.visible
    assert not view.inputs.submit(target_pm="abc")
    assert view.inputs.target_pm == 1.0
    assert not view.inputs.submit(floor_source="file")  # no file read yet
    assert view.inputs.floor_source == "criterion"


# -- uploads ---------------------------------------------------------------------------

def criterion_csv(name="VC-C", rows=None) -> bytes:
    """A measured file that reads exactly as the criterion: band rms velocity on its grid."""
    crit = vc.FLOOR_CRITERIA[name]
    f = vc.criterion_spectrum(name).freq_hz if rows is None else rows
    lines = ["# quantity: velocity; kind: third_octave_rms", "# label: test floor", "frequency_Hz, velocity_um/s_rms"]
    lines += [f"{x:.17g}, {crit.velocity_rms * 1e6:.17g}" for x in f]
    return ("\n".join(lines) + "\n").encode()


def test_good_file_reads_like_the_criterion(view):
    gap_c = float(data_attr(view.verdict.object, "gap-pm"))
    assert view.inputs.load_file(criterion_csv(), "lab-2.14.csv")
    assert view.inputs.floor_source == "file"
    # Same PSD on the same grid, through the file's text (17 digits): equal budgets to 1e-9.
    assert float(data_attr(view.verdict.object, "gap-pm")) == pytest.approx(gap_c, rel=1e-9 + DISPLAY_RTOL)
    assert "lab-2.14.csv" in view.file_info.object and "test floor" in view.file_info.object
    assert view.source.value == "file"


def test_unit_chosen_in_the_page(view):
    body = b"frequency_Hz, velocity\n" + b"".join(f"{f:g}, 12.5\n".encode() for f in (1, 2, 4, 8, 16, 32, 64))
    assert not view.inputs.load_file(body, "nounit.csv")
    assert "unit" in view.inputs.error and view.inputs.floor_file is None
    assert view.inputs.submit(file_unit="um/s", file_kind="third_octave_rms")
    assert view.inputs.load_file(body, "nounit.csv")
    sp = view.inputs.floor_file
    # 12.5 µm/s band rms → S_v = v²/(0.23156 f) → S_x = S_v/(2πf)² (the one-third-octave band of centre f holds S_v(f)·0.2316·f), independent of vis_core.
    f = np.array([1, 2, 4, 8, 16, 32, 64.0])
    expected = (12.5e-6) ** 2 / ((2 ** (1 / 6) - 2 ** (-1 / 6)) * f) / (2 * np.pi * f) ** 2
    np.testing.assert_allclose(sp.displacement_psd, expected, rtol=1e-12)
    # A new unit re-reads the file: mm/s is 1000× → PSD 1e6×; a unit of the wrong quantity is refused.
    assert view.inputs.submit(file_unit="mm/s")
    np.testing.assert_allclose(view.inputs.floor_file.displacement_psd, expected * 1e6, rtol=1e-12)
    assert not view.inputs.submit(file_unit="m/s^2", file_quantity="velocity")
    assert view.inputs.file_unit == "mm/s"


@pytest.mark.parametrize(
    "body, words",
    [
        (b"frequency_Hz, velocity_um/s_rms\n1, 3\n2, abc\n4, 5\n", ["line 3", "abc"]),
        (b"frequency_Hz, velocity_um/s_rms\n1, 3\n1, 4\n", ["line 3", "increase"]),
        (b"frequency_Hz, velocity_furlong_rms\n1, 3\n2, 4\n", ["unknown unit"]),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", ["binary"]),
        (b"", ["empty"]),
    ],
    ids=["text-in-number", "not-increasing", "unknown-unit", "binary", "empty"],
)
def test_bad_file_is_refused_and_nothing_is_half_read(view, body, words):
    before = view.inputs.floor()
    revision, errors = view.page.scheduler.revision, view.inputs.error_count
    assert not view.inputs.load_file(body, "bad.csv")
    assert view.inputs.floor() is before and view.inputs.floor_file is None
    assert view.page.scheduler.revision == revision and view.inputs.error_count == errors + 1
    msg = view.inputs.error
    assert "bad.csv" in msg and "floor was not changed" in msg
    for w in words:
        assert w in msg, msg
    assert view.message.visible


def test_oversized_file_refused_before_parsing(view):
    body = b"frequency_Hz, velocity_um/s_rms\n" + b"1, 1\n" * (MAX_FLOOR_FILE_BYTES // 5 + 10)
    assert not view.inputs.load_file(body, "huge.csv")
    assert "limit" in view.inputs.error and f"{MAX_FLOOR_FILE_BYTES:,} bytes" in view.inputs.error  # just over: in full


def test_markup_in_file_name_and_header_is_inert(view):
    evil = "<img src=x onerror=alert(1)>.csv"
    bad_header = b"# label: <script>alert(2)</script>\nfrequency_Hz, velocity_um/s_rms\n1, 3\n2, <b>4</b>\n"
    assert not view.inputs.load_file(bad_header, evil)
    shown = view.message.object
    # shown as escaped text in an HTML pane: no raw '<' from the file name
    assert "<img" not in shown and "&lt;img src" in shown
    good = criterion_csv().replace(b"# label: test floor", b"# label: <script>alert(2)</script>")
    assert view.inputs.load_file(good, evil)
    info = view.file_info.object
    assert "<script>" not in info and "&lt;script&gt;" in info and "&lt;img src=x" in info


def test_upload_widget_path(view):
    view.upload.filename = "w.csv"
    view.upload.value = criterion_csv("VC-A")
    assert view.inputs.floor_source == "file" and view.inputs.file_name == "w.csv"
    view.upload.filename = "x.csv"
    view.upload.value = b"frequency_Hz, velocity_um/s_rms\n1, x\n"
    assert view.inputs.file_name == "w.csv"  # the refused file left the last good one in place


def test_state_refuses_direct_out_of_range():
    s = FloorInputs()
    with pytest.raises(ValueError):
        s.head_q = -1.0
    with pytest.raises(ValueError):
        s.criterion = "VC-Z"
    assert not s.submit(head_q=float("nan"))
    assert not s.submit(nonsense=1)


def test_criterion_box_names_the_level_and_the_note_describes_it(view):
    """The closed box holds name and level (with the description it was cut at any width); the
    note under it follows the chosen criterion, escaped."""
    assert all(len(label) <= 30 and label.startswith(name + ": ") for label, name in view.criterion.options.items())
    inputs = view.page.views["budget-inputs"]
    assert "Most lithography" in inputs.criterion_note.object  # VC-C (vis_core.FLOOR_CRITERIA)
    view.criterion.value = "VC-E"
    assert view.inputs.criterion == "VC-E"
    assert inputs.criterion_note.object == "<div class='ftt note'>Hard-to-achieve: long-path laser systems</div>"
