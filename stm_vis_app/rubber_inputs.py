"""Rubber from measurements: K from force–deflection pairs, C and η from a ring-down record.

The files are read by :mod:`stm_vis_app.measurement_files` (strict and atomic) and fitted with
vis_core (``stiffness_from_load_deflection``, ``fit_ringdown``, and the paper's two-point
``damping_from_decay``). A refused file leaves the previous measurement untouched.

A link cannot carry the files, so it carries the measured values (K [N/m], C [N·s/m], η);
opened from a link, the tab shows those values and the design search can use them, and the
design JSON carries the files themselves.
"""

from __future__ import annotations

import param

import vis_core as vc
from stm_vis_app import coerce
from stm_vis_app import measurement_files as mf
from stm_vis_app.coerce import InputError
from stm_vis_app.parts import Field, FilePart

FROM_HEADER = "from header"
MODELS = ("viscous", "hysteretic")


class RubberInputs(FilePart):
    KEY = "rubber"
    FIELDS = {
        "force_unit": Field("force unit", url="r_fu"),
        "deflection_unit": Field("deflection unit", url="r_du"),
        "through_origin": Field("line through (0, 0)", url="r_origin"),
        "time_unit": Field("time unit", url="r_tu"),
        "ring_mass": Field("oscillating mass M", "kg", url="r_M"),
        "damping_model": Field("damping model", url="r_model"),
        "linked_stiffness": Field("measured K", "N/m", url="r_K"),
        "linked_damping": Field("measured C", "N·s/m", url="r_C"),
        "linked_loss_factor": Field("measured η", url="r_eta"),
    }

    force_unit = param.Selector(default=FROM_HEADER, objects=[FROM_HEADER, *mf.FORCE_UNITS])
    deflection_unit = param.Selector(default=FROM_HEADER, objects=[FROM_HEADER, *mf.LENGTH_UNITS])
    through_origin = param.Boolean(False, doc="Force the line through (0, 0) (the paper's K = F/δ).")
    time_unit = param.Selector(default=FROM_HEADER, objects=[FROM_HEADER, *mf.TIME_UNITS])
    ring_mass = param.Number(0.1, bounds=(1e-4, 1e3), doc="Oscillating mass of the ring-down [kg].")
    damping_model = param.Selector(default="viscous", objects=list(MODELS), doc="Use C (viscous) or η (hysteretic).")
    #: Measured values carried by a link (no files): K [N/m], C [N·s/m], η [-]; None = none.
    linked_stiffness = param.Number(None, allow_None=True, bounds=(1e-6, 1e12))
    linked_damping = param.Number(None, allow_None=True, bounds=(0.0, 1e9))
    linked_loss_factor = param.Number(None, allow_None=True, bounds=(0.0, 100.0))

    load_name = param.String("")
    load_bytes = param.Bytes(None, allow_None=True)
    ring_name = param.String("")
    ring_bytes = param.Bytes(None, allow_None=True)
    # results of reading the files (derived; never set by a user)
    stiffness_fit = param.Parameter(None)
    load_table = param.Parameter(None)
    ringdown_fit = param.Parameter(None)
    ring_table = param.Parameter(None)
    paper_c = param.Parameter(None)

    def check(self, clean: dict) -> None:
        units = {"force_unit", "deflection_unit", "through_origin"} & set(clean)
        if units and self.load_bytes is not None:  # new reading options re-read the last file
            clean.update(self._read_load(self.load_bytes, self.load_name, {**self.values(), **clean}))
        if ({"time_unit", "ring_mass"} & set(clean)) and self.ring_bytes is not None:
            clean.update(self._read_ring(self.ring_bytes, self.ring_name, {**self.values(), **clean}))

    @staticmethod
    def _unit(value) -> str | None:
        return None if value == FROM_HEADER else value

    def _read_load(self, data: bytes, name: str, v: dict) -> dict:
        try:
            t = mf.read_load_deflection(data, force_unit=self._unit(v["force_unit"]),
                                        deflection_unit=self._unit(v["deflection_unit"]))
            fit = vc.stiffness_from_load_deflection(t.x, t.y, through_origin=bool(v["through_origin"]))
        except (vc.DataFileError, vc.StackValueError) as exc:
            raise InputError(f"File {name!r}", "its content", "a force–deflection CSV",
                             sentence=_file_refused(name, exc)) from None
        return {"stiffness_fit": fit, "load_table": t, "load_name": name, "load_bytes": bytes(data)}

    def _read_ring(self, data: bytes, name: str, v: dict) -> dict:
        try:
            t = mf.read_ringdown(data, time_unit=self._unit(v["time_unit"]))
            fit = vc.fit_ringdown(t.x, t.y, v["ring_mass"])
            paper_c = vc.damping_from_decay(v["ring_mass"], float(fit.peak_times[-1] - fit.peak_times[0]),
                                            float(fit.peak_amplitudes[-1]), float(fit.peak_amplitudes[0]))
        except (vc.DataFileError, vc.StackValueError) as exc:
            raise InputError(f"File {name!r}", "its content", "a ring-down CSV",
                             sentence=_file_refused(name, exc)) from None
        return {"ringdown_fit": fit, "ring_table": t, "paper_c": paper_c, "ring_name": name, "ring_bytes": bytes(data)}

    def _load(self, reader, data, filename) -> bool:
        got = self.received_file(data, filename)
        if got is None:
            return False
        name, data = got
        try:
            clean = reader(data, name, self.values())
        except InputError as exc:
            self.refuse(str(exc))
            return False
        self.apply(clean | {"linked_stiffness": None, "linked_damping": None, "linked_loss_factor": None})
        return True

    def load_file(self, data, filename) -> bool:
        """A force–deflection CSV (``force_N, deflection_mm``)."""
        return self._load(self._read_load, data, filename)

    def ring_file(self, data, filename) -> bool:
        """A ring-down CSV (``time_s, displacement_um``) of the oscillating mass ``ring_mass``."""
        return self._load(self._read_ring, data, filename)

    def measured(self) -> dict | None:
        return measured_of(self.values())


def _file_refused(name: str, exc: Exception) -> str:
    """The message of a file that could not be read (also when new units re-read it)."""
    return f"File {name!r} could not be used: {coerce.clip_text(str(exc), 300).rstrip('.')}. The previous measurement is kept."


def measured_of(v: dict) -> dict | None:
    """{'stiffness', 'damping', 'loss_factor'} from the measurements or a link (None before any)."""
    k_fit, r_fit = v["stiffness_fit"], v["ringdown_fit"]
    if k_fit is None and r_fit is None:
        if v["linked_stiffness"] is None:
            return None
        return {"stiffness": float(v["linked_stiffness"]), "damping": float(v["linked_damping"] or 0.0),
                "loss_factor": float(v["linked_loss_factor"] or 0.0)}
    k = k_fit.stiffness if k_fit is not None else r_fit.stiffness
    out = {"stiffness": float(k), "damping": 0.0, "loss_factor": 0.0}
    if r_fit is not None:
        if v["damping_model"] == "viscous":
            out["damping"] = float(r_fit.damping)
        else:
            out["loss_factor"] = float(r_fit.loss_factor)
    return out
