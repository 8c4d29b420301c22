"""A message belongs to the input (or the condition) that raised it: it stays while it applies and
goes when that input is accepted (even unchanged) or the condition ends, whatever else changes."""

from __future__ import annotations

from pathlib import Path

import pytest

from stm_vis_app.page import Page

REPO = Path(__file__).resolve().parents[2]
GOOD_FLOOR = b"frequency_Hz,velocity_um/s_rms\n1,10\n10,10\n100,5\n"
BAD_FLOOR = b"frequency_Hz,velocity_um/s_rms\n1,abc\n"


@pytest.fixture
def page():
    p = Page()
    yield p
    p.close()


def test_a_refusal_stays_while_other_inputs_change_and_goes_when_its_input_is_accepted(page):
    c, d, m = page.views["controls"], page.state.design, page.messages
    c.n_entry.value = "2.5"
    assert "n (number of stages) cannot be 2.5" in m.error_text and d.n == 6
    c.mass_entry.value = "0.05"  # another input: the message about n still applies
    assert d.mass == 0.05 and "cannot be 2.5" in m.error_text and c.n_entry.value == "2.5"
    c.n_entry.value = "6"  # n corrected, to the value it kept: nothing changes, the message goes
    assert m.error_text == "" and not m.error.visible and d.n == 6


def test_two_refusals_are_shown_together_and_go_one_by_one(page):
    c, m = page.views["controls"], page.messages
    c.n_entry.value = "abc"
    c.fmin_entry.value = "-1"
    assert "n (number of stages) cannot be 'abc'" in m.error_text and "frequency range" in m.error_text
    assert m.error_text.count("The plots keep the last valid design.") == 1  # said once, at the end
    c.fmin_entry.value = "2"
    assert "frequency range" not in m.error_text and "'abc'" in m.error_text
    c.n.value = 5  # the slider answers n too
    assert m.error_text == ""
    assert c.n_entry.value == "5" and "entry-refused" not in c.n_entry.css_classes


def test_a_second_refusal_of_the_same_input_replaces_the_first(page):
    c, m = page.views["controls"], page.messages
    c.k_entry.value = "-5"
    c.k_entry.value = "abc"
    assert "'abc'" in m.error_text and "-5" not in m.error_text


def test_a_preset_and_undo_answer_every_design_refusal(page):
    c, st, m = page.views["controls"], page.state, page.messages
    c.k_entry.value = "-5"
    assert st.apply_preset("fig2")
    assert m.error_text == "" and c.k_entry.value == "81000"
    c.mass_entry.value = "0.1"
    c.c_entry.value = "x"
    assert "C (damping)" in m.error_text
    assert st.design.undo()
    assert m.error_text == ""


def test_a_refused_table_cell_goes_when_that_column_is_accepted(page):
    from types import SimpleNamespace

    c, d, m = page.views["controls"], page.state.design, page.messages
    d.submit(mode="per stage")
    c._on_cell(SimpleNamespace(row=2, column="M [kg]", value="-1"))
    assert "M of stage 3" in m.error_text
    c._on_cell(SimpleNamespace(row=2, column="M [kg]", value="0.04"))
    assert m.error_text == "" and d.stack.masses[2] == 0.04


def test_a_link_refusal_goes_with_the_next_accepted_change():
    p = Page(query="n=2.5&K=20000")
    try:
        assert "n (number of stages) cannot be 2.5" in p.messages.error_text
        assert p.state.design.stiffness == 2e4  # the good part of the link is kept
        p.state.view.submit(target_db=-100.0)
        assert "cannot be 2.5" in p.messages.error_text  # a view setting says nothing about the link
        p.state.design.submit(damping=3.0)
        assert p.messages.error_text == ""
    finally:
        p.close()


def test_floor_file_refusals_go_when_a_file_is_read_or_the_criterion_is_chosen(page):
    page.open_tab("budget")
    floor, view = page.state.floor, page.views["budget-inputs"]
    assert not floor.submit(floor_source="file")
    assert "no measured floor file yet" in view.message.text
    assert not floor.load_file(BAD_FLOOR, "bad.csv")
    assert "bad.csv" in view.message.text and "could not be used" in view.message.text
    assert "no measured floor file yet" not in view.message.text  # replaced: same input
    assert floor.submit(head_q=5.0)  # another input: the file's message still applies
    assert "bad.csv" in view.message.text
    assert floor.load_file(GOOD_FLOOR, "good.csv")  # the file is replaced: the warning no longer applies
    assert view.message.text == "" and not view.message.pane.visible
    assert not floor.load_file(BAD_FLOOR, "bad2.csv")
    assert floor.submit(floor_source="criterion")  # the floor is the criterion again
    assert view.message.text == ""


def test_a_budget_entry_refusal_goes_when_the_entry_is_corrected(page):
    page.open_tab("budget")
    floor, view = page.state.floor, page.views["budget-inputs"]
    view.head_q.value = "abc"
    assert "head Q cannot be 'abc'" in view.message.text and view.head_q.value == "abc"
    view.target.value = "2"
    assert floor.target_pm == 2.0 and "head Q" in view.message.text
    view.head_q.value = "10"
    assert view.message.text == "" and floor.head_q == 10.0


def test_the_info_line_is_a_condition_of_the_design(page):
    d, m = page.state.design, page.messages
    assert d.submit(damping=1e5)  # heavily damped: no peak above 0 dB
    assert "no resonance peak above 0 dB" in m.info_text
    assert d.submit(damping=5.0)
    assert m.info_text == "" and not m.info.visible


def test_the_note_about_a_replaced_table_lasts_until_the_next_change(page):
    st, m = page.state, page.messages
    assert st.apply_preset("fig6")
    assert st.design.submit(mode="uniform")
    assert "The per-stage masses (0.026 kg on stages 1–5 and 0.636 kg on stage 6) are gone" in m.note_text
    assert st.design.submit(n=4)
    assert m.note_text == ""


def test_an_unexpected_failure_goes_with_the_next_accepted_change(page):
    from stm_vis_app.safety import report

    report(page.state.design, RuntimeError("boom"), "testing")
    assert "Something went wrong with testing" in page.messages.error_text
    assert page.state.design.submit(n=5)
    assert page.messages.error_text == ""
