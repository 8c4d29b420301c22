"""Where the paper's lumped stack stops holding (vis_core.validity): the assumed geometry, by hand."""

from __future__ import annotations

import math

import pytest

import vis_core as vc
from vis_core.plate_modes import first_flexural_mode
from vis_core.validity import plate_validity, rubber_validity, stack_validity


def test_a_plate_is_a_free_steel_disc_ten_times_wider_than_thick():
    # 30 g of 304 steel (8000 kg/m³): volume π/4 D² h with D = 10 h -> h = (4 M / (100 π ρ))^(1/3)
    h = (4 * 0.03 / (100 * math.pi * 8000.0)) ** (1 / 3)
    expected = first_flexural_mode(193e9, 0.29, 8000.0, h, diameter_m=10 * h, support="free").frequency_hz
    limit = plate_validity(0.03)
    assert limit.frequency_hz == pytest.approx(expected, rel=1e-12)  # the same arithmetic, written twice
    assert "h = 3.63 mm" in limit.formula and "assumed" in limit.formula
    # A Kirchhoff plate of fixed proportions: f ∝ h / a² ∝ 1 / h ∝ M^(-1/3), exactly.
    assert plate_validity(0.03 * 8).frequency_hz == pytest.approx(expected / 2, rel=1e-9)


def test_the_rubber_standing_wave_is_one_viton_rings_whatever_the_count():
    # torus 3.6 mm OD, 1.3 mm cross-section: V = 2π² R r², R = 1.15 mm, r = 0.65 mm; viton 1850 kg/m³
    mass = 2 * math.pi**2 * 1.15e-3 * 0.65e-3**2 * 1850.0
    assert rubber_validity().frequency_hz == pytest.approx(0.5 * math.sqrt(8.12e4 / mass), rel=1e-12)


def test_the_lowest_limit_of_the_paper_stacks():
    fig2 = stack_validity(vc.Stack.uniform(6, 0.03, 8.1e4, 5.0))
    assert fig2.lowest_hz == pytest.approx(plate_validity(0.03).frequency_hz) and fig2.lowest.label == "plates 1–6"
    fig6 = stack_validity(vc.PAPER_CASES["fig6"].stack)  # five 26 g plates and the 636 g top
    assert fig6.lowest.label == "plate 6" and fig6.lowest_hz == pytest.approx(plate_validity(0.636).frequency_hz)
    assert [v.frequency_hz for v in fig6.limits] == sorted(v.frequency_hz for v in fig6.limits)
    # Above the paper's 1 kHz plots, as it should be: the paper's figures are within the model's range.
    assert fig6.lowest_hz > 1e3 and fig2.lowest_hz > 1e3


def test_bad_proportions_are_refused():
    with pytest.raises(vc.StackValueError, match="diameter_to_thickness"):
        plate_validity(0.03, diameter_to_thickness=0.5)
