"""The whole instrument: a chain builder, the z feedback loop and the budget with the loop on or off.

Left: a preset (the paper's stack by default, or a literature chain), the chain from the floor
up (select an item to edit its parameters, with units; add, remove, move up or down), the loop.
Right: the verdict in pm rms with its band (gap noise with the feedback off and on, false
topography), the cumulative rms and the spectra with the range above the lumped model's
validity limit shaded, the loop's Bode plot with S and T and its margins, and the static check.
The floor, head and target are the budget tab's.

Every edit is submitted to :class:`stm_vis_app.instrument_inputs.InstrumentInputs`, which
builds the chain (or the loop) before accepting it: a refused edit shows a message and keeps
the last good design. Figures are built once; ``draw`` replaces data only. Labels from a
design are shown through ``html.escape``.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import panel as pn
from bokeh.core.properties import value
from bokeh.models import ColumnDataSource, HoverTool, Label, LegendItem, Range1d, Span
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app import a11y, wording
from stm_vis_app.bindings import Binding, close_all, entry_binding, field_binding, number_entry, refused_field
from stm_vis_app.coerce import InputError, entry_text, round_sig
from stm_vis_app.floor_inputs import FloorInputs, floor_of
from stm_vis_app.instrument_inputs import (
    MAX_PAGE_ITEMS,
    PRESETS,
    SCAN_POINTS,
    InstrumentInputs,
    chain_of,
    item_title,
    loop_of,
    numeric_fields,
    paper_chain_json,
    path_label,
    preset_changes,
    scan_value,
    set_path,
    value_at,
)
from stm_vis_app.safety import safe
from stm_vis_app.views.budget import CSS, cards_html, esc, fmt_hz, fmt_len, label
from stm_vis_app.views.legends import PlotKey
from stm_vis_app.views.messages import MessagePane
from stm_vis_app.views.registry import Tab, View, register_tab, register_view

OFF_COLOR, ON_COLOR, TOPO_COLOR, TARGET_COLOR = "#c2185b", "#1f3b73", "#2e7d32", "#c62828"
L_COLOR, S_COLOR, T_COLOR = "#1f3b73", "#c2185b", "#2e7d32"
SHADE_COLOR = "#9e9e9e"
#: The statics table in a narrow column (a phone, or beside the inputs at 1024 px: ~340 px):
#: tighter cells and headers that wrap, so that the last column stays in sight (the numbers
#: carry no unit, their header does, and never wrap).
STATICS_CSS = """
.statics { container-type: inline-size; }
@container (max-width: 520px) { .statics th, .statics td { padding: 3px 4px; } .statics th, .statics th.num { white-space: normal; } }
@container (min-width: 521px) { .statics td.limit { white-space: nowrap; } }
"""
LOOP_F = np.geomspace(1.0, 1e5, 600)  # [Hz] the loop's Bode grid
#: Fields of an item shown for editing, at most this many (the rest stay as they are).
MAX_EDIT_FIELDS = 14

#: What "add" puts into the chain (each is then edited in place).
TEMPLATES = {
    "pneumatic legs (f_n, Q)": lambda: vc.PneumaticIsolator(1.5, 10.0, label="air legs"),
    "viton ring (Oliva 1992)": lambda: vc.SpringDamper.viton_oliva1992(),
    "elastomer pad (geometry)": lambda: vc.ElastomerPad(5e6, thickness_m=0.003, length_m=0.01, count=3, label="pad"),
    "springs + eddy-current damper": lambda: vc.eddy_current_suspension(
        vc.CoilSpring(1e-3, 10e-3, 40, count=4), vc.EddyCurrentDamper(0.5, 1.2e-4, 3e-3, geometry_factor=0.5, count=4)),
    "rigid mass": lambda: vc.RigidMass(0.1, label="mass"),
    "plate (material, size)": lambda: vc.Plate("stainless_304", 0.005, 0.05, label="plate"),
    "granite block": lambda: vc.Plate("granite_black", 0.1, 0.6, 0.45, label="granite table"),
}


# --------------------------------------------------------------------------------------------
# The inputs
# --------------------------------------------------------------------------------------------

@register_view
class InstrumentInputsView(View):
    """Preset, chain builder and loop inputs, mirrored from InstrumentInputs."""

    name = "instrument-inputs"
    tab = "instrument"
    stage = 0
    order = 30
    reads = ("instrument",)

    @staticmethod
    def inputs(s):
        return tuple(sorted(s.instrument.values().items()))

    def __init__(self, session):
        super().__init__(session)
        s = self.part = self.state.instrument
        w = pn.widgets
        box = dict(sizing_mode="stretch_width", margin=(2, 8))
        self.preset = w.Select(label="start from", options=list(PRESETS), value=s.preset, css_classes=["ctl-instrument-preset"],
                               **box)
        self.items = w.Select(label="chain, floor first", options={}, size=9, css_classes=["ctl-chain-items"], **box)
        self.up = w.Button(label="▲ up", css_classes=["btn-chain-up"], width=60, margin=(2, 4))
        self.down = w.Button(label="▼ down", css_classes=["btn-chain-down"], width=70, margin=(2, 4))
        self.remove = w.Button(label="remove", css_classes=["btn-chain-remove"], color="danger", width=80, margin=(2, 4),
                               stylesheets=[a11y.DANGER_BUTTON_CSS])
        self.kind = w.Select(options=list(TEMPLATES), value=next(iter(TEMPLATES)), css_classes=["ctl-chain-kind"], width=200,
                             margin=(2, 4), **a11y.hidden_label("kind of element to add"))
        self.add = w.Button(label="add above", css_classes=["btn-chain-add"], color="primary", width=90, margin=(2, 4))
        self.editor = pn.Column(sizing_mode="stretch_width", css_classes=["chain-item-editor"])
        self.scan_field = w.Select(label="search one parameter of this item, the rest held fixed", options={},
                                   css_classes=["ctl-scan-field"], **box)
        self.scan_span = number_entry(s.scan_span, label="span: value ÷/× [-]", css_classes=["ctl-scan-span"], **box)
        self.scan_btn = w.Button(label="search", css_classes=["btn-scan"], color="primary", **box)
        self.message = MessagePane("msg-instrument", "danger", margin=(2, 8))
        self.loop_on = w.Checkbox(label="z feedback on", value=s.loop_on, css_classes=["ctl-loop-on"], **box)
        self.controller = w.RadioButtonGroup(options=["integrator", "PI"], value=s.controller, css_classes=["ctl-loop-controller"],
                                             color="primary", variant="outline", **box)
        num = [("crossover_hz", "crossover [Hz]"), ("zero_hz", "PI zero [Hz]"), ("piezo_hz", "piezo z resonance [Hz]"),
               ("piezo_q", "piezo Q"), ("preamp_hz", "preamp bandwidth [Hz]"), ("delay_us", "loop delay [µs]")]
        self.loop_inputs = {k: number_entry(getattr(s, k), label=lab, css_classes=[f"ctl-loop-{k.replace('_', '-')}"], **box)
                            for k, lab in num}
        self.bindings = [field_binding(self.loop_on, s, "loop_on"), field_binding(self.controller, s, "controller")]
        self.bindings += [entry_binding(wd, s, k) for k, wd in self.loop_inputs.items()]
        self.bindings.append(entry_binding(self.scan_span, s, "scan_span"))
        self.scan_btn.on_click(safe(s, lambda e: self._scan(), "starting the search"))
        self.field_widgets: list = []
        self.field_bindings: list[Binding] = []
        self._editor_key: tuple | None = None
        self.preset.param.watch(safe(s, self._on_preset, "loading the preset"), "value")
        self.items.param.watch(safe(s, lambda e: self._build_editor(), "showing the item"), "value")
        self.up.on_click(safe(s, lambda e: self._move(-1), "moving the item"))
        self.down.on_click(safe(s, lambda e: self._move(+1), "moving the item"))
        self.remove.on_click(safe(s, lambda e: self._remove(), "removing the item"))
        self.add.on_click(safe(s, lambda e: self._add(), "adding an item"))
        self._watcher = s.param.watch(lambda *e: self.message.show(s.error), ["error", "error_count"])
        self._render_items(select=0)

    # -- the chain -------------------------------------------------------------------------
    def _selected(self) -> int:
        v = self.items.value
        return int(v) if isinstance(v, int) else 0

    def _submit_items(self, items: list, select: int) -> bool:
        data = json.loads(self.part.chain_text())
        data["items"] = items
        ok = self.part.submit(chain_json=json.dumps(data))
        self._render_items(select=select if ok else self._selected())
        return ok

    def _render_items(self, select: int) -> None:
        items = self.part.items()
        options = {item_title(i, x): i for i, x in enumerate(items)}
        select = min(max(select, 0), len(items) - 1)
        self.items.param.update(options=options, value=select)
        self._build_editor()

    def _build_editor(self) -> None:
        """The selected item's numbers as text entries, each bound to that number in the chain
        (InstrumentInputs.submit_item_value parses and checks what is typed)."""
        items = self.part.items()
        i = self._selected()
        if not 0 <= i < len(items):
            return
        item = items[i]
        fields = numeric_fields(item)[:MAX_EDIT_FIELDS]
        key = (i, item.get("kind"), tuple(path for path, _ in fields))
        if key == self._editor_key:  # the same item: show its values (a refused edit keeps what was typed)
            for b in self.field_bindings:
                b.sync()
            return
        close_all(self.field_bindings)
        self.field_widgets, self.field_bindings = [], []
        for path, number in fields:
            wd = number_entry(number, label=path_label(path, item), sizing_mode="stretch_width", margin=(1, 8),
                              css_classes=["ctl-chain-field", "ctl-chain-field-" + "-".join(map(str, path))])
            self.field_widgets.append(wd)
            self.field_bindings.append(Binding(
                wd, lambda text, p=path, k=i: self._edit(k, p, text), lambda p=path, k=i: self._value(k, p),
                from_state=entry_text, report=self.part, what="that edit", refused=refused_field(self.part, "chain_json")))
        self._editor_key = key
        self.scan_field.options = {path_label(path, item): json.dumps(list(path)) for path, _ in fields}
        source = str(item.get("source") or "")[:200]
        head = pn.pane.HTML(f"<div class='ftt note'>{esc(item_title(i, item))}{': ' + esc(source) if source else ''}</div>",
                            margin=(2, 8), sizing_mode="stretch_width")
        self.editor.objects = [head, *self.field_widgets]

    def _value(self, i: int, path: tuple):
        """The number at ``path`` of item ``i`` as the state holds it (None once it is gone)."""
        try:
            return value_at(self.part.items()[i], path)
        except (IndexError, KeyError, TypeError):
            return None

    def _edit(self, i: int, path: tuple, text) -> bool:
        ok = self.part.submit_item_value(i, path, text)
        if ok:
            self._render_items(select=i)
        return ok

    def _scan(self) -> None:
        if self.scan_field.value is None:
            self.part.refuse("Choose an item and one of its parameters to search.")
            return
        self.part.submit(scan_position=self._selected(), scan_path=self.scan_field.value)

    def _move(self, step: int) -> None:
        items = self.part.items()
        i = self._selected()
        j = i + step
        if 0 <= j < len(items):
            items[i], items[j] = items[j], items[i]
            self._submit_items(items, j)

    def _remove(self) -> None:
        items = self.part.items()
        i = self._selected()
        if len(items) > 2:
            del items[i]
            self._submit_items(items, max(i - 1, 0))
        else:
            self.part.refuse("The chain needs at least an element and a mass: nothing was removed.")

    def _add(self) -> None:
        items = self.part.items()
        if len(items) >= MAX_PAGE_ITEMS:
            self.part.refuse(f"The chain builder holds at most {MAX_PAGE_ITEMS} items: nothing was added.")
            return
        new = TEMPLATES[self.kind.value]().to_dict()
        i = self._selected()
        items.insert(i + 1, new)
        self._submit_items(items, i + 1)

    def _on_preset(self, event) -> None:
        changes, floor = preset_changes(event.new)
        with self.state.batch():
            ok = self.part.submit(**changes)
            if ok:
                self.state.floor.submit(**floor)
        self._render_items(select=0)

    def draw(self, _inputs) -> None:
        for b in self.bindings:
            b.sync()
        if self.preset.value != self.part.preset:
            self.preset.value = self.part.preset
        titles = [item_title(i, x) for i, x in enumerate(self.part.items())]
        if list(self.items.options) != titles:
            self._render_items(select=self._selected())
        else:
            self._build_editor()  # the same item: its boxes show the state (an undo, a loaded design)
        for k, wd in self.loop_inputs.items():
            wd.disabled = not self.part.loop_on or (k == "zero_hz" and self.part.controller != "PI")

    def panel(self):
        return pn.Column(
            label("Instrument"), self.preset,
            label("Isolation chain (floor first)"), self.items,
            pn.Row(self.up, self.down, self.remove, margin=(0, 4)), pn.Row(self.kind, self.add, margin=(0, 4)),
            self.message.pane, self.editor, self.scan_field, pn.Row(self.scan_span, self.scan_btn, margin=0),
            label("z feedback loop (Park and Quate 1987)"), self.loop_on, self.controller, *self.loop_inputs.values(),
            width=340, css_classes=["instrument-inputs"],
        )

    def close(self) -> None:
        close_all(self.bindings)
        close_all(self.field_bindings)
        self.part.param.unwatch(self._watcher)


# --------------------------------------------------------------------------------------------
# The budget and the loop
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class InstrumentViewInputs:
    chain_json: str
    loop: tuple
    floor: vc.FloorSpectrum
    head_f0_hz: float
    head_q: float
    target_pm: float


@dataclass(frozen=True)
class InstrumentResult:
    inputs: InstrumentViewInputs
    budget: object
    loop_response: object
    note: str


def instrument_inputs(s) -> InstrumentViewInputs:
    i, f = s.instrument, s.floor
    v = i.values()
    loop = tuple(sorted((k, v[k]) for k in ("loop_on", "controller", "crossover_hz", "zero_hz", "piezo_hz", "piezo_q",
                                            "preamp_hz", "delay_us")))
    return InstrumentViewInputs(v["chain_json"] or paper_chain_json(), loop, floor_of(f.values()), f.head_f0_hz, f.head_q,
                                f.target_pm)


@lru_cache(maxsize=32)
def compute_instrument(inp: InstrumentViewInputs) -> InstrumentResult:
    chain = chain_of(inp.chain_json)
    loop = loop_of(dict(inp.loop))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        b = vc.instrument_budget(chain, inp.floor, inp.head_f0_hz, inp.head_q, loop, inp.target_pm * 1e-12)
    note = " ".join(str(w.message) for w in caught if issubclass(w.category, RuntimeWarning))
    resp = loop.response(LOOP_F) if loop is not None else None
    return InstrumentResult(inp, b, resp, note)


def _pm(x) -> np.ndarray:
    a = np.asarray(x, dtype=float) * 1e12
    return np.where(a > 0, a, np.nan)


def _asd(x) -> np.ndarray:
    if x is None:
        return None
    with np.errstate(invalid="ignore"):
        a = np.sqrt(np.asarray(x, dtype=float))
    return np.where(a > 0, a, np.nan)


def _log_range(*arrays, decades: float) -> tuple:
    vals = np.concatenate([a[np.isfinite(a) & (a > 0)] for a in arrays if a is not None])
    if not vals.size:
        return 1e-6, 1.0
    hi = float(vals.max()) * 3.0
    return max(float(vals.min()) / 3.0, hi * 10.0 ** (-decades)), hi


@register_view
class InstrumentView(View):
    """Verdict, cumulative rms and spectra with the validity shading, loop Bode and margins, statics."""

    name = "instrument"
    tab = "instrument"
    stage = 1
    order = 30
    reads = ("instrument", "floor")
    inputs = staticmethod(instrument_inputs)
    compute = staticmethod(compute_instrument)

    def __init__(self, session):
        super().__init__(session)
        self.verdict = pn.pane.HTML("", css_classes=["instrument-verdict"], stylesheets=[CSS], sizing_mode="stretch_width",
                                    margin=(4, 8))
        self.statics = pn.pane.HTML("", css_classes=["instrument-statics"], stylesheets=[CSS, STATICS_CSS],
                                    sizing_mode="stretch_width", margin=(4, 8))
        self._build_figures()
        self.drawn = None

    def _build_figures(self) -> None:
        tools = "pan,wheel_zoom,box_zoom,reset,save"
        common = dict(x_axis_type="log", y_axis_type="log", tools=tools, sizing_mode="stretch_width", toolbar_location="right",
                      min_border_left=70)
        self.x_range = Range1d(0.5, 2e4, name="instrument-x-range")
        self.cum = figure(name="instrument-cumulative-fig", height=300, x_range=self.x_range, y_range=Range1d(1e-3, 1e2),
                          y_axis_label="rms up to f [pm]", **common)
        # titles short enough for a phone's plot (~280 px); the legends say which curve is which
        self.cum.title.text = "Cumulative rms: gap and topography"
        self.cum_src = ColumnDataSource(dict(f=[], off=[], on=[], topo=[]), name="instrument-cum-src")
        r = [self.cum.line("f", "off", source=self.cum_src, line_color=OFF_COLOR, line_width=2.6, legend_label="gap, feedback off"),
             self.cum.line("f", "on", source=self.cum_src, line_color=ON_COLOR, line_width=2.4, legend_label="gap (current), on"),
             self.cum.line("f", "topo", source=self.cum_src, line_color=TOPO_COLOR, line_width=2.0, line_dash="dashed",
                           legend_label="false topography, on")]
        self.cum.add_tools(HoverTool(renderers=r[:1], mode="vline", tooltips=[
            ("f", "@f{0,0.[00]} Hz"), ("off", "@off{0.000} pm"), ("on", "@on{0.000} pm"), ("topography", "@topo{0.000} pm")]))
        self.target_span = Span(location=1.0, dimension="width", line_color=TARGET_COLOR, line_dash="dashed", line_width=1.8)
        self.cum.add_layout(self.target_span)
        self.target_label = Label(x=2e4, y=1.0, text="target 1 pm", text_color=TARGET_COLOR, text_font_size="9pt",
                                  text_align="right", x_offset=-6, y_offset=3, background_fill_color="white",
                                  background_fill_alpha=0.7)
        self.cum.add_layout(self.target_label)
        self.spec = figure(name="instrument-spectra-fig", height=300, x_range=self.x_range, y_range=Range1d(1e-22, 1e-4),
                           x_axis_label="frequency [Hz]", y_axis_label="displacement ASD [m/√Hz]", **common)
        self.spec.title.text = "Spectra: floor → chain top → gap"
        self.spec_src = ColumnDataSource(dict(f=[], floor=[], top=[], off=[], on=[], topo=[]), name="instrument-spectra-src")
        for col, color, lab, dash in (("floor", "#8c6d31", "floor", "solid"), ("top", "#607d8b", "chain top", "solid"),
                                      ("off", OFF_COLOR, "d (feedback off)", "solid"), ("on", ON_COLOR, "S·d (on)", "solid"),
                                      ("topo", TOPO_COLOR, "T·d (on)", "dashed")):
            self.spec.line("f", col, source=self.spec_src, line_color=color, line_width=2.0, line_dash=dash, legend_label=lab)
        # the range above the lowest validity limit, where the lumped chain is not to be trusted: a
        # strip of the plot's data with a legend entry (an open-ended BoxAnnotation is a page element
        # that reached past a phone's edge, and a label inside the frame lay over the curves)
        self.shade_src = ColumnDataSource(dict(x0=[], x1=[]), name="instrument-validity-src")
        self.shade_items = []
        for fig in (self.cum, self.spec):
            strip = fig.vstrip(x0="x0", x1="x1", source=self.shade_src, fill_color=SHADE_COLOR, fill_alpha=0.22,
                               line_color=None, level="underlay", name="validity-band")
            self.shade_items.append(LegendItem(label=value(""), renderers=[strip], visible=False))
            fig.legend[0].items = [*fig.legend[0].items, self.shade_items[-1]]
            fig.toolbar.logo = None
        # the legends below the plots (inside, they covered the curves), or a list under a narrow plot
        self.cum_key = PlotKey(self.cum, "instrument-cumulative-key")
        self.spec_key = PlotKey(self.spec, "instrument-spectra-key")
        self.bode = figure(name="instrument-loop-fig", height=240, x_axis_type="log", x_range=Range1d(LOOP_F[0], LOOP_F[-1]),
                           y_range=Range1d(-80, 60), tools=tools, sizing_mode="stretch_width", toolbar_location="right",
                           min_border_left=70, y_axis_label="[dB]")
        self.bode.title.text = "z feedback loop: |L|, |S| and |T|"
        self.loop_src = ColumnDataSource(dict(f=[], L=[], S=[], T=[], phase=[]), name="instrument-loop-src")
        for col, color, lab in (("L", L_COLOR, "loop gain |L|"), ("S", S_COLOR, "|S| = 1/|1 + L|: gap (current) / d"),
                                ("T", T_COLOR, "|T| = |L/(1 + L)|: image / d")):
            self.bode.line("f", col, source=self.loop_src, line_color=color, line_width=2.2, legend_label=lab)
        self.bode.add_layout(Span(location=0.0, dimension="width", line_color="#9e9e9e", line_width=1))
        self.cross_span = Span(location=1.0, dimension="height", line_color="#57606a", line_dash="dotted", line_width=1.4)
        self.bode.add_layout(self.cross_span)
        self.bode_key = PlotKey(self.bode, "instrument-loop-key")
        self.bode.toolbar.logo = None
        self.phase = figure(name="instrument-phase-fig", height=170, x_axis_type="log", x_range=self.bode.x_range,
                            y_range=Range1d(-360, 0), tools=tools, sizing_mode="stretch_width", toolbar_location="right",
                            min_border_left=70, x_axis_label="frequency [Hz]", y_axis_label="phase of L [°]")
        self.phase.line("f", "phase", source=self.loop_src, line_color=L_COLOR, line_width=2.0)
        self.phase.add_layout(Span(location=-180.0, dimension="width", line_color=TARGET_COLOR, line_dash="dashed", line_width=1.2))
        self.phase.toolbar.logo = None
        self.loop_text = pn.pane.HTML("", css_classes=["instrument-loop-text"], stylesheets=[CSS], sizing_mode="stretch_width",
                                      margin=(2, 8))
        self.loop_box = pn.Column(pn.pane.Bokeh(self.bode, sizing_mode="stretch_width"), self.bode_key.pane(),
                                  pn.pane.Bokeh(self.phase, sizing_mode="stretch_width"), self.loop_text,
                                  css_classes=["plot-instrument-loop"], sizing_mode="stretch_width")
        self.plots = pn.Column(
            pn.Column(pn.pane.Bokeh(self.cum, sizing_mode="stretch_width"), self.cum_key.pane(),
                      css_classes=["plot-instrument-cumulative"], sizing_mode="stretch_width"),
            pn.Column(pn.pane.Bokeh(self.spec, sizing_mode="stretch_width"), self.spec_key.pane(),
                      css_classes=["plot-instrument-spectra"], sizing_mode="stretch_width"),
            sizing_mode="stretch_width")

    def draw(self, r: InstrumentResult) -> None:
        b, inp = r.budget, r.inputs
        self.drawn = b
        f = np.asarray(b.freq_hz)
        self.cum_src.data = dict(f=f, off=_pm(b.cumulative_gap_loop_off_m), on=_pm(b.cumulative_gap_loop_on_m),
                                 topo=_pm(b.cumulative_topography_m))
        spec = dict(f=f, floor=_asd(b.floor_psd), top=_asd(b.top_psd), off=_asd(b.tip_sample_psd),
                    on=_asd(b.gap_psd_loop_on) if b.gap_psd_loop_on is not None else np.full_like(f, np.nan),
                    topo=_asd(b.topography_psd) if b.topography_psd is not None else np.full_like(f, np.nan))
        self.spec_src.data = spec
        if (self.x_range.start, self.x_range.end) != (float(f[0]), float(f[-1])):
            self.x_range.update(start=float(f[0]), end=float(f[-1]))
        lo, hi = _log_range(spec["floor"], spec["top"], spec["off"], spec["on"], decades=16)
        self.spec.y_range.update(start=lo, end=hi)
        t = inp.target_pm
        clo, chi = _log_range(self.cum_src.data["off"], self.cum_src.data["on"], np.array([t]), decades=6)
        self.cum.y_range.update(start=min(clo, t / 3), end=max(chi, t * 3))
        self.target_span.location = t
        self.target_label.update(x=float(f[-1]), y=t, text=f"target {wording.number(t, 6)} pm")
        fv = b.validity_limit_hz
        shown = math.isfinite(fv) and fv < f[-1]
        strip = dict(x0=[max(float(fv), float(f[0]))], x1=[float(f[-1])]) if shown else dict(x0=[], x1=[])
        if dict(self.shade_src.data) != strip:
            self.shade_src.data = strip
        text = f"shaded: lumped model not trusted above {fmt_hz(fv)}" if shown else ""
        for item in self.shade_items:
            if item.visible != shown or item.label != value(text):
                item.update(label=value(text), visible=shown)
        self.cum_key.refresh()
        self.spec_key.refresh()
        self._draw_loop(r)
        self._render_verdict(r)
        self._render_statics(r)

    def _draw_loop(self, r: InstrumentResult) -> None:
        resp, m = r.loop_response, r.budget.loop_margins
        self.loop_box.visible = resp is not None
        if resp is None:
            self.loop_src.data = dict(f=[], L=[], S=[], T=[], phase=[])
            return
        self.loop_src.data = dict(f=resp.freq_hz, L=resp.loop_gain_db, S=resp.sensitivity_db, T=resp.complementary_db,
                                  phase=resp.loop_phase_deg)
        ph = resp.loop_phase_deg
        self.phase.y_range.update(start=float(max(np.min(ph), -1440)) - 20, end=float(min(np.max(ph), 90)) + 20)
        self.cross_span.location = m.crossover_hz
        gain_margin = (f"{wording.number(m.gain_margin_db)} dB" if math.isfinite(m.gain_margin_db)
                       else "∞ (the phase never crosses −180°)")
        self.loop_text.object = (
            f"<div class='ftt' data-crossover-hz='{m.crossover_hz:.6g}' data-phase-margin='{m.phase_margin_deg:.4g}'>"
            f"Crossover <b>{fmt_hz(m.crossover_hz)}</b>, phase margin <b>{wording.number(m.phase_margin_deg)}°</b>, gain margin "
            f"<b>{gain_margin}</b>{' at ' + fmt_hz(m.gain_margin_hz) if math.isfinite(m.gain_margin_hz) else ''}, "
            f"peak |S| {wording.number(m.peak_sensitivity)} at {fmt_hz(m.peak_sensitivity_hz)}, −3 dB bandwidth of T "
            f"{fmt_hz(m.bandwidth_hz)}. Stable by the Nyquist count (docs/MODEL.md).</div>")

    def _render_verdict(self, r: InstrumentResult) -> None:
        b, inp = r.budget, r.inputs
        band = b.band_text
        on = b.loop_margins is not None
        ok = b.passes_loop_on if on else b.passes_loop_off
        word, cls = ("PASSES", "pass") if ok else ("FAILS", "fail")
        cards = [(f"gap, feedback off ({band})", f"{wording.number(b.gap_rms_loop_off_m * 1e12)} pm rms")]
        if on:
            cards += [(f"gap (current), feedback on ({band})", f"{wording.number(b.gap_rms_loop_on_m * 1e12)} pm rms"),
                      (f"false topography ({band})", f"{wording.number(b.topography_rms_m * 1e12)} pm rms")]
        cards += [("target", f"{wording.number(inp.target_pm, 6)} pm"),
                  (f"floor rms, {wording.number(b.rms_band_hz[0], 6)}–{wording.number(b.rms_band_hz[1], 6)} Hz", fmt_len(b.floor_rms_m)),
                  (f"chain-top rms, {wording.number(b.rms_band_hz[0], 6)}–{wording.number(b.rms_band_hz[1], 6)} Hz", fmt_len(b.top_rms_m))]
        card_html = cards_html(cards)
        fv = b.validity_limit_hz
        validity = (f"Lumped model trusted below <b>{fmt_hz(fv)}</b> ({esc(b.validity_limit_what)}): "
                    f"{b.untrusted_share_loop_off:.1%} of the feedback-off gap rms² comes from above it (shaded)."
                    if math.isfinite(fv) else "No element or mass states a validity limit.")
        warn = f"<div class='note'>⚠ {esc(r.note)}</div>" if r.note else ""
        chain = chain_of(inp.chain_json)
        loop_note = ("With the feedback on, the current sees S·d and the image shows T·d of the tip–sample motion d. "
                     if on else "Feedback off: the gap moves with the tip–sample motion d. ")
        self.verdict.object = (
            f"<div class='ftt' data-passes='{str(bool(ok)).lower()}' data-gap-off-pm='{b.gap_rms_loop_off_m * 1e12:.6g}' "
            f"data-gap-on-pm='{b.gap_rms_loop_on_m * 1e12:.6g}' data-topography-pm='{b.topography_rms_m * 1e12:.6g}' "
            f"data-validity-hz='{fv:.6g}' data-nodes='{chain.n}'>"
            f"<div class='verdict'><div class='big {cls}'>{word}</div><div class='cards'>{card_html}</div></div>"
            f"<div class='note' style='margin-top:6px'>Floor <b>{esc(b.floor_label)}</b>; head f0 = {fmt_hz(b.head_f0_hz)}, "
            f"Q = {wording.number(b.head_q, 6)}; chain: {chain.n} masses, {chain.total_mass_kg:.4g} kg. {loop_note}{validity}</div>{warn}</div>")

    def _render_statics(self, r: InstrumentResult) -> None:
        st = r.budget.statics
        # each limit's source once, numbered, under the table (six viton rings share one: in a column
        # of its own it was repeated on every row, and on a phone it made each row ten lines tall)
        sources: dict[str, int] = {}
        for s in st.elements:
            if s.limit_source:
                sources.setdefault(s.limit_source[:160], len(sources) + 1)

        def ref(s) -> str:
            return f"&nbsp;<span class='note'>[{sources[s.limit_source[:160]]}]</span>" if s.limit_source else ""

        rows = "".join(
            f"<tr><td>{esc(s.label)}</td><td class='num'>{wording.number(s.load_n)}</td><td class='num'>{wording.number(s.deflection_m * 1e6)}</td>"
            f"<td class='limit'>{esc(s.limit)}{ref(s)}</td><td class='num {'pass' if s.within_limit else 'fail'}'>"
            f"{'—' if not math.isfinite(s.utilisation) else f'{s.utilisation:.0%}'}</td></tr>" for s in st.elements)
        notes = "".join(f"<div class='note'>[{i}] {esc(text)}</div>" for text, i in sources.items())
        self.statics.object = (
            f"<div class='ftt statics' data-statics-ok='{str(st.ok).lower()}'><table><tr><th>element</th><th class='num'>load [N]</th>"
            "<th class='num'>deflection [µm]</th><th>limit</th><th class='num'>use</th></tr>"
            f"{rows}</table>{notes}<div class='note'>Height {st.total_height_loaded_m * 1e3:.1f} mm loaded "
            f"({st.total_height_free_m * 1e3:.1f} mm free).</div></div>")

    def panel(self):
        return pn.Column(self.verdict, self.plots, self.loop_box, self.statics, sizing_mode="stretch_width",
                         css_classes=["instrument-results"])


# --------------------------------------------------------------------------------------------
# Searching one item of the chain
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ScanResult:
    values: np.ndarray
    margin_db: np.ndarray
    current: float
    best: int | None
    what: str
    requirement: str
    note: str
    axis: str = ""  # the searched parameter with its unit: the plot's x axis


def scan_inputs(s):
    v = s.instrument.values()
    base = instrument_inputs(s)
    return (base, v["scan_position"], v["scan_path"], v["scan_span"])


@lru_cache(maxsize=16)
def compute_scan(inp) -> ScanResult | None:
    base, position, path_json, span = inp
    if position < 0:
        return None
    items = json.loads(base.chain_json)["items"]
    try:
        current = scan_value(items, position, path_json)
    except InputError:
        return ScanResult(np.array([]), np.array([]), math.nan, None, "", "",
                          "The searched parameter is no longer in the chain (it was moved or removed): choose it again.")
    path = tuple(json.loads(path_json))
    values = np.geomspace(current / span, current * span, SCAN_POINTS)
    candidates, kept = [], []
    for x in values:
        try:
            candidates.append(vc.chain.item_from_dict(set_path(items[position], path, float(x))))
            kept.append(float(x))
        except vc.StackValueError:
            continue  # outside what the element accepts (e.g. a pad taller than wide): not tried
    if not candidates:
        return ScanResult(np.array([]), np.array([]), current, None, "", "", "No value in that span makes a valid element.")
    chain = chain_of(base.chain_json)
    # the item's index among the chain's items: the JSON's items are the chain's, in order
    req = vc.design_space.GapNoiseRequirement(base.floor, base.head_f0_hz, base.head_q, base.target_pm * 1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = vc.search_chain_element(chain, position, candidates, req, loop=loop_of(dict(base.loop)))
    margin = np.asarray(r.margin_db, dtype=float)
    best = int(np.nanargmax(margin)) if np.isfinite(margin).any() else None
    label = path_label(path, items[position])
    what = f"{item_title(position, items[position])}: {label}"
    return ScanResult(np.array(kept), margin, current, best, what, r.requirement, "", label)


@register_view
class InstrumentScanView(View):
    """Margin to the gap target against one parameter of one item, every other item held fixed."""

    name = "instrument-scan"
    tab = "instrument"
    stage = 1
    order = 40
    reads = ("instrument", "floor")
    inputs = staticmethod(scan_inputs)
    compute = staticmethod(compute_scan)

    def __init__(self, session):
        super().__init__(session)
        self.fig = figure(name="instrument-scan-fig", height=220, x_axis_type="log", tools="pan,wheel_zoom,box_zoom,reset,save",
                          sizing_mode="stretch_width", toolbar_location="right", min_border_left=70,
                          y_axis_label="margin to the target [dB]")
        self.fig.title.text = "Margin over the searched value"  # the x axis names the parameter
        self.src = ColumnDataSource(dict(x=[], margin=[]), name="instrument-scan-src")
        self.fig.line("x", "margin", source=self.src, line_color=ON_COLOR, line_width=2.2)
        self.fig.scatter("x", "margin", source=self.src, size=5, color=ON_COLOR)
        self.fig.add_layout(Span(location=0.0, dimension="width", line_color=TARGET_COLOR, line_dash="dashed", line_width=1.4))
        self.now = Span(location=1.0, dimension="height", line_color="#57606a", line_dash="dotted", line_width=1.4)
        self.fig.add_layout(self.now)
        self.fig.toolbar.logo = None
        self.text = pn.pane.HTML("", css_classes=["instrument-scan-text"], stylesheets=[CSS], sizing_mode="stretch_width",
                                 margin=(2, 8))
        self.use_best = pn.widgets.Button(label="use the best value", css_classes=["btn-scan-use-best"], color="primary",
                                          width=180, margin=(2, 8))
        self.use_best.on_click(safe(self.state.instrument, lambda e: self._apply_best(), "using the best value"))
        self.box = pn.Column(pn.pane.Bokeh(self.fig, sizing_mode="stretch_width"), self.text, self.use_best,
                             css_classes=["plot-instrument-scan"], sizing_mode="stretch_width", visible=False)
        self.drawn: ScanResult | None = None

    def draw(self, r: ScanResult | None) -> None:
        self.drawn = r
        self.box.visible = r is not None
        if r is None:
            return
        self.src.data = dict(x=r.values, margin=r.margin_db)
        axis = r.axis or None
        if self.fig.xaxis[0].axis_label != axis:
            self.fig.xaxis[0].axis_label = axis
        if math.isfinite(r.current):
            self.now.location = r.current
        self.use_best.disabled = r.best is None
        if r.note:
            self.text.object = f"<div class='ftt note'>{esc(r.note)}</div>"
            return
        b = r.best
        self.text.object = (
            f"<div class='ftt' data-best='{r.values[b]:.6g}' data-best-margin='{r.margin_db[b]:.4f}'>"
            f"<b>{esc(r.what)}</b>: now {wording.number(r.current, 4)}; the best of {r.values.size} values from "
            f"{wording.number(r.values[0])} to {wording.number(r.values[-1])} is <b>{wording.number(r.values[b], 4)}</b>, "
            f"margin {wording.db(r.margin_db[b])}. "
            f"<span class='note'>Scored as {esc(r.requirement)}.</span></div>")

    def _apply_best(self) -> None:
        r, part = self.drawn, self.state.instrument
        if r is None or r.best is None:
            return
        items = part.items()
        path = tuple(json.loads(part.scan_path))
        # the best point of a geometric grid (16 digits) as its box will show it: 3 significant digits
        items[part.scan_position] = set_path(items[part.scan_position], path, round_sig(float(r.values[r.best])))
        data = json.loads(part.chain_text())
        data["items"] = items
        part.submit(chain_json=json.dumps(data))

    def panel(self):
        return self.box


def instrument_layout(views: dict, session):
    right = pn.Column(views["instrument"].panel(), views["instrument-scan"].panel(), sizing_mode="stretch_width")
    return pn.Row(views["instrument-inputs"].panel(), right, sizing_mode="stretch_width", css_classes=["tab-instrument"])


register_tab(Tab("instrument", "Whole instrument: chain and feedback", order=50, parts=(InstrumentInputs, FloorInputs),
                 layout=instrument_layout))
