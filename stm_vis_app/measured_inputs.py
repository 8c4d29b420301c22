"""Measured transmissibility in, the fitted model, and the robustness of the design it gives.

One measured |X/Y0| of a stage, from a CSV (frequency, magnitude in dB or linear, optional phase
and coherence) or a universal file dataset 58 (``vis_core.read_transmissibility``: strict, with
line and column in every refusal), is fitted by ``vis_core.fit_transmissibility`` (weighted least
squares on log magnitude, coherence as the weight; viscous against hysteretic damping by AIC).
``vis_core.monte_carlo`` then draws each element's K and C (or η) around the fitted stack (the
design when nothing is measured) and gives the distribution of the isolation frequency, the main
peak and the gap rms, and the probability of meeting the page's own requirement: the sidebar's
target attenuation at and above a tenth of the budget tab's head resonance (the paper's 10× rule),
or, for the gap rms, the budget tab's gap-noise target on its floor and head.

The settings are fields (links and design files carry them). The file itself goes into the
design JSON and, when small enough, into the link (stm_vis_app/persistence.py). A refused file
leaves the previous measurement untouched.
"""

from __future__ import annotations

import param

import vis_core as vc
from vis_core.spectrum_file import UniversalFileError
from stm_vis_app import coerce, limits
from stm_vis_app.parts import Field, FilePart

DAMPING_CHOICES = ("auto", "viscous", "hysteretic")
ELEMENT_CHOICES = ("shared", "each")
DISTRIBUTIONS = ("normal", "uniform")
#: What the robustness histogram shows (link values): isolation frequency [Hz], main peak
#: frequency [Hz], gap rms [pm].
METRICS = ("isolation", "peak", "gap")
FILE_FORMATS = ("csv", "uff")
#: Most draws of the page's Monte Carlo (5 000 with the gap rms take 0.6–1 s on this 2-core machine
#: under load, 0.1–0.2 s more than without it; vis_core allows more).
MAX_PAGE_DRAWS = 5000


class MeasuredInputs(FilePart):
    """The measured-transmissibility tab's inputs (units: %, stage numbers 1..n, -1 = top)."""

    KEY = "measured"
    FIELDS = {
        "fit_damping": Field("damping model of the fit", url="m_damp"),
        "fit_elements": Field("fitted constants", url="m_el"),
        "stage": Field("stage measured", url="m_stage"),
        "stiffness_pct": Field("K spread", "%", url="mc_k"),
        "damping_pct": Field("C/η spread", "%", url="mc_c"),
        "distribution": Field("spread distribution", url="mc_dist"),
        "draws": Field("Monte Carlo draws", url="mc_n"),
        "metric": Field("histogram metric", url="mc_metric"),
    }

    fit_damping = param.Selector(default="auto", objects=list(DAMPING_CHOICES))
    fit_elements = param.Selector(default="shared", objects=list(ELEMENT_CHOICES),
                                  doc="One K and C/η for every element, or one per element.")
    stage = param.Integer(-1, bounds=(-1, limits.MAX_STAGES), doc="Stage measured, 1..n; -1 = the top.")
    stiffness_pct = param.Number(10.0, bounds=(0.0, 33.0), doc="Spread of K [%] (σ or half-width).")
    damping_pct = param.Number(20.0, bounds=(0.0, 33.0), doc="Spread of C/η [%] (σ or half-width).")
    distribution = param.Selector(default="normal", objects=list(DISTRIBUTIONS))
    draws = param.Integer(1000, bounds=(10, MAX_PAGE_DRAWS))
    metric = param.Selector(default="isolation", objects=list(METRICS),
                            doc="The histogram's metric: isolation frequency, main peak frequency or gap rms.")

    file_name = param.String("")
    file_bytes = param.Bytes(None, allow_None=True)
    #: the measurement read from the file (derived; never set by a user)
    measurement = param.Parameter(None)

    def check(self, clean: dict) -> None:
        if "stage" in clean and clean["stage"] == 0:
            raise coerce.InputError("stage measured", 0, "a stage from 1 to n, or −1 for the top")

    def spread(self) -> vc.ParameterSpread:
        return vc.ParameterSpread(self.stiffness_pct, self.damping_pct, self.distribution)

    def load_file(self, data, filename, file_format: str) -> bool:
        """A transmissibility file (``file_format`` "csv", "uff" or "auto"); False (and a message) if refused."""
        got = self.received_file(data, filename, limits.MAX_UPLOAD_BYTES, why_small=" (STM_VIS_MAX_UPLOAD_BYTES)",
                                 kept=" The previous measurement is kept.")
        if got is None:
            return False
        name, data = got
        kind = {"csv": "a transmissibility CSV", "uff": "a universal file (dataset 58)"}.get(file_format,
                                                                                        "a transmissibility file")
        try:
            m = vc.read_transmissibility(bytes(data), file_format=file_format, max_bytes=limits.MAX_UPLOAD_BYTES,
                                         source=f"file {name}")
        except UniversalFileError as exc:  # a universal file in the CSV input: say where it goes
            form = "a binary" if exc.binary else "a"
            self.refuse(f"File {name!r} is {form} universal file (UFF: its first line is -1, then a dataset number), "
                        "not a CSV table: load it with the “universal file (dataset 58)” input below the CSV one. "
                        "The previous measurement is kept.")
            return False
        except (vc.DataFileError, vc.StackValueError) as exc:
            self.refuse(f"File {name!r} could not be used as {kind}: "
                        f"{coerce.clip_text(str(exc), 300).rstrip('.')}. The previous measurement is kept.")
            return False
        self.apply({"measurement": m, "file_name": name, "file_bytes": bytes(data)})
        return True

    def load_saved(self, data, filename) -> bool:
        """A file saved in a design JSON or a link (its kind read from its first line)."""
        return self.load_file(data, filename, "auto")

    def clear_file(self) -> None:
        """Forget the measurement (the plots then show the design alone)."""
        self.apply({"measurement": None, "file_name": "", "file_bytes": None})
