"""Plot legends that never cover the data: every legend of the page's plots stands below its plot.

Inside the plot area a legend covers whatever the data draw under it (a ring-down fills its whole
frame, a histogram's bars reach any corner, the peak trend's points climb to the top left). One
function puts a legend below its plot, :func:`legend_below`; its look (no frame, 9 pt labels,
little room around it) is shared and each plot says only where it differs: rows of a few items
(the default), a list of one item a row (the peak trend), the figure's own legend (made by
``legend_label=``) or legends built from items. :class:`PlotKey` adds the narrow variant: on a
plot frame narrower than :data:`KEY_MIN_FRAME_PX` the canvas legend gives way to a list under the
plot whose entries wrap (the Bode view's phone key, :func:`stm_vis_app.views.bode.key_html`).
"""

from __future__ import annotations

import panel as pn
from bokeh.models import CustomJS, Div, Legend, Scatter, VStrip

from stm_vis_app.views.bode import KEY_LIST_CSS, key_html

#: What every legend below a plot shares, and the defaults of :func:`legend_below`: rows of
#: items centred under the frame, no frame line, 9 pt labels, 8 px between entries.
BELOW = dict(location="center", orientation="horizontal", label_text_font_size="9pt", border_line_alpha=0,
             margin=2, padding=4, spacing=8)


def legend_below(fig, legend: Legend | None = None, *, ncols: int | None = 3, **look) -> Legend:
    """Put ``legend`` below ``fig``'s frame and return it.

    ``legend``: a :class:`~bokeh.models.Legend` of items built by the caller, or ``None`` for the
    figure's own legend (the one ``legend_label=`` made in the plot area), which is moved out.
    ``ncols``: items per row (``None`` leaves Bokeh's choice). ``look``: Legend properties that
    differ from :data:`BELOW` for this plot (e.g. ``orientation="vertical"`` for a list).
    """
    if legend is None:
        legend = fig.legend[0]
        fig.center.remove(legend)
    legend.update(**{**BELOW, **look})
    if ncols is not None:
        legend.ncols = ncols
    fig.add_layout(legend, "below")
    return legend


#: Narrowest plot frame [px] that keeps its legend on the canvas (below the plot, in rows of
#: three). On a phone the frame is ~280 px, and beside these tabs' inputs on a 1024 px screen
#: ~260 px: a legend of three columns is wider than that canvas (the instrument's was cut at the
#: right edge), and one inside the frame covers a third of the curves. Narrower frames get the
#: legend as a list under the plot whose entries wrap (:func:`stm_vis_app.views.bode.key_html`).
KEY_MIN_FRAME_PX = 420
#: Run in the browser whenever the plot is laid out again (a turned phone, a resized window).
NARROW_KEY_JS = """
const narrow = fig.inner_width > 0 && fig.inner_width < min_px;
if (legend.visible === narrow) { legend.visible = !narrow; }
if (key.visible !== narrow) { key.visible = narrow; }
"""


class PlotKey:
    """A figure's legend below its frame, never over the curves nor past the canvas: on the canvas
    while the frame is at least :data:`KEY_MIN_FRAME_PX` wide, else a list under the plot
    (:attr:`div`, the Bode view's phone key). Chosen in the browser from the frame's own width,
    not the screen's: the same plot is narrow on a phone and beside its inputs at 1024 px."""

    def __init__(self, fig, name: str, ncols: int = 3):
        self.legend = legend = fig.legend[0]
        if legend in fig.center:
            # ncols columns of entries (Bokeh's vertical orientation), 8.5 pt labels 6 px apart
            legend_below(fig, ncols=ncols, orientation="vertical", label_text_font_size="8.5pt", spacing=6)
        self.div = Div(text="", name=name, css_classes=["plot-key", name], sizing_mode="stretch_width", stylesheets=[KEY_LIST_CSS],
                       margin=(0, 8, 4, 8), visible=False)
        fig.js_on_change("inner_width", CustomJS(args=dict(fig=fig, legend=legend, key=self.div, min_px=KEY_MIN_FRAME_PX),
                                                 code=NARROW_KEY_JS))
        self.refresh()

    def entries(self) -> list[tuple[str, str, str, str]]:
        """(label, colour, dash, kind) of the legend's shown entries, in its order."""
        out = []
        for item in self.legend.items:
            if not item.visible or not item.renderers:
                continue
            label = item.label.get("value") if isinstance(item.label, dict) else getattr(item.label, "value", item.label)
            g = item.renderers[0].glyph
            if isinstance(g, VStrip):
                out.append((str(label), g.fill_color, "solid", "band"))
            elif isinstance(g, Scatter):
                out.append((str(label), g.fill_color, "solid", "points"))
            else:
                out.append((str(label), g.line_color, g.line_dash, "line"))
        return out

    def refresh(self) -> None:
        """The list again after an entry was shown, hidden or renamed."""
        text = key_html(self.entries())
        if self.div.text != text:
            self.div.text = text

    def pane(self):
        return pn.pane.Bokeh(self.div, sizing_mode="stretch_width", margin=0)
