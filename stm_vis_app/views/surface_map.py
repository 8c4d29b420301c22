"""The map (Fig. 4 as an image): top-stage dB over log f and log K, the main-peak ridge, the picked K.

A Bokeh ``image`` on log axes: the grid is log-spaced in both K and f, so its cells are equal on
screen and the image maps exactly (a linear grid would not). The main-peak ridge (Fig. 5's
points) is drawn over it; a tap picks a K whose curve the Bode view then shows. The image goes as
16-bit codes (stm_vis_app/encoding.py; the hover decodes them to dB), and only when the surface
changed: picking a K moves a line, nothing else.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
import panel as pn
from bokeh.events import Tap
from bokeh.models import ColorBar, ColumnDataSource, CustomJSHover, HoverTool, LinearColorMapper, Range1d, Span
from bokeh.palettes import Viridis256
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app import results
from stm_vis_app.coerce import round_sig
from stm_vis_app.encoding import NAN_CODE, TOP_CODE, encode
from stm_vis_app.view_settings import SURFACE_NF, SURFACE_NK, log_grid
from stm_vis_app.views.registry import View, register_view

#: Floor of the colour scale and of the 3D scene [dB]: 80 dB below the paper's −120 dB goal. The
#: deep attenuation of many stages (−500 dB and below) would otherwise squeeze the resonances into
#: one colour and the 3D relief into a thin band; deeper values are drawn in the floor's colour
#: (and, in 3D, on the floor) while every hover reads the true value.
FLOOR_DB = -200.0
#: The least span of the colour scale [dB], for a surface whose top is itself near or below the floor
#: (a frequency range far above every resonance).
MIN_SPAN_DB = 100.0
#: The map's title: short enough for a phone's ~250 px plot frame (a Bokeh title does not wrap: the
#: former "Top stage dB; tap to pick K (white line: main peak)" was cut there). The card's title,
#: which wraps, says what the white line is and what a tap does (stm_vis_app/views/design_tab.py).
MAP_TITLE = "Top stage gain [dB]"


@dataclass(frozen=True)
class SurfaceInputs:
    stack: vc.Stack  # every K set to 1 N/m: each row of the surface sets its own K
    k: tuple
    f: tuple


def surface_inputs(s) -> SurfaceInputs:
    return SurfaceInputs(results.without_stiffness(s.design.stack), log_grid(*s.view.k_range, SURFACE_NK),
                         log_grid(*s.view.freq_range, SURFACE_NF))


def drag_surface_inputs(si: SurfaceInputs) -> SurfaceInputs:
    """The surface while a slider is dragged: a quarter of the K rows (results.coarser)."""
    return SurfaceInputs(si.stack, results.coarser(si.k), si.f)


def color_limits(db: np.ndarray) -> tuple[float, float]:
    """(floor, top) [dB] of the colour scale: the surface's top, and its bottom but not below
    FLOOR_DB (nor less than MIN_SPAN_DB under the top)."""
    finite = db[np.isfinite(db)]
    zmax = float(finite.max()) if finite.size else 0.0
    zmin = max(float(finite.min()) if finite.size else -1.0, min(FLOOR_DB, zmax - MIN_SPAN_DB))
    return zmin, zmax


def edges(spec: tuple) -> tuple[float, float]:
    """Outer cell edges of a log-spaced grid (half a step beyond each end, in log)."""
    lo, hi, n = spec
    step = math.log10(hi / lo) / (n - 1)
    return 10 ** (math.log10(lo) - step / 2), 10 ** (math.log10(hi) + step / 2)


@dataclass(frozen=True)
class MapInputs:
    surface: SurfaceInputs
    k_selected: float | None


@register_view
class MapView(View):
    name = "map"
    tab = "design"
    stage = 1
    order = 30
    reads = ("design.stack", "view.k_range", "view.freq_range", "view.k_selected")

    @staticmethod
    def inputs(s):
        return MapInputs(surface_inputs(s), s.view.k_selected)

    @staticmethod
    def drag_inputs(inp: MapInputs) -> MapInputs:  # fewer K rows and ridge searches while dragging
        return MapInputs(drag_surface_inputs(inp.surface), inp.k_selected)

    @staticmethod
    def compute(inp: MapInputs):
        si = inp.surface
        db = results.surface(si.stack, si.k, si.f)
        ridge = results.ridge(si.stack, si.k)
        return inp, db, ridge

    def __init__(self, session):
        super().__init__(session)
        v = self.state.view
        lo, hi = v.freq_range
        klo, khi = v.k_range
        # the image holds codes (0 .. TOP_CODE; NAN_CODE above high: transparent); the colour bar's
        # mapper has the same palette in dB
        self.code_mapper = LinearColorMapper(palette=Viridis256, low=0, high=TOP_CODE, high_color=(0, 0, 0, 0))
        self.mapper = LinearColorMapper(palette=Viridis256, low=-200, high=40)
        self.map = figure(
            name="map-fig", css_classes=["plot-map-fig"], x_axis_type="log", y_axis_type="log", height=460,
            sizing_mode="stretch_width", x_range=Range1d(lo, hi), y_range=Range1d(klo, khi),
            tools="tap,pan,wheel_zoom,box_zoom,reset,save", x_axis_label="frequency [Hz]", y_axis_label="K [N/m]",
            title=MAP_TITLE, min_border_left=70)
        self.map.toolbar.logo = None
        self.image_src = ColumnDataSource(
            data=dict(image=[np.full((1, 1), NAN_CODE, dtype=np.uint16)], x=[lo], y=[klo], dw=[hi - lo], dh=[khi - klo],
                      lo=[0.0], step=[1.0]),
            name="map-image-src")
        self.image = self.map.image(image="image", x="x", y="y", dw="dw", dh="dh", source=self.image_src,
                                    color_mapper=self.code_mapper)
        self.ridge_src = ColumnDataSource(data=dict(f=np.empty(0), k=np.empty(0)), name="map-ridge-src")
        # no legend: the title names the line, and a legend box inside the plot covered the map
        self.ridge_line = self.map.line("f", "k", source=self.ridge_src, line_color="white", line_width=2)
        self.ridge_pts = self.map.scatter("f", "k", source=self.ridge_src, size=3, color="white")
        self.map.add_tools(HoverTool(renderers=[self.ridge_pts], tooltips=[("K", "@k{0.[000]a} N/m"),
                                                                           ("main peak", "@f{0,0.[00]} Hz")]))
        db_of_code = CustomJSHover(args=dict(src=self.image_src), code=f"""
            if (value === {NAN_CODE}) {{ return 'n/a'; }}
            return (src.data.lo[0] + value * src.data.step[0]).toFixed(1);""")
        self.map.add_tools(HoverTool(renderers=[self.image], formatters={"@image": db_of_code},
                                     tooltips=[("f", "$x{0,0.[00]} Hz"), ("K", "$y{0,0.[0]} N/m"), ("dB", "@image{custom}")]))
        self.k_span = Span(location=klo, dimension="width", line_color="#ff4081", line_dash="dashed", line_width=2,
                           visible=False)
        self.map.add_layout(self.k_span)
        self.map.add_layout(ColorBar(color_mapper=self.mapper, title="dB", width=10), "right")
        me = weakref.ref(self)  # the figure must not keep the session alive (holoviz/panel#8580)
        self.map.on_event(Tap, lambda event: me() is not None and me().tap(event))
        self.pane = pn.pane.Bokeh(self.map, css_classes=["plot-map"], sizing_mode="stretch_width")
        self.drawn = None
        self._sent = None

    def tap(self, event) -> None:
        if event.y is not None and math.isfinite(event.y):
            # the K under the pointer, to what the link and the label can show (3 significant digits)
            self.state.view.submit(k_selected=round_sig(min(max(float(event.y), 1.0), 1e6)))

    def draw(self, result) -> None:
        inp, db, ridge = result
        si = inp.surface
        if si != self._sent:
            self._sent = si
            k, f = results.logspace(si.k), results.logspace(si.f)
            self.drawn = {"k": k, "f": f, "db": db, "ridge_f": ridge}
            zmin, zmax = color_limits(db)
            flo, fhi = edges(si.f)
            klo, khi = edges(si.k)
            coded = encode(db)  # the whole finite range: the hover reads every value
            self.mapper.update(low=zmin, high=zmax)
            self.code_mapper.update(low=(zmin - coded.lo) / coded.step, high=(zmax - coded.lo) / coded.step)
            self.image_src.data = dict(image=[coded.codes], x=[flo], y=[klo], dw=[fhi - flo], dh=[khi - klo],
                                       lo=[coded.lo], step=[coded.step])
            ok = np.isfinite(ridge)
            self.ridge_src.data = dict(f=ridge[ok], k=k[ok])
            self.map.x_range.update(start=flo, end=fhi)
            self.map.y_range.update(start=klo, end=khi)
        ks = inp.k_selected
        self.k_span.update(location=ks if ks is not None else si.k[0], visible=ks is not None)

    def panel(self):
        return self.pane
