"""Key numbers, always in sight: first resonance, main peak, isolation frequency, head rule, mass.

Rendered as escaped HTML (every dynamic string goes through ``html.escape``). While a
preset is active, "The paper says" lists the case's claims with our value beside the
paper's (PaperCase.evaluate()).
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import panel as pn

import vis_core as vc
from stm_vis_app import help as helptext
from stm_vis_app import results, wording
from stm_vis_app.safety import safe
from stm_vis_app.view_settings import FREQ_BOUNDS
from stm_vis_app.views.registry import View, register_view

CSS = """
.kn { display: flex; flex-wrap: wrap; gap: 8px; font-family: system-ui, sans-serif; }
.kn-card { border: 1px solid #d0d7de; border-radius: 6px; padding: 4px 10px; min-width: 128px; background: #fff; }
.kn-label { font-size: 11px; color: #57606a; }
.kn-value { font-size: 17px; font-weight: 600; color: #1f3b73; white-space: nowrap; }
.kn-sub { font-size: 11px; color: #57606a; }
.kn-off { font-size: 10.5px; color: #9a6700; }
.kn-head { line-height: 1.2; } .kn-info { color: #57606a; cursor: help; font-size: 11px; }
.kp { font-family: system-ui, sans-serif; font-size: 12px; }
.kp summary { cursor: pointer; padding: 2px 0; color: #24292f; }
.kp summary .count { color: #57606a; }
.kp .body { max-height: 45vh; overflow-y: auto; overflow-x: hidden; }
.kp table { border-collapse: collapse; width: 100%; table-layout: auto; }
.kp th, .kp td { text-align: left; padding: 2px 6px; vertical-align: top; overflow-wrap: anywhere; }
.kp th { color: #57606a; font-weight: 600; border-bottom: 1px solid #d0d7de; }
.kp td.num { white-space: nowrap; }
.kp tr.claim td { border-top: 1px solid #eaeef2; }
.kp tr.why td { color: #57606a; font-size: 11px; padding-bottom: 4px; }
.kp .yes { color: #1a7f37; font-weight: 600; } .kp .no { color: #cf222e; font-weight: 600; }
.kp .qual { color: #57606a; font-style: italic; }
@media (min-width: 1201px) {
  /* a desktop: a value in words ('unbounded (undamped)', 'not reached') is set smaller and takes
     the room its row has left, wrapping inside it if need be, instead of pushing "total mass"
     onto a second row (at 1400 px, C = 0: 253 px of card at 17 px, 226 px left in the row) */
  .kn-card:has(.kn-words) { flex: 1 1 0; max-width: max-content; }
  .kn-value.kn-words { font-size: 14px; white-space: normal; }
}
@media (max-width: 1200px) {  /* a laptop: the six numbers in one row */
  .kn { gap: 6px; flex-wrap: nowrap; }
  .kn-card { min-width: 0; flex: 1 1 0; padding: 3px 7px; }
  .kn-label { font-size: 10.5px; line-height: 1.2; }
  .kn-value { font-size: 15px; }
  /* a value in words ('unbounded (undamped)', 'not reached'): smaller, and wrapped in its card
     instead of cut ('unbounded (und' on a phone; '(undamped)' alone is 103 px at 15 px) */
  .kn-value.kn-words { font-size: 12px; white-space: normal; }
}
@media (max-width: 760px) {
  .kn { gap: 4px; flex-wrap: wrap; }
  .kn-card { min-width: 0; flex: 1 1 30%; padding: 2px 6px; }
  .kn-label { font-size: 10px; line-height: 1.2; }
  .kn-value { font-size: 14px; }
}
"""


#: A small circled "i" (the ⓘ character is missing from common fonts).
INFO_SVG = ('<svg width="11" height="11" viewBox="0 0 16 16" aria-hidden="true" style="vertical-align:-1px">'
            '<circle cx="8" cy="8" r="7" fill="none" stroke="currentColor" stroke-width="1.5"/>'
            '<rect x="7.2" y="6.8" width="1.6" height="5.2" fill="currentColor"/>'
            '<circle cx="8" cy="4.4" r="1" fill="currentColor"/></svg>')


def plain(x: float) -> str:
    """A design value as typed (81200, 0.026), ×10ⁿ for what ``:g`` would write with 'e'."""
    return wording.plain(float(x))


def fmt_hz(x: float) -> str:
    return wording.hz(x)


def key_values(keys, target_db: float) -> dict:
    """The key numbers as display strings (and the raw KeyNumbers under "raw"): words, not
    symbols, for the undamped peak, a target never reached and a design without a peak."""
    k = keys
    return {
        "raw": k,
        "first resonance": fmt_hz(k.first_resonance_hz),
        "main peak": wording.main_peak_frequency(k.main_peak_hz),
        "main-peak gain": wording.main_peak_gain(k.main_peak_db, k.main_peak_hz),
        f"isolation at {wording.target_label(target_db)}": wording.isolation(k.isolation_hz),
        "head resonance needed (10×)": wording.head_rule(k.head_resonance_hz),
        "total mass": f"{wording.number(k.total_mass_kg, 4)} kg",
    }


def off_plot_notes(keys, target_db: float, freq_range) -> dict:
    """{card label: where its point lies} for the key numbers that refer to a point off the plot."""
    notes = {
        "first resonance": wording.off_plot(keys.first_resonance_hz, freq_range),
        "main peak": wording.off_plot(keys.main_peak_hz, freq_range),
        f"isolation at {wording.target_label(target_db)}": wording.off_plot(keys.isolation_hz, freq_range),
    }
    return {k: v for k, v in notes.items() if v}


def _tolerance(claim) -> str:
    """' (±15 %)' / ' (±5 Hz)': how closely the paper states the value, as used for 'agrees'."""
    parts = []
    if claim.tolerance_rel is not None:
        parts.append(f"±{wording.number(100 * claim.tolerance_rel, 6)} %")
    if claim.tolerance_abs is not None:
        parts.append(f"±{wording.number(claim.tolerance_abs, 6)} {claim.unit}".strip())
    return f" ({' or '.join(parts)})" if parts else ""


def _value(x, unit: str) -> str:
    if x is None:
        return "—"
    return f"{wording.number(x, 4)} {unit}".strip()  # '−86.25 dB': a real minus sign, no 'e+04'


@dataclass(frozen=True)
class KeyInputs:
    stack: vc.Stack
    target_db: float
    preset: str
    freq_range: tuple = (1.0, 1e4)


def value_class(text: str) -> str:
    """The key card value's classes: a value in words (no digit: 'unbounded (undamped)') may wrap."""
    return "kn-value" if any(ch.isdigit() for ch in text) else "kn-value kn-words"


@register_view
class KeyNumbersView(View):
    """The key strip: first resonance, main peak, isolation frequency, head rule, mass; and, while a
    preset is active, "the paper says" with our value beside the paper's (PaperCase.evaluate())."""

    name = "keys"
    tab = None
    #: With the Bode view, in its message: the numbers always describe the curves on screen
    #: (one stage later, a change showed new curves beside the previous design's numbers).
    stage = 0
    order = 10
    reads = ("design.stack", "design.preset", "view.target_db", "view.freq_range")

    @staticmethod
    def inputs(s):
        return KeyInputs(s.design.stack, s.view.target_db, s.design.preset, tuple(s.view.freq_range))

    @staticmethod
    def compute(inp: KeyInputs):
        keys = results.key_numbers(inp.stack, inp.target_db)
        claims = results.evaluated_claims(inp.preset) if inp.preset != "custom" else ()
        return inp, keys, claims

    def __init__(self, session):
        super().__init__(session)
        self.numbers = pn.pane.HTML("", css_classes=["key-numbers"], stylesheets=[CSS], sizing_mode="stretch_width", margin=(4, 8))
        self.paper = pn.pane.HTML("", css_classes=["key-paper"], stylesheets=[CSS], sizing_mode="stretch_width",
                                  visible=False, margin=(0, 8, 4, 8))
        # Shown when a key number lies off the plot: extends the frequency range to show it.
        self.extend = pn.widgets.Button(label="Extend the plot to show it", css_classes=["btn-extend-range"],
                                        visible=False, color="light", margin=(0, 8, 4, 8), width=260)
        # The callback holds the view settings and a holder, not this view: a bound method would keep
        # the closed session alive (holoviz/panel#8580).
        self._extend_to: list = [None]
        view, holder = self.state.view, self._extend_to
        self.extend.on_click(safe(view, lambda _e: holder[0] is not None and view.submit(freq_range=holder[0]),
                                  "extending the frequency range"))
        self.drawn: dict | None = None
        self._paper_for = None

    def draw(self, result) -> None:
        inp, keys, claims = result
        values = key_values(keys, inp.target_db)
        self.drawn = values
        s = inp.stack
        design = f"n = {s.n}, " + (
            f"M = {plain(s.masses[0])} kg, K = {plain(s.stiffnesses[0])} N/m, C = {plain(s.dampings[0])} N·s/m, "
            f"η = {plain(s.loss_factors[0])}"
            if s.is_uniform else "per-stage design"
        )
        off = off_plot_notes(keys, inp.target_db, inp.freq_range)
        cards = "".join(
            f'<div class="kn-card" title="{html.escape(helptext.key_help(label), quote=True)}">'
            f'<div class="kn-head"><span class="kn-label">{html.escape(label)}</span> <span class="kn-info" tabindex="0" '
            f'role="img" aria-label="{html.escape(helptext.key_help(label), quote=True)}">{INFO_SVG}</span></div>'
            f'<div class="{value_class(text)}">{html.escape(text)}</div>'
            + (f'<div class="kn-off">{html.escape(off[label])}</div>' if label in off else "") + "</div>"
            for label, text in values.items() if label != "raw"
        )
        lo, hi = wording.extended_range(inp.freq_range, keys.first_resonance_hz, keys.main_peak_hz, keys.isolation_hz)
        target = (max(lo, FREQ_BOUNDS[0]), min(hi, FREQ_BOUNDS[1]))
        self._extend_to[0] = target if off else None
        if off:
            self.extend.label = f"Show {wording.hz(target[0])} to {wording.hz(target[1])} on the plots"
        if self.extend.visible != bool(off):
            self.extend.visible = bool(off)
        preset = "" if inp.preset == "custom" else f" · preset {inp.preset}"
        self.numbers.object = f'<div class="kn">{cards}</div><div class="kn-sub">{html.escape(design + preset)}</div>'
        note = "This design has no resonance peak above 0 dB (heavily damped)." if not math.isfinite(keys.main_peak_hz) else ""
        self.session.messages.show_info(note)
        if inp.preset == "custom":
            if self.paper.visible:
                self.paper.param.update(visible=False, object="")
            self._paper_for = None
            return
        if self._paper_for == inp.preset:
            return  # the claims are the paper case's: unchanged
        self._paper_for = inp.preset
        self.paper.param.update(visible=True, object=paper_strip_html(vc.PAPER_CASES[inp.preset], claims))


def paper_strip_html(case, claims) -> str:
    """"The paper says" for a paper case: one summary line; opened, every claim with the paper's
    value and ours (or, for a qualitative claim, the paper's words and our reading of them), our
    verdict, and below it the paper's quote and our note, wrapped (no word is cut)."""
    esc = html.escape
    rows = []
    agree = sum(r.agrees is True for r in claims)
    differ = sum(r.agrees is False for r in claims)
    qualitative = sum(r.agrees is None for r in claims)
    for r in claims:
        c = r.claim
        tol = _tolerance(c)
        tip = esc(c.tolerance_reason or "", quote=True)
        if r.agrees is None:  # a statement, not a number: the paper's words beside our reading
            paper = '<span class="qual">in words (quote below)</span>'
            ours = '<span class="qual">see our note below</span>'
            mark = '<span class="qual">qualitative</span>'
        else:
            paper = esc(_value(c.paper_value, c.unit))
            ours = esc(_value(r.ours, c.unit) if r.ours is not None else "not computed")
            mark = (f'<span class="yes" title="{tip}">agrees{esc(tol)}</span>' if r.agrees
                    else f'<span class="no" title="{tip}">differs{esc(tol)}</span>')
        why = f"“{esc(c.quote)}”" + (f" — {esc(c.note)}" if c.note else "")
        rows.append(f'<tr class="claim"><td>{esc(c.quantity)}</td><td class="num">{paper}</td><td class="num">{ours}</td>'
                    f'<td>{mark}</td></tr><tr class="why"><td colspan="4">{why}</td></tr>')
    counts = [f"{agree} agree" if agree else "", f"{differ} differ (our notes say why)" if differ else "",
              f"{qualitative} in words" if qualitative else ""]
    summary = (f"<b>The paper says</b> ({esc(case.figure)}: {esc(case.title)}) "
               f"<span class='count'>· {len(claims)} claim{'s' if len(claims) != 1 else ''}: "
               f"{esc(', '.join(x for x in counts if x))} · click for values, quotes and notes</span>")
    return (f'<details class="kp"><summary>{summary}</summary><div class="body"><table>'
            "<tr><th>quantity</th><th>paper</th><th>ours</th><th>verdict</th></tr>"
            + "".join(rows) + "</table></div></details>")
