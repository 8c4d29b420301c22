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

CARD = dict(sizing_mode="stretch_width", collapsible=False, margin=(6, 6), header_background="#eef2f8")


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
        responsive_row(
            pn.Card(views["modes"].table, title="Modes: natural frequencies and damping ratios", **CARD),
            pn.Card(views["modes"].panel(), title="Mode shapes", **CARD),
        ),
        pn.Card(views["sag"].panel(), title="Static sag: how far the plates above compress each rubber element", **CARD),
        responsive_row(
            pn.Card(views["surface"].panel(), title="Surface (Fig. 4): top stage over K and f; drag to rotate", **CARD),
            pn.Card(views["map"].panel(), title="Map: the same data; the white line is the main peak; tap a K to see its curve above",
                    **CARD),
        ),
        responsive_row(
            pn.Card(peaks.plot_pane, title="Peak trend (Fig. 5)", **CARD),
            pn.Card(peaks.current_pane, title="Power-law fits f = a·K^b for the current design", **CARD),
        ),
        pn.Card(peaks.paper_pane, title="Eq. 8: the paper's fits vs ours, for the paper's Fig. 5 design (n = 6, M = 0.03 kg)",
                **CARD),
    ]


register_tab(Tab("design", "Stack design", order=0, parts=(SagInputs,), layout=design_layout, later=design_later))
