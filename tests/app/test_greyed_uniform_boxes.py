"""In per-stage mode the uniform boxes (M, K, C, η) are greyed and say what the stage table holds:
its value when every stage agrees, else 'per stage' (a range did not fit the box). They never keep the last uniform value,
which the stack no longer uses (the greyed K box read 81000 beside a table of 81200). The expected
texts are written out by hand."""

from __future__ import annotations

import pytest

from stm_vis_app.views.controls import stage_values_text

BOXES = ("mass_entry", "k_entry", "c_entry", "eta_entry")


@pytest.mark.parametrize(("values", "text"), [
    ([81200.0] * 6, "81200"), ([81000.0, 81200.0, 81000.0], "per stage"), ([0.026, 0.636], "per stage"),
    ([0.0, 0.0], "0"), ([1e-05, 1e-05], "1e-05"), ([7.0], "7"),
])
def test_stage_values_text(values, text):
    assert stage_values_text(values) == text


def test_greyed_boxes_say_what_the_table_holds(page):
    st, c = page.state, page.views["controls"]
    d = st.design
    assert d.submit(n=3, mass=0.03, stiffness=81000.0, damping=5.0, loss_factor=0.0)
    assert d.submit(mode="per stage")
    for name in BOXES:
        assert getattr(c, name).disabled  # and still look it: the slider CSS and Bokeh's own greyed input
    assert [getattr(c, n).value for n in BOXES] == ["0.03", "81000", "5", "0"]  # every stage agrees
    assert d.submit_cell(0, "K [N/m]", 81200.0)
    assert c.k_entry.value == "per stage" and d.stiffness == 81000.0  # not the last uniform value
    for row in range(3):
        assert d.submit_cell(row, "K [N/m]", 81200.0)
    assert c.k_entry.value == "81200"  # all agree again: the table's value, not the uniform 81000
    assert d.submit(n=5)  # more stages: the box follows the table
    assert d.submit_cell(4, "M [kg]", 0.636)
    assert c.mass_entry.value == "per stage"
    assert d.submit(mode="uniform")  # back: the boxes are live and show the uniform design
    assert [getattr(c, n).value for n in BOXES] == ["0.03", "81000", "5", "0"]
    assert not any(getattr(c, n).disabled for n in BOXES)
    assert d.undo()  # the table comes back, and what the boxes say of it
    assert c.mass_entry.value == "per stage" and c.k_entry.value == "81200" and c.mass_entry.disabled


def test_fig6_preset_boxes(page):
    st, c = page.state, page.views["controls"]
    assert st.apply_preset("fig6")
    assert st.design.mode == "per stage"
    assert c.mass_entry.value == "per stage"  # five 0.026 kg plates under the 0.636 kg top (the box read 0.026)
    assert c.k_entry.value == "81200"  # the paper's viton in every stage
    assert c.n_entry.value == "6" and not c.n_entry.disabled  # n is the table's size: it stays live
