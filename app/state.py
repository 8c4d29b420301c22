"""The design being edited: one validated, param-based owner of every control's value.

Layering: vis_core (physics) -> this module (validation, design ownership) -> views.
No view or widget is imported here.

Every value can arrive from anywhere -- a widget, the URL, a JSON file, a raw websocket
message that ignores the widget's bounds (panel #6963), or a test setting the attribute
directly -- so validation lives here, not in the widgets:

* Setting a parameter directly (``state.stiffness = 1e9``) is refused by param: the
  parameters carry hard bounds and the custom parameter classes below also check item
  bounds, ordering and finiteness. NaN and inf fail the two-sided bounds.
* :meth:`DesignState.submit` is the path for user input. It coerces (text, empty cells),
  validates every change first and applies all of them at once or none; on refusal it keeps
  the last good design and sets :attr:`DesignState.error` to a message that names the
  parameter, the value and what is valid.

Units: SI (kg, N/m, N·s/m, Hz); dB for attenuation.
"""

from __future__ import annotations

import json
import math
import numbers
from contextlib import contextmanager

import numpy as np
import param

import vis_core as vc
from app import limits

N_MAX = limits.MAX_STAGES  # 30 unless STM_VIS_MAX_STAGES lowers it
MASS_BOUNDS = (1e-4, 1e3)  # [kg] a gram-scale plate to a heavy optical table top
STIFFNESS_BOUNDS = (1.0, 1e6)  # [N/m] issue 3
DAMPING_BOUNDS = (0.0, 1e5)  # [N·s/m] 0 (undamped) allowed
LOSS_BOUNDS = (0.0, 10.0)  # [-] elastomers are ~0.05..1
FREQ_BOUNDS = (1e-2, 1e6)  # [Hz]
TARGET_BOUNDS = (-600.0, -1.0)  # [dB] below 0 dB: the response is 0 dB at low f
MAX_COMPARE = 8  # n values overlaid at once
MAX_PINNED = 6  # pinned designs overlaid at once

#: Bode grid density and limits (points per decade of the frequency range).
BODE_POINTS_PER_DECADE = 400
BODE_MIN_POINTS, BODE_MAX_POINTS = 400, 4000
#: Surface grid of issue 3: at least 150 K x 300 f.
SURFACE_NK, SURFACE_NF = limits.surface_grid(150, 300)  # within STM_VIS_MAX_GRID_POINTS
#: Stiffness points of the peak-trend view (Fig. 5 has about ten per line).
TREND_NK = 41
DEFAULT_TREND_DAMPINGS = (1.0, 10.0, 100.0)  # Fig. 5's lines I, II, III [N·s/m]
DEFAULT_K_RANGE = (1.0, 1e5)  # Fig. 4's stiffness axis [N/m]


class DesignValueError(ValueError):
    """A refused input. ``parameter`` (user-facing label), ``value`` and ``valid`` as in vis_core."""

    def __init__(self, parameter: str, value, valid: str):
        self.parameter = parameter
        self.value = value
        self.valid = valid
        super().__init__(f"{parameter} = {_show(value)} was refused: expected {valid}.")


def _show(value) -> str:
    if isinstance(value, str):
        return repr(value) if value.strip() else "(empty)"
    if value is None:
        return "(empty)"
    if isinstance(value, float):
        return "NaN" if math.isnan(value) else f"{value:g}"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _fmt(x: float) -> str:
    return f"{x:g}"


# --------------------------------------------------------------------------------------
# Parameter classes that refuse what param's own classes would let through
# --------------------------------------------------------------------------------------


def _is_real(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


class StrictInteger(param.Integer):
    """An Integer that also refuses bools (param accepts True as 1)."""

    def _validate_value(self, value, allow_None):
        if isinstance(value, (bool, np.bool_)):
            raise ValueError(f"Integer parameter {self.name!r} must be an integer, not a bool.")
        super()._validate_value(value, allow_None)


class BoundedList(param.List):
    """A list of finite reals, each within ``item_bounds`` (inclusive), at most N_MAX long."""

    item_bounds: tuple = (-math.inf, math.inf)
    integer_items: bool = False

    def _validate(self, val):
        super()._validate(val)
        if val is None:
            return
        if len(val) > N_MAX:
            raise ValueError(f"List parameter {self.name!r} takes at most {N_MAX} items, not {len(val)}.")
        lo, hi = self.item_bounds
        for i, item in enumerate(val):
            ok = _is_real(item) and math.isfinite(float(item)) and lo <= float(item) <= hi
            if ok and self.integer_items:
                ok = float(item) == int(item)
            if not ok:
                raise ValueError(
                    f"List parameter {self.name!r} item {i} = {item!r} must be a finite "
                    f"{'integer' if self.integer_items else 'number'} from {_fmt(lo)} to {_fmt(hi)}."
                )


class MassList(BoundedList):
    item_bounds = MASS_BOUNDS


class StiffnessList(BoundedList):
    item_bounds = STIFFNESS_BOUNDS


class DampingList(BoundedList):
    item_bounds = DAMPING_BOUNDS


class LossList(BoundedList):
    item_bounds = LOSS_BOUNDS


class StageNumbers(BoundedList):
    item_bounds = (1, N_MAX)
    integer_items = True


class OrderedRange(param.Range):
    """A (lo, hi) range of finite numbers with lo < hi inside the hard bounds."""

    def _validate(self, val):
        super()._validate(val)
        if val is None:
            return
        lo, hi = val
        if not (_is_real(lo) and _is_real(hi) and math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError(f"Range parameter {self.name!r} must hold two finite numbers, not {val!r}.")
        if not lo < hi:
            raise ValueError(f"Range parameter {self.name!r} needs lo < hi, not {val!r}.")


# --------------------------------------------------------------------------------------
# The state
# --------------------------------------------------------------------------------------

#: Parameters that define the physical design (a change leaves an active preset).
DESIGN_PARAMS = (
    "n", "mass", "stiffness", "damping", "loss_factor", "mode",
    "masses", "stiffnesses", "dampings", "loss_factors", "target_db",
)
#: Everything a view draws from; a change advances ``revision``.
VIEW_PARAMS = DESIGN_PARAMS + (
    "freq_range", "stages", "compare", "compare_n", "k_range", "k_selected",
    "trend_dampings", "pinned", "preset",
)
#: Parameters carried by the URL and by the design JSON (name -> query key).
URL_PARAMS = {
    "preset": "preset", "n": "n", "mass": "M", "stiffness": "K", "damping": "C",
    "loss_factor": "eta", "mode": "mode", "masses": "Ms", "stiffnesses": "Ks",
    "dampings": "Cs", "loss_factors": "etas", "freq_range": "f", "target_db": "target",
    "stages": "stages", "compare": "compare", "compare_n": "compare_n", "k_range": "Krange",
    "k_selected": "Ksel", "trend_dampings": "trendC",
}

#: User-facing names for messages: (label, unit).
LABELS = {
    "n": ("n (number of stages)", ""),
    "mass": ("M (mass per stage)", "kg"),
    "stiffness": ("K (stiffness)", "N/m"),
    "damping": ("C (damping)", "N·s/m"),
    "loss_factor": ("η (loss factor)", ""),
    "mode": ("mode", ""),
    "masses": ("M per stage", "kg"),
    "stiffnesses": ("K per stage", "N/m"),
    "dampings": ("C per stage", "N·s/m"),
    "loss_factors": ("η per stage", ""),
    "freq_range": ("frequency range", "Hz"),
    "target_db": ("target attenuation", "dB"),
    "stages": ("stages to show", ""),
    "compare": ("compare mode", ""),
    "compare_n": ("n values to compare", ""),
    "k_range": ("K range of the surface", "N/m"),
    "k_selected": ("K chosen on the map", "N/m"),
    "trend_dampings": ("C values of the peak trend", "N·s/m"),
    "preset": ("preset", ""),
    "pinned": ("pinned designs", ""),
}

#: Per-stage table column -> list parameter.
TABLE_COLUMNS = {"M [kg]": "masses", "K [N/m]": "stiffnesses", "C [N·s/m]": "dampings", "eta": "loss_factors"}
_SCALAR_OF_LIST = {"masses": "mass", "stiffnesses": "stiffness", "dampings": "damping", "loss_factors": "loss_factor"}


def _preset_ids() -> list:
    return ["custom", *vc.PAPER_CASES.keys()]


class DesignState(param.Parameterized):
    """The design of the isolation stack and what the views show of it."""

    preset = param.Selector(default="custom", objects=_preset_ids(), doc="Active paper case, or 'custom'.")
    n = StrictInteger(6, bounds=(1, N_MAX), doc="Number of stages n.")
    mass = param.Number(0.03, bounds=MASS_BOUNDS, doc="Mass per stage M [kg] (uniform mode).")
    stiffness = param.Number(8.1e4, bounds=STIFFNESS_BOUNDS, doc="Element stiffness K [N/m].")
    damping = param.Number(5.0, bounds=DAMPING_BOUNDS, doc="Element viscous damping C [N·s/m].")
    loss_factor = param.Number(0.0, bounds=LOSS_BOUNDS, doc="Element loss factor η [-].")
    mode = param.Selector(default="uniform", objects=["uniform", "per stage"])
    masses = MassList([], doc="Per-stage M_i [kg] (per-stage mode); missing stages take M.")
    stiffnesses = StiffnessList([], doc="Per-stage K_i [N/m]; missing stages take K.")
    dampings = DampingList([], doc="Per-stage C_i [N·s/m]; missing stages take C.")
    loss_factors = LossList([], doc="Per-stage η_i [-]; missing stages take η.")
    freq_range = OrderedRange((1.0, 1e4), bounds=FREQ_BOUNDS, doc="Frequency range [Hz].")
    target_db = param.Number(-120.0, bounds=TARGET_BOUNDS, doc="Target attenuation [dB] (paper: −120).")
    stages = StageNumbers([], doc="Extra stages drawn (1 = on the base, n = top; the top is always drawn).")
    compare = param.Selector(default="off", objects=["off", "n values", "pinned"])
    compare_n = StageNumbers([4, 6, 8], doc="n values overlaid in 'n values' mode (Figs. 2-3).")
    k_range = OrderedRange(DEFAULT_K_RANGE, bounds=STIFFNESS_BOUNDS, doc="Stiffness axis of the surface [N/m].")
    k_selected = param.Number(None, allow_None=True, bounds=STIFFNESS_BOUNDS, doc="K tapped on the map [N/m].")
    trend_dampings = DampingList(list(DEFAULT_TREND_DAMPINGS), doc="C values of the peak trend [N·s/m].")
    pinned = param.List([], item_type=dict, doc="Pinned designs: dicts with 'label' and 'stack' (Stack.to_dict()).")

    error = param.String("", doc="Message of the last refused input ('' when the last input was accepted).")
    error_count = param.Integer(0, doc="Number of refused inputs so far.")
    revision = param.Integer(0, doc="Number of accepted changes; views watch this.")

    def __init__(self, **params):
        super().__init__(**params)
        self._guard = False
        self._last_stack = self._build_stack()
        self.param.watch(self._on_change, list(VIEW_PARAMS))

    # -- derived values ----------------------------------------------------------------
    @property
    def stack(self) -> vc.Stack:
        """The current (always valid) design as a vis_core Stack."""
        return self._last_stack

    def _build_stack(self) -> vc.Stack:
        if self.mode == "uniform":
            return vc.Stack.uniform(self.n, self.mass, self.stiffness, self.damping, self.loss_factor)
        return vc.Stack(*(self.per_stage_values(name) for name in TABLE_COLUMNS.values()))

    def per_stage_values(self, name: str) -> list:
        """The n values of per-stage list ``name``; missing stages take the uniform value."""
        values = list(getattr(self, name))[: self.n]
        fill = getattr(self, _SCALAR_OF_LIST[name])
        return values + [fill] * (self.n - len(values))

    def table_rows(self) -> dict:
        """Columns of the per-stage table (stage numbers 1..n, base first)."""
        stack = self.stack
        return {
            "stage": list(range(1, stack.n + 1)),
            "M [kg]": stack.masses.tolist(),
            "K [N/m]": stack.stiffnesses.tolist(),
            "C [N·s/m]": stack.dampings.tolist(),
            "eta": stack.loss_factors.tolist(),
        }

    def freq_grid(self) -> np.ndarray:
        """Log-spaced Bode frequencies [Hz] over ``freq_range``."""
        lo, hi = self.freq_range
        points = int(np.clip(BODE_POINTS_PER_DECADE * np.log10(hi / lo), BODE_MIN_POINTS, BODE_MAX_POINTS))
        return np.logspace(np.log10(lo), np.log10(hi), points)

    def surface_freq_grid(self) -> np.ndarray:
        lo, hi = self.freq_range
        return np.logspace(np.log10(lo), np.log10(hi), SURFACE_NF)

    def k_grid(self) -> np.ndarray:
        """Log-spaced stiffness axis of the surface [N/m]."""
        lo, hi = self.k_range
        return np.logspace(np.log10(lo), np.log10(hi), SURFACE_NK)

    def trend_k_grid(self) -> np.ndarray:
        lo, hi = self.k_range
        return np.logspace(np.log10(lo), np.log10(hi), TREND_NK)

    def shown_stages(self) -> list:
        """0-based indices of the stages drawn: requested ones that exist, then the top."""
        top = self.n - 1
        return sorted({s - 1 for s in self.stages if s - 1 < top}) + [top]

    @property
    def active_case(self):
        return None if self.preset == "custom" else vc.PAPER_CASES[self.preset]

    # -- user input ---------------------------------------------------------------------
    def submit(self, **changes) -> bool:
        """Apply user input atomically; on refusal keep the design and set ``error``.

        Values may be text, None, NaN, numpy scalars: they are coerced and checked here.
        Returns True when the changes were accepted.
        """
        try:
            clean = {name: self._coerce(name, value) for name, value in changes.items()}
            if "preset" in clean and clean["preset"] != "custom":
                clean.update(self._preset_values(clean["preset"]))
            self._check_design(clean)
        except DesignValueError as exc:
            self._refuse(str(exc))
            return False
        self.param.update(**clean, error="")
        return True

    def submit_partial(self, changes: dict) -> None:
        """Apply the valid subset of ``changes`` and report the refused ones (URL loading)."""
        good, bad = {}, []
        for name, value in changes.items():
            try:
                good[name] = self._coerce(name, value)
            except DesignValueError as exc:
                bad.append(str(exc))
        try:
            self._check_design(good)
        except DesignValueError as exc:
            bad.append(str(exc))
            good = {k: v for k, v in good.items() if k not in DESIGN_PARAMS}
        if good:
            self.param.update(**good)
        if bad:
            self._refuse(" ".join(bad))

    def submit_cell(self, row: int, column: str, value) -> bool:
        """One edited cell of the per-stage table (row 0 = stage 1 on the base)."""
        if column not in TABLE_COLUMNS:
            self._refuse(f"Column {column!r} of the stage table cannot be edited.")
            return False
        name = TABLE_COLUMNS[column]
        if not (isinstance(row, numbers.Integral) and 0 <= row < self.n):
            self._refuse(f"Row {row!r} of the stage table does not exist (1 to {self.n}).")
            return False
        label, unit = LABELS[name]
        try:
            v = self._coerce_number(f"{label.split(' ')[0]} of stage {row + 1}", value, *self.param[_SCALAR_OF_LIST[name]].bounds, unit)
        except DesignValueError as exc:
            self._refuse(str(exc))
            return False
        values = self.per_stage_values(name)
        values[row] = v
        full = {n_: self.per_stage_values(n_) for n_ in TABLE_COLUMNS.values()}
        full[name] = values
        return self.submit(mode="per stage", **full)

    def apply_preset(self, case_id: str) -> bool:
        return self.submit(preset=case_id)

    def pin_current(self, label: str | None = None) -> bool:
        """Remember the current design for the 'pinned' compare mode."""
        if len(self.pinned) >= MAX_PINNED:
            self._refuse(f"At most {MAX_PINNED} designs can be pinned; clear the pins first.")
            return False
        label = label or f"pin {len(self.pinned) + 1}: {self._short_label()}"
        self.pinned = [*self.pinned, {"label": label, "stack": self.stack.to_dict()}]
        return True

    def clear_pins(self) -> None:
        self.pinned = []

    def _short_label(self) -> str:
        s = self.stack
        if s.is_uniform:
            return f"n={s.n}, M={s.masses[0]:g}, K={s.stiffnesses[0]:g}, C={s.dampings[0]:g}"
        return f"n={s.n}, per stage, total {s.total_mass:g} kg"

    def _refuse(self, message: str) -> None:
        self.param.update(error=message + " The plots keep the last valid design.", error_count=self.error_count + 1)

    # -- coercion and validation --------------------------------------------------------
    def _coerce_number(self, label, value, lo, hi, unit="", *, integer=False, allow_none=False):
        if value is None and allow_none:
            return None
        valid = f"{'an integer' if integer else 'a number'} from {_fmt(lo)} to {_fmt(hi)}{' ' + unit if unit else ''}"
        if isinstance(value, str):
            text = value.strip()
            if allow_none and text == "":
                return None
            try:
                value = float(text.replace("−", "-"))
            except ValueError:
                raise DesignValueError(label, value, valid) from None
        if value is None or isinstance(value, (bool, np.bool_)) or not _is_real(value):
            raise DesignValueError(label, value, valid)
        x = float(value)
        if not math.isfinite(x) or not lo <= x <= hi or (integer and x != int(x)):
            raise DesignValueError(label, value, valid)
        return int(x) if integer else x

    def _coerce(self, name: str, value):
        if name not in URL_PARAMS and name not in ("pinned",):
            raise DesignValueError(repr(name), value, f"one of {sorted(URL_PARAMS)}")
        label, unit = LABELS[name]
        p = self.param[name]
        if name == "n":
            return self._coerce_number(label, value, 1, N_MAX, integer=True)
        if isinstance(p, param.Selector):
            if value not in p.objects:
                raise DesignValueError(label, value, "one of " + ", ".join(map(str, p.objects)))
            return value
        if isinstance(p, OrderedRange):
            if isinstance(value, str):
                value = value.replace(";", ",").split(",")
            try:
                lo, hi = value
            except (TypeError, ValueError):
                raise DesignValueError(label, value, f"two values lo < hi from {_fmt(p.bounds[0])} to {_fmt(p.bounds[1])} {unit}") from None
            lo = self._coerce_number(f"lower end of the {label}", lo, *p.bounds, unit)
            hi = self._coerce_number(f"upper end of the {label}", hi, *p.bounds, unit)
            if not lo < hi:
                raise DesignValueError(label, f"{_fmt(lo)} to {_fmt(hi)}", f"a lower end below the upper end ({unit})")
            return (lo, hi)
        if isinstance(p, BoundedList):
            if isinstance(value, str):
                value = [v for v in value.replace(";", ",").split(",") if v.strip()]
            if isinstance(value, np.ndarray):
                value = value.tolist()
            if not isinstance(value, (list, tuple)):
                raise DesignValueError(label, value, "a list of numbers")
            limit = MAX_COMPARE if name == "compare_n" else N_MAX
            if len(value) > limit:
                raise DesignValueError(label, f"{len(value)} values", f"at most {limit} values")
            lo, hi = p.item_bounds
            out = [self._coerce_number(f"{label} #{i + 1}", v, lo, hi, unit, integer=p.integer_items) for i, v in enumerate(value)]
            if p.integer_items:
                out = sorted(set(out))
            return out
        if name == "pinned":
            if not isinstance(value, list) or len(value) > MAX_PINNED:
                raise DesignValueError(label, value, f"a list of at most {MAX_PINNED} designs")
            for item in value:
                try:
                    vc.Stack.from_dict(item["stack"])
                    str(item["label"])
                except (vc.StackValueError, KeyError, TypeError) as exc:
                    raise DesignValueError(label, item, f"designs saved by this app ({exc})") from None
            return [{"label": str(i["label"]), "stack": i["stack"]} for i in value]
        return self._coerce_number(label, value, *p.bounds, unit, allow_none=p.allow_None)

    def _check_design(self, clean: dict) -> None:
        """Build the candidate design with vis_core to catch cross-field problems."""
        if not set(clean) & set(DESIGN_PARAMS):
            return
        probe = {k: getattr(self, k) for k in DESIGN_PARAMS}
        probe.update({k: v for k, v in clean.items() if k in DESIGN_PARAMS})
        try:
            if probe["mode"] == "uniform":
                vc.Stack.uniform(probe["n"], probe["mass"], probe["stiffness"], probe["damping"], probe["loss_factor"])
            else:
                n = probe["n"]
                lists = []
                for name, scalar in _SCALAR_OF_LIST.items():
                    v = list(probe[name])[:n]
                    lists.append(v + [probe[scalar]] * (n - len(v)))
                vc.Stack(*lists)
        except vc.StackValueError as exc:
            raise DesignValueError(exc.parameter, exc.value, exc.valid) from None

    # -- presets --------------------------------------------------------------------------
    def _preset_values(self, case_id: str) -> dict:
        """Every control's value for paper case ``case_id`` (issue 3: 'sets every control')."""
        case = vc.PAPER_CASES[case_id]
        s = case.stack
        values = {
            "preset": case_id,
            "n": s.n,
            "mass": float(s.masses[0]),
            "stiffness": float(s.stiffnesses[0]),
            "damping": float(s.dampings[0]),
            "loss_factor": float(s.loss_factors[0]),
            "mode": "uniform" if s.is_uniform else "per stage",
            "masses": [] if s.is_uniform else s.masses.tolist(),
            "stiffnesses": [] if s.is_uniform else s.stiffnesses.tolist(),
            "dampings": [] if s.is_uniform else s.dampings.tolist(),
            "loss_factors": [] if s.is_uniform else s.loss_factors.tolist(),
            "freq_range": tuple(float(f) for f in case.freq_range_hz),
            "target_db": float(vc.required_attenuation_db()),
            "stages": [i + 1 for i in case.stages_shown],
            "compare": "n values" if case.compare_n else "off",
            "compare_n": list(case.compare_n) if case.compare_n else list(self.compare_n),
            "k_range": tuple(float(k) for k in case.stiffness_range) if case.stiffness_range else DEFAULT_K_RANGE,
            "k_selected": None,
            "trend_dampings": list(case.dampings_compared) if case.dampings_compared else list(DEFAULT_TREND_DAMPINGS),
        }
        return values

    # -- change bookkeeping ---------------------------------------------------------------
    @contextmanager
    def _guarded(self):
        self._guard = True
        try:
            yield
        finally:
            self._guard = False

    def _on_change(self, *events) -> None:
        """Normalise after any change (direct, URL or submit), then advance ``revision``."""
        if self._guard:
            return
        names = {e.name for e in events}
        extra = {}
        with self._guarded():
            if "preset" in names and self.preset != "custom" and not (names & set(DESIGN_PARAMS)):
                # A preset set directly (URL, test): bring every control along.
                extra.update(self._preset_values(self.preset))
            elif names & set(DESIGN_PARAMS) and "preset" not in names and self.preset != "custom":
                extra["preset"] = "custom"  # the design no longer is the paper's
            if "mode" in names and self.mode == "per stage":
                for name in TABLE_COLUMNS.values():
                    extra.setdefault(name, self.per_stage_values(name))
            if "n" in names and self.mode == "per stage":
                for name in TABLE_COLUMNS.values():
                    extra.setdefault(name, self.per_stage_values(name))
            try:
                if extra:
                    self.param.update(**extra)
                self._last_stack = self._build_stack()
            except (ValueError, vc.StackValueError) as exc:  # pragma: no cover - defensive
                self.param.update(error=f"Could not apply the change: {exc}")
            self.revision += 1

    # -- JSON -----------------------------------------------------------------------------
    def to_json(self) -> str:
        """The design as JSON (loadable by :meth:`load_json`)."""
        params = {name: self.param[name].serialize(getattr(self, name)) for name in URL_PARAMS}
        return json.dumps(
            {
                "format": "stm-vis design",
                "version": 1,
                "parameters": params,
                "stack": self.stack.to_dict(),
                "pinned": self.pinned,
            },
            indent=2,
            ensure_ascii=False,
        )

    def load_json(self, text, source: str = "design file") -> bool:
        """Load a design saved by :meth:`to_json`; all or nothing."""
        size = len(text) if isinstance(text, (bytes, bytearray, str)) else 0
        if size > limits.MAX_UPLOAD_BYTES:
            self._refuse(f"{source} is {size} bytes; designs up to {limits.MAX_UPLOAD_BYTES} bytes are accepted.")
            return False
        try:
            if isinstance(text, (bytes, bytearray)):
                text = text.decode("utf-8")
            data = json.loads(text)
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            self._refuse(f"{source} is not valid UTF-8 JSON ({exc}).")
            return False
        if not isinstance(data, dict) or data.get("format") != "stm-vis design" or not isinstance(data.get("parameters"), dict):
            self._refuse(f"{source} is not a design saved by stm-vis (no 'format': 'stm-vis design').")
            return False
        params = dict(data["parameters"])
        unknown = sorted(set(params) - set(URL_PARAMS))
        if unknown:
            self._refuse(f"{source} has unknown parameters: {', '.join(map(str, unknown))}.")
            return False
        # A saved preset name is informational: the saved values are what we load.
        preset = params.pop("preset", "custom")
        if "pinned" in data:
            params["pinned"] = data["pinned"]
        ok = self.submit(**params)
        if ok and preset != "custom" and preset in self.param["preset"].objects and self.matches_preset(preset):
            with self._guarded():
                self.preset = preset
            self.revision += 1
        return ok

    def matches_preset(self, case_id: str) -> bool:
        """True when every control has the value paper case ``case_id`` would give it."""
        values = self._preset_values(case_id)
        values.pop("preset")
        return all(getattr(self, k) == v for k, v in values.items())
