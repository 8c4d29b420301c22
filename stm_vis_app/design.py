"""The design of the isolation stack: n stages of mass M on rubber (K, C, η), uniform or per stage.

Units: SI (kg, N/m, N·s/m); the model is the paper's Eqs. 4–7 (Oliva et al. 1992), evaluated by
vis_core. The current design is always valid: :attr:`Design.stack` is the vis_core ``Stack`` of
the last accepted values.
"""

from __future__ import annotations

import numbers
import time

import param

import vis_core as vc
from stm_vis_app import limits
from stm_vis_app.coerce import InputError
from stm_vis_app.coerce import shown as coerce_text
from stm_vis_app.wording import plain
from stm_vis_app.parts import BoundedList, Field, Part, StrictInteger, same

N_MAX = limits.MAX_STAGES  # 30 unless STM_VIS_MAX_STAGES lowers it
MASS_BOUNDS = (1e-4, 1e3)  # [kg] a gram-scale plate to a heavy optical table top
STIFFNESS_BOUNDS = (1.0, 1e6)  # [N/m] the dashboard's K axis
DAMPING_BOUNDS = (0.0, 1e5)  # [N·s/m] 0 (undamped) allowed
LOSS_BOUNDS = (0.0, 10.0)  # [-] elastomers are ~0.05..1

#: Per-stage table column -> list parameter; list parameter -> the uniform scalar it extends.
TABLE_COLUMNS = {"M [kg]": "masses", "K [N/m]": "stiffnesses", "C [N·s/m]": "dampings", "eta": "loss_factors"}
SCALAR_OF_LIST = {"masses": "mass", "stiffnesses": "stiffness", "dampings": "damping", "loss_factors": "loss_factor"}

SUFFIX = "The plots keep the last valid design."
#: Design changes that can be undone, and the time within which repeated changes of the same
#: inputs (the steps of one slider drag) count as one change [s].
UNDO_DEPTH = 20
UNDO_MERGE_S = 1.5


def preset_ids() -> list[str]:
    return ["custom", *vc.PAPER_CASES.keys()]


class Design(Part):
    """n, M, K, C, η (uniform) or per-stage lists; the paper case it came from (``preset``)."""

    KEY = "design"
    REFUSAL_SUFFIX = SUFFIX
    FIELDS = {
        "preset": Field("preset", url="preset"),
        "n": Field("n (number of stages)", url="n"),
        "mass": Field("M (mass per stage)", "kg", url="M"),
        "stiffness": Field("K (stiffness)", "N/m", url="K"),
        "damping": Field("C (damping)", "N·s/m", url="C"),
        "loss_factor": Field("η (loss factor)", url="eta"),
        "mode": Field("mode", url="mode"),
        "masses": Field("M per stage", "kg", url="Ms"),
        "stiffnesses": Field("K per stage", "N/m", url="Ks"),
        "dampings": Field("C per stage", "N·s/m", url="Cs"),
        "loss_factors": Field("η per stage", url="etas"),
    }

    preset = param.Selector(default="custom", objects=preset_ids(), doc="Active paper case, or 'custom'.")
    n = StrictInteger(6, bounds=(1, N_MAX), doc="Number of stages n.")
    mass = param.Number(0.03, bounds=MASS_BOUNDS, doc="Mass per stage M [kg] (uniform mode).")
    stiffness = param.Number(8.1e4, bounds=STIFFNESS_BOUNDS, doc="Element stiffness K [N/m].")
    damping = param.Number(5.0, bounds=DAMPING_BOUNDS, doc="Element viscous damping C [N·s/m].")
    loss_factor = param.Number(0.0, bounds=LOSS_BOUNDS, doc="Element loss factor η [-].")
    mode = param.Selector(default="uniform", objects=["uniform", "per stage"])
    masses = BoundedList([], item_bounds=MASS_BOUNDS, max_items=N_MAX, doc="Per-stage M_i [kg]; missing stages take M.")
    stiffnesses = BoundedList([], item_bounds=STIFFNESS_BOUNDS, max_items=N_MAX, doc="Per-stage K_i [N/m].")
    dampings = BoundedList([], item_bounds=DAMPING_BOUNDS, max_items=N_MAX, doc="Per-stage C_i [N·s/m].")
    loss_factors = BoundedList([], item_bounds=LOSS_BOUNDS, max_items=N_MAX, doc="Per-stage η_i [-].")

    def __init__(self, **params):
        super().__init__(**params)
        self._stack = self._build()
        self._history: list[tuple[dict, frozenset, float]] = []  # (values before, fields changed, when)
        #: A note about the last accepted change that the page shows until the next one ('' = none).
        self.notice = ""
        self.param.watch(self._rebuild, list(self.state_names()))

    # -- derived --------------------------------------------------------------------------------
    @property
    def stack(self) -> vc.Stack:
        """The current (always valid) design as a vis_core Stack."""
        return self._stack

    def _rebuild(self, *events) -> None:
        self._stack = self._build()

    def _build(self, values: dict | None = None) -> vc.Stack:
        return build_stack(values or self.values())

    def per_stage_values(self, name: str, values: dict | None = None) -> list:
        v = values or self.values()
        return per_stage(v, name)

    def table_rows(self) -> dict:
        """Columns of the per-stage table (stage numbers 1..n, base first)."""
        s = self.stack
        return {"stage": list(range(1, s.n + 1)), "M [kg]": s.masses.tolist(), "K [N/m]": s.stiffnesses.tolist(),
                "C [N·s/m]": s.dampings.tolist(), "eta": s.loss_factors.tolist()}

    def short_label(self) -> str:
        s = self.stack
        if s.is_uniform:
            return f"n={s.n}, M={plain(s.masses[0])}, K={plain(s.stiffnesses[0])}, C={plain(s.dampings[0])}"
        return f"n={s.n}, per stage, total {plain(s.total_mass)} kg"

    # -- input ------------------------------------------------------------------------------------
    def check(self, clean: dict) -> None:
        """Build the candidate design with vis_core to catch cross-field problems."""
        probe = self.values() | clean
        try:
            build_stack(probe)
        except vc.StackValueError as exc:
            raise InputError(exc.parameter, exc.value, exc.valid) from None

    def apply(self, clean: dict, *, record: bool = True) -> None:
        values = self.values() | clean
        extra = {}
        edits_design = {k for k, v in clean.items() if k != "preset" and not same(getattr(self, k), v)}
        if edits_design and "preset" not in clean and self.preset != "custom":
            extra["preset"] = "custom"  # the design no longer is the paper's
        if values["mode"] == "per stage" and ({"mode", "n"} & set(clean)):
            for name in TABLE_COLUMNS.values():  # the table starts from the uniform design, or is resized
                if name in clean and len(clean[name]) >= values["n"]:
                    continue
                if self.mode == "uniform" and name not in clean:
                    extra[name] = [values[SCALAR_OF_LIST[name]]] * values["n"]  # what the page showed
                else:
                    extra[name] = resized(list(values[name]), values["n"], values[SCALAR_OF_LIST[name]])
        elif values["mode"] == "uniform" and self.mode == "per stage":
            for name in TABLE_COLUMNS.values():  # uniform: one value per quantity; undo brings the table back
                extra[name] = []
        changes = {k: v for k, v in (clean | extra).items() if not same(getattr(self, k), v)}
        previous = self.values()
        if record and changes:
            self._remember(frozenset(changes) - {"preset"})
        self.notice = ""
        if values["mode"] == "uniform" and previous["mode"] == "per stage" and not self.stack.is_uniform:
            self.notice = discarded_table(previous, values | extra)  # before the change is heard
        super().apply(clean | extra)

    # -- undo -----------------------------------------------------------------------------------
    def _remember(self, fields: frozenset) -> None:
        now = time.monotonic()
        if self._history and self._history[-1][1] == fields and now - self._history[-1][2] < UNDO_MERGE_S:
            before, _, _ = self._history[-1]
            self._history[-1] = (before, fields, now)  # the next step of the same drag: one change
            return
        self._history.append((self.values(), fields, now))
        del self._history[:-UNDO_DEPTH]

    def forget_history(self) -> None:
        """Nothing to undo (a page opened from a link starts with the link's design)."""
        self._history.clear()

    @property
    def can_undo(self) -> bool:
        return bool(self._history)

    def undo(self) -> bool:
        """Go back to the design before the last change (a drag counts as one change)."""
        if not self._history:
            return False
        before, _, _ = self._history.pop()
        self.apply(before, record=False)
        return True

    def submit_cell(self, row, column: str, value) -> bool:
        """One edited cell of the per-stage table (row 0 = stage 1 on the base)."""
        if column not in TABLE_COLUMNS:
            self.refuse(f"The stage table's column {coerce_text(column)} cannot be edited: only M, K, C and η can.")
            return False
        name = TABLE_COLUMNS[column]
        if not (isinstance(row, numbers.Integral) and 0 <= row < self.n):
            self.refuse(f"The stage table has no row {coerce_text(row)}: it has stages 1 to {self.n}.", fields=(name,))
            return False
        label = self.FIELDS[name].label.split(" ")[0]
        try:
            v = self.coerce_cell(f"{label} of stage {row + 1}", SCALAR_OF_LIST[name], value)
        except InputError as exc:
            self.refuse(str(exc), fields=(name,))
            return False
        full = {n_: self.per_stage_values(n_) for n_ in TABLE_COLUMNS.values()}
        full[name][row] = v
        return self.submit(mode="per stage", **full)

    def coerce_cell(self, label: str, scalar: str, value):
        from stm_vis_app import coerce

        lo, hi = self.param[scalar].bounds
        return coerce.number(label, value, lo, hi, self.FIELDS[scalar].unit)


def per_stage(values: dict, name: str) -> list:
    """The n values of per-stage list ``name``; missing stages take the uniform value."""
    n = values["n"]
    listed = list(values[name])[:n]
    return listed + [values[SCALAR_OF_LIST[name]]] * (n - len(listed))


#: How the note on a discarded table names each per-stage column, and its unit.
LOST_COLUMNS = {"masses": ("masses", "kg"), "stiffnesses": ("stiffnesses", "N/m"), "dampings": ("dampings", "N·s/m"),
                "loss_factors": ("loss factors η", "")}
#: Runs of equal stages the note names one by one ('0.026 kg on stages 1–5 and 0.636 kg on stage
#: 6'); a column with more is summed up by its range ('12 values, 0.01 to 0.5 kg'), so that the
#: note stays a few lines for any n up to N_MAX (at most DISCARDED_NOTE_MAX_CHARS).
NAMED_RUNS = 2
DISCARDED_NOTE_MAX_CHARS = 500


def _runs_words(values: list, unit: str) -> str:
    """A per-stage column in a few words: '81200 N/m on every stage', '0.026 kg on stages 1–5 and
    0.636 kg on stage 6', or its range when it has more than NAMED_RUNS runs of equal stages."""
    unit = f" {unit}" if unit else ""
    runs: list[list] = []  # [value, first stage, last stage], stages counted from 1 on the base
    for i, v in enumerate(values, 1):
        if runs and float(runs[-1][0]) == float(v):
            runs[-1][2] = i
        else:
            runs.append([v, i, i])
    if len(runs) == 1:
        return f"{plain(values[0])}{unit} on every stage"
    if len(runs) <= NAMED_RUNS:
        return " and ".join(f"{plain(v)}{unit} on " + (f"stage {a}" if a == b else f"stages {a}–{b}") for v, a, b in runs)
    return f"{len({float(v) for v in values})} values, {plain(min(values))} to {plain(max(values))}{unit}"


def discarded_table(previous: dict, now: dict) -> str:
    """The note shown when uniform mode replaced a per-stage table: the values every stage has now,
    and what the table held that is gone (each column that differs from its new value)."""
    kept = (f"every stage now has M = {plain(now['mass'])} kg, K = {plain(now['stiffness'])} N/m, "
            f"C = {plain(now['damping'])} N·s/m, η = {plain(now['loss_factor'])}")
    lost = []
    for name, (words, unit) in LOST_COLUMNS.items():
        values = per_stage(previous, name)
        if any(float(v) != float(now[SCALAR_OF_LIST[name]]) for v in values):
            lost.append(f"{words} ({_runs_words(values, unit)})")
    if not lost:
        return f"Uniform mode: {kept}. “Undo” brings the per-stage table back."
    gone = lost[0] if len(lost) == 1 else ", ".join(lost[:-1]) + " and " + lost[-1]
    return f"Uniform mode: {kept}. The per-stage {gone} are gone; “Undo” brings them back."


def resized(listed: list, n: int, fill: float) -> list:
    """A per-stage column resized to ``n`` stages with the top stage kept on top: stages are
    added (as copies of the one below the top, or ``fill``) or removed just below the top, so
    the heavy top plate of a design such as the paper's Fig. 6 never moves into the middle."""
    if not listed:
        return [fill] * n
    if n <= 1:
        return [listed[-1]]
    if len(listed) >= n:
        return listed[: n - 1] + [listed[-1]]
    under = listed[-2] if len(listed) >= 2 else fill
    return listed[:-1] + [under] * (n - len(listed)) + [listed[-1]]


def build_stack(values: dict) -> vc.Stack:
    if values["mode"] == "uniform":
        return vc.Stack.uniform(values["n"], values["mass"], values["stiffness"], values["damping"], values["loss_factor"])
    return vc.Stack(*(per_stage(values, name) for name in TABLE_COLUMNS.values()))


#: Unloaded rubber heights accepted [mm]: a 0.1 mm film to a 1 m pad.
RUBBER_HEIGHT_BOUNDS_MM = (0.1, 1000.0)


class SagInputs(Part):
    """What the static-sag check needs beyond the design: the rubber's unloaded height h.

    h is entered in mm (the unit a pad or an O-ring cross-section is quoted in); the strain
    x/h it gives is dimensionless. None: not known, and the check says it needs the geometry."""

    KEY = "sag"
    FIELDS = {"rubber_height_mm": Field("unloaded rubber height h", "mm", url="h")}

    rubber_height_mm = param.Number(None, allow_None=True, bounds=RUBBER_HEIGHT_BOUNDS_MM,
                                    doc="Unloaded height of each rubber element [mm] (None: not known).")
