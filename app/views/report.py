"""A report-ready PNG of the current design, rendered on the server with matplotlib (optional).

matplotlib is not a declared dependency of the app: when it is not installed the export
button is simply not offered (``available()``). Only the object-oriented API is used
(Figure + FigureCanvasAgg): no pyplot, no global rcParams changes.
"""

from __future__ import annotations

import importlib.util
import io
import math
import textwrap

import numpy as np

from app.views.bode import curves_for
from app.views.keynumbers import key_values
from app.views.peaks import trend_for
from app.views.surface import surface_data


def _log_edges(grid: np.ndarray) -> np.ndarray:
    """Cell edges of a log-spaced grid (geometric midpoints, half a step beyond the ends)."""
    lg = np.log10(grid)
    mid = (lg[1:] + lg[:-1]) / 2
    return 10 ** np.concatenate([[lg[0] - (mid[0] - lg[0])], mid, [lg[-1] + (lg[-1] - mid[-1])]])


def available() -> bool:
    return importlib.util.find_spec("matplotlib") is not None


def report_png(state, dpi: int = 130) -> bytes:
    """PNG bytes: Bode magnitude and phase, the dB map with the main-peak ridge, the peak trend."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 9.5), dpi=dpi)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.07, right=0.95, top=0.92, bottom=0.16, hspace=0.3, wspace=0.28)
    grid = fig.add_gridspec(2, 2, height_ratios=[1.7, 1.0])
    ax_mag = fig.add_subplot(grid[0, 0])
    ax_ph = fig.add_subplot(grid[1, 0], sharex=ax_mag)
    ax_map = fig.add_subplot(grid[0, 1])
    ax_tr = fig.add_subplot(grid[1, 1])

    curves = curves_for(state)
    for i, c in enumerate(curves):
        width = 2.2 if c.role == "top" else 1.2
        ax_mag.semilogx(c.freq_hz, c.magnitude_db, lw=width, label=c.label)
        ax_ph.semilogx(c.freq_hz, c.phase_deg, lw=width)
    ax_mag.axhline(state.target_db, color="#c62828", ls="--", lw=1, label=f"target {state.target_db:g} dB")
    keys = key_values(state)["raw"]
    if math.isfinite(keys.isolation_hz):
        for ax in (ax_mag, ax_ph):
            ax.axvline(keys.isolation_hz, color="#2e7d32", ls="--", lw=1)
    ax_mag.set_ylabel("|X/Y₀| [dB]")
    ax_mag.set_title("Transmissibility (Eq. 7 of Oliva et al. 1992)")
    ax_mag.legend(fontsize=7, loc="lower left")
    ax_mag.grid(True, which="both", alpha=0.3)
    ax_ph.set_ylabel("phase [deg]")
    ax_ph.set_xlabel("frequency [Hz]")
    ax_ph.grid(True, which="both", alpha=0.3)
    ax_mag.set_xlim(*state.freq_range)

    d = surface_data(state)
    db = d["db"]
    finite = db[np.isfinite(db)]
    vmax = float(finite.max()) if finite.size else 0.0
    f_edges, k_edges = _log_edges(d["f"]), _log_edges(d["k"])
    mesh = ax_map.pcolormesh(f_edges, k_edges, db, shading="flat", cmap="viridis",
                             vmin=max(float(finite.min()), vmax - 400), vmax=vmax, rasterized=True)
    ok = np.isfinite(d["ridge_f"])
    ax_map.plot(d["ridge_f"][ok], d["k"][ok], color="white", lw=1.5, label="main peak")
    ax_map.set_xscale("log")
    ax_map.set_yscale("log")
    ax_map.set_xlim(f_edges[0], f_edges[-1])
    ax_map.set_ylim(k_edges[0], k_edges[-1])
    ax_map.set_xlabel("frequency [Hz]")
    ax_map.set_ylabel("K [N/m]")
    ax_map.set_title("Top stage dB over f and K (Fig. 4)")
    fig.colorbar(mesh, ax=ax_map, label="dB")

    t = trend_for(state)
    for i, (c, fit) in enumerate(zip(t.dampings, t.fits)):
        f = t.peak_frequencies_hz[i]
        m = np.isfinite(f)
        line = ax_tr.loglog(t.stiffness[m], f[m], "o", ms=3, label=f"C = {c:g} N·s/m")[0]
        if fit is not None:
            ax_tr.loglog(t.stiffness, fit.a * t.stiffness ** fit.b, "-", color=line.get_color(), lw=1,
                         label=f"f = {fit.a:.3g}·K^{fit.b:.3f}")
    ax_tr.set_xlabel("K [N/m]")
    ax_tr.set_ylabel("main-peak f_M [Hz]")
    ax_tr.set_title("Main peak vs K (Fig. 5)")
    ax_tr.legend(fontsize=7)
    ax_tr.grid(True, which="both", alpha=0.3)

    values = {k: v for k, v in key_values(state).items() if k != "raw"}
    items = [f"{k}: {v}" for k, v in values.items()]
    fig.text(0.07, 0.085, "   ·   ".join(items[:3]), fontsize=10)
    fig.text(0.07, 0.06, "   ·   ".join(items[3:]), fontsize=10)
    fig.text(0.07, 0.025, textwrap.fill(repr(state.stack), 190), fontsize=7, family="monospace")
    fig.suptitle("stm-vis design report" + ("" if state.preset == "custom" else f" (preset {state.preset})"),
                 fontsize=13, fontweight="bold")

    out = io.BytesIO()
    fig.savefig(out, format="png", dpi=dpi)
    return out.getvalue()
