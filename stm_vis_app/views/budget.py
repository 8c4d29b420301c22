"""Floor → stack top → gap: the noise budget of the current design on a chosen floor.

Inputs (left): a floor criterion or an uploaded spectrum CSV, the head's f0 and Q, the gap
target; under them a measured tip–sample noise spectrum (stm_vis_app/views/gap_noise.py).
Right: the verdict with margin, displacement spectra (amplitude spectral density √S [m/√Hz])
of the floor, the top plate and the tip–sample gap, with the measured gap noise over them when
a file is loaded and the rms of both over one band (:func:`vis_core.compare_gap_noise`), and
the cumulative rms gap noise [pm] from the lowest frequency up, with the target. Below: the
paper's Fig. 6 question beside the paper's 10× rule.

Figures are built once; ``update`` replaces ColumnDataSource data and a few properties.
Every user-supplied string (file name, header lines, labels) is shown through
``html.escape``: as text, never markup.
"""

from __future__ import annotations

import html
import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import panel as pn
from bokeh.core.properties import value
from bokeh.models import ColumnDataSource, HoverTool, Label, Range1d, Span
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app import a11y, results, wording
from stm_vis_app.bindings import Binding, close_all, entry_binding, field_binding, number_entry, watch_upload
from stm_vis_app.floor_inputs import QUANTITIES, FloorInputs, floor_of
from stm_vis_app.gap_noise_inputs import GapNoiseInputs
from stm_vis_app.safety import safe
from stm_vis_app.views.legends import PlotKey
from stm_vis_app.views.messages import MessagePane
from stm_vis_app.views.registry import Tab, View, register_tab, register_view

FLOOR_COLOR, TOP_COLOR, GAP_COLOR, TARGET_COLOR = "#8c6d31", "#1f3b73", "#c2185b", "#c62828"
MEASURED_COLOR = "#00796b"  # the measured gap noise: a teal none of the predicted curves uses
#: The legend names the measured curve with at most this many characters of the file's label
#: (a longer one would push its column past a phone's canvas; the line under the plot has it all).
LEGEND_LABEL_CHARS = 28
#: The README worked example: 6 viton stages, 0.1 kg plates, 0.5 kg head on the top plate.
WORKED_EXAMPLE_MASSES = [0.1] * 5 + [0.6]
WORKED_EXAMPLE = dict(n=6, mode="per stage", mass=0.1, stiffness=8.12e4, damping=3.5, loss_factor=0.0,
                      masses=WORKED_EXAMPLE_MASSES, stiffnesses=[8.12e4] * 6, dampings=[3.5] * 6, loss_factors=[0.0] * 6)

CSS = """
.ftt { font-family: system-ui, sans-serif; font-size: 13px; color: #24292f; }
.ftt table { border-collapse: collapse; width: 100%; }
.ftt th, .ftt td { text-align: left; padding: 3px 8px; border-bottom: 1px solid #eaeef2; vertical-align: top; }
.ftt th { color: #57606a; font-weight: 600; font-size: 12px; }
.ftt .num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.ftt .num .hint { font-size: 11px; color: #57606a; white-space: normal; font-variant-numeric: normal; }
.ftt .note { color: #57606a; font-size: 11.5px; }
.ftt .pass { color: #1a7f37; font-weight: 700; } .ftt .fail { color: #cf222e; font-weight: 700; }
.verdict { display: flex; gap: 14px; align-items: stretch; flex-wrap: wrap; }
.verdict .big { border-radius: 8px; padding: 8px 16px; font-size: 22px; font-weight: 700; color: #fff; min-width: 120px;
                display: flex; align-items: center; justify-content: center; }
.verdict .big.pass { background: #1a7f37; color: #fff; } .verdict .big.fail { background: #cf222e; color: #fff; }
.verdict .cards { display: flex; gap: 8px; flex-wrap: wrap; }
.verdict .card { border: 1px solid #d0d7de; border-radius: 6px; padding: 4px 10px; background: #fff; min-width: 110px; }
.verdict .lbl { font-size: 11px; color: #57606a; } .verdict .val { font-size: 17px; font-weight: 600; color: #1f3b73; white-space: nowrap; }
@media (max-width: 760px) {  /* a phone: numbers wrap at their spaces rather than run off the screen */
  .ftt th, .ftt td { padding: 3px 4px; } .ftt .num { white-space: normal; }
}
.fileinfo { font-family: ui-monospace, SFMono-Regular, Menlo, monospace; font-size: 11.5px; white-space: pre-wrap;
            background: #f6f8fa; border: 1px solid #d0d7de; border-radius: 6px; padding: 6px 8px; max-height: 160px; overflow: auto; }
"""


def esc(x) -> str:
    return html.escape(str(x), quote=True)


def fmt_len(x_m: float) -> str:
    """A displacement with a readable SI prefix: an undamped stack's gap can reach metres ('2.78 m',
    never '2.78e+03 mm'), and one that rounds up to the next unit is written in it (0.9995 m reads
    '1 m', never '1000 mm')."""
    return wording.displacement(x_m)


def fmt_hz(x: float) -> str:
    """A frequency for a table cell; 0 and ∞ (head requirements) in words (stm_vis_app/wording.py)."""
    if x == 0 or x == math.inf:
        return wording.head_f0_needed(x)
    return wording.hz(x)


def _values(values, unit: str) -> str:
    """One value when every stage has it ('81200 N/m'), else each stage's, base first."""
    values = [float(v) for v in values]
    if all(v == values[0] for v in values):
        return f"{wording.plain(values[0])} {unit}".rstrip()
    return f"{', '.join(wording.plain(v) for v in values)} {unit} (base first)".rstrip()


def design_line(st: vc.Stack) -> str:
    """The design the verdict is about, written as the rest of the page writes numbers
    (81200 N/m, not 8.12e+04 N/m); a per-stage design gives every stage's values that differ."""
    if st.is_uniform:
        return (f"n = {st.n}, total mass {wording.plain(st.total_mass)} kg, K = {wording.plain(st.stiffnesses[0])} N/m, "
                f"C = {wording.plain(st.dampings[0])} N·s/m, η = {wording.plain(st.loss_factors[0])}")
    return (f"n = {st.n} (per stage), masses {_values(st.masses, 'kg')}, K = {_values(st.stiffnesses, 'N/m')}, "
            f"C = {_values(st.dampings, 'N·s/m')}, η = {_values(st.loss_factors, '')}")


def dominant_text(fd: float) -> str:
    """The word on the dotted line of the budget's plots: where most of the gap noise is."""
    return f"most gap noise at {fmt_hz(fd)}" if np.isfinite(fd) and fd > 0 else ""


def cards_html(cards) -> str:
    """Label–value cards of a verdict (the budget's, the instrument's and the report's), escaped."""
    return "".join(f"<div class='card'><div class='lbl'>{esc(k)}</div><div class='val'>{esc(v)}</div></div>"
                   for k, v in cards)


def verdict_cards(r) -> list:
    """The budget verdict's (label, value) cards for a :class:`BudgetResult`: one list for the
    Floor-to-tip tab and the report, so that both show the same numbers."""
    b, need, inp = r.budget, r.need, r.inputs
    unbounded = not math.isnan(undamped_resonance_in_band(inp.stack, inp.floor))
    band = f"{wording.number(b.rms_band_hz[0], 6)}–{wording.number(b.rms_band_hz[1], 6)} Hz"
    return [
        ("gap rms", UNBOUNDED if unbounded else fmt_len(b.gap_rms)), ("target", f"{wording.number(inp.target_pm, 6)} pm"),
        ("margin", "—" if unbounded else wording.db(b.margin_db)),
        (f"floor rms, {band}", fmt_len(b.floor_rms)),
        (f"stack-top rms, {band}", fmt_len(b.top_rms)),
        ("most gap noise at", fmt_hz(b.dominant_frequency_hz)),
        (f"lowest head f0 for {wording.number(inp.target_pm, 6)} pm (Q {wording.number(inp.head_q, 6)})", fmt_hz(need.f0_min_hz)),
    ]


# --------------------------------------------------------------------------------------
# What the view draws (pure, memoised)
# --------------------------------------------------------------------------------------

@lru_cache(maxsize=32)
def budget_for(stack: vc.Stack, floor: vc.FloorSpectrum, f0: float, q: float, target_m: float):
    """(NoiseBudget, warning text or '') for the design on a floor."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        b = vc.noise_budget(stack, floor, head_f0_hz=f0, head_q=q, target_m=target_m)
    note = " ".join(str(w.message) for w in caught if issubclass(w.category, RuntimeWarning))
    return b, note


def undamped_resonance_in_band(stack: vc.Stack, floor: vc.FloorSpectrum) -> float:
    """The lowest natural frequency [Hz] of an undamped stack (every C and η 0) inside the floor
    spectrum's range, or NaN. There |T| is infinite, so the gap rms (the integral of the floor's
    PSD times |T·H|²) is unbounded: the grid's sum is only where the grid happened to fall (253 mm,
    or 2.78 m, for the same design on two grids), and the verdict cannot be 'passes'."""
    if np.any(stack.dampings > 0) or np.any(stack.loss_factors > 0):
        return math.nan
    f = np.asarray(vc.natural_frequencies(stack), dtype=float)
    inside = f[(f >= floor.freq_hz[0]) & (f <= floor.freq_hz[-1])]
    return float(inside.min()) if inside.size else math.nan


def gap_passes(r) -> bool:
    """The budget's verdict; never 'passes' for an unbounded (undamped) gap."""
    return bool(r.budget.passes) and math.isnan(undamped_resonance_in_band(r.inputs.stack, r.inputs.floor))


UNBOUNDED = "unbounded (undamped)"


@lru_cache(maxsize=32)
def head_needed_for(stack: vc.Stack, floor: vc.FloorSpectrum, q: float, target_m: float):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return vc.minimum_head_resonance_for_floor(stack, floor, head_q=q, target_m=target_m)


@lru_cache(maxsize=32)
def fig6_for(q: float, target_m: float):
    return vc.fig6_head_question(head_q=q, target_m=target_m)


@lru_cache(maxsize=32)
def sinusoid_for(stack: vc.Stack, q: float, target_m: float):
    """The Fig. 6 question asked of the current design: 1 µm at 800 Hz, the paper's 8 kHz head."""
    resp = vc.sinusoid_gap_response(stack, 800.0, 1e-6, 8000.0, q)
    req = vc.minimum_head_resonance(stack, 800.0, 1e-6, target_m, q)
    return resp, req


def spectra_data(b) -> dict:
    """Columns of the spectra plot: f [Hz] and amplitude spectral densities √S [m/√Hz]."""
    with np.errstate(divide="ignore"):
        cols = {k: np.sqrt(getattr(b, f"{k}_psd")) for k in ("floor", "top", "gap")}
    for k, v in cols.items():
        cols[k] = np.where(v > 0, v, np.nan)  # zero outside the floor's range: not drawn on log axes
    return dict(f=np.asarray(b.freq_hz), **cols)


def cumulative_data(b) -> dict:
    pm = np.asarray(b.cumulative_gap_rms) * 1e12
    return dict(f=np.asarray(b.freq_hz), pm=np.where(pm > 0, pm, np.nan))


def _log_range(*arrays, decades: float) -> tuple:
    vals = np.concatenate([a[np.isfinite(a) & (a > 0)] for a in arrays])
    if not vals.size:
        return 1e-15, 1e-3
    hi = float(vals.max()) * 3.0
    lo = max(float(vals.min()) / 3.0, hi * 10.0 ** (-decades))
    return lo, hi


# --------------------------------------------------------------------------------------
# The view
# --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class BudgetInputs:
    stack: vc.Stack
    floor: vc.FloorSpectrum
    head_f0_hz: float
    head_q: float
    target_pm: float
    target_db: float = -120.0  # the design tab's target: the key strip's 10× rule uses it
    gap_noise: vc.MeasuredGapNoise | None = None  # a measured tip–sample noise spectrum
    gap_band: tuple = (None, None)  # its rms band [Hz]; None = the overlap's end


@dataclass(frozen=True)
class BudgetResult:
    inputs: BudgetInputs
    budget: object
    note: str
    need: object
    fig6: object
    sinusoid: tuple
    gap_noise: vc.GapNoiseComparison | None = None  # the measurement beside the prediction
    gap_noise_note: str = ""  # why the band asked for was not used, or why nothing compares


def budget_inputs(s) -> BudgetInputs:
    f, g = s.floor, s.gapnoise
    return BudgetInputs(s.design.stack, floor_of(f.values()), f.head_f0_hz, f.head_q, f.target_pm, s.view.target_db,
                        g.measurement, (g.band_low_hz, g.band_high_hz))


def compute_budget(inp: BudgetInputs) -> BudgetResult:
    target_m = inp.target_pm * 1e-12
    b, note = budget_for(inp.stack, inp.floor, inp.head_f0_hz, inp.head_q, target_m)
    need = head_needed_for(inp.stack, inp.floor, inp.head_q, target_m)
    cmp, cmp_note = gap_noise_comparison(b, inp.gap_noise, inp.gap_band)
    return BudgetResult(inp, b, note, need, fig6_for(inp.head_q, target_m), sinusoid_for(inp.stack, inp.head_q, target_m),
                        cmp, cmp_note)


def _band_text(lo: float, hi: float) -> str:
    return f"{wording.number(lo, 6)}–{wording.number(hi, 6)} Hz"


def gap_noise_comparison(b, measured, band=(None, None)) -> tuple:
    """(GapNoiseComparison or None, note) of a measured gap spectrum and the budget ``b``.

    ``band`` = (low, high) [Hz], either None for the end of the range both cover. A band outside
    that range (it moves with the floor and the design, so it cannot be refused when typed) is
    replaced by the whole common range, and the note says so."""
    if measured is None:
        return None, ""
    f, fb = measured.freq_hz, b.freq_hz
    lo, hi = max(float(f[0]), float(fb[0])), min(float(f[-1]), float(fb[-1]))
    if not hi > lo:
        return None, (f"The measured spectrum ({_band_text(f[0], f[-1])}) and the budget ({_band_text(fb[0], fb[-1])}) "
                      "share no frequencies: nothing to compare.")
    want = (lo if band[0] is None else float(band[0]), hi if band[1] is None else float(band[1]))
    note = ""
    if not lo <= want[0] < want[1] <= hi:
        note = (f"The rms band {_band_text(*want)} is not inside the range both spectra cover, {_band_text(lo, hi)}: "
                "the rms values are over that whole range.")
        want = (lo, hi)
    return vc.compare_gap_noise(measured, b, band_hz=want), note


def gap_noise_words(cmp: vc.GapNoiseComparison) -> str:
    """The rms of both over the band, in words: 'measured 16.3 pm, predicted 26.4 pm over
    1–2000 Hz: the measurement is 4.2 dB below the floor's share'."""
    band = _band_text(*cmp.band_hz)
    head = f"measured {fmt_len(cmp.measured_rms)}, predicted {fmt_len(cmp.predicted_rms)} over {band}"
    if not (cmp.predicted_rms > 0 and math.isfinite(cmp.ratio_db)):
        return f"{head}: the budget predicts no gap motion there"
    if abs(cmp.ratio_db) < 0.05:
        return f"{head}: the measurement equals the floor's share"
    side = "above" if cmp.ratio_db > 0 else "below"
    return f"{head}: the measurement is {wording.db(abs(cmp.ratio_db)).lstrip('+')} {side} the floor's share"


def measured_data(cmp) -> dict:
    """Columns of the measured curve: f [Hz] and the gap ASD √S [m/√Hz] (zeros not drawn)."""
    if cmp is None:
        return dict(f=[], asd=[])
    asd = np.sqrt(cmp.measured_psd)
    return dict(f=np.asarray(cmp.freq_hz), asd=np.where(asd > 0, asd, np.nan))


def legend_name(label: str) -> str:
    """The measured curve's legend entry: 'measured gap: ' and the file's label, cut short."""
    text = label if len(label) <= LEGEND_LABEL_CHARS else label[:LEGEND_LABEL_CHARS - 1].rstrip() + "…"
    return f"measured gap: {text}"


def _criterion_options() -> dict:
    """Name and level only: with the description too, the closed box cut it off at any width (the
    chosen criterion's description is the note under the box, :func:`criterion_note`)."""
    return {f"{c.name}: {wording.number(c.velocity_rms * 1e6, 6)} µm/s": name for name, c in vc.FLOOR_CRITERIA.items()}


def criterion_note(name: str) -> str:
    c = vc.FLOOR_CRITERIA.get(name)
    return f"<div class='ftt note'>{esc(c.description)}</div>" if c is not None else ""


def label(text: str):
    return pn.pane.HTML(f"<div style='font-weight:600;color:#1f3b73;margin-top:4px'>{html.escape(text)}</div>",
                        margin=(4, 8, 0, 8))


@register_view
class BudgetInputsView(View):
    """The budget tab's inputs (floor, head, target) mirror the FloorInputs part; the file read."""

    name = "budget-inputs"
    tab = "budget"
    stage = 0
    order = 20
    reads = ("floor",)

    @staticmethod
    def inputs(s):
        f = s.floor
        return tuple((k, v) for k, v in f.values().items() if k not in ("file_bytes",))

    def __init__(self, session):
        super().__init__(session)
        s = self.inputs_part = self.state.floor
        w = pn.widgets
        box = dict(sizing_mode="stretch_width", margin=(2, 8))
        self.source = w.RadioButtonGroup(options={"criterion": "criterion", "measured file": "file"}, value=s.floor_source,
                                         css_classes=["ctl-floor-source"], color="primary", variant="outline", **box)
        self.criterion = w.Select(label="floor criterion", options=_criterion_options(), value=s.criterion,
                                  css_classes=["ctl-floor-criterion"], **box)
        self.criterion_note = pn.pane.HTML(criterion_note(s.criterion), css_classes=["floor-criterion-note"], stylesheets=[CSS],
                                           sizing_mode="stretch_width", margin=(0, 8, 2, 8))
        self.upload = w.FileInput(accept=".csv,.txt,text/csv,text/plain", multiple=False, css_classes=["upload-floor-csv"],
                                  **box, **a11y.hidden_label("upload a measured floor spectrum (CSV)"))
        self.quantity = w.Select(label="file: quantity", options=list(QUANTITIES), value=s.file_quantity,
                                 css_classes=["ctl-floor-quantity"], **box)
        self.kind = w.Select(label="file: PSD or 1/3-octave rms",
                             options={"from file": "from file", "PSD": "psd", "one-third-octave rms": "third_octave_rms"},
                             value=s.file_kind, css_classes=["ctl-floor-kind"], **box)
        self.unit = w.TextInput(label="file: unit (blank = from the header)", value=s.file_unit, placeholder="e.g. um/s, g^2/Hz",
                                css_classes=["ctl-floor-unit"], **box)
        self.file_info = pn.pane.HTML("", css_classes=["floor-file-info"], stylesheets=[CSS], **box)
        self.message = MessagePane("msg-floor", "danger", margin=(2, 8))
        self.head_f0 = number_entry(s.head_f0_hz, label="head resonance f0 [Hz]", css_classes=["ctl-head-f0"], **box)
        self.head_q = number_entry(s.head_q, label="head Q", css_classes=["ctl-head-q"], **box)
        self.target = number_entry(s.target_pm, label="gap target [pm rms]", css_classes=["ctl-gap-target"], **box)
        self.example = w.Button(label="README example: 6 viton stages on VC-C", css_classes=["btn-worked-example"],
                                color="default", **box)
        self.bindings = [
            field_binding(self.source, s, "floor_source"),
            Binding(self.criterion, lambda v: s.submit(criterion=v, floor_source="criterion"), lambda: s.criterion, report=s),
            field_binding(self.quantity, s, "file_quantity"), field_binding(self.kind, s, "file_kind"),
            field_binding(self.unit, s, "file_unit"),
            entry_binding(self.head_f0, s, "head_f0_hz"), entry_binding(self.head_q, s, "head_q"),
            entry_binding(self.target, s, "target_pm"),
        ]
        watch_upload(self.upload, safe(s, s.load_file, "reading the floor file"))
        self.example.on_click(safe(s, lambda e: load_worked_example(self.state), "loading the worked example"))
        self._watcher = s.param.watch(lambda *e: self.message.show(s.error), ["error", "error_count"])
        self._render_file_info()

    def draw(self, _inputs) -> None:
        for b in self.bindings:
            b.sync()
        note = criterion_note(self.inputs_part.criterion)
        if self.criterion_note.object != note:
            self.criterion_note.object = note
        self._render_file_info()

    def _render_file_info(self) -> None:
        s = self.inputs_part
        sp = s.floor_file
        if sp is None:
            self.file_info.object = ("<div class='ftt note'>No file read yet. CSV: <code>frequency_Hz, velocity_um/s_rms</code> "
                                     "(or a PSD such as <code>acceleration_g^2/Hz</code>); <code># unit:</code>, "
                                     "<code># quantity:</code>, <code># kind:</code> comment lines also work.</div>")
            return
        lines = [f"file:  {s.file_name}", f"label: {sp.label}", f"read:  {sp.source}",
                 f"rows:  {sp.freq_hz.size}, {wording.number(sp.freq_hz[0], 6)}–{wording.number(sp.freq_hz[-1], 6)} Hz"]
        lines += [f"# {n}" for n in sp.notes[:8]]
        self.file_info.object = "<div class='fileinfo'>" + esc("\n".join(lines)) + "</div>"

    def panel(self):
        return pn.Column(
            self.example,
            label("Floor"), self.source, self.criterion, self.criterion_note,
            pn.pane.HTML("<span style='font-size:12px'>or upload a measured spectrum (CSV):</span>", margin=(4, 8, 0, 8)),
            self.upload, self.quantity, self.kind, self.unit, self.message.pane, self.file_info,
            label("STM head and target"), self.head_f0, self.head_q, self.target,
            width=320, css_classes=["budget-inputs"],
        )

    def close(self) -> None:
        close_all(self.bindings)
        self.inputs_part.param.unwatch(self._watcher)


def load_worked_example(state) -> None:
    """The README's question: 6-stage viton stack, 8 kHz head (Q 10), VC-C floor, 1 pm (one change)."""
    with state.batch():
        state.floor.submit(floor_source="criterion", criterion="VC-C", head_f0_hz=8000.0, head_q=10.0, target_pm=1.0)
        state.design.submit(**WORKED_EXAMPLE)


@register_view
class BudgetView(View):
    """Verdict with margin, displacement spectra, cumulative gap rms and the Fig. 6 question."""

    name = "budget"
    tab = "budget"
    stage = 1
    order = 10
    reads = ("design.stack", "floor", "view.target_db", "gapnoise.measurement", "gapnoise.band_low_hz",
             "gapnoise.band_high_hz")
    inputs = staticmethod(budget_inputs)
    compute = staticmethod(compute_budget)

    def __init__(self, session):
        super().__init__(session)
        self.verdict = pn.pane.HTML("", css_classes=["budget-verdict"], stylesheets=[CSS], sizing_mode="stretch_width",
                                    margin=(4, 8))
        self.fig6 = pn.pane.HTML("", css_classes=["budget-fig6"], stylesheets=[CSS], sizing_mode="stretch_width", margin=(4, 8))
        # under the spectra plot: the rms of the measured and the predicted gap noise (none without a file)
        self.gap_noise = pn.pane.HTML("", css_classes=["budget-gap-noise"], stylesheets=[CSS], sizing_mode="stretch_width",
                                      margin=(0, 8, 4, 8), visible=False)
        self._build_figures()
        self.drawn = None  # the last NoiseBudget drawn

    def _build_figures(self) -> None:
        tools = "pan,wheel_zoom,box_zoom,reset,save"
        common = dict(x_axis_type="log", y_axis_type="log", tools=tools, sizing_mode="stretch_width",
                      toolbar_location="right", min_border_left=70)
        self.x_range = Range1d(0.5, 2e4, name="budget-x-range")
        self.spectra = figure(name="budget-spectra-fig", height=330, x_range=self.x_range, y_range=Range1d(1e-22, 1e-4),
                              y_axis_label="displacement ASD [m/√Hz]", **common)
        # short enough for a phone's plot (the longer "floor → stack top → tip–sample gap" was cut there)
        self.spectra.title.text = "Spectra: floor → stack top → gap"
        self.spectra_src = ColumnDataSource(dict(f=[], floor=[], top=[], gap=[]), name="budget-spectra-src")
        lines = [("floor", FLOOR_COLOR, "floor", 2.2), ("top", TOP_COLOR, "stack top (|T|·floor)", 2.2),
                 ("gap", GAP_COLOR, "gap (|H|·|T|·floor)", 2.6)]
        renderers = [self.spectra.line("f", col, source=self.spectra_src, line_color=color, line_width=width, legend_label=lab)
                     for col, color, lab, width in lines]
        # the measured gap noise: drawn after the predicted curves, hidden (and out of the legend) without a file
        self.measured_src = ColumnDataSource(dict(f=[], asd=[]), name="budget-measured-src")
        self.measured_line = self.spectra.line("f", "asd", source=self.measured_src, line_color=MEASURED_COLOR, line_width=1.6,
                                               legend_label="measured gap", visible=False, name="budget-measured-line")
        self.measured_item = self.spectra.legend[0].items[-1]
        self.measured_item.visible = False
        self._measured_name = "measured gap"
        self.spectra_key = PlotKey(self.spectra, "budget-spectra-key")
        self.spectra.add_tools(HoverTool(renderers=renderers, mode="vline", tooltips=[
            ("f", "@f{0,0.[00]} Hz"), ("floor", "@floor{0.00e0} m/√Hz"), ("top", "@top{0.00e0} m/√Hz"),
            ("gap", "@gap{0.00e0} m/√Hz")]))
        self.cumulative = figure(name="budget-cumulative-fig", height=250, x_range=self.x_range, y_range=Range1d(1e-3, 1e2),
                                 x_axis_label="frequency [Hz]", y_axis_label="gap rms up to f [pm]", **common)
        self.cumulative.title.text = "Cumulative gap rms (lowest f up)"
        self.cum_src = ColumnDataSource(dict(f=[], pm=[]), name="budget-cum-src")
        # one curve, named by the title and the y axis: no legend to cover it
        cum = self.cumulative.line("f", "pm", source=self.cum_src, line_color=GAP_COLOR, line_width=2.6)
        self.target_span = Span(location=1.0, dimension="width", line_color=TARGET_COLOR, line_dash="dashed", line_width=1.8)
        self.cumulative.add_layout(self.target_span)
        self.target_label = Label(x=2e4, y=1.0, text="target 1 pm", text_color=TARGET_COLOR, text_font_size="9pt",
                                  text_align="right", x_offset=-6, y_offset=3)
        self.cumulative.add_layout(self.target_label)
        self.dominant_span = Span(location=1.0, dimension="height", line_color="#57606a", line_dash="dotted", line_width=1.4)
        self.cumulative.add_layout(self.dominant_span)
        self.dominant_spectra_span = Span(location=1.0, dimension="height", line_color="#57606a", line_dash="dotted",
                                          line_width=1.4)
        self.spectra.add_layout(self.dominant_spectra_span)
        # the dotted line's word, along it from the bottom (the same on both plots): at the dominant
        # frequency the curves peak, so the plots' lower edge is where the word covers none of them
        self.dominant_labels = [Label(x=1.0, y=1.0, text="", text_color="#57606a", text_font_size="8pt", angle=math.pi / 2,
                                      text_align="left", text_baseline="bottom", x_offset=-2, y_offset=4,
                                      background_fill_color="white", background_fill_alpha=0.8,
                                      name=f"budget-dominant-label-{i}") for i in range(2)]
        self.spectra.add_layout(self.dominant_labels[0])
        self.cumulative.add_layout(self.dominant_labels[1])
        self.cumulative.add_tools(HoverTool(renderers=[cum], mode="vline",
                                            tooltips=[("f", "@f{0,0.[00]} Hz"), ("gap rms", "@pm{0.000} pm")]))
        for fig in (self.spectra, self.cumulative):
            fig.toolbar.logo = None
            fig.xgrid.minor_grid_line_color = "#f0f0f0"
        self.plots = pn.Column(
            pn.Column(pn.pane.Bokeh(self.spectra, sizing_mode="stretch_width"), self.spectra_key.pane(), self.gap_noise,
                      css_classes=["plot-budget-spectra"], sizing_mode="stretch_width"),
            pn.Column(pn.pane.Bokeh(self.cumulative, sizing_mode="stretch_width"), css_classes=["plot-budget-cumulative"],
                      sizing_mode="stretch_width"),
            sizing_mode="stretch_width")

    def draw(self, r: BudgetResult) -> None:
        b, inp = r.budget, r.inputs
        self.drawn = b
        d = spectra_data(b)
        self.spectra_src.data = d
        cum = cumulative_data(b)
        self.cum_src.data = cum
        f = b.freq_hz
        if (self.x_range.start, self.x_range.end) != (float(f[0]), float(f[-1])):
            self.x_range.update(start=float(f[0]), end=float(f[-1]))
        self._draw_measured(r)
        lo, hi = _log_range(d["floor"], d["top"], d["gap"], np.asarray(self.measured_src.data["asd"], dtype=float),
                            decades=18)
        self.spectra.y_range.update(start=lo, end=hi)
        target_pm = inp.target_pm
        clo, chi = _log_range(cum["pm"], np.array([target_pm]), decades=6)
        self.cumulative.y_range.update(start=min(clo, target_pm / 3), end=max(chi, target_pm * 3))
        self.target_span.location = target_pm
        self.target_label.update(x=float(f[-1]), y=target_pm, text=f"target {wording.number(target_pm, 6)} pm")
        fd = b.dominant_frequency_hz
        self.dominant_span.location = fd
        self.dominant_spectra_span.location = fd
        shown = bool(np.isfinite(fd) and fd > 0)
        for lab, bottom in zip(self.dominant_labels, (self.spectra.y_range.start, self.cumulative.y_range.start)):
            lab.update(x=float(fd) if shown else 1.0, y=float(bottom), text=dominant_text(fd), visible=shown)
        self._render_verdict(r)
        self._render_fig6(r)

    def _draw_measured(self, r: BudgetResult) -> None:
        """The measured gap ASD over the predicted one, and the line of both rms values under the plot."""
        cmp, note = r.gap_noise, r.gap_noise_note
        m = r.inputs.gap_noise
        self.measured_src.data = measured_data(cmp)
        shown = cmp is not None
        name = legend_name(m.label) if m is not None else "measured gap"
        if self._measured_name != name:
            self._measured_name = name
            self.measured_item.label = value(name)
        if self.measured_line.visible != shown:
            self.measured_line.visible = shown
            self.measured_item.visible = shown
        self.spectra_key.refresh()
        if m is None:
            text = ""
        else:
            words = f"{gap_noise_words(cmp)}." if shown else ""
            data = (f" data-measured-pm='{cmp.measured_rms * 1e12:.6g}' data-predicted-pm='{cmp.predicted_rms * 1e12:.6g}' "
                    f"data-band='{cmp.band_hz[0]:.6g},{cmp.band_hz[1]:.6g}'") if shown else ""
            warn = f" <span class='note'>⚠ {esc(note)}</span>" if note else ""
            text = f"<div class='ftt'{data}><b>Measured tip–sample noise</b> ({esc(m.label)}): {esc(words)}{warn}</div>"
        if self.gap_noise.object != text:
            self.gap_noise.object = text
        if self.gap_noise.visible != bool(text):
            self.gap_noise.visible = bool(text)

    def _render_verdict(self, r: BudgetResult) -> None:
        b, note, inp = r.budget, r.note, r.inputs
        floor = inp.floor
        ok = gap_passes(r)
        word = "PASSES" if ok else "FAILS"
        cls = "pass" if ok else "fail"
        st = inp.stack
        design = design_line(st)
        f_inf = undamped_resonance_in_band(st, floor)
        if not math.isnan(f_inf):  # the grid's sum would read as a number
            note = (f"Undamped (C = 0 and η = 0): at the natural frequency {wording.hz(f_inf)}, inside the floor spectrum, "
                    f"the stack's gain is infinite, so the gap rms is unbounded; give the rubber a damping C or a loss "
                    f"factor η. {note}").strip()
        card_html = cards_html(verdict_cards(r))
        warn = f"<div class='note'>⚠ {esc(note)}</div>" if note else ""
        self.verdict.object = (
            f"<div class='ftt' data-passes='{str(ok).lower()}' data-gap-pm='{b.gap_rms * 1e12:.6g}' "
            f"data-margin-db='{b.margin_db:.4f}' data-floor='{esc(floor.label)}'>"
            f"<div class='verdict'><div class='big {cls}'>{word}</div><div class='cards'>{card_html}</div></div>"
            f"<div class='note' style='margin-top:6px'>Floor: <b>{esc(floor.label)}</b>; head f0 = {fmt_hz(inp.head_f0_hz)}, "
            f"Q = {wording.number(inp.head_q, 6)}; design: {esc(design)}.</div>{warn}</div>"
        )

    def _render_fig6(self, r: BudgetResult) -> None:
        inp = r.inputs
        q, target = inp.head_q, inp.target_pm * 1e-12
        a = r.fig6
        resp, req = r.sinusoid
        def row(lab, paper, mine):
            return f"<tr><td>{lab}</td><td class='num'>{paper}</td><td class='num'>{mine}</td></tr>"

        def verdict(gap):
            return f"<span class='{'pass' if gap <= target else 'fail'}'>{fmt_len(gap)}</span>"

        rows = "".join([
            row("stack at 800 Hz", wording.db(a.stack_db_at_perturbation), wording.db(float(resp.stack_db))),
            row("top plate (1 µm floor at 800 Hz)", fmt_len(a.paper_head.top_amplitude_m), fmt_len(float(resp.top_amplitude_m))),
            row("gap with the 10× rule's 8 kHz head", verdict(a.paper_head.gap_amplitude_m), verdict(float(resp.gap_amplitude_m))),
            row(f"lowest head f0 keeping the gap ≤ {wording.number(inp.target_pm, 6)} pm (Q {wording.number(q, 6)})",
                fmt_hz(a.requirement.f0_min_hz), fmt_hz(float(req.f0_min_hz))),
        ])
        self.fig6.object = (
            f"<div class='ftt' data-gap-pm='{a.paper_head.gap_amplitude_m * 1e12:.6g}' data-f0-min-hz='{a.requirement.f0_min_hz:.6g}'>"
            "<table><tr><th>The paper's Fig. 6 question: 1 µm floor sinusoid at 800 Hz</th>"
            "<th class='num'>Fig. 6 stack (paper)</th><th class='num'>current design</th></tr>"
            f"{rows}</table>"
            "<div class='note' style='margin-top:4px'>The paper's 10× rule asks for a head resonance ten times the 800 Hz "
            f"where its stack reaches −120 dB: 8 kHz. "
            f"{esc(wording.fig6_rule_sentence(target_pm=inp.target_pm, head_q=q, f0_min_hz=float(a.requirement.f0_min_hz)))}"
            "</div>"
            f"<div class='note heads' style='margin-top:4px'><b>Two head figures.</b> {esc(self._two_heads(r))}</div></div>"
        )

    @staticmethod
    def _two_heads(r) -> str:
        inp = r.inputs
        keys = results.key_numbers(inp.stack, inp.target_db)
        return wording.two_head_figures(rule_hz=keys.head_resonance_hz, target_db=inp.target_db,
                                        floor_f0_hz=float(r.need.f0_min_hz), floor_label=inp.floor.label,
                                        target_pm=inp.target_pm, head_q=inp.head_q)

    def panel(self):
        return pn.Column(self.verdict, self.plots, self.fig6, sizing_mode="stretch_width")


def budget_layout(views: dict, session):
    inputs = views["budget-inputs"].panel()
    inputs.extend(views["gapnoise-inputs"].panel())  # under the floor, head and target
    return pn.Row(inputs, views["budget"].panel(), sizing_mode="stretch_width", css_classes=["tab-budget"])


register_tab(Tab("budget", "Floor to tip: noise budget", order=10, parts=(FloorInputs, GapNoiseInputs), layout=budget_layout))
