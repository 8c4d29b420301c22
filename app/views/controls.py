"""Sidebar controls. Widgets hold no design: they submit to the state and mirror it back.

Every slider is paired with an exact numeric entry. Log quantities (M, K, C, f) use a
slider over log10 of the value whose labels show the value itself. Sliders submit on
release (``value_throttled``); entries on Enter/blur. Entries have no browser-side bounds
on purpose: the state validates and explains (a client can send anything anyway).
After a refusal the widgets are reset to the state's last good values.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import panel as pn
from bokeh.core.property.descriptors import UnsetValueError
from bokeh.models import CustomJSTickFormatter

import vis_core as vc
from app import state as st
from app.safety import safe

_LOG_FORMAT_JS = """
    const v = Math.pow(10, tick);
    if (v >= 1e4 || v < 1e-2) { return v.toExponential(2).replace('e+', 'e'); }
    return String(Number(v.toPrecision(3)));
"""


def log_format() -> CustomJSTickFormatter:
    """Slider label showing 10**value. A new model per widget: a Bokeh model belongs to one document."""
    return CustomJSTickFormatter(code=_LOG_FORMAT_JS)

#: Slider ranges (log10 of the value); the state's hard bounds are wider and reachable by the entries.
MASS_EXP = (-3.0, 2.0)  # 1 g .. 100 kg
K_EXP = (0.0, 6.0)  # 1 .. 1e6 N/m (issue 3)
C_EXP = (-2.0, 4.0)  # 0.01 .. 1e4 N·s/m; 0 through the entry
F_EXP = (-2.0, 6.0)
TARGET_RANGE = (-400.0, -20.0)
ETA_RANGE = (0.0, 2.0)


def _exp(value: float, lo: float, hi: float) -> float:
    if value is None or not value > 0:
        return lo
    return float(np.clip(math.log10(value), lo, hi))


def _num(value) -> float | None:
    return None if value is None else float(value)


def preset_options() -> dict:
    opts = {"custom (your design)": "custom"}
    for cid, case in vc.PAPER_CASES.items():
        opts[f"{case.figure}: {case.title}"] = cid
    return opts


def table_frame(state) -> pd.DataFrame:
    """The per-stage table. Value columns are object dtype so that whatever the browser sends
    (an emptied cell arrives as '', text as text) reaches the state's validation instead of
    failing inside pandas' float assignment first."""
    df = pd.DataFrame(state.table_rows())
    return df.astype({c: object for c in st.TABLE_COLUMNS})


def push_throttled(widget) -> None:
    """Make the browser's ``value_throttled`` equal the widget's server-side ``value``.

    Panel never sends ``value_throttled`` to the browser (panel/widgets/slider.py and input.py
    drop it from the message), and with ``pn.config.throttled`` only ``value_throttled`` changes
    reach the server. After the server moves a widget (a preset, a refusal), the browser's
    ``value_throttled`` is stale, and typing or releasing at that stale value is no change:
    the input is silently lost. We set the Bokeh property ourselves and mark it in Panel's
    echo bookkeeping (``_changing``) so Panel does not take it for a browser event.
    """
    value = widget.value
    if value is None:
        return
    if isinstance(value, tuple):
        value = tuple(value)
    for ref, (model, _parent) in list(widget._models.items()):
        if "value_throttled" not in model.properties():
            continue
        try:
            current = model.value_throttled
        except UnsetValueError:  # never released yet
            current = None
        if isinstance(current, list):
            current = tuple(current)
        if current == value:
            continue
        widget._changing.setdefault(ref, []).append("value_throttled")
        model.set_from_json("value_throttled", list(value) if isinstance(value, tuple) else value)  # readonly in Bokeh


def process_at_once(*widgets) -> None:
    """Handle these widgets' browser changes in the next tick of the loop instead of 50 ms later.

    Panel holds every browser property change for ``Syncable._debounce`` (50 ms) before it
    processes it, so that a burst of changes becomes one event. Our sidebar widgets only act
    on commits (a slider release under ``pn.config.throttled``, Enter or blur in an entry, a
    choice), each already the end of its burst, so the wait only added latency: a third of
    the whole Bode update (trace on this machine: the change reached the server 5 ms after
    the key press, our handler 55 ms after). A zero debounce keeps Panel's path (a locked
    document callback), unlike ``_priority_changes``, which runs the change as a bare task
    outside the document lock; with that, a preset's mirrored slider values were lost in
    Chromium (tests/browser/test_browser_controls.py). tests/app/test_controls_export.py
    checks that Panel still schedules changes this way.
    """
    for widget in widgets:
        widget._debounce = 0


def _csv_numbers(values) -> str:
    return ", ".join(f"{v:g}" for v in values)


class ControlsView:
    def __init__(self, state):
        self.state = state
        self._syncing = False
        w = pn.widgets
        slider = dict(sizing_mode="stretch_width", margin=(2, 8, 0, 8))
        entry = dict(width=110, margin=(14, 8, 0, 0))
        self.preset = w.Select(label="Preset (paper case)", options=preset_options(), value=state.preset,
                               css_classes=["ctl-preset"], sizing_mode="stretch_width")
        self.n = w.IntSlider(label="n stages", start=1, end=st.N_MAX, value=state.n, css_classes=["ctl-n"], **slider)
        self.n_entry = w.IntInput(label="", value=state.n, css_classes=["ctl-n-entry"], **entry)
        self.mass = w.FloatSlider(label="M per stage [kg]", start=MASS_EXP[0], end=MASS_EXP[1], step=0.01,
                                  value=_exp(state.mass, *MASS_EXP), format=log_format(), css_classes=["ctl-mass"], **slider)
        self.mass_entry = w.FloatInput(label="", value=state.mass, format="0.[00000]", css_classes=["ctl-mass-entry"], **entry)
        self.k = w.FloatSlider(label="K [N/m]", start=K_EXP[0], end=K_EXP[1], step=0.01,
                               value=_exp(state.stiffness, *K_EXP), format=log_format(), css_classes=["ctl-k"], **slider)
        self.k_entry = w.FloatInput(label="", value=state.stiffness, css_classes=["ctl-k-entry"], **entry)
        self.c = w.FloatSlider(label="C [N·s/m] (0 via the box)", start=C_EXP[0], end=C_EXP[1], step=0.01,
                               value=_exp(state.damping, *C_EXP), format=log_format(), css_classes=["ctl-c"], **slider)
        self.c_entry = w.FloatInput(label="", value=state.damping, css_classes=["ctl-c-entry"], **entry)
        self.eta = w.FloatSlider(label="loss factor η", start=ETA_RANGE[0], end=ETA_RANGE[1], step=0.01,
                                 value=min(state.loss_factor, ETA_RANGE[1]), css_classes=["ctl-eta"], **slider)
        self.eta_entry = w.FloatInput(label="", value=state.loss_factor, css_classes=["ctl-eta-entry"], **entry)
        lo, hi = state.freq_range
        self.freq = w.RangeSlider(label="frequency range [Hz]", start=F_EXP[0], end=F_EXP[1], step=0.01,
                                  value=(_exp(lo, *F_EXP), _exp(hi, *F_EXP)), format=log_format(),
                                  css_classes=["ctl-freq"], **slider)
        self.fmin_entry = w.FloatInput(label="f min [Hz]", value=lo, css_classes=["ctl-fmin-entry"], width=120, margin=(0, 8))
        self.fmax_entry = w.FloatInput(label="f max [Hz]", value=hi, css_classes=["ctl-fmax-entry"], width=120, margin=(0, 8))
        self.target = w.FloatSlider(label="target attenuation [dB]", start=TARGET_RANGE[0], end=TARGET_RANGE[1], step=1,
                                    value=float(np.clip(state.target_db, *TARGET_RANGE)), css_classes=["ctl-target"], **slider)
        self.target_entry = w.FloatInput(label="", value=state.target_db, css_classes=["ctl-target-entry"], **entry)
        self.stages = w.MultiChoice(label="also show stages", options=self._stage_options(state.n), value=list(state.stages),
                                    css_classes=["ctl-stages"], sizing_mode="stretch_width", placeholder="top stage only")
        self.all_stages = w.Button(label="show every stage", css_classes=["btn-all-stages"], sizing_mode="stretch_width")
        self.top_only = w.Button(label="top stage only", css_classes=["btn-top-only"], sizing_mode="stretch_width")
        self.mode = w.RadioButtonGroup(options=["uniform", "per stage"], value=state.mode, css_classes=["ctl-mode"],
                                       color="primary", variant="outline", sizing_mode="stretch_width")
        self.table = w.Tabulator(
            table_frame(state), show_index=False, css_classes=["table-stages"], sizing_mode="stretch_width",
            editors={"stage": None, **{c: {"type": "input"} for c in st.TABLE_COLUMNS}},
            formatters={c: {"type": "plaintext"} for c in ("M [kg]", "K [N/m]", "C [N·s/m]", "eta")},
            titles={"M [kg]": "M kg", "K [N/m]": "K N/m", "C [N·s/m]": "C N·s/m", "eta": "η"},
            widths={"stage": 52}, configuration={"columnDefaults": {"headerSort": False}},
            layout="fit_columns", max_height=330, visible=state.mode == "per stage", margin=(0, 8),
        )
        self.compare = w.RadioButtonGroup(options=["off", "n values", "pinned"], value=state.compare,
                                          css_classes=["ctl-compare"], color="primary", variant="outline",
                                          sizing_mode="stretch_width")
        self.compare_n = w.TextInput(label="n values to compare", value=_csv_numbers(state.compare_n),
                                     css_classes=["ctl-compare-n"], sizing_mode="stretch_width")
        self.pin = w.Button(label="Pin current design", css_classes=["btn-pin"], sizing_mode="stretch_width")
        self.clear_pins = w.Button(label="Clear pins", css_classes=["btn-clear-pins"], sizing_mode="stretch_width")
        self.clear_k = w.Button(label="Remove K picked on the map", css_classes=["btn-clear-k"], sizing_mode="stretch_width",
                                disabled=state.k_selected is None)
        klo, khi = state.k_range
        self.kmin_entry = w.FloatInput(label="surface K min [N/m]", value=klo, css_classes=["ctl-kmin-entry"], width=120, margin=(0, 8))
        self.kmax_entry = w.FloatInput(label="surface K max [N/m]", value=khi, css_classes=["ctl-kmax-entry"], width=120, margin=(0, 8))
        self.trend_c = w.TextInput(label="peak-trend C values [N·s/m]", value=_csv_numbers(state.trend_dampings),
                                   css_classes=["ctl-trend-c"], sizing_mode="stretch_width")
        self._wire()

    # -- layout -------------------------------------------------------------------------
    def panel(self) -> pn.Column:
        def pair(s, e):
            return pn.Row(s, e, sizing_mode="stretch_width", margin=0)

        h = lambda text: pn.pane.HTML(f"<div style='font-weight:600;color:#1f3b73;margin-top:6px'>{text}</div>", margin=(4, 8, 0, 8))
        return pn.Column(
            self.preset,
            h("Design"),
            pair(self.n, self.n_entry),
            self.mode,
            pair(self.mass, self.mass_entry),
            pair(self.k, self.k_entry),
            pair(self.c, self.c_entry),
            pair(self.eta, self.eta_entry),
            self.table,
            h("View"),
            self.freq,
            pn.Row(self.fmin_entry, self.fmax_entry, margin=0),
            pair(self.target, self.target_entry),
            self.stages,
            pn.Row(self.all_stages, self.top_only, sizing_mode="stretch_width", margin=0),
            h("Compare"),
            self.compare,
            self.compare_n,
            pn.Row(self.pin, self.clear_pins, sizing_mode="stretch_width", margin=0),
            self.clear_k,
            h("Surface and peak trend"),
            pn.Row(self.kmin_entry, self.kmax_entry, margin=0),
            self.trend_c,
            sizing_mode="stretch_width",
        )

    # -- wiring -------------------------------------------------------------------------
    def _stage_options(self, n: int) -> dict:
        return {f"stage {i}" + (" (base)" if i == 1 else ""): i for i in range(1, n)}

    def _submit(self, **changes) -> None:
        if self._syncing:
            return
        if not self.state.submit(**changes):
            self.sync()  # show the last good values again

    def _wire(self) -> None:
        s = self.state
        def on(widget, prop, fn):  # every input submits a commit: no debounce (process_at_once)
            process_at_once(widget)
            widget.param.watch(safe(s, lambda e: None if self._syncing else fn(e.new)), prop)

        on(self.preset, "value", lambda v: self._submit(preset=v))
        on(self.n, "value_throttled", lambda v: self._submit(n=v))
        on(self.n_entry, "value", lambda v: self._submit(n=v))
        on(self.mass, "value_throttled", lambda v: self._submit(mass=float(10 ** v)))
        on(self.mass_entry, "value", lambda v: self._submit(mass=v))
        on(self.k, "value_throttled", lambda v: self._submit(stiffness=float(10 ** v)))
        on(self.k_entry, "value", lambda v: self._submit(stiffness=v))
        on(self.c, "value_throttled", lambda v: self._submit(damping=float(10 ** v)))
        on(self.c_entry, "value", lambda v: self._submit(damping=v))
        on(self.eta, "value_throttled", lambda v: self._submit(loss_factor=v))
        on(self.eta_entry, "value", lambda v: self._submit(loss_factor=v))
        on(self.freq, "value_throttled", lambda v: self._submit(freq_range=(float(10 ** v[0]), float(10 ** v[1]))))
        on(self.fmin_entry, "value", lambda v: self._submit(freq_range=(v, s.freq_range[1])))
        on(self.fmax_entry, "value", lambda v: self._submit(freq_range=(s.freq_range[0], v)))
        on(self.target, "value_throttled", lambda v: self._submit(target_db=v))
        on(self.target_entry, "value", lambda v: self._submit(target_db=v))
        on(self.stages, "value", lambda v: self._submit(stages=list(v)))
        on(self.mode, "value", lambda v: self._submit(mode=v))
        on(self.compare, "value", lambda v: self._submit(compare=v))
        on(self.compare_n, "value", lambda v: self._submit(compare_n=v))
        on(self.kmin_entry, "value", lambda v: self._submit(k_range=(v, s.k_range[1])))
        on(self.kmax_entry, "value", lambda v: self._submit(k_range=(s.k_range[0], v)))
        on(self.trend_c, "value", lambda v: self._submit(trend_dampings=v))
        self.pin.on_click(safe(s, lambda e: s.pin_current() and s.submit(compare="pinned")))
        self.clear_pins.on_click(safe(s, lambda e: s.clear_pins()))
        self.clear_k.on_click(safe(s, lambda e: s.submit(k_selected=None)))
        self.all_stages.on_click(safe(s, lambda e: self._submit(stages=list(range(1, s.n)))))
        self.top_only.on_click(safe(s, lambda e: self._submit(stages=[])))
        self.table.on_edit(safe(s, self._on_cell))

    def _on_cell(self, event) -> None:
        if self._syncing:
            return
        if not self.state.submit_cell(int(event.row), event.column, event.value):
            self.sync()

    # -- state -> widgets ---------------------------------------------------------------
    def sync(self) -> None:
        """Mirror the state into the widgets without submitting anything back."""
        s = self.state
        self._syncing = True
        try:
            per_stage = s.mode == "per stage"
            lo, hi = s.freq_range
            klo, khi = s.k_range
            updates = [
                (self.preset, dict(value=s.preset)),
                (self.n, dict(value=s.n)),
                (self.n_entry, dict(value=s.n)),
                (self.mass, dict(value=_exp(s.mass, *MASS_EXP), disabled=per_stage)),
                (self.mass_entry, dict(value=s.mass, disabled=per_stage)),
                (self.k, dict(value=_exp(s.stiffness, *K_EXP), disabled=per_stage)),
                (self.k_entry, dict(value=s.stiffness, disabled=per_stage)),
                (self.c, dict(value=_exp(s.damping, *C_EXP), disabled=per_stage)),
                (self.c_entry, dict(value=s.damping, disabled=per_stage)),
                (self.eta, dict(value=float(np.clip(s.loss_factor, *ETA_RANGE)), disabled=per_stage)),
                (self.eta_entry, dict(value=s.loss_factor, disabled=per_stage)),
                (self.freq, dict(value=(_exp(lo, *F_EXP), _exp(hi, *F_EXP)))),
                (self.fmin_entry, dict(value=lo)),
                (self.fmax_entry, dict(value=hi)),
                (self.target, dict(value=float(np.clip(s.target_db, *TARGET_RANGE)))),
                (self.target_entry, dict(value=s.target_db)),
                (self.mode, dict(value=s.mode)),
                (self.compare, dict(value=s.compare)),
                (self.compare_n, dict(value=_csv_numbers(s.compare_n))),
                (self.kmin_entry, dict(value=klo)),
                (self.kmax_entry, dict(value=khi)),
                (self.trend_c, dict(value=_csv_numbers(s.trend_dampings))),
                (self.clear_k, dict(disabled=s.k_selected is None)),
                (self.clear_pins, dict(disabled=not s.pinned)),
            ]
            options = self._stage_options(s.n)
            if options != self.stages.options:
                self.stages.options = options
            updates.append((self.stages, dict(value=[v for v in s.stages if v < s.n])))
            for widget, values in updates:
                changed = {k: v for k, v in values.items() if getattr(widget, k) != v}
                if changed:
                    widget.param.update(**changed)
                if "value_throttled" in widget.param:
                    push_throttled(widget)
            if per_stage:  # the table is hidden in uniform mode: no frame to build and compare
                table = table_frame(s)
                if not table.equals(self.table.value):
                    self.table.value = table
            if self.table.visible != per_stage:
                self.table.visible = per_stage
        finally:
            self._syncing = False
