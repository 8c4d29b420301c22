"""Links and design files reproduce the whole page: design, view settings, pins, every tab's inputs."""

import json

import pytest

import vis_core as vc
from stm_vis_app import persistence
from stm_vis_app.session_state import SessionState

CASE_IDS = list(vc.PAPER_CASES)


def everything(state):
    """What a colleague must see: every user field of every part (the derived stack too)."""
    out = {"stack": state.design.stack}
    for key, part in state.parts.items():
        out |= {f"{key}.{n}": getattr(part, n) for n in type(part).FIELDS}
    return out


def busy_state() -> SessionState:
    """A state far from the defaults in every part."""
    s = SessionState()
    s.apply_preset("fig6")
    s.view.submit(target_db=-100.0, stages=[2, 5], k_selected=2000.0, freq_range=(0.5, 5e3), trend_dampings=[2, 20])
    s.pin_current()
    s.design.submit_cell(1, "eta", 0.3)
    s.floor.submit(criterion="VC-E", head_f0_hz=12000.0, head_q=3.0, target_pm=5.0)
    s.search.submit(rubber="custom", stiffness=2e4, damping=1.0, requirement="gap noise", criterion="VC-D",
                    max_stages=5, n_plate_masses=15, target_pm=10.0, robust=True, k_spread_pct=7.0, c_spread_pct=12.5,
                    spread_distribution="uniform", draws=400, min_probability_pct=99.0)
    s.rubber.submit(force_unit="N", deflection_unit="mm", ring_mass=0.2, damping_model="hysteretic")
    s.page.submit(tab="budget")
    return s


def test_a_link_reproduces_every_part():
    a = busy_state()
    query = persistence.query_of(a)
    assert len(query) < 2000  # a link, not a file
    b = SessionState()
    assert persistence.apply_query(b, query) == []
    assert everything(b) == everything(a)
    assert persistence.query_of(b) == query


def test_a_link_is_one_change_and_missing_keys_mean_defaults():
    a = busy_state()
    heard = []
    a.on_change(heard.append)
    assert persistence.apply_query(a, "n=4") == []
    fresh = SessionState()
    fresh.design.submit(n=4)
    assert everything(a) == everything(fresh)
    assert len(heard) == 1


def test_a_preset_link_keeps_the_preset():
    a = SessionState()
    a.apply_preset("fig2")
    q = persistence.query_of(a)
    assert q.startswith("preset=fig2")
    b = SessionState()
    persistence.apply_query(b, q)
    assert b.design.preset == "fig2" and b.design.stack == vc.PAPER_CASES["fig2"].stack


def test_a_link_with_bad_values_keeps_the_good_ones_and_reports_the_bad():
    s = SessionState()
    bad = persistence.apply_query(s, "?n=4&K=-7&C=abc&gap=0&zzz=1")
    assert s.design.n == 4 and s.design.stiffness == 8.1e4 and s.design.damping == 5.0
    text = " ".join(bad)
    assert "K (stiffness) cannot be -7" in text and "C (damping) cannot be 'abc'" in text
    assert "gap-noise target cannot be 0" in text and "zzz" in text
    assert s.design.error  # shown in the page


def test_a_huge_link_is_refused_unread():
    s = SessionState()
    bad = persistence.apply_query(s, "n=" + "9" * 100_000)
    assert bad and "at most 8192 characters" in bad[0] and len(bad[0]) < 300


def test_a_link_cannot_carry_a_floor_file():
    s = SessionState()
    persistence.apply_query(s, "floorsrc=file")
    assert s.floor.floor_source == "criterion"
    assert "uploaded floor spectrum" in s.design.error


@pytest.mark.parametrize("setup", ["default", "fig6", "fig2", "busy"])
def test_json_export_import_round_trip(setup):
    a = busy_state() if setup == "busy" else SessionState()
    if setup in CASE_IDS:
        a.apply_preset(setup)
    text = persistence.to_json(a)
    data = json.loads(text)  # plain JSON
    assert data["format"] == "stm-vis design" and data["version"] == 2
    b = SessionState()
    assert persistence.load_json(b, text.encode("utf-8")), b.design.error
    assert everything(b) == everything(a)
    assert json.loads(persistence.to_json(b)) == data


def test_json_carries_uploaded_files():
    from tests.app.test_budget_views import criterion_csv

    a = SessionState()
    assert a.floor.load_file(criterion_csv("VC-B"), "lab floor.csv")
    text = persistence.to_json(a)
    b = SessionState()
    assert persistence.load_json(b, text)
    assert b.floor.floor_source == "file" and b.floor.file_name == "lab floor.csv"
    assert (b.floor.floor_file.displacement_psd == a.floor.floor_file.displacement_psd).all()


def test_version_1_files_still_load():
    v1 = {"format": "stm-vis design", "version": 1,
          "parameters": {"n": 4, "stiffness": 2e4, "freq_range": [1, 100], "target_db": -90},
          "pinned": [{"label": "old", "stack": vc.Stack.uniform(3, 0.1, 1e3, 1.0).to_dict()}]}
    s = SessionState()
    assert persistence.load_json(s, json.dumps(v1)), s.design.error
    assert s.design.n == 4 and s.design.stiffness == 2e4 and s.view.freq_range == (1.0, 100.0)
    assert s.view.target_db == -90 and s.pins.pinned[0]["label"] == "old"


@pytest.mark.parametrize(
    "text, fragment",
    [
        (b"\xff\xfe", "not valid UTF-8 JSON"),
        ("{not json", "not valid UTF-8 JSON"),
        ('{"a": 1}', "not a design saved by stm-vis"),
        ('{"format": "stm-vis design", "parameters": {"K": 1}}', "unknown parameters: K"),
        ('{"format": "stm-vis design", "parameters": {"stiffness": -3}}', "K (stiffness) cannot be -3"),
        ('{"format": "stm-vis design", "parameters": {"masses": [1, "x"], "mode": "per stage"}}', "M per stage (value 2) cannot be 'x'"),
        ('{"format": "stm-vis design", "version": 2, "floor": {"head_q": "1e9"}}', "head Q cannot be 1×10⁹"),
        ('{"format": "stm-vis design", "version": 2, "view": {"nope": 1}}', "view.nope"),
    ],
)
def test_bad_design_files_are_refused_with_a_reason(text, fragment):
    s = SessionState()
    before = everything(s)
    assert persistence.load_json(s, text, source="File 'x.json'") is False
    assert fragment in s.design.error
    assert everything(s) == before


def test_oversized_design_file_is_refused_before_parsing():
    from stm_vis_app import limits

    s = SessionState()
    budget = persistence.MAX_DESIGN_FILE_BYTES
    assert budget == 5 * limits.MAX_UPLOAD_BYTES  # four embedded files at most, one as base64
    assert not persistence.load_json(s, b" " * (budget + 1), source="File 'big.json'")
    assert "big.json" in s.design.error and f"{budget:,} bytes" in s.design.error  # just over: in full


def _edit_chain(state, item: int, field: str, value: float) -> str:
    """Edit one number of the instrument's chain as the editor does (a new chain JSON)."""
    data = json.loads(state.instrument.chain_text())
    data["items"][item][field] = value
    assert state.instrument.submit(chain_json=json.dumps(data)), state.instrument.error
    return state.instrument.chain_json


def test_a_link_carries_an_edited_chain():
    """A link made after editing the chain shows that chain (it used to show the preset's)."""
    from stm_vis_app.instrument_inputs import preset_changes

    a = SessionState()
    assert a.instrument.submit(**preset_changes("oliva1998")[0])
    assert persistence.LINK_CHAIN_KEY not in persistence.query_of(a)  # the preset brings its own chain
    edited = _edit_chain(a, 2, "stiffness_n_per_m", 12345.0)
    query = persistence.query_of(a)
    assert f"{persistence.LINK_CHAIN_KEY}=" in query and len(query) < persistence.MAX_QUERY_CHARS
    b = SessionState()
    assert persistence.apply_query(b, query) == []
    assert b.instrument.preset == "oliva1998" and b.instrument.chain_json == edited
    assert b.instrument.chain().items[2].stiffness == 12345.0
    # the paper's stack edited (its state holds '' until edited) travels too
    c = SessionState()
    edited = _edit_chain(c, 0, "damping_ns_per_m", 2.5)
    d = SessionState()
    assert persistence.apply_query(d, persistence.query_of(c)) == [] and d.instrument.chain_json == edited


def test_a_link_without_a_chain_gives_its_presets_chain():
    """Missing keys mean defaults: a page with an edited chain opened at a plain link loses the edit."""
    a = SessionState()
    _edit_chain(a, 0, "damping_ns_per_m", 2.5)
    assert persistence.apply_query(a, "ipreset=okano1987") == []
    from stm_vis_app.instrument_inputs import preset_chain_json

    assert a.instrument.chain_json == preset_chain_json("okano1987")
    assert persistence.apply_query(a, "") == [] and a.instrument.chain_json == ""


def test_a_chain_too_long_for_a_link_is_marked_and_explained():
    a = SessionState()
    data = json.loads(a.instrument.chain_text())
    rng = __import__("random").Random(1)  # incompressible labels: the token exceeds MAX_LINK_CHAIN_CHARS
    for item in data["items"]:
        item["source"] = "".join(rng.choice("abcdefghijklmnopqrstuvwxyz0123456789") for _ in range(300))
    assert a.instrument.submit(chain_json=json.dumps(data)), a.instrument.error
    query = persistence.query_of(a)
    assert f"{persistence.LINK_CHAIN_KEY}={persistence.LINK_CHAIN_TOO_LONG}" in query
    b = SessionState()
    bad = persistence.apply_query(b, query)
    assert len(bad) == 1 and "too long for a link" in bad[0] and "design JSON" in bad[0]
    assert b.instrument.chain_json == ""  # the preset's (the paper's) chain, not half a chain


@pytest.mark.parametrize(("token", "words"), [
    ("%25%25not-base64", "a chain saved by this app"),
    ("x" * (persistence.MAX_LINK_CHAIN_CHARS + 1), f"at most {persistence.MAX_LINK_CHAIN_CHARS} characters"),
])
def test_a_broken_chain_in_a_link_is_refused_and_the_rest_kept(token, words):
    b = SessionState()
    bad = persistence.apply_query(b, f"lfc=200&{persistence.LINK_CHAIN_KEY}={token}")
    assert len(bad) == 1 and "the link's isolation chain" in bad[0] and words in bad[0], bad
    assert b.instrument.crossover_hz == 200 and b.instrument.chain_json == ""


def test_a_small_chain_token_cannot_inflate_into_a_large_one():
    import base64
    import zlib

    from stm_vis_app.instrument_inputs import MAX_CHAIN_CHARS

    bomb = base64.urlsafe_b64encode(zlib.compress(b" " * (4 * MAX_CHAIN_CHARS), 9)).decode().rstrip("=")
    assert len(bomb) <= persistence.MAX_LINK_CHAIN_CHARS  # small in the link, four times the limit inflated
    bad = persistence.apply_query(SessionState(), f"{persistence.LINK_CHAIN_KEY}={bomb}")
    assert len(bad) == 1 and f"a chain of at most {MAX_CHAIN_CHARS:,} bytes" in bad[0], bad


def test_a_valid_token_of_a_bad_chain_is_refused_by_the_chain_check():
    token = persistence.link_chain_token(json.dumps({"items": [{"kind": "no such element"}]}))
    bad = persistence.apply_query(SessionState(), f"{persistence.LINK_CHAIN_KEY}={token}")
    assert len(bad) == 1 and "isolation chain" in bad[0], bad


def test_links_and_files_naming_the_paper_viton_by_its_former_label_still_load():
    """The search's paper-viton choice was "viton (paper: K 8.12e4, C 3.5)" until its K was written
    without e-notation; links and design files saved before keep working and mean the same rubber."""
    from urllib.parse import quote

    from stm_vis_app.search_inputs import FORMER_RUBBER_CHOICES, RUBBER_CHOICES

    (former,) = FORMER_RUBBER_CHOICES
    a = SessionState()
    a.search.submit(rubber="custom")
    assert persistence.apply_query(a, "s_rubber=" + quote(former)) == []
    assert a.search.rubber == RUBBER_CHOICES[0] and "e4" not in a.search.rubber
    b = SessionState()
    b.search.submit(rubber="custom")
    saved = json.loads(persistence.to_json(SessionState()))
    saved["search"]["rubber"] = former
    assert persistence.load_json(b, json.dumps(saved))
    assert b.search.rubber == RUBBER_CHOICES[0]
    assert b.search.rubber_properties().stiffness == vc.MATERIALS["viton_toroidal_oliva1992"].stiffness
