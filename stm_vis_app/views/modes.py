"""The stack's modes on the design tab: a table of natural frequencies, damped frequencies,
damping ratios and Q, and a plot of the mode shapes (how each plate moves in each mode).

The Bode view marks the natural frequencies with dotted lines; this names them. Undamped
natural frequencies and shapes are the eigenproblem K φ = ω² M φ of the paper's Eqs. 4–6
(vis_core.mode_shapes); the damping ratios are those of the damped system's complex modes
(vis_core.damped_modes: ζ = −Re λ/|λ|, with η as the complex stiffness K(1 + jη)).
"""

from __future__ import annotations

import html
from dataclasses import dataclass

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, HoverTool, Legend, LegendItem
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app import wording
from stm_vis_app.views.legends import legend_below
from stm_vis_app.views.registry import View, register_view

#: Mode shapes drawn at once (the lowest ones: they carry the floor's motion to the top).
SHAPES_SHOWN = 6
#: |ζ| below this is the eigen-solver's rounding of an undamped mode (~1e-16), shown as 0.
ZETA_ROUNDING = 1e-12
SHAPE_COLORS = ["#1f3b73", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"]
#: The legend sits under the plot in rows of this many entries ("6: 1.23 kHz" is ~80 px at 9 pt,
#: so three fit a phone's ~350 px card). Beside the plot it left the curves ~170 px of a phone's
#: card; inside, it would cover the shapes, which span the whole x range.
LEGEND_COLUMNS = 3
#: The figure's height [px]: ~270 px of data frame and axes, and the legend's two rows under it.
FIG_HEIGHT = 360

CSS = """
.mt { font-family: system-ui, sans-serif; font-size: 12px; border-collapse: collapse; width: 100%; }
.mt th, .mt td { padding: 2px 6px; border-bottom: 1px solid #eaeef2; text-align: right; white-space: nowrap; }
.mt th { color: #57606a; font-weight: 600; } .mt td:first-child, .mt th:first-child { text-align: left; }
.mt-note { font-family: system-ui, sans-serif; font-size: 11px; color: #57606a; margin-top: 4px; }
.mt-wrap { max-height: 290px; overflow-y: auto; }  /* 12 modes in sight (~21 px a row); more scroll */
@media (max-width: 760px) { .mt { font-size: 11px; } .mt th, .mt td { padding: 2px 3px; } }
"""


@dataclass(frozen=True)
class ModesResult:
    freq_hz: np.ndarray  # undamped natural frequencies [Hz], ascending
    shapes: np.ndarray  # (n, n): column k = mode k over stages 1..n (base up), max |value| 1
    damped: vc.DampedModes


def compute_modes(stack: vc.Stack) -> ModesResult:
    f, shapes = vc.mode_shapes(stack)
    return ModesResult(f, shapes, vc.damped_modes(stack))


def q_factor(zeta: float) -> str:
    return "∞ (undamped)" if zeta <= 0 else wording.number(1 / (2 * zeta))


def modes_table_html(r: ModesResult) -> str:
    """One row per mode: natural frequency, damped frequency, ζ and Q (or why there is none)."""
    dm = r.damped
    rows = []
    for k, f in enumerate(r.freq_hz):
        if k < dm.damped_frequencies_hz.size:
            fd, zeta = float(dm.damped_frequencies_hz[k]), float(dm.damping_ratios[k])
            zeta = 0.0 if abs(zeta) < ZETA_ROUNDING else zeta
            cells = (wording.hz(fd, 4), wording.number(zeta), q_factor(zeta))
        else:
            cells = ("— (overdamped)", "≥ 1", "< 0.5")
        rows.append(f"<tr><td>{k + 1}</td><td>{html.escape(wording.hz(float(f), 4))}</td>"
                    + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    over = dm.overdamped_eigenvalues.size
    note = ("Natural frequencies of the undamped stack (K φ = ω² M φ, Eqs. 4–6); damped frequency and "
            "damping ratio ζ = −Re λ/|λ| of the damped modes (C, and η as K(1 + jη)); Q = 1/(2ζ).")
    if over:
        note += f" {over // 2 if over > 1 else over} mode(s) are damped past critical: they do not oscillate."
    return (f'<div class="mt-wrap"><table class="mt"><tr><th>mode</th><th>natural f</th><th>damped f</th>'
            f'<th>ζ</th><th>Q</th></tr>{"".join(rows)}</table></div><div class="mt-note">{html.escape(note)}</div>')


@register_view
class ModesView(View):
    """Modes table and mode shapes of the current design."""

    name = "modes"
    tab = "design"
    stage = 1
    order = 40
    reads = ("design.stack",)

    @staticmethod
    def inputs(s):
        return s.design.stack

    compute = staticmethod(compute_modes)

    def __init__(self, session):
        super().__init__(session)
        self.table = pn.pane.HTML("", css_classes=["table-modes"], stylesheets=[CSS], sizing_mode="stretch_width")
        self.sources = [ColumnDataSource(data=dict(x=[], stage=[]), name=f"modes-shape-src-{i}") for i in range(SHAPES_SHOWN)]
        fig = figure(name="modes-fig", css_classes=["plot-modes-fig"], height=FIG_HEIGHT, sizing_mode="stretch_width", tools="pan,box_zoom,reset,save",
                     x_axis_label="relative displacement (largest = 1)", y_axis_label="stage (0 = floor)",
                     toolbar_location="right", min_border_left=60)
        fig.title.text = "Mode shapes: how each plate moves"
        fig.toolbar.logo = None
        self.lines = []
        items = []
        for i, src in enumerate(self.sources):
            line = fig.line("x", "stage", source=src, line_color=SHAPE_COLORS[i], line_width=2, visible=False)
            fig.scatter("x", "stage", source=src, color=SHAPE_COLORS[i], size=6, visible=False)
            self.lines.append(line)
            items.append(LegendItem(label="", renderers=[line], visible=False))
        self.markers = [r for r in fig.renderers if r not in self.lines]
        self.legend_items = items
        legend_below(fig, Legend(items=items, name="modes-legend", click_policy="hide"), ncols=LEGEND_COLUMNS, padding=2)
        fig.add_tools(HoverTool(renderers=self.lines, tooltips=[("mode", "$name"), ("stage", "@stage"),
                                                                ("displacement", "@x{0.000}")]))
        fig.x_range.start, fig.x_range.end = -1.15, 1.15
        self.fig = fig
        self.drawn: ModesResult | None = None

    def draw(self, r: ModesResult) -> None:
        self.drawn = r
        self.table.object = modes_table_html(r)
        n = r.freq_hz.size
        for i, (src, line, marker, item) in enumerate(zip(self.sources, self.lines, self.markers, self.legend_items)):
            if i < n:
                shape = np.concatenate([[0.0], r.shapes[:, i]])  # the floor (stage 0) is the fixed end
                src.data = dict(x=shape, stage=np.arange(n + 1))
                label = f"{i + 1}: {wording.hz(float(r.freq_hz[i]))}"
                line.name = label
                item.update(label=dict(value=label), visible=True)
                line.visible = marker.visible = True
            elif line.visible:
                src.data = dict(x=[], stage=[])
                line.visible = marker.visible = False
                item.visible = False
        self.fig.title.text = ("Mode shapes: how each plate moves" if n <= SHAPES_SHOWN
                               else f"Mode shapes: the lowest {SHAPES_SHOWN} of {n} modes")

    def panel(self):
        return pn.pane.Bokeh(self.fig, sizing_mode="stretch_width", css_classes=["plot-modes"])
