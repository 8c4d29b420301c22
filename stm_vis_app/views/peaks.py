"""Peak-trend view (Fig. 5, Eq. 8): main-peak frequency against K for several C, with power-law fits.

The plot shows the current design (its n and masses) for the C values of Fig. 5, and a table its
fits f = a·K^b. A second table sets the paper's Eq. 8 beside vis_core's value for the paper's own
Fig. 5 design, with the reason where they differ (the PaperCase claims' ``note``); it does not
depend on the design and is built once. Both tables are plain HTML (escaped text).
"""

from __future__ import annotations

import html
from dataclasses import dataclass

import numpy as np
import panel as pn
from bokeh.core.properties import value
from bokeh.models import ColumnDataSource, HoverTool, Legend, LegendItem
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app import results, wording
from stm_vis_app.view_settings import TREND_NK, log_grid
from stm_vis_app.views.legends import legend_below
from stm_vis_app.views.registry import View, register_view

MAX_DAMPINGS = 6
#: The fits' a column: its unit Hz·(N/m)^−b, shown with b as a superscript (head_html).
A_HEADER = "a [Hz·(N/m)^−b]"
COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
ROMAN = ["I", "II", "III", "IV", "V", "VI"]
#: The plot frame's height [px]; the legend goes under it, one row per C (~18 px each at 9 pt):
#: inside the frame it covered the points of the low-K, high-f corner whenever the design moved
#: them there, and beside it would leave a phone's card a ~100 px plot. One column, because the
#: longest entry ("III: C = 100: f = 0.0428·K^0.651", ~220 px) leaves no room for a second on a
#: phone.
FRAME_HEIGHT = 380
LEGEND_ROW_PX = 18

TABLE_CSS = """
.pt { font-family: system-ui, sans-serif; font-size: 12px; width: 100%; border-collapse: collapse; }
.pt th, .pt td { text-align: left; padding: 3px 6px; border-bottom: 1px solid #eaeef2; vertical-align: top; }
.pt th { color: #57606a; font-weight: 600; } .pt th .unit { white-space: nowrap; } .pt .num { text-align: right; font-variant-numeric: tabular-nums; }
@media (max-width: 760px) {  /* a phone: the table fits the screen, headers wrap, numbers do not */
  .pt { font-size: 10.5px; } .pt th, .pt td { padding: 2px 2px; } .pt .num { white-space: nowrap; }
  /* Eq. 8's table: one block per claim, each cell a line named by its column (as columns, the
     notes got a ~100 px column and the table grew 1300 px tall) */
  .pt.peaks-paper, .pt.peaks-paper tbody, .pt.peaks-paper tr, .pt.peaks-paper td { display: block; width: auto; }
  .pt.peaks-paper tr:first-child { display: none; }
  .pt.peaks-paper tr { border-bottom: 1px solid #d0d7de; padding: 3px 0; }
  .pt.peaks-paper td { border: 0; padding: 1px 2px; font-size: 11.5px; }
  .pt.peaks-paper td:empty { display: none; }
  .pt.peaks-paper td::before { content: attr(data-label) ": "; color: #57606a; font-weight: 600; }
  .pt.peaks-paper td:first-child { font-weight: 600; } .pt.peaks-paper td:first-child::before { content: none; }
}
"""


@dataclass(frozen=True)
class TrendInputs:
    stack: vc.Stack  # K = 1 N/m and C = 0: peak_trend sets both itself (only n, masses and η matter)
    k: tuple
    dampings: tuple


def trend_inputs(s) -> TrendInputs:
    stack = results.without_stiffness(s.design.stack).replace(dampings=0.0)
    return TrendInputs(stack, log_grid(*s.view.k_range, TREND_NK), tuple(s.view.trend_dampings[:MAX_DAMPINGS]))


def drag_trend_inputs(inp: TrendInputs) -> TrendInputs:
    """The trend while a slider is dragged: a quarter of its K points (results.coarser)."""
    return TrendInputs(inp.stack, results.coarser(inp.k), inp.dampings)


def trend_of(inp: TrendInputs):
    """vis_core.PeakTrend of the design over the trend's K axis and C values."""
    return results.trend(inp.stack, inp.k, inp.dampings)


def head_html(name: str) -> str:
    """A column's header with its unit on one line: 'a [Hz·(N/m)<sup>−b</sup>]' may break before
    the unit, never inside it (a phone's narrow column broke it after '^-'); the exponent is a
    superscript with a real minus sign."""
    word, bracket, unit = name.partition(" [")
    if not bracket:
        return html.escape(name)
    unit = html.escape(f"[{unit}").replace("^−b", "<sup>−b</sup>")
    return f"{html.escape(word)} <span class='unit'>{unit}</span>"


def html_table(rows: list[dict], css_class: str, num=()) -> str:
    if not rows:
        return ""
    head = "".join(f"<th>{head_html(k)}</th>" for k in rows[0])
    # data-label: the column's name, which a phone shows before each cell (TABLE_CSS)
    body = "".join("<tr>" + "".join(f"<td class='{'num' if k in num else ''}' data-label='{html.escape(k, quote=True)}'>"
                                    f"{html.escape(str(v))}</td>" for k, v in r.items()) + "</tr>" for r in rows)
    return f"<table class='pt {css_class}'><tr>{head}</tr>{body}</table>"


def paper_rows() -> list[dict]:
    """Eq. 8 claims of the fig5 case: paper value, ours (paper's design), agreement, reason."""
    rows = []
    for r in results.evaluated_claims("fig5"):
        c = r.claim
        rows.append({
            "quantity": c.quantity,
            "paper (Eq. 8)": "" if c.paper_value is None else f"{wording.number(c.paper_value, 6)} {c.unit}".strip(),
            "ours (paper's design)": "" if r.ours is None else f"{r.ours:.4g} {c.unit}".strip(),
            "agrees": {True: "yes", False: "no", None: "—"}[r.agrees],
            "why they differ / note": c.note,
        })
    return rows


def current_rows(trend) -> list[dict]:
    rows = []
    for i, (c, fit) in enumerate(zip(trend.dampings, trend.fits)):
        if fit is None:
            rows.append({"line": ROMAN[i], "C [N·s/m]": f"{wording.number(c, 6)}", A_HEADER: "no peak", "b": "", "R²": "",
                         "M_eq [kg]": "", "peaks": int(np.isfinite(trend.peak_frequencies_hz[i]).sum())})
            continue
        rows.append({"line": ROMAN[i], "C [N·s/m]": f"{wording.number(c, 6)}", A_HEADER: f"{fit.a:.4g}", "b": f"{fit.b:.4f}",
                     "R²": f"{fit.r_squared:.4f}", "M_eq [kg]": f"{fit.equivalent_mass_kg:.3g}",
                     "peaks": int(fit.n_points)})
    return rows


NUMERIC = (A_HEADER, "b", "R²", "M_eq [kg]", "peaks")


@register_view
class PeaksView(View):
    name = "peaks"
    tab = "design"
    stage = 1
    order = 40
    reads = ("design.stack", "view.k_range", "view.trend_dampings")
    inputs = staticmethod(trend_inputs)
    drag_inputs = staticmethod(drag_trend_inputs)
    compute = staticmethod(trend_of)

    def __init__(self, session):
        super().__init__(session)
        self.fig = figure(
            name="peaks-fig", css_classes=["plot-peaks-fig"], x_axis_type="log", y_axis_type="log",
            height=FRAME_HEIGHT + 3 * LEGEND_ROW_PX + 16,
            sizing_mode="stretch_width", x_axis_label="K [N/m]", y_axis_label="main-peak frequency f_M [Hz]",
            title="Main peak vs K (current n, M)", tools="pan,wheel_zoom,box_zoom,reset,save", min_border_left=70)
        self.fig.toolbar.logo = None
        self.point_src = [ColumnDataSource(data=dict(k=np.empty(0), f=np.empty(0)), name=f"peaks-pts-{i}")
                          for i in range(MAX_DAMPINGS)]
        self.fit_src = [ColumnDataSource(data=dict(k=np.empty(0), f=np.empty(0)), name=f"peaks-fit-{i}")
                        for i in range(MAX_DAMPINGS)]
        self.points, self.lines, items = [], [], []
        for i in range(MAX_DAMPINGS):
            p = self.fig.scatter("k", "f", source=self.point_src[i], size=6, color=COLORS[i], visible=False)
            line = self.fig.line("k", "f", source=self.fit_src[i], color=COLORS[i], line_width=1.8, visible=False)
            self.points.append(p)
            self.lines.append(line)
            items.append(LegendItem(label=value(""), renderers=[p, line], visible=False))  # a dot on its fit line
        self.legend_items = items
        # a list, one damping a row, at the frame's left
        self.legend = legend_below(self.fig, Legend(items=items, name="peaks-legend"), ncols=None, location="top_left",
                                   orientation="vertical", spacing=0, padding=2, margin=4,
                                   label_height=LEGEND_ROW_PX - 2, glyph_height=LEGEND_ROW_PX - 2)
        self.fig.add_tools(HoverTool(renderers=self.points, tooltips=[("K", "@k{0.[000]a} N/m"), ("f_M", "@f{0,0.[00]} Hz")]))
        self.plot_pane = pn.pane.Bokeh(self.fig, css_classes=["plot-peaks"], sizing_mode="stretch_width")
        self.paper_pane = pn.pane.HTML(html_table(paper_rows(), "peaks-paper"), css_classes=["table-peaks"],
                                       stylesheets=[TABLE_CSS], sizing_mode="stretch_width")
        self.current_pane = pn.pane.HTML("", css_classes=["table-peaks-current"], stylesheets=[TABLE_CSS],
                                         sizing_mode="stretch_width")
        self.drawn = None

    def draw(self, trend) -> None:
        self.drawn = trend
        kfit = np.logspace(np.log10(trend.stiffness[0]), np.log10(trend.stiffness[-1]), 60)
        empty = dict(k=np.empty(0), f=np.empty(0))
        for i in range(MAX_DAMPINGS):
            if i < len(trend.dampings):
                f = trend.peak_frequencies_hz[i]
                ok = np.isfinite(f)
                fit = trend.fits[i]
                self.point_src[i].data = dict(k=trend.stiffness[ok], f=f[ok])
                good = fit is not None and np.isfinite(fit.a) and np.isfinite(fit.b)
                self.fit_src[i].data = dict(k=kfit, f=fit.a * kfit ** fit.b) if good else empty
                self.points[i].visible = self.lines[i].visible = True
                c = trend.dampings[i]
                label = f"{ROMAN[i]}: C = {wording.number(c, 6)}: f = {fit.a:.3g}·K^{fit.b:.3f}" if good else f"{ROMAN[i]}: C = {wording.number(c, 6)}: no peak"
                self.legend_items[i].update(label=value(label), visible=True)
            elif self.points[i].visible:
                self.point_src[i].data = empty
                self.fit_src[i].data = empty
                self.points[i].visible = self.lines[i].visible = False
                self.legend_items[i].visible = False
        # the legend's rows come out of the figure's height: the frame keeps FRAME_HEIGHT
        height = FRAME_HEIGHT + len(trend.dampings) * LEGEND_ROW_PX + 16
        if self.fig.height != height:
            self.fig.height = height
        self.current_pane.object = html_table(current_rows(trend), "peaks-current", num=NUMERIC)
