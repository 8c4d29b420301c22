"""Bode view: |X/Y0| [dB] and phase [deg] against log frequency, linked x axes (Figs. 2, 3, 6).

Bokeh figures are created once with a fixed pool of line renderers; an update only
replaces ColumnDataSource data and a few properties (visibility, names, span locations),
so the browser receives arrays, never a new figure.
"""

from __future__ import annotations

import math

import numpy as np
from bokeh.models import (
    ColumnDataSource,
    DataRange1d,
    HoverTool,
    Label,
    Legend,
    LegendItem,
    Range1d,
    Span,
)
from bokeh.core.properties import value
from bokeh.plotting import figure

from app import results
from app.results import Curve

#: Line renderers in the pool: top + 8 compared n + 6 pins + 1 chosen K. The other stages
#: (up to 29) share one multi_line per figure: a renderer costs ~6 ms to build per session.
MAX_LINES = 16

TOP_COLOR = "#1f3b73"
STAGE_COLORS = ["#6baed6", "#74c476", "#fd8d3c", "#9e9ac8", "#969696", "#e377c2", "#bcbd22", "#17becf"]
COMPARE_COLORS = ["#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"]
PIN_COLORS = ["#555555", "#8c8c8c", "#a0522d", "#708090", "#2f4f4f", "#b8860b"]
SELECTED_K_COLOR = "#c2185b"


def curves_for(state) -> list[Curve]:
    """Every curve the Bode view shows for ``state``, top stage of the current design first."""
    stack = state.stack
    f = state.freq_grid()
    spec = results.grid_spec(f)
    shown = state.shown_stages()
    mag, ph = results.stage_curves(stack, spec, tuple(shown))
    top = stack.n - 1
    curves = [Curve(f"stage {top + 1} (top), current design", "top", f, mag[-1], ph[-1])]
    for i, s in enumerate(shown[:-1]):
        curves.append(Curve(f"stage {s + 1}", "stage", f, mag[i], ph[i]))
    if state.compare == "n values":
        for n in state.compare_n:
            if state.mode == "uniform" and n == stack.n:
                continue  # the current design is that curve
            other = results.uniform_stack(n, state.mass, state.stiffness, state.damping, state.loss_factor)
            m, p = results.stage_curves(other, spec, (n - 1,))
            suffix = "" if state.mode == "uniform" else " (uniform M, K, C, η)"
            curves.append(Curve(f"n = {n}{suffix}", "compare", f, m[0], p[0]))
    elif state.compare == "pinned":
        import vis_core as vc

        for pin in state.pinned:
            other = vc.Stack.from_dict(pin["stack"])
            m, p = results.stage_curves(other, spec, (other.n - 1,))
            curves.append(Curve(str(pin["label"]), "pinned", f, m[0], p[0]))
    if state.k_selected is not None:
        other = stack.with_stiffness(state.k_selected)
        m, p = results.stage_curves(other, spec, (other.n - 1,))
        curves.append(Curve(f"K = {state.k_selected:.4g} N/m (chosen on the map)", "selected-k", f, m[0], p[0]))
    return curves


def _style(curve: Curve, index_in_role: int) -> dict:
    if curve.role == "top":
        return dict(line_color=TOP_COLOR, line_width=2.6, line_dash="solid")
    if curve.role == "stage":
        return dict(line_color=STAGE_COLORS[index_in_role % len(STAGE_COLORS)], line_width=1.6, line_dash="solid")
    if curve.role == "compare":
        return dict(line_color=COMPARE_COLORS[index_in_role % len(COMPARE_COLORS)], line_width=1.8, line_dash="solid")
    if curve.role == "pinned":
        return dict(line_color=PIN_COLORS[index_in_role % len(PIN_COLORS)], line_width=1.8, line_dash="dashed")
    return dict(line_color=SELECTED_K_COLOR, line_width=2.0, line_dash="dotdash")


class BodeView:
    """Magnitude above phase; ``update(state)`` redraws the data in place."""

    def __init__(self, state):
        self.sources = [
            ColumnDataSource(data=dict(f=np.empty(0), db=np.empty(0), phase=np.empty(0)), name=f"bode-src-{i}")
            for i in range(MAX_LINES)
        ]
        lo, hi = state.freq_range
        self.x_range = Range1d(lo, hi, name="bode-x-range")
        tools = "pan,xwheel_zoom,box_zoom,reset,save"
        common = dict(
            x_axis_type="log", x_range=self.x_range, tools=tools, sizing_mode="stretch_width",
            toolbar_location="right", min_border_left=70,
        )
        self.mag = figure(name="bode-mag", css_classes=["plot-bode-mag"], height=300, y_axis_label="|X/Y₀| [dB]", **common)
        self.phase = figure(name="bode-phase", css_classes=["plot-bode-phase"], height=170, x_axis_label="frequency [Hz]", y_axis_label="phase [deg]", **common)
        self.mag.title.text = "Transmissibility X/Y₀ (Eq. 7)"
        self.mag.xaxis.axis_label = None
        self.mag_lines, self.phase_lines = [], []
        for src in self.sources:
            self.mag_lines.append(self.mag.line("f", "db", source=src, visible=False, line_width=2))
            self.phase_lines.append(self.phase.line("f", "phase", source=src, visible=False, line_width=2))
        self.mag.y_range = DataRange1d(renderers=self.mag_lines, only_visible=True, range_padding=0.05)
        self.phase.y_range = DataRange1d(renderers=self.phase_lines, only_visible=True, range_padding=0.05)
        tooltips = [("curve", "$name"), ("f", "@f{0,0.[000]} Hz"), ("gain", "@db{0.0} dB"), ("phase", "@phase{0.0}°")]
        self.mag.add_tools(HoverTool(renderers=self.mag_lines, tooltips=tooltips, mode="mouse"))
        self.phase.add_tools(HoverTool(renderers=self.phase_lines, tooltips=tooltips, mode="mouse"))

        self.legend_items = [LegendItem(label=value(""), renderers=[r], visible=False) for r in self.mag_lines]
        self.legend = Legend(items=self.legend_items, location="bottom_left", click_policy="hide",
                             label_text_font_size="9pt", spacing=0, padding=4, background_fill_alpha=0.8)
        self.mag.add_layout(self.legend)

        # Markers: target line, isolation frequency, natural frequencies, main peak.
        self.target_span = Span(location=state.target_db, dimension="width", line_color="#c62828", line_dash="dashed", line_width=1.5)
        self.target_label = Label(x=hi, y=state.target_db, text="", text_font_size="9pt", text_color="#c62828",
                                  x_offset=-4, y_offset=3, text_align="right")  # right end: clear of the legend
        self.iso_span = Span(location=lo, dimension="height", line_color="#2e7d32", line_dash="dashed", line_width=1.5, visible=False)
        self.iso_label = Label(x=lo, y=state.target_db, text="", text_font_size="9pt", text_color="#2e7d32",
                               x_offset=5, y_offset=4, visible=False)  # at the target crossing
        self.phase_iso_span = Span(location=lo, dimension="height", line_color="#2e7d32", line_dash="dashed", line_width=1, visible=False)
        self.mag.add_layout(self.target_span)
        self.mag.add_layout(self.target_label)
        self.mag.add_layout(self.iso_span)
        self.mag.add_layout(self.iso_label)
        self.phase.add_layout(self.phase_iso_span)
        self.natural_src = ColumnDataSource(data=dict(x=np.empty(0)), name="bode-natural-src")
        self.natural = self.mag.vspan(x="x", source=self.natural_src, line_color="#9e9e9e", line_dash="dotted", line_width=1)
        self.peak_src = ColumnDataSource(data=dict(f=np.empty(0), db=np.empty(0)), name="bode-peak-src")
        self.peak = self.mag.scatter("f", "db", source=self.peak_src, marker="inverted_triangle", size=9, color=TOP_COLOR)
        self.mag.add_tools(HoverTool(renderers=[self.natural], tooltips=[("natural frequency", "@x{0,0.[00]} Hz")]))
        self.mag.add_tools(HoverTool(renderers=[self.peak], tooltips=[("main peak", "@f{0,0.[00]} Hz, @db{0.0} dB")]))
        # Other stages: one multi_line per figure, colour and label per line.
        self.stage_src = ColumnDataSource(data=dict(xs=[], db=[], phase=[], label=[], color=[]), name="bode-stages-src")
        self.stage_mag = self.mag.multi_line("xs", "db", source=self.stage_src, line_color="color", line_width=1.6,
                                             legend_field="label")
        self.stage_phase = self.phase.multi_line("xs", "phase", source=self.stage_src, line_color="color", line_width=1.6)
        self.mag.y_range.renderers = [*self.mag_lines, self.stage_mag]
        self.phase.y_range.renderers = [*self.phase_lines, self.stage_phase]
        stage_tips = [("curve", "@label"), ("f", "$x{0,0.[000]} Hz"), ("value", "$y{0.0}")]
        self.mag.add_tools(HoverTool(renderers=[self.stage_mag], tooltips=stage_tips))
        self.phase.add_tools(HoverTool(renderers=[self.stage_phase], tooltips=stage_tips))
        for fig in (self.mag, self.phase):
            fig.toolbar.logo = None
            fig.xgrid.minor_grid_line_color = "#eeeeee"
        self.drawn_curves: list[Curve] = []

    def update(self, state) -> None:
        """Replace the curves' data and the markers for the current state (data only)."""
        all_curves = curves_for(state)
        self.drawn_curves = all_curves
        stages = [c for c in all_curves if c.role == "stage"]
        curves = [c for c in all_curves if c.role != "stage"][:MAX_LINES]
        self.stage_src.data = dict(
            xs=[c.freq_hz for c in stages], db=[c.magnitude_db for c in stages], phase=[c.phase_deg for c in stages],
            label=[c.label for c in stages], color=[STAGE_COLORS[i % len(STAGE_COLORS)] for i in range(len(stages))],
        )
        per_role: dict[str, int] = {}
        for i, (src, ml, pl, item) in enumerate(zip(self.sources, self.mag_lines, self.phase_lines, self.legend_items)):
            if i < len(curves):
                c = curves[i]
                k = per_role.get(c.role, 0)
                per_role[c.role] = k + 1
                src.data = dict(f=c.freq_hz, db=c.magnitude_db, phase=c.phase_deg)
                style = _style(c, k)
                for r in (ml, pl):
                    r.glyph.update(**style)
                    r.name = c.label
                    r.visible = True
                item.update(label=value(c.label), visible=True)
            elif ml.visible or len(src.data["f"]):
                src.data = dict(f=np.empty(0), db=np.empty(0), phase=np.empty(0))
                ml.visible = pl.visible = False
                item.visible = False
        lo, hi = state.freq_range
        if (self.x_range.start, self.x_range.end) != (lo, hi):
            self.x_range.update(start=lo, end=hi)
        self._update_markers(state, lo, hi)

    def _update_markers(self, state, lo, hi) -> None:
        keys = results.key_numbers(state.stack, state.target_db)
        self.target_span.location = state.target_db
        self.target_label.update(x=hi, y=state.target_db, text=f"target {state.target_db:g} dB")
        iso = keys.isolation_hz
        shown = math.isfinite(iso) and lo <= iso <= hi
        for span in (self.iso_span, self.phase_iso_span):
            span.update(location=iso if shown else lo, visible=shown)
        self.iso_label.update(x=iso if shown else lo, y=state.target_db, text=f"isolation {iso:.4g} Hz" if shown else "",
                              visible=shown)
        nat = keys.natural_frequencies_hz
        self.natural_src.data = dict(x=nat[(nat >= lo) & (nat <= hi)])
        if math.isfinite(keys.main_peak_hz) and lo <= keys.main_peak_hz <= hi:
            self.peak_src.data = dict(f=np.array([keys.main_peak_hz]), db=np.array([keys.main_peak_db]))
        else:
            self.peak_src.data = dict(f=np.empty(0), db=np.empty(0))
