"""Adding a view, a tab and its inputs is one registration each: the page, the scheduler, the
status element, links and design files pick them up with no other edit."""

import param
import panel as pn
import pytest

from stm_vis_app import persistence
from stm_vis_app.page import Page
from stm_vis_app.parts import Field, Part
from stm_vis_app.views import registry


class ToyInputs(Part):
    KEY = "toy"
    FIELDS = {"gain": Field("toy gain", "dB", url="toy_gain")}
    gain = param.Number(1.0, bounds=(0.0, 10.0))


class ToyView(registry.View):
    name = "toy"
    tab = "toy"
    stage = 1
    reads = ("toy.gain", "design.n")

    @staticmethod
    def inputs(s):
        return (s.toy.gain, s.design.n)

    @staticmethod
    def compute(inp):
        gain, n = inp
        return gain * n

    def __init__(self, session):
        super().__init__(session)
        self.pane = pn.pane.Str("", css_classes=["toy"])

    def draw(self, result):
        self.pane.object = f"{result:g}"


@pytest.fixture
def toy():
    registry.discover()
    registry.register_view(ToyView)
    registry.register_tab(registry.Tab("toy", "Toy", order=99, parts=(ToyInputs,),
                                       layout=lambda views, session: views["toy"].pane))
    try:
        yield
    finally:
        registry._VIEWS.pop("toy")
        registry._TABS.pop("toy")


def test_a_registered_tab_view_and_inputs_join_the_page(toy):
    page = Page()
    try:
        assert [t.id for t in page.tab_specs][-1] == "toy"
        assert "toy" not in page.views  # built when opened
        page.open_tab("toy")
        assert page.views["toy"].pane.object == "6"
        page.state.toy.submit(gain=2.5)
        assert page.views["toy"].pane.object == "15"
        assert page.status.current["views"]["toy"] == page.scheduler.revision
        assert "toy_gain=2.5" in persistence.query_of(page.state)  # carried by links ...
        assert '"gain": 2.5' in persistence.to_json(page.state)  # ... and design files
        assert not page.state.toy.submit(gain=11)
        assert "toy gain cannot be 11" in page.state.toy.error
    finally:
        page.close()


def test_two_views_cannot_share_a_name():
    class Other(ToyView):
        pass

    registry.discover()
    with pytest.raises(ValueError):
        registry.register_view(type("Bode2", (ToyView,), {"name": "bode"}))
