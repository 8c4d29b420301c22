"""The first tab, "Stack design": the Bode view, the modes, the static sag, the 3D surface beside
the map, the peak trend beside its fits, and the paper's Eq. 8 beside ours.

The Bode view is the tab's :func:`design_layout`; everything below it is :func:`design_later`,
which a served page builds after its first paint (stm_vis_app/page.py), so the first page is the
sidebar, the key strip and the Bode view alone."""

from __future__ import annotations

import panel as pn

from stm_vis_app.design import SagInputs
from stm_vis_app.layout import responsive_row
from stm_vis_app.views.registry import Tab, register_tab

#: The modes table's widest beside the mode shapes [px]: its five columns ("0.00719", "507.7 Hz")
#: and its note in ~4 lines; the plot takes the rest of the card.
MODES_TABLE_WIDTH = 440
CARD = dict(sizing_mode="stretch_width", collapsible=False, margin=(6, 6), header_background="#eef2f8")


def paired_card(title: str, css_class: str, left, right, *, left_max_width: int | None = None) -> pn.Card:
    """One card holding a table and the plot that goes with it, side by side (stacked up to
    1200 px, stm_vis_app/layout.py). As two cards in one row, the table's card ended 150–250 px
    above the plot's (the modes table, the fits table) and left a white gap under it; in one card
    the two read as one figure with its table."""
    kw = {} if left_max_width is None else {"max_width": left_max_width}
    return pn.Card(responsive_row(pn.Column(left, sizing_mode="stretch_width", **kw),
                                  pn.Column(right, sizing_mode="stretch_width")),
                   title=title, css_classes=["card", css_class], **CARD)


def design_layout(views: dict, session):
    """The tab's column as the first page shows it: the Bode view (its only stage-0 view)."""
    return pn.Column(
        pn.Card(views["bode"].panel(), title="Bode view: magnitude and phase (Figs. 2, 3, 6); point at it to read every curve", **CARD),
        sizing_mode="stretch_width",
    )


def design_later(views: dict, session) -> list:
    """What follows the Bode view in the tab's column (built after the first paint)."""
    peaks = views["peaks"]
    return [
        views["compare"].panel(),  # a card, shown while designs are pinned
        paired_card("Modes: natural frequencies, damping ratios and shapes", "card-modes",
                    views["modes"].table, views["modes"].panel(), left_max_width=MODES_TABLE_WIDTH),
        pn.Card(views["sag"].panel(), title="Static sag: how far the plates above compress each rubber element", **CARD),
        responsive_row(
            pn.Card(views["surface"].panel(), title="Surface (Fig. 4): top stage over K and f; drag to rotate", **CARD),
            pn.Card(views["map"].panel(), title="Map: the same data; the white line is the main peak; tap a K to see its curve above",
                    **CARD),
        ),
        paired_card("Peak trend (Fig. 5) and its power-law fits f = a·K^b for the current design", "card-peaks",
                    peaks.plot_pane, peaks.current_pane),
        pn.Card(peaks.paper_pane, title="Eq. 8: the paper's fits vs ours, for the paper's Fig. 5 design (n = 6, M = 0.03 kg)",
                **CARD),
    ]


register_tab(Tab("design", "Stack design", order=0, parts=(SagInputs,), layout=design_layout, later=design_later))
