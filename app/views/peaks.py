"""Peak-trend view (Fig. 5, Eq. 8): main-peak frequency against K for several C, with power-law fits.

The plot shows the current design (its n and masses) for the C values of Fig. 5. The table
sets the paper's Eq. 8 beside vis_core's value for the paper's own Fig. 5 design, with the
reason where they differ (the PaperCase claims' ``note``), and the current design's fits.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import panel as pn
from bokeh.models import ColumnDataSource, HoverTool, Legend, LegendItem
from bokeh.core.properties import value
from bokeh.plotting import figure

from app import results

MAX_DAMPINGS = 6
COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
ROMAN = ["I", "II", "III", "IV", "V", "VI"]


def trend_for(state):
    """vis_core.PeakTrend of the current design over the trend K axis and C values."""
    k = state.trend_k_grid()
    # peak_trend sets every element's K and C itself: only n, the masses and η matter.
    stack = results.without_stiffness(state.stack).replace(dampings=0.0)
    return results.trend(stack, results.grid_spec(k), tuple(state.trend_dampings[:MAX_DAMPINGS]))


def paper_table() -> pd.DataFrame:
    """Eq. 8 claims of the fig5 case: paper value, ours (paper's design), agreement, reason."""
    rows = []
    for r in results.evaluated_claims("fig5"):
        c = r.claim
        rows.append({
            "quantity": c.quantity,
            "paper (Eq. 8)": "" if c.paper_value is None else f"{c.paper_value:g} {c.unit}".strip(),
            "ours (paper's design)": "" if r.ours is None else f"{r.ours:.4g} {c.unit}".strip(),
            "agrees": {True: "yes", False: "no", None: "—"}[r.agrees],
            "why they differ / note": c.note,
        })
    return pd.DataFrame(rows)


def current_table(trend) -> pd.DataFrame:
    rows = []
    for i, (c, fit) in enumerate(zip(trend.dampings, trend.fits)):
        if fit is None:
            rows.append({"line": ROMAN[i], "C [N·s/m]": f"{c:g}", "a [Hz·(N/m)^-b]": "no peak", "b": "", "R²": "",
                         "M_eq [kg]": "", "peaks": int(np.isfinite(trend.peak_frequencies_hz[i]).sum())})
            continue
        rows.append({
            "line": ROMAN[i],
            "C [N·s/m]": f"{c:g}",
            "a [Hz·(N/m)^-b]": f"{fit.a:.4g}",
            "b": f"{fit.b:.4f}",
            "R²": f"{fit.r_squared:.4f}",
            "M_eq [kg]": f"{fit.equivalent_mass_kg:.3g}",
            "peaks": int(fit.n_points),
        })
    return pd.DataFrame(rows)


class PeaksView:
    def __init__(self, state):
        self.fig = figure(
            name="peaks-fig", css_classes=["plot-peaks-fig"], x_axis_type="log", y_axis_type="log", height=430, sizing_mode="stretch_width",
            x_axis_label="K [N/m]", y_axis_label="main-peak frequency f_M [Hz]",
            title="Main peak vs K (current n, M)",
            tools="pan,wheel_zoom,box_zoom,reset,save", min_border_left=70,
        )
        self.fig.toolbar.logo = None
        self.point_src = [ColumnDataSource(data=dict(k=np.empty(0), f=np.empty(0)), name=f"peaks-pts-{i}") for i in range(MAX_DAMPINGS)]
        self.fit_src = [ColumnDataSource(data=dict(k=np.empty(0), f=np.empty(0)), name=f"peaks-fit-{i}") for i in range(MAX_DAMPINGS)]
        self.points, self.lines, items = [], [], []
        for i in range(MAX_DAMPINGS):
            p = self.fig.scatter("k", "f", source=self.point_src[i], size=6, color=COLORS[i], visible=False)
            line = self.fig.line("k", "f", source=self.fit_src[i], color=COLORS[i], line_width=1.8, visible=False)
            self.points.append(p)
            self.lines.append(line)
            items.append(LegendItem(label=value(""), renderers=[p], visible=False))
        self.legend_items = items
        self.fig.add_layout(Legend(items=items, location="top_left", label_text_font_size="9pt", background_fill_alpha=0.8))
        self.fig.add_tools(HoverTool(renderers=self.points, tooltips=[("K", "@k{0.[000]a} N/m"), ("f_M", "@f{0,0.[00]} Hz")]))
        self.plot_pane = pn.pane.Bokeh(self.fig, css_classes=["plot-peaks"], sizing_mode="stretch_width")
        self.paper_pane = pn.widgets.Tabulator(
            paper_table(), disabled=True, selectable=False, show_index=False, css_classes=["table-peaks"], sizing_mode="stretch_width",
            layout="fit_columns", header_align="left",
            widths={"quantity": 210, "paper (Eq. 8)": 140, "ours (paper's design)": 160, "agrees": 70},
            formatters={"why they differ / note": {"type": "textarea"}},
            configuration={"columnDefaults": {"headerSort": False}},
        )
        self.current_pane = pn.widgets.Tabulator(
            current_table(trend_for(state)), disabled=True, selectable=False, show_index=False, css_classes=["table-peaks-current"],
            sizing_mode="stretch_width", layout="fit_data_stretch", configuration={"columnDefaults": {"headerSort": False}},
        )
        self.drawn = None
        self._key = None

    @staticmethod
    def _key_for(state) -> tuple:
        """What the trend depends on: not K (swept), not C (the trend's own C values)."""
        return (results.without_stiffness(state.stack).replace(dampings=0.0), tuple(state.k_range), tuple(state.trend_dampings))

    def is_current(self, state) -> bool:
        """True when :meth:`update` would draw nothing new for ``state``."""
        return self._key == self._key_for(state)

    def update(self, state) -> None:
        key = self._key_for(state)
        if key == self._key:
            return
        self._key = key
        trend = trend_for(state)
        self.drawn = trend
        kfit = np.logspace(np.log10(trend.stiffness[0]), np.log10(trend.stiffness[-1]), 60)
        for i in range(MAX_DAMPINGS):
            if i < len(trend.dampings):
                f = trend.peak_frequencies_hz[i]
                ok = np.isfinite(f)
                fit = trend.fits[i]
                self.point_src[i].data = dict(k=trend.stiffness[ok], f=f[ok])
                good = fit is not None and np.isfinite(fit.a) and np.isfinite(fit.b)
                self.fit_src[i].data = dict(k=kfit, f=fit.a * kfit ** fit.b) if good else dict(k=np.empty(0), f=np.empty(0))
                self.points[i].visible = self.lines[i].visible = True
                c = trend.dampings[i]
                label = f"{ROMAN[i]}: C = {c:g}: f = {fit.a:.3g}·K^{fit.b:.3f}" if good else f"{ROMAN[i]}: C = {c:g}: no peak"
                self.legend_items[i].update(label=value(label), visible=True)
            else:
                self.point_src[i].data = dict(k=np.empty(0), f=np.empty(0))
                self.fit_src[i].data = dict(k=np.empty(0), f=np.empty(0))
                self.points[i].visible = self.lines[i].visible = False
                self.legend_items[i].visible = False
        self.current_pane.value = current_table(trend)
