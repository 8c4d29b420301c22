"""stm_vis_app/views/legends.py: the one way a legend is put below its plot (the figure's own
legend, or one built from items), with the shared look and each plot's differences."""

from __future__ import annotations

from bokeh.models import Legend, LegendItem
from bokeh.plotting import figure

from stm_vis_app.views.legends import BELOW, PlotKey, legend_below


def _legends(side) -> list:
    return [r for r in side if isinstance(r, Legend)]


def _fig():
    fig = figure(width=500, height=300)
    fig.line([1, 2], [1, 2], legend_label="one")
    fig.line([1, 2], [2, 1], legend_label="two", line_dash="dashed")
    return fig


def test_the_figures_own_legend_leaves_the_plot_area_with_the_shared_look():
    fig = _fig()
    own = fig.legend[0]
    assert own in fig.center  # where legend_label= puts it: over the curves
    moved = legend_below(fig, ncols=2)
    assert moved is own and own not in fig.center and _legends(fig.below) == [own]
    assert {k: getattr(own, k) for k in BELOW} == BELOW and own.ncols == 2


def test_a_built_legend_goes_below_with_only_its_differences():
    fig = _fig()
    own = fig.legend[0]
    built = Legend(items=[LegendItem(label="x", renderers=[fig.renderers[0]])], name="built")
    legend_below(fig, built, ncols=None, location="top_left", orientation="vertical", padding=2)
    assert _legends(fig.below) == [built] and own in fig.center  # the figure's own legend is left alone
    assert (built.location, built.orientation, built.padding, built.ncols) == ("top_left", "vertical", 2, "auto")
    assert (built.label_text_font_size, built.border_line_alpha, built.spacing) == ("9pt", 0, 8)


def test_plot_key_lists_the_legends_shown_entries_for_a_narrow_plot():
    fig = _fig()
    key = PlotKey(fig, "test-key")
    assert _legends(fig.below) == [key.legend] and not key.div.visible  # the browser shows it on a narrow frame
    assert [e[0] for e in key.entries()] == ["one", "two"] and key.entries()[1][2] == [6]  # Bokeh's "dashed"
    key.legend.items[0].visible = False
    key.refresh()
    assert key.div.text.count("<svg") == 1
    assert fig.js_property_callbacks["change:inner_width"]  # the browser's switch between the two
