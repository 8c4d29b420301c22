"""Measured tip–sample noise files and their comparison with the budget (vis_core.gap_noise)."""

import numpy as np
import pytest

import vis_core as vc
from vis_core.errors import DataFileError, StackValueError
from vis_core.gap_noise import compare_gap_noise, decay_constant_from_barrier, read_gap_noise


def test_decay_constant_closed_form():
    # 2κ = 2√(2 m_e φ)/ħ: 4 eV → 2·√(2·9.1094e-31·4·1.6022e-19)/1.05457e-34 = 2.0492e10 1/m (by hand,
    # 5 digits: rel 1e-4), about one decade of current per Å (Chen 2008)
    assert decay_constant_from_barrier(4.0) == pytest.approx(2.0492e10, rel=1e-4, abs=0)
    assert np.exp(decay_constant_from_barrier(4.0) * 1e-10) == pytest.approx(np.exp(2.0492), rel=1e-4, abs=0)  # per ångström


def test_current_asd_becomes_gap_psd():
    text = "# unit: pA/sqrt(Hz)\n# label: head B\nfrequency_Hz, current_asd\n1, 10\n10, 2\n100, 1\n"
    two_kappa = 2.05e10
    m = read_gap_noise(text, setpoint_current_a=1e-9, decay_constant_per_m=two_kappa)
    # S_d = (ASD·1e-12)² / (2κ I0)² by hand
    np.testing.assert_allclose(m.gap_psd, (np.array([10, 2, 1]) * 1e-12) ** 2 / (two_kappa * 1e-9) ** 2, rtol=1e-14)
    assert m.quantity == "current" and m.label == "head B" and "2κ" in m.conversion


@pytest.mark.parametrize("unit,scale", [("m^2/Hz", 1.0), ("pm^2/Hz", 1e-24), ("fm/rtHz", 1e-30), ("pm/√Hz", 1e-24),
                                        ("nm/sqrt(Hz)", 1e-18), ("fm²/Hz", 1e-30)])
def test_z_units(unit, scale):
    m = read_gap_noise("frequency_Hz, z\n1, 4\n2, 9\n", unit=unit)
    raw = np.array([4.0, 9.0]) if "^2" in unit or "²" in unit else np.array([16.0, 81.0])
    np.testing.assert_allclose(m.gap_psd, raw * scale, rtol=1e-14)  # one multiply
    assert m.quantity == "displacement"


def test_unit_from_column_name():
    m = read_gap_noise("frequency_Hz, z_psd_pm^2/Hz\n1, 1\n2, 1\n")
    np.testing.assert_allclose(m.gap_psd, 1e-24, rtol=1e-14)


@pytest.mark.parametrize("text,kwargs,line,words", [
    ("frequency_Hz, z\n1, 1\n2, 1\n", {}, None, "unit of the values not given"),
    ("# unit: furlong\nfrequency_Hz, z\n1, 1\n2, 1\n", {}, None, "unknown unit"),
    ("# unit: m^2/Hz\nfrequency_Hz, z\n2, 1\n1, 1\n", {}, 4, "increase strictly"),
    ("# unit: m^2/Hz\nfrequency_Hz, z\n1, 1\n2, -1\n", {}, 4, "≥ 0"),
    ("# unit: m^2/Hz\nfrequency_Hz, z\n1, 1\n2\n", {}, 4, "expected 2 values"),
    ("# unit: m^2/Hz\nfrequency_Hz, z, extra\n1, 1, 1\n", {}, 2, "expected 2 columns"),
    ("", {}, None, "empty"),
    (b"\x00\x00", {}, 1, "binary"),
    # a line is bounded before it is split (vis_core.spectrum_file.MAX_LINE_CHARS = 1000)
    ("# unit: m^2/Hz\nfrequency_Hz, z\n1, 1\n2, " + "1" * 1500 + "\n", {}, 4, "line too long"),
])
def test_bad_files(text, kwargs, line, words):
    with pytest.raises(DataFileError) as err:
        read_gap_noise(text, **kwargs)
    assert words in str(err.value) and err.value.line == line


def test_current_needs_setpoint_and_decay():
    with pytest.raises(StackValueError, match="setpoint_current_a"):
        read_gap_noise("# unit: A^2/Hz\nfrequency_Hz, i\n1, 1\n2, 1\n")


def test_comparison_with_the_budget():
    stack = vc.paper_case("fig6").stack
    budget = vc.noise_budget(stack, "VC-C")
    f = np.geomspace(1.0, 1000.0, 300)
    # a "measurement" that is the prediction plus a flat electronic floor
    pred = np.exp(np.interp(np.log(f), np.log(budget.freq_hz), np.log(budget.gap_psd)))
    floor = 1e-28  # (10 fm)²/Hz
    text = "# unit: m^2/Hz\nfrequency_Hz, z\n" + "".join(f"{a!r}, {b!r}\n" for a, b in zip(f.tolist(), (pred + floor).tolist()))
    cmp = compare_gap_noise(read_gap_noise(text), budget, band_hz=(1.0, 1000.0))
    assert cmp.band_hz == (1.0, 1000.0)
    np.testing.assert_allclose(cmp.predicted_psd, pred, rtol=1e-12)
    # the predicted rms is the budget's own over the band
    assert cmp.predicted_rms == pytest.approx(vc.budget.band_rms(budget.freq_hz, budget.gap_psd, (1.0, 1000.0)),
                                              rel=1e-12, abs=0)
    # the measured rms: the prediction sampled at 300 lines misses part of the 21 Hz peak,
    # plus the flat floor's √(1e-28·999) = 0.32 pm — so it is neither far below nor far above
    assert cmp.measured_rms > np.sqrt(floor * 999) and abs(cmp.ratio_db) < 6
    with pytest.raises(StackValueError, match="band_hz"):
        compare_gap_noise(read_gap_noise(text), budget, band_hz=(0.1, 10.0))
