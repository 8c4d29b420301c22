"""Per-stage designs: changing n keeps the top plate on top; leaving per-stage mode says what it
replaced and can be undone; the sliders say where the values are and look disabled; C = 0."""

from __future__ import annotations

import pytest

from stm_vis_app.design import resized
from stm_vis_app.page import Page

TOP = 0.636  # the paper's Fig. 6 top mass [kg] under five 0.026 kg plates


@pytest.fixture
def page():
    p = Page()
    yield p
    p.close()


@pytest.mark.parametrize("n, expected", [
    (6, [1, 2, 3, 4, 5, 9]), (8, [1, 2, 3, 4, 5, 5, 5, 9]), (4, [1, 2, 3, 9]), (2, [1, 9]), (1, [9]),
])
def test_resizing_keeps_the_top_stage_on_top(n, expected):
    assert resized([1, 2, 3, 4, 5, 9], n, fill=0) == expected


def test_resizing_an_empty_or_single_column():
    assert resized([], 3, fill=7) == [7, 7, 7]
    assert resized([9], 3, fill=7) == [7, 7, 9]


def test_more_stages_in_the_fig6_design_go_under_the_top_plate(page):
    st = page.state
    assert st.apply_preset("fig6")
    assert st.design.submit(n=8)
    masses = st.design.stack.masses.tolist()
    assert masses[-1] == TOP and masses[:-1] == [0.026] * 7
    assert st.design.submit(n=3)
    assert st.design.stack.masses.tolist() == [0.026, 0.026, TOP]


def test_leaving_per_stage_mode_says_what_it_replaced_and_undo_restores_it(page):
    st = page.state
    assert st.apply_preset("fig6")
    table = st.design.table_rows()
    assert st.design.submit(mode="uniform")
    assert st.design.stack.is_uniform
    note = page.messages.note_text
    assert ("every stage now has M = 0.026 kg, K = 81200 N/m, C = 3.5 N·s/m, η = 0. The per-stage masses "
            "(0.026 kg on stages 1–5 and 0.636 kg on stage 6) are gone") in note and "Undo" in note, note
    assert page.messages.note.visible
    assert st.design.undo()
    assert st.design.mode == "per stage" and st.design.table_rows() == table
    assert page.messages.note_text == ""  # the note no longer applies


def test_the_note_names_every_column_the_table_held_in_a_few_lines(page):
    # Every column that differs from its new uniform value is named; one value on every stage,
    # two runs of equal stages one by one, more by their range, so that the note stays short.
    st = page.state
    assert st.design.submit(mode="per stage", n=5, masses=[0.1, 0.2, 0.3, 0.4, 0.5], stiffnesses=[9e4] * 5,
                            dampings=[1.0, 1.0, 2.0, 2.0, 2.0], loss_factors=[0.0] * 5)
    assert st.design.submit(mode="uniform", mass=0.03, stiffness=8e4, damping=3.5, loss_factor=0.0)
    note = page.messages.note_text
    assert ("The per-stage masses (5 values, 0.1 to 0.5 kg), stiffnesses (90000 N/m on every stage) and dampings "
            "(1 N·s/m on stages 1–2 and 2 N·s/m on stages 3–5) are gone; “Undo” brings them back.") in note, note
    assert "loss factors" not in note  # η = 0 on every stage, as now: nothing of it is gone


@pytest.mark.parametrize("seed", range(5))
def test_the_note_stays_short_for_any_table_up_to_the_largest_n(seed):
    # The worst case for its length: N_MAX stages, every value different and as long as plain()
    # writes them (6 digits and ×10ⁿ), in every column.
    import random

    from stm_vis_app.design import DISCARDED_NOTE_MAX_CHARS, N_MAX, discarded_table

    rnd = random.Random(seed)
    def column():
        return [rnd.uniform(1, 9.99999) * 10.0 ** rnd.randint(-5, -4) for _ in range(N_MAX)]
    previous = {"n": N_MAX, "mass": 1.0, "stiffness": 1.0, "damping": 1.0, "loss_factor": 1.0, "masses": column(),
                "stiffnesses": column(), "dampings": column(), "loss_factors": column()}
    now = {"mass": 1.23457e-5, "stiffness": 1.23457e-5, "damping": 1.23457e-5, "loss_factor": 1.23457e-5}
    note = discarded_table(previous, now)
    assert len(note) <= DISCARDED_NOTE_MAX_CHARS, (len(note), note)
    for words in ("masses", "stiffnesses", "dampings", "loss factors η"):
        assert f"{words} ({N_MAX} values, " in note, note


def test_per_stage_from_uniform_starts_from_what_the_page_shows(page):
    st = page.state
    assert st.design.submit(n=3, mass=0.05, stiffness=2e4)
    assert st.design.submit(mode="per stage")
    assert st.design.table_rows()["M [kg]"] == [0.05] * 3
    assert st.design.table_rows()["K [N/m]"] == [2e4] * 3


def test_a_drag_is_one_undo_step(page):
    c, d = page.views["controls"], page.state.design
    start = d.stiffness
    for x in (4.0, 4.1, 4.2, 4.3):  # the steps of one drag
        c.k.value = x
    assert d.stiffness == 2e4 * 1  # 10**4.3 = 19953 reads 2.00e4
    assert d.undo()
    assert d.stiffness == start
    assert not d.can_undo


def test_undo_button_follows_the_history(page):
    c, d = page.views["controls"], page.state.design
    assert c.undo.disabled
    c.n_entry.value = "4"
    assert not c.undo.disabled
    c.undo.clicks += 1
    assert d.n == 6 and c.undo.disabled


def test_a_link_starts_with_nothing_to_undo():
    p = Page(query="n=3&K=20000")
    try:
        assert p.state.design.n == 3 and not p.state.design.can_undo
    finally:
        p.close()


def test_per_stage_sliders_are_disabled_and_say_where_the_values_are(page):
    st, c = page.state, page.views["controls"]
    assert st.apply_preset("fig6")
    for slider in (c.mass, c.k, c.c, c.eta):
        assert slider.disabled
        # The label says where the values are, not stage 1's number.
        assert slider.name.endswith(" (per stage)") and "in the table below" in slider.format.code
    assert st.design.submit(mode="uniform")
    assert not c.mass.disabled and c.mass.name == "M per stage [kg]" and "Math.pow(10, tick)" in c.mass.format.code
    assert c.eta.name == "loss factor η" and "tick.toFixed(2)" in c.eta.format.code  # a served slider refuses None again


def test_zero_damping_label_says_zero(page):
    c, d = page.views["controls"], page.state.design
    c.c_entry.value = "0"
    assert d.damping == 0.0
    assert c.c.name == "C [N·s/m] (undamped)" and "0; the slider starts at 0.01" in c.c.format.code  # handle at 0.01
    keys = page.views["keys"].drawn
    assert keys["main-peak gain"] == "unbounded (undamped)"
    c.c_entry.value = "2"
    assert c.c.name == "C [N·s/m]" and "Math.pow(10, tick)" in c.c.format.code
