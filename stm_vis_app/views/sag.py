"""Static sag on the design tab: how far each rubber element is compressed by the plates above it,
and whether that stays inside the rubber's linear range.

Element i (1 = on the floor) carries the weight of stages i..n, W_i = g·Σ_{j≥i} M_j, and is
compressed by x_i = W_i / K_i (vis_core.chain_statics of the stack as a chain; g = 9.80665 m/s²).
The model of the paper (Eqs. 4–7) takes K as constant, which holds for small strains only: with
the rubber's unloaded height h the strain x_i/h is checked against a linear-range limit of
15 % static compressive strain (vis_core.elastomer.DEFAULT_STRAIN_LIMIT), a common design limit
for rubber compression mounts; for example Sorbothane Inc.'s design note "How to choose the correct
Sorbothane durometer and shape" (sorbothane.com) recommends at most 20 % of the free height for
shape factors up to 1 and 10 % from 1 to 1.6. Without h the check says it needs the geometry.
"""

from __future__ import annotations

import html
from dataclasses import dataclass

import numpy as np
import panel as pn

import vis_core as vc
from stm_vis_app import wording
from stm_vis_app.bindings import close_all, entry_binding, number_entry
from stm_vis_app.views.messages import MessagePane
from stm_vis_app.views.modes import CSS as TABLE_CSS
from stm_vis_app.views.registry import View, register_view
from vis_core.chain import chain_statics
from vis_core.elastomer import DEFAULT_STRAIN_LIMIT

#: The paper's toroidal viton rings (Oliva et al. 1992, Sec. II): 1.3 mm cross-section.
PAPER_RING_CROSS_SECTION_MM = 1.3
LIMIT_SOURCE = ("Linear range: 15 % static compressive strain, a common design limit for rubber compression "
                "mounts (for example, Sorbothane Inc. recommends at most 20 % of the free height for shape factors "
                "up to 1 and 10 % from 1 to 1.6); the paper's model takes K as constant.")


@dataclass(frozen=True)
class SagResult:
    loads_n: np.ndarray  # W_i [N], element 1 (floor) first
    deflections_m: np.ndarray  # x_i [m]
    total_m: float  # Σ x_i: how much lower the top plate sits [m]
    height_m: float | None  # unloaded rubber height h [m], None: not known
    strains: np.ndarray | None  # x_i / h [-]


def compute_sag(inputs) -> SagResult:
    stack, height_mm = inputs
    statics = chain_statics(vc.Chain([stack]))
    loads = np.array([e.load_n for e in statics.elements])
    x = np.array([e.deflection_m for e in statics.elements])
    h = None if height_mm is None else height_mm * 1e-3
    return SagResult(loads, x, float(x.sum()), h, None if h is None else x / h)


def sag_table_html(r: SagResult) -> str:
    rows = []
    for i, (w, x) in enumerate(zip(r.loads_n, r.deflections_m)):
        strain = "" if r.strains is None else f"<td>{html.escape(wording.percent(float(r.strains[i])))}</td>"
        rows.append(f"<tr><td>{i + 1}{' (floor)' if i == 0 else ''}</td><td>{html.escape(wording.number(float(w)))}</td>"
                    f"<td>{html.escape(wording.length(float(x)))}</td>{strain}</tr>")
    strain_head = "" if r.strains is None else "<th>strain x/h</th>"
    return (f'<div class="mt-wrap"><table class="mt"><tr><th>element</th><th>load W [N]</th><th>deflection x</th>'
            f'{strain_head}</tr>{"".join(rows)}</table></div>')


def sag_notes(r: SagResult) -> tuple[str, str]:
    """(the sentence under the table, the warning or '')."""
    n = r.loads_n.size
    text = wording.sag_sentence(n=n, load_n=float(r.loads_n[0]), deflection_m=float(r.deflections_m[0]),
                                total_m=r.total_m)
    if r.strains is None:
        text += (" The linear-range check needs the rubber's geometry: enter its unloaded height h (the paper's "
                 f"toroidal viton rings have a {wording.number(PAPER_RING_CROSS_SECTION_MM, 6)} mm cross-section).")
        return text, ""
    worst = int(np.argmax(r.strains))
    warning = wording.strain_verdict(worst_strain=float(r.strains[worst]), worst_element=worst + 1,
                                     limit=DEFAULT_STRAIN_LIMIT, n=n,
                                     beyond=int(np.count_nonzero(r.strains > DEFAULT_STRAIN_LIMIT)))
    if not warning:
        text += (f" The largest strain, {wording.percent(float(r.strains[worst]))}, is inside the "
                 f"{wording.percent(DEFAULT_STRAIN_LIMIT)} linear range.")
    return text + " " + LIMIT_SOURCE, warning


@register_view
class StaticSagView(View):
    """Static deflection of every element under its load, and the strain check."""

    name = "sag"
    tab = "design"
    stage = 1
    order = 45
    reads = ("design.stack", "sag")

    @staticmethod
    def inputs(s):
        return (s.design.stack, s.sag.rubber_height_mm)

    compute = staticmethod(compute_sag)

    def __init__(self, session):
        super().__init__(session)
        part = self.part = self.state.sag
        self.height = number_entry(part.rubber_height_mm, label="unloaded rubber height h [mm] (blank: not known)",
                                   placeholder=f"e.g. {wording.number(PAPER_RING_CROSS_SECTION_MM, 6)} for the paper's rings",
                                   css_classes=["ctl-rubber-height"], width=300, margin=(2, 8))
        self.bindings = [entry_binding(self.height, part, "rubber_height_mm")]
        self.table = pn.pane.HTML("", css_classes=["table-sag"], stylesheets=[TABLE_CSS], sizing_mode="stretch_width")
        self.note = pn.pane.HTML("", css_classes=["sag-note"], stylesheets=[TABLE_CSS], sizing_mode="stretch_width")
        self.warning = MessagePane("msg-sag", "danger", margin=(2, 0))
        self.message = MessagePane("msg-sag-input", "danger", margin=(2, 8))
        self._watcher = part.param.watch(lambda *e: self.message.show(part.error), ["error", "error_count"])
        self.drawn: SagResult | None = None

    def draw(self, r: SagResult) -> None:
        self.drawn = r
        for b in self.bindings:
            b.sync()
        self.table.object = sag_table_html(r)
        text, warning = sag_notes(r)
        self.note.object = f'<div class="mt-note">{html.escape(text)}</div>'
        self.warning.show(warning)

    def panel(self):
        return pn.Column(self.height, self.message.pane, self.warning.pane, self.table, self.note,
                         sizing_mode="stretch_width", css_classes=["card-sag"])

    def close(self) -> None:
        close_all(self.bindings)
        self.part.param.unwatch(self._watcher)
