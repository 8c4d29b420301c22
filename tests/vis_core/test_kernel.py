"""The evaluation kernel (vis_core._kernel) on inputs the Stack never produces: per-element,
frequency-dependent stiffness arrays, batch dimensions, blocks, derivatives and phases.

References are 50-digit mpmath dense solves (tests/vis_core/reference.py) fed the same
complex z_i(ω) values, or the kernel's own one-design results where the claim is that
batching and blocking change nothing.
"""

import mpmath as mp
import numpy as np
import pytest

from vis_core import _kernel

from .reference import mp_stage_responses_z

TWO_PI = 2 * np.pi
# The precision requirement of the solver (as tests/vis_core/test_precision.py): 1e-9
# relative in X_r/Y0; its dB image is 8.686 × 1e-9 ≈ 1e-8 dB.
RTOL = 1e-9
DB_ATOL = 1e-8


def _elements(f):
    """Five elements of three different kinds, at frequencies f [Hz]: z shape (5, nf).

    0, 3: an elastomer pad with a frequency-dependent complex modulus, K(f) = K0·(1 + (f/50)^0.3)
          and η(f) = 0.15 + 0.05·log10(1 + f) (stiffening and lossier with frequency);
    1: a pneumatic leg, K_s + K_a·jωτ/(1 + jωτ) (an air spring behind a restriction);
    2, 4: a steel spring with eddy-current damping, K + jωC.
    """
    w = TWO_PI * f
    pad = lambda k0: k0 * (1 + (f / 50.0) ** 0.3) * (1 + 1j * (0.15 + 0.05 * np.log10(1 + f)))  # noqa: E731
    leg = 2e3 + 6e3 * (1j * w * 0.01) / (1 + 1j * w * 0.01)
    spring = lambda k, c: k + 1j * w * c  # noqa: E731
    return np.array([pad(4e4), leg, spring(2e4, 2.0), pad(7e4), spring(5e4, 0.5)])


MASSES = np.array([0.2, 0.05, 0.08, 0.03, 0.5])
FREQS = np.array([0.7, 3.0, 11.0, 42.0, 150.0, 900.0, 7e3])


def _reference(masses, z, f):
    return [mp_stage_responses_z(masses, z[:, j], TWO_PI * f[j]) for j in range(f.size)]


def _rel(ours, ref):
    with mp.workdps(50):
        return float(abs(mp.mpc(complex(ours)) - ref) / abs(ref))


def test_frequency_dependent_elements_match_mpmath():
    z = _elements(FREQS)
    omega = TWO_PI * FREQS
    every = _kernel.stage_responses(MASSES, z, omega)
    top = _kernel.top_db(MASSES, z, omega)
    log_top = _kernel.top_log_response(MASSES, z, omega)
    for j, ref in enumerate(_reference(MASSES, z, FREQS)):
        for r in range(MASSES.size):
            assert _rel(every.response[r, j], ref[r]) <= RTOL, (j, r)
            assert every.db[r, j] == pytest.approx(float(20 * mp.log10(abs(ref[r]))), abs=DB_ATOL)
        assert top[j] == pytest.approx(float(20 * mp.log10(abs(ref[-1]))), abs=DB_ATOL)
        # ln T: its real part is ln|T|, its imaginary part an argument of T (mod 2π)
        assert log_top[j].real == pytest.approx(float(mp.log(abs(ref[-1]))), abs=1e-9)
        turns = (log_top[j].imag - float(mp.arg(ref[-1]))) / (2 * np.pi)
        assert turns == pytest.approx(round(turns), abs=1e-9)


def test_batch_dimensions_broadcast_without_changing_any_value():
    # designs × draws of masses against one element table, and per-design tables against
    # per-draw masses: every entry equals the one-design evaluation
    rng = np.random.default_rng(7)
    z = _elements(FREQS)
    omega = TWO_PI * FREQS
    masses = MASSES * rng.uniform(0.5, 2.0, size=(3, 4, 5))  # (designs, draws, n)
    got = _kernel.top_db(masses, z, omega)
    assert got.shape == (3, 4, FREQS.size)
    for d in range(3):
        for k in range(4):
            np.testing.assert_array_equal(got[d, k], _kernel.top_db(masses[d, k], z, omega))
    zs = z[None, None] * rng.uniform(0.8, 1.2, size=(3, 1, 5, 1))  # (designs, 1, n, nf)
    draws = masses[0]  # (draws, n)
    got = _kernel.top_db(draws, zs, omega)
    assert got.shape == (3, 4, FREQS.size)
    for d in range(3):
        for k in range(4):
            np.testing.assert_array_equal(got[d, k], _kernel.top_db(draws[k], zs[d, 0], omega))


def test_blocks_change_nothing(monkeypatch):
    rng = np.random.default_rng(3)
    f = np.logspace(-0.5, 4, 301)
    z = _elements(f)
    masses = MASSES * rng.uniform(0.5, 2.0, size=(6, 5))
    whole = _kernel.top_db(masses, z, TWO_PI * f), _kernel.stage_responses(masses, z, TWO_PI * f).db
    monkeypatch.setattr(_kernel, "BLOCK_POINTS", 7)  # blocks of a few rows × a few columns
    np.testing.assert_array_equal(_kernel.top_db(masses, z, TWO_PI * f), whole[0])
    np.testing.assert_array_equal(_kernel.stage_responses(masses, z, TWO_PI * f).db, whole[1])


def test_terms_add_up_and_a_single_element_row_means_identical_elements():
    f = np.logspace(0, 4, 200)
    w = TWO_PI * f
    k_term = np.array([[8.1e4 * (1 + 0.1j)]])  # (1, 1): every element, every frequency
    c_term = 1j * 3.5 * w[None, :]  # (1, nf)
    masses = np.array([0.026] * 5 + [0.636])
    summed = _kernel.top_db(masses, k_term + c_term, w)
    np.testing.assert_array_equal(_kernel.top_db(masses, (k_term, c_term), w), summed)
    # the continuant (stage axis of length 1) against the continued fraction on the same
    # z repeated per element: two algorithms, agreement to rounding (≤ 1e-9 dB)
    repeated = np.repeat(k_term + c_term, 6, axis=0)
    np.testing.assert_allclose(_kernel.top_db(masses, repeated, w), summed, rtol=0, atol=1e-9)


def test_continuant_falls_back_to_the_continued_fraction_below_underflow():
    # 150 identical stages at 30 kHz: ≈ −9000 dB, where the continuant overflows
    masses = np.full(150, 0.03)
    z = np.array([[8.1e4 + 1j * TWO_PI * 3e4 * 5.0]])
    w = np.array([TWO_PI * 3e4])
    ref = mp_stage_responses_z(masses, [complex(z[0, 0])] * 150, w[0])[-1]
    ref_db = float(20 * mp.log10(abs(ref)))
    assert ref_db < -6200
    assert _kernel.top_db(masses, z, w)[0] == pytest.approx(ref_db, rel=1e-10)


def test_log_derivative_matches_mpmath_differentiation():
    # d ln T/dω of the five mixed elements: dz/dω differentiated by hand for the spring
    # and the leg; the pads' dz/dω by the same formula's derivative
    f = np.array([2.0, 37.0, 400.0])
    w = TWO_PI * f

    def z_of(wv):
        fv = wv / (2 * mp.pi)
        pad = lambda k0: k0 * (1 + (fv / 50) ** mp.mpf(0.3)) * (1 + 1j * (mp.mpf(0.15) + mp.mpf(0.05) * mp.log10(1 + fv)))  # noqa: E731
        leg = 2e3 + 6e3 * (1j * wv * mp.mpf(0.01)) / (1 + 1j * wv * mp.mpf(0.01))
        return [pad(4e4), leg, 2e4 + 1j * wv * 2, pad(7e4), 5e4 + 1j * wv * mp.mpf(0.5)]

    def ln_t(wv):
        return mp.log(mp_stage_responses_z(MASSES, z_of(wv), wv)[-1])

    # central differences with a fixed step h = 1e-12·ω at 50 digits: truncation error
    # O(h²) ≈ 1e-24 relative, rounding 1e-50/h ≈ 1e-38 (the reference solve works at 50
    # digits, so mpmath's own adaptive step, which assumes more, cannot be used)
    with mp.workdps(50):
        z = np.array([[complex(v) for v in z_of(mp.mpf(x))] for x in w]).T
        dz = np.array([[complex(mp.diff(lambda t, i=i: z_of(t)[i], mp.mpf(x), h=mp.mpf(x) * 1e-12)) for i in range(5)]
                       for x in w]).T
        ref = [complex(mp.diff(ln_t, mp.mpf(x), h=mp.mpf(x) * 1e-12)) for x in w]
    ours = _kernel.top_log_derivative(MASSES, z, dz, w)
    # the derivative is a sum of terms as large as 1/(ζω) near a mode; 1e-9 relative
    # is the solver's requirement, far above float64 rounding of such sums
    np.testing.assert_allclose(ours, ref, rtol=1e-9)


def test_second_log_derivative_matches_mpmath_differentiation():
    # d ln T/dω and d² ln T/dω² for per-element rubber z = K(1 + jη) + jωC (affine in ω, as
    # top_log_derivatives requires), against mpmath's central differences at 50 digits with
    # h = 1e-10·ω: truncation O(h²) ≈ 1e-20 relative, rounding 1e-50/h² ≈ 1e-30
    masses = [0.02, 0.05, 0.03, 0.4]
    k, c, eta = [5e4, 8e4, 1e5, 3e4], [1.0, 2.0, 0.5, 3.0], [0.1, 0.0, 0.2, 0.05]
    f = np.array([3.0, 52.0, 61.0, 400.0])  # 52 and 61 Hz bracket the first resonance
    w = TWO_PI * f

    def ln_t(wv):
        z = [mp.mpf(ki) * (1 + 1j * mp.mpf(ei)) + 1j * wv * mp.mpf(ci) for ki, ci, ei in zip(k, c, eta)]
        return mp.log(mp_stage_responses_z(masses, z, wv)[-1])

    with mp.workdps(50):
        ref1 = [complex(mp.diff(ln_t, mp.mpf(x), 1, h=mp.mpf(x) * mp.mpf("1e-10"))) for x in w]
        ref2 = [complex(mp.diff(ln_t, mp.mpf(x), 2, h=mp.mpf(x) * mp.mpf("1e-10"))) for x in w]
    z = (np.array(k) * (1 + 1j * np.array(eta)))[:, None] + 1j * np.array(c)[:, None] * w[None, :]
    dz = (1j * np.array(c))[:, None]
    ours = _kernel.top_log_derivatives(masses, z, dz, w)
    # sums of terms as large as 1/(ζω)² near a mode: 1e-9 relative is the solver's
    # requirement, far above float64 rounding of such sums
    np.testing.assert_allclose(ours.first, ref1, rtol=1e-9)
    np.testing.assert_allclose(ours.second, ref2, rtol=1e-9)
    np.testing.assert_array_equal(ours.first, _kernel.top_log_derivative(masses, z, dz, w))


def test_phase_is_continuous_from_dc_for_mixed_elements():
    # the kernel's phase on a coarse grid equals np.unwrap of a grid fine enough that no
    # step comes near 180° (where unwrapping becomes ambiguous), started near DC: an
    # independent, grid-based definition of "continuous from DC"
    fine = np.logspace(-2, 4, 60_001)
    dense = np.unwrap(np.angle(_kernel.stage_responses(MASSES, _elements(fine), TWO_PI * fine).response), axis=-1)
    assert np.max(np.abs(np.diff(dense, axis=-1))) < np.radians(30)
    assert np.all(np.abs(dense[:, 0]) < 0.05)  # near 0 at 0.01 Hz: unwrapping starts on the right branch
    coarse_idx = np.arange(0, fine.size, 10_000)
    coarse = _kernel.stage_responses(MASSES, _elements(fine[coarse_idx]), TWO_PI * fine[coarse_idx]).phase_rad
    np.testing.assert_allclose(coarse, dense[:, coarse_idx], atol=1e-9)
    np.testing.assert_allclose(_kernel.top_log_response(MASSES, _elements(fine[coarse_idx]), TWO_PI * fine[coarse_idx]).imag,
                               dense[-1, coarse_idx], atol=1e-9)


def test_passive_angle_maps_the_lossless_branch_to_minus_pi():
    r = np.array([complex(-2.0, 0.0), complex(-2.0, -0.0), complex(0.5, 0.0), complex(-1.0, -1e-20), complex(1, 1)])
    np.testing.assert_allclose(_kernel.passive_angle(r), [-np.pi, -np.pi, 0.0, -np.pi, np.pi / 4])


def test_shapes_are_checked():
    with pytest.raises(ValueError, match="stage axis"):
        _kernel.top_db(np.ones(3), np.ones((2, 5), dtype=complex), np.ones(5))
