"""Monte Carlo draws per second: vis_core.monte_carlo against a plain per-draw loop, same run.

The vectorised Monte Carlo (every draw of a chunk at once: batched modes, one
mode-resolved grid per draw for the main peak and the gap rms, a bracketed isolation
frequency) and the plain loop (robustness.metrics_one_by_one: for each draw a Stack and
the public isolation_frequency, main_peak and noise_budget) evaluate the same metrics on
the same kind of work: every draw is a new stack (new draws for each repeat, nothing a
cache could answer). The loop is timed on fewer draws (it is slow) and both are reported
per draw. The goal is ≥ 50×. Also the robust design search for an attenuation requirement
(about 1 950 designs × 1 000 draws): its current path (every design × draw of one n in one
batched kernel call at f_req, the crossing search only where f_req lies below a pair's highest
mode), its former path (a crossing search for every pair) and a plain per-draw loop through the
public API, all in this run, with the count of differing verdicts and the peak memory. Then the
search for a gap-noise requirement: the current path against the previous per-pair partial sums and
against every pair on its whole grid, with the designs whose verdicts differ counted. The load average is printed beside every figure: the
machine is shared.

    .venv/bin/python benchmarks/bench_robustness.py
    .venv/bin/python benchmarks/bench_robustness.py --draws 2000 --loop-draws 100 --repeat 3
    .venv/bin/python benchmarks/bench_robustness.py --only-gap --gap-masses 250   # 1 945 designs
    .venv/bin/python benchmarks/bench_robustness.py --only-gap --gap-masses 250 --no-whole-grid
"""

from __future__ import annotations

import argparse
import os
import subprocess
import time
import tracemalloc

import numpy as np

import vis_core as vc
from vis_core import robustness as rb
from vis_core.robustness import ParameterSpread, metrics_one_by_one, monte_carlo, robust_design_search


def _load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def _tiled_passes(nominal, rubber, spread, draws, seed, max_stages, settings, verdicts):
    """Passing draws per design by a former path, kept here as a baseline: for every (n, chunk) the
    designs and draws tiled into one row per pair, each row's verdict by ``verdicts(m, k, c, eta,
    settings)`` (B,)."""
    counts = np.zeros(len(nominal))
    for n in np.unique(nominal.n_stages):
        idx = np.nonzero((nominal.n_stages == n) & nominal.feasible)[0]
        n = int(n)
        masses = np.repeat(nominal.plate_mass_kg[idx, None], n, axis=1)
        masses[:, -1] += nominal.head_mass_kg
        for j in range(rb._n_chunks(draws)):
            rows = rb._chunk_rows(draws, j)
            fk, fd = rb._chunk_factors(spread, seed, j, rows, max_stages)
            tile = (idx.size, 1)
            k = np.tile(rubber.stiffness * fk[:, :n], tile)
            c = np.tile(rubber.damping * fd[:, :n], tile)
            eta = np.tile(rubber.loss_factor * fd[:, :n], tile)
            m = np.repeat(masses, rows, axis=0)
            counts[idx] += verdicts(m, k, c, eta, settings).reshape(idx.size, rows).sum(axis=1)
    return counts


def _old_search_passes(nominal, rubber, spread, draws, seed, max_stages, settings):
    """The search's former path: each pair's isolation frequency by the bracketed crossing search
    (robustness._chunk_metrics, which also gives the gap rms on its whole grid), passes = its verdict."""
    return _tiled_passes(nominal, rubber, spread, draws, seed, max_stages, settings,
                         lambda *a: rb._chunk_metrics(*a)["passes"])


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return _load()


def _search_benchmark(n_masses: int, loop_pairs: int, spread) -> None:
    """The robust design search (attenuation 120 dB at and above 800 Hz, 1000 draws a design):
    the current path, the former path and a plain per-draw loop, in this run."""
    rubber = vc.MATERIALS["viton_toroidal_oliva1992"]
    req = vc.AttenuationRequirement(800.0, 120.0)
    lim = vc.DesignLimits(n_plate_masses=n_masses)
    draws, seed = 1000, 1
    print(f"robust design search, {req.describe()}, {draws} draws a design; {_uptime()}")
    t = time.perf_counter()
    res = robust_design_search(rubber, spread, req, lim, draws=draws, seed=seed)
    t_new = time.perf_counter() - t
    pairs = int(res.search.feasible.sum()) * draws
    print(f"  current path : {t_new:6.2f} s for {pairs // draws} feasible designs × {draws} draws "
          f"= {pairs / t_new:9.0f} design-draws/s (nominal search included); {_load()}")
    _, settings = rb._requirement_and_settings(req, None, 8000.0, 10.0, None, ())
    t = time.perf_counter()
    nominal = vc.design_search(rubber, req, lim)
    old = _old_search_passes(nominal, rubber, spread, draws, seed, lim.max_stages, settings)
    t_old = time.perf_counter() - t
    feas = res.search.feasible
    same = np.array_equal(old[feas], res.probability[feas] * draws)
    print(f"  former path  : {t_old:6.2f} s (the same nominal search + a crossing search per pair) = "
          f"{pairs / t_old:9.0f} design-draws/s; ratio {t_old / t_new:5.1f}x; passing draws per design "
          f"identical: {same}; {_load()}")
    # the plain loop: one Stack and vis_core.isolation_frequency per design × draw, on a sample of pairs
    rng = np.random.default_rng(0)
    fi = np.nonzero(feas)[0]
    chosen = rng.choice(fi, size=min(loop_pairs, fi.size), replace=False)
    stacks, ours = [], []
    for i in chosen:  # the pairs' drawn stacks (drawing is not timed)
        st = res.stack(int(i))
        k, c, eta = rb.draw_elements(st, spread, draws, seed, n_columns=lim.max_stages)
        d = int(rng.integers(draws))
        stacks.append(vc.Stack(st.masses, k[d], c[d], eta[d]))
        ours.append(_pair_verdict(res, int(i), d, rubber, spread, lim, settings))
    t = time.perf_counter()
    verdicts = [vc.isolation_frequency(st, -req.attenuation_db) <= req.freq_hz for st in stacks]
    t_loop = (time.perf_counter() - t) / chosen.size
    agree = sum(a == b for a, b in zip(verdicts, ours))
    print(f"  plain loop   : {1 / t_loop:9.0f} design-draws/s on {chosen.size} random pairs "
          f"(≈ {t_loop * pairs / 60:.0f} min for all); ratio {t_loop * pairs / t_new:6.0f}x; "
          f"verdicts agreeing {agree}/{chosen.size}; {_load()}")
    tracemalloc.start()
    robust_design_search(rubber, spread, req, lim, draws=draws, seed=seed)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"  peak memory of the current path (tracemalloc, numpy arrays included): {peak / 2**20:.0f} MB")
    best = res.best_index
    print(f"  lightest with P ≥ 95 %: {'none' if best is None else f'{res.search.total_mass_kg[best]:.4g} kg'}; "
          f"{_uptime()}")


def _per_pair_gap_passes(nominal, rubber, spread, draws, seed, max_stages, settings):
    """The gap-noise search's per-pair path: each row's own grid and kernel calls, summed in runs
    from its first mode outward and dropped once past target² (robustness._gap_verdicts, which
    viscous rubber still takes), the whole grid where the sum ends within the margin."""
    return _tiled_passes(nominal, rubber, spread, draws, seed, max_stages, settings, rb._gap_verdicts)


def _gap_search_benchmark(n_masses: int, spread, whole_grid: bool = True) -> None:
    """The robust design search for a gap-noise requirement (1 pm on VC-C, 8 kHz Q = 10 head):
    the current path (hysteretic rubber: one unit-mass kernel call per draw shared by every design,
    bounds from per-draw constants and tables (a few lookups a pair), then finer bounds from the
    draws' shared sums with the tails bounded, then the whole grid near the target; viscous rubber:
    the per-pair partial sums), the previous per-pair
    path (partial sums on each pair's own grid) and the former one (every pair on its whole grid),
    same run, with the count of designs whose passing draws differ. CPU time of this process beside
    the wall time (the machine is shared, so the wall time depends on what others run)."""
    lim = vc.DesignLimits(n_plate_masses=n_masses)
    draws, seed = 1000, 1
    for name, target in (("viton_toroidal_oliva1992", 1e-12), ("viton_ligo_hysteretic", 4e-12)):
        rubber = vc.MATERIALS[name]
        req = vc.GapNoiseRequirement("VC-C", 8000.0, 10.0, target)
        t, cpu = time.perf_counter(), time.process_time()
        res = robust_design_search(rubber, spread, req, lim, draws=draws, seed=seed)
        t_new, cpu_new = time.perf_counter() - t, time.process_time() - cpu
        load_new = _load()
        _, settings = rb._requirement_and_settings(req, None, 8000.0, 10.0, None, ())
        feas = res.search.feasible
        pairs = int(feas.sum()) * draws
        print(f"robust design search, {req.describe()}, {name}: {pairs // draws} designs × {draws} draws "
              f"(P > 0 for {int((res.probability[feas] > 0).sum())})")
        print(f"  current   {t_new:6.2f} s wall, {cpu_new:6.2f} s CPU = {pairs / cpu_new:7.0f} design-draws per CPU s; "
              f"{load_new}")
        baselines = [("per pair", _per_pair_gap_passes)]
        if whole_grid:
            baselines.append(("whole grid", _old_search_passes))
        for label, fn in baselines:
            t, cpu = time.perf_counter(), time.process_time()
            old = fn(vc.design_search(rubber, req, lim), rubber, spread, draws, seed, lim.max_stages, settings)
            t_old, cpu_old = time.perf_counter() - t, time.process_time() - cpu
            differ = int(np.sum(old[feas] != res.probability[feas] * draws))
            print(f"  {label:10s}{t_old:6.2f} s wall, {cpu_old:6.2f} s CPU; ratio {cpu_old / cpu_new:4.1f}x CPU "
                  f"({t_old / t_new:4.1f}x wall); designs whose passing draws differ: {differ}; {_load()}")


def _pair_verdict(res, i, d, rubber, spread, lim, settings) -> bool:
    """The current path's verdict for design i and draw d alone (the search stores only counts)."""
    n = int(res.search.n_stages[i])
    masses = res.stack(i).masses[None, :]
    j, row = divmod(d, rb.DRAWS_PER_CHUNK)
    fk, fd = rb._chunk_factors(spread, res.seed, j, rb._chunk_rows(res.draws, j), lim.max_stages)
    k = rubber.stiffness * fk[row : row + 1, :n]
    c = rubber.damping * fd[row : row + 1, :n]
    eta = rubber.loss_factor * fd[row : row + 1, :n]
    return bool(rb._attenuation_verdicts(masses, k, c, eta, settings.requirement)[0, 0])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=2000, help="vectorised draws per repeat (default 2000)")
    ap.add_argument("--loop-draws", type=int, default=100, help="plain-loop draws per repeat (default 100)")
    ap.add_argument("--repeat", type=int, default=3, help="repeats; the best is kept (default 3)")
    ap.add_argument("--search-masses", type=int, default=250, help="plate masses per n in the search (default 250)")
    ap.add_argument("--gap-masses", type=int, default=25,
                    help="plate masses per n in the gap-noise search (default 25: 194 designs; 250: 1 945)")
    ap.add_argument("--only-gap", action="store_true", help="run only the gap-noise search")
    ap.add_argument("--no-whole-grid", action="store_true",
                    help="gap-noise search: skip the whole-grid baseline (minutes at 1 945 designs)")
    ap.add_argument("--search-loop-pairs", type=int, default=300,
                    help="design × draw pairs the plain loop of the search decides (default 300)")
    args = ap.parse_args(argv)
    spread = ParameterSpread(10.0, 20.0)
    if args.only_gap:
        print(_uptime())
        _gap_search_benchmark(args.gap_masses, spread, not args.no_whole_grid)
        return 0
    stack = vc.paper_case("fig6").stack  # six stages: the paper's Fig. 6
    monte_carlo(stack, spread, draws=50, seed=10_000)  # warm-up (imports, first allocations)
    vec, loop = [], []
    print(f"Fig. 6 stack, spread {spread.describe()}; metrics: isolation frequency, main peak, gap rms on VC-C")
    for r in range(args.repeat):
        t = time.perf_counter()
        res = monte_carlo(stack, spread, draws=args.draws, seed=2 * r + 1)
        vec.append((time.perf_counter() - t) / args.draws)
        small = monte_carlo(stack, spread, draws=args.loop_draws, seed=2 * r + 2)
        t = time.perf_counter()
        ref = metrics_one_by_one(small)
        loop.append((time.perf_counter() - t) / args.loop_draws)
        worst = max(float(np.max(np.abs(small.gap_rms_m / ref["gap_rms_m"] - 1))),
                    float(np.max(np.abs(small.isolation_frequency_hz / ref["isolation_frequency_hz"] - 1))))
        print(f"  repeat {r + 1}: vectorised {1 / vec[-1]:9.0f} draws/s, plain loop {1 / loop[-1]:7.1f} draws/s, "
              f"ratio {loop[-1] / vec[-1]:6.1f}x (P(pass) {res.probability:.3f}; largest relative difference "
              f"{worst:.1e}); {_load()}")
    ratio = min(loop) / min(vec)
    print(f"best: vectorised {1 / min(vec):.0f} draws/s, plain loop {1 / min(loop):.1f} draws/s: "
          f"ratio {ratio:.1f}x (goal ≥ 50x: {'met' if ratio >= 50 else 'NOT met'}); {_load()}")
    _search_benchmark(args.search_masses, args.search_loop_pairs, spread)
    _gap_search_benchmark(args.gap_masses, spread, not args.no_whole_grid)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
