"""Plot legends that never cover the data: the figure's legend moved below its plot area."""

from __future__ import annotations


def legend_below(fig, ncols: int = 3) -> None:
    """Move ``fig``'s legend (made by ``legend_label=``) below the plot, in rows of ``ncols``
    items: inside the plot area a legend covers whatever the data draw under it (a ring-down
    fills its whole frame; a histogram's bars reach any corner)."""
    legend = fig.legend[0]
    fig.center.remove(legend)
    legend.update(location="center", orientation="horizontal", ncols=ncols, label_text_font_size="9pt",
                  border_line_alpha=0, margin=2, padding=4, spacing=8)
    fig.add_layout(legend, "below")
