"""Bode view: |X/Y0| [dB] and phase [deg] against log frequency, linked x axes (Figs. 2, 3, 6).

The figures are built once with a fixed pool of line renderers; a redraw replaces only the
columns that changed (``ColumnDataSource.data.update``: a new design on the same grid sends dB
and phase, not the frequencies again), as float32 typed arrays (binary in Bokeh's protocol;
float32 keeps 7 significant digits, 1e-4 dB at −1000 dB, far below a pixel). A vertical
crosshair is shared by both figures, and a read-out under them gives every shown curve's gain
and phase at the pointer's frequency (:data:`READOUT_JS`: in the browser, no server round trip).
The markers (target, isolation frequency, natural frequencies, main peak) and the shading of
the range where the lumped model stops holding (:func:`vis_core.validity.stack_validity`) are
the ``markers`` view's, drawn after the curves in the same message (stage 0, like the key
strip); the uploaded measurement (the measured tab's file) is the ``measurement`` view's.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import numpy as np
from bokeh.core.properties import value
from bokeh.events import MouseMove, Tap
from bokeh.models import (
    ColumnDataSource,
    CrosshairTool,
    CustomJS,
    DataRange1d,
    Div,
    HoverTool,
    Label,
    Legend,
    LegendItem,
    Range1d,
    Span,
)
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app import results, wording
from stm_vis_app.layout import PHONE_MAX_PX
from stm_vis_app.results import Curve
from stm_vis_app.view_settings import bode_grid, shown_stages
from stm_vis_app.views.registry import View, register_view
from vis_core.validity import stack_validity

#: Line renderers in the pool: top + 8 compared n + 6 pins + 1 chosen K. The other stages
#: (up to 29) share one multi_line per figure: a renderer costs ~6 ms to build per session.
MAX_LINES = 16

TOP_COLOR = "#1f3b73"
STAGE_COLORS = ["#6baed6", "#74c476", "#fd8d3c", "#9e9ac8", "#969696", "#e377c2", "#bcbd22", "#17becf"]
COMPARE_COLORS = ["#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"]
#: Pinned designs: each its own colour and dash (two pins never look alike).
PIN_COLORS = ["#6e7781", "#a0522d", "#8250df", "#bf8700", "#1b7c83", "#cf222e"]
PIN_DASHES = ["dashed", "dotdash", "dotted", "dashdot", (8, 3, 2, 3, 2, 3), (2, 2)]
#: Share of the y range needed below the target line for the isolation label (~15 px of a 240 px frame).
LABEL_ROOM = 0.08
#: Most legend entries in one column; more go into further columns (n = 12 with every stage shown).
LEGEND_ROWS = 6
SELECTED_K_COLOR = "#c2185b"
MEASURED_COLOR = "#111111"
#: The range where the lumped model stops holding (plates bend, rubber has standing waves).
INVALID_COLOR = "#9e9e9e"
#: The read-out's first words: with a mouse, pointing; on a touch screen (no hover), a tap.
READOUT_HINT = ("<span class='ro-mouse'>Move the pointer over the plot: every shown curve's gain and phase at that "
                "frequency.</span><span class='ro-touch'>Tap the plot: every shown curve's gain and phase at that "
                "frequency.</span>")

#: The read-out, in the browser: each shown curve interpolated linearly in log f at the pointer's
#: frequency (a binary search per curve: 16 curves of 2000 points cost microseconds), at most
#: once per animation frame. It writes into the Div's own element instead of setting the Div's
#: text, which would send every pointer move to the server. Labels (pin names are user text)
#: are escaped.
READOUT_JS = """
const x = cb_obj.x;
if (!(x > 0) || !isFinite(x)) { return; }
div._stm_x = x;
if (div._stm_frame) { return; }
div._stm_frame = requestAnimationFrame(() => {
  div._stm_frame = null;
  const view = (typeof Bokeh !== 'undefined' && Bokeh.index) ? Bokeh.index.find_one(div) : null;
  if (view == null || view.markup_el == null) { return; }
  const fx = div._stm_x, lx = Math.log10(fx);
  const esc = (t) => String(t).replace(/[&<>"']/g, (c) => ({'&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;'}[c]));
  const at = (fs, ys) => {
    const n = fs ? fs.length : 0;
    if (n < 2 || ys == null || ys.length !== n || fx < fs[0] || fx > fs[n - 1]) { return NaN; }
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (fs[mid] <= fx) { lo = mid; } else { hi = mid; } }
    const a = Math.log10(fs[lo]), b = Math.log10(fs[hi]);
    const t = b > a ? (lx - a) / (b - a) : 0;
    return ys[lo] + t * (ys[hi] - ys[lo]);
  };
  const colour = (c) => typeof c === 'string' ? c : ((c && c.value) || '#000');
  const rows = [];
  const add = (label, color, db, ph) => {
    if (!isFinite(db) && !isFinite(ph)) { return; }
    const g = isFinite(db) ? db.toFixed(2) + ' dB' : '—';
    const p = isFinite(ph) ? ph.toFixed(1) + '°' : '';
    rows.push(`<span class="ro-item" data-label="${esc(label)}" data-db="${db}" data-phase="${ph}">` +
              `<i style="background:${esc(color)}"></i>${esc(label)}: <b>${g}</b>${p ? ', ' + p : ''}</span>`);
  };
  for (let i = 0; i < lines.length; i++) {
    const r = lines[i];
    if (!r.visible) { continue; }
    const d = r.data_source.data;
    add(r.name, colour(r.glyph.line_color), at(d.f, d.db), at(d.f, d.phase));
  }
  if (stages.visible) {
    const d = stage_src.data;
    for (let j = 0; j < (d.label || []).length; j++) {
      add(d.label[j], d.color[j], at(d.xs[j], d.db[j]), at(d.xs[j], d.phase[j]));
    }
  }
  if (measured.visible) {
    const d = measured.data_source.data;
    add(measured.name, colour(measured.glyph.fill_color), at(d.f, d.db), at(d.f, d.phase));
  }
  const f = fx >= 1e3 ? (fx / 1e3).toPrecision(4) + ' kHz' : fx.toPrecision(4) + ' Hz';
  view.markup_el.innerHTML = `<div class="ro" data-f="${fx}"><span class="ro-f">f = ${f}</span>${rows.join('')}</div>`;
});
"""
#: On a phone the plot is ~270 px wide: a legend inside it covers the curves whatever its place.
#: There the legend is this list under the magnitude plot (words wrap; nothing covers the data)
#: and the canvas legend is hidden (:data:`PHONE_LEGEND_JS`); wider screens keep the canvas
#: legend (click an entry to hide its curve) and never show the list.
#: The list's own look (:func:`key_html`), also used by other views' keys (views/budget.py).
KEY_LIST_CSS = """
.bk-key { display: flex; flex-wrap: wrap; gap: 1px 12px; font-size: 12px; line-height: 16px; color: #24292f; }
.bk-key span { white-space: nowrap; }
.bk-key span.long { white-space: normal; }
.bk-key svg { vertical-align: -2px; margin-right: 4px; }
"""
KEY_CSS = f"""
:host {{ display: none !important; }}
@media (max-width: {PHONE_MAX_PX}px) {{ :host {{ display: block !important; }} }}
{KEY_LIST_CSS}"""
#: The canvas legend shown or hidden with the screen's width (the media query of KEY_CSS), in the
#: browser, whenever the plot is laid out again (a phone turned to landscape gets it back).
PHONE_LEGEND_JS = f"""
const phone = window.matchMedia('(max-width: {PHONE_MAX_PX}px)').matches;
if (legend.visible === phone) {{ legend.visible = !phone; }}
"""
#: Bokeh's named dash patterns as SVG stroke-dasharray (bokeh/core/enums.py DashPattern).
SVG_DASHES = {"solid": "", "dashed": "6 4", "dotted": "2 4", "dotdash": "2 4 6 4", "dashdot": "6 4 2 4"}

READOUT_CSS = """
.ro { display: flex; flex-wrap: wrap; gap: 2px 14px; font-size: 12px; line-height: 16px; color: #24292f; }
.ro-f { font-weight: 600; min-width: 92px; }
.ro-item i { display: inline-block; width: 10px; height: 10px; margin-right: 4px; border-radius: 2px; }
.ro-touch { display: none; }
@media (hover: none) { .ro-mouse { display: none; } .ro-touch { display: inline; } }
"""


@dataclass(frozen=True)
class BodeInputs:
    stack: vc.Stack
    grid: tuple
    shown: tuple
    compare: tuple  # ((label, stack), ...) of compared n or pins
    selected_k: float | None


def bode_inputs(s) -> BodeInputs:
    d, v = s.design, s.view
    stack = d.stack
    compare = ()
    if v.compare == "n values":
        suffix = "" if d.mode == "uniform" else " (uniform M, K, C, η)"
        compare = tuple((f"n = {n}{suffix}", "compare", results.uniform_stack(n, d.mass, d.stiffness, d.damping, d.loss_factor))
                        for n in v.compare_n if not (d.mode == "uniform" and n == stack.n))
    elif v.compare == "pinned":
        compare = tuple((str(p["label"]), "pinned", vc.Stack.from_dict(p["stack"])) for p in s.pins.pinned)
    return BodeInputs(stack, bode_grid(v.freq_range), shown_stages(stack.n, v.stages), compare, v.k_selected)


def curves_of(inp: BodeInputs) -> list[Curve]:
    """Every curve the Bode view shows, top stage of the current design first (pure)."""
    f = results.logspace(inp.grid)
    mag, ph = results.stage_curves(inp.stack, inp.grid, inp.shown)
    top = inp.stack.n - 1
    curves = [Curve(f"stage {top + 1} (top), current design", "top", f, mag[-1], ph[-1])]
    for i, s in enumerate(inp.shown[:-1]):
        curves.append(Curve(f"stage {s + 1}", "stage", f, mag[i], ph[i]))
    for label, role, other in inp.compare:
        m, p = results.stage_curves(other, inp.grid, (other.n - 1,))
        curves.append(Curve(label, role, f, m[0], p[0]))
    if inp.selected_k is not None:
        other = inp.stack.with_stiffness(inp.selected_k)
        m, p = results.stage_curves(other, inp.grid, (other.n - 1,))
        curves.append(Curve(f"K = {wording.number(inp.selected_k, 4)} N/m (chosen on the map)", "selected-k", f, m[0], p[0]))
    return curves


def _style(curve: Curve, index_in_role: int) -> dict:
    if curve.role == "top":
        return dict(line_color=TOP_COLOR, line_width=2.6, line_dash="solid")
    if curve.role == "stage":
        return dict(line_color=STAGE_COLORS[index_in_role % len(STAGE_COLORS)], line_width=1.6, line_dash="solid")
    if curve.role == "compare":
        return dict(line_color=COMPARE_COLORS[index_in_role % len(COMPARE_COLORS)], line_width=1.8, line_dash="solid")
    if curve.role == "pinned":
        i = index_in_role % len(PIN_COLORS)
        return dict(line_color=PIN_COLORS[i], line_width=1.8, line_dash=PIN_DASHES[i])
    return dict(line_color=SELECTED_K_COLOR, line_width=2.0, line_dash="dotdash")


def stage_colors(count: int) -> list[str]:
    """One colour per extra stage: the fixed set while it lasts, then a viridis ramp (base = dark,
    upper stages light) so that no two of up to 29 stages share a colour."""
    if count <= len(STAGE_COLORS):
        return STAGE_COLORS[:count]
    from bokeh.palettes import Viridis256, linear_palette

    return list(linear_palette(Viridis256[:230], count))


def sent(a) -> np.ndarray:
    """What goes to the browser: float32 (binary; 7 significant digits)."""
    return np.asarray(a, dtype=np.float32)


EMPTY = np.empty(0, dtype=np.float32)


def _dasharray(dash) -> str:
    if isinstance(dash, str):
        return SVG_DASHES.get(dash, "")
    return " ".join(str(int(x)) for x in dash)


def key_html(entries) -> str:
    """The phone's legend: a swatch drawn like the curve (colour, dash; a dot for points, a
    shaded box for a range) and the label, escaped (pin names are user text)."""
    items = []
    for label, color, dash, kind in entries:
        c = html.escape(str(color), quote=True)
        if kind == "band":
            mark = f'<rect x="2" y="1" width="18" height="10" fill="{c}" fill-opacity="0.35"/>'
        elif kind == "points":
            mark = f'<circle cx="6" cy="6" r="2" fill="{c}"/><circle cx="15" cy="6" r="2" fill="{c}"/>'
        else:
            d = _dasharray(dash)
            mark = (f'<line x1="0" y1="6" x2="22" y2="6" stroke="{c}" stroke-width="2.4"'
                    + (f' stroke-dasharray="{d}"' if d else "") + "/>")
        cls = ' class="long"' if len(label) > 32 else ""
        items.append(f'<span{cls}><svg width="22" height="12" aria-hidden="true">{mark}</svg>{html.escape(label)}</span>')
    return f'<div class="bk-key">{"".join(items)}</div>' if items else ""


@register_view
class BodeView(View):
    """Magnitude above phase; a redraw replaces data in place."""

    name = "bode"
    tab = "design"
    stage = 0
    order = 10
    reads = ("design", "view.freq_range", "view.stages", "view.compare", "view.compare_n", "view.k_selected", "pins")
    inputs = staticmethod(bode_inputs)
    compute = staticmethod(curves_of)

    def __init__(self, session):
        super().__init__(session)
        self.sources = [ColumnDataSource(data=dict(f=EMPTY, db=EMPTY, phase=EMPTY), name=f"bode-src-{i}")
                        for i in range(MAX_LINES)]
        self._sent_grid: list = [None] * MAX_LINES
        lo, hi = self.state.view.freq_range
        self.x_range = Range1d(lo, hi, name="bode-x-range")
        tools = "pan,xwheel_zoom,box_zoom,reset,save"
        common = dict(x_axis_type="log", x_range=self.x_range, tools=tools, sizing_mode="stretch_width",
                      toolbar_location="right", min_border_left=70)
        self.mag = figure(name="bode-mag", css_classes=["plot-bode-mag"], height=300, y_axis_label="|X/Y₀| [dB]", **common)
        self.phase = figure(name="bode-phase", css_classes=["plot-bode-phase"], height=170, x_axis_label="frequency [Hz]",
                            y_axis_label="phase [deg]", **common)
        self.mag.title.text = "Transmissibility X/Y₀ (Eq. 7)"
        self.mag.xaxis.axis_label = None
        self.mag_lines, self.phase_lines = [], []
        for src in self.sources:
            self.mag_lines.append(self.mag.line("f", "db", source=src, visible=False, line_width=2))
            self.phase_lines.append(self.phase.line("f", "phase", source=src, visible=False, line_width=2))
        tooltips = [("curve", "$name"), ("f", "@f{0,0.[000]} Hz"), ("gain", "@db{0.0} dB"), ("phase", "@phase{0.0}°")]
        self.mag.add_tools(HoverTool(renderers=self.mag_lines, tooltips=tooltips, mode="mouse"))
        self.phase.add_tools(HoverTool(renderers=self.phase_lines, tooltips=tooltips, mode="mouse"))
        cross = Span(dimension="height", line_color="#57606a", line_dash="dotted", line_width=1)
        for fig in (self.mag, self.phase):  # one vertical line, drawn on both: the same frequency
            fig.add_tools(CrosshairTool(overlay=cross))

        self.legend_items = [LegendItem(label=value(""), renderers=[r], visible=False) for r in self.mag_lines]
        self.legend = Legend(items=self.legend_items, location="bottom_left", click_policy="hide", name="bode-legend",
                             label_text_font_size="9pt", spacing=0, padding=4, background_fill_alpha=0.8)
        self.mag.add_layout(self.legend)
        self.mag.js_on_change("inner_width", CustomJS(args=dict(legend=self.legend), code=PHONE_LEGEND_JS))
        self.key = Div(text="", name="bode-key", css_classes=["bode-key"], sizing_mode="stretch_width",
                       stylesheets=[KEY_CSS], margin=(0, 8, 4, 8))

        # Markers (drawn by the markers view): target line, isolation frequency, natural frequencies, main peak.
        target = self.state.view.target_db
        self.target_span = Span(location=target, dimension="width", line_color="#c62828", line_dash="dashed", line_width=1.5)
        self.target_label = Label(x=hi, y=target, text="", text_font_size="9pt", text_color="#c62828",
                                  x_offset=-4, y_offset=3, text_align="right", background_fill_color="white",
                                  background_fill_alpha=0.7)
        self.iso_span = Span(location=lo, dimension="height", line_color="#2e7d32", line_dash="dashed", line_width=1.5,
                             visible=False)
        # Below the target line, beside the isolation line: where the top curve is not (it is above
        # the target left of the crossing, below it to the right) and never on the target's label.
        self.iso_label = Label(x=lo, y=target, text="", text_font_size="9pt", text_color="#2e7d32",
                               x_offset=-5, y_offset=-15, text_align="right", visible=False,
                               background_fill_color="white", background_fill_alpha=0.7)
        self.phase_iso_span = Span(location=lo, dimension="height", line_color="#2e7d32", line_dash="dashed", line_width=1,
                                   visible=False)
        for item in (self.target_span, self.target_label, self.iso_span, self.iso_label):
            self.mag.add_layout(item)
        self.phase.add_layout(self.phase_iso_span)
        self.natural_src = ColumnDataSource(data=dict(x=EMPTY), name="bode-natural-src")
        self.natural = self.mag.vspan(x="x", source=self.natural_src, line_color="#9e9e9e", line_dash="dotted", line_width=1)
        self.peak_src = ColumnDataSource(data=dict(f=EMPTY, db=EMPTY), name="bode-peak-src")
        self.peak = self.mag.scatter("f", "db", source=self.peak_src, marker="inverted_triangle", size=9, color=TOP_COLOR)
        self.mag.add_tools(HoverTool(renderers=[self.natural], tooltips=[("natural frequency", "@x{0,0.[00]} Hz")]))
        self.mag.add_tools(HoverTool(renderers=[self.peak], tooltips=[("main peak", "@f{0,0.[00]} Hz, @db{0.0} dB")]))
        # Other stages: one multi_line per figure, colour and label per line.
        self.stage_src = ColumnDataSource(data=dict(xs=[], db=[], phase=[], label=[], color=[]), name="bode-stages-src")
        self.stage_mag = self.mag.multi_line("xs", "db", source=self.stage_src, line_color="color", line_width=1.6,
                                             legend_field="label", legend_name="bode-legend")
        self.stage_phase = self.phase.multi_line("xs", "phase", source=self.stage_src, line_color="color", line_width=1.6)
        # The uploaded measurement (drawn by the measurement view): points, phase when the file has one.
        self.meas_src = ColumnDataSource(data=dict(f=EMPTY, db=EMPTY, phase=EMPTY), name="bode-measured-src")
        meas = dict(source=self.meas_src, size=2.5, color=MEASURED_COLOR, alpha=0.5, visible=False)
        self.meas_mag = self.mag.scatter("f", "db", name="measured", **meas)
        self.meas_phase = self.phase.scatter("f", "phase", name="measured", **meas)
        self.meas_item = LegendItem(label=value(""), renderers=[self.meas_mag], visible=False)
        tips = [("curve", "$name"), ("f", "@f{0,0.[000]} Hz"), ("gain", "@db{0.0} dB"), ("phase", "@phase{0.0}°")]
        self.mag.add_tools(HoverTool(renderers=[self.meas_mag], tooltips=tips))
        # Where the lumped model stops holding (drawn by the markers view): shaded, with a legend entry.
        # A canvas strip under the curves (a BoxAnnotation is a page element, which reaches past a
        # phone's edge when open-ended).
        self.invalid_src = ColumnDataSource(data=dict(x0=[], x1=[]), name="bode-invalid-src")
        self.invalid = [fig.vstrip(x0="x0", x1="x1", source=self.invalid_src, fill_color=INVALID_COLOR, fill_alpha=0.2,
                                   line_color=None, level="underlay") for fig in (self.mag, self.phase)]
        self.invalid_item = LegendItem(label=value(""), renderers=[self.invalid[0]], visible=False)
        self.legend.items = [*self.legend.items, self.meas_item, self.invalid_item]
        self.mag.y_range = DataRange1d(renderers=[*self.mag_lines, self.stage_mag, self.meas_mag], only_visible=True,
                                       range_padding=0.05)
        self.phase.y_range = DataRange1d(renderers=[*self.phase_lines, self.stage_phase, self.meas_phase], only_visible=True,
                                         range_padding=0.05)
        # The read-out of every shown curve at the pointer's frequency, the same from either figure.
        self.readout = Div(text=f"<div class='ro'>{READOUT_HINT}</div>", name="bode-readout", css_classes=["bode-readout"],
                           sizing_mode="stretch_width", stylesheets=[READOUT_CSS], margin=(2, 8, 2, 70))
        move = CustomJS(args=dict(div=self.readout, lines=self.mag_lines, stages=self.stage_mag, stage_src=self.stage_src,
                                  measured=self.meas_mag), code=READOUT_JS)
        for fig in (self.mag, self.phase):
            fig.js_on_event(MouseMove, move)
            fig.js_on_event(Tap, move)  # a touch screen sends no pointer moves
        stage_tips = [("curve", "@label"), ("f", "$x{0,0.[000]} Hz"), ("value", "$y{0.0}")]
        self.mag.add_tools(HoverTool(renderers=[self.stage_mag], tooltips=stage_tips))
        self.phase.add_tools(HoverTool(renderers=[self.stage_phase], tooltips=stage_tips))
        for fig in (self.mag, self.phase):
            fig.toolbar.logo = None
            fig.xgrid.minor_grid_line_color = "#eeeeee"
        self.drawn_curves: list[Curve] = []
        self._stages_sent = None
        self._stage_entries = 0

    def draw(self, all_curves: list[Curve]) -> None:
        self.drawn_curves = all_curves
        stages = [c for c in all_curves if c.role == "stage"]
        curves = [c for c in all_curves if c.role != "stage"][:MAX_LINES]
        if stages or self._stages_sent:
            self.stage_src.data = dict(
                xs=[sent(c.freq_hz) for c in stages], db=[sent(c.magnitude_db) for c in stages],
                phase=[sent(c.phase_deg) for c in stages], label=[c.label for c in stages],
                color=stage_colors(len(stages)))
        self._stages_sent = bool(stages)
        per_role: dict[str, int] = {}
        for i, (src, ml, pl, item) in enumerate(zip(self.sources, self.mag_lines, self.phase_lines, self.legend_items)):
            if i < len(curves):
                c = curves[i]
                k = per_role.get(c.role, 0)
                per_role[c.role] = k + 1
                grid = (float(c.freq_hz[0]), float(c.freq_hz[-1]), c.freq_hz.size)
                if self._sent_grid[i] == grid:  # same frequencies: send only what changed
                    src.data.update(db=sent(c.magnitude_db), phase=sent(c.phase_deg))
                else:
                    src.data = dict(f=sent(c.freq_hz), db=sent(c.magnitude_db), phase=sent(c.phase_deg))
                    self._sent_grid[i] = grid
                style = _style(c, k)
                for r in (ml, pl):
                    if any(getattr(r.glyph, a) != b for a, b in style.items()):
                        r.glyph.update(**style)
                    if r.name != c.label:
                        r.name = c.label
                    if not r.visible:
                        r.visible = True
                if item.label != value(c.label) or not item.visible:
                    item.update(label=value(c.label), visible=True)
            elif ml.visible or self._sent_grid[i] is not None:
                src.data = dict(f=EMPTY, db=EMPTY, phase=EMPTY)
                self._sent_grid[i] = None
                ml.visible = pl.visible = False
                item.visible = False
        self._stage_entries = len(stages)
        self.fit_legend()
        f = curves[0].freq_hz
        lo, hi = float(f[0]), float(f[-1])
        if (self.x_range.start, self.x_range.end) != (lo, hi):
            self.x_range.update(start=lo, end=hi)

    def fit_legend(self) -> None:
        """At most LEGEND_ROWS entries per legend column."""
        entries = sum(1 for item in self.legend_items if item.visible) + self._stage_entries
        entries += self.meas_item.visible + self.invalid_item.visible
        ncols = max(1, -(-entries // LEGEND_ROWS))
        if self.legend.ncols != ncols:
            self.legend.ncols = ncols
        text = key_html(self.key_entries())
        if self.key.text != text:
            self.key.text = text

    def key_entries(self) -> list[tuple[str, str, str, str]]:
        """(label, colour, dash, kind) of every legend entry, in the canvas legend's order; kind is
        "line", "points" (the measurement) or "band" (the invalid range)."""
        out = []
        for item, line in zip(self.legend_items, self.mag_lines):
            if item.visible:
                g = line.glyph
                out.append((item.label.value, g.line_color, g.line_dash, "line"))
        data = self.stage_src.data  # the other stages' entry (legend_field) follows the pool's
        out += [(lab, col, "solid", "line") for lab, col in zip(data.get("label", []), data.get("color", []))]
        if self.meas_item.visible:
            out.append((self.meas_item.label.value, MEASURED_COLOR, "solid", "points"))
        if self.invalid_item.visible:
            out.append((self.invalid_item.label.value, INVALID_COLOR, "solid", "band"))
        return out

    def show_measurement(self, m, file_name: str) -> None:
        """The measured tab's file over the model: magnitude, and phase when the file has one."""
        if m is None:
            if self.meas_mag.visible or self.meas_item.visible:
                self.meas_src.data = dict(f=EMPTY, db=EMPTY, phase=EMPTY)
                self.meas_mag.visible = self.meas_phase.visible = self.meas_item.visible = False
        else:
            phase = m.phase_deg if m.has_phase else np.full(m.freq_hz.size, np.nan)
            self.meas_src.data = dict(f=sent(m.freq_hz), db=sent(20 * np.log10(m.magnitude)), phase=sent(phase))
            label = f"measured: {file_name or m.label}"
            label = label if len(label) <= 48 else label[:47] + "…"
            self.meas_mag.update(visible=True, name=label)
            self.meas_phase.update(visible=bool(m.has_phase), name=label)
            self.meas_item.update(label=value(label), visible=True)
        self.fit_legend()

    def show_validity(self, limit_hz: float, what: str, freq_range: tuple) -> None:
        """Shade f ≥ ``limit_hz`` when it is inside the plot, with a legend entry naming it."""
        lo, hi = freq_range
        shown = math.isfinite(limit_hz) and limit_hz < hi
        strip = dict(x0=[max(limit_hz, lo)], x1=[hi]) if shown else dict(x0=[], x1=[])
        if dict(self.invalid_src.data) != strip:
            self.invalid_src.data = strip
        label = f"model not valid > {wording.hz(limit_hz)}: {what}" if shown else ""
        if self.invalid_item.visible != shown or self.invalid_item.label != value(label):
            self.invalid_item.update(label=value(label), visible=shown)
        self.fit_legend()

    def panel(self):
        import panel as pn

        return pn.Column(pn.pane.Bokeh(self.mag, sizing_mode="stretch_width"),
                         pn.pane.Bokeh(self.key, sizing_mode="stretch_width", css_classes=["bode-key-pane"], margin=0),
                         pn.pane.Bokeh(self.phase, sizing_mode="stretch_width"),
                         pn.pane.Bokeh(self.readout, sizing_mode="stretch_width", css_classes=["bode-readout-pane"]),
                         css_classes=["plot-bode"], sizing_mode="stretch_width")


@dataclass(frozen=True)
class MarkerInputs:
    stack: vc.Stack
    target_db: float
    freq_range: tuple


@register_view
class BodeMarkersView(View):
    """The Bode view's markers: target line, isolation frequency, natural frequencies, main peak."""

    name = "markers"
    tab = "design"
    stage = 0  # with the curves (and the key strip): a marker never points at the previous design's peak
    order = 20
    reads = ("design.stack", "view.target_db", "view.freq_range")

    @staticmethod
    def inputs(s):
        return MarkerInputs(s.design.stack, s.view.target_db, tuple(s.view.freq_range))

    @staticmethod
    def compute(inp: MarkerInputs):
        return inp, results.key_numbers(inp.stack, inp.target_db), stack_validity(inp.stack)

    def draw(self, result) -> None:
        inp, keys, validity = result
        bode = self.session.views["bode"]
        what = {"first bending mode of the plate": "plates bend", "first standing wave in the rubber": "rubber resonates"}
        bode.show_validity(validity.lowest_hz, what.get(validity.lowest.what, validity.lowest.what), inp.freq_range)
        lo, hi = inp.freq_range
        t = inp.target_db
        bode.target_span.location = t
        # Room below the target line for the isolation label? (the y axis fits the curves drawn)
        drawn = [c.magnitude_db for c in bode.drawn_curves if c.magnitude_db.size]
        finite = [d[np.isfinite(d)] for d in drawn]
        finite = [d for d in finite if d.size]
        ymin = min((float(d.min()) for d in finite), default=t - 100)
        ymax = max((float(d.max()) for d in finite), default=0.0)
        room_below = (t - ymin) > LABEL_ROOM * max(ymax - ymin, 1.0)
        # The target's label at the right end; when the isolation label needs the space above the line
        # there, midway (in log f) between the plot's start and the isolation line: clear of the
        # bottom-left legend and of the curves, which are far above the target there.
        iso_now = keys.isolation_hz
        mid = math.sqrt(lo * iso_now) if math.isfinite(iso_now) and lo < iso_now <= hi else math.sqrt(lo * hi)
        bode.target_label.update(x=hi if room_below else mid, y=t, text=f"target {wording.target_label(t)}",
                                 text_align="right" if room_below else "center", x_offset=-4 if room_below else 0)
        iso = keys.isolation_hz
        shown = math.isfinite(iso) and lo <= iso <= hi
        for span in (bode.iso_span, bode.phase_iso_span):
            span.update(location=iso if shown else lo, visible=shown)
        # Left of the line, unless the line is in the plot's first quarter (the label would be cut).
        left_room = shown and math.log10(iso / lo) > 0.25 * math.log10(hi / lo)
        bode.iso_label.update(x=iso if shown else lo, y=t, text=f"isolation {wording.number(iso, 4)} Hz" if shown else "", visible=shown,
                              text_align="right" if left_room else "left", x_offset=-5 if left_room else 5,
                              y_offset=-15 if room_below else 4)
        nat = keys.natural_frequencies_hz
        bode.natural_src.data = dict(x=np.asarray(nat[(nat >= lo) & (nat <= hi)], dtype=float))  # few points: exact
        if math.isfinite(keys.main_peak_hz) and lo <= keys.main_peak_hz <= hi:
            bode.peak_src.data = dict(f=np.array([keys.main_peak_hz]), db=np.array([keys.main_peak_db]))
        else:
            bode.peak_src.data = dict(f=np.empty(0), db=np.empty(0))


@register_view
class BodeMeasurementView(View):
    """The measured tab's uploaded transmissibility on the Bode view, with its file name."""

    name = "measurement"
    tab = "design"
    stage = 1
    order = 25
    reads = ("measured.measurement", "measured.file_name")

    @staticmethod
    def inputs(s):
        return s.measured.measurement, s.measured.file_name

    def draw(self, inputs) -> None:
        m, file_name = inputs
        self.session.views["bode"].show_measurement(m, file_name)
