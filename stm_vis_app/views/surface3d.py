"""The 3D surface (Fig. 4): top-stage dB over log K and log f, rotatable, drawn by plotly.js.

A small Panel ``JSComponent`` instead of ``pn.pane.Plotly``, for three measured reasons:

* plotly.js (3.5 MB) is loaded by the component itself after the page's first paint, from the
  copy Panel serves (``PlotlyPlot.__javascript__``), so the first view never waits for it;
* the grid goes as float32 and the dB as 16-bit codes (stm_vis_app/encoding.py), binary websocket
  frames, and an update sends only the arrays that changed (a new design: z, never x and y again);
* no server-side plotly figure is built per update (the Plotly pane validated a whole
  ``plotly.graph_objects.Figure`` every time: ~12 ms of server CPU per change).

x and y are log10(K) and log10(f) on *linear* scene axes with decade tick labels, not K and f on
log axes: plotly's surface resamples a grid whose raw x/y steps are unequal up to ~840 points per
side, and every WebGL frame then took ~2 s on a software renderer; the grid is uniform in log10,
so plotly draws it as it is. ``plotGlPixelRatio`` 1 halves the frame time again. A constant
``uirevision`` keeps the user's camera across updates.

What makes the ridges read (as the paper's Fig. 4 does): a camera from the stiff, high-frequency
corner; plotly's lighting with less ambient light; iso-dB contour lines every 20 dB and the curve of
every decade of K, both drawn by plotly from the surface; a floor at the colour scale's bottom
(surface_map.FLOOR_DB, −200 dB) on which deeper values are drawn, so the resonances are not
squeezed into a thin band over −3000 dB of roll-off. All of it is done in the browser from the
same codes: a change sends what it sent before.
"""

from __future__ import annotations

import math

import numpy as np
import param
import panel as pn
from panel.models.plotly import PlotlyPlot

from stm_vis_app import results
from stm_vis_app.encoding import encode
from stm_vis_app.views.registry import View, register_view
from stm_vis_app.views.surface_map import color_limits, drag_surface_inputs, surface_inputs

#: The plotly.js that Panel serves (a path relative to the page).
PLOTLY_JS = PlotlyPlot.__javascript__[0]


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


#: plotly.js is loaded once per page: by the page as soon as its first view is drawn
#: (stm_vis_app/page.py), or by this component, whichever asks first; both share one promise.
LOAD_PLOTLY_JS = """
function loadPlotly(url) {
  if (window.Plotly) return Promise.resolve(window.Plotly);
  if (!window.__stmPlotly) {
    window.__stmPlotly = new Promise((resolve, reject) => {
      const s = document.createElement('script');
      s.src = new URL(url, document.baseURI).href;
      s.onload = () => resolve(window.Plotly);
      s.onerror = reject;
      document.head.appendChild(s);
    });
  }
  return window.__stmPlotly;
}
"""


class Surface3D(pn.custom.JSComponent):
    x = param.Array(default=np.zeros(0, dtype=np.float32), doc="log10 K [N/m]")
    y = param.Array(default=np.zeros(0, dtype=np.float32), doc="log10 f [Hz]")
    z = param.Array(default=np.zeros((0, 0), dtype=np.uint16), doc="dB codes, z[j, i] at (x[i], y[j])")
    zlo = param.Number(0.0, doc="dB of code 0")
    zstep = param.Number(1.0, doc="dB per code")
    cmin = param.Number(-200.0)
    cmax = param.Number(40.0)
    xticks = param.Dict({})
    yticks = param.Dict({})
    plotly_url = param.String(PLOTLY_JS)

    _esm = LOAD_PLOTLY_JS + """
    const LAYOUT = {
      uirevision: 'stm-vis-surface', margin: {l: 10, r: 0, t: 0, b: 0}, autosize: true,
      scene: {
        xaxis: {title: {text: 'K [N/m]'}, type: 'linear', tickmode: 'array'},
        yaxis: {title: {text: 'f [Hz]'}, type: 'linear', tickmode: 'array'},
        zaxis: {title: {text: 'dB'}, autorange: false},
        // The camera that shows the resonance ridges: from the stiff, high-frequency corner, a
        // little above, so the roll-off faces the viewer and the resonance peaks stand out against
        // the flat 0 dB plateau behind them; far enough back that the axis titles and ticks stay
        // inside a half-width card (~490 px) beside the colour bar. The lower 12 % of the box is
        // left to the K and f tick labels.
        camera: {eye: {x: 1.6, y: 1.9, z: 0.8}, center: {x: 0, y: 0, z: -0.12}},
        aspectmode: 'manual', aspectratio: {x: 1, y: 1.25, z: 0.75}, domain: {x: [0.0, 1.0], y: [0.12, 1.0]},
      },
    };
    // Relief: less ambient light than plotly's 0.8 and a light from above the camera's side, so the
    // faces of the resonance peaks shade differently from the plateau; little shine, so a colour
    // still reads against the colour bar.
    const LIGHTING = {ambient: 0.55, diffuse: 0.7, specular: 0.1, roughness: 0.7, fresnel: 0.05};
    const LIGHT_POSITION = {x: 1e5, y: 1e5, z: 1e5};
    // Contour lines: iso-dB every CONTOUR_DB (black; the −120 dB goal is one of them) and the
    // Bode curve of every decade of K (white), drawn by plotly from the surface itself.
    const CONTOUR_DB = 20;
    // Hover text in N/m and Hz (the scene's axes hold log10 K and log10 f) and the true dB: the
    // K and f parts are built when the grid changes; the dB with every new design.
    const si = (v, unit) => {
      for (const [scale, p] of [[1e9, 'G'], [1e6, 'M'], [1e3, 'k']]) {
        if (v >= scale) return `${Number((v / scale).toPrecision(3))} ${p}${unit}`;
      }
      return `${Number(v.toPrecision(3))} ${unit}`;
    };
    function gridText(x, y) {
      const ks = Array.from(x, (v) => `K = ${si(10 ** v, 'N/m')}`);
      const fs = Array.from(y, (v) => `f = ${si(10 ** v, 'Hz')}`);
      return fs.map((f) => ks.map((k) => `${k}<br>${f}<br>`));
    }
    const dB = (v) => `${v.toFixed(1).replace('-', '\u2212')} dB`;  // a true minus sign
    const dbText = (v, floor) => !Number.isFinite(v) ? 'n/a'
      : v < floor ? `${dB(v)} (below the scene: drawn at ${dB(floor)})` : dB(v);
    export function render({ model, el }) {
      const gd = document.createElement('div');
      gd.style.width = '100%'; gd.style.height = '100%';
      el.appendChild(gd);
      let queued = false;
      let base = null, baseFor = [null, null], narrowFor = 1;
      const stepBack = () => Math.min(1.5, Math.max(1, 490 / Math.max(el.clientWidth, 1)));
      const draw = () => {
        queued = false;
        const z = model.z, x = model.x, y = model.y, lo = model.zlo, step = model.zstep;
        if (!window.Plotly || !z || !z.shape || z.shape[0] === 0) return;
        const [ny, nx] = z.shape;
        if (baseFor[0] !== x || baseFor[1] !== y) { base = gridText(x, y); baseFor = [x, y]; }
        // The floor is the colour scale's bottom (the server's color_limits): deeper values are
        // drawn on it, and the hover says their true value.
        const floor = model.cmin, top = Math.max(model.cmax, model.cmin + 1);
        const rows = [], text = [];
        for (let j = 0; j < ny; j++) {  // decode the 16-bit codes (65535: missing)
          const row = new Float32Array(nx), trow = new Array(nx), brow = base[j];
          for (let i = 0; i < nx; i++) {
            const c = z[j * nx + i], v = c === 65535 ? NaN : lo + c * step;
            row[i] = v < floor ? floor : v;
            trow[i] = brow[i] + dbText(v, floor);
          }
          rows.push(row); text.push(trow);
        }
        const layout = JSON.parse(JSON.stringify(LAYOUT));
        Object.assign(layout.scene.xaxis, model.xticks);
        Object.assign(layout.scene.yaxis, model.yticks);
        // a little room under the floor, so the floor is not clipped by the scene's own bottom
        const span = top - floor;
        layout.scene.zaxis.range = [floor - 0.03 * span, top + 0.02 * span];
        // dB ticks, none in the lowest tenth: there the z axis meets the f axis, whose first tick
        // label would collide with it (the colour bar names the floor)
        const dz = span > 160 ? 50 : span > 80 ? 20 : 10, zt = [];
        for (let t = Math.floor(top / dz) * dz; t > floor + 0.1 * span; t -= dz) zt.push(t);
        Object.assign(layout.scene.zaxis, {tickmode: 'array', tickvals: zt});
        // A card narrower than the ~490 px the camera was chosen for: the camera steps back so
        // that the axis titles and ticks stay inside it (a phone's ~370 px card).
        const back = stepBack();
        narrowFor = back;
        const eye = layout.scene.camera.eye;
        layout.scene.camera.eye = {x: eye.x * back, y: eye.y * back, z: eye.z * back};
        const k0 = Math.ceil(x[0] - 1e-6), k1 = Math.floor(x[x.length - 1] + 1e-6);
        const trace = {
          type: 'surface', x: x, y: y, z: rows, colorscale: 'Viridis', cmin: floor, cmax: top,
          colorbar: {title: {text: 'dB'}, len: 0.75, thickness: 14},
          text: text, hovertemplate: '%{text}<extra></extra>',
          lighting: LIGHTING, lightposition: LIGHT_POSITION,
          contours: {
            x: {show: k1 >= k0, start: k0, end: k1, size: 1, color: 'white', width: 1, highlight: false},
            y: {highlight: false},
            z: {show: true, start: (Math.floor(floor / CONTOUR_DB) + 1) * CONTOUR_DB, end: top, size: CONTOUR_DB,
                color: 'black', width: 1, highlight: false},
          },
        };
        window.Plotly.react(gd, [trace], layout, {displaylogo: false, responsive: true, plotGlPixelRatio: 1});
        adoptStyles();
      };
      // plotly.js puts its CSS (modebar, hover labels) into the document's head; this component
      // lives in a shadow root, so the rules are copied in once.
      let adopted = false;
      const adoptStyles = () => {
        if (adopted) return;
        const root = el.getRootNode();
        if (!(root instanceof ShadowRoot)) { adopted = true; return; }
        const css = [];
        for (const st of document.querySelectorAll('style[id^="plotly.js-style"]')) {
          try { for (const r of st.sheet.cssRules) css.push(r.cssText); } catch (e) { /* not readable */ }
        }
        if (!css.length) return;
        const style = document.createElement('style');
        style.textContent = css.join(' ');
        root.appendChild(style);
        adopted = true;
      };
      const request = () => { if (!queued) { queued = true; Promise.resolve().then(draw); } };
      for (const p of ['x', 'y', 'z', 'zlo', 'zstep', 'cmin', 'cmax', 'xticks', 'yticks']) model.on(p, request);
      // plotly.js after the first paint: nothing of it delays the first view
      requestAnimationFrame(() => setTimeout(() => loadPlotly(model.plotly_url).then(request), 0));
      new ResizeObserver(() => {
        if (!window.Plotly || !gd.data) return;
        const back = stepBack();
        if (Math.abs(back - narrowFor) > 0.02) request(); else window.Plotly.Plots.resize(gd);
      }).observe(el);
    }
    """


@register_view
class SurfaceView(View):
    """3D surface of the same data as the map (computed once: results.surface is memoised)."""

    name = "surface"
    tab = "design"
    stage = 2
    order = 10
    reads = ("design.stack", "view.k_range", "view.freq_range")
    inputs = staticmethod(surface_inputs)
    drag_inputs = staticmethod(drag_surface_inputs)  # the map's coarse rows (one computation for both)

    @staticmethod
    def compute(si):
        db = results.surface(si.stack, si.k, si.f)
        return si, db

    def __init__(self, session):
        super().__init__(session)
        self.plot = Surface3D(css_classes=["plot-surface3d"], sizing_mode="stretch_width", height=460)
        self.drawn = None
        self._grid = None

    def draw(self, result) -> None:
        si, db = result
        k, f = results.logspace(si.k), results.logspace(si.f)
        self.drawn = {"k": k, "f": f, "db": db}
        zmin, zmax = color_limits(db)
        coded = encode(np.ascontiguousarray(db.T))
        changes = dict(z=coded.codes, zlo=coded.lo, zstep=coded.step, cmin=zmin, cmax=zmax)
        if self._grid != (si.k, si.f):  # new axes only when they changed
            self._grid = (si.k, si.f)
            changes.update(x=np.log10(k).astype(np.float32), y=np.log10(f).astype(np.float32),
                           xticks=log_ticks(k), yticks=log_ticks(f))
        self.plot.param.update(**changes)

    def panel(self):
        return self.plot
