"""The state parts: validation at the boundary, atomic submits, presets, per-stage editing."""

import math

import pytest

import vis_core as vc
from stm_vis_app.design import Design
from stm_vis_app.session_state import SessionState
from stm_vis_app.view_settings import SURFACE_NF, SURFACE_NK, ViewSettings, bode_grid, shown_stages
from stm_vis_app import results

CASE_IDS = list(vc.PAPER_CASES)


def snapshot(state):
    return {k: p.values() for k, p in state.parts.items()} | {"stack": state.design.stack}


def test_default_design_is_the_fig2_stack_with_six_stages(state):
    assert state.design.stack == vc.Stack.uniform(6, 0.03, 8.1e4, 5.0, 0.0)
    assert state.view.target_db == -120.0
    assert state.error_count == 0


@pytest.mark.parametrize(
    "part, name, value",
    [
        ("design", "stiffness", 0.0), ("design", "stiffness", 1.1e6), ("design", "stiffness", -5.0),
        ("design", "stiffness", math.nan), ("design", "stiffness", math.inf), ("design", "stiffness", "1000"),
        ("design", "n", 0), ("design", "n", 31), ("design", "n", True), ("design", "n", 2.5), ("design", "mass", 0.0),
        ("design", "mass", math.nan), ("design", "damping", -1e-9), ("design", "loss_factor", -0.1),
        ("view", "target_db", 10.0), ("view", "freq_range", (10.0, 1.0)), ("view", "freq_range", (1.0, math.nan)),
        ("design", "masses", [0.1, -1.0]), ("design", "dampings", [math.nan]), ("view", "stages", [0]),
        ("view", "stages", [1.5]), ("view", "compare_n", [31]), ("view", "k_selected", 0.5), ("view", "k_range", (1e5, 1e3)),
    ],
)
def test_out_of_range_values_set_directly_are_refused(state, part, name, value):
    before = snapshot(state)
    with pytest.raises(ValueError):
        setattr(state.parts[part], name, value)
    assert snapshot(state) == before


def test_zero_damping_is_a_valid_design(state):
    assert state.design.submit(damping=0.0)
    assert state.design.stack.dampings.tolist() == [0.0] * 6


@pytest.mark.parametrize(
    "name, value, shown",
    [
        ("stiffness", -5, "-5"),
        ("stiffness", None, "(empty)"),
        ("stiffness", "", "(empty)"),
        ("stiffness", math.nan, "NaN"),
        ("stiffness", "abc", "'abc'"),
        ("stiffness", 2e6, "2000000"),
        ("n", 31, "31"),
        ("n", 6.5, "6.5"),
        ("mass", -0.1, "-0.1"),
        ("damping", -1, "-1"),
    ],
)
def test_bad_user_input_keeps_the_design_and_explains(state, name, value, shown):
    before = snapshot(state)
    heard = []
    state.on_change(heard.append)
    assert state.design.submit(**{name: value}) is False
    assert snapshot(state) == before and heard == []
    assert state.design.error_count == 1
    msg = state.design.error
    label = {"stiffness": "K (stiffness)", "n": "n (number of stages)", "mass": "M (mass per stage)", "damping": "C (damping)"}[name]
    assert msg.startswith(f"{label} cannot be {'empty' if shown == '(empty)' else shown}")
    valid = {"stiffness": "from 1 to 1,000,000 N/m", "n": "an integer from 1 to 30", "mass": "from 0.0001 to 1,000 kg",
             "damping": "from 0 to 100,000 N·s/m"}[name]
    assert valid in msg
    assert "keep the last valid design" in msg


def test_a_good_value_clears_the_message(state):
    state.design.submit(stiffness=-1)
    assert state.design.error
    assert state.design.submit(stiffness="2.5e4")  # text that is a number is fine
    assert state.design.error == "" and state.design.stiffness == 2.5e4


def test_submit_is_all_or_nothing(state):
    assert state.design.submit(n=8, stiffness=-1) is False
    assert state.design.n == 6 and state.design.stiffness == 8.1e4


def test_one_user_action_is_one_change(state):
    heard = []
    state.on_change(heard.append)
    state.design.submit(n=8, stiffness=1e3)
    assert heard == [{"design.n", "design.stiffness"}]
    state.apply_preset("fig2")  # the design and the view settings: still one change
    assert len(heard) == 2 and {"design.n", "view.compare"} <= heard[1]


def test_frequency_range_must_increase(state):
    assert state.view.submit(freq_range=(100.0, 10.0)) is False
    assert "lower end must be below its upper end" in state.view.error
    assert state.view.freq_range == (1.0, 1e4)


def test_lists_accept_commas_semicolons_and_blanks(state):
    assert state.view.submit(compare_n="4 6 8")
    assert state.view.compare_n == [4, 6, 8]
    assert state.view.submit(compare_n="8; 2,2")  # sorted, without repeats
    assert state.view.compare_n == [2, 8]
    assert not state.view.submit(compare_n="4, x")
    assert "n values to compare (value 2) cannot be 'x'" in state.view.error


def test_per_stage_cells_are_validated(state):
    d = state.design
    d.submit(mode="per stage")
    assert d.masses == [0.03] * 6  # the table starts from the uniform values
    for bad in (math.nan, None, "", "x", -1.0, 0.0, 1e9):
        assert d.submit_cell(2, "M [kg]", bad) is False
        assert "M of stage 3" in d.error
    assert d.stack.masses.tolist() == [0.03] * 6
    assert d.submit_cell(5, "M [kg]", 0.636)
    assert d.stack.masses.tolist() == [0.03] * 5 + [0.636]
    assert d.submit_cell(0, "C [N·s/m]", 0.0)  # an undamped element is allowed
    assert d.submit_cell(9, "M [kg]", 1.0) is False  # no such stage
    assert d.submit_cell(0, "stage", 3) is False


def test_changing_n_in_per_stage_mode_keeps_the_edited_stages(state):
    d = state.design
    d.submit(mode="per stage")
    d.submit_cell(0, "K [N/m]", 1234.0)
    d.submit(n=8)
    assert d.stack.n == 8
    assert d.stack.stiffnesses.tolist() == [1234.0] + [8.1e4] * 7
    d.submit(n=3)
    assert d.stack.stiffnesses.tolist() == [1234.0, 8.1e4, 8.1e4]


def _case_controls(case):
    s = case.stack
    expected = {
        "design.preset": case.id, "design.n": s.n, "design.mass": s.masses[0], "design.stiffness": s.stiffnesses[0],
        "design.damping": s.dampings[0], "design.loss_factor": s.loss_factors[0],
        "design.mode": "uniform" if s.is_uniform else "per stage", "view.freq_range": tuple(case.freq_range_hz),
        "view.target_db": -120.0, "view.stages": [i + 1 for i in case.stages_shown],
        "view.compare": "n values" if case.compare_n else "off", "view.k_selected": None,
    }
    if case.compare_n:
        expected["view.compare_n"] = list(case.compare_n)
    if case.stiffness_range:
        expected["view.k_range"] = tuple(case.stiffness_range)
    if case.dampings_compared:
        expected["view.trend_dampings"] = list(case.dampings_compared)
    return expected


@pytest.mark.parametrize("case_id", CASE_IDS)
def test_a_preset_sets_every_control(case_id):
    state = SessionState()
    state.design.submit(n=11, stiffness=5.0, damping=0.0, loss_factor=0.7)  # far from every case
    state.view.submit(stages=[2], target_db=-50, k_selected=10.0, freq_range=(3.0, 30.0), compare="pinned")
    case = vc.PAPER_CASES[case_id]
    assert state.apply_preset(case_id)
    assert state.design.stack == case.stack
    snap = state.snapshot()
    for name, value in _case_controls(case).items():
        assert snap[name] == value, name


def test_fig6_preset_is_per_stage():
    state = SessionState()
    state.apply_preset("fig6")
    assert state.design.mode == "per stage"
    assert shown_stages(state.design.n, state.view.stages) == (3, 4, 5)  # 0-based: stages 4 to 6
    assert state.design.table_rows()["M [kg]"] == [0.026] * 5 + [0.636]


def test_editing_the_design_leaves_the_preset_but_view_changes_do_not(state):
    state.apply_preset("fig4b")
    state.view.submit(freq_range=(1.0, 100.0), stages=[2])
    assert state.design.preset == "fig4b"
    state.design.submit(stiffness=1000.0)
    assert state.design.preset == "custom"


def test_a_preset_set_directly_brings_every_control_along(state):
    state.design.preset = "fig3"  # as a test or a script may do
    assert state.design.stack == vc.PAPER_CASES["fig3"].stack
    assert state.view.compare == "n values" and state.view.compare_n == [4, 6, 8]


def test_an_unknown_preset_is_refused(state):
    assert not state.apply_preset("fig99")
    assert "preset cannot be 'fig99'" in state.design.error


def test_pins_are_limited_and_clearable(state):
    for _ in range(6):
        assert state.pin_current()
    assert state.pin_current() is False and "At most 6" in state.pins.error
    assert state.view.compare == "pinned"
    state.pins.clear()
    assert state.pins.pinned == []


def test_grids_meet_the_dashboards_resolution():
    # at least 150 K x 300 f for the surface, 400 points per decade for the Bode view
    assert SURFACE_NK >= 150 and SURFACE_NF >= 300
    lo, hi, n = bode_grid((1.0, 1e4))
    f = results.logspace((lo, hi, n))
    assert n == 1600 and f[0] == pytest.approx(1.0, rel=1e-12) and f[-1] == pytest.approx(1e4, rel=1e-12)


def test_parts_declare_every_user_field():
    for cls in (Design, ViewSettings):
        assert set(cls.FIELDS) == set(cls.state_names()), cls
