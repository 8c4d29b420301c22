"""Design search: the lightest uniform stack meeting a requirement (vis_core.design_search).

Inputs: the rubber (paper's viton, hysteretic viton, the current design's, the measured one, or
custom K/C/η), "also search" (the materials with a published source, so that one search compares
rubbers), limits (stages, total mass, plate mass range, head mass) and the requirement
(attenuation at and above a frequency, or gap noise under a floor class with a given head).
The trade-off plot shows every design tried as total mass against what the requirement judges
(the isolation frequency, or the gap rms in gap-noise mode), the requirement as a line, pass /
fail coloured, one marker per rubber, each band of designs labelled with its n, and the lightest
passing design marked; a table gives each rubber's lightest passing design; one click loads the
lightest of all into the design.

Work bounded per session and per worker: one search at a time per session; at most
``STM_VIS_MAX_SEARCHES`` per worker process (stm_vis_app/scheduler.py), beyond which the button
answers "busy, try again" at once; a search is cancelled when its session ends. A search runs
off the event loop: in a thread when small, in a child process when large
(stm_vis_app/search_worker.py: design_search holds the GIL for most of its loop, and a thread
alone slowed every session's updates to seconds). Progress and the result come back through
:meth:`SessionScheduler.call_soon` (``Document.add_next_tick_callback``, the one Document method
that is safe to call from another thread: Bokeh docs, "Updating from threads"). Without a server document (tests) the search runs
synchronously.
"""

from __future__ import annotations

import dataclasses
import html
import logging
import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np
import panel as pn
from bokeh.core.properties import field, value
from bokeh.models import (
    CDSView,
    ColumnDataSource,
    CustomJSTicker,
    CustomJSTickFormatter,
    GroupFilter,
    HoverTool,
    Label,
    LabelSet,
    Legend,
    LegendItem,
)
from bokeh.plotting import figure

import vis_core as vc
from stm_vis_app import search_worker, wording
from stm_vis_app.bindings import Binding, close_all, entry_binding, field_binding, number_entry
from stm_vis_app.coerce import InputError, entry_text
from stm_vis_app.compat import on_click
from stm_vis_app.floor_inputs import CRITERIA
from stm_vis_app.rubber_inputs import measured_of
from stm_vis_app.scheduler import MAX_SEARCHES
from stm_vis_app.search_inputs import MATERIAL_CHOICES, RUBBER_CHOICES, SearchInputs, material_keys
from stm_vis_app.views.budget import CSS, fmt_hz
from stm_vis_app.views.controls import _READABLE_JS  # the page's number rule in JavaScript
from stm_vis_app.views.legends import legend_below
from stm_vis_app.views.messages import MessagePane
from stm_vis_app.views.registry import Tab, View, register_tab, register_view

log = logging.getLogger("stm_vis.app")

#: Searches of all sessions of the process share these threads (one per search slot).
EXECUTOR = ThreadPoolExecutor(max_workers=MAX_SEARCHES, thread_name_prefix="stm-vis-search")
PASS_COLOR, FAIL_COLOR, INFEASIBLE_COLOR, BEST_COLOR = "#1a7f37", "#cf222e", "#bbbbbb", "#f2a900"
#: Searches costlier than this (plate masses × Σ stages × rubbers; the default search is 2 160,
#: ~0.2 s) run in a child process. Smaller ones run in a thread: a child process costs ~2 s to
#: start the first time.
PROCESS_COST = 10_000
#: One marker per rubber searched, in the order of the search (the rubber, then "also search").
RUBBER_MARKERS = ("circle", "triangle", "square")
RUBBER_MARKER_SYMBOLS = ("●", "▲", "■")
#: The rubbers' table on a phone: one block per rubber, each cell a line named by its column (as
#: six columns in ~350 px, the names wrapped to four lines and "0.204 kg" broke at its space).
RUBBER_TABLE_CSS = """
@media (max-width: 760px) {
  .ftt table.search-rubbers, .search-rubbers tbody, .search-rubbers tr, .search-rubbers td { display: block; width: auto; }
  .search-rubbers tr:first-child { display: none; }
  .search-rubbers tr { border-bottom: 1px solid #d0d7de; padding: 3px 0; }
  .ftt .search-rubbers td { border: 0; padding: 1px 2px; text-align: left; }
  .ftt .search-rubbers td.num { white-space: nowrap; }
  .search-rubbers td[data-label]:not([data-label=""])::before { content: attr(data-label) ": "; color: #57606a; font-weight: 600; }
  .search-rubbers td:first-child { font-weight: 600; } .search-rubbers td:first-child .note { font-weight: 400; }
}
"""


class SearchCancelled(RuntimeError):
    """The session ended while its search ran."""


def search_cost(limits: vc.DesignLimits, rubbers: int = 1) -> int:
    stages = range(limits.min_stages, limits.max_stages + 1)
    return limits.n_plate_masses * sum(stages) * rubbers


def x_of(result: vc.DesignSearchResult, requirement) -> tuple[np.ndarray, str]:
    """What the trade-off plot puts on x: the gap rms [pm] for a gap-noise requirement (from the
    margin: rms = target·10^(−margin/20)), else the isolation frequency [Hz]; and the axis label."""
    if isinstance(requirement, vc.GapNoiseRequirement):
        with np.errstate(over="ignore", invalid="ignore"):
            rms = requirement.target_m * 1e12 * 10.0 ** (-np.asarray(result.margin_db, dtype=float) / 20.0)
        label = f"gap rms [pm] on {requirement.floor.label.split(':')[0]} (target {wording.number(requirement.target_m * 1e12, 6)} pm)"
        return np.where(np.isfinite(rms) & (rms > 0), rms, np.nan), label
    return (np.asarray(result.isolation_frequency_hz, dtype=float),
            f"isolation frequency [Hz]: |T| stays below {wording.target_label(result.isolation_db)} above it")


#: The plot's statuses (the points' ``status`` column) and their colours.
STATUS_COLORS = (("passes", PASS_COLOR), ("fails", FAIL_COLOR), ("too heavy", INFEASIBLE_COLOR))
HOVER_TOOLTIPS = [("design", "n = @n, plate @plate{0.000} kg"), ("rubber", "@rubber"), ("total mass", "@mass{0.000} kg"),
                  ("isolation", "@iso{0,0.0} Hz"), ("gap rms", "@gap{0.00} pm"), ("margin", "@margin{+0.0} dB"), ("", "@status")]


def percent(p: float, unit: bool = True) -> str:
    """A probability as the page writes it: '97.2 %', '95 %', '100 %', '0 %'; two decimals within
    0.1 % of either end (0.05 %, 99.95 %: a fraction of up to 2 000 draws is exact so)."""
    pct = 100.0 * float(p)
    if pct in (0.0, 100.0):
        text = f"{pct:.0f}"
    else:  # within 0.1 % of either end one decimal would round a draw's worth away
        text = f"{pct:.2f}" if pct < 0.1 or pct > 99.9 else f"{pct:.1f}"
        text = text.rstrip("0").rstrip(".")  # 95 %, not 95.0 %
    return f"{text} %" if unit else text


def status_labels(robust=None) -> tuple[str, str, str]:
    """The legend's names of the statuses: what "passes" means for this search."""
    if robust is None:
        return ("passes", "fails", "too heavy")
    need = percent(robust.min_probability)
    return (f"P(pass) ≥ {need}", f"P(pass) < {need}", "too heavy")


def points_for(result: vc.DesignSearchResult, requirement=None, robust=None) -> dict:
    """Columns of the trade-off plot, one row per design tried (``robust``: the robust search whose
    nominal search ``result`` is, for its probabilities)."""
    status = np.where(result.passes, "passes", np.where(result.feasible, "fails", "too heavy"))
    color = np.where(result.passes, PASS_COLOR, np.where(result.feasible, FAIL_COLOR, INFEASIBLE_COLOR))
    x, _ = x_of(result, requirement)
    gap = isinstance(requirement, vc.GapNoiseRequirement)
    ri = np.asarray(result.rubber_index, dtype=int)
    return dict(
        x=x,
        iso=np.asarray(result.isolation_frequency_hz, dtype=float),
        gap=x if gap else np.full(len(result), np.nan),
        mass=np.asarray(result.total_mass_kg, dtype=float),
        n=np.asarray(result.n_stages, dtype=int),
        plate=np.asarray(result.plate_mass_kg, dtype=float),
        margin=np.asarray(result.margin_db, dtype=float),
        status=status.tolist(),
        color=color.tolist(),
        rubber=list(result.rubber_labels),
        marker=[RUBBER_MARKERS[i % len(RUBBER_MARKERS)] for i in ri],
        p_text=["" if robust is None or not np.isfinite(p) else percent(p)
                for p in (np.full(len(result), np.nan) if robust is None else robust.probability)],
    )


#: Size of an "n = k" label as fractions of the plot's width and height on the narrowest screen
#: (about 42 × 18 px of the ≈ 235 × 300 px plot area on a 390 px phone; a fraction of a wider
#: plot is larger than needed, never smaller): labels that would overlap one already placed, or
#: run off the plot's right edge, move along their band.
BAND_LABEL_BOX = (0.18, 0.07)


#: Width of one character of a 9–10 pt label as a fraction of the plot's width on a phone
#: (≈ 6.5 px of 235).
LABEL_CHAR_WIDTH = 0.028


def best_label_text(result: vc.DesignSearchResult) -> str:
    """The label beside the lightest passing design's star: short, so that it fits beside the star
    on a phone (the summary above the plot gives the plates and the rubber)."""
    i = result.best_index
    if i is None:
        return ""
    return f"n = {int(result.n_stages[i])}, {wording.number(result.total_mass_kg[i])} kg"


def requirement_x(requirement) -> float | None:
    """Where the requirement's line stands on the plot's x: the gap target [pm] or f_req [Hz]."""
    if isinstance(requirement, vc.GapNoiseRequirement):
        return requirement.target_m * 1e12
    if requirement is not None:
        return float(requirement.freq_hz)
    return None


def _unit_frame(result: vc.DesignSearchResult, x: np.ndarray, requirement=None):
    """(finite mask, u, v): the designs in the plot's log–log frame scaled to 0–1 over what the
    plot shows: the designs and the requirement's line (a gap target of 0.0001 pm stands six
    decades left of the designs, which then fill the right tenth of the plot)."""
    ok = np.isfinite(x) & (x > 0)
    u, v = np.full(x.shape, np.nan), np.full(x.shape, np.nan)
    if ok.any():
        lx, ly = np.log10(x[ok]), np.log10(result.total_mass_kg[ok])
        t = requirement_x(requirement)
        x_lo, x_hi = lx.min(), lx.max()
        if t is not None and math.isfinite(t) and t > 0:
            x_lo, x_hi = min(x_lo, math.log10(t)), max(x_hi, math.log10(t))
        u[ok] = (lx - x_lo) / max(x_hi - x_lo, 1e-9)
        v[ok] = (ly - ly.min()) / max(ly.max() - ly.min(), 1e-9)
    return ok, u, v


def best_label_box(result: vc.DesignSearchResult, requirement=None):
    """(left, right, bottom, top) of the best design's label in the unit frame, and where it goes:
    "right" of the star, "left" of it when it would run off the plot's right edge, or "above" it,
    centred, when it fits on neither side; (None, "right") without a best."""
    x, _ = x_of(result, requirement)
    ok, u, v = _unit_frame(result, x, requirement)
    b = result.best_index
    if b is None or not ok[b]:
        return None, "right"
    width = 0.03 + LABEL_CHAR_WIDTH * len(best_label_text(result))
    h = BAND_LABEL_BOX[1]
    if u[b] + width <= 1.0:
        return (u[b], u[b] + width, v[b] - h, v[b] + h), "right"
    if u[b] - width >= 0.0:
        return (u[b] - width, u[b], v[b] - h, v[b] + h), "left"
    return (u[b] - width / 2, u[b] + width / 2, v[b], v[b] + 2 * h), "above"


#: The best label's (text_align, x_offset, y_offset [px]) for each place of best_label_box.
BEST_LABEL_PLACES = {"right": ("left", 12, -4), "left": ("right", -14, -4), "above": ("center", 0, 12)}


#: A band label's (text_align, x_offset [px]) right of its design, or left of it (BAND_LABEL_BOX
#: from the design's own position either way).
BAND_LABEL_SIDES = {"right": ("left", 6), "left": ("right", -6)}


def band_labels_for(result: vc.DesignSearchResult, requirement=None) -> dict:
    """One "n = k" label per band of designs (one n on one rubber), placed on the band's lightest
    design whose label does not overlap one already placed (in the plot's log–log frame), right
    of the design or, where no design of the band has room there (its right end runs past the
    plot's right edge), left of it; a band that lies under others all along (gap-noise bands of
    one total mass coincide) goes unlabelled rather than printed over them; its points still say
    their n on hover. A label stays inside the plot (past its right edge or its top it was cut).
    The lightest passing design's own label (beside its star) is kept clear too."""
    x, _ = x_of(result, requirement)
    ok, u, v = _unit_frame(result, x, requirement)
    if not ok.any():
        return dict(x=[], mass=[], text=[], align=[], dx=[])
    w, h = BAND_LABEL_BOX
    boxes: list[tuple[float, float, float, float]] = []  # (left, right, bottom, top) in the plot's unit frame
    best_box, _ = best_label_box(result, requirement)
    if best_box is not None:
        boxes.append(best_box)
    xs, ys, texts, aligns, dxs = [], [], [], [], []

    def free(box) -> bool:
        return (0.0 <= box[0] and box[1] <= 1.0 and box[3] <= 1.0
                and all(box[1] <= o[0] or o[1] <= box[0] or box[3] <= o[2] or o[3] <= box[2] for o in boxes))

    for r_i in range(len(result.rubbers)):
        for n in np.unique(result.n_stages):
            band = np.nonzero((result.n_stages == n) & (result.rubber_index == r_i) & ok)[0]
            band = band[np.argsort(result.total_mass_kg[band], kind="stable")]
            placed = None
            for side in ("right", "left"):  # right of the band anywhere along it, else left of it
                for j in band:
                    box = (u[j], u[j] + w, v[j], v[j] + h) if side == "right" else (u[j] - w, u[j], v[j], v[j] + h)
                    if free(box):
                        placed = j, side, box
                        break
                if placed:
                    break
            if placed:
                j, side, box = placed
                boxes.append(box)
                xs.append(float(x[j]))
                ys.append(float(result.total_mass_kg[j]))
                texts.append(f"n = {int(n)}")
                align, dx = BAND_LABEL_SIDES[side]
                aligns.append(align)
                dxs.append(dx)
    return dict(x=xs, mass=ys, text=texts, align=aligns, dx=dxs)


#: The search plot's log ticks, chosen for the plot's own size in the browser (LOG_TICKS_JS, a
#: CustomJSTicker, recomputed at every draw: a resize, a zoom or a new result) so that the labels
#: never crowd and every stretch of the axis has them: 1-2-5 in every decade when the axis spans
#: at most 2.5 decades and they fit, else every decade, else every k-th decade (the others
#: become minor ticks). Bokeh's own LogTicker falls back to linear ticks over spans of one or two
#: decades, which crowd the upper end of a log axis; a fixed list of ticks suits one width only
#: (a gap target of 0.0001 pm spans 6.6 decades: every decade fits 1000 px, every other one a
#: phone's 235 px). :func:`log_ticks` is the same choice in Python (the tests compare the two).
TICK_FONT_PX = 11.0  # Bokeh's axis labels: 11px helvetica (Liberation Sans: Helvetica's widths)
#: Widths of a label's characters [em]: Helvetica's digits and point; anything else (×, −, ⁻⁵)
#: 0.6 em, wider than Helvetica's × and − (0.584 em), so that a label is never underestimated.
TICK_DIGIT_EM, TICK_POINT_EM, TICK_OTHER_EM = 0.556, 0.278, 0.6
#: Clear space between two neighbouring labels [px] (across: about two digits, so that "0.001
#: 0.01" reads as two numbers; up the mass axis: a third of a line), and a label's height [px].
TICK_GAP_PX = (12.0, 4.0)
TICK_LABEL_HEIGHT_PX = 13.0  # an 11 px font's line
#: Below this many px a decade has no minor ticks at 2…9 (eight ticks 4 px apart read as a bar).
MINOR_DECADE_PX = 60.0
#: The frame [px] assumed before Bokeh has laid the plot out (its first layout; the narrowest
#: plot the page draws, a 390 px phone's, is ≈ 235 × 300 px): never more labels than that fits.
NARROWEST_FRAME_PX = (225.0, 250.0)
#: Every k-th decade tried, in order, when every decade does not fit.
DECADE_STEPS = (1, 2, 3, 4, 5, 10, 20, 50, 100)


def tick_text(v: float) -> str:
    """A tick's label as the page writes numbers (vis_core.wording.number, as _READABLE_JS)."""
    return wording.number(v)


def tick_label_px(text: str) -> float:
    """A label's width [px] as the ticker estimates it."""
    em = {".": TICK_POINT_EM, **dict.fromkeys("0123456789", TICK_DIGIT_EM)}
    return TICK_FONT_PX * sum(em.get(c, TICK_OTHER_EM) for c in text)


def log_ticks(start: float, end: float, frame_px: float | None = None, vertical: bool = False) -> dict:
    """The majors and minors LOG_TICKS_JS draws on a log axis from ``start`` to ``end`` over a
    frame of ``frame_px`` (the plot's width, or its height for ``vertical``; None or NaN: not laid
    out yet, NARROWEST_FRAME_PX)."""
    a, b = sorted((float(start), float(end)))
    if not (math.isfinite(a) and math.isfinite(b) and a > 0):
        return dict(ticks=[], minor_ticks=[])
    lo, hi = math.log10(a), math.log10(b)
    fallback = NARROWEST_FRAME_PX[1 if vertical else 0]
    px = frame_px if frame_px is not None and math.isfinite(frame_px) and frame_px > 0 else fallback
    per_decade = px / max(hi - lo, 1e-9)
    e0, e1 = math.floor(lo), math.ceil(hi)
    gap = TICK_GAP_PX[1 if vertical else 0]

    def at(e: int, m: int) -> float:
        return float(f"{m}e{e}")

    def shown(values):  # the labels Bokeh draws: those inside the range (a sliver's slack)
        return [v for v in values if lo - 1e-9 <= math.log10(v) <= hi + 1e-9]

    def fits(values) -> bool:
        s = shown(values)
        for p, q in zip(s, s[1:]):
            need = TICK_LABEL_HEIGHT_PX + gap if vertical else (tick_label_px(tick_text(p)) + tick_label_px(tick_text(q))) / 2 + gap
            if (math.log10(q) - math.log10(p)) * per_decade < need:
                return False
        return True

    decades = range(e0, e1 + 1)
    candidates = []
    if hi - lo <= 2.5:
        candidates.append([at(e, m) for e in decades for m in (1, 2, 5)])
        if len(shown(candidates[0])) < 2:  # a zoom inside one decade: 1…9 if they fit
            candidates.insert(0, [at(e, m) for e in decades for m in range(1, 10)])
    candidates += [[at(e, 1) for e in decades if e % k == 0] for k in DECADE_STEPS]
    major = next((c for c in candidates if fits(c)), candidates[-1])
    taken = set(major)
    steps = range(1, 10) if per_decade >= MINOR_DECADE_PX else (1,)
    minor = [v for e in decades for m in steps if (v := at(e, m)) not in taken]
    return dict(ticks=major, minor_ticks=minor)


def _log_ticks_args(fig, vertical: bool) -> dict:
    """LOG_TICKS_JS's arguments: the constants above, so that the two choices share their numbers."""
    return dict(fig=fig, vertical=vertical, font_px=TICK_FONT_PX, digit_em=TICK_DIGIT_EM, point_em=TICK_POINT_EM,
                other_em=TICK_OTHER_EM, gap=TICK_GAP_PX[1 if vertical else 0], label_h=TICK_LABEL_HEIGHT_PX, minor_px=MINOR_DECADE_PX,
                fallback=NARROWEST_FRAME_PX[1 if vertical else 0], steps=list(DECADE_STEPS))


#: :func:`log_ticks` in the browser, for the ticker's ``major_code`` (``minor_code`` asks for the
#: same choice's minors). ``fig.inner_width`` is unset before the first layout (reading it throws).
LOG_TICKS_JS = _READABLE_JS + """
    let a = Math.min(cb_data.start, cb_data.end), b = Math.max(cb_data.start, cb_data.end);
    if (!(isFinite(a) && isFinite(b) && a > 0)) { return {ticks: [], minor: []}; }
    const lo = Math.log10(a), hi = Math.log10(b);
    let px = NaN;
    try { px = vertical ? fig.inner_height : fig.inner_width; } catch (e) { px = NaN; }
    if (!(isFinite(px) && px > 0)) { px = fallback; }
    const per = px / Math.max(hi - lo, 1e-9);
    const e0 = Math.floor(lo), e1 = Math.ceil(hi);
    const at = (e, m) => Number(`${m}e${e}`);
    const width = (t) => font_px * Array.from(t).reduce((s, c) => s + ('0123456789'.includes(c) ? digit_em : c === '.' ? point_em : other_em), 0);
    const shown = (vs) => vs.filter((v) => lo - 1e-9 <= Math.log10(v) && Math.log10(v) <= hi + 1e-9);
    const fits = (vs) => { const s = shown(vs);
      for (let i = 0; i + 1 < s.length; i++) {
        const need = vertical ? label_h + gap : (width(readable(s[i])) + width(readable(s[i + 1]))) / 2 + gap;
        if ((Math.log10(s[i + 1]) - Math.log10(s[i])) * per < need) { return false; } }
      return true; };
    const decades = []; for (let e = e0; e <= e1; e++) { decades.push(e); }
    const cands = [];
    if (hi - lo <= 2.5) {
      cands.push(decades.flatMap((e) => [1, 2, 5].map((m) => at(e, m))));
      if (shown(cands[0]).length < 2) { cands.unshift(decades.flatMap((e) => [1, 2, 3, 4, 5, 6, 7, 8, 9].map((m) => at(e, m)))); }
    }
    for (const k of steps) { cands.push(decades.filter((e) => ((e % k) + k) % k === 0).map((e) => at(e, 1))); }
    const major = cands.find(fits) || cands[cands.length - 1];
    const taken = new Set(major);
    const ms = per >= minor_px ? [1, 2, 3, 4, 5, 6, 7, 8, 9] : [1];
    const minor = decades.flatMap((e) => ms.map((m) => at(e, m))).filter((v) => !taken.has(v));
    return {ticks: major, minor: minor};
"""


def log_ticker(fig, vertical: bool = False) -> CustomJSTicker:
    """The search plot's log ticker of one axis (its labels: :func:`tick_formatter`)."""
    args = _log_ticks_args(fig, vertical)
    return CustomJSTicker(args=args, major_code=f"const choose = () => {{ {LOG_TICKS_JS} }}; return choose().ticks;",
                          minor_code=f"const choose = () => {{ {LOG_TICKS_JS} }}; return choose().minor;")


def tick_formatter() -> CustomJSTickFormatter:
    """Tick labels written as the page writes numbers (0.0001, 81200, 1×10⁷; no '10,000')."""
    return CustomJSTickFormatter(code=_READABLE_JS + "    return readable(tick);\n")


def passing(n: int) -> str:
    """'none passes', '1 passes', '12 pass' (how many designs meet the requirement)."""
    return "none passes" if n == 0 else f"{n} passes" if n == 1 else f"{n} pass"


def grams(kg: float) -> str:
    """A plate's mass as the summary writes it: '579 g' (4 digits, the page's number rule)."""
    return f"{wording.number(kg * 1e3, 4)} g"


def requirement_line(result: vc.DesignSearchResult, requirement) -> tuple[dict, str]:
    """The requirement on the plot's x (gap target [pm] or f_req [Hz]) as a line over the designs'
    total masses, and its legend label."""
    if requirement is None or not len(result):
        return dict(x=[], mass=[]), "requirement"
    m = np.asarray(result.total_mass_kg, dtype=float)
    span = [float(m.min()), float(m.max())]
    if isinstance(requirement, vc.GapNoiseRequirement):
        t = requirement.target_m * 1e12
        return dict(x=[t, t], mass=span), f"required: gap rms ≤ {wording.number(t, 6)} pm"
    f = requirement.freq_hz
    return dict(x=[f, f], mass=span), f"required: isolation ≤ {wording.number(f, 6)} Hz"


def rubber_rows(result: vc.DesignSearchResult) -> list[dict]:
    """Per rubber searched: its marker, name, constants and lightest passing design (or the closest)."""
    rows = []
    for r_i, rub in enumerate(result.rubbers):
        mine = result.rubber_index == r_i
        ok = np.nonzero(mine & result.passes)[0]
        feas = np.nonzero(mine & result.feasible)[0]
        row = dict(symbol=RUBBER_MARKER_SYMBOLS[r_i % len(RUBBER_MARKER_SYMBOLS)], name=vc.design_space.rubber_label(rub),
                   rubber=rub, passes=int(ok.size), best=None, closest=None)
        if ok.size:
            row["best"] = int(ok[np.lexsort((result.n_stages[ok], result.total_mass_kg[ok]))[0]])
        elif feas.size:
            row["closest"] = int(feas[np.argmax(result.margin_db[feas])])
        rows.append(row)
    return rows


#: The search's number inputs (text entries parsed by SearchInputs, stm_vis_app/coerce.py).
NUMBER_FIELDS = ("stiffness", "damping", "loss_factor", "max_stages", "max_total_mass_kg", "head_mass_kg", "plate_min_kg",
                 "plate_max_kg", "n_plate_masses", "attenuation_db", "attenuation_hz", "target_pm", "head_f0_hz", "head_q",
                 "k_spread_pct", "c_spread_pct", "draws", "min_probability_pct")
#: The inputs of a robust search, shown while "rank by the probability of passing" is ticked.
ROBUST_FIELDS = ("k_spread_pct", "c_spread_pct", "spread_distribution", "draws", "min_probability_pct")


@register_view
class SearchView(View):
    """The search tab: its inputs (stage 0: they mirror SearchInputs and show the rubber searched
    with), the run, and the result."""

    name = "search"
    tab = "search"
    stage = 0
    order = 30
    reads = ("search", "design.stack", "rubber")

    @staticmethod
    def inputs(s):
        r = s.rubber
        m = measured_of(r.values())
        return (tuple(s.search.values().items()), s.design.stack, None if m is None else tuple(sorted(m.items())))

    def __init__(self, session):
        super().__init__(session)
        s = self.inputs_part = self.state.search
        w = pn.widgets
        box = dict(sizing_mode="stretch_width", margin=(2, 8))
        half = dict(width=145, margin=(2, 4, 2, 8))
        self.widgets = {
            "rubber": w.Select(label="rubber", options=list(RUBBER_CHOICES), value=s.rubber, css_classes=["ctl-search-rubber"], **box),
            "materials": w.CheckBoxGroup(options={label: key for key, label in MATERIAL_CHOICES.items()},
                                         value=material_keys(s.materials), inline=False, css_classes=["ctl-search-materials"],
                                         **box),
            "stiffness": number_entry(s.stiffness, label="K [N/m]", css_classes=["ctl-search-k"], **half),
            "damping": number_entry(s.damping, label="C [N·s/m]", css_classes=["ctl-search-c"], **half),
            "loss_factor": number_entry(s.loss_factor, label="η", css_classes=["ctl-search-eta"], **half),
            "max_stages": number_entry(s.max_stages, label="max stages", css_classes=["ctl-search-max-stages"], **half),
            "max_total_mass_kg": number_entry(s.max_total_mass_kg, label="max total mass [kg]",
                                              css_classes=["ctl-search-max-mass"], **half),
            "head_mass_kg": number_entry(s.head_mass_kg, label="head mass [kg]", css_classes=["ctl-search-head-mass"], **half),
            "plate_min_kg": number_entry(s.plate_min_kg, label="plate min [kg]", css_classes=["ctl-search-plate-min"], **half),
            "plate_max_kg": number_entry(s.plate_max_kg, label="plate max [kg]", css_classes=["ctl-search-plate-max"], **half),
            "n_plate_masses": number_entry(s.n_plate_masses, label="plate masses tried", css_classes=["ctl-search-n-masses"],
                                           **half),
            "requirement": w.RadioButtonGroup(options={"attenuation at f": "attenuation", "gap noise (floor)": "gap noise"},
                                              value=s.requirement, css_classes=["ctl-search-requirement"], color="primary",
                                              variant="outline", **box),
            "attenuation_db": number_entry(s.attenuation_db, label="attenuation ≥ [dB]", css_classes=["ctl-search-att-db"],
                                           **half),
            "attenuation_hz": number_entry(s.attenuation_hz, label="at and above [Hz]", css_classes=["ctl-search-att-hz"],
                                           **half),
            "criterion": w.Select(label="floor class", options=list(CRITERIA), value=s.criterion, css_classes=["ctl-search-floor"],
                                  **half),
            "target_pm": number_entry(s.target_pm, label="gap target [pm]", css_classes=["ctl-search-target"], **half),
            "head_f0_hz": number_entry(s.head_f0_hz, label="head f0 [Hz]", css_classes=["ctl-search-head-f0"], **half),
            "head_q": number_entry(s.head_q, label="head Q", css_classes=["ctl-search-head-q"], **half),
            "robust": w.Checkbox(label="rank by the probability of passing with real rubber (Monte Carlo)", value=s.robust,
                                 css_classes=["ctl-search-robust"], **box),
            "k_spread_pct": number_entry(s.k_spread_pct, label="K spread [%]", css_classes=["ctl-search-k-spread"], **half),
            "c_spread_pct": number_entry(s.c_spread_pct, label="C/η spread [%]", css_classes=["ctl-search-c-spread"], **half),
            "spread_distribution": w.Select(label="distribution", options=["normal", "uniform"], value=s.spread_distribution,
                                            css_classes=["ctl-search-distribution"], **half),
            "draws": number_entry(s.draws, label="draws a design", css_classes=["ctl-search-draws"], **half),
            "min_probability_pct": number_entry(s.min_probability_pct, label="P(pass) required [%]",
                                                css_classes=["ctl-search-min-probability"], **half),
        }
        #: number boxes are text entries: "2.5" in an integer box or "abc" gets a message, not silence
        self.bindings: dict[str, Binding] = {
            name: (entry_binding if name in NUMBER_FIELDS else field_binding)(widget, s, name)
            for name, widget in self.widgets.items() if name != "materials"}
        self.bindings["materials"] = field_binding(self.widgets["materials"], s, "materials", from_state=material_keys,
                                                   same=lambda a, b: list(a) == list(b))
        self.run_button = w.Button(label="Run search", color="primary", css_classes=["btn-run-search"], **box)
        self.load_best = w.Button(label="Load the lightest passing design", color="success", disabled=True,
                                  css_classes=["btn-load-best"], **box)
        self.progress = pn.indicators.Progress(value=0, max=100, visible=False, css_classes=["search-progress"],
                                               sizing_mode="stretch_width", margin=(4, 8), bar_color="primary")
        self.message = MessagePane("msg-search", "danger", margin=(2, 8))
        self.summary = pn.pane.HTML("", css_classes=["search-summary"], stylesheets=[CSS, RUBBER_TABLE_CSS], sizing_mode="stretch_width",
                                    margin=(4, 8))
        on_click(self.session, self.run_button, s, self.run, "starting the search")
        on_click(self.session, self.load_best, s, self.load_best_design, "loading the best design")
        self._watcher = s.param.watch(lambda *e: self.message.show(s.error), ["error", "error_count"])
        self._build_figure()
        self.result: vc.DesignSearchResult | None = None
        #: the last search's probabilities when it was a robust one (``result`` is then its nominal
        #: search with ``passes`` = P(pass) ≥ the required probability and its best design)
        self.robust: vc.RobustDesignSearchResult | None = None
        self.requirement = None  # of the search started last (the plot's x depends on it)
        self.run_state = "idle"  # idle | running | done | failed | stopped
        self.runs = 0
        self.seconds = 0.0
        self._cancel: threading.Event | None = None
        self._closed = False
        self._render_summary()

    def _build_figure(self) -> None:
        self.src = ColumnDataSource(points_for_empty(), name="search-points-src")
        self.best_src = ColumnDataSource(dict(x=[math.nan], mass=[math.nan]), name="search-best-src")
        self.band_src = ColumnDataSource(dict(x=[], mass=[], text=[], align=[], dx=[]), name="search-band-labels-src")
        self.fig = figure(name="search-fig", height=440, x_axis_type="log", y_axis_type="log", sizing_mode="stretch_width",
                          tools="pan,wheel_zoom,box_zoom,reset,save,tap", x_axis_label=x_label_for(None),
                          y_axis_label="total mass (plates + head) [kg]", min_border_left=70, min_border_right=16)
        self.fig.title.text = "Every design tried (n stages × plate mass)"
        for axis, vertical in ((self.fig.xaxis[0], False), (self.fig.yaxis[0], True)):  # for the plot's size (log_ticks)
            axis.ticker = log_ticker(self.fig, vertical)
            axis.formatter = tick_formatter()
        # One renderer per status over the same source (a legend grouped in the browser by a column,
        # legend_field, failed to paint when the source grew in the same message as other changes);
        # the marker is a column: one shape per rubber.
        pts = [self.fig.scatter("x", "mass", source=self.src, view=CDSView(filter=GroupFilter(column_name="status", group=g)),
                                color=c, size=6, alpha=0.75, marker="marker")
               for g, c in STATUS_COLORS]
        best = self.fig.scatter("x", "mass", source=self.best_src, marker="star", size=22, color=BEST_COLOR,
                                line_color="#5c4400", line_width=1.5)
        # each label right or left of its design (band_labels_for's align and dx columns)
        self.fig.add_layout(LabelSet(x="x", y="mass", text="text", source=self.band_src, x_offset=field("dx"), y_offset=2,
                                     text_align=field("align"), text_font_size="9pt", text_color="#24292f", background_fill_color="white",
                                     background_fill_alpha=0.7, name="search-band-labels"))
        # The requirement as a line across the designs' masses: a glyph, not a Span, so that the
        # plot's range always reaches it (a target far from every design stays in view).
        self.req_src = ColumnDataSource(dict(x=[], mass=[]), name="search-requirement-src")
        req = self.fig.line("x", "mass", source=self.req_src, line_color="#1f3b73", line_dash="dashed", line_width=1.5)
        self.best_label = Label(x=1, y=1, text="", text_font_size="9pt", text_color="#5c4400", x_offset=12, y_offset=-4,
                                background_fill_color="white", background_fill_alpha=0.8, visible=False, name="search-best-label")
        self.fig.add_layout(self.best_label)
        self.hover = HoverTool(renderers=pts, tooltips=HOVER_TOOLTIPS)
        self.fig.add_tools(self.hover)
        # Legends below the plot, never over the designs: status colours, then one marker per rubber
        # (stand-in renderers with no data; their labels and visibility follow the search).
        # a legend draws a renderer's first data point: its keys are stand-ins holding one, off the plot
        # (NaN), so that a status no design has still shows its colour
        status_keys = [self.fig.scatter([math.nan], [math.nan], color=c, size=6, alpha=0.75)
                       for c in (PASS_COLOR, FAIL_COLOR, INFEASIBLE_COLOR)]
        self.status_items = status_items = [LegendItem(label=g, renderers=[r]) for (g, _), r in zip(STATUS_COLORS, status_keys)]
        self.req_item = LegendItem(label="requirement", renderers=[req])
        # two short rows, so that a row fits the plot's width on a 1024 px screen
        # the star's entry only while a design passes (with none it named a star that is not there)
        self.best_item = LegendItem(label="lightest passing", renderers=[best], visible=False)
        mark_items = [self.best_item, self.req_item]
        self.rubber_keys = [self.fig.scatter([math.nan], [math.nan], marker=m, size=8, color="#57606a") for m in RUBBER_MARKERS]
        self.rubber_items = [LegendItem(label=f"rubber {i + 1}", renderers=[r], visible=False)
                             for i, r in enumerate(self.rubber_keys)]
        # rows placed and spaced as Bokeh places and spaces a legend by default (top_right, 3 px)
        for legend, ncols in ((Legend(items=status_items), None), (Legend(items=mark_items), None),
                              (Legend(items=self.rubber_items, name="search-rubber-legend"), 2)):  # 3 names overran a phone's row
            legend_below(self.fig, legend, ncols=ncols, location="top_right", spacing=3)
        self.fig.toolbar.logo = None
        self.plot_pane = pn.Column(pn.pane.Bokeh(self.fig, sizing_mode="stretch_width"), css_classes=["plot-search"], sizing_mode="stretch_width")

    # -- inputs --------------------------------------------------------------------------------------
    def measured(self):
        return self.state.rubber.measured()

    def draw(self, _inputs) -> None:
        s = self.inputs_part
        custom = s.rubber == "custom"
        for name, b in self.bindings.items():
            if name in ("stiffness", "damping", "loss_factor") and not custom:
                continue
            b.sync()
        for n in ("stiffness", "damping", "loss_factor"):
            self.widgets[n].disabled = not custom
        if not custom:  # the disabled boxes show the rubber that will be searched with
            try:
                r = s.rubber_properties(self.state.design.stack, self.measured())
                shown = {"stiffness": r.stiffness, "damping": r.damping, "loss_factor": r.loss_factor}
            except InputError:
                shown = {"stiffness": None, "damping": None, "loss_factor": None}
            for n, v in shown.items():
                b = self.bindings[n]
                if self.widgets[n].value != entry_text(v):
                    b.syncing = True
                    try:
                        self.widgets[n].value = entry_text(v)
                    finally:
                        b.syncing = False
        att = s.requirement == "attenuation"
        for n in ("attenuation_db", "attenuation_hz"):
            self.widgets[n].visible = att
        for n in ("criterion", "target_pm", "head_f0_hz", "head_q"):
            self.widgets[n].visible = not att
        for n in ROBUST_FIELDS:
            self.widgets[n].visible = s.robust

    # -- running -------------------------------------------------------------------------------------
    def _job(self):
        """(rubbers, requirement, limits, robustness) from the current inputs; InputError if not possible
        (a robust search of more designs × draws than vis_core evaluates at once among them)."""
        s = self.inputs_part
        try:
            rubbers = s.rubbers(self.state.design.stack, self.measured())
            job = rubbers, s.requirement_object(), s.limits(), s.robustness()
        except vc.StackValueError as exc:
            raise InputError(exc.parameter, exc.value, exc.valid) from None
        if job[3] is not None:
            lim = job[2]
            designs = lim.n_plate_masses * (lim.max_stages - lim.min_stages + 1) * len(rubbers)
            most = vc.constants.MAX_GRID_POINTS // designs
            if designs * s.draws > vc.constants.MAX_GRID_POINTS:
                raise InputError("Monte Carlo draws a design", s.draws,
                                 f"at most {most} for {designs} designs (designs × draws ≤ "
                                 f"{vc.constants.MAX_GRID_POINTS}); or fewer plate masses or stages")
        return job

    def run(self) -> bool:
        """Start a search (in a worker thread when served). False if refused."""
        s = self.inputs_part
        if self.run_state == "running":
            s.refuse("A search is already running; wait for it to finish.")
            return False
        try:
            job = self._job()
        except InputError as exc:
            s.refuse(str(exc))
            return False
        doc = self.session.doc
        pool = self.session.scheduler.pool
        self.requirement = job[1]
        cancel = threading.Event()  # this run's own: also its search-slot token
        if doc is not None and pool is not None and not pool.try_start_search(cancel):
            s.refuse("The server is busy with other users' searches; try again in a moment.")
            return False
        self.run_state = "running"
        try:
            s.error = ""
            self.message.show("")
            self.progress.param.update(value=0, visible=True)
            self.run_button.disabled = True
            self._render_summary()
            self.session.status.render()
        except Exception:
            # (seen once: Bokeh refused a change of the status element, "_pending_writes should be
            # non-None"): the search never started, so the page must not say it runs
            self.run_state = "failed"
            self.run_button.disabled = False
            self.progress.visible = False
            self._render_summary()
            if doc is not None and pool is not None:
                pool.end_search(cancel)
            raise
        if doc is None:
            try:
                result = self._search(job, self._progress)
            except Exception as exc:  # noqa: BLE001
                self._failed(exc)
                return False
            self._finished(result)
            return True
        self._cancel = cancel
        EXECUTOR.submit(self._search_thread, job, doc, cancel, pool)
        return True

    def _search(self, job, progress, cancel: threading.Event | None = None):
        rubbers, req, limits, robustness = job
        t0 = time.perf_counter()

        def checked(done, total):
            if cancel is not None and cancel.is_set():
                raise SearchCancelled("the session ended")
            progress(done, total)

        result = search_worker.search(rubbers, req, limits, checked, robustness)
        self.seconds = time.perf_counter() - t0
        return result

    def _search_thread(self, job, doc, cancel: threading.Event, pool) -> None:
        """Runs in a worker: only add_next_tick_callback touches the document."""
        last = [0.0]

        def progress(done, total):
            now = time.perf_counter()
            if now - last[0] > 0.1 or done == total:  # at most ~10 progress messages a second
                last[0] = now
                self.session.scheduler.call_soon(partial(self._progress, done, total))

        try:
            if job[3] is not None or search_cost(job[2], len(job[0])) > PROCESS_COST:  # robust: always
                t0 = time.perf_counter()
                result = search_worker.search_in_process(*job, progress=progress, cancelled=cancel.is_set)
                self.seconds = time.perf_counter() - t0
            else:
                result = self._search(job, progress, cancel)
        except (SearchCancelled, search_worker.SearchCancelled):
            log.info("design search cancelled: its session ended")
            return
        except Exception as exc:  # noqa: BLE001 - reported in the page
            log.exception("design search failed")
            if not cancel.is_set():
                self.session.scheduler.call_soon(partial(self._failed, exc))
            return
        finally:
            pool.end_search(cancel)  # directly: a closed session's document runs no more callbacks
        if not cancel.is_set():
            self.session.scheduler.call_soon(partial(self._finished, result))

    def _progress(self, done: int, total: int) -> None:
        if not self._closed:
            self.progress.value = int(round(100 * done / max(total, 1)))

    def _failed(self, exc) -> None:
        if self._closed:
            return
        self.run_state = "failed"
        self.run_button.disabled = False
        self.progress.visible = False
        self.inputs_part.refuse(f"The search failed ({type(exc).__name__}: {str(exc)[:200]}).")
        self._render_summary()
        self.session.status.render()

    def _finished(self, result) -> None:
        if self._closed:
            return
        robust = result if isinstance(result, vc.RobustDesignSearchResult) else None
        if robust is not None:  # the plot and the summary judge by P(pass) ≥ the required probability
            result = dataclasses.replace(robust.search, passes=robust.meets, best_index=robust.best_index)
        with self.session.scheduler.held():
            self.result = result
            self.robust = robust
            self.runs += 1
            self.run_state = "done"
            req = self.requirement
            self.src.data = points_for(result, req, robust)
            for item, label in zip(self.status_items, status_labels(robust)):
                item.label = value(label)
            self.hover.tooltips = HOVER_TOOLTIPS + ([("P(pass)", "@p_text")] if robust is not None else [])
            self.band_src.data = band_labels_for(result, req)
            x, label = x_of(result, req)
            self.fig.xaxis[0].axis_label = label
            self.req_src.data, req_label = requirement_line(result, req)
            self.req_item.label = value(req_label)
            several = len(result.rubbers) > 1
            for i, item in enumerate(self.rubber_items):
                item.visible = several and i < len(result.rubbers)
                if i < len(result.rubbers):
                    item.label = value(vc.design_space.rubber_label(result.rubbers[i]))
            if result.best_index is not None:
                i = result.best_index
                bx, mass = float(x[i]), float(result.total_mass_kg[i])
                self.best_src.data = dict(x=[bx], mass=[mass])
                align, dx, dy = BEST_LABEL_PLACES[best_label_box(result, req)[1]]
                self.best_label.update(x=bx, y=mass, visible=True, text=best_label_text(result),
                                       text_align=align, x_offset=dx, y_offset=dy)
            else:
                self.best_src.data = dict(x=[math.nan], mass=[math.nan])
                self.best_label.visible = False
            self.best_item.visible = result.best_index is not None
            self.load_best.disabled = result.best_index is None
            self.run_button.disabled = False
            self.progress.param.update(value=100, visible=False)
            self._render_summary()
            self.session.status.render()

    def load_best_design(self) -> bool:
        """Load the lightest passing design into the design (one click, one change)."""
        r = self.result
        if r is None or r.best_index is None:
            self.inputs_part.refuse("No passing design to load: run a search that finds one first.")
            return False
        st = r.stack(r.best_index)
        rub = r.rubber_of(r.best_index)
        changes = dict(n=st.n, stiffness=rub.stiffness, damping=rub.damping, loss_factor=rub.loss_factor,
                       mass=float(r.plate_mass_kg[r.best_index]))
        if st.is_uniform:
            changes.update(mode="uniform", masses=[], stiffnesses=[], dampings=[], loss_factors=[])
        else:  # the head's mass sits on the top plate
            changes.update(mode="per stage", masses=st.masses.tolist(), stiffnesses=st.stiffnesses.tolist(),
                           dampings=st.dampings.tolist(), loss_factors=st.loss_factors.tolist())
        return self.state.design.submit(**changes)

    # -- rendering -----------------------------------------------------------------------------------
    def _render_summary(self) -> None:
        r = self.result
        attrs = f"data-state='{self.run_state}' data-runs='{self.runs}'"
        if self.run_state == "running":
            body = "<div class='note'>Searching… (the page stays usable)</div>"
        elif r is None:
            body = "<div class='note'>Set the inputs and press <b>Run search</b>.</div>"
        else:
            n_pass = int(r.passes.sum())
            on = (f"rubber {html.escape(vc.design_space.rubber_label(r.rubber))} with {self._constants(r.rubber, ' = ')}"
                  if len(r.rubbers) == 1 else f"{len(r.rubbers)} rubbers")
            head = (f"<div><b>{html.escape(r.requirement)}</b>; {on}. {len(r)} designs in "
                    f"{self.seconds:.2f} s; {passing(n_pass)}{self._robust_words()}.</div>")
            attrs += f" data-rubbers='{len(r.rubbers)}'"
            table = self._rubber_table(r) if len(r.rubbers) > 1 else ""
            if r.best_index is None:
                ok = np.flatnonzero(r.feasible)
                closest = ""
                best_p = self.robust.ranking[0] if self.robust is not None and ok.size else None
                if best_p is not None and self.robust.probability[best_p] > 0:  # the most likely to pass (ties: the lighter)
                    j = int(best_p)
                    closest = (f" Most likely to pass within the mass limit: n = {int(r.n_stages[j])}, "
                               f"{grams(r.plate_mass_kg[j])} plates{self._on(r, j)}, total {wording.number(r.total_mass_kg[j])} kg; "
                               f"{self._probability(j)}; nominal margin {wording.db(r.margin_db[j])}; {self._judged(r, j)}.")
                elif ok.size:
                    j = int(ok[np.argmax(r.margin_db[ok])])
                    # "total …" after the rubber: "on viton hysteretic (η 0.3) (4.63 kg)" read as two asides
                    closest = (f" Closest within the mass limit: n = {int(r.n_stages[j])}, {grams(r.plate_mass_kg[j])} "
                               f"plates{self._on(r, j)}, total {wording.number(r.total_mass_kg[j])} kg; margin "
                               f"{wording.db(r.margin_db[j])}; {self._judged(r, j)}.")
                body = head + table + f"<div class='fail'>No design within the limits meets the requirement.{closest}</div>"
            else:
                i = r.best_index
                attrs += (f" data-best-n='{int(r.n_stages[i])}' data-best-plate-kg='{r.plate_mass_kg[i]:.8g}'"
                          f" data-best-total-kg='{r.total_mass_kg[i]:.8g}'"
                          f" data-best-rubber='{html.escape(r.rubber_labels[i], quote=True)}'")
                chance = f"; {self._probability(i)}" if self.robust is not None else ""
                margin = "nominal margin" if self.robust is not None else "margin"
                body = head + table + (
                    f"<div class='pass'>Lightest passing: n = {int(r.n_stages[i])} stages of "
                    f"{grams(r.plate_mass_kg[i])} plates{self._on(r, i)}, total {wording.number(r.total_mass_kg[i], 4)} kg"
                    f"{chance}; {margin} {wording.db(r.margin_db[i])}; {self._judged(r, i)}; "
                    f"main peak {fmt_hz(float(r.resonance_hz[i]))}.</div>")
        self.summary.object = f"<div class='ftt' {attrs}>{body}</div>"


    def _robust_words(self) -> str:
        """', ranked by … : passing means P(pass) ≥ 95 %' after a robust search, else ''."""
        rr = self.robust
        if rr is None:
            return ""
        sp = rr.spread
        return (f" with P(pass) ≥ {percent(rr.min_probability)} over {rr.draws} draws of the rubber pieces "
                f"(K ±{wording.number(sp.stiffness_pct)} %, C/η ±{wording.number(sp.damping_pct)} %, {sp.distribution}; "
                "every design on the same draws)")

    def _probability(self, i: int) -> str:
        """'P(pass) 97.2 % (Wilson 95 %: 95.4–98.3 %)' of design i of the last robust search."""
        rr = self.robust
        return (f"P(pass) {percent(rr.probability[i])} (Wilson 95 %: {percent(rr.probability_low[i], False)}–"
                f"{percent(rr.probability_high[i])})")

    @staticmethod
    def _constants(rub, eq: str = " ") -> str:
        """'K 81200 N/m, C 3.5 N·s/m, η 0' (or with ' = '), written as the page writes numbers
        (K to 7 digits: a typed 81234.5 reads as typed)."""
        return (f"K{eq}{wording.number(rub.stiffness, 7)} N/m, C{eq}{wording.number(rub.damping)} N·s/m, "
                f"η{eq}{wording.number(rub.loss_factor)}")

    @staticmethod
    def _on(r: vc.DesignSearchResult, i: int) -> str:
        return f" on {html.escape(r.rubber_labels[i])}" if len(r.rubbers) > 1 else ""

    def _judged(self, r: vc.DesignSearchResult, i: int) -> str:
        """What the requirement judged for design i, in words."""
        iso = f"isolation from {fmt_hz(float(r.isolation_frequency_hz[i]))} (at {wording.target_label(r.isolation_db)})"
        if isinstance(self.requirement, vc.GapNoiseRequirement):
            return f"gap rms {wording.number(x_of(r, self.requirement)[0][i])} pm; {iso}"
        return iso

    def _rubber_table(self, r: vc.DesignSearchResult) -> str:
        """Each rubber's lightest passing design (or its closest one), one row per rubber."""
        gap = isinstance(self.requirement, vc.GapNoiseRequirement)
        x = x_of(r, self.requirement)[0]
        what = "gap rms" if gap else "isolation"
        rows = []
        for row in rubber_rows(r):
            rub = row["rubber"]
            consts = self._constants(rub)
            j = row["best"] if row["best"] is not None else row["closest"]
            if j is None:
                cells = "<td colspan='5' data-label=''>none within the mass limit</td>"
            else:
                judged = f"{wording.number(x[j])} pm" if gap else fmt_hz(float(r.isolation_frequency_hz[j]))
                verdict = "<span class='pass'>lightest passing</span>" if row["best"] is not None else \
                    "<span class='fail'>none passes</span>; closest"
                # data-label: the column's name, which a phone shows before each cell (RUBBER_TABLE_CSS)
                cells = (f"<td data-label=''>{verdict}</td><td class='num' data-label='n'>{int(r.n_stages[j])}</td>"
                         f"<td class='num' data-label='plates'>{grams(r.plate_mass_kg[j])}</td>"
                         f"<td class='num' data-label='total'>{wording.number(r.total_mass_kg[j], 4)} kg</td>"
                         f"<td class='num' data-label='margin, {what}'>{wording.db(r.margin_db[j])}, {judged}</td>")
            rows.append(f"<tr><td>{row['symbol']} {html.escape(row['name'])}<div class='note'>{consts}; "
                        f"{row['passes']} pass</div></td>{cells}</tr>")
        return ("<table class='search-rubbers'><tr><th>rubber</th><th></th><th class='num'>n</th><th class='num'>plates</th>"
                f"<th class='num'>total</th><th class='num'>margin, {what}</th></tr>{''.join(rows)}</table>")

    def panel(self) -> pn.Row:
        label = lambda t: pn.pane.HTML(f"<div style='font-weight:600;color:#1f3b73;margin-top:4px'>{t}</div>",  # noqa: E731
                                       margin=(4, 8, 0, 8))
        wd = self.widgets
        left = pn.Column(
            label("Rubber"), wd["rubber"], pn.Row(wd["stiffness"], wd["damping"]), wd["loss_factor"],
            label("Also search (materials with a published source)"), wd["materials"],
            label("Limits"), pn.Row(wd["max_stages"], wd["max_total_mass_kg"]), pn.Row(wd["plate_min_kg"], wd["plate_max_kg"]),
            pn.Row(wd["n_plate_masses"], wd["head_mass_kg"]),
            label("Requirement"), wd["requirement"], pn.Row(wd["attenuation_db"], wd["attenuation_hz"]),
            pn.Row(wd["criterion"], wd["target_pm"]), pn.Row(wd["head_f0_hz"], wd["head_q"]),
            label("Real rubber"), wd["robust"], pn.Row(wd["k_spread_pct"], wd["c_spread_pct"]),
            pn.Row(wd["spread_distribution"], wd["draws"]), wd["min_probability_pct"],
            self.run_button, self.progress, self.message.pane,
            width=320,
        )
        right = pn.Column(self.summary, self.load_best, self.plot_pane, sizing_mode="stretch_width")
        from stm_vis_app.layout import responsive_row  # (layout imports the views)

        # stacked up to 1200 px: beside the inputs, a 1024 px screen left the rubbers' table 370 px and cut its margins
        return responsive_row(left, right, css_classes=["tab-search"])

    def stop_work(self) -> None:
        """The page lost its connection (Page.connection_lost): cancel a running search now, so
        that its search slot and child process serve the other users; a page that reconnects
        finds it stopped, ready to run again."""
        if self._cancel is None or self.run_state != "running":
            return
        self._cancel.set()
        self.session.scheduler.call_soon(self._stopped)

    def _stopped(self) -> None:
        if self._closed or self.run_state != "running":
            return
        self.run_state = "stopped"
        self.run_button.disabled = False
        self.progress.visible = False
        self.message.show("The search stopped when this page lost its connection to the server; "
                          "press Run search to run it again.")
        self._render_summary()
        self.session.status.render()

    def close(self) -> None:
        self._closed = True
        if self._cancel is not None:
            self._cancel.set()
        close_all(self.bindings.values())
        self.inputs_part.param.unwatch(self._watcher)


def points_for_empty() -> dict:
    return dict(x=[], iso=[], gap=[], mass=[], n=[], plate=[], margin=[], status=[], color=[], rubber=[], marker=[], p_text=[])


def x_label_for(requirement) -> str:
    """The x-axis label before any search: what the chosen requirement will judge."""
    if isinstance(requirement, vc.GapNoiseRequirement):
        return "gap rms [pm]"
    return "isolation frequency [Hz]"


register_tab(Tab("search", "Design search", order=20, parts=(SearchInputs,), layout=lambda views, session: views["search"].panel()))
