"""DesignState: validation at the boundary, atomic submits, presets, JSON and URL round trips."""

import json
import math

import numpy as np
from panel.io.location import Location
import pytest

import vis_core as vc
from app.state import URL_PARAMS, DesignState

CASE_IDS = list(vc.PAPER_CASES)


def snapshot(state):
    return {name: getattr(state, name) for name in URL_PARAMS} | {"stack": state.stack}


def test_default_design_is_the_fig2_stack_with_six_stages(state):
    assert state.stack == vc.Stack.uniform(6, 0.03, 8.1e4, 5.0, 0.0)
    assert state.target_db == -120.0
    assert state.error == "" and state.revision == 0


@pytest.mark.parametrize(
    "name, value",
    [
        ("stiffness", 0.0), ("stiffness", 1.1e6), ("stiffness", -5.0), ("stiffness", math.nan), ("stiffness", math.inf),
        ("stiffness", "1000"), ("n", 0), ("n", 31), ("n", True), ("n", 2.5), ("mass", 0.0), ("mass", math.nan),
        ("damping", -1e-9), ("loss_factor", -0.1), ("target_db", 10.0), ("freq_range", (10.0, 1.0)),
        ("freq_range", (1.0, math.nan)), ("masses", [0.1, -1.0]), ("dampings", [math.nan]), ("stages", [0]),
        ("stages", [1.5]), ("compare_n", [31]), ("k_selected", 0.5), ("k_range", (1e5, 1e3)),
    ],
)
def test_out_of_range_values_set_directly_are_refused(state, name, value):
    before = snapshot(state)
    with pytest.raises(ValueError):
        setattr(state, name, value)
    assert snapshot(state) == before


def test_zero_damping_is_a_valid_design(state):
    assert state.submit(damping=0.0)
    assert state.stack.dampings.tolist() == [0.0] * 6


@pytest.mark.parametrize(
    "name, value, shown",
    [
        ("stiffness", -5, "-5"),
        ("stiffness", None, "(empty)"),
        ("stiffness", "", "(empty)"),
        ("stiffness", math.nan, "NaN"),
        ("stiffness", "abc", "'abc'"),
        ("stiffness", 2e6, "2e+06"),
        ("n", 31, "31"),
        ("n", 6.5, "6.5"),
        ("mass", -0.1, "-0.1"),
        ("damping", -1, "-1"),
    ],
)
def test_bad_user_input_keeps_the_design_and_explains(state, name, value, shown):
    before = snapshot(state)
    assert state.submit(**{name: value}) is False
    assert snapshot(state) == before
    assert state.revision == 0
    assert state.error_count == 1
    msg = state.error
    label = {"stiffness": "K (stiffness)", "n": "n (number of stages)", "mass": "M (mass per stage)", "damping": "C (damping)"}[name]
    assert msg.startswith(f"{label} = {shown} was refused")
    valid = {"stiffness": "from 1 to 1e+06 N/m", "n": "an integer from 1 to 30", "mass": "from 0.0001 to 1000 kg",
             "damping": "from 0 to 100000 N·s/m"}[name]
    assert valid in msg
    assert "keep the last valid design" in msg


def test_a_good_value_clears_the_message(state):
    state.submit(stiffness=-1)
    assert state.error
    assert state.submit(stiffness="2.5e4")  # text that is a number is fine
    assert state.error == "" and state.stiffness == 2.5e4 and state.revision == 1


def test_submit_is_all_or_nothing(state):
    assert state.submit(n=8, stiffness=-1) is False
    assert state.n == 6 and state.stiffness == 8.1e4


def test_frequency_range_must_increase(state):
    assert state.submit(freq_range=(100.0, 10.0)) is False
    assert "lower end below the upper end" in state.error
    assert state.freq_range == (1.0, 1e4)


def test_per_stage_cells_are_validated(state):
    state.submit(mode="per stage")
    assert state.masses == [0.03] * 6  # the table starts from the uniform values
    for bad in (math.nan, None, "", "x", -1.0, 0.0, 1e9):
        assert state.submit_cell(2, "M [kg]", bad) is False
        assert "M of stage 3" in state.error
    assert state.stack.masses.tolist() == [0.03] * 6
    assert state.submit_cell(5, "M [kg]", 0.636)
    assert state.stack.masses.tolist() == [0.03] * 5 + [0.636]
    assert state.submit_cell(0, "C [N·s/m]", 0.0)  # an undamped element is allowed
    assert state.submit_cell(9, "M [kg]", 1.0) is False  # no such stage
    assert state.submit_cell(0, "stage", 3) is False


def test_changing_n_in_per_stage_mode_keeps_the_edited_stages(state):
    state.submit(mode="per stage")
    state.submit_cell(0, "K [N/m]", 1234.0)
    state.submit(n=8)
    assert state.stack.n == 8
    assert state.stack.stiffnesses.tolist() == [1234.0] + [8.1e4] * 7
    state.submit(n=3)
    assert state.stack.stiffnesses.tolist() == [1234.0, 8.1e4, 8.1e4]


def _case_controls(case):
    s = case.stack
    expected = {
        "preset": case.id, "n": s.n, "mass": s.masses[0], "stiffness": s.stiffnesses[0], "damping": s.dampings[0],
        "loss_factor": s.loss_factors[0], "mode": "uniform" if s.is_uniform else "per stage",
        "freq_range": tuple(case.freq_range_hz), "target_db": -120.0, "stages": [i + 1 for i in case.stages_shown],
        "compare": "n values" if case.compare_n else "off", "k_selected": None,
    }
    if case.compare_n:
        expected["compare_n"] = list(case.compare_n)
    if case.stiffness_range:
        expected["k_range"] = tuple(case.stiffness_range)
    if case.dampings_compared:
        expected["trend_dampings"] = list(case.dampings_compared)
    return expected


@pytest.mark.parametrize("case_id", CASE_IDS)
def test_a_preset_sets_every_control(case_id):
    state = DesignState()
    state.submit(n=11, stiffness=5.0, damping=0.0, loss_factor=0.7, stages=[2], target_db=-50, k_selected=10.0,
                 freq_range=(3.0, 30.0), compare="pinned")  # far from every case
    case = vc.PAPER_CASES[case_id]
    assert state.apply_preset(case_id)
    assert state.stack == case.stack
    for name, value in _case_controls(case).items():
        assert getattr(state, name) == value, name
    assert state.active_case is case


def test_fig6_preset_shows_stages_4_to_6_per_stage():
    state = DesignState()
    state.apply_preset("fig6")
    assert state.mode == "per stage"
    assert state.shown_stages() == [3, 4, 5]
    assert state.table_rows()["M [kg]"] == [0.026] * 5 + [0.636]


def test_editing_the_design_leaves_the_preset_but_view_changes_do_not(state):
    state.apply_preset("fig4b")
    state.submit(freq_range=(1.0, 100.0), stages=[2])
    assert state.preset == "fig4b"
    state.submit(stiffness=1000.0)
    assert state.preset == "custom"


def test_a_preset_set_directly_brings_every_control_along(state):
    state.preset = "fig3"  # as the URL sync does
    assert state.stack == vc.PAPER_CASES["fig3"].stack
    assert state.compare == "n values" and state.compare_n == [4, 6, 8]


@pytest.mark.parametrize("setup", ["default", "fig6", "fig2", "custom-per-stage"])
def test_json_export_import_round_trip(setup):
    a = DesignState()
    if setup in CASE_IDS:
        a.apply_preset(setup)
    elif setup == "custom-per-stage":
        a.submit(mode="per stage", n=4, target_db=-90.0, freq_range=(0.5, 5e3), stages=[1, 3], k_selected=777.0)
        a.submit_cell(1, "eta", 0.3)
        a.submit_cell(3, "M [kg]", 1.5)
        a.pin_current()
    text = a.to_json()
    json.loads(text)  # plain JSON
    b = DesignState()
    assert b.load_json(text.encode("utf-8")), b.error
    assert snapshot(b) == snapshot(a)
    assert b.pinned == a.pinned
    assert json.loads(b.to_json()) == json.loads(text)


@pytest.mark.parametrize(
    "text, fragment",
    [
        (b"\xff\xfe", "not valid UTF-8 JSON"),
        ("{not json", "not valid UTF-8 JSON"),
        ('{"a": 1}', "not a design saved by stm-vis"),
        ('{"format": "stm-vis design", "parameters": {"K": 1}}', "unknown parameters: K"),
        ('{"format": "stm-vis design", "parameters": {"stiffness": -3}}', "K (stiffness) = -3 was refused"),
        ('{"format": "stm-vis design", "parameters": {"masses": [1, "x"], "mode": "per stage"}}', "M per stage #2 = 'x'"),
    ],
)
def test_bad_design_files_are_refused_with_a_reason(state, text, fragment):
    before = snapshot(state)
    assert state.load_json(text, source="File 'x.json'") is False
    assert fragment in state.error
    assert snapshot(state) == before


def test_every_url_parameter_survives_serialisation(state):
    state.submit(mode="per stage", stages=[2, 3], k_selected=500.0, freq_range=(0.1, 2e4))
    for name in URL_PARAMS:
        p = state.param[name]
        value = getattr(state, name)
        back = p.deserialize(p.serialize(value))
        if isinstance(value, tuple):
            back = tuple(back)
        assert back == value, name


def test_location_sync_reproduces_the_design_from_a_link():
    a = DesignState()
    a.apply_preset("fig6")
    a.submit(target_db=-100.0, stages=[5])
    loc_a = Location()
    loc_a.sync(a, URL_PARAMS, on_error=a.submit_partial)
    a.submit(k_selected=2000.0)  # any change writes the whole query
    query = loc_a.search
    assert "Ksel=2000" in query
    b = DesignState()
    loc_b = Location()
    loc_b.sync(b, URL_PARAMS, on_error=b.submit_partial)
    loc_b.search = query
    assert b.stack == a.stack
    assert (b.target_db, b.stages, b.k_selected, b.freq_range) == (a.target_db, a.stages, a.k_selected, a.freq_range)


def test_a_link_with_bad_values_keeps_the_good_ones_and_reports_the_bad():
    s = DesignState()
    loc = Location()
    loc.sync(s, URL_PARAMS, on_error=s.submit_partial)
    loc.search = "?n=4&K=-7&C=abc"
    assert s.n == 4
    assert s.stiffness == 8.1e4 and s.damping == 5.0
    assert "K (stiffness) = -7" in s.error and "C (damping) = 'abc'" in s.error


def test_pins_are_limited_and_clearable(state):
    for _ in range(6):
        assert state.pin_current()
    assert state.pin_current() is False and "At most 6" in state.error
    state.clear_pins()
    assert state.pinned == []


def test_grids_meet_issue_3(state):
    assert state.k_grid().size >= 150 and state.surface_freq_grid().size >= 300
    f = state.freq_grid()
    assert f[0] == pytest.approx(1.0, rel=1e-12) and f[-1] == pytest.approx(1e4, rel=1e-12)  # logspace end points: float rounding only
    assert np.all(np.diff(np.log10(f)) > 0)
