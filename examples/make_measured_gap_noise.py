"""Make examples/measured_gap_noise.csv: a measured-style tunnel-current noise spectrum.

Provenance: synthetic. The gap of a hypothetical STM head moves with four parts, each given
below and written into the file's comments: a 1/f drift, a stack mode (a resonance of the
isolation stack driven by the floor), a mains line at 50 Hz and a white floor (the current
preamplifier's noise seen as gap motion). The gap ASD is turned into the current ASD the
preamplifier records with the feedback off, δI = 2κ·I0·δd (I0 = 1 nA, 2κ of a 4 eV barrier:
vis_core.decay_constant_from_barrier), and each 1 Hz line is scattered as the mean of 64
averaged periodograms (chi-squared with 128 degrees of freedom over 128), seed 2026. The file
is what `vis_core.read_gap_noise(..., setpoint_current_a=1e-9,
decay_constant_per_m=vis_core.decay_constant_from_barrier(4.0))` turns back into the gap.

    .venv/bin/python examples/make_measured_gap_noise.py     # rewrites the file
"""

from pathlib import Path

import numpy as np

import vis_core as vc

PATH = Path(__file__).parent / "measured_gap_noise.csv"
SETPOINT_A = 1e-9  # [A] the set-point current I0
BARRIER_EV = 4.0  # [eV] the barrier height that gives 2κ
DRIFT_M_PER_RTHZ_AT_1HZ = 1e-12  # [m/√Hz] the 1/f part's ASD at 1 Hz (PSD ∝ 1/f)
MODE_HZ, MODE_Q, MODE_PEAK_M_PER_RTHZ = 25.0, 4.0, 5e-12  # the stack mode: f0 [Hz], Q, peak ASD [m/√Hz]
MAINS_HZ, MAINS_RMS_M = 50.0, 3e-12  # [Hz], [m rms] a line in one bin
WHITE_M_PER_RTHZ = 20e-15  # [m/√Hz] the preamplifier's floor as gap motion
F_LO_HZ, F_HI_HZ, DF_HZ = 1.0, 2000.0, 1.0  # [Hz] the lines of the spectrum
AVERAGES, SEED = 64, 2026


def gap_psd(f: np.ndarray) -> np.ndarray:
    """The four parts' gap PSD [m²/Hz] at ``f`` [Hz] (the mode as a driven oscillator's |H|²)."""
    r = f / MODE_HZ
    mode = MODE_PEAK_M_PER_RTHZ**2 / (MODE_Q**2 * ((1 - r * r) ** 2 + (r / MODE_Q) ** 2))
    mains = np.where(np.abs(f - MAINS_HZ) < DF_HZ / 2, MAINS_RMS_M**2 / DF_HZ, 0.0)
    return DRIFT_M_PER_RTHZ_AT_1HZ**2 / f + mode + mains + WHITE_M_PER_RTHZ**2


def main() -> None:
    f = np.arange(F_LO_HZ, F_HI_HZ + DF_HZ / 2, DF_HZ)
    rng = np.random.default_rng(SEED)
    scatter = rng.chisquare(2 * AVERAGES, f.size) / (2 * AVERAGES)
    two_kappa = vc.decay_constant_from_barrier(BARRIER_EV)
    current_asd_pa = np.sqrt(gap_psd(f) * scatter) * two_kappa * SETPOINT_A * 1e12
    lines = [
        "# label: STM head B, feedback off, 1 nA (synthetic)",
        "# unit: pA/sqrt(Hz)",
        "# provenance: synthetic; see examples/make_measured_gap_noise.py",
        f"# set-point current I0 = {SETPOINT_A * 1e9:g} nA; barrier height {BARRIER_EV:g} eV "
        f"(2kappa = {two_kappa * 1e-9:.4g} 1/nm)",
        f"# gap parts: 1/f {DRIFT_M_PER_RTHZ_AT_1HZ * 1e12:g} pm/rtHz at 1 Hz; mode {MODE_HZ:g} Hz, Q {MODE_Q:g}, "
        f"peak {MODE_PEAK_M_PER_RTHZ * 1e12:g} pm/rtHz; mains {MAINS_HZ:g} Hz, {MAINS_RMS_M * 1e12:g} pm rms; "
        f"white {WHITE_M_PER_RTHZ * 1e15:g} fm/rtHz",
        f"# averages: {AVERAGES}; seed {SEED}",
        "frequency_Hz, current_asd",
    ]
    lines += [f"{x:.1f}, {y:.6g}" for x, y in zip(f, current_asd_pa)]
    PATH.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
