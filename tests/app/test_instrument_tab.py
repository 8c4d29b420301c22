"""The whole-instrument tab: the chain builder, the loop inputs, the budget it draws, refusals.

References: the vis_core API called here on the same chain, loop, floor and head (instrument_budget,
FeedbackLoop.response and margins), the paper's Fig. 6 stack through vis_core.noise_budget for
the default chain with the feedback off, and hand-made item lists for add, remove and move.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app import persistence
from stm_vis_app.instrument_inputs import (
    MAX_PAGE_ITEMS,
    InstrumentInputs,
    item_title,
    numeric_fields,
    paper_chain,
    path_label,
)
from stm_vis_app.page import Page

# data-* attributes carry 6 significant digits
DISPLAY_RTOL = 2e-6


@pytest.fixture
def tab():
    page = Page()
    page.open_tab("instrument")
    yield page
    page.close()


def data_attr(html_text: str, name: str) -> str:
    m = re.search(rf"data-{name}='([^']*)'", html_text)
    assert m, f"no data-{name} in {html_text[:200]}"
    return m.group(1)


def budget_of(page, loop=True):
    i, f = page.state.instrument, page.state.floor
    return vc.instrument_budget(i.chain(), f.floor(), f.head_f0_hz, f.head_q, i.loop() if loop else None, f.target_pm * 1e-12)


def test_default_chain_is_the_papers_stack_and_loop_off_is_its_noise_budget(tab):
    stack = vc.paper_case("fig6").stack
    np.testing.assert_array_equal(tab.state.instrument.chain().node_masses_kg, stack.masses)
    tab.state.instrument.submit(loop_on=False)
    v = tab.views["instrument"]
    f = tab.state.floor
    nb = vc.noise_budget(stack, f.floor(), f.head_f0_hz, f.head_q)
    # a different code path (Stack, noise_budget) on its own grid: the integration rule is
    # exact per power-law segment, and both grids refine every mode, so they agree to 1e-4
    assert float(data_attr(v.verdict.object, "gap-off-pm")) == pytest.approx(nb.gap_rms * 1e12, rel=1e-4)
    assert not v.loop_box.visible and "feedback on" not in v.verdict.object


def test_the_view_draws_what_vis_core_computes(tab):
    v = tab.views["instrument"]
    b = budget_of(tab)
    np.testing.assert_array_equal(v.cum_src.data["f"], b.freq_hz)
    for col, ref in (("off", b.cumulative_gap_loop_off_m), ("on", b.cumulative_gap_loop_on_m),
                     ("topo", b.cumulative_topography_m)):
        drawn = np.asarray(v.cum_src.data[col])
        # zero rms (below the band) is not drawn on a log axis: NaN there, the value elsewhere
        np.testing.assert_array_equal(np.isnan(drawn), ref <= 0)
        np.testing.assert_allclose(drawn[ref > 0], ref[ref > 0] * 1e12, rtol=1e-15)
    for name, value in (("gap-off-pm", b.gap_rms_loop_off_m), ("gap-on-pm", b.gap_rms_loop_on_m),
                        ("topography-pm", b.topography_rms_m)):
        assert float(data_attr(v.verdict.object, name)) == pytest.approx(value * 1e12, rel=DISPLAY_RTOL)
    loop = tab.state.instrument.loop()
    r = loop.response(v.loop_src.data["f"])
    np.testing.assert_array_equal(v.loop_src.data["S"], r.sensitivity_db)
    assert float(data_attr(v.loop_text.object, "phase-margin")) == pytest.approx(loop.margins().phase_margin_deg, rel=1e-3)
    assert "pm rms" in v.verdict.object and "0.5 Hz–20 kHz" in v.verdict.object  # every rms with its band


def test_validity_range_is_shaded(tab):
    iv = tab.views["instrument-inputs"]
    iv.preset.value = "oliva1998"  # a 10 mm aluminium base plate: first flexural mode 811 Hz
    v = tab.views["instrument"]
    fv = tab.state.instrument.chain().validity().lowest_hz
    assert fv == pytest.approx(811.1, rel=1e-3)
    f = np.asarray(v.cum_src.data["f"])
    assert v.shade_src.data == {"x0": [fv], "x1": [f[-1]]}  # from the limit to the plot's end, not beyond
    for item, key in zip(v.shade_items, (v.cum_key, v.spec_key)):
        assert item.visible and "not trusted above 811 Hz" in item.label.value
        assert ("shaded: lumped model not trusted above 811 Hz", "#9e9e9e", "solid", "band") in key.entries()
        assert "not trusted above 811 Hz" in key.div.text  # the phone's list says it too
    assert float(data_attr(v.verdict.object, "validity-hz")) == pytest.approx(fv, rel=DISPLAY_RTOL)
    iv.preset.value = "paper stack (Fig. 6)"
    assert v.shade_src.data == {"x0": [], "x1": []}  # massless viton and rigid plates: no limit stated
    assert not any(item.visible for item in v.shade_items) and "not trusted" not in v.cum_key.div.text


def test_statics_name_each_limits_source_once(tab):
    v = tab.views["instrument"]
    html_text = v.statics.object
    sources = {s.limit_source[:160] for s in tab.state.instrument.chain().statics().elements if s.limit_source}
    assert sources  # the viton rings' load limit has a source
    for text in sources:
        assert html_text.count(text.replace("'", "&#x27;")) == 1  # once, under the table
    assert html_text.count("[1]</span>") == 6  # the six rings point to it


def test_presets_load_chain_loop_and_head(tab):
    iv = tab.views["instrument-inputs"]
    for pid in vc.CHAIN_PRESETS:
        iv.preset.value = pid
        p = vc.chain_preset(pid)
        f = np.geomspace(0.5, 2e4, 40)
        # the preset's chain with every number at 3 significant digits, what the editor's boxes show
        # (√2 Hz is loaded as 1.41 Hz): rounded here by the format itself, not by the app's helper
        rounded = vc.Chain.from_dict(_rounded(p.chain.to_dict()))
        np.testing.assert_array_equal(tab.state.instrument.chain().transmissibility(f), rounded.transmissibility(f))
        for (path, ours), (_, theirs) in zip(_numbers(tab.state.instrument.chain().to_dict()), _numbers(p.chain.to_dict())):
            # half a unit of the third digit: at most 0.5 % from the source's value
            assert abs(ours - theirs) <= 5e-3 * abs(theirs), (pid, path)
        assert tab.state.floor.head_f0_hz == p.instrument.head_f0_hz
        assert (tab.state.instrument.loop() is None) == (p.instrument.loop is None)
        if p.instrument.loop is not None:
            assert tab.state.instrument.loop().integral_gain_v_per_s == pytest.approx(p.instrument.loop.integral_gain_v_per_s,
                                                                                      rel=1e-12)
        assert len(iv.items.options) == len(p.chain.to_dict()["items"])


def _rounded(data):
    if isinstance(data, dict):
        return {k: _rounded(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_rounded(v) for v in data]
    return float(f"{data:.3g}") if isinstance(data, float) else data


def _numbers(data, path=()):
    if isinstance(data, dict):
        return [x for k, v in data.items() for x in _numbers(v, (*path, k))]
    if isinstance(data, list):
        return [x for i, v in enumerate(data) for x in _numbers(v, (*path, i))]
    return [(path, float(data))] if isinstance(data, (int, float)) and not isinstance(data, bool) else []


def test_edit_add_move_remove(tab):
    iv, s = tab.views["instrument-inputs"], tab.state.instrument
    iv.items.value = 0
    field = next(w for w in iv.field_widgets if w.label.startswith("stiffness [N/m]"))
    assert "[N/m]" in field.label
    assert field.value == "81200"
    field.value = "5e4"  # a text box: the state parses what was typed
    assert s.items()[0]["stiffness_n_per_m"] == 5e4 and s.chain().nodes[0].element.stiffness == 5e4
    assert field.value == "50000" and not s.error
    n = len(s.items())
    iv.kind.value = "pneumatic legs (f_n, Q)"
    iv.items.value = 0
    iv.add.clicks += 1  # inserted above item 1: the chain now starts with spring, then air legs
    assert len(s.items()) == n + 1 and s.items()[1]["kind"] == "pneumatic_isolator" and iv.items.value == 1
    iv.up.clicks += 1
    assert s.items()[0]["kind"] == "pneumatic_isolator" and iv.items.value == 0
    iv.down.clicks += 1
    assert s.items()[1]["kind"] == "pneumatic_isolator"
    iv.remove.clicks += 1
    assert len(s.items()) == n and all(x["kind"] != "pneumatic_isolator" for x in s.items())


def test_bad_edits_are_refused_and_keep_the_last_good_chain(tab):
    iv, s = tab.views["instrument-inputs"], tab.state.instrument
    before = s.chain_text()
    iv.items.value = 0
    field = next(w for w in iv.field_widgets if w.label.startswith("stiffness [N/m]"))
    field.value = "-5"
    assert s.chain_text() == before and iv.message.text
    assert s.error == "stiffness of item 1 (viton 1) cannot be -5: it takes a number > 0, in N/m."
    # the box keeps what was typed, marked, while the refusal stands (as every entry of the page)
    assert field.value == "-5" and "entry-refused" in field.css_classes
    field.value = "81200"  # the good value again: the mark and the message go, the chain is the same
    assert s.chain_text() == before and not s.error and "entry-refused" not in field.css_classes
    iv.items.value = 1  # a mass first: the chain would stand on a mass
    iv.up.clicks += 1
    assert s.chain_text() == before and "items[0]" in s.error
    # a chain of two items cannot lose one
    s.submit(chain_json=json.dumps(vc.Chain([vc.SpringDamper(1e4), vc.RigidMass(1.0)]).to_dict()))
    iv.remove.clicks += 1
    assert len(s.items()) == 2 and "at least an element and a mass" in s.error


@pytest.mark.parametrize(
    "changes, needle",
    [
        (dict(crossover_hz=20e3), "gain margin"),  # unstable: refused naming the margin
        (dict(piezo_q=0.0), "piezo Q"),
        (dict(delay_us=-1.0), "loop delay"),
        (dict(crossover_hz=float("nan")), "loop crossover"),
        (dict(chain_json="not json"), "isolation chain"),
        (dict(chain_json=json.dumps({"items": [{"kind": "spring_damper", "stiffness_n_per_m": 1e4}]})), "mass"),
        (dict(chain_json="x" * 300_000), "isolation chain"),
        (dict(chain_json=json.dumps({"items": [{"kind": "rigid_mass", "mass_kg": 1}] * (MAX_PAGE_ITEMS + 2)})), "at most"),
    ],
)
def test_bad_inputs_are_refused_by_name(tab, changes, needle):
    s = tab.state.instrument
    before = s.values()
    assert not s.submit(**changes)
    assert needle in s.error and s.values() == before


def test_the_chain_travels_in_design_files(tab):
    s = tab.state.instrument
    chain = vc.Chain([vc.PneumaticIsolator(1.5, 10.0), vc.RigidMass(50.0), *paper_chain().items])
    assert s.submit(chain_json=json.dumps(chain.to_dict()), crossover_hz=500.0)
    text = persistence.to_json(tab.state)
    other = Page()
    try:
        assert persistence.load_json(other.state, text)
        assert other.state.instrument.chain_text() == s.chain_text() and other.state.instrument.crossover_hz == 500.0
    finally:
        other.close()
    assert "lfc=500" in persistence.query_of(tab.state)


def test_searching_one_parameter_with_the_rest_fixed(tab):
    iv, s = tab.views["instrument-inputs"], tab.state.instrument
    iv.items.value = 0
    iv.scan_field.value = json.dumps(["stiffness_n_per_m"])
    iv.scan_span.value = "10"
    iv.scan_btn.clicks += 1
    r = tab.views["instrument-scan"].drawn
    assert r is not None and r.values.size == 21 and r.current == 8.12e4
    np.testing.assert_allclose(r.values[[0, -1]], [8.12e3, 8.12e5], rtol=1e-12)
    # each margin is the whole instrument's budget with that one ring changed (loop on): the
    # same kernel and grid rule through instrument_budget, independently of the search code
    f, loop, items = tab.state.floor, s.loop(), s.items()
    for k in (0, 7, 20):
        its = list(items)
        its[0] = dict(items[0], stiffness_n_per_m=float(r.values[k]))
        b = vc.instrument_budget(vc.Chain.from_dict({"items": its}), f.floor(), f.head_f0_hz, f.head_q, loop, 1e-12)
        assert r.margin_db[k] == pytest.approx(b.margin_db_loop_on, abs=1e-9)
    assert r.best == int(np.argmax(r.margin_db))
    # the sentence writes numbers as the page does: '812000', not '8.12e+05'; a real minus sign
    said = re.sub(r"<[^>]*>", "", tab.views["instrument-scan"].text.object.split(">", 1)[1])
    assert "from 8120 to 812000" in said and "e+" not in said, said
    assert not re.search(r"(?<![\w.])-\d", said), said
    tab.views["instrument-scan"].use_best.clicks += 1
    assert s.items()[0]["stiffness_n_per_m"] == pytest.approx(r.values[r.best])


def test_a_search_of_something_that_is_gone_says_so(tab):
    iv, s = tab.views["instrument-inputs"], tab.state.instrument
    assert not s.submit(scan_position=0, scan_path=json.dumps(["no_such_field"]))
    assert "searched parameter" in s.error
    iv.items.value = 11  # the top plate
    iv.scan_field.value = json.dumps(["mass_kg"])
    iv.scan_btn.clicks += 1
    assert tab.views["instrument-scan"].drawn.best is not None
    iv.items.value = 0
    iv.kind.value = "rigid mass"
    iv.add.clicks += 1  # a mass on the first ring (the chain stays valid) shifts the searched item
    drawn = tab.views["instrument-scan"].drawn
    assert s.items()[11]["kind"] == "spring_damper"  # position 11 is now the top ring: it has no mass_kg
    assert drawn.best is None and "no longer in the chain" in drawn.note


@pytest.mark.parametrize("position, path, typed, message", [
    (0, ("stiffness_n_per_m",), "abc", "stiffness of item 1 (viton 1) cannot be 'abc': it takes a number, in N/m."),
    (0, ("stiffness_n_per_m",), "-5", "stiffness of item 1 (viton 1) cannot be -5: it takes a number > 0, in N/m."),
    (0, ("stiffness_n_per_m",), "1e300",
     "stiffness of item 1 (viton 1) cannot be 1×10³⁰⁰: it takes values > 0 and ≤ 1×10¹² N/m."),
    (0, ("stiffness_n_per_m",), "1e999", "stiffness of item 1 (viton 1) cannot be '1e999': it takes a finite number, in N/m."),
    (0, ("stiffness_n_per_m",), "x" * 5000, "stiffness of item 1 (viton 1) cannot be a text of 5000 characters"),
    (0, ("damping_ns_per_m",), "-1", "damping of item 1 (viton 1) cannot be -1: it takes a number ≥ 0, in N·s/m."),
    (1, ("mass_kg",), "0", "mass of item 2 (plate 1) cannot be 0"),
    (0, ("no_such_field",), "1", "parameter of item 1 (viton 1) cannot be 'no such field'"),
    (99, ("mass_kg",), "1", "chain item cannot be 100: it takes an item from 1 to 12."),
])
def test_a_typed_chain_value_is_parsed_and_refused_by_name(tab, position, path, typed, message):
    s = tab.state.instrument
    before = s.chain_text()
    assert not s.submit_item_value(position, path, typed)
    assert message in s.error and s.chain_text() == before and len(s.error) < 400


def test_a_count_stays_an_integer_and_a_fraction_is_refused():
    s = InstrumentInputs()
    items = json.loads(s.chain_text())["items"]
    items.insert(1, vc.ElastomerPad(5e6, thickness_m=0.003, length_m=0.01, count=3, label="pad").to_dict())
    assert s.submit(chain_json=json.dumps({"items": items}))
    assert s.submit_item_value(1, ("count",), "4.0") and s.items()[1]["count"] == 4 and isinstance(s.items()[1]["count"], int)
    assert not s.submit_item_value(1, ("count",), "2.5")
    assert s.error == "count of item 2 (pad) cannot be 2.5: it takes an integer ≥ 1." and s.items()[1]["count"] == 4
    # nested numbers are named by their path, and vis_core's cross-checks by what they break
    assert s.submit_item_value(1, ("modulus", "storage_pa"), "4e6") and s.items()[1]["modulus"]["storage_pa"] == 4e6
    assert not s.submit_item_value(1, ("thickness_m",), "1")
    assert s.error.startswith("thickness of item 2 (pad) cannot be 1: ")


def test_legends_stand_below_their_plots_with_a_list_for_narrow_ones(tab):
    """No legend inside a frame (over the curves); each has the list a narrow plot shows instead,
    with the same entries in the same order (checked in a browser at each screen:
    tests/browser/test_instrument_tab.py)."""
    tab.open_tab("budget")
    views = tab.views
    keys = [(views["instrument"].cum, views["instrument"].cum_key), (views["instrument"].spec, views["instrument"].spec_key),
            (views["instrument"].bode, views["instrument"].bode_key), (views["budget"].spectra, views["budget"].spectra_key)]
    for fig, key in keys:
        assert fig.legend[0] in fig.below and not [m for m in fig.center if m.__class__.__name__ == "Legend"]
        labels = [item.label.value for item in fig.legend[0].items if item.visible]
        assert [e[0] for e in key.entries()] == labels and labels
        assert key.div.text.count("<svg") == len(labels)
    assert not views["budget"].cumulative.legend  # one curve, named by its title and axis


def test_chain_items_and_their_fields_are_named_for_a_person():
    """The chain list, the editor and the parameter search name items and fields in words: no
    file-format key ('spring_damper', 'youngs_modulus_pa', 'elements 1') reaches the page."""
    from stm_vis_app.views.instrument import TEMPLATES

    s = InstrumentInputs()
    titles = [item_title(i, x) for i, x in enumerate(s.items())]
    assert titles[:2] == ["1. viton 1 (spring and damper)", "2. plate 1 (rigid mass)"]
    seen = []
    for make in TEMPLATES.values():
        item = make().to_dict()
        seen.append(item_title(0, item))
        seen += [path_label(path, item) for path, _ in numeric_fields(item)]
    assert not [x for x in seen if "_" in x or re.search(r"\belements \d", x) or "youngs" in x], seen
    suspension = TEMPLATES["springs + eddy-current damper"]().to_dict()
    labels = [path_label(path, suspension) for path, _ in numeric_fields(suspension)]
    assert "coil spring material Young's modulus [Pa]" in labels, labels
    assert "eddy-current damper flux density [T]" in labels, labels
    plate = TEMPLATES["plate (material, size)"]().to_dict()
    assert item_title(0, plate) == "1. plate"  # not '1. plate (plate)': the label already says the kind


def test_a_nested_field_refusal_names_the_element():
    s = InstrumentInputs()
    from stm_vis_app.views.instrument import TEMPLATES
    s.chain_json = json.dumps({"items": [TEMPLATES["springs + eddy-current damper"]().to_dict(), *s.items()[1:]]})
    assert not s.submit_item_value(0, ("elements", 0, "wire_diameter_m"), "-1")
    assert s.error.startswith("coil spring wire diameter of item 1 (spring suspension) cannot be -1"), s.error
