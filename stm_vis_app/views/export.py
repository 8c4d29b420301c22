"""Export and import: curves / surface / peak trend as CSV, the design as JSON (loadable back),
and the report of the whole design as one self-contained HTML file (stm_vis_app/report.py).

Plots themselves are saved as PNG with each Bokeh plot's toolbar save tool and plotly's camera
button. The page's address always carries the whole page (stm_vis_app/persistence.py). The
exports compute from the state with the views' own pure functions, in full float64 precision.
"""

from __future__ import annotations

import asyncio
import csv
import io

import numpy as np
import panel as pn

from stm_vis_app import a11y, persistence, results
from stm_vis_app.bindings import watch_upload
from stm_vis_app.safety import report as report_error
from stm_vis_app.safety import safe
from stm_vis_app.session_state import Reads
from stm_vis_app.views.bode import BodeView, bode_inputs, curves_of
from stm_vis_app.views.peaks import PeaksView, trend_inputs, trend_of
from stm_vis_app.views.surface_map import MapView, surface_inputs

CSV_FORMAT = "%.10g"


def _reads(state, view_cls) -> Reads:
    return Reads(state.snapshot(), view_cls.reads)


def _header_lines(state) -> list[str]:
    return [f"# stm-vis export; design: {state.design.stack!r}", f"# preset: {state.design.preset}"]


def curves_csv(state) -> str:
    """Every Bode curve shown, one column pair (dB, deg) per curve, on the shared frequency grid."""
    curves = curves_of(bode_inputs(_reads(state, BodeView)))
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
    si = surface_inputs(_reads(state, MapView))
    k, f = results.logspace(si.k), results.logspace(si.f)
    db = results.surface(si.stack, si.k, si.f)
    out = io.StringIO()
    for line in _header_lines(state):
        out.write(line + "\n")
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["K [N/m] \\ f [Hz]"] + [CSV_FORMAT % x for x in f])
    for kk, row in zip(k, db):
        w.writerow([CSV_FORMAT % kk] + [CSV_FORMAT % v for v in row])
    return out.getvalue()


def peaks_csv(state) -> str:
    t = trend_of(trend_inputs(_reads(state, PeaksView)))
    out = io.StringIO()
    for line in _header_lines(state):
        out.write(line + "\n")
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["K [N/m]"] + [f"f_M at C={c:g} N·s/m [Hz]" for c in t.dampings])
    for j, k in enumerate(t.stiffness):
        w.writerow([CSV_FORMAT % k] + [CSV_FORMAT % t.peak_frequencies_hz[i, j] for i in range(len(t.dampings))])
    return out.getvalue()


class ExportView:
    """The sidebar's downloads and the design upload (not a registered view: it draws nothing)."""

    def __init__(self, session):
        self.state = state = session.state
        d = state.design

        def text_file(fn):
            return safe(d, lambda: io.StringIO(fn(state)), "the export")

        common = dict(sizing_mode="stretch_width", margin=(2, 8))
        self.curves = pn.widgets.FileDownload(callback=text_file(curves_csv), filename="stm-vis-bode.csv",
                                              label="Bode curves (CSV)", css_classes=["dl-curves-csv"], **common)
        self.surface = pn.widgets.FileDownload(callback=text_file(surface_csv), filename="stm-vis-surface.csv",
                                               label="Surface K × f (CSV)", css_classes=["dl-surface-csv"], **common)
        self.peaks = pn.widgets.FileDownload(callback=text_file(peaks_csv), filename="stm-vis-peaks.csv",
                                             label="Peak trend (CSV)", css_classes=["dl-peaks-csv"], **common)
        self.design = pn.widgets.FileDownload(callback=text_file(persistence.to_json), filename="stm-vis-design.json",
                                              label="Design (JSON)", css_classes=["dl-design-json"], **common)
        self.report = pn.widgets.FileDownload(callback=self._report_file(state), filename="stm-vis-report.html",
                                              label="Report of the whole design (HTML)", css_classes=["dl-report-html"],
                                              **common)
        self.upload = pn.widgets.FileInput(accept=".json,application/json", css_classes=["upload-design-json"],
                                           sizing_mode="stretch_width", margin=(2, 8), multiple=False,
                                           **a11y.hidden_label("Load a design (JSON)"))
        watch_upload(self.upload, safe(d, self._on_upload, "loading the design file"))

    @staticmethod
    def _report_file(state):
        """The report's download callback: the design is copied (its JSON) on the event loop, the
        report (about a second of work) is built from the copy in a thread, so the server's loop,
        shared by every session of the process, is not held meanwhile."""

        async def report_file():
            from stm_vis_app import report

            try:
                text = persistence.to_json(state)
                html = await asyncio.get_running_loop().run_in_executor(None, report.report_from_design_file, text)
                return io.StringIO(html)
            except Exception as exc:  # noqa: BLE001 - shown as one sentence, never a traceback
                import logging

                logging.getLogger("stm_vis.app").exception("report failed")
                report_error(state.design, exc, "the report")
                return None

        return report_file

    def _on_upload(self, data: bytes, filename: str | None) -> None:
        from stm_vis_app.coerce import clip_text

        name = clip_text(filename or "design file")
        persistence.load_json(self.state, data, source=f"File {name!r}")

    def panel(self) -> pn.Column:
        return pn.Column(
            self.report, self.curves, self.surface, self.peaks, self.design,
            pn.pane.HTML("<span style='font-size:12px'>Load a design (JSON):</span>", margin=(4, 8, 0, 8)),
            self.upload,
            pn.pane.HTML("<span style='font-size:11px;color:#57606a'>PNG of a plot: the save tool in its toolbar "
                         "(the camera icon on the 3D surface). The page's address carries the whole page, every tab's "
                         "inputs included: copy it to share the view.</span>", margin=(0, 8)),
            sizing_mode="stretch_width",
        )
