"""Inputs of the whole-instrument tab: the isolation chain, and the STM's z feedback loop.

The chain is held as the JSON of :meth:`vis_core.Chain.to_dict` (floor first), so a chain of
any element kinds (air legs, springs with eddy-current damping, pads, plates, the paper's
viton) travels in design files like every other input; it is checked by building the
``vis_core.Chain`` it describes, and refused whole, keeping the last good chain, when
vis_core refuses it. The loop follows Park and Quate (Rev. Sci. Instrum. 58, 2004 (1987)),
as modelled in docs/MODEL.md ("The z feedback loop"); an unstable loop is refused with the
margin that fails. The head (f0, Q), the floor and the gap target are the budget tab's
(:class:`stm_vis_app.floor_inputs.FloorInputs`): one floor and one head for both tabs.

Units: SI inside; the loop delay is entered in µs.
"""

from __future__ import annotations

import copy
import json
import math
from functools import lru_cache

import param

import vis_core as vc
from stm_vis_app import coerce, wording
from stm_vis_app.coerce import InputError
from stm_vis_app.parts import Field, Part

#: A chain's JSON is refused above this many characters (400 items with every field written
#: out stay below 200 000; the paper's stack is about 5 000).
MAX_CHAIN_CHARS = 200_000
#: At most this many items in the page's chain builder (vis_core allows 400).
MAX_PAGE_ITEMS = 60
PAPER_PRESET = "paper stack (Fig. 6)"
PRESETS = (PAPER_PRESET, *vc.CHAIN_PRESETS)

CROSSOVER_BOUNDS = (1.0, 1e6)  # [Hz]
ZERO_BOUNDS = (0.1, 1e7)  # [Hz]
PIEZO_HZ_BOUNDS = (10.0, 1e8)  # [Hz]
PIEZO_Q_BOUNDS = (0.1, 1e5)  # [-]
PREAMP_BOUNDS = (1.0, 1e9)  # [Hz]
DELAY_US_BOUNDS = (0.0, 1e5)  # [µs]: up to 0.1 s
SCAN_SPAN_BOUNDS = (1.5, 1000.0)  # [-] the searched parameter from value/span to value·span
SCAN_POINTS = 21


#: Units of an item's fields, from their names' suffixes (vis_core's to_dict names carry them).
_UNITS = (("_n_per_m", "N/m"), ("_ns_per_m", "N·s/m"), ("_s_per_m", "S/m"), ("_kg_m3", "kg/m³"), ("_m2", "m²"),
          ("_hz", "Hz"), ("_kg", "kg"), ("_pa", "Pa"), ("_n", "N"), ("_t", "T"), ("_s", "s"), ("_m", "m"))


def unit_of(name: str) -> str:
    """The unit of an item's field, from its name's suffix ('-' for a pure number)."""
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return unit
    return "-"


#: A chain item's kind as a person names it (vis_core's ``kind`` keys are file-format names).
KIND_NAMES = {"spring_damper": "spring and damper", "rigid_mass": "rigid mass", "mass": "mass",
              "pneumatic_isolator": "pneumatic isolator", "elastomer_pad": "elastomer pad",
              "coil_spring": "coil spring", "eddy_current_damper": "eddy-current damper",
              "parallel": "in parallel", "series": "in series", "plate": "plate", "stack": "stack"}

#: Field names whose words read wrong when the underscores are just dropped.
_WORDS = {"youngs modulus": "Young's modulus", "poisson ratio": "Poisson's ratio",
          "modulus storage": "storage modulus", "modulus loss factor": "rubber loss factor",
          "beta": "Gent–Lindley β"}


def kind_name(kind) -> str:
    """'spring_damper' → 'spring and damper'; an unknown kind loses its underscores."""
    return KIND_NAMES.get(str(kind), str(kind).replace("_", " "))


def parameter_name(path: tuple, item: dict | None = None) -> str:
    """An item's field as a person names it: ('stiffness_n_per_m',) → 'stiffness',
    ('elements', 0, 'material', 'youngs_modulus_pa') → "elements 1 material Young's modulus", or,
    given the item, the nested element by its label ("coil spring material Young's modulus")."""
    words = []
    node = item
    for k, p in enumerate(path):
        if isinstance(p, int):
            inner = node[p] if isinstance(node, list) and 0 <= p < len(node) else None
            if isinstance(inner, dict) and words and path[k - 1] == "elements":
                words[-1] = str(inner.get("label") or kind_name(inner.get("kind", "element")))[:40]
            else:
                words.append(str(p + 1))
            node = inner
            continue
        node = node.get(p) if isinstance(node, dict) else None
        name = str(p)
        for suffix, _ in _UNITS:
            if name.endswith(suffix) and len(name) > len(suffix):
                name = name[: -len(suffix)]
                break
        words.append(name.replace("_", " "))
    text = " ".join(words)
    for plain_words, person in _WORDS.items():
        if text == plain_words or text.endswith(" " + plain_words):
            text = text[: len(text) - len(plain_words)] + person
    return text


def path_label(path: tuple, item: dict | None = None) -> str:
    """An editor box's label: the field's name and its unit ('stiffness [N/m]')."""
    return f"{parameter_name(path, item)} [{unit_of(str(path[-1]))}]"


def item_title(i: int, item: dict) -> str:
    """'1. viton 1 (spring and damper)'; the kind is left out where the label already says it."""
    lab = str(item.get("label") or kind_name(item.get("kind", "item")))[:40]
    kind = kind_name(item.get("kind", "?"))
    return f"{i + 1}. {lab}" if kind.lower() in lab.lower() else f"{i + 1}. {lab} ({kind})"


def item_name(i: int, item: dict) -> str:
    """An item in a sentence: 'item 1 (viton 1)'."""
    lab = str(item.get("label") or kind_name(item.get("kind", "item")))[:40]
    return f"item {i + 1} ({lab})"


def numeric_fields(item: dict, prefix: tuple = ()) -> list[tuple[tuple, float]]:
    """(path, value) of every number in an item's dict, nested ones included (not bools, not lists of numbers)."""
    out: list[tuple[tuple, float]] = []
    for k, v in item.items():
        if isinstance(v, bool) or k in ("kind",):
            continue
        if isinstance(v, (int, float)) and math.isfinite(v):
            out.append(((*prefix, k), v))
        elif isinstance(v, dict):
            out += numeric_fields(v, (*prefix, k))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for i, x in enumerate(v):
                out += numeric_fields(x, (*prefix, k, i))
    return out


def value_at(item: dict, path: tuple):
    node = item
    for p in path:
        node = node[p]
    return node


def set_path(item: dict, path: tuple, value) -> dict:
    new = copy.deepcopy(item)
    node = new
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    return new


def paper_chain() -> vc.Chain:
    """The paper's Fig. 6 stack as a chain: the measured viton ring under each of six plates."""
    stack = vc.paper_case("fig6").stack
    items: list = []
    for i in range(stack.n):
        items.append(vc.SpringDamper(float(stack.stiffnesses[i]), float(stack.dampings[i]), max_load_n=12.0,
                                     max_load_source="Oliva et al. 1992, Sec. II: K measured with loads up to 12 N",
                                     label=f"viton {i + 1}"))
        items.append(vc.RigidMass(float(stack.masses[i]), label="top plate with the STM" if i == stack.n - 1
                                  else f"plate {i + 1}"))
    return vc.Chain(items, label="paper stack (Fig. 6)")


@lru_cache(maxsize=1)
def paper_chain_json() -> str:
    return json.dumps(paper_chain().to_dict())


@lru_cache(maxsize=64)
def chain_of(text: str) -> vc.Chain:
    """The chain a JSON text describes (shared between sessions: a Chain is immutable)."""
    return vc.Chain.from_dict(json.loads(text))


class InstrumentInputs(Part):
    """The isolation chain and the z feedback loop of the instrument tab."""

    KEY = "instrument"
    FIELDS = {
        "chain_json": Field("isolation chain", url=None, max_chars=MAX_CHAIN_CHARS),
        "preset": Field("instrument preset", url="ipreset"),
        "loop_on": Field("z feedback", url="loop"),
        "controller": Field("loop controller", url="lctl"),
        "crossover_hz": Field("loop crossover", "Hz", url="lfc"),
        "zero_hz": Field("PI zero", "Hz", url="lfz"),
        "piezo_hz": Field("piezo z resonance", "Hz", url="lfp"),
        "piezo_q": Field("piezo Q", url="lqp"),
        "preamp_hz": Field("preamp bandwidth", "Hz", url="lfa"),
        "delay_us": Field("loop delay", "µs", url="ltau"),
        "scan_position": Field("searched item", url=None),
        "scan_path": Field("searched parameter", url=None, max_chars=200),
        "scan_span": Field("search span", "×", url=None),
    }

    chain_json = param.String("", doc="The chain as Chain.to_dict JSON ('' = the paper's Fig. 6 stack).")
    preset = param.Selector(default=PAPER_PRESET, objects=list(PRESETS), doc="The preset the chain came from.")
    loop_on = param.Boolean(True, doc="With the z feedback on, the budget gives S·d and T·d.")
    controller = param.Selector(default="integrator", objects=["integrator", "PI"])
    crossover_hz = param.Number(vc.feedback.DEFAULT_CROSSOVER_HZ, bounds=CROSSOVER_BOUNDS, doc="Ideal loop crossover [Hz].")
    zero_hz = param.Number(3000.0, bounds=ZERO_BOUNDS, doc="PI zero [Hz] (only with the PI controller).")
    piezo_hz = param.Number(vc.feedback.DEFAULT_PIEZO_RESONANCE_HZ, bounds=PIEZO_HZ_BOUNDS, doc="Piezo z resonance [Hz].")
    piezo_q = param.Number(vc.feedback.DEFAULT_PIEZO_Q, bounds=PIEZO_Q_BOUNDS, doc="Piezo quality factor [-].")
    preamp_hz = param.Number(vc.feedback.DEFAULT_PREAMP_BANDWIDTH_HZ, bounds=PREAMP_BOUNDS, doc="Preamp bandwidth [Hz].")
    delay_us = param.Number(vc.feedback.DEFAULT_DELAY_S * 1e6, bounds=DELAY_US_BOUNDS, doc="Loop delay [µs].")
    scan_position = param.Integer(-1, bounds=(-1, MAX_PAGE_ITEMS - 1), doc="Item searched (-1: no search).")
    scan_path = param.String("", doc="JSON path of the searched parameter in that item, e.g. '[\"stiffness_n_per_m\"]'.")
    scan_span = param.Number(10.0, bounds=SCAN_SPAN_BOUNDS, doc="Search from value/span to value·span.")

    # -- what the state means ------------------------------------------------------------------
    def chain_text(self) -> str:
        return self.chain_json or paper_chain_json()

    def chain(self) -> vc.Chain:
        return chain_of(self.chain_text())

    def items(self) -> list[dict]:
        return list(json.loads(self.chain_text())["items"])

    def loop(self, values: dict | None = None) -> vc.FeedbackLoop | None:
        v = self.values() if values is None else values
        return loop_of(v)

    def submit_item_value(self, position: int, path: tuple, value) -> bool:
        """One number of one chain item, as typed: parsed here, the chain built by vis_core. A
        refusal names the item, the parameter, the value and what is valid, and keeps the last
        good chain. An integer field (a count) stays an integer."""
        items = self.items()
        try:
            if not 0 <= position < len(items):
                raise InputError("chain item", position + 1, f"an item from 1 to {len(items)}")
            try:
                old = value_at(items[position], path)
            except (KeyError, IndexError, TypeError):
                raise InputError(f"parameter of {item_name(position, items[position])}", parameter_name(path),
                                 "one of the parameters the editor shows") from None
            what = f"{parameter_name(path, items[position])} of {item_name(position, items[position])}"
            unit = unit_of(str(path[-1]))
            in_unit = f", in {unit}" if unit != "-" else ""
            integer = isinstance(old, int) and not isinstance(old, bool)
            x = coerce.real(what, value, ("an integer" if integer else "a number") + in_unit)
            if not math.isfinite(x):
                raise InputError(what, value, f"a finite number{in_unit}")  # '1e999', as typed, not 'inf'
            new = int(x) if integer and x.is_integer() else x
            items[position] = set_path(items[position], path, new)
            data = json.loads(self.chain_text())
            data["items"] = items
            try:
                vc.Chain.from_dict(data)
            except vc.StackValueError as exc:
                raise item_refusal(what, new, unit, str(path[-1]), exc) from None
        except InputError as exc:
            self.refuse(str(exc), fields=("chain_json",))
            return False
        return self.submit(chain_json=json.dumps(data))

    def submit_partial(self, changes: dict) -> list[str]:
        """A link: it names the preset but cannot hold a chain (up to 200 000 characters), so a
        link's preset brings its own chain, as choosing it on the page does."""
        preset = changes.get("preset")
        if "chain_json" not in changes and preset in PRESETS and preset != self.preset:
            changes = {**changes, "chain_json": preset_changes(preset)[0]["chain_json"]}
        return super().submit_partial(changes)

    # -- checks ----------------------------------------------------------------------------------
    def check(self, clean: dict) -> None:
        if "chain_json" in clean and clean["chain_json"]:
            clean["chain_json"] = checked_chain_json(clean["chain_json"])
        if {"scan_position", "scan_path"} & set(clean):
            pos = clean.get("scan_position", self.scan_position)
            path = clean.get("scan_path", self.scan_path)
            if pos >= 0:
                text = clean.get("chain_json", self.chain_json) or paper_chain_json()
                scan_value(json.loads(text)["items"], pos, path)  # raises InputError when it is no number there
        loop_keys = {"loop_on", "controller", "crossover_hz", "zero_hz", "piezo_hz", "piezo_q", "preamp_hz", "delay_us"}
        if loop_keys & set(clean):
            candidate = self.values() | {k: v for k, v in clean.items() if k in loop_keys}
            loop = loop_of(candidate)
            if loop is not None:
                m = loop.margins()
                if not m.stable:
                    raise InputError("z feedback loop", describe_loop(candidate), m.failure_message())


def checked_chain_json(text: str) -> str:
    """Canonical JSON of the chain ``text`` describes, or InputError naming what vis_core refused."""
    try:
        data = json.loads(text)
    except (ValueError, RecursionError):
        raise InputError("isolation chain", text[:40], "the JSON of a chain (Chain.to_dict)") from None
    if isinstance(data, dict) and isinstance(data.get("items"), list) and len(data["items"]) > MAX_PAGE_ITEMS:
        raise InputError("isolation chain", f"{len(data['items'])} items", f"at most {MAX_PAGE_ITEMS} elements and masses")
    try:
        chain = vc.Chain.from_dict(data)
    except vc.StackValueError as exc:
        raise InputError("isolation chain", "that change", coerce.clip_text(str(exc), 400)) from None
    return json.dumps(chain.to_dict())


def item_refusal(what: str, value, unit: str, field: str, exc: vc.StackValueError) -> InputError:
    """vis_core's refusal of an edited item, in the words of the page: the item, its parameter,
    the value typed and what vis_core accepts (or which of the item's quantities it would break)."""
    valid = coerce.clip_text(str(exc.valid), 200)
    if unit != "-" and unit not in valid:
        valid += f", in {unit}"
    parameter = str(exc.parameter)
    if field.startswith(parameter) or parameter.startswith(field):
        return InputError(what, value, valid)
    shown = coerce.shown(value)
    return InputError(what, value, valid, sentence=(
        f"{what[0].upper()}{what[1:]} cannot be {shown}: with it, the item's {parameter.replace('_', ' ')} would be "
        f"{coerce.shown(exc.value)}, and it takes {valid}."))


def readable_chain_json(chain: vc.Chain) -> str:
    """A chain's JSON with every number rounded to what its box shows (:func:`coerce.readable`):
    a preset's derived values (√2 Hz from 'isolates above 2 Hz', a ring's 17.7 mg from its torus
    volume) are loaded as 1.41 Hz and 1.77e-05 kg. The change, at most half a unit of the third
    digit (0.5 %), is below what the sources state."""
    return json.dumps(coerce.readable(chain.to_dict()))


@lru_cache(maxsize=len(PRESETS))
def preset_chain_json(preset_id: str) -> str:
    """The chain JSON a preset loads, as the state holds it after its check ('' for the paper's stack)."""
    text = preset_changes(preset_id)[0]["chain_json"]
    return checked_chain_json(text) if text else ""


def edited_chain_json(values: dict) -> str | None:
    """The chain of the instrument's values when it is not its preset's own (a link must carry it)."""
    text = values["chain_json"]
    if values["preset"] not in PRESETS or text == preset_chain_json(values["preset"]):
        return None
    return text or paper_chain_json()


def loop_of(v: dict) -> vc.FeedbackLoop | None:
    """The loop the values describe (None with the feedback off)."""
    if not v["loop_on"]:
        return None
    kw = dict(piezo_resonance_hz=v["piezo_hz"], piezo_q=v["piezo_q"], preamp_bandwidth_hz=v["preamp_hz"],
              delay_s=v["delay_us"] * 1e-6)
    if v["controller"] == "PI":
        return vc.FeedbackLoop.pi(v["crossover_hz"], v["zero_hz"], **kw)
    return vc.FeedbackLoop.integrator(v["crossover_hz"], **kw)


def describe_loop(v: dict) -> str:
    pi = f", zero {wording.number(v['zero_hz'], 6)} Hz" if v["controller"] == "PI" else ""
    return (f"{v['controller']} at {wording.number(v['crossover_hz'], 6)} Hz{pi}, piezo {wording.number(v['piezo_hz'], 6)} Hz Q {wording.number(v['piezo_q'], 6)}, "
            f"preamp {wording.number(v['preamp_hz'], 6)} Hz, delay {wording.number(v['delay_us'], 6)} µs")


def preset_changes(preset_id: str) -> tuple[dict, dict]:
    """(instrument changes, floor/head changes) that load a preset."""
    if preset_id == PAPER_PRESET:
        return ({"preset": PAPER_PRESET, "chain_json": "", "loop_on": True, "controller": "integrator",
                 "crossover_hz": vc.feedback.DEFAULT_CROSSOVER_HZ}, {"head_f0_hz": vc.budget.PAPER_HEAD_F0_HZ})
    p = vc.chain_preset(preset_id)
    inst = p.instrument
    changes: dict = {"preset": preset_id, "chain_json": readable_chain_json(inst.chain), "loop_on": inst.loop is not None}
    if inst.loop is not None:
        lp = inst.loop
        pi = lp.proportional_gain_v > 0
        fc = lp.integrator_crossover_hz
        zero = lp.integral_gain_v_per_s / (2 * math.pi * lp.proportional_gain_v) if pi else 3000.0
        if pi:  # FeedbackLoop.pi's crossover from its integrator part: f_c = f_i √(1 + (f_c/f_z)²)
            fc = fc / math.sqrt(max(1e-300, 1.0 - (fc / zero) ** 2)) if fc < zero else fc
        loop = {"crossover_hz": fc, "zero_hz": zero, "piezo_hz": lp.piezo_resonance_hz, "piezo_q": lp.piezo_q,
                "preamp_hz": lp.preamp_bandwidth_hz, "delay_us": lp.delay_s * 1e6}
        # derived (the PI crossover, the zero, µs from s): loaded as their boxes and the link show them
        changes |= {"controller": "PI" if pi else "integrator", **coerce.readable(loop)}
    floor = {"head_f0_hz": inst.head_f0_hz, "head_q": inst.head_q}
    if p.floor in vc.FLOOR_CRITERIA:
        floor |= {"floor_source": "criterion", "criterion": p.floor}
    return changes, floor


def scan_value(items: list, position: int, path_json: str) -> float:
    """The number at ``path_json`` (a JSON list of keys) in item ``position``; InputError if there is none."""
    try:
        path = json.loads(path_json)
        node = items[position]
        for key in path:
            node = node[key]
    except (ValueError, IndexError, KeyError, TypeError):
        raise InputError("searched parameter", coerce.clip_text(path_json, 60),
                         "a number of the chosen item (choose the item, then its parameter)") from None
    if isinstance(node, bool) or not isinstance(node, (int, float)) or not math.isfinite(node) or node <= 0:
        raise InputError("searched parameter", coerce.clip_text(path_json, 60), "a positive number of the chosen item")
    return float(node)
