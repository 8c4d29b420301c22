"""Sweeps: Fig. 4's surface, Fig. 5's peak trend and fits, Figs. 2–3's responses for several n."""

import numpy as np
import pytest

import vis_core as vc
from .reference import mp_db, mp_stage_responses


def test_surface_rows_equal_stacks_with_that_stiffness():
    # surface_db's continuant recurrence vs transmissibility's continued fraction:
    # two algorithms; agreement to 1e-9 dB is rounding (≈1e-13 relative × 8.7 dB, ×stages)
    stack = vc.Stack.uniform(6, 0.03, 1.0, 10.0)
    k = np.logspace(0, 5, 17)
    f = np.logspace(0, 3, 101)
    surf = vc.surface_db(stack, k, f)
    assert surf.shape == (17, 101)
    for i, ki in enumerate(k):
        np.testing.assert_allclose(surf[i], vc.transmissibility_db(stack.with_stiffness(ki), f), atol=1e-9)


def test_surface_with_per_stage_masses_and_dampings_uses_general_path():
    stack = vc.Stack([0.026] * 5 + [0.636], 81200, [3.5, 3.0, 3.5, 3.0, 3.5, 3.0], [0, 0.1, 0, 0.1, 0, 0.1])
    k = np.array([1e2, 8.12e4, 1e6])
    f = np.array([1.0, 30.0, 800.0, 5e3])
    surf = vc.surface_db(stack, k, f)
    for i, ki in enumerate(k):
        for j, fj in enumerate(f):
            ref = mp_stage_responses(stack.masses, [ki] * 6, stack.dampings, stack.loss_factors, fj)[-1]
            assert surf[i, j] == pytest.approx(mp_db(ref), abs=1e-8)  # dB image of 1e-9 relative


def test_surface_large_grid_is_blocked_consistently():
    # more columns than one block (8192): block edges must not change values
    stack = vc.Stack.uniform(4, 0.03, 8.1e4, 5.0)
    f = np.logspace(0, 4, 9000)
    surf = vc.surface_db(stack, [8.1e4, 1e3], f)
    np.testing.assert_allclose(surf[0], vc.transmissibility_db(stack, f), atol=1e-9)


def test_main_peak_matches_brute_force_dense_grid():
    # independent check: the maximum of a 2e5-point grid around the first mode
    stack = vc.Stack.uniform(4, 0.03, 8.1e4, 5.0)
    f_dense = np.linspace(60, 130, 200_001)
    db = vc.transmissibility_db(stack, f_dense)
    f_ref = f_dense[np.argmax(db)]
    f_peak, gain = vc.main_peak(stack)
    # grid spacing 3.5e-4 Hz: the true peak is within one spacing of the best sample
    assert f_peak == pytest.approx(f_ref, abs=5e-4)
    # ours is the true maximum: never below the best sample (1e-12 dB rounding), and
    # above it by at most the dB drop over half a grid step (< 1e-6 dB at this curvature)
    assert db.max() - 1e-12 <= gain <= db.max() + 1e-6


def test_main_peak_frequencies_vectorised_equals_one_at_a_time():
    stack = vc.Stack.uniform(6, 0.03, 1.0, 10.0)
    k = np.logspace(1, 5, 9)
    many = vc.main_peak_frequencies(stack, k)
    one = np.array([vc.main_peak_frequency(stack.with_stiffness(ki)) for ki in k])
    np.testing.assert_allclose(many, one, rtol=1e-7)  # both golden-section to ~1e-9


def test_undamped_main_peak_is_first_mode():
    stack = vc.Stack.uniform(3, 0.03, 8.1e4)
    f, g = vc.main_peak(stack)
    assert f == pytest.approx(vc.natural_frequencies(stack)[0], rel=1e-12) and g == np.inf
    np.testing.assert_allclose(vc.main_peak_frequencies(stack, [8.1e4, 4 * 8.1e4]), [f, 2 * f], rtol=1e-12)


def test_light_damping_peak_tends_to_first_mode():
    # C → 0: the main peak moves onto the undamped first mode
    f1 = vc.natural_frequencies(vc.Stack.uniform(6, 0.03, 8.1e4))[0]
    f_peak = vc.main_peak_frequency(vc.Stack.uniform(6, 0.03, 8.1e4, 1e-3))
    # ζ ≈ 1e-6: the shift is O(ζ²)
    assert f_peak == pytest.approx(f1, rel=1e-8)


def test_fit_power_law_recovers_an_exact_power_law():
    k = np.logspace(1, 5, 20)
    f = 0.2 * k**0.55
    f[3] = np.nan  # a K without a peak is skipped
    fit = vc.fit_power_law(k, f)
    assert fit.a == pytest.approx(0.2, rel=1e-12) and fit.b == pytest.approx(0.55, rel=1e-12)
    assert fit.r_squared == pytest.approx(1.0) and fit.n_points == 19


def test_equivalent_mass_of_a_single_stage_is_its_mass():
    # one stage with light damping: f_M = (1/2π)√(K/M), so M_eq = M
    stack = vc.Stack.uniform(1, 0.7, 1e3, 1e-3)
    k = np.logspace(2, 5, 7)
    fit = vc.fit_power_law(k, vc.main_peak_frequencies(stack, k))
    assert fit.b == pytest.approx(0.5, abs=1e-6)  # ζ ≤ 1e-4 across the range: shift O(ζ²)
    assert fit.equivalent_mass_kg == pytest.approx(0.7, rel=1e-6)


def test_peak_trend_shapes_and_exponent_rises_with_damping():
    stack = vc.Stack.uniform(6, 0.03, 1.0, 1.0)
    k = np.logspace(1, 5, 21)
    trend = vc.peak_trend(stack, k, [1.0, 10.0, 100.0])
    assert trend.peak_frequencies_hz.shape == (3, 21)
    b = [fit.b for fit in trend.fits]
    assert b[0] < b[1] < b[2]  # the paper's observation behind Eq. 8


def test_responses_for_n_rows_are_uniform_stacks():
    f = np.logspace(0, 4, 50)
    rows = vc.responses_for_n([4, 6, 8], 0.03, 8.1e4, 5.0, f)
    for row, n in zip(rows, (4, 6, 8)):
        np.testing.assert_allclose(row, vc.transmissibility_db(vc.Stack.uniform(n, 0.03, 8.1e4, 5.0), f), atol=1e-9)


def test_isolation_frequency_is_the_last_crossing():
    stack = vc.Stack([0.026] * 5 + [0.636], 81200, 3.5)
    f_iso = vc.isolation_frequency(stack, -120.0)
    assert vc.transmissibility_db(stack, [f_iso])[0] == pytest.approx(-120.0, abs=1e-9)
    above = np.logspace(np.log10(f_iso) + 1e-9, 6, 20_000)
    assert np.all(vc.transmissibility_db(stack, above) < -120.0)
    assert vc.head_resonance_requirement(stack, -120.0) == pytest.approx(10 * f_iso)
    # a lower stage reaches the target later
    assert vc.isolation_frequency(stack, -120.0, stage=3) > f_iso


def test_isolation_frequency_above_a_sharp_resonance():
    # nearly undamped: the response exceeds the target again at every mode, so the
    # answer must be above the highest natural frequency
    stack = vc.Stack.uniform(3, 0.03, 8.1e4, 1e-4)
    f_iso = vc.isolation_frequency(stack, -20.0)
    assert f_iso > vc.natural_frequencies(stack)[-1]


def test_required_attenuation():
    assert vc.required_attenuation_db() == pytest.approx(-120.0)
    assert vc.required_attenuation_db(1e-6, 1e-11) == pytest.approx(-100.0)
