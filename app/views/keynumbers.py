"""Key numbers, always in sight: first resonance, main peak, isolation frequency, head rule, mass.

Rendered as escaped HTML (every dynamic string goes through ``html.escape``). While a
preset is active, "The paper says" lists the case's claims with our value beside the
paper's (PaperCase.evaluate()).
"""

from __future__ import annotations

import html
import math

import panel as pn

from app import results

CSS = """
.kn { display: flex; flex-wrap: wrap; gap: 8px; font-family: system-ui, sans-serif; }
.kn-card { border: 1px solid #d0d7de; border-radius: 6px; padding: 4px 10px; min-width: 128px; background: #fff; }
.kn-label { font-size: 11px; color: #57606a; }
.kn-value { font-size: 17px; font-weight: 600; color: #1f3b73; white-space: nowrap; }
.kn-sub { font-size: 11px; color: #57606a; }
.kp { font-family: system-ui, sans-serif; font-size: 12px; }
.kp table { border-collapse: collapse; width: 100%; }
.kp th, .kp td { text-align: left; padding: 2px 6px; border-bottom: 1px solid #eaeef2; vertical-align: top; }
.kp .yes { color: #1a7f37; font-weight: 600; } .kp .no { color: #cf222e; font-weight: 600; }
.kp .note { color: #57606a; font-size: 11px; display: block; max-width: 640px; white-space: nowrap;
            overflow: hidden; text-overflow: ellipsis; }
.kp td { white-space: nowrap; }
"""


def fmt_hz(x: float) -> str:
    if not math.isfinite(x):
        return "—"
    if x >= 1000:
        return f"{x / 1000:.3g} kHz"
    return f"{x:.3g} Hz"


def key_values(state) -> dict:
    """The key numbers of the current design as display strings (and the raw KeyNumbers)."""
    k = results.key_numbers(state.stack, state.target_db)
    return {
        "raw": k,
        "first resonance": fmt_hz(k.first_resonance_hz),
        "main peak": fmt_hz(k.main_peak_hz),
        "main-peak gain": "—" if not math.isfinite(k.main_peak_db) else f"{k.main_peak_db:+.1f} dB",
        f"isolation at {state.target_db:g} dB": fmt_hz(k.isolation_hz),
        "head resonance needed (10×)": fmt_hz(k.head_resonance_hz),
        "total mass": f"{k.total_mass_kg:.4g} kg",
    }


def _tolerance(claim) -> str:
    """' (±15 %)' / ' (±5 Hz)': how closely the paper states the value, as used for 'agrees'."""
    parts = []
    if claim.tolerance_rel is not None:
        parts.append(f"±{100 * claim.tolerance_rel:g} %")
    if claim.tolerance_abs is not None:
        parts.append(f"±{claim.tolerance_abs:g} {claim.unit}".strip())
    return f" ({' or '.join(parts)})" if parts else ""


def _value(x, unit: str) -> str:
    if x is None:
        return "—"
    return f"{x:.4g} {unit}".strip()


class KeyNumbersView:
    def __init__(self, state):
        self.numbers = pn.pane.HTML("", css_classes=["key-numbers"], stylesheets=[CSS], sizing_mode="stretch_width", margin=(4, 8))
        self.paper = pn.pane.HTML("", css_classes=["key-paper"], stylesheets=[CSS], sizing_mode="stretch_width",
                                  visible=False, max_height=140, styles={"overflow-y": "auto"}, margin=(0, 8, 4, 8))
        self.drawn: dict | None = None

    def update(self, state) -> None:
        values = key_values(state)
        self.drawn = values
        s = state.stack
        design = f"n = {s.n}, " + (
            f"M = {s.masses[0]:g} kg, K = {s.stiffnesses[0]:g} N/m, C = {s.dampings[0]:g} N·s/m, η = {s.loss_factors[0]:g}"
            if s.is_uniform else "per-stage design"
        )
        cards = "".join(
            f'<div class="kn-card"><div class="kn-label">{html.escape(label)}</div>'
            f'<div class="kn-value">{html.escape(text)}</div></div>'
            for label, text in values.items() if label != "raw"
        )
        preset = "" if state.preset == "custom" else f" · preset {state.preset}"
        self.numbers.object = (
            f'<div class="kn">{cards}</div><div class="kn-sub">{html.escape(design + preset)}</div>'
        )
        case = state.active_case
        if case is None:
            self.paper.visible = False
            self.paper.object = ""
            return
        rows = []
        for r in results.evaluated_claims(case.id):
            c = r.claim
            tol = _tolerance(c)
            tip = html.escape(c.tolerance_reason or "", quote=True)
            mark = {True: f'<span class="yes" title="{tip}">agrees{tol}</span>',
                    False: f'<span class="no" title="{tip}">differs{tol}</span>', None: ""}[r.agrees]
            paper = "" if c.paper_value is None else _value(c.paper_value, c.unit)
            rows.append(
                f"<tr><td>{html.escape(c.quantity)}</td><td>{html.escape(paper)}</td>"
                f"<td>{html.escape(_value(r.ours, c.unit) if r.ours is not None else '')}</td><td>{mark}</td>"
                f'<td><span class="note" title="{html.escape(c.note or c.quote, quote=True)}">'
                f'{html.escape(c.note or c.quote)}</span></td></tr>'
            )
        self.paper.object = (
            f'<div class="kp"><b>The paper says</b> ({html.escape(case.figure)}: {html.escape(case.title)})'
            "<table><tr><th>quantity</th><th>paper</th><th>ours</th><th></th><th>note</th></tr>"
            + "".join(rows) + "</table></div>"
        )
        self.paper.visible = True
