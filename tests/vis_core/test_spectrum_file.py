"""Uploaded floor-spectrum CSV files (vis_core.spectrum_file): good files and every bad case.

Reference values are hand conversions: S_x = S/(2πf)^(2k) and S = rms²/(0.23156·f).
"""

import numpy as np
import pytest

from vis_core.errors import DataFileError, StackValueError
from vis_core.floor import THIRD_OCTAVE_BANDWIDTH_RATIO as B
from vis_core.floor import FloorSpectrum
from vis_core.spectrum_file import read_floor_spectrum

W = 2 * np.pi

GOOD = """# quantity: velocity; kind: third_octave_rms; unit: um/s
# label: lab 2.14 night
frequency_Hz, velocity_um/s_rms
1.0, 3.0
10.0, 2.0
80.0, 1.0
"""


def test_third_octave_velocity_file():
    spec = read_floor_spectrum(GOOD)
    assert isinstance(spec, FloorSpectrum)
    f = np.array([1.0, 10.0, 80.0])
    v = np.array([3.0, 2.0, 1.0]) * 1e-6
    # hand conversion, rounding only (rel 1e-12)
    np.testing.assert_allclose(spec.displacement_psd, v**2 / (B * f) / (W * f) ** 2, rtol=1e-12)
    np.testing.assert_allclose(spec.third_octave_velocity_rms(), v, rtol=1e-12)
    assert spec.label == "lab 2.14 night"
    assert "velocity" in spec.source


def test_same_data_as_bytes_with_bom_and_crlf():
    data = ("\ufeff" + GOOD).replace("\n", "\r\n").encode("utf-8")
    spec = read_floor_spectrum(data)
    assert spec.freq_hz.tolist() == [1.0, 10.0, 80.0]


@pytest.mark.parametrize(
    "text,scale_of_value",
    [
        # acceleration PSD in g²/Hz: S_x = S_a·g²/(2πf)^4
        ("frequency_Hz, acceleration_psd_g^2/Hz\n1, 1e-10\n2, 2e-10\n", lambda f, x: x * 9.80665**2 / (W * f) ** 4),
        # velocity PSD (m/s)²/Hz from the comment line
        ("# quantity: velocity; kind: psd; unit: (m/s)^2/Hz\nf_Hz; v\n1; 1e-12\n2; 3e-12\n", lambda f, x: x / (W * f) ** 2),
        # displacement PSD nm²/Hz, tab separated, unit with Unicode superscript
        ("frequency_Hz\tdisplacement_nm²/Hz\n1\t4\n5\t1\n", lambda f, x: x * 1e-18),
        # displacement band rms in µm, blank-separated, no header, units from the caller below
        ("1 0.5\n2 0.25\n", lambda f, x: (x * 1e-6) ** 2 / (B * f)),
        # acceleration band rms in mg (micro sign) 
        ("frequency [Hz], acceleration [mg] rms\n4, 0.1\n8, 0.2\n", lambda f, x: (x * 1e-3 * 9.80665) ** 2 / (B * f) / (W * f) ** 4),
    ],
)
def test_units_and_quantities(text, scale_of_value, request):
    kwargs = {"unit": "µm", "quantity": "displacement"} if text.startswith("1 0.5") else {}
    spec = read_floor_spectrum(text, **kwargs)
    rows = [r for r in text.splitlines() if r and r[0].isdigit()]
    f = np.array([float(r.replace(";", " ").replace(",", " ").split()[0]) for r in rows])
    x = np.array([float(r.replace(";", " ").replace(",", " ").split()[1]) for r in rows])
    np.testing.assert_allclose(spec.displacement_psd, scale_of_value(f, x), rtol=1e-12)  # rounding only


def test_caller_supplies_what_the_file_lacks():
    spec = read_floor_spectrum("frequency_Hz, value\n1, 1\n2, 1\n", quantity="velocity", kind="psd", unit="(mm/s)^2/Hz")
    assert spec.displacement_psd[0] == pytest.approx(1e-6 / W**2, rel=1e-12, abs=0)


def _err(data, **kw) -> DataFileError:
    with pytest.raises(DataFileError) as info:
        read_floor_spectrum(data, **kw)
    return info.value


def test_no_data_rows():
    assert "no data rows" in str(_err("# only a comment\nfrequency_Hz, velocity_um/s_rms\n"))
    assert "empty" in str(_err(b""))
    assert "empty" in str(_err("  \n\n"))


def test_one_row_is_not_a_spectrum():
    e = _err("frequency_Hz, velocity_um/s_rms\n1, 2\n")
    assert e.line == 2 and "at least 2" in str(e)


def test_text_in_numeric_column_names_line_and_column():
    e = _err("frequency_Hz, velocity_um/s_rms\n1, 2\n2, abc\n")
    assert (e.line, e.column) == (3, "velocity_um/s_rms")
    assert "'abc'" in str(e)
    e = _err("frequency_Hz, velocity_um/s_rms\n1, 2\nx2, 3\n")
    assert (e.line, e.column) == (3, "frequency_Hz")


@pytest.mark.parametrize("cell", ["nan", "inf", "-inf", "1e999", "1_000", "0x10", "1,5", ""])
def test_non_numbers_and_non_finite(cell):
    e = _err(f"frequency_Hz; velocity_um/s_rms\n1; 2\n2; {cell}\n")
    assert e.line == 3


def test_non_positive_frequency():
    for f in ("0", "-1"):
        e = _err(f"frequency_Hz, velocity_um/s_rms\n{f}, 2\n2, 3\n")
        assert e.line == 2 and e.column == "frequency_Hz" and "> 0" in str(e)


def test_unsorted_and_repeated_frequencies():
    e = _err("frequency_Hz, velocity_um/s_rms\n1, 2\n3, 3\n2, 1\n")
    assert e.line == 4 and "increase" in str(e)
    e = _err("frequency_Hz, velocity_um/s_rms\n1, 2\n1.0, 3\n")
    assert e.line == 3


def test_negative_value():
    e = _err("frequency_Hz, velocity_um/s_rms\n1, 2\n2, -3\n")
    assert e.line == 3 and "≥ 0" in str(e)


@pytest.mark.parametrize(
    "text,match",
    [
        ("frequency_Hz, velocity_furlongs/fortnight\n1,2\n2,3\n", "unknown unit"),
        ("# unit: parsec\nfrequency_Hz, v\n1,2\n2,3\n", "unknown unit"),
        ("frequency_Hz, value\n1,2\n2,3\n", "unknown unit"),
        ("1,2\n2,3\n", "unit of the values not given"),
        ("# quantity: jerk\nfrequency_Hz, v\n1,2\n2,3\n", "unknown quantity"),
        ("# kind: octave_peak\nfrequency_Hz, v\n1,2\n2,3\n", "unknown kind"),
        ("frequency_Hz, velocity_asd_m/s/rtHz\n1,2\n2,3\n", "ASD"),
    ],
)
def test_unknown_or_missing_units(text, match):
    assert match in str(_err(text))


def test_conflicts_between_file_and_caller_or_unit():
    assert "twice" in str(_err(GOOD, unit="mm/s"))
    assert "quantity" in str(_err("# quantity: displacement\nfrequency_Hz, v_um/s\n1,2\n2,3\n"))
    assert "kind" in str(_err("# kind: psd\nfrequency_Hz, velocity_um/s\n1,2\n2,3\n"))


def test_wrong_number_of_columns_and_bad_header():
    assert _err("frequency_Hz, a, b\n1,2,3\n2,3,4\n").line == 1
    assert _err("frequency_Hz, velocity_um/s_rms\n1,2,3\n2,3\n").line == 2
    assert "frequency" in str(_err("time_s, velocity_um/s_rms\n1,2\n2,3\n"))
    assert "kHz" in str(_err("frequency_kHz, velocity_um/s_rms\n1,2\n2,3\n"))


def test_too_large():
    big = GOOD + "".join(f"{100 + i}, 1\n" for i in range(1000))
    e = _err(big, max_bytes=1000)
    assert "too large" in str(e) and "the limit is 1 kB" in str(e)  # 1000 bytes as people write it
    assert isinstance(read_floor_spectrum(big), FloorSpectrum)  # under the 2 MB default
    with pytest.raises(StackValueError, match="max_bytes"):
        read_floor_spectrum(GOOD, max_bytes=0)


def test_binary_content():
    assert "NUL" in str(_err(b"frequency_Hz, v\x00\n"))
    e = _err(b"frequency_Hz, velocity_um/s_rms\n1, 2\n\xff\xfe, 3\n")
    assert e.line == 3 and "UTF-8" in str(e)
    assert "binary" in str(_err("frequency_Hz, velocity_um/s_rms\n1, 2\x07\n2, 3\n"))
    assert "expected the file" in str(_err(12345))
    assert "Unicode" in str(_err("1,2\ud800\n"))


def test_overflow_after_conversion_is_an_error_not_inf():
    e = _err("frequency_Hz, acceleration_psd_g^2/Hz\n1e-300, 1e300\n1, 1\n")
    assert e.line == 2


def test_header_text_is_kept_inert():
    evil = "<script>alert(1)</script>\x1b[31m"
    text = f"# label: {evil[:25]}\n# note: {'x' * 500}\nfrequency_Hz, velocity_um/s_rms\n1,1\n2,1\n"
    spec = read_floor_spectrum(text)
    # kept as plain text (the UI must show it as text), control characters removed, bounded
    assert spec.label == evil[:25]
    assert all(len(n) <= 200 for n in spec.notes)
    e = _err(f"# label: x\x1b[31m\nfrequency_Hz, velocity_um/s_rms\n1,1\n2,1\n")
    assert "binary" in str(e)


def test_atomic_no_partial_result_on_late_error():
    rows = "".join(f"{i}, 1\n" for i in range(1, 500))
    e = _err("frequency_Hz, velocity_um/s_rms\n" + rows + "500, oops\n")
    assert e.line == 501


def test_caller_argument_validation():
    with pytest.raises(StackValueError, match="quantity"):
        read_floor_spectrum(GOOD, quantity="speed")
    with pytest.raises(StackValueError, match="kind"):
        read_floor_spectrum(GOOD, kind="octave")


@pytest.mark.parametrize(
    "text,line,column",
    [
        ("frequency_Hz, velocity_furlongs/fortnight\n1,2\n2,3\n", 1, "velocity_furlongs/fortnight"),
        ("# unit: parsec\nfrequency_Hz, v\n1,2\n2,3\n", 1, "v"),
        ("# note\n# quantity: displacement\nfrequency_Hz, v_um/s\n1,2\n2,3\n", 2, "v_um/s"),
        ("# kind: psd\nfrequency_Hz, velocity_um/s\n1,2\n2,3\n", 1, "velocity_um/s"),
        ("frequency_Hz, velocity_um/s_rms\n1, 2\n2, 3x\n", 3, "velocity_um/s_rms"),
        ("frequency_Hz, velocity_um/s_rms\n1, 2\n1, 3\n", 3, "frequency_Hz"),
    ],
)
def test_refusals_name_line_and_column(text, line, column):
    e = _err(text)
    assert e.line == line and e.column == column
    assert f"line {line}" in str(e) and repr(column) in str(e)


def test_every_input_is_bounded_before_it_is_parsed():
    from vis_core import spectrum_file as sf

    long_cell = "frequency_Hz, velocity_um/s_rms\n1, 2\n2, " + "9" * 5000 + "\n"
    e = _err(long_cell)
    assert e.line == 3 and "too long" in str(e) and str(sf.MAX_LINE_CHARS) in str(e)
    e = _err("# " + "x" * 5000 + "\n" + GOOD)
    assert e.line == 1 and "too long" in str(e)
    for key in ("unit", "quantity", "kind"):
        with pytest.raises(StackValueError, match=key):
            read_floor_spectrum(GOOD, **{key: "m" * 10_000})
    spec = read_floor_spectrum(GOOD, label="L" * 10_000, source="S" * 10_000)
    assert len(spec.label) <= sf.NOTE_MAX_CHARS and len(spec.source) <= sf.NOTE_MAX_CHARS
    assert "velocity" in spec.source  # the kind survives a long file name
