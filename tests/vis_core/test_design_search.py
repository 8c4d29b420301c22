"""Design search over n and plate mass (vis_core.design_space).

References: the 50-digit dense solve of Eqs. 4–6 (tests/vis_core/reference.py), the
closed-form modes of a uniform fixed–free chain (docs/MODEL.md, "Modes"), and vis_core.budget's
noise budget, which uses the lead's solver and its own (damped-mode) grid.
"""

import math

import numpy as np
import pytest

import vis_core as vc
from vis_core import budget as bd
from vis_core import design_space as ds
from vis_core.errors import StackValueError

from .reference import mp_db, mp_stage_responses

VITON = ds.RubberProperties(8.12e4, 3.5)


def test_vectorised_recurrence_matches_dense_solve_with_head_mass():
    masses = np.array([0.02, 0.1, 0.7])
    f = np.array([5.0, 60.0, 800.0, 5000.0])
    rub = ds.RubberProperties(8.12e4, 3.5, 0.2)
    got = 20 * ds.top_log10_magnitude(4, masses, 0.3, rub, f)
    for i, m in enumerate(masses):
        for j, fq in enumerate(f):
            ref = mp_db(mp_stage_responses([m] * 3 + [m + 0.3], [8.12e4] * 4, [3.5] * 4, [0.2] * 4, fq)[-1])
            # float64 recurrence vs 50-digit LU: ≤ 1e-9 dB even at −200 dB
            assert got[i, j] == pytest.approx(ref, abs=1e-9)


@pytest.mark.parametrize("n", [1, 3, 8])
def test_chain_modes_closed_form(n):
    m = np.array([0.026, 0.3])
    fhz, zeta = ds.uniform_chain_modes(n, m, 0.0, VITON)
    k = np.arange(1, n + 1)
    for row, mass in enumerate(m):
        w = 2 * math.sqrt(VITON.stiffness / mass) * np.sin((2 * k - 1) * np.pi / (2 * (2 * n + 1)))
        np.testing.assert_allclose(fhz[row], w / (2 * np.pi), rtol=1e-12)  # eigvalsh rounding
        np.testing.assert_allclose(zeta[row], w * VITON.damping / (2 * VITON.stiffness), rtol=1e-12)


def test_attenuation_search_margins_against_dense_solve():
    # plates ≥ 15 g keep every mode (≤ 2√(K/m)/2π = 743 Hz) below 800 Hz, so above 800 Hz
    # the response falls monotonically and the margin is −120 dB − dB(800 Hz) exactly.
    lim = ds.DesignLimits(max_stages=8, min_stages=5, max_total_mass_kg=2.0, plate_mass_range_kg=(0.015, 0.5), n_plate_masses=7)
    res = ds.design_search(VITON, ds.AttenuationRequirement(800.0, 120.0), lim)
    assert len(res) == 4 * 7
    for i in range(len(res)):
        n, m = int(res.n_stages[i]), float(res.plate_mass_kg[i])
        ref = mp_db(mp_stage_responses([m] * n, [8.12e4] * n, [3.5] * n, [0.0] * n, 800.0)[-1])
        assert res.margin_db[i] == pytest.approx(-120.0 - ref, abs=1e-8)  # float64 vs 50 digits
    feasible = res.total_mass_kg <= 2.0
    np.testing.assert_array_equal(res.feasible, feasible)
    np.testing.assert_array_equal(res.passes, feasible & (res.margin_db >= 0))
    best = res.best_index
    assert best is not None and res.passes[best]
    assert res.total_mass_kg[best] == res.total_mass_kg[res.passes].min()
    s = res.best_stack
    assert s.n == res.n_stages[best] and s.total_mass == pytest.approx(res.total_mass_kg[best], rel=1e-14)


def test_isolation_frequency_of_the_fig6_like_design():
    # 6 stages of 0.026 kg plus a 0.61 kg head = the paper's Fig. 6 stack (0.636 kg top)
    lim = ds.DesignLimits(max_stages=6, min_stages=6, plate_mass_range_kg=(0.026, 0.026), n_plate_masses=1, head_mass_kg=0.61)
    res = ds.design_search(VITON, ds.AttenuationRequirement(800.0, 120.0), lim)
    assert res.stack(0) == bd.fig6_stack().replace(stiffnesses=8.12e4)
    # Independent: find −120 dB on the dense solve by bisection (1 mHz): the isolation
    # frequency, log-interpolated on a 400/decade grid (0.58 % steps), is good to 0.05 %.
    lo, hi = 600.0, 800.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        d = mp_db(mp_stage_responses([0.026] * 5 + [0.636], [8.12e4] * 6, [3.5] * 6, [0.0] * 6, mid)[-1])
        lo, hi = (mid, hi) if d > -120 else (lo, mid)
    assert res.isolation_frequency_hz[0] == pytest.approx(lo, rel=5e-4)
    assert res.resonance_hz[0] == pytest.approx(22.5, rel=5e-3)  # main peak on the grid


def test_gap_noise_search_agrees_with_the_noise_budget():
    req = ds.GapNoiseRequirement("VC-C", head_f0_hz=30_000.0, head_q=10.0, target_m=1e-12)
    lim = ds.DesignLimits(max_stages=6, min_stages=2, max_total_mass_kg=3.0, plate_mass_range_kg=(0.02, 0.5), n_plate_masses=5)
    res = ds.design_search(VITON, req, lim)
    for i in (0, 7, len(res) - 1):
        nb = bd.noise_budget(res.stack(i), "VC-C", 30_000.0, 10.0)
        # different grids (undamped vs damped mode centres, both ζ/4 spacing): agree to 1e-3 dB
        assert res.margin_db[i] == pytest.approx(nb.margin_db, abs=1e-3)
    assert res.requirement.startswith("gap rms ≤ 1 pm on VC-C")


def test_progress_callback_and_records():
    calls = []
    lim = ds.DesignLimits(max_stages=4, n_plate_masses=3)
    res = ds.design_search(VITON, None, lim, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(3, 12), (6, 12), (9, 12), (12, 12)]
    recs = res.to_records()
    assert len(recs) == 12 and set(recs[0]) >= {"n_stages", "plate_mass_kg", "total_mass_kg", "passes", "margin_db"}
    assert sum(r["best"] for r in recs) == (res.best_index is not None)


def test_no_passing_design_gives_none():
    lim = ds.DesignLimits(max_stages=2, n_plate_masses=4)
    res = ds.design_search(VITON, ds.AttenuationRequirement(100.0, 200.0), lim)
    assert res.best_index is None and res.best_stack is None and not res.passes.any()


def test_rubber_inputs_and_validation():
    from vis_core import MATERIALS

    viton = MATERIALS["viton_toroidal_oliva1992"]
    assert ds.as_rubber(viton).stiffness == pytest.approx(8.12e4)
    assert ds.as_rubber({"stiffness": 1e4}).damping == 0.0
    with pytest.raises(StackValueError, match="rubber"):
        ds.as_rubber(3.0)
    with pytest.raises(StackValueError, match="stiffness"):
        ds.RubberProperties(-1.0)
    with pytest.raises(StackValueError, match="min_stages"):
        ds.DesignLimits(max_stages=2, min_stages=3)
    with pytest.raises(StackValueError, match="plate_mass_range_kg"):
        ds.DesignLimits(plate_mass_range_kg=(1.0, 0.1))
    with pytest.raises(StackValueError, match="requirement"):
        ds.design_search(VITON, "quiet")
    with pytest.raises(StackValueError, match="progress"):
        ds.design_search(VITON, progress=3)
    with pytest.raises(StackValueError, match="floor"):
        ds.GapNoiseRequirement(floor=1.0)


def test_several_rubbers_are_the_single_searches_side_by_side():
    """A list of rubbers gives each rubber's own search, in order, and the lightest passing of all."""
    rubbers = list(vc.MATERIALS.values())
    lim = ds.DesignLimits(max_stages=6, min_stages=3, max_total_mass_kg=3.0, plate_mass_range_kg=(0.02, 0.5), n_plate_masses=6)
    both = ds.design_search(rubbers, ds.AttenuationRequirement(800.0, 120.0), lim)
    alone = [ds.design_search(r, ds.AttenuationRequirement(800.0, 120.0), lim) for r in rubbers]
    assert len(both) == sum(len(a) for a in alone) and both.rubbers == tuple(rubbers)
    for key in ("n_stages", "plate_mass_kg", "margin_db", "isolation_frequency_hz", "resonance_hz", "passes"):
        np.testing.assert_array_equal(getattr(both, key), np.concatenate([getattr(a, key) for a in alone]))
    np.testing.assert_array_equal(both.rubber_index, np.repeat([0, 1], len(alone[0])))
    masses = [a.total_mass_kg[a.best_index] for a in alone if a.best_index is not None]
    assert both.best_index is not None and both.total_mass_kg[both.best_index] == min(masses)
    i = len(alone[0]) + 3  # a design on the second rubber builds its stack with that rubber
    assert both.stack(i).loss_factors[0] == rubbers[1].loss_factor and both.stack(i).dampings[0] == rubbers[1].damping
    rec = both.to_records()[i]
    assert rec["rubber"] == rubbers[1].name and rec["n_stages"] == both.n_stages[i]
    assert ds.design_search(rubbers[0], None, lim).to_records()[0]["rubber"] == rubbers[0].name
    assert ds.rubber_label(ds.RubberProperties(2e4, 1.0)) == "K 20000 N/m, C 1 N·s/m, η 0"  # no 2e+04
    seen = []
    ds.design_search(rubbers, None, lim, progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (len(both), len(both)) and all(b[0] > a[0] for a, b in zip(seen, seen[1:]))
    with pytest.raises(StackValueError, match="rubber"):
        ds.design_search([rubbers[0]] * (ds.MAX_RUBBERS + 1), None, lim)
    with pytest.raises(StackValueError, match="rubber"):
        ds.design_search(rubbers, None, lim, within=(vc.Chain([vc.paper_case("fig6").stack]), 0))


def test_robust_search_over_several_rubbers_is_each_rubbers_own():
    from vis_core.robustness import ParameterSpread, robust_design_search

    rubbers = list(vc.MATERIALS.values())
    lim = ds.DesignLimits(max_stages=7, min_stages=6, n_plate_masses=5)
    both = robust_design_search(rubbers, ParameterSpread(10, 20), limits=lim, draws=200, seed=4)
    alone = [robust_design_search(r, ParameterSpread(10, 20), limits=lim, draws=200, seed=4) for r in rubbers]
    # the same seed gives every rubber the same relative draws: each half is that rubber's search
    np.testing.assert_array_equal(both.probability, np.concatenate([a.probability for a in alone]))
    assert both.to_records()[len(alone[0])]["rubber"] == rubbers[1].name


def _digits(x: float) -> int:
    """Significant digits a double needs: the fewest d with float(f"{x:.{d}g}") == x."""
    return next(d for d in range(1, 18) if float(f"{x:.{d}g}") == x)


@pytest.mark.parametrize("count, lo, hi", [(60, 0.01, 1.0), (7, 0.0123456, 0.987654), (5000, 0.01, 1.0), (2, 0.2, 0.3)])
def test_plate_masses_are_readable_log_spaced_and_distinct(count, lo, hi):
    """The grid is np.geomspace's within its rounding (half a unit in the last digit kept: 3
    digits give 0.5 % at most), strictly increasing, with the range's ends as given and every
    inner mass written with the fewest digits (at least 3) that keep the grid increasing."""
    masses = vc.DesignLimits(plate_mass_range_kg=(lo, hi), n_plate_masses=count).plate_masses()
    exact = np.geomspace(lo, hi, count)
    assert masses[0] == lo and masses[-1] == hi
    assert np.all(np.diff(masses) > 0)
    digits = max([_digits(m) for m in masses[1:-1]], default=3)
    assert 3 <= digits <= 17
    np.testing.assert_allclose(masses, exact, rtol=0.5 * 10.0 ** (1 - digits))
    if count == 60:  # 2 decades in 59 steps of 8 %: 3 digits keep it increasing
        assert digits == 3
    if digits > 3:  # one digit fewer would have made two neighbours equal (or reversed them)
        fewer = np.array([float(f"{m:.{digits - 1}g}") for m in exact[1:-1]])
        assert not np.all(np.diff(np.concatenate([[lo], fewer, [hi]])) > 0)
