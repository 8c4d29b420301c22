"""Every number the page writes in words reads as a person writes it, on every tab: a real minus
sign (U+2212), not Python's hyphen, and no e-notation ('8.12e+04'). The check reads what a
person sees, the text of every HTML pane (data-* and style attributes left out: they are for
scripts and tests) and every Bokeh legend entry, label, title and axis title, after the page has
built every tab, for the default design, paper presets and odd cases (C = 0, an extreme target,
a pick on the map, the measured tab's histogram of each metric). Column names of files
('force_N') and Bokeh's own tick numbers are not text the page writes."""

from __future__ import annotations

import html
import re
from pathlib import Path

import panel as pn
import pytest
from bokeh.models import Axis, Label, LegendItem, Title

from stm_vis_app.page import Page

NOISE_FILE = Path(__file__).resolve().parents[2] / "examples" / "measured_gap_noise.csv"
TABS = ("design", "budget", "search", "rubber", "damping", "instrument", "measured")
#: A hyphen right before a digit, not inside a word, a number, a path, a key or '10^-12' (a
#: quotation of the paper's text); or Python's exponent form.
BAD = re.compile(r"(?<![\w.\-/=#:^])-\d|\d[eE][+-]?\d")
ATTRIBUTES = re.compile(r"""\s(data-[\w-]+|style|class|href|title|aria-[\w-]+|id)=('[^']*'|"[^"]*")""")


def shown_text(page: Page) -> list[str]:
    texts = []
    for pane in page.root.select(pn.pane.HTML) + page.root.select(pn.pane.Markdown):
        body = re.sub(r"<style.*?</style>|<script.*?</script>", " ", str(pane.object or ""), flags=re.S)
        texts.append(html.unescape(re.sub(r"<[^>]*>", " ", ATTRIBUTES.sub(" ", body))))
    for bokeh in page.root.select(pn.pane.Bokeh):
        model = bokeh.object
        if model is None:
            continue
        for item in model.select({"type": LegendItem}):
            label = item.label
            texts.append(str(label.get("value") if isinstance(label, dict) else getattr(label, "value", label)))
        texts += [str(x.text) for x in model.select({"type": Label})]
        texts += [str(x.text) for x in model.select({"type": Title})]
        texts += [x.axis_label for x in model.select({"type": Axis}) if isinstance(x.axis_label, str)]
    for select in page.root.select(pn.widgets.Select):  # a choice's label is page text too
        texts += [str(o) for o in (select.options if isinstance(select.options, list) else select.options.keys())]
    return texts


#: Searches (small: 10 plate masses, up to 6 stages) whose tables and sentences are checked too.
SEARCH = "s_np=10&s_n=6&s_mat=viton_ligo_hysteretic"


@pytest.mark.parametrize("query", ["", "preset=fig2", "preset=fig5", "preset=fig6", "C=0", "C=0&eta=0&n=1",
                                   "tab=budget&gap=0.0001", "gap=10000000", "target=-200&f=0.1,100000", "n=2&f=1,100000",
                                   "mc_metric=peak&C=0", "mc_metric=gap&gap=0.0001", "mc_metric=gap&target=-200",
                                   SEARCH, f"{SEARCH}&s_req=gap%20noise&s_gap=5", f"{SEARCH}&s_req=gap%20noise&s_gap=0.0001",
                                   f"{SEARCH}&s_rob=true&s_draws=50", f"{SEARCH}&s_rob=true&s_draws=50&s_req=gap%20noise&s_gap=5"])
def test_no_hyphen_minus_or_e_notation_on_any_tab(query):
    page = Page(query=query or None)
    try:
        page.after_first_paint()
        for tab in TABS:
            page.open_tab(tab)
        if query.startswith(SEARCH):
            assert page.views["search"].run()
        texts = shown_text(page)
        assert len(texts) > 100  # every tab was built: the check saw the page, not an empty shell
        bad = sorted({t[max(0, m.start() - 40):m.end() + 12] for t in texts for m in BAD.finditer(t)})
        assert bad == [], bad
    finally:
        page.close()


@pytest.mark.parametrize("query", ["gn_i0=1", "gn_i0=1&gn_lo=2&gn_hi=1000", "gn_i0=1&gn_lo=0.1&gn_hi=50000",
                                   "gn_i0=0.000001&gn_2k=1", "gn_i0=1000000&gn_phi=100"])
def test_no_hyphen_minus_or_e_notation_with_a_noise_file(query):
    """The budget tab with the example tip–sample noise file: its rms line, a band that is not
    used (the note), and conversions that put the gap noise at metres or far below a femtometre."""
    page = Page(query=f"tab=budget&{query}")
    try:
        page.after_first_paint()
        page.open_tab("budget")
        g = page.state.gapnoise
        assert g.load_file(NOISE_FILE.read_bytes(), NOISE_FILE.name), g.error
        texts = shown_text(page)
        assert any("Measured tip–sample noise" in t for t in texts)
        bad = sorted({t[max(0, m.start() - 40):m.end() + 12] for t in texts for m in BAD.finditer(t)})
        assert bad == [], bad
    finally:
        page.close()


def test_the_check_finds_what_it_looks_for():
    """The pattern flags the forms it must (and not the ones it must not)."""
    for wrong in ("gain -120 dB", "K 8.12e+04 N/m", "(-3.2 dB)", "1e-05 m", "viton (paper: K 8.12e4, C 3.5)"):
        assert BAD.search(wrong), wrong
    for right in ("gain −120 dB", "K 81200 N/m", "10^-12 m", "2–1000 Hz", "fig-2", "s_gap=-1", "1.2×10⁻⁵"):
        assert not BAD.search(right), right
