"""Help in place: what each control and key number is, its unit and where the paper has it.

One text per control (shown by Panel's ``description``: an ⓘ beside the label, its tooltip on
hover and focus) and per key number (the card's ⓘ). Equations and figures are those of
Oliva et al., Rev. Sci. Instrum. 63, 3326 (1992); docs/MODEL.md has the model in full.
Plain text (no markup): the page escapes it.
"""

from __future__ import annotations

CONTROLS = {
    "preset": "A case from the paper: every control is set as in that figure, and 'The paper says' compares "
              "the paper's numbers with ours. Any change makes the design 'custom'.",
    "n": "n, the number of stages: plates of mass M, each on a rubber element (K, C, η) on the plate below; "
         "stage 1 stands on the floor, the microscope on stage n (Eqs. 4-6, Figs. 2-3).",
    "mode": "Uniform: every stage has the same M, K, C, η (the paper's Figs. 2-5). Per stage: edit each "
            "stage in the table, e.g. the paper's Fig. 6 stack with a heavy top plate.",
    "mass": "M, the mass of each plate [kg]. The paper uses 0.03 kg (Fig. 2) and 0.3 kg (Fig. 3); more "
            "mass lowers every resonance as 1/√M.",
    "stiffness": "K, the stiffness of each rubber element [N/m]. The paper measured 8.12e4 N/m for its viton "
                 "rings (Sec. II) and varies K from 1 to 1e5 N/m in Fig. 4.",
    "damping": "C, the viscous damping of each element [N·s/m] (force ∝ velocity, Eq. 4). The paper measured "
               "3.5 N·s/m for viton. Type 0 in the box for an undamped stack.",
    "loss_factor": "η, the loss factor of each element [-]: hysteretic damping, stiffness K(1 + jη). Not in the "
                   "paper; elastomers have about 0.05-1 (docs/MODEL.md).",
    "freq": "The frequency range of the plots [Hz]; also typed exactly in the two boxes below.",
    "target": "The attenuation the stack must reach [dB]. The paper asks for −120 dB: 1 µm of floor motion "
              "down to 1 pm at the tunnel junction (Sec. II).",
    "stages": "Also draw the response of lower stages (1 = on the floor); the top stage is always drawn.",
    "compare": "Overlay the top stage for other n (Figs. 2-3) or the designs you pinned.",
    "compare_n": "The n values to overlay, e.g. 4, 6, 8 (commas or blanks).",
    "pin": "Keep the current design on the plots (and in the table of pinned designs) to compare it with "
           "the next ones.",
    "undo": "Go back to the design before the last change (a slider drag counts as one change).",
    "k_range": "The stiffness axis of the surface and the map (Fig. 4) [N/m].",
    "trend_c": "The damping values of the peak-trend lines (Fig. 5 uses 1, 10 and 100 N·s/m) [N·s/m].",
    "gap_noise": "A measured noise spectrum of the tunnel current (feedback off) or of the z signal, drawn over "
                 "the predicted gap spectrum with the rms of both over one band. A current PSD S_I [A²/Hz] is gap "
                 "motion S_I/(2κ·I0)² [m²/Hz]: give the set-point I0 [nA] and 2κ [1/nm], or the barrier height φ "
                 "[eV] (4 eV gives 20.5 1/nm; Chen, Introduction to STM, Sec. 1.2). The band [Hz] defaults to the "
                 "range both spectra cover.",
}

KEYS = {
    "first resonance": "The lowest natural frequency of the undamped stack [Hz]: K φ = ω² M φ of Eqs. 4-6. "
                       "For n equal stages 2√(K/M)·sin(π/(2(2n+1)))/2π.",
    "main peak": "The frequency of the highest resonance peak of the top stage's response [Hz] (Fig. 5 "
                 "follows it against K; Eq. 8 fits it).",
    "main-peak gain": "How much the floor's motion is amplified at the main peak [dB] (|Xₙ/Y₀| of Eq. 7). "
                      "Unbounded for an undamped stack (C = 0, η = 0).",
    "isolation": "The frequency above which the top stage stays below the target attenuation [Hz] (the paper: "
                 "−120 dB at 800 Hz for its Fig. 6 stack).",
    "head resonance needed (10×)": "The paper's rule of thumb: the STM head's own resonance should be ten times the "
                                   "isolation frequency [Hz] (8 kHz for its 800 Hz, Sec. III and Fig. 6). The noise-budget "
                                   "tab computes what head is really needed on a given floor.",
    "total mass": "The sum of the plate masses [kg].",
}


def key_help(label: str) -> str:
    """The help text of a key-number card (the isolation card's label carries the target)."""
    if label.startswith("isolation at"):
        return KEYS["isolation"]
    return KEYS.get(label, "")
