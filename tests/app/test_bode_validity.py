"""The Bode view shades where the lumped model stops holding (vis_core.validity), with a legend entry."""

from __future__ import annotations

import pytest

from stm_vis_app.page import Page
from vis_core.validity import stack_validity


@pytest.fixture
def page():
    p = Page()
    yield p
    p.close()


def test_the_range_beyond_the_first_plate_mode_is_shaded_with_its_words(page):
    assert page.state.view.submit(freq_range=(1.0, 1e5))
    b = page.views["bode"]
    limit = stack_validity(page.state.design.stack)
    assert b.invalid_src.data == {"x0": [limit.lowest_hz], "x1": [1e5]}  # drawn on both figures
    assert b.invalid_item.visible
    assert b.invalid_item.label.value == "model not valid > 14 kHz: plates bend"
    # heavier plates bend lower: the shade follows the design
    assert page.state.design.submit(mass=0.3)
    assert b.invalid_src.data["x0"][0] == pytest.approx(stack_validity(page.state.design.stack).lowest_hz)
    assert b.invalid_src.data["x0"][0] < limit.lowest_hz


def test_nothing_is_shaded_when_the_plot_ends_below_the_limit(page):
    assert page.state.view.submit(freq_range=(1.0, 1e3))
    b = page.views["bode"]
    assert b.invalid_src.data == {"x0": [], "x1": []} and not b.invalid_item.visible
    assert b.legend.ncols == 1
