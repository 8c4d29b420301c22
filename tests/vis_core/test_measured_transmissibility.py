"""Measured transmissibility files (CSV and UFF 58): good files, every bad case, the simulator."""

import os
import tempfile

import numpy as np
import pytest
import pyuff

import vis_core as vc
from vis_core.errors import DataFileError, StackValueError
from vis_core.measured_transmissibility import (
    MeasuredTransmissibility,
    read_transmissibility,
    read_transmissibility_csv,
    read_transmissibility_uff,
    simulate_transmissibility_measurement,
)

STACK = vc.Stack([0.1, 0.1, 0.3], 8.12e4, 3.5)


def _csv(meas, header="frequency_Hz, magnitude_dB, phase_deg, coherence"):
    rows = "".join(f"{float(f)!r}, {float(m)!r}, {float(p)!r}, {float(c)!r}\n"
                   for f, m, p, c in zip(meas.freq_hz, meas.magnitude_db, meas.phase_deg, meas.coherence))
    return f"# label: stack B\n# averages: {meas.averages}\n{header}\n{rows}"


def test_csv_round_trip_is_exact():
    meas = simulate_transmissibility_measurement(STACK, np.arange(2.0, 300.0, 0.5), seed=1)
    back = read_transmissibility_csv(_csv(meas))
    # repr() round-trips float64; dB → linear → dB costs a few ulp (rel 1e-13)
    np.testing.assert_array_equal(back.freq_hz, meas.freq_hz)
    np.testing.assert_allclose(back.magnitude, meas.magnitude, rtol=1e-13)
    np.testing.assert_array_equal(back.coherence, meas.coherence)
    np.testing.assert_array_equal(back.phase_deg, meas.phase_deg)
    assert back.has_phase and back.has_coherence and back.averages == 64 and back.label == "stack B"
    assert back.lines[0] == 4 and back.lines[-1] == 3 + len(meas)


def test_linear_magnitude_radians_blank_delimited_any_column_order():
    text = "f_Hz  coherence  phase_rad  magnitude\n1  0.9  0.0  1.0\n2  0.8  -0.5  2.0\n4  0.7  -3.0  0.5\n"
    m = read_transmissibility(text)
    np.testing.assert_array_equal(m.magnitude, [1.0, 2.0, 0.5])
    np.testing.assert_allclose(m.phase_deg, np.degrees([0.0, -0.5, -3.0]), rtol=1e-15)  # one multiply
    np.testing.assert_array_equal(m.coherence, [0.9, 0.8, 0.7])
    np.testing.assert_allclose(m.magnitude_db, [0.0, 20 * np.log10(2), 20 * np.log10(0.5)], rtol=1e-15)


def test_magnitude_only_file_has_fixed_shapes():
    m = read_transmissibility("frequency_Hz; magnitude_dB\n1; 0\n2; -3\n")
    assert m.phase_deg.shape == m.coherence.shape == (2,)
    assert not m.has_phase and not m.has_coherence
    assert np.all(np.isnan(m.phase_deg)) and np.all(m.coherence == 1.0)
    assert m.to_records()[0] == {"freq_hz": 1.0, "magnitude_db": 0.0, "phase_deg": None, "coherence": None}


H = "frequency_Hz, magnitude_dB, coherence\n"
BAD = [
    ("empty", "", None, "empty"),
    ("blank", "\n  \n", None, "empty"),
    ("header only", H, None, "no data rows"),
    ("no header", "1, 2, 0.5\n2, 3, 0.5\n", 1, "header row"),
    ("unknown column", "frequency_Hz, magnitude_dB, humidity\n1, 2, 3\n", 1, "unknown column"),
    ("no magnitude", "frequency_Hz, coherence\n1, 0.5\n2, 0.5\n", 1, "no magnitude column"),
    ("frequency not first", "magnitude_dB, frequency_Hz\n1, 2\n", 1, "first column"),
    ("kHz", "frequency_kHz, magnitude_dB\n1, 2\n", 1, "kHz"),
    ("phase without unit", "frequency_Hz, magnitude_dB, phase\n1, 2, 3\n", 1, "phase_deg or phase_rad"),
    ("two magnitudes", "frequency_Hz, magnitude_dB, magnitude\n1, 2, 3\n", 1, "both a dB and a linear"),
    ("missing value", H + "1, 0, 0.9\n2, 0\n", 3, "expected 3 values"),
    ("extra value", H + "1, 0, 0.9\n2, 0, 0.9, 7\n", 3, "expected 3 values"),
    ("non-monotonic", H + "1, 0, 0.9\n3, 0, 0.9\n2, 0, 0.9\n", 4, "increase strictly"),
    ("repeated frequency", H + "1, 0, 0.9\n1, 0, 0.9\n", 3, "increase strictly"),
    ("zero frequency", H + "0, 0, 0.9\n1, 0, 0.9\n", 2, "> 0 Hz"),
    ("negative coherence", H + "1, 0, 0.9\n2, 0, -0.01\n", 3, "within 0–1"),
    ("coherence above 1", H + "1, 0, 1.2\n2, 0, 0.9\n", 2, "within 0–1"),
    ("NaN magnitude", H + "1, 0, 0.9\n2, nan, 0.9\n", 3, "expected a number"),
    ("inf", H + "1, 0, 0.9\n2, 1e999, 0.9\n", 3, "out of range"),
    ("text cell", H + "1, 0, 0.9\n2, abc, 0.9\n", 3, "expected a number"),
    ("zero linear magnitude", "frequency_Hz, magnitude\n1, 1\n2, 0\n", 3, "> 0"),
    ("one row", H + "1, 0, 0.9\n", 2, "only one data row"),
    ("binary", b"frequency_Hz, magnitude_dB\n1, 2\n\x00\x01\x02", 3, "binary"),
    ("control character", "frequency_Hz, magnitude_dB\n1, 2\x07\n", 2, "binary"),
    ("not UTF-8", b"frequency_Hz, magnitude_dB\n1, \xff\n", 2, "UTF-8"),
    ("bad averages", "# averages: many\n" + H + "1, 0, 0.9\n2, 0, 0.9\n", 1, "averages"),
    # a line is bounded before it is split (vis_core.spectrum_file.MAX_LINE_CHARS = 1000)
    ("line too long", H + "1, 0, 0.9\n2, 0, " + "9" * 1200 + "\n", 3, "line too long"),
]


@pytest.mark.parametrize("name,data,line,words", BAD, ids=[b[0] for b in BAD])
def test_bad_csv_is_refused_with_its_line(name, data, line, words):
    with pytest.raises(DataFileError) as err:
        read_transmissibility_csv(data)
    assert err.value.line == line
    assert words in str(err.value)
    if line is not None:
        assert str(err.value).startswith(f"line {line}")


def test_oversized_file_is_refused_before_parsing():
    data = (H + "1, 0, 0.9\n" * 10).encode()
    with pytest.raises(DataFileError, match="too large"):
        read_transmissibility_csv(data, max_bytes=len(data) - 1)
    with pytest.raises(StackValueError, match="max_bytes"):
        read_transmissibility_csv(data, max_bytes=0)


def test_user_text_stays_plain():
    m = read_transmissibility_csv("# label: <b>bold</b>\n" + H + "1, 0, 0.9\n2, 0, 0.9\n")
    assert m.label == "<b>bold</b>"  # kept as text; the page shows it as text, never markup


# -- UFF 58 -------------------------------------------------------------------------------


def _uff_bytes(sets) -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "m.uff")
        uff = pyuff.UFF(path)
        for i, dset in enumerate(sets):
            uff.write_sets(dset, mode="overwrite" if i == 0 else "add")
        with open(path, "rb") as fh:
            return fh.read()


def _frf(freq, h, *, ordinate=12, denominator=12, even=False, func_type=4):
    return pyuff.prepare_58(func_type=func_type, rsp_node=3, rsp_dir=3, ref_node=0, ref_dir=3, x=freq, data=h,
                            abscissa_spacing=int(even), abscissa_spec_data_type=18,
                            ordinate_spec_data_type=ordinate, orddenom_spec_data_type=denominator, id1="stack B")


def test_uff_frf_with_coherence():
    meas = simulate_transmissibility_measurement(STACK, np.arange(0.25, 300.0, 0.25), seed=2)
    h = meas.magnitude * np.exp(1j * np.radians(meas.phase_deg))
    f0 = np.concatenate([[0.0], meas.freq_hz])  # analysers start at the 0 Hz line
    data = _uff_bytes([_frf(f0, np.concatenate([[1.0 + 0j], h]), even=True),
                       _frf(f0, np.concatenate([[1.0], meas.coherence]), ordinate=0, denominator=0, even=True,
                            func_type=6)])
    m = read_transmissibility(data)  # detected as UFF from its first line
    # the file keeps 12 significant digits (E20.12), the 0.25 Hz step exactly
    np.testing.assert_array_equal(m.freq_hz, meas.freq_hz)
    np.testing.assert_allclose(m.magnitude, meas.magnitude, rtol=1e-10)
    np.testing.assert_allclose(m.coherence, meas.coherence, rtol=0, atol=1e-11)
    # the file holds principal values; the reader unwraps them: equal modulo 360°
    wrapped = (m.phase_deg - meas.phase_deg + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(wrapped, 0.0, rtol=0, atol=1e-8)
    assert m.has_coherence and m.has_phase and m.label == "stack B"
    assert any("0 Hz" in note for note in m.notes)
    text = data.decode().splitlines()
    # point 3 of an even complex-double body sits on data line 1 + 3·2 // 4 (2 points per line)
    assert m.lines[2] == 1 + 13 + (3 * 2) // 4
    assert float(text[m.lines[2] - 1][40:60]) == pytest.approx(h[2].real, rel=1e-11)


def test_uff_refusals_name_the_line():
    f = np.array([1.0, 2.0, 4.0, 3.0])
    with pytest.raises(DataFileError) as err:
        read_transmissibility_uff(_uff_bytes([_frf(f, np.ones(4) + 0j)]))
    assert "increase strictly" in str(err.value) and err.value.line == 1 + 13 + 3  # uneven complex: 1 point a line
    with pytest.raises(DataFileError, match="not a transmissibility") as err:
        read_transmissibility_uff(_uff_bytes([_frf(f[:3], np.ones(3) + 0j, denominator=13)]))
    assert err.value.line == 11
    coh = _frf(f[:3], np.array([0.5, 1.5, 0.5]), ordinate=0, denominator=0, func_type=6)
    with pytest.raises(DataFileError, match="coherence must be within 0–1") as err:
        read_transmissibility_uff(_uff_bytes([_frf(f[:3], np.ones(3) + 0j), coh]))
    assert err.value.line > 13
    only_coh = _uff_bytes([coh])
    with pytest.raises(DataFileError, match="function type 4"):
        read_transmissibility_uff(only_coh)
    for junk in ("    -1\n    58\ngarbage\n    -1\n", "hello\n", "    -1\n  2411\n    -1\n"):
        with pytest.raises(DataFileError):
            read_transmissibility_uff(junk)
    with pytest.raises(DataFileError, match="binary"):
        read_transmissibility_uff(b"    -1\n    58b\x00\x01")
    with pytest.raises(StackValueError, match="index"):
        read_transmissibility_uff(_uff_bytes([_frf(f[:3], np.ones(3) + 0j)]), index=1)


def test_arrays_are_checked_like_files():
    with pytest.raises(StackValueError, match="coherence"):
        MeasuredTransmissibility.from_arrays([1, 2], magnitude_db=[0, 0], coherence=[0.5, -1])
    with pytest.raises(StackValueError, match="increasing"):
        MeasuredTransmissibility.from_arrays([2, 1], magnitude_db=[0, 0])
    with pytest.raises(StackValueError, match="exactly one"):
        MeasuredTransmissibility.from_arrays([1, 2])
    with pytest.raises(StackValueError, match="magnitude"):
        MeasuredTransmissibility.from_arrays([1, 2], magnitude=[1, 0])


def test_simulated_scatter_matches_the_random_error_it_claims():
    """ln|H| − ln|T| over σ from the true coherence is N(0, 1): Bendat and Piersol's Eq. 9.73."""
    f = np.arange(1.0, 2000.0, 0.1)
    meas = simulate_transmissibility_measurement(STACK, f, averages=32, seed=7)
    true_db = vc.transmissibility_db(STACK, f)
    g2 = 1.0 / ((1 + 1e-3) * (1 + 1e-10 / 10 ** (true_db / 10)))
    sigma = np.sqrt((1 - g2) / (2 * 32 * g2))
    ok = g2 > 0.5  # where the linearisation |1 + ε| ≈ 1 + Re ε holds
    z = (np.log(meas.magnitude) - true_db / 20 * np.log(10))[ok] / sigma[ok]
    # the sample std of ~19 000 normal values is 1 ± 0.005; 0.03 allows the second-order term
    assert abs(z.std() - 1.0) < 0.03 and abs(z.mean()) < 0.03
