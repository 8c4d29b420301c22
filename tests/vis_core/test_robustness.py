"""Monte Carlo over the rubber's spread (vis_core.robustness) against the plain per-draw loop.

The reference for every metric is the public single-stack API applied to each drawn stack
(isolation_frequency: Brent's method on a 400-per-decade grid; main_peak: golden section;
noise_budget: its own grid), through robustness.metrics_one_by_one.
"""

import numpy as np
import pytest
from scipy import special

import vis_core as vc
from vis_core.design_space import AttenuationRequirement, DesignLimits, GapNoiseRequirement
from vis_core.errors import StackValueError
from vis_core.robustness import (
    ParameterSpread,
    draw_elements,
    metrics_one_by_one,
    monte_carlo,
    pass_probability,
    robust_design_search,
)

FIG6 = vc.paper_case("fig6").stack
HYST = vc.Stack([0.2, 0.2, 0.2, 0.5], 8.12e4, 0.0, 0.3)


@pytest.mark.parametrize("stack", [FIG6, HYST], ids=["fig6 viscous", "hysteretic"])
def test_every_draw_agrees_with_the_plain_loop(stack):
    res = monte_carlo(stack, ParameterSpread(10, 20), draws=40, seed=3)
    ref = metrics_one_by_one(res)
    # both solve the last crossing to ~1e-13 (Illinois here, brentq xtol 1e-14 in ln f there)
    np.testing.assert_allclose(res.isolation_frequency_hz, ref["isolation_frequency_hz"], rtol=1e-9)
    # golden section on both sides; vis_core.main_peak reaches ≈ 1e-8 relative in f on a flat top
    np.testing.assert_allclose(res.main_peak_hz, ref["main_peak_hz"], rtol=3e-7)
    np.testing.assert_allclose(res.main_peak_db, ref["main_peak_db"], rtol=0, atol=1e-9)
    # our 20-per-decade + 41-per-mode grid is within 3e-4 of a converged integral (test below);
    # the budget's own grid within 1e-6
    np.testing.assert_allclose(res.gap_rms_m, ref["gap_rms_m"], rtol=5e-4)


def test_crossing_among_the_modes_agrees_too():
    """A level reached below the highest mode (−10 dB on Fig. 6) takes the scanning path."""
    res = monte_carlo(FIG6, ParameterSpread(10, 20), draws=20, seed=4, isolation_db=-10.0, floor=None)
    fn_top = np.array([vc.natural_frequencies(vc.Stack(FIG6.masses, k, c))[-1]
                       for k, c in zip(res.stiffnesses, res.dampings)])
    assert np.all(res.isolation_frequency_hz < fn_top)  # the path under test was taken
    ref = [vc.isolation_frequency(vc.Stack(FIG6.masses, k, c), -10.0) for k, c in zip(res.stiffnesses, res.dampings)]
    np.testing.assert_allclose(res.isolation_frequency_hz, ref, rtol=1e-9)  # as above


def test_probability_agrees_with_a_plain_loop_within_sampling_error():
    req = AttenuationRequirement(800.0, 120.0)
    res = monte_carlo(FIG6, ParameterSpread(10, 20), req, draws=2000, seed=11, floor=None)
    assert 0.2 < res.probability < 0.98  # an informative case: neither certain nor hopeless
    # an independent loop on its own draws (another seed), through the public API
    k, c, eta = draw_elements(FIG6, ParameterSpread(10, 20), 400, seed=12)
    loop = np.array([vc.isolation_frequency(vc.Stack(FIG6.masses, k[i], c[i], eta[i]), -120.0) <= 800.0
                     for i in range(400)])
    p = (res.probability * 2000 + loop.sum()) / 2400
    sigma = np.sqrt(p * (1 - p) * (1 / 2000 + 1 / 400))
    assert abs(res.probability - loop.mean()) < 3 * sigma  # a 3σ test: fails a correct code 0.3 % of the time
    # and on the very same draws, the loop's verdicts are the vectorised ones
    same = np.array([vc.isolation_frequency(vc.Stack(FIG6.masses, res.stiffnesses[i], res.dampings[i]), -120.0)
                     <= 800.0 for i in range(300)])
    np.testing.assert_array_equal(same, res.passes[:300])


def test_gap_rms_grid_is_converged():
    """The Monte Carlo's grid against the budget evaluated on its own, finer grid."""
    res = monte_carlo(FIG6, ParameterSpread(10, 20), draws=8, seed=2)
    for i in range(8):
        st = vc.Stack(FIG6.masses, res.stiffnesses[i], res.dampings[i])
        b = vc.noise_budget(st, "VC-C", res.head_f0_hz, res.head_q)
        assert res.gap_rms_m[i] == pytest.approx(b.gap_rms, rel=5e-4, abs=0)  # measured ≤ 3e-4


def test_same_seed_same_draws_and_spread_as_stated():
    a = monte_carlo(FIG6, ParameterSpread(15, 25, "uniform"), draws=1200, seed=7, floor=None)
    b = monte_carlo(FIG6, ParameterSpread(15, 25, "uniform"), draws=1200, seed=7, floor=None)
    np.testing.assert_array_equal(a.stiffnesses, b.stiffnesses)
    np.testing.assert_array_equal(a.isolation_frequency_hz, b.isolation_frequency_hz)
    fk = a.stiffnesses / FIG6.stiffnesses
    assert fk.min() >= 0.85 and fk.max() <= 1.15
    # uniform on ±15 %: std 15/√3 % = 8.66 %; 7200 values give it to ±0.07 % (1σ)
    assert fk.std() == pytest.approx(0.15 / np.sqrt(3), rel=0.03, abs=0)
    n = monte_carlo(FIG6, ParameterSpread(10, 20), draws=3000, seed=1, floor=None)
    fk = (n.stiffnesses / FIG6.stiffnesses - 1) / 0.10
    assert np.abs(fk).max() <= 3.0 + 1e-12  # truncated at ±3σ
    # truncated normal's std: √(1 − 2·3φ(3)/(2Φ(3) − 1)) = 0.9866; 18 000 values: ±0.005
    trunc = np.sqrt(1 - 2 * 3 * np.exp(-4.5) / np.sqrt(2 * np.pi) / (2 * special.ndtr(3) - 1))
    assert fk.std() == pytest.approx(trunc, rel=0.02, abs=0)
    c = monte_carlo(FIG6, ParameterSpread(10, 20), draws=1200, seed=8, floor=None)
    assert not np.array_equal(c.stiffnesses, a.stiffnesses)


def test_no_spread_gives_the_design_itself():
    res = monte_carlo(FIG6, ParameterSpread(0, 0), draws=5, seed=0)
    for key in ("isolation_frequency_hz", "main_peak_hz", "main_peak_db", "gap_rms_m"):
        np.testing.assert_array_equal(getattr(res, key), np.full(5, res.nominal[key]))
    assert res.probability in (0.0, 1.0) and res.probability == float(res.nominal["passes"])
    # the nominal design against the public API
    assert res.nominal["isolation_frequency_hz"] == pytest.approx(vc.isolation_frequency(FIG6), rel=1e-9, abs=0)


def test_gap_noise_requirement_and_result_shapes():
    req = GapNoiseRequirement("VC-C", 8000.0, 10.0, 24.5e-12)  # near the nominal 24.4 pm: informative
    res = monte_carlo(FIG6, ParameterSpread(10, 20), req, draws=300, seed=5)
    np.testing.assert_array_equal(res.passes, res.gap_rms_m <= 24.5e-12)
    assert 0.1 < res.probability < 0.9
    assert res.head_f0_hz == 8000.0 and "VC-C" in res.floor_label and res.gap_band_hz == (0.5, 20000.0)
    counts, edges = res.histogram("gap_rms_m", bins=25)
    assert counts.shape == (25,) and edges.shape == (26,) and counts.sum() == 300
    q = res.quantiles()
    assert set(q) == set(res.METRICS) and all(v.shape == (3,) for v in q.values())
    p, se, (lo, hi) = pass_probability(res.passes)
    assert (p, se) == (res.probability, res.probability_stderr) and lo <= p <= hi


def test_wilson_interval_known_values():
    # Wilson (1927) score interval: 8/10 → (0.4902, 0.9433); 0/20 → (0, 0.1611) (standard tables)
    _, _, (lo, hi) = pass_probability([True] * 8 + [False] * 2)
    assert (lo, hi) == (pytest.approx(0.4902, abs=5e-5), pytest.approx(0.9433, abs=5e-5))
    p, se, (lo, hi) = pass_probability([False] * 20)
    assert p == 0 and se == 0 and lo == 0 and hi == pytest.approx(0.1611, abs=5e-5)


def test_dask_gives_the_same_results():
    a = monte_carlo(FIG6, ParameterSpread(10, 20), draws=1100, seed=9, floor=None)
    b = monte_carlo(FIG6, ParameterSpread(10, 20), draws=1100, seed=9, floor=None, scheduler="local")
    np.testing.assert_array_equal(a.stiffnesses, b.stiffnesses)  # bit for bit: the same chunks, seeded alike
    np.testing.assert_array_equal(a.isolation_frequency_hz, b.isolation_frequency_hz)
    np.testing.assert_array_equal(a.main_peak_db, b.main_peak_db)


def test_robust_design_search_ranks_by_probability():
    lim = DesignLimits(max_stages=8, min_stages=6, n_plate_masses=12)
    res = robust_design_search(vc.MATERIALS["viton_toroidal_oliva1992"], ParameterSpread(10, 20), limits=lim,
                               draws=500, seed=1)
    feas = res.search.feasible
    assert np.all(np.isfinite(res.probability[feas])) and np.all(np.isnan(res.probability[~feas]))
    assert res.best_index is not None and res.probability[res.best_index] >= 0.95
    lighter = res.meets & (res.search.total_mass_kg < res.search.total_mass_kg[res.best_index])
    assert not lighter.any()
    p = res.probability[res.ranking]
    assert np.all(np.diff(p) <= 0)
    # one design against its own Monte Carlo on other draws: within sampling error
    i = int(res.ranking[len(res.ranking) // 2])
    mc = monte_carlo(res.stack(i), ParameterSpread(10, 20), draws=1000, seed=77, floor=None)
    pp = (res.probability[i] * 500 + mc.probability * 1000) / 1500
    assert abs(res.probability[i] - mc.probability) <= 3 * np.sqrt(pp * (1 - pp) * (1 / 500 + 1 / 1000)) + 1e-12
    # with no spread the probabilities are the nominal verdicts
    zero = robust_design_search(vc.MATERIALS["viton_toroidal_oliva1992"], ParameterSpread(0, 0), limits=lim,
                                draws=3, seed=1)
    np.testing.assert_array_equal(zero.probability[feas] == 1.0, zero.search.passes[feas])
    rec = res.to_records()[res.best_index]
    assert rec["meets"] and rec["best"] and rec["probability"] == res.probability[res.best_index]


def test_refusals_name_the_parameter():
    with pytest.raises(StackValueError, match="stiffness_pct"):
        ParameterSpread(40, 10)  # normal: ±3σ would reach 0
    with pytest.raises(StackValueError, match="damping_pct"):
        ParameterSpread(10, 100, "uniform")
    with pytest.raises(StackValueError, match="distribution"):
        ParameterSpread(10, 10, "lognormal")
    for kwargs, name in (({"draws": 0}, "draws"), ({"seed": -1}, "seed"), ({"scheduler": "nowhere"}, "scheduler"),
                         ({"requirement": "120 dB"}, "requirement"), ({"spread": (10, 20)}, "spread"),
                         ({"isolation_db": 3.0}, "isolation_db"), ({"floor": "VC-Z"}, "criterion")):
        with pytest.raises(StackValueError, match=name):
            monte_carlo(FIG6, **kwargs)
    with pytest.raises(StackValueError, match="min_probability"):
        robust_design_search(vc.MATERIALS["viton_toroidal_oliva1992"], min_probability=1.5)


def _plain_search_counts(rubber, spread, lim, req, draws, seed):
    """Passing draws per design by the public single-stack API, design by design, draw by draw:
    the same draws as the search (draw_elements with the search's max_stages columns)."""
    counts = {}
    for n in range(lim.min_stages, lim.max_stages + 1):
        for m in lim.plate_masses():
            if n * m + lim.head_mass_kg > lim.max_total_mass_kg:
                continue
            masses = np.full(n, m)
            masses[-1] += lim.head_mass_kg
            nominal = vc.Stack(masses, rubber.stiffness, rubber.damping, rubber.loss_factor)
            k, c, eta = draw_elements(nominal, spread, draws, seed, n_columns=lim.max_stages)
            counts[(n, m)] = sum(
                vc.isolation_frequency(vc.Stack(masses, k[i], c[i], eta[i]), -req.attenuation_db) <= req.freq_hz
                for i in range(draws)
            )
    return counts


@pytest.mark.parametrize("rubber", [vc.MATERIALS["viton_toroidal_oliva1992"], vc.MATERIALS["viton_ligo_hysteretic"]],
                         ids=["viscous", "hysteretic"])
def test_robust_search_counts_are_the_plain_loops_on_the_same_draws(rubber):
    """The search decides most designs × draws by one evaluation at f_req (where the pair's highest
    mode lies below it) and the rest by the crossing search: both against the public API."""
    from vis_core.robustness import _top_mode_bound_hz

    lim = DesignLimits(max_stages=4, min_stages=3, n_plate_masses=16, plate_mass_range_kg=(0.006, 0.6),
                       max_total_mass_kg=2.0)  # 31 designs, one of them near the boundary (P ≈ 0.3–0.5)
    spread, req, draws = ParameterSpread(10, 20), AttenuationRequirement(800.0, 120.0), 40
    res = robust_design_search(rubber, spread, req, lim, draws=draws, seed=5)
    loop = _plain_search_counts(rubber, spread, lim, req, draws, 5)
    got = {(int(res.search.n_stages[i]), float(res.search.plate_mass_kg[i])): res.probability[i] * draws
           for i in np.nonzero(res.search.feasible)[0]}
    assert got.keys() == loop.keys()
    for key, count in loop.items():
        assert got[key] == count, key  # the same draws: the same verdicts, not just the same rate
    p = np.array(list(got.values())) / draws
    assert np.any((p > 0) & (p < 1)) and np.any(p == 0) and np.any(p == 1)  # informative designs
    # both paths were taken: some pairs' mode bound lies above f_req, most below
    k = draw_elements(vc.Stack(np.ones(4), rubber.stiffness, rubber.damping), spread, draws, 5)[0]
    light = 1.05 * _top_mode_bound_hz(np.full((1, 1, 4), 0.006), k[None])
    heavy = 1.05 * _top_mode_bound_hz(np.full((1, 1, 4), 0.3), k[None])
    assert np.any(light > 800.0) and np.all(heavy < 800.0)


def test_robust_search_on_dask_gives_the_same_probabilities():
    lim = DesignLimits(max_stages=7, min_stages=6, n_plate_masses=8)
    rub = vc.MATERIALS["viton_toroidal_oliva1992"]
    a = robust_design_search(rub, ParameterSpread(10, 20), limits=lim, draws=1100, seed=3)
    b = robust_design_search(rub, ParameterSpread(10, 20), limits=lim, draws=1100, seed=3, scheduler="local")
    np.testing.assert_array_equal(a.probability, b.probability)  # three chunks of draws per n, on two workers
    np.testing.assert_array_equal(a.ranking, b.ranking)


@pytest.mark.parametrize("rubber, target_m", [(vc.MATERIALS["viton_toroidal_oliva1992"], 30e-12),
                                              (vc.MATERIALS["viton_ligo_hysteretic"], 4e-12)],
                         ids=["viscous 30 pm", "hysteretic 4 pm"])
def test_gap_search_rejects_only_what_fails(rubber, target_m):
    """The gap-noise search rejects a pair when the segments of its first mode's points alone exceed
    the target: the verdicts are the full grid's (robustness._chunk_metrics) pair for pair, and
    counted draw by draw they agree with the budget's own per-stack rms (vis_core.noise_budget)
    wherever that rms is not within its grid's 5e-4 of the target."""
    from vis_core import robustness as rb

    req = GapNoiseRequirement("VC-C", 8000.0, 10.0, target_m)
    _, settings = rb._requirement_and_settings(req, None, 8000.0, 10.0, None, ())
    spread = ParameterSpread(10, 20)
    fk, fd = rb._chunk_factors(spread, 6, 0, 40, 6)
    rows = []
    for n, m, head in ((2, 0.05, 0.0), (4, 0.1, 0.0), (6, 0.6, 0.0), (3, 0.02, 0.6)):  # nominal rms far, far, near, near
        masses = np.full(n, m)
        masses[-1] += head
        rows.append((np.tile(masses, (40, 1)), rubber.stiffness * fk[:, :n], rubber.damping * fd[:, :n],
                     rubber.loss_factor * fd[:, :n]))
    for masses, k, c, eta in rows:
        got = rb._gap_verdicts(masses, k, c, eta, settings)
        np.testing.assert_array_equal(got, rb._chunk_metrics(masses, k, c, eta, settings)["passes"])
        budget = np.array([vc.noise_budget(vc.Stack(masses[i], k[i], c[i], eta[i]), "VC-C", 8000.0, 10.0).gap_rms
                           for i in range(40)])
        clear = np.abs(budget / target_m - 1) > 1e-3
        np.testing.assert_array_equal(got[clear], budget[clear] <= target_m)
    # both paths were taken: two stages of 50 g have their modes within e² of each other (the full
    # grid decides), four of 100 g do not (the first mode's segments may reject)
    alone = []
    for masses, k, c, eta in rows[:2]:
        modes_hz, _ = rb._modes(masses, k, c, eta)
        alone.append(modes_hz[:, 1] * np.exp(-rb.MODE_REACH) > modes_hz[:, 0] * np.exp(rb.MODE_REACH))
    assert not alone[0].all() and alone[1].all()
    verdicts = np.concatenate([rb._gap_verdicts(*r, settings) for r in rows])
    assert verdicts.any() and not verdicts.all()


def test_gap_power_is_the_budget_rule():
    """The log-domain integration of the gap (robustness._gap_power) against the budget's own
    rule (vis_core._integration.segment_integrals) on the same integrand: mathematically the
    same number, so they agree to rounding; on grids with repeated points (the clipped mode
    points), values spanning 300 decades and steep and flat segments."""
    from vis_core import robustness as rb
    from vis_core._integration import segment_integrals

    floor = vc.criterion_spectrum("VC-C")
    rng = np.random.default_rng(4)
    grid = np.sort(np.exp(rng.uniform(np.log(0.5), np.log(2e4), (50, 120))), axis=1)
    grid[:, 10] = grid[:, 11]  # a repeated point: a zero-width segment
    grid[:, 0], grid[:, -1] = 0.5, 2e4  # the floor's ends
    # |T| as a random walk in log10, up to 3 decades a segment, kept above 1e-60 (the budget's
    # rule takes its trapezoid where |T|² underflows to 0 or a segment's power overflows)
    log_t = np.maximum(np.cumsum(rng.uniform(-3.0, 1.5, grid.shape), axis=1) * rng.uniform(0.0, 1.0, (50, 1)), -60)
    log_t[:, 60:64] = log_t[:, 60:61]  # flat in |T|
    got = rb._gap_power(grid, log_t, floor, 8000.0, 10.0)
    r2 = (grid / 8000.0) ** 2
    gap = r2 * r2 / ((1 - r2) ** 2 + r2 / 100.0) * floor.resample(grid.ravel()).reshape(grid.shape) * 10.0 ** (2 * log_t)
    ref = segment_integrals(grid, gap).sum(axis=1)
    assert np.all(ref > 0)
    # ~1e-14 measured: the same rule through logarithms; 1e-11 leaves room for 120 segments' rounding
    np.testing.assert_allclose(got, ref, rtol=1e-11, atol=0)
    # a floor with zeros takes the budget's rule itself (trapezoid against a zero end)
    holed = vc.FloorSpectrum(floor.freq_hz, np.where(floor.freq_hz > 100.0, 0.0, floor.displacement_psd), "holed")
    gap0 = gap / floor.resample(grid.ravel()).reshape(grid.shape) * holed.resample(grid.ravel()).reshape(grid.shape)
    np.testing.assert_allclose(rb._gap_power(grid, log_t, holed, 8000.0, 10.0),
                               segment_integrals(grid, gap0).sum(axis=1), rtol=1e-14, atol=0)  # the same rule


@pytest.mark.parametrize("rubber", [vc.MATERIALS["viton_toroidal_oliva1992"], vc.MATERIALS["viton_ligo_hysteretic"]],
                         ids=["viscous", "hysteretic"])
def test_gap_search_runs_are_runs_of_the_full_grid(rubber):
    """The partial sums that reject a pair in the gap-noise search are sums over contiguous runs of
    the pair's full grid: each run holds exactly the full grid's points between its ends, the runs
    tile the first mode's span, and their sum never exceeds the full sum (so a rejection is a
    rejection by the full integral)."""
    from vis_core import robustness as rb

    req = GapNoiseRequirement("VC-C", 8000.0, 10.0, 1e-12)
    _, s = rb._requirement_and_settings(req, None, 8000.0, 10.0, None, ())
    lo, hi = s.floor.freq_hz[0], s.floor.freq_hz[-1]
    fk, fd = rb._chunk_factors(ParameterSpread(10, 20), 8, 0, 60, 8)
    base = rb._base_points(lo, hi, 1)[0]
    checked = 0
    for n, m in ((1, 0.5), (2, 0.03), (3, 0.3), (5, 0.01), (8, 0.6)):
        k, c, eta = (rubber.stiffness * fk[:, :n], rubber.damping * fd[:, :n], rubber.loss_factor * fd[:, :n])
        masses = np.full((60, n), m)
        modes_hz, zeta = rb._modes(masses, k, c, eta)
        full = rb._response_grid(modes_hz, zeta, lo, hi)
        first = rb._mode_points(modes_hz[:, :1], zeta[:, :1], lo, hi)
        second = rb._mode_points(modes_hz[:, 1:2], zeta[:, 1:2], lo, hi) if n > 1 else first[:, :0]
        ok = np.ones(60, dtype=bool) if n < 3 else modes_hz[:, 2] * np.exp(-rb.MODE_REACH) > first[:, -1]
        total = np.zeros(60)
        runs = [run for stage in rb._FIRST_MODE_STAGES for run in stage]
        assert sorted(runs)[0][0] == 0 and sorted(runs)[-1][1] == rb.MODE_POINTS - 1
        assert all(a[1] == b[0] for a, b in zip(sorted(runs), sorted(runs)[1:]))  # end to end
        for i0, i1 in runs:
            pts = rb._run_points(first, i0, i1, second, base)
            for r in np.nonzero(ok)[0]:
                fa, fb = first[r, i0], first[r, i1]
                want = full[r][(full[r] >= fa) & (full[r] <= fb)]
                np.testing.assert_array_equal(np.unique(pts[r]), np.unique(want))
                checked += 1
            total += rb._gap_power(pts, rb._log10_response(masses, k, c, eta, pts), s.floor, 8000.0, 10.0)
        whole = rb._gap_power(full, rb._log10_response(masses, k, c, eta, full), s.floor, 8000.0, 10.0)
        span = np.array([rb._gap_power(full[r : r + 1][:, (full[r] >= first[r, 0]) & (full[r] <= first[r, -1])],
                                       rb._log10_response(masses[r : r + 1], k[r : r + 1], c[r : r + 1],
                                                          eta[r : r + 1],
                                                          full[r : r + 1][:, (full[r] >= first[r, 0])
                                                                           & (full[r] <= first[r, -1])]),
                                       s.floor, 8000.0, 10.0)[0] for r in range(60)])
        # the three runs tile the first mode's span: their sum is the span's, to rounding
        np.testing.assert_allclose(total[ok], span[ok], rtol=1e-12, atol=0)
        assert np.all(total[ok] <= whole[ok] * (1 + 1e-12))  # a part of the full sum, to rounding
        assert np.all(total[ok] < whole[ok])  # and a strict part: other segments carry power
    assert checked > 600


def test_gap_search_parts_tile_the_grid_and_near_verdicts_take_the_whole_grid():
    """The rest of a pair's grid is summed in runs (above the first mode's span, then below it)
    that, with the span, tile the grid: their sum is the whole grid's. A pair whose sum lies
    within the verdict margin of target² is summed again whole (robustness._chunk_metrics): a
    target set to a pair's own rms gives that pair a pass, exactly as the full integral does."""
    from vis_core import robustness as rb

    rubber = vc.MATERIALS["viton_ligo_hysteretic"]
    req = GapNoiseRequirement("VC-C", 8000.0, 10.0, 4e-12)
    _, s = rb._requirement_and_settings(req, None, 8000.0, 10.0, None, ())
    lo, hi = s.floor.freq_hz[0], s.floor.freq_hz[-1]
    fk, fd = rb._chunk_factors(ParameterSpread(10, 20), 9, 0, 50, 6)
    n = 6
    masses = np.full((50, n), 0.2)
    k, c, eta = rubber.stiffness * fk[:, :n], rubber.damping * fd[:, :n], rubber.loss_factor * fd[:, :n]
    modes_hz, zeta = rb._modes(masses, k, c, eta)
    grid = rb._response_grid(modes_hz, zeta, lo, hi)
    first = rb._mode_points(modes_hz[:, :1], zeta[:, :1], lo, hi)
    span = np.where((grid >= first[:, :1]) & (grid <= first[:, -1:]), grid, first[:, -1:])
    span = np.sort(span, axis=1)[:, : int(((grid >= first[:, :1]) & (grid <= first[:, -1:])).sum(axis=1).max())]
    total = rb._gap_power(span, rb._log10_response(masses, k, c, eta, span), s.floor, 8000.0, 10.0)
    seen = [set(map(float, row)) for row in span]
    parts = list(rb._grid_parts(grid, first[:, 0], first[:, -1]))
    assert len(parts) > 3  # several runs above (five higher modes) and one below
    for part in parts:
        assert np.all(np.diff(part, axis=1) >= 0)
        total += rb._gap_power(part, rb._log10_response(masses, k, c, eta, part), s.floor, 8000.0, 10.0)
        for row, pts in zip(seen, part):
            row.update(map(float, pts))
    for row, pts in zip(seen, grid):
        assert row == set(map(float, pts))  # every point of the grid, and no other
    whole = rb._gap_power(grid, rb._log10_response(masses, k, c, eta, grid), s.floor, 8000.0, 10.0)
    np.testing.assert_allclose(total, whole, rtol=1e-12, atol=0)  # the same segments, summed in another order
    # a target at a pair's own full-grid rms: within the margin, so decided by the full integral
    ref = rb._chunk_metrics(masses, k, c, eta, s)["gap_rms_m"]
    i = int(np.argsort(ref)[25])
    for target in (ref[i], np.nextafter(ref[i], 0.0)):
        _, st = rb._requirement_and_settings(GapNoiseRequirement("VC-C", 8000.0, 10.0, target), None, 8000.0, 10.0,
                                             None, ())
        got = rb._gap_verdicts(masses, k, c, eta, st)
        np.testing.assert_array_equal(got, rb._chunk_metrics(masses, k, c, eta, st)["passes"])
        assert got[i] == (target == ref[i])


@pytest.mark.parametrize("rubber", [vc.MATERIALS["viton_toroidal_oliva1992"], vc.MATERIALS["viton_ligo_hysteretic"]],
                         ids=["viscous", "hysteretic"])
def test_equal_mass_modes_are_shared_bit_for_bit_and_agree_with_the_general_solve(rubber):
    """The search solves the unit-mass chain once per draw and scales it for every design of equal
    plates: the values _modes gives each (design, draw) row, bit for bit (so the grids, and the
    verdicts, are those of the full path); and the same modes as the general M^-1/2 K M^-1/2
    solve and vis_core.natural_frequencies."""
    from vis_core import robustness as rb

    fk, fd = rb._chunk_factors(ParameterSpread(10, 20), 2, 0, 100, 8)
    for n in (1, 4, 8):
        k, c, eta = rubber.stiffness * fk[:, :n], rubber.damping * fd[:, :n], rubber.loss_factor * fd[:, :n]
        plates = np.geomspace(0.01, 0.6, 7)
        lam, damping = rb._unit_modes(k, c, eta)
        f, z = rb._scaled_modes(plates[:, None, None], lam[None], tuple(None if d is None else d[None] for d in damping))
        m = np.repeat(np.repeat(plates[:, None], n, axis=1), 100, axis=0)
        tiled = (np.tile(k, (7, 1)), np.tile(c, (7, 1)), np.tile(eta, (7, 1)))
        f_rows, z_rows = rb._modes(m, *tiled)
        np.testing.assert_array_equal(f.reshape(-1, n), f_rows)
        np.testing.assert_array_equal(z.reshape(-1, n), z_rows)
        # against the general solve (masses made unequal by one part in 1e12) and the public API
        f_gen, z_gen = rb._modes(m * (1 + 1e-12 * np.arange(n)), *tiled)
        np.testing.assert_allclose(f_rows, f_gen, rtol=1e-10)  # eigenvalues of a well-conditioned chain
        np.testing.assert_allclose(z_rows, z_gen, rtol=1e-8, atol=1e-14)  # ratios of projections
        ref = vc.natural_frequencies(vc.Stack(m[150], tiled[0][150], tiled[1][150], tiled[2][150]))
        np.testing.assert_allclose(f_rows[150], ref, rtol=1e-10)


def _hysteretic_draws(seed, rows, n):
    from vis_core import robustness as rb

    rubber = vc.MATERIALS["viton_ligo_hysteretic"]
    fk, fd = rb._chunk_factors(ParameterSpread(10, 20), seed, 0, rows, 8)
    return rubber.stiffness * fk[:, :n], rubber.damping * fd[:, :n], rubber.loss_factor * fd[:, :n]


def test_hysteretic_response_is_a_function_of_f_sqrt_m():
    """Without viscous damping the kernel sees masses and frequency only through M·ω²: |T| of equal
    plates m at f is |T| of unit plates at f·√m (what lets the search share one kernel call per draw
    among all designs); and it is ∏|μ_k|/|μ_k − mω²| over the eigenvalues μ_k of K + j·ηK, checked
    against mpmath's eigenvalues at 30 digits."""
    import mpmath

    from vis_core import robustness as rb

    for n in (1, 3, 8):
        k, c, eta = _hysteretic_draws(11, 30, n)
        x = np.geomspace(3.0, 900.0, 50)[None, :] * np.ones((30, 1))  # unit-mass frequencies [Hz]
        unit = rb._log10_response(np.ones(n), k, c, eta, x)
        for m in (0.01, 0.37, 1.9):
            got = rb._log10_response(np.full(n, m), k, c, eta, x / np.sqrt(m))
            # M·ω² agrees to a few ulp; |T| amplifies that by ≤ 1/η near a mode: 1e-12 in log10 is ample
            np.testing.assert_allclose(got, unit, rtol=0, atol=1e-12)
        mpmath.mp.dps = 30
        for row in (0, 17):
            kc = mpmath.matrix(n, n)
            for i in range(n):
                zi = mpmath.mpf(k[row, i]) * (1 + 1j * mpmath.mpf(eta[row, i]))
                kc[i, i] += zi
                if i + 1 < n:
                    zu = mpmath.mpf(k[row, i + 1]) * (1 + 1j * mpmath.mpf(eta[row, i + 1]))
                    kc[i, i] += zu
                    kc[i, i + 1] = kc[i + 1, i] = -zu
            mu = mpmath.eig(kc, left=False, right=False)
            for f in (5.0, 60.0, 400.0):
                s2 = (2 * mpmath.pi * f) ** 2
                ref = sum(mpmath.log10(abs(m_) / abs(m_ - s2)) for m_ in mu)
                assert abs(float(ref) - rb._log10_response(np.ones(n), k[row : row + 1], c[row : row + 1],
                                                           eta[row : row + 1], np.array([[f]]))[0, 0]) < 1e-12


def test_hysteretic_response_is_monotone_outside_the_modes():
    """The tails' bounds of the search rest on |T| not decreasing below f_1 and not increasing above
    f_n (Re μ_k lies between the real chain's extreme eigenvalues): on a fine grid, for random draws."""
    from vis_core import robustness as rb

    for n in (1, 2, 5, 8):
        k, c, eta = _hysteretic_draws(12, 40, n)
        lam = rb._unit_modes(k, c, eta, damping_ratios=False)[0]
        f1, fn = np.sqrt(lam[:, :1]) / (2 * np.pi), np.sqrt(lam[:, -1:]) / (2 * np.pi)
        t = np.linspace(0.0, 1.0, 400)[None, :]
        below = f1 * np.exp(-8.0 * (1.0 - t))  # up to f_1
        above = fn * np.exp(8.0 * t)  # from f_n
        lb = rb._log10_response(np.ones(n), k, c, eta, below)
        la = rb._log10_response(np.ones(n), k, c, eta, above)
        assert np.all(np.diff(lb, axis=1) >= -1e-13)  # rounding of log10 values near 0 dB
        assert np.all(np.diff(la, axis=1) <= 1e-13)
        assert np.all(np.diff(la, axis=1)[:, -100:] < 0)  # strictly falling: the check can fail


def test_tail_bounds_enclose_the_whole_grid_sum():
    """The search's rest stage bounds a pair's gap rms² by its grid about the modes, summed exactly
    or bounded from the draw's shared sums, and the two tails bounded (robustness.
    _tail_bounded_power): low ≤ the whole grid's sum (each pair's own grid and kernel) ≤ high, on
    random draws, plate masses and stage counts, with the floor's whole range and a floor that clips
    the modes; tight enough to decide (high/low − 1 below 2 % for VC-C from two stages on), and
    not exact (high > low where tails remain)."""
    from vis_core import robustness as rb

    vcc = vc.criterion_spectrum("VC-C")
    narrow = vc.FloorSpectrum(vcc.freq_hz[400:1400], vcc.displacement_psd[400:1400], "VC-C 3.6–600 Hz")
    for floor in (vcc, narrow):
        req = GapNoiseRequirement(floor, 8000.0, 10.0, 4e-12)
        _, s = rb._requirement_and_settings(req, None, 8000.0, 10.0, None, ())
        lo, hi = floor.freq_hz[0], floor.freq_hz[-1]
        base = rb._base_points(lo, hi, 1)[0]
        lnw = rb._ln_gap_weight(base, floor, 8000.0, 10.0, s.floor_nodes)
        for n in (1, 2, 4, 8):
            k, c, eta = _hysteretic_draws(13 + n, 60, n)
            lam, damping = rb._unit_modes(k, c, eta)
            f_u, z_u = rb._scaled_modes(np.ones((60, 1)), lam, damping)
            pts = rb._mode_points(f_u, z_u, 0.0, np.inf)
            log_u = rb._log10_response(np.ones(n), k, c, eta, pts)
            z_static = rb.element_stiffness(k, c, eta, rb._ONE)[:1]
            pm = np.geomspace(0.004, 3.0, 60)[np.random.default_rng(n).permutation(60)]
            ri = np.arange(60)
            low, high = rb._tail_bounded_power(pm, ri, pts, log_u, base, lnw, z_static, s)
            alpha = rb._weight_exponent(floor)
            shared = (rb._draw_prefix(pts, log_u, alpha),
                      rb._weight_cell_bounds(base, floor, 8000.0, 10.0, s.floor_nodes, alpha), alpha)
            clean = (pts.min(axis=1) / np.sqrt(pm) >= lo) & (pts.max(axis=1) / np.sqrt(pm) <= hi)
            low_s, high_s = rb._tail_bounded_power(pm[clean], ri[clean], pts, log_u, base, lnw, z_static, s, shared)
            whole = rb._shared_grid_power(pm, ri, pts, log_u, base, lo, hi, z_static, s, s.floor_nodes)
            # the reference: each pair's own grid and kernel call (robustness._chunk_metrics' sum)
            m = np.repeat(pm[:, None], n, axis=1)
            f_m, z_m = rb._scaled_modes(pm[:, None], lam, damping)
            g = rb._response_grid(f_m, z_m, lo, hi)
            ref = rb._gap_power(g, rb._log10_response(m, k, c, eta, g), floor, 8000.0, 10.0)
            np.testing.assert_allclose(whole, ref, rtol=1e-11)  # shared values: the same sum to rounding
            assert np.all(low <= ref * (1 + 1e-11)) and np.all(ref <= high * (1 + 1e-11))
            # the shared sums' bounds (mode points' runs with the weight bounded on each coarse cell)
            assert clean.sum() > 30
            assert np.all(low_s <= ref[clean] * (1 + 1e-11)) and np.all(ref[clean] <= high_s * (1 + 1e-11))
            if floor is vcc:  # one stage: its tails carry ≈ 5 % of the sum and fall slowest (30 % measured)
                assert np.all(high / low - 1 < (0.5 if n == 1 else 0.02))  # ≤ 1 % measured for n ≥ 2
                assert np.all(high_s / low_s - 1 < (0.5 if n == 1 else 0.02))
            assert np.any(high > low * (1 + 1e-6)) and np.any(high_s > low_s * (1 + 1e-6))


def test_factor_bounds_hold_between_the_points():
    """ln|T| of unit plates between two consecutive mode points lies within the per-draw bounds of
    robustness._factor_bounds (each factor |μ_k|/|μ_k − s| unimodal in s), checked by the kernel at
    random points inside every interval; the eigenvalues' product is the kernel's |T| at the points;
    and the bounds are tight, so the check can fail: for one stage exactly the ends' values (one
    factor, monotone between the points) plus the slack, from two stages on a median excess over the
    ends' spread of 0.007–0.03 in ln|T| (measured; held to 0.05)."""
    from vis_core import robustness as rb

    rng = np.random.default_rng(11)
    for n in (1, 2, 5, 8):
        k, c, eta = _hysteretic_draws(30 + n, 25, n)
        lam, damping = rb._unit_modes(k, c, eta)
        f_u, z_u = rb._scaled_modes(np.ones((25, 1)), lam, damping)
        pts = np.sort(rb._mode_points(f_u, z_u, 0.0, np.inf), axis=1)
        lx = np.log(pts)
        _, total, low, high = rb._factor_bounds(k, eta, lx)
        kernel = np.log(10.0) * rb._log10_response(np.ones(n), k, c, eta, pts)
        np.testing.assert_allclose(total, kernel, rtol=0, atol=1e-11 * (1 + np.abs(kernel).max()))
        for _ in range(4):  # random points strictly inside each interval
            x = np.exp(lx[:, :-1] + rng.uniform(0.0, 1.0, low.shape) * np.diff(lx, axis=1))
            got = np.log(10.0) * rb._log10_response(np.ones(n), k, c, eta, x)
            assert np.all(got >= low - 1e-12) and np.all(got <= high + 1e-12)  # rounding of the logs
        excess = high - low - np.abs(np.diff(total, axis=1))
        assert np.median(excess) < (3e-10 if n == 1 else 0.05)


def _pair_bounds_case(floor, n, seed, pairs):
    """Random draws and plate masses of one n on ``floor``: the pairs' per-draw bounds
    (robustness._pair_bounds) and each pair's own grid's sum (its own kernel call), clean pairs only."""
    from vis_core import robustness as rb

    req = GapNoiseRequirement(floor, 8000.0, 10.0, 4e-12)
    _, s = rb._requirement_and_settings(req, None, 8000.0, 10.0, None, ())
    lo, hi = floor.freq_hz[0], floor.freq_hz[-1]
    base = rb._base_points(lo, hi, 1)[0]
    lnw = rb._ln_gap_weight(base, floor, 8000.0, 10.0, s.floor_nodes)
    alpha = rb._weight_exponent(floor)
    draws = 40
    k, c, eta = _hysteretic_draws(seed, draws, n)
    lam, damping = rb._unit_modes(k, c, eta)
    f_u, z_u = rb._scaled_modes(np.ones((draws, 1)), lam, damping)
    pts = rb._mode_points(f_u, z_u, 0.0, np.inf)
    log_u = rb._log10_response(np.ones(n), k, c, eta, pts)
    z_static = rb.element_stiffness(k, c, eta, rb._ONE)[:1]
    db = rb._draw_bounds(k, eta, z_static, rb._draw_prefix(pts, log_u, alpha), base, lnw,
                         rb._weight_cell_bounds(base, floor, 8000.0, 10.0, s.floor_nodes, alpha), alpha)
    rng = np.random.default_rng(seed)
    pm = np.exp(rng.uniform(np.log(0.004), np.log(3.0), pairs))  # every shift of the coarse grid
    ri = rng.integers(0, draws, pairs)
    clean = (pts[ri].min(axis=1) / np.sqrt(pm) >= lo) & (pts[ri].max(axis=1) / np.sqrt(pm) <= hi)
    pm, ri = pm[clean], ri[clean]
    low, high = rb._pair_bounds(db, pm, ri, base, alpha)
    m = np.repeat(pm[:, None], n, axis=1)
    f_m, z_m = rb._scaled_modes(pm[:, None], lam[ri], tuple(None if d is None else d[ri] for d in damping))
    g = rb._response_grid(f_m, z_m, lo, hi)
    ref = rb._gap_power(g, rb._log10_response(m, k[ri], c[ri], eta[ri], g), floor, 8000.0, 10.0)
    return db, low, high, ref


def test_draw_bounds_enclose_the_whole_grid_sum():
    """The search's first bounds (robustness._draw_bounds and _pair_bounds: per-draw constants and
    tables, a few lookups a pair) enclose each pair's gap rms² on its own grid with its own kernel
    call (robustness._chunk_metrics' sum): low ≤ sum ≤ high on random plate masses (every shift of
    the coarse grid against the mode points), stage counts and floors (VC-C, one that ends among the
    modes, one with kinks: α ≠ 2 and V far from flat); and tight enough to decide most pairs of the
    search (high/low − 1 on VC-C: median 0.25 for one stage, 0.09–0.12 from two on, at most 0.53 and
    0.40 measured; held to 0.35 and 0.15, at most 0.8 and 0.6)."""
    vcc = vc.criterion_spectrum("VC-C")
    narrow = vc.FloorSpectrum(vcc.freq_hz[400:1400], vcc.displacement_psd[400:1400], "VC-C 3.6–600 Hz")
    rng = np.random.default_rng(3)
    f = np.geomspace(0.5, 2e4, 900)
    kinked = vc.FloorSpectrum(f, 1e-14 * f**-3.5 * np.exp(np.cumsum(rng.normal(0, 0.03, f.size))), "kinked")
    for floor in (vcc, narrow, kinked):
        for n in (1, 2, 4, 8):
            db, low, high, ref = _pair_bounds_case(floor, n, 40 + n, 1500)
            assert db.ok.all() and ref.size > 300
            # the bounds hold up to rounding (sums of the same terms in another order: 1e-13 relative)
            assert np.all(low <= ref * (1 + 1e-11)) and np.all(ref <= high * (1 + 1e-11))
            assert np.all(high > low * (1 + 1e-6))  # bounds, not the sum itself
            if floor is vcc:
                ratio = high / low - 1
                assert np.median(ratio) < (0.35 if n == 1 else 0.15) and ratio.max() < (0.8 if n == 1 else 0.6)


def test_draw_bounds_left_to_the_finer_bounds_when_unchecked(monkeypatch):
    """A draw whose eigenvalues' product cannot be checked against the kernel (the check forced to
    fail) gets no first bounds (0, inf): its pairs take the finer bounds and the whole grid, and the
    search's verdicts are still the full grid's."""
    from vis_core import robustness as rb

    monkeypatch.setattr(rb, "_FACTOR_CHECK", -1.0)
    db, low, high, _ = _pair_bounds_case(vc.criterion_spectrum("VC-C"), 3, 7, 200)
    assert not db.ok.any() and np.all(low == 0) and np.all(high == np.inf)
    plates = np.geomspace(0.01, 1.0, 7)
    k, c, eta = _hysteretic_draws(8, 30, 3)
    m = np.repeat(np.repeat(plates[:, None], 3, axis=1), 30, axis=0)
    floor = vc.criterion_spectrum("VC-C")
    _, s0 = rb._requirement_and_settings(GapNoiseRequirement(floor, 8000.0, 10.0, 4e-12), None, 8000.0, 10.0,
                                         None, ())
    rms = rb._chunk_metrics(m, *(np.tile(a, (7, 1)) for a in (k, c, eta)), s0)["gap_rms_m"]
    target = float(np.median(rms))
    _, s = rb._requirement_and_settings(GapNoiseRequirement(floor, 8000.0, 10.0, target), None, 8000.0, 10.0,
                                        None, ())
    np.testing.assert_array_equal(rb._hysteretic_gap_verdicts(plates, k, c, eta, s), (rms <= target).reshape(7, 30))


def test_range_query_is_the_brute_force_extreme():
    """The sparse tables behind the weight's bounds over a pair's cells give min and max over every
    range [a, b] of a random vector, as numpy's own min and max do."""
    from vis_core import robustness as rb

    v = np.random.default_rng(2).normal(size=93)
    a, b = np.triu_indices(v.size)
    for fn, ref in ((np.minimum, np.min), (np.maximum, np.max)):
        got = rb._range_query(rb._sparse_tables(v, fn), fn, a, b)
        np.testing.assert_array_equal(got, [ref(v[i : j + 1]) for i, j in zip(a, b)])


def test_hysteretic_search_verdicts_are_the_full_grids():
    """The search's path for hysteretic plates of equal mass (one unit-mass kernel call per draw
    shared by every design, per-draw bounds first, then finer bounds, then the whole grid,
    then the full path's own sum within the margin) gives robustness._chunk_metrics' verdicts, pair
    for pair: at targets where most pairs fail, most pass, and at a pair's own rms (the margin)."""
    from vis_core import robustness as rb

    vcc = vc.criterion_spectrum("VC-C")
    narrow = vc.FloorSpectrum(vcc.freq_hz[400:1400], vcc.displacement_psd[400:1400], "VC-C 3.6–600 Hz")
    plates = np.geomspace(0.005, 2.0, 9)
    seen = set()
    for n in (1, 3, 6):
        k, c, eta = _hysteretic_draws(20 + n, 80, n)
        m = np.repeat(np.repeat(plates[:, None], n, axis=1), 80, axis=0)
        tiled = tuple(np.tile(a, (9, 1)) for a in (k, c, eta))
        for floor in (vcc, narrow):
            _, s0 = rb._requirement_and_settings(GapNoiseRequirement(floor, 8000.0, 10.0, 4e-12), None, 8000.0,
                                                 10.0, None, ())
            rms = rb._chunk_metrics(m, *tiled, s0)["gap_rms_m"]
            for target in (np.quantile(rms, 0.1), np.quantile(rms, 0.6), rms[37], np.nextafter(rms[37], 0.0)):
                _, s = rb._requirement_and_settings(GapNoiseRequirement(floor, 8000.0, 10.0, float(target)), None,
                                                    8000.0, 10.0, None, ())
                got = rb._hysteretic_gap_verdicts(plates, k, c, eta, s)
                want = (rms <= target).reshape(9, 80)
                np.testing.assert_array_equal(got, want)
                seen.update(np.unique(got).tolist())
    assert seen == {False, True}


def test_floor_log_nodes_give_the_same_interpolant():
    """The search's partial sums interpolate the floor on fewer nodes (robustness._floor_log_nodes):
    the same log–log interpolant to 1e-13 at random points, for the criteria (a power law: two nodes
    left) and for a measured-like floor with kinks (nearly all kept; a kink is never dropped)."""
    from vis_core import robustness as rb

    rng = np.random.default_rng(7)
    f = np.geomspace(0.5, 2e4, 3000)
    walk = np.exp(np.cumsum(rng.normal(0, 0.05, f.size)))
    walk[1000:2000] = walk[1000] * (f[1000:2000] / f[1000]) ** -2.0  # a power-law stretch in between
    walk[2000:] *= walk[1999] / walk[2000]
    floors = [vc.criterion_spectrum(name) for name in ("VC-A", "VC-C", "VC-G")]
    floors.append(vc.FloorSpectrum(f, walk * 1e-16, "measured-like"))
    for fl in floors:
        u, ls = rb._floor_log_nodes(fl)
        x = rng.uniform(np.log(fl.freq_hz[0]), np.log(fl.freq_hz[-1]), 20000)
        ref = np.interp(x, np.log(fl.freq_hz), np.log(fl.displacement_psd))
        assert np.max(np.abs(np.interp(x, u, ls) - ref)) < 1e-12  # 1e-13 at the nodes, rounding between
        assert u[0] == np.log(fl.freq_hz[0]) and u[-1] == np.log(fl.freq_hz[-1])
    assert rb._floor_log_nodes(floors[1])[0].size == 2
    kept = rb._floor_log_nodes(floors[-1])[0].size
    assert 1900 < kept < 2100  # the random walk's nodes kept, the power-law stretch's dropped


def test_gap_power_blocks_give_the_same_numbers():
    """_gap_power works through its rows in blocks that fit in cache: row for row the same numbers
    as one row at a time (bit for bit: the same operations on each row)."""
    from vis_core import robustness as rb

    floor = vc.criterion_spectrum("VC-C")
    rng = np.random.default_rng(5)
    grid = np.sort(np.exp(rng.uniform(np.log(0.5), np.log(2e4), (1500, 90))), axis=1)
    log_t = rng.normal(0, 2, grid.shape)
    whole = rb._gap_power(grid, log_t, floor, 8000.0, 10.0)
    assert grid.size > 2 * rb._GAP_BLOCK_POINTS  # several blocks
    one = np.array([rb._gap_power(grid[i : i + 1], log_t[i : i + 1], floor, 8000.0, 10.0)[0] for i in range(1500)])
    np.testing.assert_array_equal(whole, one)


@pytest.mark.parametrize("floor", [vc.criterion_spectrum("VC-C"), "measured-like"], ids=["VC-C", "measured-like"])
def test_weight_cell_bounds_hold_between_the_coarse_points(floor):
    """ln V = ln(f·S_floor·|H|²) − α ln f lies within its bounds on each cell of the coarse grid
    (robustness._weight_cell_bounds), checked on 200 000 points, with the head's resonance inside
    one cell; for a criterion floor (α = 2) the bounds are 1e-4 wide at 100 Hz, for a floor with
    kinks they follow its slope changes."""
    from vis_core import robustness as rb

    if floor == "measured-like":
        rng = np.random.default_rng(3)
        f = np.geomspace(0.5, 2e4, 900)
        floor = vc.FloorSpectrum(f, 1e-14 * f**-3.0 * np.exp(np.cumsum(rng.normal(0, 0.03, f.size))), "kinked")
    for f0, q in ((8000.0, 10.0), (300.0, 30.0), (2000.0, 0.6)):
        base = rb._base_points(floor.freq_hz[0], floor.freq_hz[-1], 1)[0]
        nodes = rb._floor_log_nodes(floor)
        alpha = rb._weight_exponent(floor)
        vmin, vmax = rb._weight_cell_bounds(base, floor, f0, q, nodes, alpha)
        ff = np.geomspace(base[0], base[-1], 200_000)
        lv = rb._ln_gap_weight(ff, floor, f0, q, nodes) - alpha * np.log(ff)
        cell = np.clip(np.searchsorted(base, ff, side="right") - 1, 0, base.size - 2)
        assert np.all(lv >= vmin[cell] - 1e-12) and np.all(lv <= vmax[cell] + 1e-12)  # rounding of logs
        assert np.all(vmax >= vmin)
        if floor.label.startswith("VC") and f0 == 8000.0:
            assert alpha == pytest.approx(2.0, abs=1e-9)
            assert (vmax - vmin)[np.searchsorted(base, 100.0)] < 2e-4  # 9e-5 measured: −ln P's rise
