"""Export and import: curves / surface / peak trend as CSV, the design as JSON (loadable back).

Plots themselves are saved as PNG with each Bokeh plot's toolbar save tool and plotly's
camera button. The URL always carries the design (pn.state.location.sync in main.py).
"""

from __future__ import annotations

import csv
import io

import numpy as np
import panel as pn

from app.safety import safe
from app.views.bode import curves_for
from app.views.peaks import trend_for
from app.views.surface import surface_data

CSV_FORMAT = "%.10g"


def _header_lines(state) -> list[str]:
    return [f"# stm-vis export; design: {state.stack!r}", f"# preset: {state.preset}"]


def curves_csv(state) -> str:
    """Every Bode curve shown, one column pair (dB, deg) per curve, on the shared frequency grid."""
    curves = curves_for(state)
    out = io.StringIO()
    for line in _header_lines(state):
        out.write(line + "\n")
    w = csv.writer(out, lineterminator="\n")
    header = ["f [Hz]"]
    for c in curves:
        header += [f"{c.label} [dB]", f"{c.label} phase [deg]"]
    w.writerow(header)
    cols = [curves[0].freq_hz]
    for c in curves:
        cols += [c.magnitude_db, c.phase_deg]
    for row in np.column_stack(cols):
        w.writerow([CSV_FORMAT % v for v in row])
    return out.getvalue()


def surface_csv(state) -> str:
    """The surface as a matrix: first row the frequencies [Hz], first column K [N/m], cells dB."""
    d = surface_data(state)
    out = io.StringIO()
    for line in _header_lines(state):
        out.write(line + "\n")
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["K [N/m] \\ f [Hz]"] + [CSV_FORMAT % f for f in d["f"]])
    for k, row in zip(d["k"], d["db"]):
        w.writerow([CSV_FORMAT % k] + [CSV_FORMAT % v for v in row])
    return out.getvalue()


def peaks_csv(state) -> str:
    t = trend_for(state)
    out = io.StringIO()
    for line in _header_lines(state):
        out.write(line + "\n")
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["K [N/m]"] + [f"f_M at C={c:g} N·s/m [Hz]" for c in t.dampings])
    for j, k in enumerate(t.stiffness):
        w.writerow([CSV_FORMAT % k] + [CSV_FORMAT % t.peak_frequencies_hz[i, j] for i in range(len(t.dampings))])
    return out.getvalue()


class ExportView:
    def __init__(self, state):
        self.state = state
        s = state

        def text_file(fn):
            return safe(s, lambda: io.StringIO(fn(s)), "the export")

        common = dict(sizing_mode="stretch_width", margin=(2, 8))
        self.curves = pn.widgets.FileDownload(callback=text_file(curves_csv), filename="stm-vis-bode.csv",
                                              label="Bode curves (CSV)", css_classes=["dl-curves-csv"], **common)
        self.surface = pn.widgets.FileDownload(callback=text_file(surface_csv), filename="stm-vis-surface.csv",
                                               label="Surface K × f (CSV)", css_classes=["dl-surface-csv"], **common)
        self.peaks = pn.widgets.FileDownload(callback=text_file(peaks_csv), filename="stm-vis-peaks.csv",
                                             label="Peak trend (CSV)", css_classes=["dl-peaks-csv"], **common)
        self.design = pn.widgets.FileDownload(callback=safe(s, lambda: io.StringIO(s.to_json()), "the export"),
                                              filename="stm-vis-design.json", label="Design (JSON)",
                                              css_classes=["dl-design-json"], **common)
        self.upload = pn.widgets.FileInput(accept=".json,application/json", css_classes=["upload-design-json"],
                                           sizing_mode="stretch_width", margin=(2, 8), multiple=False)
        self.upload.param.watch(safe(s, self._on_upload, "loading the design file"), "value")

    def _on_upload(self, event) -> None:
        if event.new is None:
            return
        name = self.upload.filename or "design file"
        self.state.load_json(event.new, source=f"File {name!r}")

    def panel(self) -> pn.Column:
        return pn.Column(
            self.curves, self.surface, self.peaks, self.design,
            pn.pane.HTML("<span style='font-size:12px'>Load a design (JSON):</span>", margin=(4, 8, 0, 8)),
            self.upload,
            pn.pane.HTML("<span style='font-size:11px;color:#57606a'>PNG of a plot: the save tool in its toolbar "
                         "(the camera icon on the 3D surface). "
                         "The page URL carries the design: copy it to share the view.</span>", margin=(0, 8)),
            sizing_mode="stretch_width",
        )
