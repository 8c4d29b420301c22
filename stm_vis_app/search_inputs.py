"""Inputs of the design search (vis_core.design_search): the rubbers, the limits, the requirement.

The rubber is one choice (a material, the current design's element, the measured one, or custom
K/C/η); "also search" adds any of the materials with a published source (vis_core.MATERIALS), so
that one search compares them: every n × plate mass on each rubber.

Units: SI (kg, N/m, N·s/m, Hz); the gap-noise target in pm, attenuation in dB.
"""

from __future__ import annotations

import param

import vis_core as vc
from stm_vis_app.coerce import InputError, shown
from stm_vis_app.floor_inputs import CRITERIA, HEAD_F0_BOUNDS, HEAD_Q_BOUNDS, TARGET_PM_BOUNDS, floor_for_criterion
from stm_vis_app.parts import Field, Part

#: Rubber choices of the design search (measured = from the Rubber tab).
RUBBER_CHOICES = ("viton (paper: K 81200, C 3.5)", "viton hysteretic (η 0.3)", "current design", "measured", "custom")
#: Choices renamed since links and design files were first written: old name → today's. (The
#: paper's viton was "viton (paper: K 8.12e4, C 3.5)" until its K was written without e-notation.)
FORMER_RUBBER_CHOICES = {"viton (paper: K 8.12e4, C 3.5)": RUBBER_CHOICES[0]}
#: Materials with a published source that "also search" can add: vis_core.MATERIALS key → label.
MATERIAL_CHOICES = {"viton_toroidal_oliva1992": RUBBER_CHOICES[0], "viton_ligo_hysteretic": RUBBER_CHOICES[1]}
#: The rubber choice that is each material (so that choosing it and also searching it counts once).
_MATERIAL_OF_CHOICE = {label: key for key, label in MATERIAL_CHOICES.items()}
REQUIREMENTS = ("attenuation", "gap noise")
MAX_SEARCH_POINTS = 400  # plate masses tried (the search is masses × stages × ~4000 frequencies)
#: Monte Carlo draws a design of the page's robust search, by default and at most: 500 draws give
#: P(pass) to ±1 % (its standard error at P = 0.95) and the default 480-design search in about a
#: second here; the most gives ±0.5 %. Designs × draws above vis_core's limit
#: (vis_core.constants.MAX_GRID_POINTS) are refused before the search starts (SearchView._job).
ROBUST_PAGE_DRAWS = 500
MAX_ROBUST_PAGE_DRAWS = 2000


class SearchInputs(Part):
    """Inputs of the design search (vis_core.design_search)."""

    KEY = "search"
    FIELDS = {
        "rubber": Field("rubber", url="s_rubber"),
        "materials": Field("also search", url="s_mat", max_chars=200),
        "stiffness": Field("K of the rubber", "N/m", url="s_K"),
        "damping": Field("C of the rubber", "N·s/m", url="s_C"),
        "loss_factor": Field("η of the rubber", url="s_eta"),
        "max_stages": Field("max stages", url="s_n"),
        "max_total_mass_kg": Field("max total mass", "kg", url="s_mass"),
        "plate_min_kg": Field("lightest plate", "kg", url="s_pmin"),
        "plate_max_kg": Field("heaviest plate", "kg", url="s_pmax"),
        "n_plate_masses": Field("plate masses tried", url="s_np"),
        "head_mass_kg": Field("head mass on the top plate", "kg", url="s_head"),
        "requirement": Field("requirement", url="s_req"),
        "attenuation_db": Field("attenuation required", "dB", url="s_att"),
        "attenuation_hz": Field("at frequency", "Hz", url="s_atthz"),
        "criterion": Field("floor class", url="s_floor"),
        "head_f0_hz": Field("head resonance f0", "Hz", url="s_f0"),
        "head_q": Field("head Q", url="s_Q"),
        "target_pm": Field("gap-noise target", "pm", url="s_gap"),
        "robust": Field("rank by the probability of passing", url="s_rob"),
        "k_spread_pct": Field("K spread of the rubber pieces", "%", url="s_kp"),
        "c_spread_pct": Field("C/η spread of the rubber pieces", "%", url="s_cp"),
        "spread_distribution": Field("spread distribution", url="s_dist"),
        "draws": Field("Monte Carlo draws a design", url="s_draws"),
        "min_probability_pct": Field("probability of passing required", "%", url="s_pp"),
    }

    rubber = param.Selector(default=RUBBER_CHOICES[0], objects=list(RUBBER_CHOICES))
    materials = param.String("", doc="Materials searched as well as the rubber: vis_core.MATERIALS keys, comma-separated.")
    stiffness = param.Number(8.12e4, bounds=(1.0, 1e6), doc="K [N/m] (custom rubber).")
    damping = param.Number(3.5, bounds=(0.0, 1e5), doc="C [N·s/m] (custom rubber).")
    loss_factor = param.Number(0.0, bounds=(0.0, 10.0), doc="η [-] (custom rubber).")
    max_stages = param.Integer(8, bounds=(1, 30))
    max_total_mass_kg = param.Number(5.0, bounds=(1e-3, 1e3))
    plate_min_kg = param.Number(0.01, bounds=(1e-4, 1e3))
    plate_max_kg = param.Number(1.0, bounds=(1e-4, 1e3))
    n_plate_masses = param.Integer(60, bounds=(2, MAX_SEARCH_POINTS))
    head_mass_kg = param.Number(0.0, bounds=(0.0, 1e2))
    requirement = param.Selector(default="attenuation", objects=list(REQUIREMENTS))
    attenuation_db = param.Number(120.0, bounds=(1.0, 600.0))
    attenuation_hz = param.Number(800.0, bounds=(0.1, 1e6))
    criterion = param.Selector(default="VC-C", objects=list(CRITERIA))
    head_f0_hz = param.Number(8000.0, bounds=HEAD_F0_BOUNDS)
    head_q = param.Number(10.0, bounds=HEAD_Q_BOUNDS)
    target_pm = param.Number(1.0, bounds=TARGET_PM_BOUNDS)
    robust = param.Boolean(False, doc="Simulate each design over the spread of real rubber pieces "
                                      "(vis_core.robust_design_search): 'passes' means P(pass) ≥ min_probability_pct.")
    k_spread_pct = param.Number(vc.constants.ROBUSTNESS_STIFFNESS_SPREAD_PCT, bounds=(0.0, 33.0),
                                doc="Spread of K [%] (σ of a normal, or half-width of a uniform).")
    c_spread_pct = param.Number(vc.constants.ROBUSTNESS_DAMPING_SPREAD_PCT, bounds=(0.0, 33.0), doc="Spread of C/η [%].")
    spread_distribution = param.Selector(default="normal", objects=["normal", "uniform"])
    draws = param.Integer(ROBUST_PAGE_DRAWS, bounds=(10, MAX_ROBUST_PAGE_DRAWS), doc="Draws a design (the same for every design).")
    min_probability_pct = param.Number(100 * vc.constants.ROBUST_SEARCH_MIN_PROBABILITY, bounds=(1.0, 100.0),
                                       doc="P(pass) a design needs to count as passing [%].")

    def coerce(self, name: str, value):
        if name == "materials":  # a list (the check boxes) or "key,key" (links, files), bounded
            text = value if isinstance(value, (list, tuple)) and len(value) <= len(MATERIAL_CHOICES) else \
                super().coerce(name, value)
            return ",".join(material_keys(text))
        if name == "rubber" and isinstance(value, str) and value in FORMER_RUBBER_CHOICES:
            value = FORMER_RUBBER_CHOICES[value]  # an older link or design file: the same rubber
        return super().coerce(name, value)

    def check(self, clean: dict) -> None:
        lo = clean.get("plate_min_kg", self.plate_min_kg)
        hi = clean.get("plate_max_kg", self.plate_max_kg)
        if not lo < hi:
            raise InputError("plate mass range", f"{shown(lo)} to {shown(hi)} kg", "a lightest plate below the heaviest")

    def rubber_properties(self, design_stack=None, measured=None) -> vc.RubberProperties:
        """The rubber searched with: a material, the design's element, a measurement, or custom
        (named by its choice, the name the results show)."""
        choice = self.rubber
        if choice in _MATERIAL_OF_CHOICE:
            return _material(_MATERIAL_OF_CHOICE[choice])
        if choice == "current design":
            if design_stack is None:
                raise InputError("rubber", choice, "a design to take the rubber from")
            s = design_stack
            return vc.RubberProperties(float(s.stiffnesses[-1]), float(s.dampings[-1]), float(s.loss_factors[-1]),
                                       name="current design")
        if choice == "measured":
            if not measured:
                raise InputError("rubber", "measured", "a measurement", sentence=NO_MEASURED_RUBBER)
            return vc.RubberProperties(measured["stiffness"], measured.get("damping", 0.0), measured.get("loss_factor", 0.0),
                                       name="measured")
        return vc.RubberProperties(self.stiffness, self.damping, self.loss_factor, name="custom")

    def rubbers(self, design_stack=None, measured=None) -> list[vc.RubberProperties]:
        """Every rubber searched: the rubber, then each material of "also search" not already it."""
        first = self.rubber_properties(design_stack, measured)
        chosen = _MATERIAL_OF_CHOICE.get(self.rubber)
        return [first] + [_material(k) for k in material_keys(self.materials) if k != chosen]

    def limits(self) -> vc.DesignLimits:
        return vc.DesignLimits(
            max_stages=self.max_stages, max_total_mass_kg=self.max_total_mass_kg,
            plate_mass_range_kg=(self.plate_min_kg, self.plate_max_kg), n_plate_masses=self.n_plate_masses,
            head_mass_kg=self.head_mass_kg,
        )

    def robustness(self):
        """(ParameterSpread, draws, min probability in 0–1) of a robust search, or None for the nominal one."""
        if not self.robust:
            return None
        spread = vc.ParameterSpread(self.k_spread_pct, self.c_spread_pct, self.spread_distribution)
        return spread, int(self.draws), self.min_probability_pct / 100.0

    def requirement_object(self):
        if self.requirement == "attenuation":
            return vc.AttenuationRequirement(freq_hz=self.attenuation_hz, attenuation_db=self.attenuation_db)
        return vc.GapNoiseRequirement(floor=floor_for_criterion(self.criterion), head_f0_hz=self.head_f0_hz,
                                      head_q=self.head_q, target_m=self.target_pm * 1e-12)


#: The refusal of the measured rubber before anything is measured.
NO_MEASURED_RUBBER = ("There is no measured rubber yet: read a force–deflection or a ring-down file in the "
                      "\"Rubber from measurements\" tab first, or choose another rubber.")


def material_keys(text) -> list[str]:
    """The material keys of an "also search" value ("key,key", or a list), in the list's order;
    InputError naming a key that is not one of MATERIAL_CHOICES."""
    items = text if isinstance(text, (list, tuple)) else str(text).split(",")
    keys = []
    for item in items:
        key = str(item).strip()
        if not key:
            continue
        if key not in MATERIAL_CHOICES:
            raise InputError("also search", key, "a material of the list, named in a link by its key: "
                             + "; ".join(f"{k} for {label}" for k, label in MATERIAL_CHOICES.items()))
        keys.append(key)
    return [k for k in MATERIAL_CHOICES if k in keys]


def _material(key: str) -> vc.RubberProperties:
    r = vc.MATERIALS[key]
    return vc.RubberProperties(r.stiffness, r.damping, r.loss_factor, name=MATERIAL_CHOICES[key], source=r.source)
