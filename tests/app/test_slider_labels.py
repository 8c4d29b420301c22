"""Every sidebar slider that shows a design value agrees with the design: its handle's position
submits the design's value (or sits on the design's exact position), and its label says that
value, whatever set it: a fit's or a search's 81200 after 81000, a typed 81234, a loss factor
of 0.123 between the slider's 0.01 steps, a C below the slider's 0.01 end. A drag's own position
is never moved under the pointer. The label's JavaScript is read in tests/browser."""

from __future__ import annotations

import math

import pytest

from stm_vis_app.page import Page
from stm_vis_app.views.controls import slider_to_value


@pytest.fixture
def page():
    p = Page()
    yield p
    p.close()


@pytest.mark.parametrize(("slider", "field", "before", "after"), [
    ("k", "stiffness", 81000.0, 81200.0), ("mass", "mass", 0.03, 0.0301), ("c", "damping", 3.5, 3.51)])
def test_a_design_value_one_step_fraction_away_moves_the_handle(page, slider, field, before, after):
    """81000 -> 81200 is 0.001 in log10, a tenth of a slider step: the handle followed no change
    within half a step, so the label read 8.10e4 beside a box of 81200."""
    c, d = page.views["controls"], page.state.design
    assert d.submit(**{field: before})
    assert d.submit(**{field: after})  # as a fit, a search's "load" or a link sets it
    widget = getattr(c, slider)
    assert slider_to_value(widget.value) == after
    assert widget.value == pytest.approx(math.log10(after), abs=1e-12)
    assert widget.format.args == {}  # the position's own label (3 digits) is the design's value


def test_a_loss_factor_between_steps_is_shown_as_it_is(page):
    c, d = page.views["controls"], page.state.design
    assert d.submit(loss_factor=0.12) and d.submit(loss_factor=0.123)
    assert c.eta.value == 0.123 and c.eta.format.args == {"at": 0.123, "text": "0.123"}


def test_a_typed_value_with_more_digits_is_the_label_at_the_handle(page):
    c = page.views["controls"]
    c.k_entry.value = "81234"
    assert c.k.value == pytest.approx(math.log10(81234), abs=1e-12)
    assert c.k.format.args == {"at": c.k.value, "text": "81234"} and c.k.name == "K [N/m]"
    c.k_entry.value = "81200"  # back to a value a position submits: the plain label again
    assert c.k.format.args == {} and slider_to_value(c.k.value) == 81200


def test_a_value_past_the_slider_end_is_said_in_the_title(page):
    c = page.views["controls"]
    c.c_entry.value = "0.005"
    assert c.c.name == "C [N·s/m] = 0.005" and c.c.format.code == "return \"below the slider's 0.01\";"
    c.c_entry.value = "0.004"  # another value past the end: another title (the label redraws)
    assert c.c.name == "C [N·s/m] = 0.004"
    c.mass_entry.value = "500"
    assert c.mass.name == "M per stage [kg] = 500" and c.mass.format.code == "return \"above the slider's 100\";"
    c.c_entry.value = "3.5"
    assert c.c.name == "C [N·s/m]" and slider_to_value(c.c.value) == 3.5


def test_a_drag_is_not_moved_under_the_pointer(page):
    c, d = page.views["controls"], page.state.design
    c.k.value = 4.91  # a drag's step: it submits 81300, whose exact position is 4.910091
    assert d.stiffness == 81300 and c.k.value == 4.91
    c.eta.value = 0.13
    assert d.loss_factor == 0.13 and c.eta.value == 0.13


def test_the_search_load_puts_the_design_on_the_sliders(page):
    """The search tab's "Load the lightest passing design" sets n, M, K and C at once."""
    c, d = page.views["controls"], page.state.design
    assert d.submit(stiffness=81000.0)
    assert d.submit(n=5, mass=0.0108, stiffness=81200.0, damping=3.51)
    for slider, value in ((c.mass, 0.0108), (c.k, 81200.0), (c.c, 3.51)):
        assert slider_to_value(slider.value) == value, slider.name
