"""Sweeps: Fig. 4's surface, Fig. 5's peak trend and fits, Figs. 2–3's responses for several n."""

import mpmath as mp
import numpy as np
import pytest

import vis_core as vc
from vis_core import sweeps

from .reference import mp_db, mp_stage_responses, mp_stage_responses_z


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


def test_main_peak_is_the_higher_of_two_close_peaks():
    # non-proportional damping moves a peak off its natural frequency and narrows it below a
    # grid step: its best sample lies 0.5 dB under its top, below the other peak's sample
    # (a random design on which the grid alone chose the lower peak, at 3.65 Hz). Reference:
    # the maximum of a dense grid around both peaks (spacing 1.2e-5 in ln f)
    stack = vc.Stack([0.038, 0.0168, 0.0673, 0.0284, 0.0675], 316.2, [5.04e-3, 5.547, 0.7454, 1.011e-3, 0.0636])
    f_dense = np.logspace(np.log10(2.0), np.log10(20.0), 200_001)
    db = vc.transmissibility_db(stack, f_dense)
    lower = f_dense < 6.0
    assert db[lower].max() > db.max() - 0.5  # two peaks of nearly equal height
    f_peak, gain = vc.main_peak(stack)
    assert f_peak == pytest.approx(f_dense[np.argmax(db)], rel=2e-5)  # within a dense-grid step
    assert db.max() - 1e-12 <= gain <= db.max() + 1e-6
    k = np.array([100.0, 316.2, 1000.0])
    ridge = vc.main_peak_frequencies(stack.with_stiffness(1.0), k)
    assert ridge[1] == pytest.approx(vc.main_peak_frequency(stack.with_stiffness(316.2)), rel=2e-13)


def test_main_peak_frequencies_vectorised_equals_one_at_a_time():
    stack = vc.Stack.uniform(6, 0.03, 1.0, 10.0)
    k = np.logspace(1, 5, 9)
    many = vc.main_peak_frequencies(stack, k)
    one = np.array([vc.main_peak_frequency(stack.with_stiffness(ki)) for ki in k])
    # the same root search, batched or not: both within the 1e-13 of the mpmath test below
    np.testing.assert_allclose(many, one, rtol=2e-13)


def _mp_peak_hz(stack, near_hz):
    """The maximum of |X_n/Y0|² near ``near_hz`` at 60 digits: the root of its derivative
    (central differences with step 1e-20·ω: truncation ≈ 1e-40, rounding ≈ 1e-40) by
    mpmath's Anderson–Björck iteration in a ±1e-7 bracket."""
    with mp.workdps(60):
        def t2(w):
            z = [mp.mpf(k) * (1 + 1j * mp.mpf(e)) + 1j * w * mp.mpf(c)
                 for k, c, e in zip(stack.stiffnesses, stack.dampings, stack.loss_factors)]
            return abs(mp_stage_responses_z(stack.masses, z, w, dps=60)[-1]) ** 2

        def slope(w):
            h = w * mp.mpf("1e-20")
            return (t2(w + h) - t2(w - h)) / (2 * h)

        w0 = 2 * mp.pi * mp.mpf(near_hz)
        w = mp.findroot(slope, (w0 * (1 - mp.mpf("1e-7")), w0 * (1 + mp.mpf("1e-7"))), solver="anderson", verify=False)
        return float(w / (2 * mp.pi))


PEAK_CASES = {
    "Fig. 2, 4 stages": vc.Stack.uniform(4, 0.03, 8.1e4, 5.0),
    "Fig. 6": vc.Stack([0.026] * 5 + [0.636], 81200, 3.5),
    "hysteretic only": vc.Stack.uniform(6, 0.03, 8.1e4, 0.0, 0.3),
    "heavy damping, soft (0.3 dB peak)": vc.Stack.uniform(6, 0.03, 300.0, 100.0),
    "heavy damping, stiff": vc.Stack.uniform(6, 0.03, 1e5, 100.0),
    "light damping (ζ ≈ 1e-6)": vc.Stack.uniform(6, 0.03, 8.1e4, 1e-3),
    "per-stage everything": vc.Stack([0.02, 0.05, 0.03, 0.4], [5e4, 8e4, 1e5, 3e4], [1.0, 2.0, 0.5, 3.0], [0.1, 0.0, 0.2, 0.05]),
}


@pytest.mark.parametrize("stack", PEAK_CASES.values(), ids=PEAK_CASES.keys())
def test_main_peak_matches_mpmath(stack):
    f, gain = vc.main_peak(stack)
    ref = _mp_peak_hz(stack, f)
    # the root of the analytic slope lands within a few ulp (≤ 1e-15 observed on these);
    # 1e-13 is what the docstring promises
    assert f == pytest.approx(ref, rel=1e-13, abs=0)
    ref_db = mp_db(mp_stage_responses(stack.masses, stack.stiffnesses, stack.dampings, stack.loss_factors, ref)[-1])
    assert gain == pytest.approx(ref_db, abs=1e-9)  # dB at the peak: the solver's 1e-9 relative


@pytest.mark.parametrize("zeta", [0.01, 0.1, 0.3, 0.6])
def test_single_stage_viscous_peak_closed_form(zeta):
    # |T|² = (1 + (2ζr)²)/((1 − r²)² + (2ζr)²) peaks at r² = (√(1 + 8ζ²) − 1)/(4ζ²)
    m, k = 0.1, 1e4
    fn = np.sqrt(k / m) / (2 * np.pi)
    c = 2 * zeta * np.sqrt(k * m)
    r = np.sqrt((np.sqrt(1 + 8 * zeta**2) - 1) / (4 * zeta**2))
    f, gain = vc.main_peak(vc.Stack.uniform(1, m, k, c))
    assert f == pytest.approx(r * fn, rel=1e-13, abs=0)
    t2 = (1 + (2 * zeta * r) ** 2) / ((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
    assert gain == pytest.approx(10 * np.log10(t2), abs=1e-10)


def test_single_stage_hysteretic_peak_is_at_the_natural_frequency():
    # T = (1 + jη)/(1 + jη − r²): |T| peaks at r = 1 exactly, at √(1 + η²)/η
    eta = 0.1
    f, gain = vc.main_peak(vc.Stack.uniform(1, 0.1, 1e4, 0.0, eta))
    assert f == pytest.approx(np.sqrt(1e4 / 0.1) / (2 * np.pi), rel=1e-13, abs=0)
    assert gain == pytest.approx(20 * np.log10(np.sqrt(1 + eta**2) / eta), abs=1e-10)


def test_a_ripple_is_not_a_peak_but_a_resonance_is():
    # K = 1 N/m, C = 100 N·s/m: the response rises 0.0005 dB above DC before it falls; K = 300
    # N/m: a maximum 0.3 dB above DC (both measured on a dense grid in test_paper_cases.py)
    f_dense = np.logspace(-3, 2, 20_001)
    ripple = vc.Stack.uniform(6, 0.03, 1.0, 100.0)
    assert 0 < vc.transmissibility_db(ripple, f_dense).max() < 1e-3
    assert np.isnan(vc.main_peak(ripple)).all()
    soft = vc.Stack.uniform(6, 0.03, 300.0, 100.0)
    assert vc.transmissibility_db(soft, f_dense).max() > 0.1
    assert np.isfinite(vc.main_peak(soft)).all()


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


@pytest.mark.parametrize("stack", [
    vc.Stack.uniform(6, 0.03, 1.0, 0.0),
    vc.Stack([0.026] * 5 + [0.636], 1.0, 0.0, [0.0, 0.1, 0.0, 0.1, 0.0, 0.1]),  # per-stage M and η
], ids=["uniform", "per-stage M and η"])
def test_peak_trend_batch_equals_one_damping_at_a_time(stack):
    # peak_trend searches every (C, K) row at once; each row is the same search as
    # main_peak_frequencies of the stack with that C (C = 0 included: undamped rows are
    # the first mode, or a hysteretic peak where η > 0), so the two agree to rounding
    k = np.logspace(0, 5, 41)
    cs = [0.0, 1.0, 10.0, 100.0, 1000.0]
    trend = vc.peak_trend(stack, k, cs)
    one = np.vstack([vc.main_peak_frequencies(stack.replace(dampings=c), k) for c in cs])
    np.testing.assert_array_equal(np.isnan(trend.peak_frequencies_hz), np.isnan(one))
    np.testing.assert_allclose(trend.peak_frequencies_hz, one, rtol=1e-14)
    assert np.isnan(one[-1]).sum() > 10 and np.isfinite(one).sum() > 100  # both kinds of row occur


def test_flat_maxima_stop_at_the_slope_rounding_floor(monkeypatch):
    # heavy damping and soft elements (C = 100 N·s/m, K = 1–10 N/m): maxima 1e-4 dB high and
    # so flat (ds/d ln f ≈ 1e-6) that the slope s is zero to float64 over a band of ~1e-9 in
    # f; main_peak rejects them as ripples, but the root search must still end there
    # promptly instead of bisecting that band down to 1e-14
    stack = vc.Stack.uniform(6, 0.03, 1.0, 100.0)
    k = np.logspace(0, 1, 11)
    f0 = 0.025 * np.sqrt(k)  # near each maximum (≈ 0.0233·√K Hz), inside the bracket below
    # (two start points, as the grid gives: the search takes the one nearer the root)
    calls = []
    slope = sweeps._log_slope
    monkeypatch.setattr(sweeps, "_log_slope", lambda *a: calls.append(1) or slope(*a))
    f = sweeps._slope_root(stack, 0.5 * f0, 2.0 * f0, np.stack([f0, 1.2 * f0]), k, None)
    assert len(calls) <= 12  # a Newton descent from 10 % off, then a step or two at the floor
    s, ds = slope(stack, f, k)
    assert np.all(np.abs(ds) < 1e-4)
    assert np.all(np.abs(s) < 1e-14)  # a few rounding errors of s: inside the band
    # against 60-digit mpmath: off by at most the band, |s|/|ds| ≲ 1e-14/1e-6 = 1e-8
    for i in (0, 5, 10):
        assert f[i] == pytest.approx(_mp_peak_hz(stack.with_stiffness(k[i]), f[i]), rel=1e-8, abs=0)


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
