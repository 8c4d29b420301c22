"""Sidebar controls: the design, the view settings, comparisons. Widgets hold no design.

Every slider is paired with an exact numeric entry. Log quantities (M, K, C, f) use a slider over
log10 of the value whose labels show the value itself. Sliders submit every step (``value``: a
drag is a stream of changes, which the scheduler coalesces); entries on Enter/blur. Entries
are text boxes with no browser-side bounds or keystroke filter on purpose: the state parses,
validates and explains what was typed (a client can send anything anyway). After a refusal a
slider shows the last good value again and an entry keeps the refused text, marked, until it is
corrected (stm_vis_app/bindings.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import panel as pn
from bokeh.models import CustomJSTickFormatter

import vis_core as vc
from stm_vis_app import a11y, scheduler, wording
from stm_vis_app import help as helptext
from stm_vis_app.bindings import Binding, close_all, entry_binding, field_binding, number_entry, refused_field
from stm_vis_app.coerce import READABLE_DIGITS, entry_text, round_sig
from stm_vis_app.compat import on_click
from stm_vis_app.design import N_MAX, TABLE_COLUMNS
from stm_vis_app.safety import safe
from stm_vis_app.views.registry import View, register_view

#: A number as the page writes it (vis_core.wording.number, 3 digits): 81200, 0.0108, 1.2×10⁻⁵.
_READABLE_JS = """
    function readable(v) {
        if (!isFinite(v)) { return '—'; }
        const sup = (e) => String(e).split('').map((c) => '⁻⁰¹²³⁴⁵⁶⁷⁸⁹'['-0123456789'.indexOf(c)]).join('');
        const parts = v.toExponential(2).split('e');
        const e = parseInt(parts[1]);
        let text;
        if (e < -4 || e >= 3) {  // where Python's '.3g' writes an exponent
            text = (e >= 0 && Math.abs(v) < 1e7) ? String(Math.round(Number(v.toPrecision(3))))
                : String(Number(parts[0])) + '×10' + sup(e);
        } else {
            text = String(Number(v.toPrecision(3)));
        }
        return text.replace('-', '\u2212');
    }
"""
#: A log slider's label: the value its position submits (slider_to_value), written as the page
#: writes numbers; at ``at`` (the design's own position, given only when the design holds a value
#: no position submits, e.g. a typed 81234) the design's value ``text`` itself.
_LOG_FORMAT_JS = _READABLE_JS + """
    if (typeof at !== 'undefined' && Math.abs(tick - at) < 1e-9) { return text; }
    return readable(Math.pow(10, tick));
"""
#: The loss factor's linear slider: its 0.01 steps, or the design's ``text`` at ``at`` (0.123).
_LINEAR_FORMAT_JS = """
    if (typeof at !== 'undefined' && Math.abs(tick - at) < 1e-9) { return text; }
    return String(Number(tick.toFixed(2)));
"""


#: A disabled slider looks disabled (Bokeh draws it like an active one): faded, no pointer.
DISABLED_SLIDER_CSS = """
.noUi-target[disabled], :host(.bk-disabled) .noUi-target { opacity: 0.4; cursor: not-allowed; filter: grayscale(1); }
.noUi-target[disabled] .noUi-handle, .noUi-target[disabled] .noUi-connect { cursor: not-allowed; }
"""


def log_format(at: float | None = None, text: str = "") -> CustomJSTickFormatter:
    """Slider label showing 10**value (``text`` at the position ``at``). A new model per widget: a
    Bokeh model belongs to one document."""
    return CustomJSTickFormatter(code=_LOG_FORMAT_JS, args={} if at is None else {"at": at, "text": text})


def linear_format(at: float | None = None, text: str = "") -> CustomJSTickFormatter:
    """The loss factor slider's label (``text`` at the position ``at``)."""
    return CustomJSTickFormatter(code=_LINEAR_FORMAT_JS, args={} if at is None else {"at": at, "text": text})


def text_format(text: str) -> CustomJSTickFormatter:
    """Slider label showing ``text`` instead of the handle's position (C = 0, per-stage values)."""
    return CustomJSTickFormatter(code=f"return {text!r};")


#: Slider ranges (log10 of the value); the state's hard bounds are wider and reachable by the entries.
MASS_EXP = (-3.0, 2.0)  # 1 g .. 100 kg
K_EXP = (0.0, 6.0)  # 1 .. 1e6 N/m
C_EXP = (-2.0, 4.0)  # 0.01 .. 1e4 N·s/m; 0 through the entry
F_EXP = (-2.0, 6.0)
TARGET_RANGE = (-400.0, -20.0)
ETA_RANGE = (0.0, 2.0)


def _exp(value, lo: float, hi: float) -> float:
    if value is None or not value > 0:
        return lo
    return float(np.clip(math.log10(value), lo, hi))


#: Significant digits a slider's value is rounded to: what its label shows (``_LOG_FORMAT_JS``);
#: the app's one rule for the numbers it makes (stm_vis_app/coerce.py).
SLIDER_DIGITS = READABLE_DIGITS
#: Half a slider step in log10: a state value within it is the slider's own (rounded) value.
HALF_STEP = 0.005


def slider_to_value(x: float) -> float:
    """A log slider's position → the value a person reads on it."""
    return round_sig(10.0 ** x)


def range_to_state(x, current) -> tuple[float, float]:
    """The frequency slider's (lo, hi) positions → Hz. An end the user did not move keeps its exact
    value (dragging f max never turns f min = 0.5 into 0.5011872336272722); a moved end is rounded
    to what its label shows."""
    out = []
    for pos, now in zip(x, current):
        same_step = now > 0 and abs(math.log10(now) - pos) <= HALF_STEP
        out.append(float(now) if same_step else slider_to_value(pos))
    return (out[0], out[1])


def _close(a, b, tol=1e-9) -> bool:
    """Slider positions equal within float rounding of 10**x and log10 (so no echo mid-drag)."""
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_close(x, y, tol) for x, y in zip(a, b))
    return a is not None and b is not None and abs(float(a) - float(b)) <= tol


#: Short names of the paper cases for the preset list (a native select cuts a long option at its
#: width); the full description is shown below the select (:func:`preset_description`).
PRESET_LABELS = {
    "fig2": "Fig. 2: n = 4, 6, 8; M = 0.03 kg",
    "fig3": "Fig. 3: n = 4, 6, 8; M = 0.3 kg",
    "fig4a": "Fig. 4(a): surface, C = 1 N·s/m",
    "fig4b": "Fig. 4(b): surface, C = 10 N·s/m",
    "fig4c": "Fig. 4(c): surface, C = 100 N·s/m",
    "fig5": "Fig. 5, Eq. 8: main peak vs K",
    "fig6": "Fig. 6: the paper's STM stack",
    "viton": "Sec. II: measured viton rings",
}
CUSTOM_LABEL = "custom (your design)"


def preset_label(case_id: str) -> str:
    """The case's name in the preset list (a case without a short name: its figure)."""
    if case_id == "custom":
        return CUSTOM_LABEL
    return PRESET_LABELS.get(case_id) or vc.PAPER_CASES[case_id].figure


def preset_options() -> dict:
    """{label shown: case id}, custom first."""
    return {preset_label(cid): cid for cid in ("custom", *vc.PAPER_CASES)}


def preset_description(case_id: str) -> str:
    """The whole description of a paper case, below the select ('' for a custom design)."""
    if case_id == "custom":
        return ""
    case = vc.PAPER_CASES[case_id]
    return f"{case.figure}: {case.title}"


def table_frame(design) -> pd.DataFrame:
    """The per-stage table. Value columns are object dtype so that whatever the browser sends (an
    emptied cell arrives as '', text as text) reaches the state's validation instead of failing
    inside pandas' float assignment first."""
    df = pd.DataFrame(design.table_rows())
    return df.astype({c: object for c in TABLE_COLUMNS})


#: What a greyed uniform box says when the stages differ. A range ("81000 .. 81200") was tried and
#: looked at: the 110 px box holds about 11 characters and cut it to "81000 .. 812"; the table with
#: every stage's value is right below the boxes.
DIFFERS = "per stage"


def stage_values_text(values) -> str:
    """What a greyed uniform box says in per-stage mode: the table's value when every stage has the
    same one ('81200'), else 'per stage'. The box never keeps the last uniform value, which the
    stack no longer uses (the uniform K read 81000 beside a table of 81200)."""
    values = [float(x) for x in values]
    lo, hi = min(values), max(values)
    return entry_text(lo) if lo == hi else DIFFERS


def csv_numbers(values) -> str:
    return ", ".join(f"{v:g}" for v in values)


@dataclass(frozen=True)
class ControlsInputs:
    design: tuple
    view: tuple
    pins: int


@register_view
class ControlsView(View):
    """The sidebar's widgets mirror the design, the view settings and the pins (stage 0, inline)."""

    name = "controls"
    tab = None
    stage = 0
    order = 0
    reads = ("design", "view", "pins")

    @staticmethod
    def inputs(s):
        d, v = s.design.values(), s.view.values()
        return ControlsInputs(tuple((k, _hashable(x)) for k, x in d.items()), tuple((k, _hashable(x)) for k, x in v.items()),
                              len(s.pins.pinned))

    def __init__(self, session):
        super().__init__(session)
        state = self.state
        d, v = state.design, state.view
        w = pn.widgets
        slider = dict(sizing_mode="stretch_width", margin=(2, 8, 0, 8), stylesheets=[DISABLED_SLIDER_CSS])
        entry = dict(width=110, margin=(14, 8, 0, 0))
        self.preset = w.Select(label="Preset (paper case)", options=preset_options(), value=d.preset,
                               css_classes=["ctl-preset"], sizing_mode="stretch_width")
        self.preset_about = pn.pane.HTML(self._preset_about_html(d.preset), css_classes=["preset-description"],
                                         sizing_mode="stretch_width", margin=(0, 10, 2, 10), visible=d.preset != "custom")
        self._about_for = d.preset
        self.n = w.IntSlider(label="n stages", start=1, end=N_MAX, value=d.n, css_classes=["ctl-n"], **slider)
        self.n_entry = number_entry(d.n, **a11y.hidden_label("n stages (typed)"), css_classes=["ctl-n-entry"], **entry)
        self.mass = w.FloatSlider(label="M per stage [kg]", start=MASS_EXP[0], end=MASS_EXP[1], step=0.01,
                                  value=_exp(d.mass, *MASS_EXP), format=log_format(), css_classes=["ctl-mass"], **slider)
        self.mass_entry = number_entry(d.mass, **a11y.hidden_label("M per stage [kg] (typed)"), css_classes=["ctl-mass-entry"], **entry)
        self.k = w.FloatSlider(label="K [N/m]", start=K_EXP[0], end=K_EXP[1], step=0.01,
                               value=_exp(d.stiffness, *K_EXP), format=log_format(), css_classes=["ctl-k"], **slider)
        self.k_entry = number_entry(d.stiffness, **a11y.hidden_label("K [N/m] (typed)"), css_classes=["ctl-k-entry"], **entry)
        self.c = w.FloatSlider(label="C [N·s/m]", start=C_EXP[0], end=C_EXP[1], step=0.01,
                               value=_exp(d.damping, *C_EXP), format=log_format(), css_classes=["ctl-c"], **slider)
        self.c_entry = number_entry(d.damping, **a11y.hidden_label("C [N·s/m] (typed)"), css_classes=["ctl-c-entry"], **entry)
        # A format of its own: a served slider cannot go back from a formatter to None.
        self.eta = w.FloatSlider(label="loss factor η", start=ETA_RANGE[0], end=ETA_RANGE[1], step=0.01,
                                 value=min(d.loss_factor, ETA_RANGE[1]), format=linear_format(), css_classes=["ctl-eta"],
                                 **slider)
        self.eta_entry = number_entry(d.loss_factor, **a11y.hidden_label("loss factor η (typed)"), css_classes=["ctl-eta-entry"], **entry)
        lo, hi = v.freq_range
        self.freq = w.RangeSlider(label="frequency range [Hz]", start=F_EXP[0], end=F_EXP[1], step=0.01,
                                  value=(_exp(lo, *F_EXP), _exp(hi, *F_EXP)), format=log_format(),
                                  css_classes=["ctl-freq"], **slider)
        self.fmin_entry = number_entry(lo, label="f min [Hz]", css_classes=["ctl-fmin-entry"], width=120, margin=(0, 8))
        self.fmax_entry = number_entry(hi, label="f max [Hz]", css_classes=["ctl-fmax-entry"], width=120, margin=(0, 8))
        self.target = w.FloatSlider(label="target attenuation [dB]", start=TARGET_RANGE[0], end=TARGET_RANGE[1], step=1,
                                    value=float(np.clip(v.target_db, *TARGET_RANGE)), css_classes=["ctl-target"], **slider)
        self.target_entry = number_entry(v.target_db, **a11y.hidden_label("target attenuation [dB] (typed)"), css_classes=["ctl-target-entry"], **entry)
        self.stages = w.MultiChoice(label="also show stages (the top one is always drawn)", options=self._stage_options(d.n),
                                    value=list(v.stages), css_classes=["ctl-stages"], sizing_mode="stretch_width",
                                    placeholder="add a stage…")
        self.all_stages = w.Button(label="show every stage", css_classes=["btn-all-stages"], sizing_mode="stretch_width")
        self.top_only = w.Button(label="top stage only", css_classes=["btn-top-only"], sizing_mode="stretch_width")
        self.undo = w.Button(label="↶ Undo last design change", css_classes=["btn-undo"], sizing_mode="stretch_width",
                             disabled=True, margin=(2, 8))
        self.mode = w.RadioButtonGroup(options=["uniform", "per stage"], value=d.mode, css_classes=["ctl-mode"],
                                       color="primary", variant="outline", sizing_mode="stretch_width")
        self.table = w.Tabulator(
            table_frame(d), show_index=False, css_classes=["table-stages"], sizing_mode="stretch_width",
            editors={"stage": None, **{c: {"type": "input"} for c in TABLE_COLUMNS}},
            formatters={c: {"type": "plaintext"} for c in TABLE_COLUMNS},
            titles={"M [kg]": "M kg", "K [N/m]": "K N/m", "C [N·s/m]": "C N·s/m", "eta": "η"},
            widths={"stage": 60}, configuration={"columnDefaults": {"headerSort": False, "headerWordWrap": True}},
            layout="fit_columns", max_height=330, visible=d.mode == "per stage", margin=(0, 8),
        )
        self.compare = w.RadioButtonGroup(options=["off", "n values", "pinned"], value=v.compare,
                                          css_classes=["ctl-compare"], color="primary", variant="outline",
                                          sizing_mode="stretch_width")
        self.compare_n = w.TextInput(label="n values to compare", value=csv_numbers(v.compare_n),
                                     css_classes=["ctl-compare-n"], sizing_mode="stretch_width")
        self.pin = w.Button(label="Pin current design", css_classes=["btn-pin"], sizing_mode="stretch_width")
        self.clear_pins = w.Button(label="Clear pins", css_classes=["btn-clear-pins"], sizing_mode="stretch_width",
                                   disabled=not state.pins.pinned)
        self.clear_k = w.Button(label="Remove K picked on the map", css_classes=["btn-clear-k"], sizing_mode="stretch_width",
                                disabled=v.k_selected is None)
        klo, khi = v.k_range
        self.kmin_entry = number_entry(klo, label="K axis from [N/m]", css_classes=["ctl-kmin-entry"], width=120,
                                       margin=(0, 8))
        self.kmax_entry = number_entry(khi, label="K axis to [N/m]", css_classes=["ctl-kmax-entry"], width=120,
                                       margin=(0, 8))
        self.trend_c = w.TextInput(label="peak-trend C values [N·s/m]", value=csv_numbers(v.trend_dampings),
                                   css_classes=["ctl-trend-c"], sizing_mode="stretch_width")
        # What each slider's label says: its value, or words where the handle cannot show it. The
        # title changes with the format: Bokeh redraws a slider's title when its title, value or
        # show_value changes, not when only its format does (bokeh AbstractSliderView.connect_signals).
        self._titles = {
            sl: {"value": (sl.name, sl.format),
                 "per stage": (f"{sl.name.replace(' per stage', '')} (per stage)", text_format("in the table below")),
                 "zero": (f"{sl.name} (undamped)", text_format("0; the slider starts at 0.01"))}
            for sl in (self.mass, self.k, self.c, self.eta)}
        #: Per design slider: its design field, the range its handle covers, position <-> value.
        self._design_sliders = {
            self.mass: ("mass", MASS_EXP, True), self.k: ("stiffness", K_EXP, True),
            self.c: ("damping", C_EXP, True), self.eta: ("loss_factor", ETA_RANGE, False)}
        self._label_kind: dict = {}
        for widget, key in ((self.preset, "preset"), (self.mode, "mode"), (self.stages, "stages"),
                            (self.compare, "compare"), (self.compare_n, "compare_n"), (self.pin, "pin"),
                            (self.undo, "undo"), (self.kmin_entry, "k_range"), (self.trend_c, "trend_c")):
            widget.description = helptext.CONTROLS[key]  # Panel's ⓘ beside the label, its tooltip on hover/focus
        # Bokeh's sliders have no description: an ⓘ of its own beside each slider and its box.
        self.help_icons = {key: w.TooltipIcon(value=helptext.CONTROLS[key], margin=(16, 4, 0, 0), width=16,
                                              css_classes=[f"help-{key}"])
                           for key in ("n", "mass", "stiffness", "damping", "loss_factor", "freq", "target")}
        self.bindings = self._bind()
        sched = getattr(session, "scheduler", None)  # drags computed coarse, refined on release
        self._drags = scheduler.watch_drags(sched, self.bindings) if sched is not None else []
        self._drawn_table = None

    # -- wiring -----------------------------------------------------------------------------------
    @staticmethod
    def _preset_about_html(case_id: str) -> str:
        import html

        text = preset_description(case_id)
        return (f"<div style='font-size:12px;line-height:1.3;color:#57606a'>{html.escape(text)}</div>" if text else "")

    @staticmethod
    def _stage_options(n: int) -> dict:
        return {f"stage {i}" + (" (base)" if i == 1 else ""): i for i in range(1, n)}

    def _bind(self) -> list[Binding]:
        st = self.state
        d, v = st.design, st.view
        log = dict(same=lambda a, b: _close(a, b, HALF_STEP))

        def b(widget, part, name, **kw):
            return field_binding(widget, part, name, **kw)

        def e(widget, part, name, **kw):  # a text entry: the state parses it, a refusal keeps what was typed
            return entry_binding(widget, part, name, **kw)

        def uniform_entry(widget, name, column):  # greyed in per-stage mode: says what the table holds
            def shown(x):
                return stage_values_text(getattr(d.stack, column)) if d.mode == "per stage" else entry_text(x)
            return e(widget, d, name, from_state=shown)

        def log_slider(widget, name, exp):
            return b(widget, d, name, to_state=slider_to_value, from_state=lambda y: _exp(y, *exp), **log)

        def freq_of(part_index):
            return lambda x: tuple(x if i == part_index else d_ for i, d_ in enumerate(v.freq_range))

        bindings = [
            Binding(self.preset, st.apply_preset, lambda: d.preset, report=d, what="the preset"),
            b(self.n, d, "n"), e(self.n_entry, d, "n"),
            log_slider(self.mass, "mass", MASS_EXP), uniform_entry(self.mass_entry, "mass", "masses"),
            log_slider(self.k, "stiffness", K_EXP), uniform_entry(self.k_entry, "stiffness", "stiffnesses"),
            log_slider(self.c, "damping", C_EXP), uniform_entry(self.c_entry, "damping", "dampings"),
            b(self.eta, d, "loss_factor", from_state=lambda y: float(np.clip(y, *ETA_RANGE)), **log),
            uniform_entry(self.eta_entry, "loss_factor", "loss_factors"),
            b(self.mode, d, "mode"),
            b(self.freq, v, "freq_range", to_state=lambda x: range_to_state(x, v.freq_range),
              from_state=lambda r: (_exp(r[0], *F_EXP), _exp(r[1], *F_EXP)), **log),
            Binding(self.fmin_entry, lambda x: v.submit(freq_range=(x, v.freq_range[1])), lambda: v.freq_range[0], report=v,
                    from_state=entry_text, refused=refused_field(v, "freq_range")),
            Binding(self.fmax_entry, lambda x: v.submit(freq_range=(v.freq_range[0], x)), lambda: v.freq_range[1], report=v,
                    from_state=entry_text, refused=refused_field(v, "freq_range")),
            b(self.target, v, "target_db", from_state=lambda y: float(np.clip(y, *TARGET_RANGE)), **log),
            e(self.target_entry, v, "target_db"),
            b(self.stages, v, "stages", to_state=list, from_state=lambda s: [x for x in s if x < d.n]),
            b(self.compare, v, "compare"),
            e(self.compare_n, v, "compare_n", from_state=csv_numbers),
            Binding(self.kmin_entry, lambda x: v.submit(k_range=(x, v.k_range[1])), lambda: v.k_range[0], report=v,
                    from_state=entry_text, refused=refused_field(v, "k_range")),
            Binding(self.kmax_entry, lambda x: v.submit(k_range=(v.k_range[0], x)), lambda: v.k_range[1], report=v,
                    from_state=entry_text, refused=refused_field(v, "k_range")),
            e(self.trend_c, v, "trend_dampings", from_state=csv_numbers),
        ]
        on_click(self.session, self.pin, st.pins, st.pin_current, "pinning the design")
        on_click(self.session, self.clear_pins, st.pins, st.pins.clear, "clearing the pins")
        on_click(self.session, self.clear_k, v, lambda: v.submit(k_selected=None), "removing the K")
        on_click(self.session, self.all_stages, v, lambda: v.submit(stages=list(range(1, d.n))), "showing every stage")
        on_click(self.session, self.top_only, v, lambda: v.submit(stages=[]), "showing the top stage")
        self.table.on_edit(safe(d, self._on_cell, "editing the table"))
        on_click(self.session, self.undo, d, d.undo, "undoing the last change")
        return bindings

    def _on_cell(self, event) -> None:
        if not self.state.design.submit_cell(int(event.row), event.column, event.value):
            self._sync_table(force=True)

    # -- state -> widgets -------------------------------------------------------------------------
    def draw(self, _inputs) -> None:
        st = self.state
        d, v = st.design, st.view
        per_stage = d.mode == "per stage"
        options = self._stage_options(d.n)
        if options != self.stages.options:
            self.stages.options = options
        for slider in (self.mass, self.k, self.c, self.eta):  # before the bindings: a label's new
            self._label(slider, per_stage)  # format must reach the browser before the value it labels
        for bnd in self.bindings:
            bnd.sync()
        if self._about_for != d.preset:
            self._about_for = d.preset
            self.preset_about.param.update(object=self._preset_about_html(d.preset), visible=d.preset != "custom")
        for widget in (self.mass, self.mass_entry, self.k, self.k_entry, self.c, self.c_entry, self.eta, self.eta_entry):
            if widget.disabled != per_stage:
                widget.disabled = per_stage
        if self.undo.disabled != (not d.can_undo):
            self.undo.disabled = not d.can_undo
        if self.clear_k.disabled != (v.k_selected is None):
            self.clear_k.disabled = v.k_selected is None
        if self.clear_pins.disabled != (not st.pins.pinned):
            self.clear_pins.disabled = not st.pins.pinned
        self._sync_table()

    def _label(self, slider, per_stage: bool) -> None:
        """The slider's label says the design's value, and its handle sits on it.

        A log slider's position submits 3 digits (slider_to_value); the design can hold any value
        (a fit's 81200 after 81000, a typed 81234, 0.005 below the slider's end). The label shows
        the value the handle's position submits where that is the design's value, else the design's
        value itself at the handle's position (``at``), or in words (per stage, C = 0, past an end).
        Whenever the handle's position does not submit the design's value, the handle is moved to
        the design's exact position (a drag's own position submits the design's value: never
        moved under the user's pointer); moving it also redraws the label (Bokeh redraws a
        slider's title when its value, title or show_value changes, not its format alone).
        """
        name, (lo, hi), log = self._design_sliders[slider]
        value = float(getattr(self.state.design, name))
        at = (math.log10(value) if value > 0 else -math.inf) if log else value
        text = wording.exact(value)
        if per_stage:  # the slider would show stage 1's value: say where the values are instead
            kind = ("per stage",)
        elif slider is self.c and value == 0:  # the slider's left end is 0.01: say it is 0
            kind = ("zero",)
        elif not lo - 1e-12 <= at <= hi + 1e-12:  # the handle stays at its end: the label says the value
            kind = ("outside", text)
        elif (wording.number(10.0 ** at, SLIDER_DIGITS) if log else f"{float(f'{at:.2f}'):g}") == text:
            kind = ("value",)  # the position's own label is the design's value
        else:
            kind = ("exact", at, text)
        changed = self._label_kind.get(slider) != kind
        if changed:
            self._label_kind[slider] = kind
            base = self._titles[slider]["value"][0]
            if kind[0] == "outside":  # the value in the title (a title redraws; a format alone does not)
                end = 10.0 ** (lo if at < lo else hi) if log else (lo if at < lo else hi)
                title, format_ = (f"{base} = {text}",
                                  text_format(f"{'below' if at < lo else 'above'} the slider's {wording.number(end)}"))
            elif kind[0] in ("value", "exact"):
                make = log_format if log else linear_format
                title, format_ = base, make(*kind[1:])
            else:
                title, format_ = self._titles[slider][kind[0]]
            # the format first: the title redraws with it
            slider.param.update(format=format_, name=title)
        if kind[0] not in ("value", "exact") or slider.value == at:
            return
        submits = slider_to_value(slider.value) if log else slider.value
        if changed or submits != value:
            binding = next(b for b in self.bindings if b.widget is slider)
            binding.syncing = True  # the design's own value: nothing to submit
            try:
                slider.value = at
            finally:
                binding.syncing = False

    def _sync_table(self, force: bool = False) -> None:
        d = self.state.design
        per_stage = d.mode == "per stage"
        if per_stage:  # the table is hidden in uniform mode: no frame to build and compare
            rows = d.table_rows()
            if force or rows != self._drawn_table:
                self._drawn_table = rows
                table = table_frame(d)
                if force or not table.equals(self.table.value):
                    self.table.value = table
        if self.table.visible != per_stage:
            self.table.visible = per_stage

    # -- layout -----------------------------------------------------------------------------------
    def panel(self) -> pn.Column:
        def pair(s, e, key):
            return pn.Row(s, e, self.help_icons[key], sizing_mode="stretch_width", margin=0)

        return pn.Column(
            self.preset,
            self.preset_about,
            heading("Design"),
            pair(self.n, self.n_entry, "n"),
            self.mode,
            self.undo,
            pair(self.mass, self.mass_entry, "mass"),
            pair(self.k, self.k_entry, "stiffness"),
            pair(self.c, self.c_entry, "damping"),
            pair(self.eta, self.eta_entry, "loss_factor"),
            self.table,
            heading("View"),
            pn.Row(self.freq, self.help_icons["freq"], sizing_mode="stretch_width", margin=0),
            pn.Row(self.fmin_entry, self.fmax_entry, margin=0),
            pair(self.target, self.target_entry, "target"),
            self.stages,
            pn.Row(self.all_stages, self.top_only, sizing_mode="stretch_width", margin=0),
            heading("Compare"),
            self.compare,
            self.compare_n,
            pn.Row(self.pin, self.clear_pins, sizing_mode="stretch_width", margin=0),
            self.clear_k,
            heading("Surface and peak trend"),
            pn.Row(self.kmin_entry, self.kmax_entry, margin=0),
            self.trend_c,
            sizing_mode="stretch_width",
        )

    def close(self) -> None:
        close_all(self.bindings)
        scheduler.unwatch_drags(self._drags)


def heading(text: str):
    import html

    return pn.pane.HTML(f"<div style='font-weight:600;color:#1f3b73;margin-top:6px'>{html.escape(text)}</div>",
                        margin=(4, 8, 0, 8))


def _hashable(x):
    if isinstance(x, list):
        return tuple(_hashable(i) for i in x)
    if isinstance(x, dict):
        return tuple(sorted((k, _hashable(v)) for k, v in x.items()))
    return x
