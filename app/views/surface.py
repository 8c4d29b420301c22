"""Surface view (Fig. 4): top-stage dB over log K and log f, as a rotatable 3D surface and a 2D map.

* 3D: a plotly dict figure in ``pn.pane.Plotly``; an update replaces only the x/y/z arrays
  and re-triggers the pane, and the constant ``layout.uirevision`` keeps the user's camera.
  x and y are log10(K) and log10(f) on *linear* scene axes with decade tick labels, not K and f
  on log axes: plotly's surface resamples a grid whose raw x/y steps are unequal (its
  ``estimateScale``/``refineCoords`` look at the raw values, not the axis type) up to ~840
  points per side, so the log-spaced 150 x 300 grid became 2.7 M vertices; every WebGL frame
  (each update and each rotation step) then took ~2 s on SwiftShader. The grid is uniform in
  log10, so plotly draws it as it is (267 k vertices, ~5x faster per frame).
  ``plotGlPixelRatio`` 1 (plotly's default 2 renders 4x the pixels; the canvas is MSAA
  anti-aliased anyway) halves the frame time again.
* 2D map: a Bokeh ``image`` on log axes. The grid is log-spaced in both K and f, so its
  cells are equal in screen space on log axes and the image maps exactly (a linear grid
  would not; GUIDE §3). The main-peak ridge (Fig. 5's points) is drawn over it, and a tap
  chooses a K whose curve the Bode view then shows.
"""

from __future__ import annotations

import math

import numpy as np
import panel as pn
from bokeh.events import Tap
from bokeh.models import ColorBar, ColumnDataSource, HoverTool, LinearColorMapper, Range1d, Span
from bokeh.palettes import Viridis256
from bokeh.plotting import figure

from app import results

#: Colour scale floor below the surface maximum [dB]: the deep attenuation of many stages
#: (−500 dB and below) would otherwise squeeze the resonances into one colour.
COLOR_SPAN_DB = 400.0


def surface_data(state, with_ridge: bool = True) -> dict:
    """Grids and dB for the current state: k [N/m], f [Hz], db (len k, len f), ridge_f [Hz]."""
    k = state.k_grid()
    f = state.surface_freq_grid()
    # Every row sets all elements to that K, so the design's own K does not matter: drop it
    # from the cache key (moving the K slider then costs no surface work).
    stack = results.without_stiffness(state.stack)
    db = results.surface(stack, results.grid_spec(k), results.grid_spec(f))
    out = {"k": k, "f": f, "db": db}
    if with_ridge:
        out["ridge_f"] = ridge_data(state)
    return out


def ridge_data(state) -> np.ndarray:
    """Main-peak frequency [Hz] at every K of the surface axis (Fig. 5's points); nan = no peak."""
    return results.ridge(results.without_stiffness(state.stack), results.grid_spec(state.k_grid()))


def _fmt(v: float) -> str:
    for scale, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if v >= scale:
            return f"{v / scale:.3g}{suffix}"
    return f"{v:.3g}"


def log_ticks(grid: np.ndarray) -> dict:
    """Axis ticks for log10(grid) values on a linear scene axis: 1-2-5 steps, or decades only."""
    lo, hi = math.log10(grid[0]), math.log10(grid[-1])
    eps = 1e-9 * max(1.0, hi - lo)
    for mantissas in ((1, 2, 5), (1,)):
        vals = [m * 10.0 ** e for e in range(math.floor(lo) - 1, math.ceil(hi) + 2) for m in mantissas]
        vals = [v for v in vals if lo - eps <= math.log10(v) <= hi + eps]
        if len(vals) <= 8:
            break
    if len(vals) < 2:  # less than a decade and no 1-2-5 value inside: the ends
        vals = [float(grid[0]), float(grid[-1])]
    return {"tickvals": [math.log10(v) for v in vals], "ticktext": [_fmt(v) for v in vals]}


def _edges(grid: np.ndarray) -> tuple[float, float]:
    """Outer cell edges of a log-spaced grid (half a step beyond each end, in log)."""
    step = math.log10(grid[-1] / grid[0]) / (grid.size - 1)
    return 10 ** (math.log10(grid[0]) - step / 2), 10 ** (math.log10(grid[-1]) + step / 2)


class SurfaceView:
    """3D surface and 2D map of the same data; ``update(state)`` replaces arrays only."""

    def __init__(self, state, on_pick_k):
        self._on_pick_k = on_pick_k
        self.figure = {
            "data": [
                {
                    "type": "surface",
                    "x": np.empty(0), "y": np.empty(0), "z": np.empty((0, 0)),
                    "colorscale": "Viridis",
                    "colorbar": {"title": {"text": "dB"}, "len": 0.75, "thickness": 14},
                    # x, y are log10 values (see the module docstring); the map beside has exact read-outs
                    "hovertemplate": "K = 10^%{x:.2f} N/m<br>f = 10^%{y:.2f} Hz<br>%{z:.1f} dB<extra></extra>",
                    "cmin": -200, "cmax": 40,
                    # no hover contour lines: plotly recomputes them on every hover
                    "contours": {axis: {"highlight": False} for axis in ("x", "y", "z")},
                }
            ],
            "layout": {
                "uirevision": "stm-vis-surface",  # constant: keeps the camera across updates
                "margin": {"l": 10, "r": 0, "t": 0, "b": 0},
                "scene": {
                    "xaxis": {"title": {"text": "K [N/m]"}, "type": "linear", "tickmode": "array"},
                    "yaxis": {"title": {"text": "f [Hz]"}, "type": "linear", "tickmode": "array"},
                    "zaxis": {"title": {"text": "dB"}},
                    "camera": {"eye": {"x": 1.45, "y": -1.45, "z": 0.75}, "center": {"x": 0, "y": 0, "z": -0.12}},
                    "aspectmode": "manual", "aspectratio": {"x": 1, "y": 1.25, "z": 0.75},
                    "domain": {"x": [0.04, 1.0], "y": [0.0, 1.0]},
                },
                "autosize": True,
            },
        }
        self.plotly = pn.pane.Plotly(
            self.figure, css_classes=["plot-surface3d"], sizing_mode="stretch_width", height=460,
            config={"displaylogo": False, "responsive": True, "plotGlPixelRatio": 1},
        )
        lo, hi = state.freq_range
        klo, khi = state.k_range
        self.mapper = LinearColorMapper(palette=Viridis256, low=-200, high=40)
        self.map = figure(
            name="map-fig", css_classes=["plot-map-fig"], x_axis_type="log", y_axis_type="log", height=460, sizing_mode="stretch_width",
            x_range=Range1d(lo, hi), y_range=Range1d(klo, khi), tools="tap,pan,wheel_zoom,box_zoom,reset,save",
            x_axis_label="frequency [Hz]", y_axis_label="K [N/m]", title="Top stage dB; tap to pick K (ridge: main peak)",
            min_border_left=70,
        )
        self.map.toolbar.logo = None
        self.image_src = ColumnDataSource(
            data=dict(image=[np.zeros((1, 1))], x=[lo], y=[klo], dw=[hi - lo], dh=[khi - klo]), name="map-image-src"
        )
        self.image = self.map.image(image="image", x="x", y="y", dw="dw", dh="dh", source=self.image_src, color_mapper=self.mapper)
        self.ridge_src = ColumnDataSource(data=dict(f=np.empty(0), k=np.empty(0)), name="map-ridge-src")
        self.ridge_line = self.map.line("f", "k", source=self.ridge_src, line_color="white", line_width=2, legend_label="main peak")
        self.ridge_pts = self.map.scatter("f", "k", source=self.ridge_src, size=3, color="white")
        self.map.legend.location = "bottom_right"
        self.map.legend.background_fill_alpha = 0.5
        self.map.add_tools(HoverTool(renderers=[self.ridge_pts], tooltips=[("K", "@k{0.[000]a} N/m"), ("main peak", "@f{0,0.[00]} Hz")]))
        self.map.add_tools(HoverTool(renderers=[self.image], tooltips=[("f", "$x{0,0.[00]} Hz"), ("K", "$y{0,0.[0]} N/m"), ("dB", "@image{0.0}")]))
        self.k_span = Span(location=klo, dimension="width", line_color="#ff4081", line_dash="dashed", line_width=2, visible=False)
        self.map.add_layout(self.k_span)
        self.map.add_layout(ColorBar(color_mapper=self.mapper, title="dB", width=10), "right")
        self.map.on_event(Tap, self._tap)
        self.map_pane = pn.pane.Bokeh(self.map, css_classes=["plot-map"], sizing_mode="stretch_width")
        self.drawn: dict | None = None
        self._key = None
        self._ridge_key = None

    def _tap(self, event) -> None:
        if event.y is not None:
            self._on_pick_k(float(event.y))

    @staticmethod
    def _keys_for(state) -> tuple[tuple, tuple]:
        """What the surface and the ridge depend on: every design value but K (the swept axis)."""
        stack = results.without_stiffness(state.stack)
        return (stack, tuple(state.k_range), tuple(state.freq_range)), (stack, tuple(state.k_range))

    def is_current(self, state) -> bool:
        """True when the surface, map and ridge drawn are those of ``state`` (the picked K aside)."""
        return self._keys_for(state) == (self._key, self._ridge_key)

    def update(self, state) -> None:
        """Surface and map image (fast). The ridge follows in :meth:`update_ridge`."""
        key = self._keys_for(state)[0]
        if key != self._key:
            data = surface_data(state, with_ridge=False)
            self.drawn = data
            self._key = key
            db = data["db"]
            finite = db[np.isfinite(db)]
            zmax = float(finite.max()) if finite.size else 0.0
            zmin = max(float(finite.min()) if finite.size else -1.0, zmax - COLOR_SPAN_DB)
            trace = self.figure["data"][0]
            # plotly: z[j][i] at (x[i], y[j]); x, y in log10 so that plotly does not resample the grid
            trace.update(x=np.log10(data["k"]), y=np.log10(data["f"]), z=db.T, cmin=zmin, cmax=zmax)
            scene = self.figure["layout"]["scene"]
            scene["xaxis"].update(log_ticks(data["k"]))
            scene["yaxis"].update(log_ticks(data["f"]))
            self.plotly.param.trigger("object")
            flo, fhi = _edges(data["f"])
            klo, khi = _edges(data["k"])
            self.mapper.update(low=zmin, high=zmax)
            self.image_src.data = dict(image=[db], x=[flo], y=[klo], dw=[fhi - flo], dh=[khi - klo])
            if self._ridge_key != (key[0], key[1]):
                self.ridge_src.data = dict(f=np.empty(0), k=np.empty(0))  # stale: hidden until update_ridge
            self.map.x_range.update(start=flo, end=fhi)
            self.map.y_range.update(start=klo, end=khi)
        self.update_pick(state)

    def update_pick(self, state) -> None:
        """The K picked on the map, as a line across it (hidden when none is picked)."""
        ks = state.k_selected
        self.k_span.update(location=ks if ks is not None else state.k_range[0], visible=ks is not None)

    def update_ridge(self, state) -> None:
        """The main-peak ridge over the map (slower: one peak search per K)."""
        key = self._keys_for(state)[1]
        if key == self._ridge_key:
            return
        ridge = ridge_data(state)
        k = state.k_grid()
        if self.drawn is not None:
            self.drawn["ridge_f"] = ridge
        ok = np.isfinite(ridge)
        self.ridge_src.data = dict(f=ridge[ok], k=k[ok])
        self._ridge_key = key
