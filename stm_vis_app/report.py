"""A report of the whole design: one self-contained HTML file that opens offline.

What it holds: the key numbers, the Bode curves, the designs side by side (current and pinned),
the noise budget's verdict and spectra, the paper's claims beside ours, the modes, the surface
map and the peak trend, every input of every tab, the design file itself (loadable back), the
stm-vis version and the date. The plots are Bokeh figures with BokehJS inlined
(``bokeh.resources.Resources(mode="inline")``: the file references nothing on the network), so
they stay interactive (hover, zoom) on a machine without internet; the text is plain HTML, so it
reads and prints without JavaScript too.

Every number comes from the same pure functions the page draws with (the views' ``inputs`` and
``compute``, stm_vis_app/results.py), in full precision; every string a user typed (pin labels,
file names) is HTML-escaped. The file is bounded: about 1.3 MB of BokehJS, the curves and the
surface as float32, and the design file (uploaded measurement files included) only while it is
at most :data:`MAX_EMBEDDED_DESIGN_BYTES`.

Entry points: :func:`report_html` (a state to a string), :func:`report_from_design_file`, the
page's "Report (HTML)" download (stm_vis_app/views/export.py) and ``stm-vis report design.json
-o report.html`` (:func:`cmd_report`, the ``stm-vis`` command line's ``report``:
stm_vis_app/cli.py).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import html
import json
import sys
from pathlib import Path

import numpy as np
from bokeh.embed import components
from bokeh.models import ColorBar, ColumnDataSource, HoverTool, LinearColorMapper, Range1d, Span
from bokeh.palettes import Viridis256
from bokeh.plotting import figure
from bokeh.resources import Resources

import vis_core as vc
from stm_vis_app import persistence, results, wording
from stm_vis_app.instrument_inputs import item_title
from stm_vis_app.session_state import Reads, SessionState
from stm_vis_app.views import registry
from stm_vis_app.views.bode import BodeView, _style, bode_inputs, curves_of
from stm_vis_app.views.budget import BudgetView, budget_inputs, cards_html, compute_budget, fmt_hz, gap_passes, verdict_cards
from stm_vis_app.views.compare import CSS as COMPARE_CSS
from stm_vis_app.views.compare import CompareView, compare_html, compare_inputs, compare_table
from stm_vis_app.views.keys import CSS as KEYS_CSS
from stm_vis_app.views.keys import KeyNumbersView, key_values, paper_strip_html
from stm_vis_app.views.modes import CSS as MODES_CSS
from stm_vis_app.views.modes import compute_modes, modes_table_html
from stm_vis_app.views.peaks import PeaksView, trend_inputs, trend_of
from stm_vis_app.views.surface_map import MapView, color_limits, edges, surface_inputs

#: The design file is embedded while it is at most this big [bytes] (uploaded files can make it
#: ~3 MB; the report then says how to get it instead).
MAX_EMBEDDED_DESIGN_BYTES = 256 * 1024
#: Text of one input value in the inputs table [characters] (lists of 30 stages fit).
MAX_VALUE_CHARS = 400
#: Parts whose fields are listed under these headings, in this order (others follow by key).
PART_TITLES = {"design": "Stack design", "view": "Plots and target", "pins": "Pinned designs",
               "floor": "Floor to tip: noise budget", "search": "Design search", "rubber": "Rubber from measurements",
               "instrument": "Instrument", "sag": "Static sag", "measured": "Measured transmissibility"}
PLOT_COLORS = {"floor": "#8c6d31", "top": "#1f3b73", "gap": "#c2185b", "target": "#c62828"}

PAGE_CSS = """
body { font-family: system-ui, -apple-system, 'Segoe UI', Roboto, Arial, sans-serif; color: #24292f; margin: 0; }
header { background: #1f3b73; color: #fff; padding: 12px 24px; }
header h1 { font-size: 20px; margin: 0 0 4px 0; } header p { margin: 0; font-size: 13px; color: #e6ecf5; }
main { max-width: 1200px; margin: 0 auto; padding: 8px 24px 32px 24px; }
h2 { font-size: 16px; color: #1f3b73; border-bottom: 1px solid #d0d7de; padding-bottom: 3px; margin: 22px 0 8px 0; }
h3 { font-size: 14px; margin: 12px 0 4px 0; }
.note { color: #57606a; font-size: 12px; }
.plot { margin: 6px 0; }
table.inputs { border-collapse: collapse; font-size: 12px; width: 100%; }
table.inputs th, table.inputs td { text-align: left; padding: 2px 8px; border-bottom: 1px solid #eaeef2; vertical-align: top; }
table.inputs th { color: #57606a; font-weight: 600; width: 16em; } table.inputs td { overflow-wrap: anywhere; }
.verdict { display: flex; gap: 12px; flex-wrap: wrap; align-items: stretch; }
.verdict .big { border-radius: 8px; padding: 6px 16px; font-size: 20px; font-weight: 700; color: #fff; display: flex;
                align-items: center; }
.verdict .pass { background: #1a7f37; } .verdict .fail { background: #cf222e; }
.verdict .card { border: 1px solid #d0d7de; border-radius: 6px; padding: 4px 10px; }
.verdict .lbl { font-size: 11px; color: #57606a; } .verdict .val { font-size: 16px; font-weight: 600; color: #1f3b73; }
details.kp { margin: 4px 0; }
pre.design { font-size: 11px; background: #f6f8fa; border: 1px solid #d0d7de; padding: 6px; max-height: 300px; overflow: auto; }
@media print { .plot { break-inside: avoid; } }
"""


def _reads(state, view_cls) -> Reads:
    return Reads(state.snapshot(), view_cls.reads)


def esc(x) -> str:
    return html.escape(str(x), quote=True)


def version() -> str:
    return vc.__version__


# ----------------------------------------------------------------------------------------------
# Plots (plain Bokeh: nothing Panel-specific, so BokehJS alone draws them)
# ----------------------------------------------------------------------------------------------

def _figure(**kw):
    fig = figure(sizing_mode="stretch_width", tools="pan,wheel_zoom,box_zoom,reset,save", toolbar_location="right",
                 min_border_left=70, **kw)
    fig.toolbar.logo = None
    return fig


def bode_figures(state, target_db: float) -> tuple:
    """Magnitude and phase of every curve the Bode view shows (top stage first)."""
    curves = curves_of(bode_inputs(_reads(state, BodeView)))
    f = curves[0].freq_hz
    x_range = Range1d(float(f[0]), float(f[-1]))
    mag = _figure(x_axis_type="log", x_range=x_range, height=340, y_axis_label="|T| [dB]",
                  title="Bode magnitude (Eq. 7): top stage of the design")
    phase = _figure(x_axis_type="log", x_range=x_range, height=220, y_axis_label="phase [deg]",
                    x_axis_label="frequency [Hz]", title="Phase")
    counts: dict[str, int] = {}
    # one source for every curve (they share the frequency grid): the file carries f once
    data = {"f": f.astype(np.float32)}
    for j, c in enumerate(curves):
        data[f"db{j}"], data[f"deg{j}"] = c.magnitude_db.astype(np.float32), c.phase_deg.astype(np.float32)
    src = ColumnDataSource(data)
    for j, c in enumerate(curves):
        i = counts.get(c.role, 0)
        counts[c.role] = i + 1
        style = _style(c, i)
        r = mag.line("f", f"db{j}", source=src, legend_label=c.label, **style)
        mag.add_tools(HoverTool(renderers=[r], mode="vline",
                                tooltips=[("curve", c.label), ("f", "@f{0,0.[00]} Hz"), ("dB", f"@db{j}{{0.0}}")]))
        phase.line("f", f"deg{j}", source=src, **style)
    finite = np.concatenate([c.magnitude_db[np.isfinite(c.magnitude_db)] for c in curves])
    lo = max(float(finite.min()) if finite.size else target_db, target_db - 60)
    hi = float(finite.max()) if finite.size else 10.0
    mag.y_range = Range1d(min(lo, target_db - 10), hi + 10)
    mag.add_layout(Span(location=target_db, dimension="width", line_color=PLOT_COLORS["target"], line_dash="dashed"))
    mag.legend.location = "bottom_left"
    mag.legend.label_text_font_size = "9pt"
    mag.legend.background_fill_alpha = 0.85
    return mag, phase


def map_figure(state):
    """The surface of Fig. 4 as a map: top-stage dB over f and K, with the main-peak ridge."""
    si = surface_inputs(_reads(state, MapView))
    db = results.surface(si.stack, si.k, si.f)
    ridge = results.ridge(si.stack, si.k)
    k = results.logspace(si.k)
    zmin, zmax = color_limits(db)
    flo, fhi = edges(si.f)
    klo, khi = edges(si.k)
    mapper = LinearColorMapper(palette=Viridis256, low=zmin, high=zmax, nan_color=(0, 0, 0, 0))
    fig = _figure(x_axis_type="log", y_axis_type="log", height=420, x_range=Range1d(flo, fhi), y_range=Range1d(klo, khi),
                  x_axis_label="frequency [Hz]", y_axis_label="K [N/m]", title="Top stage dB over f and K (Fig. 4)")
    img = fig.image(image=[np.clip(db, zmin, None).astype(np.float32)], x=flo, y=klo, dw=fhi - flo, dh=khi - klo,
                    color_mapper=mapper)
    fig.add_tools(HoverTool(renderers=[img], tooltips=[("f", "$x{0,0.[00]} Hz"), ("K", "$y{0,0.[0]} N/m"),
                                                       ("dB", "@image{0.0}")]))
    ok = np.isfinite(ridge)
    fig.line(ridge[ok].astype(np.float32), k[ok].astype(np.float32), line_color="white", line_width=2, legend_label="main peak")
    fig.legend.location = "bottom_right"
    fig.legend.background_fill_alpha = 0.5
    fig.add_layout(ColorBar(color_mapper=mapper, title="dB", width=10), "right")
    return fig


def trend_figure(state):
    """Main-peak frequency against K for the peak trend's C values (Fig. 5)."""
    t = trend_of(trend_inputs(_reads(state, PeaksView)))
    fig = _figure(x_axis_type="log", y_axis_type="log", height=320, x_axis_label="K [N/m]",
                  y_axis_label="main-peak frequency [Hz]", title="Peak trend (Fig. 5): main peak against K")
    colors = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
    for i, c in enumerate(t.dampings):
        y = np.asarray(t.peak_frequencies_hz[i], dtype=float)
        ok = np.isfinite(y)
        if ok.any():
            fig.line(np.asarray(t.stiffness)[ok], y[ok], line_color=colors[i % len(colors)], line_width=2,
                     legend_label=f"C = {wording.number(c, 6)} N·s/m")
            fig.scatter(np.asarray(t.stiffness)[ok], y[ok], color=colors[i % len(colors)], size=5)
    if fig.legend:
        fig.legend.location = "top_left"
        fig.legend.label_text_font_size = "9pt"
    return fig


def budget_figures(b, target_pm: float) -> tuple:
    """Displacement spectra (floor, stack top, gap) and the cumulative gap rms."""
    f = np.asarray(b.freq_hz, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        cols = {k: np.sqrt(np.asarray(getattr(b, f"{k}_psd"), dtype=float)) for k in ("floor", "top", "gap")}
    x_range = Range1d(float(f[0]), float(f[-1]))
    spectra = _figure(x_axis_type="log", y_axis_type="log", x_range=x_range, height=320,
                      y_axis_label="displacement ASD [m/√Hz]", title="Displacement spectra: floor → stack top → gap")
    for key, label in (("floor", "floor"), ("top", "stack top (|T|·floor)"), ("gap", "gap (|H|·|T|·floor)")):
        y = cols[key]
        ok = np.isfinite(y) & (y > 0)
        spectra.line(f[ok].astype(np.float32), y[ok].astype(np.float32), line_color=PLOT_COLORS[key], line_width=2.2,
                     legend_label=label)
    spectra.legend.location = "bottom_left"
    spectra.legend.label_text_font_size = "9pt"
    f_cum, cum = f, np.asarray(b.cumulative_gap_rms, dtype=float) * 1e12
    cumulative = _figure(x_axis_type="log", y_axis_type="log", x_range=x_range, height=240, x_axis_label="frequency [Hz]",
                         y_axis_label="gap rms up to f [pm]", title="Cumulative rms gap noise (from the lowest frequency up)")
    ok = np.isfinite(cum) & (cum > 0)
    cumulative.line(f_cum[ok].astype(np.float32), cum[ok].astype(np.float32), line_color=PLOT_COLORS["gap"], line_width=2.6, legend_label="gap rms")
    cumulative.add_layout(Span(location=target_pm, dimension="width", line_color=PLOT_COLORS["target"], line_dash="dashed"))
    cumulative.legend.location = "top_left"
    if ok.any():
        cumulative.y_range = Range1d(min(float(cum[ok].min()), target_pm / 3), max(float(cum[ok].max()), target_pm * 3))
    return spectra, cumulative


# ----------------------------------------------------------------------------------------------
# Text sections (escaped HTML)
# ----------------------------------------------------------------------------------------------

def key_numbers_html(state) -> str:
    s = _reads(state, KeyNumbersView)
    keys = results.key_numbers(s.design.stack, s.view.target_db)
    values = key_values(keys, s.view.target_db)
    cards = "".join(f'<div class="kn-card"><div class="kn-label">{esc(label)}</div><div class="kn-value">{esc(text)}</div></div>'
                    for label, text in values.items() if label != "raw")
    return f'<div class="kn">{cards}</div>'


def design_sentence(stack: vc.Stack) -> str:
    if stack.is_uniform:
        return (f"n = {stack.n} stages, M = {wording.number(stack.masses[0], 6)} kg, K = {wording.number(stack.stiffnesses[0], 6)} N/m, "
                f"C = {wording.number(stack.dampings[0], 6)} N·s/m, η = {wording.number(stack.loss_factors[0], 6)}")
    return (f"n = {stack.n} stages (per stage): M = {', '.join(f'{wording.number(m, 6)}' for m in stack.masses)} kg; "
            f"K = {', '.join(f'{wording.number(k, 6)}' for k in stack.stiffnesses)} N/m; "
            f"C = {', '.join(f'{wording.number(c, 6)}' for c in stack.dampings)} N·s/m; η = {', '.join(f'{wording.number(e, 6)}' for e in stack.loss_factors)}")


def paper_html(state) -> str:
    """The active preset's claims (opened), or, for a custom design, every paper case (closed)."""
    preset = state.design.preset
    if preset != "custom":
        strip = paper_strip_html(vc.PAPER_CASES[preset], results.evaluated_claims(preset))
        return strip.replace('<details class="kp">', '<details class="kp" open>', 1)
    parts = ['<p class="note">The design is custom (no paper case is active). The paper\'s cases, each with our value '
             "beside the paper's:</p>"]
    for cid in vc.PAPER_CASES:
        parts.append(paper_strip_html(vc.PAPER_CASES[cid], results.evaluated_claims(cid)))
    return "".join(parts)


def budget_html(r) -> str:
    b, inp = r.budget, r.inputs
    ok = gap_passes(r)
    card_html = cards_html(verdict_cards(r))
    note = f'<p class="note">⚠ {esc(r.note)}</p>' if r.note else ""
    return (f'<div class="verdict" data-passes="{str(ok).lower()}"><div class="big {"pass" if ok else "fail"}">'
            f'{"PASSES" if ok else "FAILS"}</div>{card_html}</div>'
            f'<p class="note">Floor: {esc(inp.floor.label)}; head f0 = {esc(fmt_hz(inp.head_f0_hz))}, Q = {wording.number(inp.head_q, 6)}. '
            f"The gap is the tip–sample distance: floor motion through the stack (|T|) and the head (|H|).</p>{note}")


def _value_text(value) -> str:
    if value is None or value == "" or value == [] or value == ():
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.10g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(_value_text(v) for v in value) if all(not isinstance(v, dict) for v in value) else \
            f"{len(value)} item(s)"
    return str(value)


def _chain_items_text(part) -> str:
    """The chain the instrument tab uses, item by item as its list shows them ('' is the paper's stack)."""
    items = json.loads(part.chain_text()).get("items", [])
    return "; ".join(item_title(i, item) for i, item in enumerate(items))


#: Inputs whose stored value is a code a reader cannot read (an index, −1 for "none", a JSON text):
#: (part, field) -> the words the report writes instead.
_FIELD_WORDS = {
    ("instrument", "chain_json"): lambda part: _chain_items_text(part),
    ("instrument", "scan_position"): lambda part: "none (no search run)" if part.scan_position < 0
    else f"item {part.scan_position + 1}",
    ("measured", "stage"): lambda part: "the top stage" if part.stage < 0 else f"stage {part.stage}",
}


def inputs_html(state) -> str:
    """Every field of every part (the tab's own name for it, its unit, its value)."""
    from stm_vis_app.coerce import clip_text

    order = list(PART_TITLES) + [k for k in state.parts if k not in PART_TITLES]
    out = []
    for key in order:
        part = state.parts.get(key)
        if part is None or key == "page":
            continue
        rows = []
        for name, field in type(part).FIELDS.items():
            value = getattr(part, name)
            if key == "pins":
                text = "; ".join(f"{p['label']}: {design_sentence(vc.Stack.from_dict(p['stack']))}" for p in value) or "none"
            elif (key, name) in _FIELD_WORDS:
                text = _FIELD_WORDS[key, name](part)
            else:
                text = _value_text(value)
            unit = f" {field.unit}" if field.unit and text not in ("—", "") else ""
            rows.append(f'<tr><th scope="row">{esc(field.label)}</th><td>{esc(clip_text(text + unit, MAX_VALUE_CHARS))}</td></tr>')
        files = [n for n in ("file_name", "force_file_name", "ring_file_name") if getattr(part, n, "")]
        for n in files:
            rows.append(f'<tr><th scope="row">uploaded file</th><td>{esc(clip_text(getattr(part, n), 120))}</td></tr>')
        out.append(f'<h3>{esc(PART_TITLES.get(key, key))}</h3><table class="inputs">{"".join(rows)}</table>')
    return "".join(out)


def design_file_html(state) -> str:
    text = persistence.to_json(state)
    size = len(text.encode("utf-8"))
    if size > MAX_EMBEDDED_DESIGN_BYTES:
        size_text, limit = wording.size_and_limit(size, MAX_EMBEDDED_DESIGN_BYTES)
        return (f'<p class="note">The design file is {size_text} (uploaded measurement files included), more than the '
                f"{limit} a report embeds: save it with the page's “Design (JSON)” download.</p>")
    return ('<details><summary>The design file (JSON): save it as a .json file and load it back with the page\'s '
            f'“Load a design” or <code>stm-vis report</code></summary><pre class="design">{esc(text)}</pre></details>')


# ----------------------------------------------------------------------------------------------
# The whole file
# ----------------------------------------------------------------------------------------------

def report_html(state: SessionState, *, now: _dt.datetime | None = None) -> str:
    """The report of ``state``'s design as one self-contained HTML document (a string)."""
    now = now or _dt.datetime.now(_dt.UTC)
    stack = state.design.stack
    target_db = state.view.target_db
    bode_mag, bode_phase = bode_figures(state, target_db)
    budget = compute_budget(budget_inputs(_reads(state, BudgetView)))
    spectra, cumulative = budget_figures(budget.budget, budget.inputs.target_pm)
    plots = {"bode_mag": bode_mag, "bode_phase": bode_phase, "map": map_figure(state), "trend": trend_figure(state),
             "spectra": spectra, "cumulative": cumulative}
    script, divs = components(plots)
    columns, rows = compare_table(compare_inputs(_reads(state, CompareView)))
    modes = modes_table_html(compute_modes(stack))
    # BokehJS itself, inlined; not ``render_js()``, which adds the script files of every extension
    # model loaded in this process (Panel's, with paths relative to a server).
    bokeh_js = "".join(f"<script>{raw}</script>" for raw in Resources(mode="inline", components=["bokeh"]).js_raw)
    stamp = now.strftime("%Y-%m-%d %H:%M UTC")
    preset = "" if state.design.preset == "custom" else f" · paper case {state.design.preset}"

    def plot(name: str, label: str) -> str:
        return f'<div class="plot" role="img" aria-label="{esc(label)}">{divs[name]}</div>'

    body = f"""
<header><h1>stm-vis report: {esc(design_sentence(stack) if stack.is_uniform else f"{stack.n}-stage per-stage design")}</h1>
<p>Made with stm-vis {esc(version())} on {esc(stamp)}{esc(preset)} · model of Oliva et al., Rev. Sci. Instrum. 63, 3326
(1992), Eqs. 4–7</p></header>
<main>
<h2 id="keys">Key numbers</h2>
<p class="note">Design: {esc(design_sentence(stack))}. Target {esc(wording.target_label(target_db))}.</p>
{key_numbers_html(state)}
<h2 id="bode">Bode view</h2>
{plot("bode_mag", "Bode magnitude of the top stage in dB against frequency")}
{plot("bode_phase", "Phase of the top stage in degrees against frequency")}
<h2 id="compare">Designs side by side</h2>
{compare_html(columns, rows)}
<h2 id="budget">Noise budget: floor to tip</h2>
{budget_html(budget)}
{plot("spectra", "Displacement spectra of the floor, the stack top and the tip–sample gap")}
{plot("cumulative", "Cumulative rms gap noise against frequency, with the target")}
<h2 id="paper">The paper says</h2>
{paper_html(state)}
<h2 id="modes">Modes</h2>
{modes}
<h2 id="surface">Surface and peak trend</h2>
{plot("map", "Top-stage dB over frequency and stiffness K")}
{plot("trend", "Main-peak frequency against stiffness K for several dampings C")}
<h2 id="inputs">Every input</h2>
{inputs_html(state)}
{design_file_html(state)}
<p class="note">stm-vis {esc(version())} · {esc(stamp)}</p>
</main>"""
    css = "\n".join([PAGE_CSS, KEYS_CSS, COMPARE_CSS, MODES_CSS])
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>stm-vis report · {esc(stamp)}</title>\n<style>{css}</style>\n{bokeh_js}\n{script}\n"
            f"</head>\n<body>{body}\n</body>\n</html>\n")


def report_from_design_file(text: str | bytes, *, now: _dt.datetime | None = None) -> str:
    """The report of a design file saved by the page (``stm-vis-design.json``); ValueError if refused."""
    registry.discover()
    state = SessionState()
    if not persistence.load_json(state, text, source="the design file"):
        raise ValueError(state.design.error or "the design file was refused")
    return report_html(state, now=now)


# ----------------------------------------------------------------------------------------------
# Command line: stm-vis report design.json -o report.html
# ----------------------------------------------------------------------------------------------

def cmd_report(args: argparse.Namespace) -> int:
    from stm_vis_app import limits

    path = Path(args.design)
    try:
        size = path.stat().st_size
        if size > 3 * limits.MAX_UPLOAD_BYTES:
            size_text, limit = wording.size_and_limit(size, 3 * limits.MAX_UPLOAD_BYTES)
            print(f"stm-vis: error: {path} is {size_text}; design files up to {limit} are accepted", file=sys.stderr)
            return 2
        text = path.read_bytes()
    except OSError as exc:
        print(f"stm-vis: error: cannot read the design file {path}: {exc.strerror}", file=sys.stderr)
        return 2
    try:
        page = report_from_design_file(text)
    except ValueError as exc:
        print(f"stm-vis: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.output)
    out.write_text(page, encoding="utf-8")
    print(f"wrote {out} ({len(page.encode('utf-8'))} bytes)", file=sys.stderr)
    return 0
