"""Measured transmissibility: the file over the model, the fit with its table and its residual,
the robustness histogram.

* Upload a CSV or a universal file (dataset 58) of one stage's |X/Y0|
  (:class:`stm_vis_app.measured_inputs.MeasuredInputs` reads it).
* The Bode plot shows the design's curve for that stage, the measured points and the fitted
  model (``vis_core.fit_transmissibility``); the table gives every fitted constant ± its standard
  error and 95 % interval, the damping model chosen and by what margin (AIC), and the residual.
* The residual plot under it (same frequency axis) shows measured − fitted in dB at every line
  the fit used, and, hollow and grey, at the lines it left out (coherence γ² < 0.5). dB rather
  than the normalised residual: a builder reads "the model is 3 dB low at the second mode" off
  it directly, and a pattern over frequency (a mode the model misses) shows as well in either;
  the normalised residual's rms is in the table.
* The histogram is one metric over ``vis_core.monte_carlo``'s draws of K and C/η around the
  fitted stack (the design when nothing is measured): the isolation frequency at the sidebar's
  target, the main peak's frequency, or the gap rms on the budget tab's floor and head, with the
  nominal stack's value and the requirement as lines. The summary gives the 5/50/95 % quantiles
  of every metric and the probability of meeting the page's requirement (:func:`requirement_of`)
  with Wilson's 95 % interval.
"""

from __future__ import annotations

import html

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, DataRange1d, Label, Span
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app import a11y, coerce, wording
from stm_vis_app.bindings import close_all, entry_binding, field_binding, number_entry, watch_upload
from stm_vis_app.compat import on_click
from stm_vis_app.floor_inputs import floor_of
from stm_vis_app.measured_inputs import DAMPING_CHOICES, DISTRIBUTIONS, MeasuredInputs
from stm_vis_app.safety import safe
from stm_vis_app.views.budget import CSS, label
from stm_vis_app.views.legends import legend_below
from stm_vis_app.views.messages import MessagePane
from stm_vis_app.views.registry import Tab, View, register_tab, register_view
from stm_vis_app.wording import number as num

#: Frequencies of the model curves when nothing is measured [Hz].
MODEL_FREQ_HZ = np.logspace(0, 4, 400)
HIST_BINS = 40
#: rms miss [dB] of a fit beyond which the page says the design is not the stack measured: a
#: transfer function measured with a few averages scatters by well under 1 dB, so a 3 dB (×1.4)
#: rms miss is the model's shape, not noise.
MISFIT_DB = 3.0
#: The histogram's metrics: link value → (RobustnessResult attribute, scale to the unit shown,
#: the metric's name, unit).
METRICS = {
    "isolation": ("isolation_frequency_hz", 1.0, "isolation frequency", "Hz"),
    "peak": ("main_peak_hz", 1.0, "main peak frequency", "Hz"),
    "gap": ("gap_rms_m", 1e12, "gap rms", "pm"),
}
#: Lines of lower coherence are left out of the fit (vis_core.model_fit's default, used here).
MIN_COHERENCE = vc.model_fit.DEFAULT_MIN_COHERENCE


def requirement_of(metric: str, target_db: float, floor, head_f0_hz: float, head_q: float, target_pm: float):
    """The page's own requirement that judges ``metric``.

    The gap rms: the budget tab's gap-noise target on its floor with its head. The isolation
    frequency (and the main peak, which no requirement of the page judges): the sidebar's target
    attenuation at and above a tenth of the budget tab's head resonance, the paper's 10× rule
    (−120 dB at and above 800 Hz for its 8 kHz head), i.e. an isolation frequency at the target
    of at most f0/10.
    """
    if metric == "gap":
        return vc.GapNoiseRequirement(floor, head_f0_hz, head_q, target_pm * 1e-12)
    return vc.AttenuationRequirement(freq_hz=head_f0_hz / vc.constants.PAPER_HEAD_FACTOR, attenuation_db=-target_db)


def requirement_source(metric: str, head_f0_hz: float) -> str:
    """Where the requirement comes from, in words (beside the probability)."""
    if metric == "gap":
        return "the budget tab's gap-noise target, floor and head"
    why = " (the main peak has no requirement of its own)" if metric == "peak" else ""
    return (f"the sidebar's target attenuation at and above a tenth of the budget tab's {wording.hz(head_f0_hz)} head "
            f"resonance, the paper's 10× rule{why}")


def histogram_of(values) -> tuple[np.ndarray, np.ndarray]:
    """(counts, edges) of the finite values: HIST_BINS equal bins over their range (the axis is
    linear, so equal widths keep a bar's height its density)."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return np.zeros(0), np.zeros(1)
    lo, hi = x.min(), x.max()
    edges = np.linspace(lo, hi if hi > lo else lo * 1.01 + 1e-9, HIST_BINS + 1)
    return np.histogram(x, edges)


def compute_measured(inputs) -> dict:
    """The fit, its residual and the Monte Carlo of one set of inputs (pure; runs in the worker pool).

    ``inputs``: the measurement, the fit's damping model, elements and stage, the design, the
    spread (K %, C/η %, distribution), the draws, and what the histogram judges: (metric, the
    sidebar's target [dB], the budget tab's floor, head f0 [Hz], head Q, gap target [pm]).
    """
    m, damping, elements, stage, stack, (k_pct, c_pct, dist), draws, (metric, target_db, *budget) = inputs
    floor, head_f0_hz, head_q, target_pm = budget
    out: dict = {"error": "", "fit": None, "measurement": m, "metric": metric}
    index = -1 if stage == -1 else stage - 1
    if index >= stack.n:
        out["error"] = (f"stage measured cannot be {stage}: it takes a stage from 1 to {stack.n} "
                        "(the design's number of stages), or −1 for the top.")
        index = -1
    freq = MODEL_FREQ_HZ
    if m is not None:
        lo, hi = float(m.freq_hz[0]), float(m.freq_hz[-1])
        freq = np.logspace(np.log10(lo / 1.5), np.log10(hi * 1.5), 400)
        if not out["error"]:
            try:
                out["fit"] = vc.fit_transmissibility(m, stack, damping=damping, elements=elements, stage=index,
                                                     min_coherence=MIN_COHERENCE)
            except (vc.StackValueError, ValueError) as exc:
                out["error"] = f"The fit could not be made: {str(exc)[:300]}"
    fit = out["fit"]
    out["freq"] = freq
    out["design_db"] = vc.transmissibility_db(stack, freq, index)
    out["fit_db"] = fit.model_curve_db(freq) if fit is not None else None
    out["residual"], out["left_out"] = residual_data(m, fit)
    req = requirement_of(metric, target_db, *budget)
    mc = vc.monte_carlo(fit.to_stack() if fit is not None else stack, vc.ParameterSpread(k_pct, c_pct, dist), req,
                        draws=draws, seed=0, floor=floor, head_f0_hz=head_f0_hz, head_q=head_q, isolation_db=target_db)
    out["mc"] = mc
    # where the requirement's line goes on the histogram's axis (none for the main peak)
    out["requirement_line"] = target_pm if metric == "gap" else req.freq_hz if metric == "isolation" else float("nan")
    attr, scale = METRICS[metric][:2]
    out["hist"] = histogram_of(np.asarray(getattr(mc, attr), dtype=float) * scale)
    return out


def residual_data(m, fit) -> tuple[dict, dict]:
    """Columns of the residual plot: measured − fitted [dB] at the lines fitted, and at the lines
    the fit left out (their coherence below MIN_COHERENCE; lines of zero magnitude are not drawn)."""
    empty = dict(f=np.zeros(0), db=np.zeros(0))
    if m is None or fit is None:
        return empty, dict(empty)
    used = dict(f=np.asarray(fit.freq_hz, dtype=float), db=np.asarray(fit.residual_db, dtype=float))
    out = ~np.isin(m.freq_hz, fit.freq_hz) & (m.magnitude > 0)
    if not out.any():
        return used, dict(empty)
    f_out = np.asarray(m.freq_hz[out], dtype=float)
    db_out = 20 * np.log10(m.magnitude[out]) - fit.model_curve_db(f_out)
    keep = np.isfinite(db_out)
    return used, dict(f=f_out[keep], db=db_out[keep])


@register_view
class MeasuredView(View):
    name = "measured"
    tab = "measured"
    stage = 1
    order = 10
    reads = ("measured", "design.stack", "view.target_db", "floor")

    @staticmethod
    def inputs(s):
        p, f = s.measured, s.floor
        return (p.measurement, p.fit_damping, p.fit_elements, p.stage, s.design.stack,
                (p.stiffness_pct, p.damping_pct, p.distribution), p.draws,
                (p.metric, s.view.target_db, floor_of(f.values()), f.head_f0_hz, f.head_q, f.target_pm))

    compute = staticmethod(compute_measured)

    def __init__(self, session):
        super().__init__(session)
        p = self.part = self.state.measured
        w = pn.widgets
        box = dict(sizing_mode="stretch_width", margin=(2, 8))
        half = dict(width=145, margin=(2, 8))
        self.csv_upload = w.FileInput(accept=".csv,.txt,text/csv", css_classes=["upload-transmissibility-csv"], **box,
                                      **a11y.hidden_label("upload a measured transmissibility (CSV)"))
        self.uff_upload = w.FileInput(accept=".uff,.unv,.txt", css_classes=["upload-transmissibility-uff"], **box,
                                      **a11y.hidden_label("upload a measured transmissibility (universal file, dataset 58)"))
        self.widgets = {
            "stage": number_entry(p.stage, label="stage measured (−1 = top)", css_classes=["ctl-measured-stage"], **half),
            "fit_elements": w.Select(label="fitted constants", options={"one K, C/η for all": "shared", "per element": "each"},
                                     value=p.fit_elements, css_classes=["ctl-measured-elements"], **half),
            "fit_damping": w.Select(label="damping model", options=list(DAMPING_CHOICES), value=p.fit_damping,
                                    css_classes=["ctl-measured-damping"], **box),
            "stiffness_pct": number_entry(p.stiffness_pct, label="K spread [%]", css_classes=["ctl-mc-k"], **half),
            "damping_pct": number_entry(p.damping_pct, label="C/η spread [%]", css_classes=["ctl-mc-c"], **half),
            "distribution": w.Select(label="distribution", options=list(DISTRIBUTIONS), value=p.distribution,
                                     css_classes=["ctl-mc-dist"], **half),
            "draws": number_entry(p.draws, label="draws", css_classes=["ctl-mc-draws"], **half),
            "metric": w.Select(label="histogram of", options={f"{name} [{unit}]": key for key, (_, _, name, unit)
                                                              in METRICS.items()},
                               value=p.metric, css_classes=["ctl-mc-metric"], **box),
        }
        numbers = ("stage", "stiffness_pct", "damping_pct", "draws")  # text entries: a refusal names what was typed
        self.bindings = [(entry_binding if name in numbers else field_binding)(widget, p, name)
                         for name, widget in self.widgets.items()]
        self.use = w.Button(label="Use the fitted values", color="primary", disabled=True,
                            css_classes=["btn-use-fit"], **box)
        self.message = MessagePane("msg-measured", "danger", margin=(2, 8))
        self.fit_table = pn.pane.HTML("", css_classes=["measured-fit-table"], stylesheets=[CSS], sizing_mode="stretch_width",
                                      margin=(4, 8))
        self.mc_summary = pn.pane.HTML("", css_classes=["measured-mc-summary"], stylesheets=[CSS],
                                       sizing_mode="stretch_width", margin=(4, 8))
        watch_upload(self.csv_upload, safe(p, lambda data, name: p.load_file(data, name, "csv"),
                                           "reading the transmissibility file"))
        watch_upload(self.uff_upload, safe(p, lambda data, name: p.load_file(data, name, "uff"), "reading the universal file"))
        on_click(self.session, self.use, p, self.use_fit, "using the fitted values")
        self.remove = w.Button(label="Remove the measurement", disabled=p.measurement is None,
                               css_classes=["btn-remove-measurement"], **box)
        on_click(self.session, self.remove, p, p.clear_file, "removing the measurement")
        self._watcher = p.param.watch(lambda *e: self.message.show(p.error), ["error", "error_count"])
        self._fit = None
        self._build_figures()

    @property
    def errors(self) -> int:
        return self.part.error_count

    def _build_figures(self) -> None:
        tools = "pan,wheel_zoom,box_zoom,reset,save"
        self.bode = figure(name="measured-bode-fig", height=330, x_axis_type="log", sizing_mode="stretch_width", tools=tools,
                           x_axis_label="frequency [Hz]", y_axis_label="|X/Y₀| [dB]", min_border_left=60)
        self.bode.title.text = "Measured transmissibility over the model"
        self.design_src = ColumnDataSource(dict(f=[], db=[]), name="measured-design-src")
        self.meas_src = ColumnDataSource(dict(f=[], db=[]), name="measured-points-src")
        self.fit_src = ColumnDataSource(dict(f=[], db=[]), name="measured-fit-src")
        self.bode.line("f", "db", source=self.design_src, line_color="#888888", line_width=2, line_dash="dashed",
                       legend_label="design (model)")
        self.bode.scatter("f", "db", source=self.meas_src, size=4, color="#1f3b73", legend_label="measured")
        self.bode.line("f", "db", source=self.fit_src, line_color="#c2185b", line_width=2.5, legend_label="fitted model")
        self.resid = figure(name="measured-resid-fig", height=210, x_axis_type="log", x_range=self.bode.x_range,
                            sizing_mode="stretch_width", tools=tools, x_axis_label="frequency [Hz]",
                            y_axis_label="measured − fitted [dB]", min_border_left=60)
        self.resid.title.text = "Residual of the fit"
        self.resid.add_layout(Span(location=0, dimension="width", line_color="#888888", line_width=1.5))
        self.resid_src = ColumnDataSource(dict(f=[], db=[]), name="measured-resid-src")
        self.left_out_src = ColumnDataSource(dict(f=[], db=[]), name="measured-left-out-src")
        fitted = self.resid.scatter("f", "db", source=self.resid_src, size=4, color="#1f3b73", legend_label="lines fitted")
        # the y axis follows the lines fitted: the lines left out scatter by the analyser's own noise
        # (tens of dB), which would flatten the residual the fit is judged by (those beyond are cut)
        self.resid.y_range = DataRange1d(renderers=[fitted], range_padding=0.15)
        self.resid.scatter("f", "db", source=self.left_out_src, size=5, line_color="#8c959f", fill_color=None,
                           legend_label=f"left out: γ² < {num(MIN_COHERENCE)}")
        #: said on the empty plot (screen units: 12 px in from the frame's left, 40 px up from its foot)
        self.resid_note = Label(x=12, y=40, x_units="screen", y_units="screen", text="", text_font_size="11pt",
                                text_color="#57606a")
        self.resid.add_layout(self.resid_note)
        self.hist = figure(name="measured-hist-fig", height=280, sizing_mode="stretch_width", tools=tools,
                           x_axis_label="isolation frequency [Hz]", y_axis_label="draws", min_border_left=60)
        self.hist.title.text = "Monte Carlo: isolation frequency"  # a longer title was cut on a phone
        self.hist_src = ColumnDataSource(dict(left=[], right=[], top=[]), name="measured-hist-src")
        self.hist.quad(left="left", right="right", top="top", bottom=0, source=self.hist_src, fill_color="#4c78a8",
                       line_color="white", legend_label="Monte Carlo draws")
        # the nominal value and the requirement as segments from 0 to the tallest bar: glyphs, not
        # Spans, so that the x axis always reaches them
        self.nominal_src = ColumnDataSource(dict(x=[], top=[]), name="measured-hist-nominal-src")
        self.required_src = ColumnDataSource(dict(x=[], top=[]), name="measured-hist-required-src")
        self.hist.segment(x0="x", x1="x", y0=0, y1="top", source=self.nominal_src, line_color="#c2185b", line_width=2,
                          legend_label="nominal stack")
        required = self.hist.segment(x0="x", x1="x", y0=0, y1="top", source=self.required_src, line_color="#1a7f37",
                                     line_width=2, line_dash="dashed", legend_label="requirement")
        for fig in (self.bode, self.resid, self.hist):
            fig.toolbar.logo = None
            legend_below(fig)  # inside, the histogram's legend covered its bars
        #: hidden with its line (the main peak has no requirement)
        self.required_item = next(i for i in self.hist.legend[0].items if required in i.renderers)

    def use_fit(self) -> bool:
        fit = self._fit
        if fit is None:
            self.part.refuse("Upload a measured transmissibility first: there is no fit to use.")
            return False
        s = fit.to_stack()
        d = self.state.design
        # the fitted numbers as the table and the link show them: 3 significant digits, inside their
        # standard errors (the masses are the design's own, kept as they were)
        return d.submit(mode="per stage", n=s.n, masses=list(map(float, s.masses)), **coerce.readable(dict(
            stiffnesses=list(map(float, s.stiffnesses)), dampings=list(map(float, s.dampings)),
            loss_factors=list(map(float, s.loss_factors)))))

    def draw(self, r: dict) -> None:
        for b in self.bindings:
            b.sync()
        self.message.show(r["error"] or self.part.error)
        m, fit = r["measurement"], r["fit"]
        self._fit = fit
        self.design_src.data = dict(f=r["freq"], db=r["design_db"])
        if m is not None:
            self.meas_src.data = dict(f=m.freq_hz, db=20 * np.log10(m.magnitude))
        else:
            self.meas_src.data = dict(f=[], db=[])
        self.fit_src.data = dict(f=r["freq"], db=r["fit_db"]) if fit is not None else dict(f=[], db=[])
        self.resid_src.data = r["residual"]
        self.left_out_src.data = r["left_out"]
        self.resid_note.text = "" if fit is not None else (
            "Nothing measured yet." if m is None else "No fit: see the message.")  # short: a phone's frame is ~280 px
        mc, metric = r["mc"], r["metric"]
        attr, scale, name, unit = METRICS[metric]
        counts, edges = r["hist"]
        self.hist_src.data = dict(left=edges[:-1], right=edges[1:], top=counts)
        top = float(max(counts.max(), 1)) if counts.size else 1.0
        nominal = mc.nominal.get(attr, np.nan) * scale
        self.nominal_src.data = dict(x=[nominal], top=[top]) if np.isfinite(nominal) else dict(x=[], top=[])
        req = r["requirement_line"]
        self.required_src.data = dict(x=[req], top=[top]) if np.isfinite(req) else dict(x=[], top=[])
        self.required_item.visible = bool(np.isfinite(req))
        self.hist.title.text = f"Monte Carlo: {name}"
        self.hist.xaxis.axis_label = f"{name} [{unit}]"
        self.use.disabled = fit is None
        self.remove.disabled = m is None
        self.fit_table.object = self._fit_html(m, fit)
        self.mc_summary.object = self._mc_html(mc, fit is not None, metric)

    def _fit_html(self, m, fit) -> str:
        if m is None:
            return ("<div class='ftt'><table><tr><td class='note'>No measurement yet. CSV: <code>frequency_Hz, "
                    "magnitude_dB</code> (or <code>magnitude</code> linear), optional <code>phase_deg</code> and "
                    "<code>coherence</code>; or a universal file, dataset 58.</td></tr></table></div>")
        rows = [f"<tr><td>measurement</td><td class='num'>{html.escape(self.part.file_name)}: {m.freq_hz.size} lines, "
                f"{num(m.freq_hz[0])}–{num(m.freq_hz[-1])} Hz</td></tr>"]
        if fit is None:
            return f"<div class='ftt'><table>{''.join(rows)}</table></div>"
        rows.append("<tr><th>parameter</th><th>value ± standard error (95 % interval)</th></tr>")
        for rec in fit.to_records():
            unit = html.escape("" if rec["unit"] in (None, "-") else rec["unit"])  # a loss factor has no unit
            rows.append(f"<tr><td>{html.escape(wording.fit_parameter(rec['name']))}</td><td class='num'>{num(rec['value'], 4)} ± {num(rec['stderr'], 2)} {unit}"
                        f" ({num(rec['ci_low'], 4)} to {num(rec['ci_high'], 4)})</td></tr>")
        sel = fit.selection
        if sel is not None:
            verdict = "the data prefer it" if sel.distinguishable else "both models are supported"
            rows.append(f"<tr><td>damping model ({sel.criterion})</td><td class='num'>{sel.chosen}: ΔAIC = {num(sel.delta_aic)}, "
                        f"{verdict}</td></tr>")
        else:
            rows.append(f"<tr><td>damping model</td><td class='num'>{fit.damping_model} (as chosen)</td></tr>")
        rows += residual_rows(fit)
        miss_db = float(np.sqrt(np.mean(np.asarray(fit.residual_db, dtype=float) ** 2)))
        warn = ""
        if miss_db > MISFIT_DB:
            warn = (f"<div class='fail measured-misfit'>The fitted model misses the measurement by {num(miss_db, 2)} dB rms: "
                    "the fit changes only K and C/η, so check that the design's number of stages and plate masses are "
                    "those of the stack measured (open a link of the stack as built, or set the per-stage masses under Controls).</div>")
        return (f"<div class='ftt measured-fit' data-model='{fit.damping_model}' data-miss-db='{miss_db:.4g}'><table>"
                f"{''.join(rows)}</table>{warn}</div>")

    def _mc_html(self, mc, fitted: bool, metric: str) -> str:
        lo, hi = mc.probability_interval
        centre = "the fitted stack" if fitted else "the design"
        q = (5, 50, 95)
        rows = []
        for name, values, unit in (
                (f"isolation frequency at {wording.target_label(mc.isolation_db)}", mc.isolation_frequency_hz, "Hz"),
                ("main peak frequency", mc.main_peak_hz, "Hz"), ("main peak height", mc.main_peak_db, "dB"),
                (f"gap rms on {html.escape(mc.floor_label)}", np.asarray(mc.gap_rms_m) * 1e12, "pm")):
            v = np.asarray(values, dtype=float)
            unbounded, missing = int(np.isinf(v).sum()), int(np.isnan(v).sum())
            v = v[np.isfinite(v)]
            cells = [f"{num(x, 4)}" for x in np.percentile(v, q)] if v.size else ["—"] * 3
            # quantiles of the draws that have a value; the others said, not drawn
            if unbounded:  # undamped: an infinite peak or rms
                name += f" (unbounded in {wording.count(unbounded, 'draw')})"
            if missing:  # a target never reached, no peak above 0 dB
                name += f" (none in {wording.count(missing, 'draw')})"
            rows.append(f"<tr><td>{name} [{unit}]</td>" + "".join(f"<td class='num'>{c}</td>" for c in cells) + "</tr>")
        return (f"<div class='ftt measured-mc' data-probability='{mc.probability:.6g}' data-metric='{metric}'><table>"
                f"<tr><td>Monte Carlo around {centre}</td><td>{mc.draws} draws, {html.escape(mc.spread.describe())}</td></tr>"
                f"<tr><td>P(meets {html.escape(mc.requirement)})<div class='note'>the requirement: "
                f"{html.escape(requirement_source(metric, mc.head_f0_hz))}</div></td>"
                f"<td class='num' style='width:45%'>{num(100 * mc.probability, 3)} % ± {num(100 * mc.probability_stderr, 2)} % "
                f"(Wilson 95 %: {num(100 * lo, 3)}–{num(100 * hi, 3)} %)</td></tr></table>"
                "<table class='measured-quantiles'><tr><th>over the draws</th><th class='num'>5 %</th>"
                f"<th class='num'>50 %</th><th class='num'>95 %</th></tr>{''.join(rows)}</table></div>")

    def panel(self) -> pn.Row:
        wd = self.widgets
        left = pn.Column(
            label("Measured transmissibility"), pn.pane.HTML("CSV", margin=(0, 8)), self.csv_upload,
            pn.pane.HTML("universal file (dataset 58)", margin=(0, 8)), self.uff_upload,
            pn.Row(wd["stage"], wd["fit_elements"]), wd["fit_damping"], self.use, self.remove,
            label("Robustness (Monte Carlo)"), pn.Row(wd["stiffness_pct"], wd["damping_pct"]),
            pn.Row(wd["distribution"], wd["draws"]), wd["metric"], self.message.pane,
            width=330,
        )
        plots = pn.Column(
            pn.Column(pn.pane.Bokeh(self.bode, sizing_mode="stretch_width"), css_classes=["plot-measured-bode"],
                      sizing_mode="stretch_width"),
            pn.Column(pn.pane.Bokeh(self.resid, sizing_mode="stretch_width"), css_classes=["plot-measured-resid"],
                      sizing_mode="stretch_width"),
            self.mc_summary,
            pn.Column(pn.pane.Bokeh(self.hist, sizing_mode="stretch_width"), css_classes=["plot-measured-hist"],
                      sizing_mode="stretch_width"),
            css_classes=["measured-plots"], sizing_mode="stretch_width")
        right = pn.Column(self.fit_table, plots, sizing_mode="stretch_width")
        from stm_vis_app.layout import responsive_row  # (layout imports the views)

        # stacked up to 1200 px: beside the inputs, a 1024 px screen left the fit table 360 px and cut its values
        return responsive_row(left, right, css_classes=["tab-measured"])

    def close(self) -> None:
        close_all(self.bindings)
        self.part.param.unwatch(self._watcher)


register_tab(Tab("measured", "Measured transmissibility", order=60, parts=(MeasuredInputs,),
                 layout=lambda views, session: views["measured"].panel()))


def residual_rows(fit) -> list[str]:
    """The fit's residual as two table rows, each number with what it means (a phone shows the
    meaning under the number): the normalised residual's rms and the reduced χ²."""
    hint = "<div class='hint'>{}</div>"  # small, grey, wrapping (budget.CSS)
    rms = float(np.sqrt(np.mean(np.asarray(fit.normalised_residual, dtype=float) ** 2)))
    rows = [f"<tr><td>normalised residual (rms)</td><td class='num'>{rms:.2f}" + hint.format(
        "residual ÷ each point's error (the coherence's weights scaled to the fit's scatter): about 1 by "
        "construction") + "</td></tr>"]
    points = f"{wording.count(fit.n_points, 'point')}, {wording.count(fit.dof, 'degree')} of freedom"
    if np.isfinite(fit.reduced_chi_square):
        chi2 = num(fit.reduced_chi_square) + hint.format(
            f"residual² ÷ the noise² the file's number of averages predicts: 1 when the model fits to within "
            f"that noise ({points})")
    else:
        chi2 = "not known" + hint.format(f"the file gives no number of averages ({points})")
    rows.append(f"<tr><td>reduced χ²</td><td class='num'>{chi2}</td></tr>")
    return rows
