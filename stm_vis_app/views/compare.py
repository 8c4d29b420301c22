"""Designs side by side: the key numbers of the current design and of every pinned design.

One column per design (the current one first, then the pins in the order they were pinned), one
row per number: the design itself (n, M, K, C, η, total mass), the main peak (frequency and gain),
the isolation frequency at the design tab's target, the attenuation at a few fixed frequencies,
and the gap rms of the noise budget on the budget tab's floor and head. Shown on the design tab
while designs are pinned. Every number comes from
vis_core (the same calls as the key strip and the budget tab); :func:`compare_table` is pure and
is used by the report too (stm_vis_app/report.py).
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import numpy as np
import panel as pn

import vis_core as vc
from stm_vis_app import results, wording
from stm_vis_app.floor_inputs import floor_of
from stm_vis_app.pins import MAX_PINNED
from stm_vis_app.views.budget import UNBOUNDED, budget_for, undamped_resonance_in_band
from stm_vis_app.views.registry import View, register_view

#: Frequencies of the attenuation rows [Hz]: 10 and 100 Hz, where building floors move most
#: (the VC criteria are flat in velocity from 1 to 80 Hz), and 800 Hz, the perturbation of the
#: paper's Fig. 6.
ATTENUATION_HZ = (10.0, 100.0, 800.0)

CSS = """
.pc { font-family: system-ui, sans-serif; font-size: 12px; border-collapse: collapse; width: 100%; }
.pc caption { text-align: left; color: #57606a; font-size: 11px; caption-side: bottom; padding-top: 4px; }
.pc th, .pc td { padding: 2px 8px; border-bottom: 1px solid #eaeef2; text-align: right; white-space: nowrap;
                 font-variant-numeric: tabular-nums; }
.pc thead th { color: #24292f; font-weight: 600; white-space: normal; vertical-align: bottom; }
.pc tbody th { color: #57606a; font-weight: 600; text-align: left; }
.pc tr.sect th { color: #1f3b73; padding-top: 6px; }
.pc-wrap { overflow-x: auto; container: pc / inline-size; }
"""

#: One block per number, one line per design in it, where the table's columns do not fit its card.
#: Beyond two pins the columns no longer fit a 390 px phone, and beyond four a 1024 px laptop's
#: card (~670 px); a table scrolling sideways hides the designs being compared and cuts its
#: caption. As blocks, any number of pins (up to the page's limit) reads down the card, and the
#: values of one number stay one under the other, each named by its design. ``TABLE`` stands for
#: the table's selector.
BLOCKS_CSS = """
  TABLE, TABLE thead, TABLE tbody, TABLE tr, TABLE th, TABLE td { display: block; width: auto; }
  TABLE th, TABLE td { padding: 1px 4px; border: 0; }
  TABLE thead tr { border-bottom: 1px solid #d0d7de; padding: 0 0 4px; }
  TABLE thead th { text-align: left; font-weight: 400; color: #57606a; white-space: normal; overflow-wrap: anywhere; }
  TABLE { display: flex; flex-direction: column; max-width: 440px; }  /* a name near its value on a laptop's card */
  TABLE caption { order: 1; white-space: normal; }  /* still last */
  TABLE thead th:first-child { font-size: 0; }  /* its word "number" heads the row names' column, which blocks have not */
  TABLE thead th:first-child::before { content: "designs compared"; font-size: 12px; color: #24292f; font-weight: 600; }
  TABLE tbody tr { border-bottom: 1px solid #eaeef2; padding: 3px 0; }
  TABLE tbody tr:not(.sect) th { white-space: normal; color: #24292f; }
  TABLE tr.sect { border-bottom: 0; padding-top: 6px; } TABLE tr.sect th { white-space: normal; }
  TABLE td { display: flex; flex-wrap: wrap; justify-content: space-between; gap: 0 8px; }
  TABLE td::before { content: attr(data-label); color: #57606a; text-align: left; }
"""


def columns_width_px(designs: int) -> int:
    """The card width [px] a table of ``designs`` columns needs: the row names' column (~140 px,
    "isolation at −120 dB" in bold 12 px text) and ~100 px per design ("−185.2 dB", "20000 N/m"
    with their padding, the headers wrapped; six designs as columns measured 738 px in Chromium).
    Never less than 560 px: below that the row names wrap to two or three lines and blocks read
    better (a phone's card is ~350 px)."""
    return max(560, 140 + 100 * designs)


#: Blocks by the card's width (a container query on .pc-wrap), not the screen's: the laptop's card
#: is narrower than the screen by the sidebar, and how wide the table is depends on its designs.
CSS = CSS + "".join(
    f"@container pc (max-width: {columns_width_px(k)}px) {{{BLOCKS_CSS.replace('TABLE', f'.pc.pc-{k}')}}}\n"
    for k in range(1, MAX_PINNED + 2))


@dataclass(frozen=True)
class BudgetSpec:
    """The budget tab's floor and head: the gap rms row is computed with them."""

    floor: vc.FloorSpectrum
    head_f0_hz: float
    head_q: float
    target_pm: float


@dataclass(frozen=True)
class CompareInputs:
    current: vc.Stack
    pins: tuple  # ((label, Stack), ...)
    target_db: float
    budget: BudgetSpec | None = None


@dataclass(frozen=True)
class DesignNumbers:
    """The numbers of one design in the table (SI units; nan where a number does not exist)."""

    label: str
    stack: vc.Stack
    keys: results.KeyNumbers
    attenuation_db: tuple  # top stage, at ATTENUATION_HZ [dB]
    gap_rms_m: float  # nan without a budget
    passes: bool | None


@dataclass(frozen=True)
class Row:
    label: str
    cells: tuple  # display strings, one per design
    section: bool = False


def design_numbers(label: str, stack: vc.Stack, target_db: float, budget: BudgetSpec | None) -> DesignNumbers:
    """One column of the table, straight from vis_core (memoised by stm_vis_app.results)."""
    keys = results.key_numbers(stack, target_db)
    with np.errstate(divide="ignore", invalid="ignore"):
        top = vc.frequency_response(stack, np.asarray(ATTENUATION_HZ), stages=[stack.n - 1]).magnitude_db[0]
    gap, passes = math.nan, None
    if budget is not None:
        b, _note = budget_for(stack, budget.floor, budget.head_f0_hz, budget.head_q, budget.target_pm * 1e-12)
        gap, passes = float(b.gap_rms), bool(b.passes)
        if not math.isnan(undamped_resonance_in_band(stack, budget.floor)):  # undamped: unbounded
            gap, passes = math.inf, False
    return DesignNumbers(label, stack, keys, tuple(float(x) for x in top), gap, passes)


def _num(x: float, digits: int = 4) -> str:
    """``x`` to ``digits`` significant digits, positional between 1e-3 and 1e7 (81200, not 8.12e+04)."""
    if x != 0 and 1e-3 <= abs(x) < 1e7:
        return np.format_float_positional(x, precision=digits, unique=False, fractional=False, trim="-")
    return f"{x:.{digits}g}"


def _per_stage(values, unit: str) -> str:
    """'0.03 kg' for one repeated value, else the range '0.026–0.636 kg (per stage)'."""
    values = [float(v) for v in values]
    unit = f" {unit}" if unit else ""
    if len(set(values)) == 1:
        return f"{_num(values[0])}{unit}"
    return f"{_num(min(values))}–{_num(max(values))}{unit} (per stage)"


def _db(x: float) -> str:
    if x == math.inf:
        return "unbounded (undamped)"
    return wording.db(x) if math.isfinite(x) else "—"


def table_rows(columns: list[DesignNumbers], target_db: float, budget: BudgetSpec | None) -> list[Row]:
    """The rows of the table, in the order shown."""
    def row(label, fn, section=False):
        return Row(label, tuple(fn(c) for c in columns), section)

    rows = [
        Row("design", tuple("" for _ in columns), True),
        row("n (stages)", lambda c: str(c.stack.n)),
        row("M (plate mass)", lambda c: _per_stage(c.stack.masses, "kg")),
        row("K (stiffness)", lambda c: _per_stage(c.stack.stiffnesses, "N/m")),
        row("C (damping)", lambda c: _per_stage(c.stack.dampings, "N·s/m")),
        row("η (loss factor)", lambda c: _per_stage(c.stack.loss_factors, "")),
        row("total mass", lambda c: f"{_num(c.stack.total_mass)} kg"),
        Row("response of the top stage", tuple("" for _ in columns), True),
        row("main peak", lambda c: wording.main_peak_frequency(c.keys.main_peak_hz)),
        row("main-peak gain", lambda c: wording.main_peak_gain(c.keys.main_peak_db, c.keys.main_peak_hz)),
        row(f"isolation at {wording.target_label(target_db)}", lambda c: wording.isolation(c.keys.isolation_hz)),
    ]
    for i, f in enumerate(ATTENUATION_HZ):
        rows.append(row(f"gain at {wording.hz(f)}", lambda c, i=i: _db(c.attenuation_db[i])))
    if budget is not None:
        rows.append(Row(f"noise budget: {budget.floor.label}, head f0 {wording.hz(budget.head_f0_hz)}, Q {budget.head_q:g}",
                        tuple("" for _ in columns), True))
        rows.append(row("gap rms", lambda c: UNBOUNDED if c.gap_rms_m == math.inf else wording.displacement(c.gap_rms_m)))
        rows.append(row(f"verdict (target {budget.target_pm:g} pm)",
                        lambda c: "—" if c.passes is None else ("passes" if c.passes else "fails")))
    return rows


def compare_table(inp: CompareInputs) -> tuple[list[DesignNumbers], list[Row]]:
    """Every design's numbers and the rows of the table (pure; the view and the report use it)."""
    columns = [design_numbers("current design", inp.current, inp.target_db, inp.budget)]
    columns += [design_numbers(str(label), stack, inp.target_db, inp.budget) for label, stack in inp.pins]
    return columns, table_rows(columns, inp.target_db, inp.budget)


def short_names(columns: list[DesignNumbers]) -> list[str]:
    """What names each design on a line of a phone's blocks: "current", "pin 1", "pin 2", …"""
    return ["current", *(f"pin {i}" for i in range(1, len(columns)))]


def compare_html(columns: list[DesignNumbers], rows: list[Row], *, caption: str = "") -> str:
    """The table as escaped HTML (labels typed by a user are shown as text). Each cell carries its
    design's short name (``data-label``), which a phone shows before the value (CSS); a header
    that does not start with that name gets it in front, so that a typed label still tells which
    pin it is."""
    esc = html.escape
    names = short_names(columns)
    heads = [c.label if c.label.startswith(name) else f"{name}: {c.label}" for c, name in zip(columns, names)]
    head = "".join(f'<th scope="col">{esc(h)}</th>' for h in heads)
    body = []
    for r in rows:
        if r.section:
            body.append(f'<tr class="sect"><th scope="rowgroup" colspan="{len(columns) + 1}"><span>{esc(r.label)}</span></th></tr>')
        else:
            body.append(f'<tr><th scope="row">{esc(r.label)}</th>'
                        + "".join(f'<td data-label="{esc(name)}">{esc(c)}</td>' for c, name in zip(r.cells, names)) + "</tr>")
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    return (f'<div class="pc-wrap"><table class="pc pc-{len(columns)}">{cap}<thead><tr><th scope="col">number</th>{head}</tr></thead>'
            f'<tbody>{"".join(body)}</tbody></table></div>')


CAPTION = ("Top stage of each design; gains from vis_core's Eq. 7 response, the main peak and the isolation "
           "frequency as in the key strip. “Pin current design” in the sidebar adds the design to the table; “Clear pins” hides "
           "the table.")


def compare_inputs(s) -> CompareInputs:
    f = s.floor
    budget = BudgetSpec(floor_of(f.values()), f.head_f0_hz, f.head_q, f.target_pm)
    pins = tuple((str(p["label"]), vc.Stack.from_dict(p["stack"])) for p in s.pins.pinned)
    return CompareInputs(s.design.stack, pins, s.view.target_db, budget)


@register_view
class CompareView(View):
    """The key numbers of the current design and of every pinned one, side by side."""

    name = "compare"
    tab = "design"
    stage = 1
    order = 45
    reads = ("design.stack", "pins", "view.target_db", "floor")
    inputs = staticmethod(compare_inputs)

    @staticmethod
    def compute(inp: CompareInputs):
        """The table while designs are pinned; nothing without pins (the key strip has the current
        design's numbers, and the card is hidden)."""
        return compare_table(inp) if inp.pins else None

    def __init__(self, session):
        super().__init__(session)
        self.table = pn.pane.HTML("", css_classes=["table-compare"], stylesheets=[CSS], sizing_mode="stretch_width",
                                  margin=(4, 8))
        self.card = pn.Card(self.table, title="Designs side by side: the current design and every pinned one",
                            sizing_mode="stretch_width", collapsible=False, margin=(6, 6), header_background="#eef2f8",
                            css_classes=["card", "card-compare"], visible=False)
        self.drawn: tuple | None = None

    def draw(self, result) -> None:
        self.drawn = result
        if result is None:
            if self.card.visible:
                self.card.visible = False
                self.table.object = ""
            return
        columns, rows = result
        self.table.object = compare_html(columns, rows, caption=CAPTION)
        if not self.card.visible:
            self.card.visible = True

    def panel(self):
        return self.card
