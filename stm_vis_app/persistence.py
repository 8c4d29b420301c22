"""Links and design files: everything a colleague needs to see the same page.

* **Links** (:func:`query_of`, :func:`apply_query`): every part's fields that differ from their
  defaults, under each field's ``url`` key (stm_vis_app/parts.py). Numbers are written as
  their boxes show them (:func:`stm_vis_app.coerce.entry_text`: exact, no trailing ".0"), lists
  as comma-separated numbers, pins compactly (stm_vis_app/pins.py). Reading goes through each
  part's own coercion (the same rules as a
  widget); a bad value is reported and the good ones are kept. Missing keys mean defaults.
  A query over :data:`MAX_QUERY_CHARS` is refused unread.
* **Design files** (:func:`to_json`, :func:`load_json`): version 2 holds every part's fields, the
  pins and the uploaded files (floor spectrum, rubber measurements, measured transmissibility,
  measured tip–sample noise) as text (base64 for a file that is not UTF-8), so a file reproduces the page completely;
  version 1 files (the design and view settings only) still load. An embedded file goes
  through the same reader and the same size limit as an upload.

An edited isolation chain (the instrument tab) travels in the link as ``ichain``: its JSON
zlib-compressed, base64url, when that takes at most :data:`MAX_LINK_CHAIN_CHARS` characters (an
edited paper stack takes about 500, the largest preset about 1 300). A chain that is a preset's own
is not written: the preset brings it. A longer edited chain is marked ``ichain=long``, and the page
opened from it says to load the design JSON instead.

What a link cannot carry: uploaded floor spectra, tip–sample noise spectra and rubber
measurements. A link made while a floor file is in use says so when opened (the budget then uses
the criterion); one made with a noise file names it (``gn_file``) and the page opened from it says
to load the design JSON (its reading settings travel as fields); the rubber's
measured K, C and η are carried as numbers. A measured transmissibility travels in the link
(``m_name``, and ``m_file``: the file zlib-compressed, base64url) when that takes at most
:data:`MAX_LINK_FILE_CHARS` characters; a larger one is named in the link, and the page opened
from it says to load the design JSON instead.
"""

from __future__ import annotations

import base64
import binascii
import functools
import json
import math
import urllib.parse
import zlib
from typing import Any

import vis_core as vc
from stm_vis_app import coerce, limits
from stm_vis_app.coerce import InputError
from stm_vis_app.instrument_inputs import MAX_CHAIN_CHARS, PRESETS, edited_chain_json, preset_chain_json
from stm_vis_app.parts import Part
from stm_vis_app.pins import from_compact, to_compact
from vis_core import wording

FORMAT = "stm-vis design"
VERSION = 2
#: Longest query accepted [characters]: 30 per-stage values × 4 lists and 6 pins fit in ~6 kB.
MAX_QUERY_CHARS = 8192
#: Files embedded in a design JSON: part key -> ((bytes field, name field, loader method), ...)
FILES = {"floor": (("file_bytes", "file_name", "load_file"),),
         "rubber": (("load_bytes", "load_name", "load_file"), ("ring_bytes", "ring_name", "ring_file")),
         "measured": (("file_bytes", "file_name", "load_saved"),),
         "gapnoise": (("file_bytes", "file_name", "load_saved"),)}
#: A link's name of the measured tip–sample noise file in use (a link does not carry the file).
LINK_GAP_NOISE_KEY = "gn_file"
#: Longest measured-transmissibility file a link carries, compressed and encoded [characters]:
#: with every other field the query stays under MAX_QUERY_CHARS, and under the 8 kB request
#: line that proxies such as nginx accept by default (large_client_header_buffers).
MAX_LINK_FILE_CHARS = 4000
LINK_FILE_KEYS = ("m_name", "m_file")
#: Largest design file read [bytes]: it may embed a spectrum, two rubber measurements and a
#: measured transmissibility (each within the upload limit), one of them base64 (4/3 larger).
MAX_DESIGN_FILE_BYTES = 5 * limits.MAX_UPLOAD_BYTES


#: Longest edited chain a link carries, compressed and encoded [characters]: with a measured file
#: (MAX_LINK_FILE_CHARS) and the other fields the query stays under MAX_QUERY_CHARS.
MAX_LINK_CHAIN_CHARS = 2500
LINK_CHAIN_KEY = "ichain"
#: ``ichain``'s value for an edited chain too long for a link (never a token: tokens are longer).
LINK_CHAIN_TOO_LONG = "long"


@functools.lru_cache(maxsize=16)
def _token(data: bytes, max_chars: int) -> str | None:
    """Bytes as link text (zlib, base64url without padding), or None when longer than ``max_chars``."""
    if len(data) > 16 * max_chars:  # numbers and JSON never compress 16×: not worth compressing
        return None
    token = base64.urlsafe_b64encode(zlib.compress(data, 9)).decode("ascii").rstrip("=")
    return token if len(token) <= max_chars else None


def _token_bytes(token: str, what: str, max_chars: int, max_bytes: int, noun: str) -> bytes:
    """Inverse of :func:`_token`, bounded: the text is measured before it is decoded, and it never
    inflates beyond ``max_bytes`` (a small token cannot expand into a large file)."""
    if len(token) > max_chars:
        raise InputError(what, token, f"at most {max_chars} characters")
    try:
        raw = base64.urlsafe_b64decode(token + "=" * (-len(token) % 4))
        inflate = zlib.decompressobj()
        data = inflate.decompress(raw, max_bytes + 1)
    except (binascii.Error, ValueError, zlib.error):
        raise InputError(what, token, f"{noun} saved by this app") from None
    if len(data) > max_bytes or inflate.unconsumed_tail:
        raise InputError(what, token, f"{noun} of at most {wording.byte_count(max_bytes)}")
    return data


def link_file_token(data: bytes) -> str | None:
    """The link's text of a measured file, or None when too long for a link."""
    return _token(data, MAX_LINK_FILE_CHARS)


def link_file_bytes(token: str) -> bytes:
    """Inverse of :func:`link_file_token`, bounded: never inflates beyond the upload limit."""
    return _token_bytes(token, "the link's measured file", MAX_LINK_FILE_CHARS, limits.MAX_UPLOAD_BYTES, "a file")


def link_chain_token(chain_json: str) -> str:
    """The link's ``ichain`` value of an edited chain: its token, or LINK_CHAIN_TOO_LONG."""
    return _token(chain_json.encode("utf-8"), MAX_LINK_CHAIN_CHARS) or LINK_CHAIN_TOO_LONG


def link_chain_json(token: str) -> str:
    """Inverse of :func:`link_chain_token` (InputError for a token this app did not write)."""
    data = _token_bytes(token, "the link's isolation chain", MAX_LINK_CHAIN_CHARS, MAX_CHAIN_CHARS, "a chain")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError("the link's isolation chain", token, "a chain saved by this app") from None


def _url_text(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):  # as its box shows it ('81200', not '81200.0'), which reads back exactly
        return coerce.entry_text(value) if math.isfinite(value) else str(value)
    if isinstance(value, (list, tuple)):
        return ",".join(_url_text(v) for v in value)
    return str(value)


def query_items(parts: dict[str, dict[str, Any]], part_classes: dict[str, type[Part]]) -> list[tuple[str, str]]:
    """(key, text) of every field that differs from its default, in a stable order."""
    items = []
    for key, cls in part_classes.items():
        values = parts[key]
        for name, field in cls.FIELDS.items():
            if field.url is None:
                continue
            value, default = values[name], cls.param[name].default
            if value == default or value is None:
                continue
            if key == "pins":
                items.append((field.url, json.dumps(to_compact(value), separators=(",", ":"), ensure_ascii=False)))
            else:
                items.append((field.url, _url_text(value)))
        if key == "instrument" and (edited := edited_chain_json(values)) is not None:
            items.append((LINK_CHAIN_KEY, link_chain_token(edited)))
        if key == "measured" and values.get("file_bytes"):
            items.append((LINK_FILE_KEYS[0], str(values.get("file_name") or "measurement")))
            token = link_file_token(bytes(values["file_bytes"]))
            if token is not None:
                items.append((LINK_FILE_KEYS[1], token))
        if key == "gapnoise" and values.get("file_bytes"):
            items.append((LINK_GAP_NOISE_KEY, str(values.get("file_name") or "noise file")))
    return items


def query_of_values(values: dict[str, dict], classes: dict[str, type[Part]]) -> str:
    """The query string (without '?') of part values."""
    return urllib.parse.urlencode(query_items(values, classes), quote_via=urllib.parse.quote)


def query_of(state) -> str:
    """The query string (without '?') that reproduces ``state``."""
    return query_of_values({k: p.values() for k, p in state.parts.items()}, {k: type(p) for k, p in state.parts.items()})


def _url_fields(state) -> dict[str, tuple[str, str]]:
    out = {}
    for key, part in state.parts.items():
        for name, field in type(part).FIELDS.items():
            if field.url:
                out[field.url] = (key, name)
    return out


def parse_query(search: str) -> dict[str, str]:
    if not isinstance(search, str):
        raise InputError("link", search, "a query string")
    if len(search) > MAX_QUERY_CHARS:
        raise InputError("link", search, f"a query of at most {MAX_QUERY_CHARS} characters")
    return dict(urllib.parse.parse_qsl(search.lstrip("?"), keep_blank_values=True, max_num_fields=200))


def apply_query(state, search: str) -> list[str]:
    """Bring ``state`` to what the link says (missing keys: defaults); one change. Returns refusals."""
    try:
        given = parse_query(search)
    except (InputError, ValueError) as exc:
        msg = str(exc) if isinstance(exc, InputError) else f"The link could not be read ({coerce.clip_text(str(exc))})."
        state.design.refuse(msg)
        return [msg]
    fields = _url_fields(state)
    unknown = sorted(k for k in given if k not in fields and k not in (*LINK_FILE_KEYS, LINK_CHAIN_KEY, LINK_GAP_NOISE_KEY))
    bad = [f"The link's {coerce.clip_text(', '.join(unknown), 80)!s} {'is' if len(unknown) == 1 else 'are'} not known "
           "to this version and was ignored."] if unknown else []
    per_part: dict[str, dict] = {key: {} for key in state.parts}
    for url_key, text in given.items():
        if url_key in fields:
            key, name = fields[url_key]
            per_part[key][name] = text
    with state.batch():
        preset = per_part["design"].pop("preset", "custom")
        if preset != "custom":
            if not state.apply_preset(preset):
                bad.append(state.design.error)
        if "gapnoise" in state.parts:  # before its settings: they re-read a file it keeps
            bad += _gap_noise_file_of_link(state.parts["gapnoise"], given)
        for key, part in state.parts.items():
            cls = type(part)
            changes = {}
            for name, field in cls.FIELDS.items():
                if field.url is None or (key == "design" and name == "preset"):
                    continue
                if name in per_part[key]:
                    text = per_part[key][name]
                    if key == "pins":
                        try:
                            text = from_compact(json.loads(text)) if len(text) <= MAX_QUERY_CHARS else text
                        except ValueError as exc:
                            bad.append(str(exc) if isinstance(exc, InputError) else
                                       f"pinned designs cannot be {coerce.shown(text)}: it takes designs saved by this app.")
                            continue
                    changes[name] = _from_url_text(cls.param[name], text)
                elif preset == "custom" or key not in ("design", "view"):
                    default = cls.param[name].default
                    changes[name] = list(default) if isinstance(default, list) else default
            if key == "floor" and per_part[key].get("floor_source") == "file" and part.floor_file is None:
                changes.pop("floor_source", None)
                bad.append("The link was made with an uploaded floor spectrum, which a link cannot carry; the budget "
                           "uses the floor criterion. Load the design JSON to see the measured floor.")
            if key == "instrument":
                chain_changes, chain_bad = _chain_of_link(changes.get("preset", cls.param["preset"].default), given)
                changes |= chain_changes
                bad += chain_bad
            bad += part.submit_partial(changes)
        if "measured" in state.parts:
            bad += _measured_file_of_link(state.parts["measured"], given)
        if preset != "custom" and not state.matches_preset(preset):
            state.design.apply({"preset": "custom"})
    if bad:
        state.design.refuse(" ".join(bad))
    return bad


def _chain_of_link(preset: str, given: dict) -> tuple[dict, list[str]]:
    """The chain the link holds (its preset's own when it holds none) and what was refused."""
    token = given.get(LINK_CHAIN_KEY)
    own = {"chain_json": preset_chain_json(preset)} if preset in PRESETS else {}
    if token is None:
        return own, []
    if token == LINK_CHAIN_TOO_LONG:
        return own, ["The link was made with an edited isolation chain too long for a link; the instrument tab "
                     "shows its preset's chain. Load the design JSON to see the edited chain."]
    try:
        return {"chain_json": link_chain_json(token)}, []
    except InputError as exc:
        return own, [str(exc)]


def _measured_file_of_link(part, given: dict) -> list[str]:
    """Read the link's measured file (or forget the page's: a link without one has none)."""
    name = given.get(LINK_FILE_KEYS[0])
    if name is None:
        if part.file_bytes is not None:
            part.clear_file()
        return []
    name = coerce.clip_text(name, 80)
    if LINK_FILE_KEYS[1] not in given:
        return [f"The link was made with the measured file {name!r}, too large for a link; "
                "load the design JSON to see the measurement."]
    try:
        data = link_file_bytes(given[LINK_FILE_KEYS[1]])
    except InputError as exc:
        return [str(exc)]
    return [] if part.load_saved(data, name) else [part.error]


def _gap_noise_file_of_link(part, given: dict) -> list[str]:
    """A link names the noise file it was made with but cannot carry it: the page keeps a file of
    that name it already has, else says where the file is; a link without one has none."""
    name = given.get(LINK_GAP_NOISE_KEY)
    if name is None:
        if part.file_bytes is not None:
            part.clear_file()
        return []
    name = coerce.clip_text(name, 80)
    if part.file_bytes is not None and part.file_name == name:
        return []
    if part.file_bytes is not None:
        part.clear_file()
    return [f"The link was made with the measured tip–sample noise file {name!r}, which a link cannot carry; the "
            "budget shows the prediction alone. Load the design JSON to see the measurement."]


def _from_url_text(p, text: str):
    """URL text for a parameter: the part's coercion parses it; 'none' means None where allowed."""
    if text in ("", "none") and getattr(p, "allow_None", False):
        return None
    return text


# --------------------------------------------------------------------------------------------------
# Design files
# --------------------------------------------------------------------------------------------------

def to_json(state) -> str:
    """Every part's fields, the stack and the uploaded files (loadable by :func:`load_json`)."""
    doc: dict[str, Any] = {"format": FORMAT, "version": VERSION, "stack": state.design.stack.to_dict()}
    for key, part in state.parts.items():
        cls = type(part)
        values = {}
        for name in cls.FIELDS:
            value = getattr(part, name)
            values[name] = list(value) if isinstance(value, tuple) else value
        for bytes_field, name_field, _ in FILES.get(key, ()):
            data = getattr(part, bytes_field)
            if data is not None:
                try:
                    saved = {"text": bytes(data).decode("utf-8")}
                except UnicodeDecodeError:  # e.g. a binary universal file: kept byte for byte
                    saved = {"base64": base64.b64encode(bytes(data)).decode("ascii")}
                values[f"file:{bytes_field}"] = {"name": getattr(part, name_field), **saved}
        doc[key] = values
    return json.dumps(doc, indent=2, ensure_ascii=False)


def load_json(state, text, source: str = "design file") -> bool:
    """Load a design saved by :func:`to_json` (or a version 1 file); all or nothing."""
    source = coerce.clip_text(source, 120)
    size = len(text) if isinstance(text, (bytes, bytearray, str)) else 0
    budget = MAX_DESIGN_FILE_BYTES
    if size > budget:
        size_text, limit = wording.size_and_limit(size, budget)
        state.design.refuse(f"{source} is {size_text}; design files up to {limit} are accepted.")
        return False
    try:
        if isinstance(text, (bytes, bytearray)):
            text = bytes(text).decode("utf-8")
        data = json.loads(text)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        state.design.refuse(f"{source} is not valid UTF-8 JSON ({coerce.clip_text(str(exc))}).")
        return False
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        state.design.refuse(f"{source} is not a design saved by stm-vis (no 'format': '{FORMAT}').")
        return False
    if data.get("version", 1) == 1:
        return _load_v1(state, data, source)
    return _load_v2(state, data, source)


def _refuse(state, source: str, exc: InputError) -> bool:
    state.design.refuse(f"{source}: {exc}")
    return False


def _load_v2(state, data: dict, source: str) -> bool:
    staged: dict[str, dict] = {}
    files: list[tuple[Part, str, bytes, str]] = []
    for key, part in state.parts.items():
        values = data.get(key, {})
        if not isinstance(values, dict):
            return _refuse(state, source, InputError(key, values, "an object of fields"))
        cls = type(part)
        clean = {}
        try:
            for name, value in values.items():
                if name.startswith("file:"):
                    spec = {b: (n, loader) for b, n, loader in FILES.get(key, ())}.get(name[5:])
                    payload = _embedded_file(value) if spec is not None else None
                    if payload is None:
                        raise InputError(f"{key} {name}", value, "a file saved by this app")
                    files.append((part, spec[1], payload, str(value.get("name", "file"))))
                    continue
                if name not in cls.FIELDS:
                    raise InputError(f"{key}.{coerce.clip_text(name, 40)}", value, f"one of {', '.join(cls.FIELDS)}")
                clean[name] = part.coerce(name, value)
            after_files = {}
            if key == "floor" and clean.get("floor_source") == "file" and any(f[0] is part for f in files):
                after_files["floor_source"] = clean.pop("floor_source")  # set once the file is read
            part.check({**clean})
            clean.update({f"after:{k}": v for k, v in after_files.items()})
        except InputError as exc:
            return _refuse(state, source, exc)
        staged[key] = clean
    preset = staged["design"].pop("preset", "custom")
    later = {key: {k[6:]: staged[key].pop(k) for k in list(staged[key]) if k.startswith("after:")} for key in staged}
    with state.batch():
        for key, part in state.parts.items():
            defaults = {n: part.param[n].default for n in type(part).FIELDS if n not in staged[key] and n not in later[key]}
            part.apply({**{n: (list(v) if isinstance(v, list) else v) for n, v in defaults.items()}, **staged[key]})
        for part in state.parts.values():  # a design saved without a measured file has none
            if hasattr(part, "clear_file") and not any(f[0] is part for f in files):
                part.clear_file()
        for part, loader, payload, name in files:
            if not getattr(part, loader)(payload, name):
                state.design.refuse(f"{source}: the embedded file {coerce.clip_text(name)!r} could not be read.")
        for key, values in later.items():
            if values:
                state.parts[key].submit(**values)
        if preset != "custom" and preset in state.design.param["preset"].objects and state.matches_preset(preset):
            state.design.apply({"preset": preset})
    return True


def _embedded_file(value) -> bytes | None:
    """The bytes of a file embedded by :func:`to_json` (``text`` or ``base64``), or None."""
    if not isinstance(value, dict):
        return None
    if isinstance(value.get("text"), str):
        return value["text"].encode("utf-8")
    if isinstance(value.get("base64"), str):
        try:
            return base64.b64decode(value["base64"], validate=True)
        except (binascii.Error, ValueError):
            return None
    return None


V1_KEYS = {"preset": ("design", "preset"), "n": ("design", "n"), "mass": ("design", "mass"),
           "stiffness": ("design", "stiffness"), "damping": ("design", "damping"),
           "loss_factor": ("design", "loss_factor"), "mode": ("design", "mode"), "masses": ("design", "masses"),
           "stiffnesses": ("design", "stiffnesses"), "dampings": ("design", "dampings"),
           "loss_factors": ("design", "loss_factors"), "freq_range": ("view", "freq_range"),
           "target_db": ("view", "target_db"), "stages": ("view", "stages"), "compare": ("view", "compare"),
           "compare_n": ("view", "compare_n"), "k_range": ("view", "k_range"), "k_selected": ("view", "k_selected"),
           "trend_dampings": ("view", "trend_dampings")}


def _load_v1(state, data: dict, source: str) -> bool:
    params = data.get("parameters")
    if not isinstance(params, dict):
        state.design.refuse(f"{source} is not a design saved by stm-vis (no 'parameters').")
        return False
    unknown = sorted(k for k in params if k not in V1_KEYS)
    if unknown:
        state.design.refuse(f"{source} has unknown parameters: {coerce.clip_text(', '.join(map(str, unknown)))}.")
        return False
    v2 = {"format": FORMAT, "version": VERSION, "design": {}, "view": {}}
    for name, value in params.items():
        key, field = V1_KEYS[name]
        v2[key][field] = value
    if "pinned" in data:
        v2["pins"] = {"pinned": data["pinned"]}
    return _load_v2(state, v2, source)


def stack_of(data: dict) -> vc.Stack:  # pragma: no cover - helper for scripts
    return vc.Stack.from_dict(data["stack"])
