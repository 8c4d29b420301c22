"""The paper's cases as data (vis_core/data/paper_cases.json), with "the paper says / we compute".

Each case holds the parameter set of one figure of Oliva et al. 1992 and the claims the
paper makes about it, each with the quote, the paper's value, how precisely the paper
states it (the tolerance, with its reason) and, where we disagree, why.
:meth:`PaperCase.evaluate` computes our value of every quantitative claim.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from .errors import StackValueError
from .stack import Stack


@dataclass(frozen=True)
class Claim:
    """One statement of the paper about a case.

    kind : how to compute ours: "main_peak_frequency", "db_at_frequency",
        "isolation_frequency", "head_resonance", "power_law_a", "power_law_b",
        "equivalent_mass", or "qualitative" (no number).
    params : the overrides for that computation (n, freq_hz, target_db, damping, ...).
    paper_value, unit : the paper's number.
    tolerance_rel / tolerance_abs : how closely the paper states it, and tolerance_reason why.
    note : our explanation where we differ, or context.
    """

    id: str
    quantity: str
    kind: str
    params: dict
    paper_value: float | None
    unit: str
    quote: str
    tolerance_rel: float | None
    tolerance_abs: float | None
    tolerance_reason: str
    note: str


@dataclass(frozen=True)
class ClaimResult:
    claim: Claim
    ours: float | None
    agrees: bool | None


@dataclass(frozen=True)
class PaperCase:
    """One figure's parameter set (SI) and what the paper says about it."""

    id: str
    figure: str
    title: str
    description: str
    stack: Stack
    compare_n: tuple
    stages_shown: tuple
    freq_range_hz: tuple
    stiffness_range: tuple | None
    dampings_compared: tuple
    claims: tuple

    def evaluate(self) -> tuple:
        """Our value for every claim, with whether it lies within the paper's stated precision."""
        return _evaluate_case(self.id)


def _stack_for(case: PaperCase, params: dict) -> Stack:
    stack = case.stack
    if "n" in params:
        stack = Stack.uniform(params["n"], stack.masses[0], stack.stiffnesses[0], stack.dampings[0], stack.loss_factors[0])
    if "damping" in params:
        stack = stack.replace(dampings=params["damping"])
    return stack


def _compute(case: PaperCase, claim: Claim) -> float | None:
    from . import isolation, sweeps
    from .transmissibility import transmissibility_db

    p = claim.params
    kind = claim.kind
    if kind == "qualitative":
        return None
    stack = _stack_for(case, p)
    if kind == "main_peak_frequency":
        return sweeps.main_peak_frequency(stack)
    if kind == "db_at_frequency":
        return float(transmissibility_db(stack, [p["freq_hz"]])[0])
    if kind == "isolation_frequency":
        return isolation.isolation_frequency(stack, p.get("target_db", -120.0))
    if kind == "head_resonance":
        return isolation.head_resonance_requirement(stack, p.get("target_db", -120.0), p.get("factor", 10.0))
    if kind in ("power_law_a", "power_law_b", "equivalent_mass"):
        k = np.logspace(np.log10(p["k_min"]), np.log10(p["k_max"]), int(p.get("k_points", 41)))
        fit = sweeps.fit_power_law(k, sweeps.main_peak_frequencies(stack, k))
        return {"power_law_a": fit.a, "power_law_b": fit.b, "equivalent_mass": fit.equivalent_mass_kg}[kind]
    raise StackValueError("kind", kind, "a known claim kind")


def _agrees(claim: Claim, ours: float | None) -> bool | None:
    if ours is None or claim.paper_value is None:
        return None
    tol = 0.0
    if claim.tolerance_rel is not None:
        tol = max(tol, claim.tolerance_rel * abs(claim.paper_value))
    if claim.tolerance_abs is not None:
        tol = max(tol, claim.tolerance_abs)
    return bool(abs(ours - claim.paper_value) <= tol)


@lru_cache(maxsize=None)
def _evaluate_case(case_id: str) -> tuple:
    case = PAPER_CASES[case_id]
    out = []
    for claim in case.claims:
        ours = _compute(case, claim)
        out.append(ClaimResult(claim=claim, ours=ours, agrees=_agrees(claim, ours)))
    return tuple(out)


def _build_stack(spec: dict) -> Stack:
    if "n" in spec:
        return Stack.uniform(spec["n"], spec["mass_kg"], spec["stiffness_N_per_m"], spec.get("damping_Ns_per_m", 0.0), spec.get("loss_factor", 0.0))
    return Stack(spec["masses_kg"], spec["stiffnesses_N_per_m"], spec["dampings_Ns_per_m"], spec.get("loss_factors", 0.0))


def _load() -> dict:
    text = resources.files("vis_core").joinpath("data/paper_cases.json").read_text(encoding="utf-8")
    raw = json.loads(text)
    cases = {}
    for c in raw["cases"]:
        claims = tuple(
            Claim(
                id=cl["id"],
                quantity=cl["quantity"],
                kind=cl["kind"],
                params=cl.get("params", {}),
                paper_value=cl.get("paper_value"),
                unit=cl.get("unit", ""),
                quote=cl["quote"],
                tolerance_rel=cl.get("tolerance_rel"),
                tolerance_abs=cl.get("tolerance_abs"),
                tolerance_reason=cl.get("tolerance_reason", ""),
                note=cl.get("note", ""),
            )
            for cl in c.get("claims", [])
        )
        cases[c["id"]] = PaperCase(
            id=c["id"],
            figure=c["figure"],
            title=c["title"],
            description=c["description"],
            stack=_build_stack(c["stack"]),
            compare_n=tuple(c.get("compare_n", ())),
            stages_shown=tuple(c.get("stages_shown", ())),
            freq_range_hz=tuple(c["freq_range_hz"]),
            stiffness_range=tuple(c["stiffness_range"]) if c.get("stiffness_range") else None,
            dampings_compared=tuple(c.get("dampings_compared", ())),
            claims=claims,
        )
    return cases


class _LazyCases(dict):
    """PAPER_CASES loads the JSON on first use, so importing vis_core does no work."""

    _loaded = False

    def _ensure(self):
        if not self._loaded:
            self._loaded = True
            super().update(_load())

    def __getitem__(self, key):
        self._ensure()
        try:
            return super().__getitem__(key)
        except KeyError:
            raise StackValueError("case", key, f"one of {sorted(super().keys())}") from None

    def __iter__(self):
        self._ensure()
        return super().__iter__()

    def __len__(self):
        self._ensure()
        return super().__len__()

    def __contains__(self, key):
        self._ensure()
        return super().__contains__(key)

    def keys(self):
        self._ensure()
        return super().keys()

    def values(self):
        self._ensure()
        return super().values()

    def items(self):
        self._ensure()
        return super().items()

    def get(self, key, default=None):
        self._ensure()
        return super().get(key, default)

    def __repr__(self):
        self._ensure()
        return f"PAPER_CASES({sorted(super().keys())})"


PAPER_CASES: dict = _LazyCases()


def paper_case(case_id: str) -> PaperCase:
    """The named case: fig2, fig3, fig4a, fig4b, fig4c, fig5, fig6 or viton."""
    return PAPER_CASES[case_id]
