"""The budget tab's measured tip–sample noise: an upload and how to read the file.

Under the floor, head and target inputs: a tunnel-current or z-signal noise spectrum (CSV), the
unit when the file gives none, the set-point current I0 [nA], the barrier height φ [eV] or the
decay constant 2κ [1/nm], and the band of both rms values [Hz]
(:class:`stm_vis_app.gap_noise_inputs.GapNoiseInputs` holds and checks them). The curve itself
and the rms line are the budget view's (stm_vis_app/views/budget.py). File names and header
text are shown as text, never markup.
"""

from __future__ import annotations

import panel as pn

from stm_vis_app import a11y, wording
from stm_vis_app import help as helptext
from stm_vis_app.bindings import close_all, entry_binding, field_binding, number_entry, watch_upload
from stm_vis_app.compat import on_click
from stm_vis_app.gap_noise_inputs import UNITS
from stm_vis_app.safety import safe
from stm_vis_app.views.budget import CSS, esc, label
from stm_vis_app.views.messages import MessagePane
from stm_vis_app.views.registry import View, register_view

NO_FILE_HTML = ("<div class='ftt note'>No noise file yet. CSV: <code>frequency_Hz, current_asd</code> with "
                "<code># unit: pA/sqrt(Hz)</code> (a tunnel current: give I0 below) or a z signal in "
                "<code>fm/sqrt(Hz)</code>, <code>m^2/Hz</code>.</div>")


@register_view
class GapNoiseInputsView(View):
    """The upload, the reading settings, the band and the file's summary of the GapNoiseInputs part."""

    name = "gapnoise-inputs"
    tab = "budget"
    stage = 0
    order = 25
    reads = ("gapnoise",)

    @staticmethod
    def inputs(s):
        g = s.gapnoise
        return tuple((k, v) for k, v in g.values().items() if k != "file_bytes")

    def __init__(self, session):
        super().__init__(session)
        p = self.part = self.state.gapnoise
        w = pn.widgets
        box = dict(sizing_mode="stretch_width", margin=(2, 8))
        half = dict(width=145, margin=(2, 8))
        self.help = w.TooltipIcon(value=helptext.CONTROLS["gap_noise"], margin=(6, 4, 0, 0), width=16,
                                  css_classes=["help-gap-noise"])
        self.upload = w.FileInput(accept=".csv,.txt,text/csv,text/plain", multiple=False, css_classes=["upload-gap-noise-csv"],
                                  **box, **a11y.hidden_label("upload a measured tip–sample noise spectrum (CSV)"))
        self.widgets = {
            "unit": w.Select(label="file: unit (if it gives none)", options=list(UNITS), value=p.unit,
                             css_classes=["ctl-gap-noise-unit"], **box),
            "setpoint_na": number_entry(p.setpoint_na, label="set-point I0 [nA]", placeholder="for a current",
                                        css_classes=["ctl-gap-noise-i0"], **half),
            "barrier_ev": number_entry(p.barrier_ev, label="barrier φ [eV]", css_classes=["ctl-gap-noise-phi"], **half),
            "decay_per_nm": number_entry(p.decay_per_nm, label="2κ [1/nm] (blank: from φ)", placeholder="from φ",
                                         css_classes=["ctl-gap-noise-2k"], **box),
            "band_low_hz": number_entry(p.band_low_hz, label="rms band from [Hz]", placeholder="overlap",
                                        css_classes=["ctl-gap-noise-lo"], **half),
            "band_high_hz": number_entry(p.band_high_hz, label="to [Hz]", placeholder="overlap",
                                         css_classes=["ctl-gap-noise-hi"], **half),
        }
        self.bindings = [(field_binding if name == "unit" else entry_binding)(widget, p, name)
                         for name, widget in self.widgets.items()]
        self.message = MessagePane("msg-gap-noise", "danger", margin=(2, 8))
        self.file_info = pn.pane.HTML(NO_FILE_HTML, css_classes=["gap-noise-file-info"], stylesheets=[CSS], **box)
        self.remove = w.Button(label="Remove the noise file", disabled=p.measurement is None,
                               css_classes=["btn-remove-gap-noise"], **box)
        watch_upload(self.upload, safe(p, p.load_file, "reading the noise file"))
        on_click(self.session, self.remove, p, p.clear_file, "removing the noise file")
        self._watcher = p.param.watch(lambda *e: self.message.show(p.error), ["error", "error_count"])

    def draw(self, _inputs) -> None:
        for b in self.bindings:
            b.sync()
        m = self.part.measurement
        self.remove.disabled = m is None
        if m is None:
            text = NO_FILE_HTML
        else:
            f = m.freq_hz
            lines = [f"file:  {self.part.file_name}", f"label: {m.label}", f"read:  {m.source}",
                     f"rows:  {f.size}, {wording.number(f[0], 6)}–{wording.number(f[-1], 6)} Hz",
                     f"gap:   {self._conversion(m)}"]
            lines += [f"# {n}" for n in m.notes[:8]]
            text = "<div class='fileinfo'>" + esc("\n".join(lines)) + "</div>"
        if self.file_info.object != text:
            self.file_info.object = text

    def _conversion(self, m) -> str:
        """How the file became gap motion, in the page's units (I0 in nA, 2κ in 1/nm)."""
        if m.quantity != "current":
            return "z signal taken as gap motion"
        p = self.part
        return (f"S_gap = S_I/(2κ·I0)², I0 = {wording.number(p.setpoint_na, 6)} nA, "
                f"2κ = {wording.number(p.decay_constant_per_m * 1e-9, 4)} 1/nm")

    def panel(self):
        """The pieces, in order, for the budget inputs' column (stm_vis_app/views/budget.py)."""
        heading = pn.Row(label("Measured tip–sample noise"), self.help, margin=0)
        return [heading, self.upload, self.widgets["unit"],
                pn.Row(self.widgets["setpoint_na"], self.widgets["barrier_ev"], margin=0), self.widgets["decay_per_nm"],
                pn.Row(self.widgets["band_low_hz"], self.widgets["band_high_hz"], margin=0),
                self.message.pane, self.file_info, self.remove]

    def close(self) -> None:
        close_all(self.bindings)
        self.part.param.unwatch(self._watcher)
