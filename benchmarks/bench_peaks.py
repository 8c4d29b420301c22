"""Benchmark: the main-peak search of vis_core against earlier commits' vis_core, side by side.

The three calls the dashboard makes for every new design (docs/ARCHITECTURE.md, "Where a
change's server time goes"):

  * ridge     ``main_peak_frequencies(stack, 150 K)``: the map's main-peak line (Fig. 4);
  * trend     ``peak_trend(stack, 41 K, 4 C)``: the peak-trend view (Fig. 5, Eq. 8);
  * main_peak ``main_peak(stack)``: the key numbers of the design.

Each baseline's ``vis_core/`` is extracted with ``git archive`` into a temporary directory and
imported there under another name (vis_core has only relative imports), so every version runs
in this one process. Every call is a new design (the mass per stage moves by 0.1 % a call),
so no cache answers; the versions take turns call by call, so machine load hits them alike.
Per call and version: the median wall time [ms], and today's speed-up over each baseline (the
baseline's median over today's). It also prints the largest relative difference of the peak
frequencies between today and each baseline on the same designs: c3bb6a8 maximised dB by
golden section (≈ 1e-8 relative, a maximum being flat), later versions solve for the root of
the analytic slope (≤ 1e-13, tests/vis_core/test_sweeps.py). "rows peak/no peak" counts the
rows per call where only one of the two finds a peak: c3bb6a8 counted any maximum above 0 dB,
later versions only resonances at least PEAK_PROMINENCE_DB high
(docs/MODEL.md, "What counts as a peak").

    .venv/bin/python benchmarks/bench_peaks.py                      # against c3bb6a8 and 6f272c5
    .venv/bin/python benchmarks/bench_peaks.py --repeats 60 --baseline c3bb6a8

Goal: today at least as fast as c3bb6a8 on all three (ratio ≥ 1), and at least twice as fast
as 6f272c5 (the slope root by scipy's Chandrupatla search). Exit status 1 if a goal is missed.
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

import vis_core

REPO = Path(__file__).resolve().parents[1]
#: Commit -> the speed-up over it that today must reach: c3bb6a8 golden-section search (≥ 1:
#: at least as fast), 6f272c5 slope root by scipy.optimize.elementwise.find_root (≥ 2).
GOALS = {"c3bb6a8": 1.0, "6f272c5": 2.0}
N_STAGES, MASS, STIFFNESS, DAMPING = 6, 0.03, 8.1e4, 5.0  # the dashboard's default design
K_RIDGE = np.logspace(0, 5, 150)  # the map's K axis: 150 rows from 1 to 1e5 N/m
K_TREND = np.logspace(0, 5, 41)  # the peak trend's 41 K
C_TREND = [1.0, 3.0, 10.0, 100.0]  # four C lines [N·s/m]


def extract(commit: str, into: Path) -> object:
    """``vis_core`` of ``commit`` imported as the package ``vis_core_<commit>``."""
    name = f"vis_core_{commit}"
    archive = into / f"{commit}.tar"
    with open(archive, "wb") as fh:
        subprocess.run(["git", "-C", str(REPO), "archive", commit, "vis_core"], stdout=fh, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into / commit, filter="data")
    (into / commit / "vis_core").rename(into / commit / name)
    sys.path.insert(0, str(into / commit))
    return importlib.import_module(name)


def design(vc, i: int, stiffness: float, damping: float):
    """The i-th fresh design: the default stack with its mass per stage moved by 0.1 % per call."""
    return vc.Stack.uniform(N_STAGES, MASS * (1.0 + 1e-3 * i), stiffness, damping)


CASES = {
    "ridge 150 K": lambda vc, i: vc.main_peak_frequencies(design(vc, i, 1.0, DAMPING), K_RIDGE),
    "trend 41 K x 4 C": lambda vc, i: vc.peak_trend(design(vc, i, 1.0, 0.0), K_TREND, C_TREND).peak_frequencies_hz,
    "main_peak": lambda vc, i: np.array(vc.main_peak(design(vc, i, STIFFNESS, DAMPING))[:1]),
}


def uptime() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=30, help="calls per case and version (default: %(default)s)")
    ap.add_argument("--baseline", action="append", help="commit to compare with (repeatable; default: c3bb6a8 and 6f272c5)")
    args = ap.parse_args(argv)
    baselines = args.baseline or list(GOALS)
    print(f"start: {uptime()}; {args.repeats} fresh designs per case and version")
    missed = []
    with tempfile.TemporaryDirectory(prefix="stm-vis-peaks-") as tmp:
        versions = {"today": vis_core} | {c: extract(c, Path(tmp)) for c in baselines}
        for case, call in CASES.items():
            times = {v: [] for v in versions}
            diff = {v: 0.0 for v in versions}
            only = {v: 0 for v in versions}  # rows where one of the two versions finds no peak
            for vc in versions.values():  # import-time and first-call work off the clock
                call(vc, -1)
            for i in range(args.repeats):
                order = list(versions.items())
                order = order[i % len(order):] + order[: i % len(order)]  # rotate who goes first
                out = {}
                for name, vc in order:
                    t0 = time.perf_counter()
                    out[name] = np.asarray(call(vc, i), dtype=float)
                    times[name].append(time.perf_counter() - t0)
                for name in versions:
                    a, b = out[name], out["today"]
                    both = np.isfinite(a) & np.isfinite(b)
                    if both.any():
                        diff[name] = max(diff[name], float(np.max(np.abs(a[both] / b[both] - 1.0))))
                    only[name] += int(np.sum(np.isfinite(a) != np.isfinite(b)))
            med = {v: 1e3 * statistics.median(t) for v, t in times.items()}
            line = f"{case:18s} today {med['today']:7.2f} ms"
            for c in baselines:
                ratio = med[c] / med["today"]
                line += f" | {c} {med[c]:7.2f} ms, x{ratio:4.2f} (max rel. diff {diff[c]:.1e}"
                line += f"; {only[c] // args.repeats} rows peak/no peak)" if only[c] else ")"
                goal = GOALS.get(c)
                if goal is not None and ratio < goal:
                    missed.append(f"{case}: x{ratio:.2f} over {c}, goal x{goal:g}")
            print(line, flush=True)
    print(f"end: {uptime()}")
    for m in missed:
        print("GOAL MISSED:", m)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
