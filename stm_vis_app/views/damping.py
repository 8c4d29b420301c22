"""Hysteretic vs viscous: the current design's rubber under both damping models.

vis_core.compare_damping_models(K, C, M, n): the viscous model z = K + jωC beside the
hysteretic z = K(1 + jη) with the η that damps the fundamental equally (η = Cω₁/K), unless
the design itself is hysteretic (C = 0, η > 0): then the viscous twin gets C = ηK/ω₁.
Shown side by side: both top-stage responses on one log-f axis, and a table of peak
heights and roll-off slopes (measured over the top decade, and the asymptotes −20n / −40n).
"""

from __future__ import annotations

import html
import math
from functools import lru_cache

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, HoverTool, Range1d, Span
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app.views.budget import CSS, fmt_hz
from stm_vis_app.views.registry import Tab, View, register_tab, register_view
from stm_vis_app.wording import MINUS, db
from stm_vis_app.wording import number as num

VISCOUS_COLOR, HYSTERETIC_COLOR = "#1f77b4", "#d62728"


def rubber_of(stack: vc.Stack) -> tuple:
    """(K, C, η, M, n) of the design: the element and plate of a uniform stack; per stage: the
    first element and the mean plate mass (the comparison is of one rubber, uniform stages)."""
    k = float(stack.stiffnesses[0])
    c = float(stack.dampings[0])
    eta = float(stack.loss_factors[0])
    m = float(stack.masses[0]) if stack.is_uniform else float(np.mean(stack.masses))
    return k, c, eta, m, stack.n


@lru_cache(maxsize=32)
def comparison_for(k: float, c: float, eta: float, m: float, n: int) -> vc.DampingComparison:
    if c == 0.0 and eta > 0.0:
        f1 = float(vc.natural_frequencies(vc.Stack.uniform(n, m, k))[0])
        c = eta * k / (2.0 * math.pi * f1)  # same damping of the fundamental: Cω₁ = Kη
        return vc.compare_damping_models(k, c, m, n, loss_factor=eta)
    if c == 0.0:  # undamped: nothing to compare; a light viscous C shows the models' difference
        c = 1e-3 * k / (2.0 * math.pi * float(vc.natural_frequencies(vc.Stack.uniform(n, m, k))[0]))
    return vc.compare_damping_models(k, c, m, n)


@register_view
class DampingView(View):
    name = "damping"
    tab = "damping"
    stage = 1
    order = 10
    reads = ("design.stack",)

    @staticmethod
    def inputs(s):
        stack = s.design.stack
        return rubber_of(stack), stack.is_uniform

    @staticmethod
    def compute(inp):
        (k, c, eta, m, n), uniform = inp
        return comparison_for(k, c, eta, m, n), (k, c, eta, m, n), uniform

    def __init__(self, session):
        super().__init__(session)
        self.src = ColumnDataSource(dict(f=[], viscous=[], hysteretic=[]), name="damping-src")
        self.fig = figure(name="damping-fig", height=420, x_axis_type="log", sizing_mode="stretch_width",
                          tools="pan,wheel_zoom,box_zoom,reset,save", x_axis_label="frequency [Hz]",
                          y_axis_label="|Xₙ/Y₀| [dB]", x_range=Range1d(1, 1e5), y_range=Range1d(-400, 50), min_border_left=70)
        self.fig.title.text = "Same rubber, two damping models (top stage)"
        v = self.fig.line("f", "viscous", source=self.src, line_color=VISCOUS_COLOR, line_width=2.4,
                          legend_label="viscous  z = K + jωC")
        h = self.fig.line("f", "hysteretic", source=self.src, line_color=HYSTERETIC_COLOR, line_width=2.4, line_dash="dashed",
                          legend_label="hysteretic  z = K(1 + jη)")
        self.crossover = Span(location=1.0, dimension="height", line_color="#57606a", line_dash="dotted", line_width=1.4)
        self.fig.add_layout(self.crossover)
        self.fig.legend.location = "bottom_left"
        self.fig.legend.label_text_font_size = "9pt"
        self.fig.toolbar.logo = None
        self.fig.add_tools(HoverTool(renderers=[v, h], mode="vline",
                                     tooltips=[("f", "@f{0,0.[00]} Hz"), ("viscous", "@viscous{0.0} dB"), ("hysteretic", "@hysteretic{0.0} dB")]))
        self.table = pn.pane.HTML("", css_classes=["damping-table"], stylesheets=[CSS], sizing_mode="stretch_width", margin=(4, 8))
        self.plot_pane = pn.Column(pn.pane.Bokeh(self.fig, sizing_mode="stretch_width"), css_classes=["plot-damping"], sizing_mode="stretch_width")
        self.drawn = None

    def draw(self, result) -> None:
        cmp, (k, c, eta, m, n), uniform = result
        self._uniform = uniform
        self.drawn = cmp
        f = cmp.viscous.freq_hz
        self.src.data = dict(f=np.asarray(f), viscous=np.asarray(cmp.viscous.magnitude_db),
                             hysteretic=np.asarray(cmp.hysteretic.magnitude_db))
        lo = float(min(cmp.viscous.magnitude_db.min(), cmp.hysteretic.magnitude_db.min()))
        hi = float(max(cmp.viscous.peak_db, cmp.hysteretic.peak_db))
        self.fig.x_range.update(start=float(f[0]), end=float(f[-1]))
        self.fig.y_range.update(start=max(lo, hi - 600.0) - 10.0, end=hi + 15.0)
        shown = math.isfinite(cmp.crossover_hz) and f[0] <= cmp.crossover_hz <= f[-1]
        self.crossover.update(location=cmp.crossover_hz if shown else float(f[0]), visible=shown)
        self._render_table(cmp, k, m, n)

    def _render_table(self, cmp, k, m, n) -> None:
        def per_decade(slope: float, digits: int) -> str:  # '−120.2 dB/decade', with a real minus sign
            return f"{slope:.{digits}f} dB/decade".replace("-", MINUS)

        v, h = cmp.viscous, cmp.hysteretic
        c_used = float(v.stack.dampings[0])

        def row(label, a, b):
            return f"<tr><td>{label}</td><td class='num'>{a}</td><td class='num'>{b}</td></tr>"

        lo, hi = cmp.slope_band_hz
        rows = "".join([
            row("element", f"K = {num(k, 4)} N/m, C = {num(c_used)} N·s/m", f"K = {num(k, 4)} N/m, η = {num(cmp.loss_factor)}"),
            row("main peak", f"{db(v.peak_db, 2)} at {fmt_hz(v.peak_hz)}", f"{db(h.peak_db, 2)} at {fmt_hz(h.peak_hz)}"),
            row(f"roll-off measured {fmt_hz(lo)}–{fmt_hz(hi)}", per_decade(v.slope_db_per_decade, 1),
                per_decade(h.slope_db_per_decade, 1)),
            row("asymptotic roll-off", f"{per_decade(v.asymptotic_slope_db_per_decade, 0)} (−20n)",
                f"{per_decade(h.asymptotic_slope_db_per_decade, 0)} (−40n)"),
            row("at the end of the axis", db(v.magnitude_db[-1]), db(h.magnitude_db[-1])),
        ])
        per_stage = "" if self._uniform else " (per-stage design: uniform stages of its mean plate mass)"
        xo = fmt_hz(cmp.crossover_hz) if math.isfinite(cmp.crossover_hz) else "—"
        self.table.object = (
            f"<div class='ftt' data-viscous-slope='{v.slope_db_per_decade:.4f}' data-hysteretic-slope='{h.slope_db_per_decade:.4f}' "
            f"data-viscous-peak-db='{v.peak_db:.4f}' data-hysteretic-peak-db='{h.peak_db:.4f}'>"
            f"<table><tr><th>n = {n}, M = {m:.4g} kg per plate{per_stage}</th><th class='num' style='color:{VISCOUS_COLOR}'>viscous</th>"
            f"<th class='num' style='color:{HYSTERETIC_COLOR}'>hysteretic</th></tr>{rows}</table>"
            f"<div class='note' style='margin-top:4px'>η = Cω₁/K gives the fundamental the same damping in both models, so the "
            f"peaks nearly agree; above the crossover K/(2πC) = {html.escape(xo)} (dotted line) the dashpot's force exceeds "
            "the spring's and the viscous model rolls off at only −20n dB/decade: it predicts far less isolation at high "
            "frequency than a hysteretic rubber would.</div></div>"
        )

    def panel(self) -> pn.Column:
        return pn.Column(self.plot_pane, self.table, sizing_mode="stretch_width", css_classes=["tab-damping"])


register_tab(Tab("damping", "Hysteretic vs viscous", order=40, layout=lambda views, session: views["damping"].panel()))
