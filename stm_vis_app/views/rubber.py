"""Rubber from measurements: K from force–deflection pairs, C and η from a ring-down.

* Force–deflection CSV → vis_core.stiffness_from_load_deflection: K ± standard error, with the
  data and the fitted line F = K(δ − δ₀).
* Ring-down CSV (+ the oscillating mass) → the paper's two-point formula C = −(2M/t)·ln(X/X₀)
  (vis_core.damping_from_decay, first and last cycle) and the whole-record damped-sine fit
  (vis_core.fit_ringdown): C ± standard error, η ≈ 2ζ, f_d, dynamic K; the fitted envelope
  ±X₀e^{−σt} is drawn over the record.
* "Use in design" submits K and either C (viscous, the paper's model) or η (hysteretic) to the
  design; the result also becomes the search's "measured" rubber.

The files are read by the RubberInputs part (stm_vis_app/rubber_inputs.py); this view draws
what it holds.
"""

from __future__ import annotations

import html

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, Label
from bokeh.plotting import figure

from stm_vis_app import a11y, coerce
from stm_vis_app import measurement_files as mf
from stm_vis_app.bindings import close_all, entry_binding, field_binding, number_entry, watch_upload
from stm_vis_app.compat import on_click
from stm_vis_app.rubber_inputs import FROM_HEADER, RubberInputs
from stm_vis_app.safety import safe
from stm_vis_app.views.budget import CSS, label
from stm_vis_app.views.legends import legend_below
from stm_vis_app.views.messages import MessagePane
from stm_vis_app.views.registry import Tab, View, register_tab, register_view
from stm_vis_app.wording import number as num


def use_in_design(state) -> bool:
    """Submit the measured K and C (or η) to the design (every stage in per-stage mode)."""
    m = state.rubber.measured()
    if m is None:
        state.rubber.refuse("Upload a force–deflection or ring-down file first.")
        return False
    d = state.design
    # a fit's 16 digits, as their boxes and the link will show them (3 significant digits, well
    # inside the fit's standard error)
    m = coerce.readable({k: m[k] for k in ("stiffness", "damping", "loss_factor")})
    changes = dict(stiffness=m["stiffness"], damping=m["damping"], loss_factor=m["loss_factor"])
    if d.mode == "per stage":
        n = d.n
        changes.update(stiffnesses=[m["stiffness"]] * n, dampings=[m["damping"]] * n, loss_factors=[m["loss_factor"]] * n)
    return d.submit(**changes)


@register_view
class RubberView(View):
    name = "rubber"
    tab = "rubber"
    stage = 1
    order = 10
    reads = ("rubber",)

    @staticmethod
    def inputs(s):
        r = s.rubber
        return (id(r.stiffness_fit), id(r.ringdown_fit), r.damping_model, r.linked_stiffness, r.linked_damping,
                r.linked_loss_factor, r.force_unit, r.deflection_unit, r.through_origin, r.time_unit, r.ring_mass)

    def __init__(self, session):
        super().__init__(session)
        r = self.part = self.state.rubber
        w = pn.widgets
        box = dict(sizing_mode="stretch_width", margin=(2, 8))
        self.load_upload = w.FileInput(accept=".csv,.txt,text/csv", css_classes=["upload-load-deflection"], **box,
                                       **a11y.hidden_label("upload a load–deflection file (CSV)"))
        self.force_unit = w.Select(label="force unit", options=[FROM_HEADER, *mf.FORCE_UNITS], value=r.force_unit,
                                   css_classes=["ctl-force-unit"], **box)
        self.defl_unit = w.Select(label="deflection unit", options=[FROM_HEADER, *mf.LENGTH_UNITS], value=r.deflection_unit,
                                  css_classes=["ctl-deflection-unit"], **box)
        self.through_origin = w.Checkbox(label="force the line through (0, 0) (the paper's K = F/δ)", value=r.through_origin,
                                         css_classes=["ctl-through-origin"], **box)
        self.ring_upload = w.FileInput(accept=".csv,.txt,text/csv", css_classes=["upload-ringdown"], **box,
                                       **a11y.hidden_label("upload a ring-down file (CSV)"))
        self.time_unit = w.Select(label="time unit", options=[FROM_HEADER, *mf.TIME_UNITS], value=r.time_unit,
                                  css_classes=["ctl-time-unit"], **box)
        self.ring_mass = number_entry(r.ring_mass, label="oscillating mass M [kg]", css_classes=["ctl-ringdown-mass"], **box)
        self.damping_model = w.RadioButtonGroup(options={"use C (viscous, paper)": "viscous", "use η (hysteretic)": "hysteretic"},
                                                value=r.damping_model, css_classes=["ctl-measured-model"], color="primary",
                                                variant="outline", **box)
        self.use = w.Button(label="Use in design", color="primary", disabled=True, css_classes=["btn-use-rubber"], **box)
        self.message = MessagePane("msg-rubber", "danger", margin=(2, 8))
        self.results = pn.pane.HTML("", css_classes=["rubber-results"], stylesheets=[CSS], sizing_mode="stretch_width",
                                    margin=(4, 8))
        self.bindings = [field_binding(self.force_unit, r, "force_unit"), field_binding(self.defl_unit, r, "deflection_unit"),
                         field_binding(self.through_origin, r, "through_origin"), field_binding(self.time_unit, r, "time_unit"),
                         entry_binding(self.ring_mass, r, "ring_mass"), field_binding(self.damping_model, r, "damping_model")]
        self._build_figures()
        watch_upload(self.load_upload, safe(r, r.load_file, "reading the force–deflection file"))
        watch_upload(self.ring_upload, safe(r, r.ring_file, "reading the ring-down file"))
        on_click(self.session, self.use, r, lambda: use_in_design(self.state), "using the measured rubber")
        self._watcher = r.param.watch(lambda *e: self.message.show(r.error), ["error", "error_count"])

    @property
    def errors(self) -> int:
        return self.part.error_count

    def _build_figures(self) -> None:
        tools = "pan,wheel_zoom,box_zoom,reset,save"
        self.load_fig = figure(name="rubber-load-fig", height=280, sizing_mode="stretch_width", tools=tools,
                               x_axis_label="deflection δ [mm]", y_axis_label="force F [N]", min_border_left=60)
        self.load_fig.title.text = "Force–deflection: data and Hooke's-law fit"
        self.load_src = ColumnDataSource(dict(x=[], y=[]), name="rubber-load-src")
        self.load_fit_src = ColumnDataSource(dict(x=[], y=[]), name="rubber-load-fit-src")
        self.load_fig.scatter("x", "y", source=self.load_src, size=7, color="#1f3b73", legend_label="measured")
        self.load_fig.line("x", "y", source=self.load_fit_src, line_color="#c2185b", line_width=2, legend_label="fit")
        self.ring_fig = figure(name="rubber-ring-fig", height=280, sizing_mode="stretch_width", tools=tools,
                               x_axis_label="time [s]", y_axis_label="displacement [file units]", min_border_left=60)
        self.ring_fig.title.text = "Ring-down: record and fitted envelope ±X₀e^(−σt)"
        self.ring_src = ColumnDataSource(dict(t=[], x=[]), name="rubber-ring-src")
        self.ring_env_src = ColumnDataSource(dict(t=[], upper=[], lower=[]), name="rubber-ring-env-src")
        self.ring_peaks_src = ColumnDataSource(dict(t=[], a=[]), name="rubber-ring-peaks-src")
        self.ring_fig.line("t", "x", source=self.ring_src, line_color="#1f3b73", line_width=1.2, legend_label="record")
        self.ring_fig.line("t", "upper", source=self.ring_env_src, line_color="#c2185b", line_width=2, legend_label="fit envelope")
        self.ring_fig.line("t", "lower", source=self.ring_env_src, line_color="#c2185b", line_width=2)
        self.ring_fig.scatter("t", "a", source=self.ring_peaks_src, size=6, color="#ff7f0e", legend_label="cycle amplitudes")
        # until a file is read, a plot says what it waits for instead of a legend of nothing
        self.placeholders = {}
        for fig, what in ((self.load_fig, "No force–deflection file yet:\nchoose one on the left\n(columns force_N, deflection_mm)."),
                          (self.ring_fig, "No ring-down record yet:\nchoose one on the left\n(columns time_s, displacement_um).")):
            fig.toolbar.logo = None
            legend_below(fig)  # inside, the ring-down's legend covered the record
            fig.legend.visible = False
            note = Label(x=12, y=12, x_units="screen", y_units="screen", text=what, text_font_size="9.5pt",
                         text_color="#57606a", name="rubber-placeholder")
            fig.add_layout(note)
            self.placeholders[fig] = note
        self._drawn_fits = (None, None)

    def _show_data(self, fig, has_data: bool) -> None:
        fig.legend.visible = has_data
        self.placeholders[fig].visible = not has_data

    def draw(self, _inputs) -> None:
        r = self.part
        for b in self.bindings:
            b.sync()
        k, fit = r.stiffness_fit, r.ringdown_fit
        if (k, fit) != self._drawn_fits:
            self._drawn_fits = (k, fit)
            self._show_data(self.load_fig, k is not None)
            self._show_data(self.ring_fig, fit is not None)
            if k is not None:
                t = r.load_table
                d_mm = t.y * 1e3
                self.load_src.data = dict(x=d_mm, y=t.x)
                xs = np.array([min(0.0, d_mm.min()), d_mm.max() * 1.05])
                self.load_fit_src.data = dict(x=xs, y=k.stiffness * (xs * 1e-3 - k.offset_m))
            if fit is not None:
                t = r.ring_table
                scale = mf.ANY_UNITS[t.units[1]]  # drawn in the file's own unit
                y = t.y / scale
                self.ring_src.data = dict(t=t.x, x=y)
                offset = float(np.median(y))
                amps = fit.peak_amplitudes / scale
                a0 = float(np.exp(np.log(amps[0]) + fit.decay_rate * fit.peak_times[0]))
                env = a0 * np.exp(-fit.decay_rate * t.x)
                self.ring_env_src.data = dict(t=t.x, upper=offset + env, lower=offset - env)
                self.ring_peaks_src.data = dict(t=fit.peak_times, a=offset + amps)
                self.ring_fig.yaxis.axis_label = f"displacement [{t.units[1]}]"
        self._render()

    def _render(self) -> None:
        r = self.part
        k, fit = r.stiffness_fit, r.ringdown_fit
        rows = []
        if k is not None:
            rows.append(f"<tr><td>K (force–deflection, {k.n_points} pairs, {html.escape(r.load_name)})</td>"
                        f"<td class='num'>{num(k.stiffness, 4)} ± {num(k.stderr, 2)} N/m</td></tr>")
            rows.append(f"<tr><td>fit: R², seating offset δ₀</td><td class='num'>{k.r_squared:.5f}, {num(k.offset_m * 1e6)} µm</td></tr>")
        if fit is not None:
            rows.append(f"<tr><td>C, whole-record damped-sine fit ({fit.n_samples} samples, {html.escape(r.ring_name)})</td>"
                        f"<td class='num'>{num(fit.damping, 4)} ± {num(fit.damping_stderr, 2)} N·s/m</td></tr>")
            rows.append(f"<tr><td>C, paper's formula −(2M/t)·ln(X/X₀), first and last cycle</td>"
                        f"<td class='num'>{num(r.paper_c, 4)} N·s/m</td></tr>")
            rows.append(f"<tr><td>η ≈ 2ζ (ζ = {num(fit.damping_ratio)}); log decrement δ</td>"
                        f"<td class='num'>{num(fit.loss_factor, 4)}; {num(fit.log_decrement, 4)}</td></tr>")
            rows.append(f"<tr><td>ring frequency f_d; dynamic K = M(ω_d² + σ²)</td>"
                        f"<td class='num'>{num(fit.damped_frequency_hz, 4)} Hz; {num(fit.stiffness, 4)} N/m</td></tr>")
        m = r.measured()
        if k is None and fit is None and m is not None:
            rows.append(f"<tr><td>measured values from the link (the files are not in a link)</td><td class='num'>"
                        f"K {num(m['stiffness'], 4)} N/m, C {num(m['damping'], 4)} N·s/m, η {num(m['loss_factor'], 4)}</td></tr>")
        if not rows:
            rows.append("<tr><td class='note'>No measurement yet. Force–deflection CSV: <code>force_N, deflection_mm</code>; "
                        "ring-down CSV: <code>time_s, displacement_um</code> (any displacement unit; only ratios matter).</td></tr>")
        attrs = ""
        if m is not None:
            attrs = f" data-k='{m['stiffness']:.8g}' data-c='{m['damping']:.8g}' data-eta='{m['loss_factor']:.8g}'"
        self.results.object = f"<div class='ftt'{attrs}><table>{''.join(rows)}</table></div>"
        self.use.disabled = m is None

    def panel(self) -> pn.Row:
        left = pn.Column(
            label("Force–deflection pairs (CSV)"), self.load_upload, self.force_unit, self.defl_unit, self.through_origin,
            label("Ring-down record (CSV)"), self.ring_upload, self.time_unit, self.ring_mass,
            label("Use the measured rubber"), self.damping_model, self.use, self.message.pane,
            width=320,
        )
        plots = pn.Column(
            pn.Column(pn.pane.Bokeh(self.load_fig, sizing_mode="stretch_width"), css_classes=["plot-rubber-load"],
                      sizing_mode="stretch_width"),
            pn.Column(pn.pane.Bokeh(self.ring_fig, sizing_mode="stretch_width"), css_classes=["plot-rubber-ringdown"],
                      sizing_mode="stretch_width"),
            sizing_mode="stretch_width")
        right = pn.Column(self.results, plots, sizing_mode="stretch_width")
        return pn.Row(left, right, sizing_mode="stretch_width", css_classes=["tab-rubber"])

    def close(self) -> None:
        close_all(self.bindings)
        self.part.param.unwatch(self._watcher)


register_tab(Tab("rubber", "Rubber from measurements", order=30, parts=(RubberInputs,),
                 layout=lambda views, session: views["rubber"].panel()))

