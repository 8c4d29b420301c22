"""Floor → stack → gap noise budget and the paper's Fig. 6 question (vis_core.budget).

Independent references: closed-form integrals of power laws, mpmath quadrature of the
closed-form SDOF integrand, the dense mpmath solve of Eqs. 4–6 (tests/vis_core/reference.py),
and the closed-form root of |H| = A (a quadratic in r²) for the head requirement.
"""

import math

import mpmath as mp
import numpy as np
import pytest

from vis_core import budget as bd
from vis_core.errors import StackValueError
from vis_core.floor import THIRD_OCTAVE_BANDWIDTH_RATIO, FloorSpectrum, criterion_spectrum
from vis_core.stack import Stack

from .reference import mp_stage_responses

FIG6 = dict(masses=[0.026] * 5 + [0.636], stiffnesses=[81200.0] * 6, dampings=[3.5] * 6, loss_factors=[0.0] * 6)


def _mp_top_abs(freq_hz, p=FIG6):
    return float(abs(mp_stage_responses(p["masses"], p["stiffnesses"], p["dampings"], p["loss_factors"], freq_hz)[-1]))


def _f0_min_closed_form(fp, allowed, q):
    """|H(r)| = A  ⇔  u²(1 − A²) + A²u(2 − 1/Q²) − A² = 0 with u = r²; smallest positive root.

    No positive root means |H| < A for every r: any head passes, f0_min = 0.
    """
    a2 = allowed**2
    a, b, c = 1 - a2, a2 * (2 - 1 / q**2), -a2
    if abs(a) < 1e-15:
        roots = [-c / b]
    else:
        d = b * b - 4 * a * c
        if d < 0:
            return 0.0
        roots = [(-b + math.sqrt(d)) / (2 * a), (-b - math.sqrt(d)) / (2 * a)]
    pos = [r for r in roots if r > 0]
    return fp / math.sqrt(min(pos)) if pos else 0.0


# -- integration --------------------------------------------------------------------
def test_cumulative_rms_is_exact_for_power_laws_on_a_coarse_grid():
    f = np.array([1.0, 3.0, 10.0, 100.0])
    # ∫_1^100 f^-3 df = (1 − 1e-4)/2; ∫ 1/f = ln 100; rounding only (rel 1e-12)
    assert bd.band_rms(f, f**-3.0) ** 2 == pytest.approx((1 - 1e-4) / 2, rel=1e-12)
    assert bd.band_rms(f, 1.0 / f) ** 2 == pytest.approx(math.log(100), rel=1e-12)
    assert bd.band_rms(f, 2.0 * np.ones(4)) ** 2 == pytest.approx(2 * 99, rel=1e-12)
    cum = bd.cumulative_rms(f, f**2.0)
    np.testing.assert_allclose(cum**2, (f**3 - 1) / 3, rtol=1e-12)


def test_cumulative_rms_with_zeros_falls_back_to_trapezoid():
    f = np.array([1.0, 2.0, 3.0])
    s = np.array([0.0, 2.0, 2.0])
    assert bd.band_rms(f, s) ** 2 == pytest.approx(0.5 * 2 * 1 + 2 * 1, rel=1e-14)


def test_cumulative_rms_validation():
    with pytest.raises(StackValueError, match="freq_hz"):
        bd.cumulative_rms([2.0, 1.0], [1.0, 1.0])
    with pytest.raises(StackValueError, match="psd"):
        bd.cumulative_rms([1.0, 2.0], [1.0, -1.0])
    with pytest.raises(StackValueError, match="psd"):
        bd.cumulative_rms([1.0, 2.0], [1.0, 1.0, 1.0])


# -- broadband budget vs quadrature -------------------------------------------------
def test_single_stage_budget_against_mpmath_quadrature():
    m, k, c = 0.5, 81200.0, 3.5  # f1 = 64.1 Hz, ζ = 0.0087: a sharp peak to resolve
    f0, q = 8000.0, 10.0
    stack = Stack([m], k, c)
    floor = criterion_spectrum("VC-C")  # 0.5 Hz – 20 kHz, constant velocity outside 1–80 Hz
    budget = bd.noise_budget(stack, floor, f0, q)
    v = 12.5e-6

    def integrand(f):
        w = 2 * mp.pi * f
        z = k + 1j * w * c
        t2 = abs(z / (z - m * w**2)) ** 2
        r = f / f0
        h2 = r**4 / ((1 - r**2) ** 2 + (r / q) ** 2)
        sx = v**2 / (THIRD_OCTAVE_BANDWIDTH_RATIO * f) / w**2
        return h2 * t2 * sx

    fn = math.sqrt(k / m) / (2 * math.pi)
    with mp.workdps(25):
        pts = [0.5, 10, fn * 0.9, fn * 0.99, fn, fn * 1.01, fn * 1.1, 1000, 7000, 8000, 9000, 20000]
        ref = float(mp.sqrt(mp.quad(integrand, pts)))
    # The grid is 400/decade plus 321 points across each mode (spacing ζ/4); the
    # piecewise power law then matches the resonance to ~1e-5. rel 1e-4 leaves margin.
    assert budget.gap_rms == pytest.approx(ref, rel=1e-4)
    assert budget.cumulative_gap_rms[-1] == budget.gap_rms
    assert np.all(np.diff(budget.cumulative_gap_rms) >= 0)


def test_budget_spectra_are_products_and_verdict_consistent():
    b = bd.noise_budget(bd.fig6_stack(), "VC-C")
    np.testing.assert_allclose(b.top_psd, np.abs(b.stack_transmissibility) ** 2 * b.floor_psd, rtol=1e-12)
    np.testing.assert_allclose(b.gap_psd, np.abs(b.head_transfer) ** 2 * b.top_psd, rtol=1e-12)
    assert b.margin_db == pytest.approx(20 * math.log10(1e-12 / b.gap_rms), rel=1e-12)
    assert b.passes == (b.gap_rms <= 1e-12)
    # Fig. 6 stack on a VC-C floor with an 8 kHz head: dominated by the 22.5 Hz
    # fundamental, which the head passes as (22.5/8000)² ≈ 8e-6 — not 1 pm quiet.
    assert not b.passes
    assert b.dominant_frequency_hz == pytest.approx(22.51, rel=2e-3)  # first mode (eigenvalue 22.510 Hz)


def test_floor_outside_its_own_range_is_zero_with_a_warning():
    floor = FloorSpectrum([30.0, 100.0], [1e-14, 1e-17])
    with pytest.warns(RuntimeWarning, match="fundamental is at 22.5 Hz"):
        b = bd.noise_budget(bd.fig6_stack(), floor, freq_hz=np.geomspace(1, 1000, 500))
    assert np.all(b.floor_psd[b.freq_hz < 30] == 0) and np.all(b.floor_psd[b.freq_hz > 100] == 0)


def test_minimum_head_resonance_for_floor_hits_the_target():
    stack = bd.fig6_stack()
    req = bd.minimum_head_resonance_for_floor(stack, "VC-C", head_q=10.0)
    assert 1e4 < req.f0_min_hz < 1e5
    at = bd.noise_budget(stack, "VC-C", req.f0_min_hz, 10.0)
    # brentq xtol 1e-13 in log10 f0; rms ∝ f0^-2 there, so the rms sits at the target to ~1e-12
    assert at.gap_rms == pytest.approx(1e-12, rel=1e-9)
    assert bd.noise_budget(stack, "VC-C", req.f0_min_hz * 1.01, 10.0).passes
    vec = bd.gap_rms_vs_head_resonance(stack, "VC-C", [8000.0, req.f0_min_hz])
    assert vec[0] == pytest.approx(req.gap_rms_at_paper_f0_m, rel=1e-12)


# -- the paper's question ------------------------------------------------------------
def test_fig6_stack_at_800_hz_matches_the_dense_solve_and_the_paper():
    ans = bd.fig6_head_question()
    ref = _mp_top_abs(800.0)
    # continued fraction vs 50-digit dense LU: float64 rounding over 6 stages (rel 1e-10)
    assert ans.paper_head.top_amplitude_m == pytest.approx(1e-6 * ref, rel=1e-10)
    # the paper reads "−120 dB at 800 Hz" off Fig. 6; ours is −122.42 dB. A graph reading
    # is good to a few dB, so the paper's statement holds within 3 dB, and on the safe side.
    assert 20 * math.log10(ref) == pytest.approx(-122.419, abs=1e-3)
    assert -123.0 < ans.stack_db_at_perturbation < -120.0


def test_fig6_gap_with_the_papers_8_khz_head():
    ans = bd.fig6_head_question(head_q=10.0)
    top = 1e-6 * _mp_top_abs(800.0)
    h = 0.01 / math.sqrt(0.99**2 + 0.01 / 100)  # r = 0.1, Q = 10, by hand
    assert ans.paper_head.gap_amplitude_m == pytest.approx(h * top, rel=1e-10)  # see above
    # The paper's conclusion: with an 8 kHz head the 1 µm, 800 Hz floor leaves < 1 pm at the gap.
    # Numbers: top plate 0.757 pm, gap 7.65e-3 pm, i.e. 42.3 dB below 1 pm.
    assert ans.paper_head.top_amplitude_m == pytest.approx(7.569e-13, rel=1e-3)
    assert ans.paper_head.gap_amplitude_m == pytest.approx(7.645e-15, rel=1e-3)
    assert ans.margin_db_paper_head == pytest.approx(42.33, abs=0.01)


@pytest.mark.parametrize("q", [0.8, 3.0, 10.0, 30.0, 100.0])
def test_lowest_head_resonance_matches_the_closed_form_root(q):
    ans = bd.fig6_head_question(head_q=q)
    allowed = 1e-12 / (1e-6 * _mp_top_abs(800.0))
    expected = _f0_min_closed_form(800.0, allowed, q)
    # brentq xtol 1e-13 in log10 r, closed form in float64: rel 1e-9 is generous
    assert ans.requirement.f0_min_hz == pytest.approx(expected, rel=1e-9)


def test_fig6_lowest_head_is_about_1_06_khz_at_q10():
    # Quadratic in r² by hand with A = 1 pm/0.7569 pm = 1.3211: r1 = 0.7570 → f0 = 800/0.757 = 1057 Hz.
    # rel 1e-3: the hand value is carried to 4 digits.
    assert bd.fig6_head_question(head_q=10.0).requirement.f0_min_hz == pytest.approx(1056.9, rel=1e-3)


def test_minimum_head_resonance_is_vectorised_over_frequency():
    stack = bd.fig6_stack()
    fp = np.array([[400.0, 800.0], [1200.0, 2000.0]])
    req = bd.minimum_head_resonance(stack, fp, head_q=10.0)
    assert req.f0_min_hz.shape == (2, 2)
    for i in np.ndindex(fp.shape):
        allowed = 1e-12 / (1e-6 * _mp_top_abs(fp[i]))
        assert req.f0_min_hz[i] == pytest.approx(_f0_min_closed_form(fp[i], allowed, 10.0), rel=1e-9)
    # above ~ 1 kHz the stack alone makes the gap quieter than 1 pm even at head resonance
    assert req.f0_min_hz[1, 1] == 0.0
    resp = bd.sinusoid_gap_response(stack, fp)
    assert resp.gap_amplitude_m.shape == (2, 2)


def test_validation_at_the_boundary():
    s = bd.fig6_stack()
    with pytest.raises(StackValueError, match="head_q"):
        bd.noise_budget(s, "VC-C", head_q=0)
    with pytest.raises(StackValueError, match="target_m"):
        bd.noise_budget(s, "VC-C", target_m=-1)
    with pytest.raises(StackValueError, match="floor"):
        bd.noise_budget(s, 12.5)
    with pytest.raises(StackValueError, match="stack"):
        bd.noise_budget("fig6", "VC-C")
    with pytest.raises(StackValueError, match="perturbation_hz"):
        bd.sinusoid_gap_response(s, -800.0)


# -- the README worked example -------------------------------------------------------
def _dense_top_transmissibility(masses, k, c, eta, f):
    """X_n/Y0 by a batched dense solve of Eqs. 4–6 (numpy.linalg.solve), independent of
    vis_core's continued fraction."""
    n = len(masses)
    w = 2 * np.pi * f
    z = k * (1 + 1j * eta) + 1j * w * c  # same element everywhere, shape (m,)
    a = np.zeros((f.size, n, n), dtype=complex)
    for i in range(n):
        a[:, i, i] = z - masses[i] * w**2 + (z if i + 1 < n else 0)
        if i + 1 < n:
            a[:, i, i + 1] = -z
            a[:, i + 1, i] = -z
    rhs = np.zeros((f.size, n, 1), dtype=complex)
    rhs[:, 0, 0] = z
    return np.linalg.solve(a, rhs)[:, -1, 0]


def test_worked_example_six_stage_viton_on_vc_c():
    from scipy.integrate import simpson

    masses = [0.1] * 5 + [0.6]
    stack = Stack(masses, 8.12e4, 3.5)
    b = bd.noise_budget(stack, "VC-C", 8000.0, 10.0, 1e-12)
    # independent: dense solve on 2e5 log-spaced points (≈100 per half-power bandwidth of the
    # ζ = 0.0029 fundamental), VC-C PSD and head by formula, Simpson's rule in ln f
    f = np.geomspace(0.5, 2e4, 200_001)
    t = _dense_top_transmissibility(masses, 8.12e4, 3.5, 0.0, f)
    r = f / 8000.0
    h2 = r**4 / ((1 - r**2) ** 2 + (r / 10.0) ** 2)
    sx = (12.5e-6) ** 2 / (THIRD_OCTAVE_BANDWIDTH_RATIO * f) / (2 * np.pi * f) ** 2
    ref = math.sqrt(simpson(h2 * np.abs(t) ** 2 * sx * f, x=np.log(f)))
    # both resolve the peak to ≲1e-5; rel 1e-4 allows for the two different rules
    assert b.gap_rms == pytest.approx(ref, rel=1e-4)
    # README numbers: 26.4 pm rms, fails by 28.4 dB, dominated by the 21.2 Hz fundamental
    assert b.gap_rms == pytest.approx(26.41e-12, rel=1e-3)
    assert b.margin_db == pytest.approx(-28.43, abs=0.01)
    assert b.dominant_frequency_hz == pytest.approx(21.19, rel=1e-3)
    need = bd.minimum_head_resonance_for_floor(stack, "VC-C", 10.0, 1e-12)
    assert need.f0_min_hz == pytest.approx(41.1e3, rel=2e-3)  # README states 41.1 kHz
