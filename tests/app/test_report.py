"""The report: one HTML file that needs no network, holds every input and vis_core's numbers,
loads back, and stays small; its download button and its command line."""

from __future__ import annotations

import asyncio
import datetime as dt
import html
import json
import re
from html.parser import HTMLParser

import pytest

import vis_core as vc
from stm_vis_app import persistence, report, wording
from stm_vis_app.cli import main as cli_main
from stm_vis_app.floor_inputs import floor_of
from stm_vis_app.instrument_inputs import preset_changes
from stm_vis_app.page import Page
from stm_vis_app.session_state import SessionState

NOW = dt.datetime(2026, 3, 14, 15, 9, tzinfo=dt.UTC)
#: A report of the largest design the page takes (30 per-stage plates, every stage drawn, six
#: pins, eight decades of frequency) stays below this [bytes]: BokehJS is ~1.3 MB, the 37 curves
#: at 3200 points are ~1.3 MB as base64 float32, the surface ~0.25 MB; a usual design is ~1.9 MB.
MAX_REPORT_BYTES = 3_500_000


@pytest.fixture
def page():
    p = Page(build_layout=False)
    yield p
    p.close()


class Resources(HTMLParser):
    """Every attribute that makes a browser fetch something, and the text of <style> elements."""

    FETCHING = {"src", "href", "srcset", "poster", "data", "action", "formaction", "background", "xlink:href"}

    def __init__(self):
        super().__init__()
        self.refs: list[tuple[str, str, str]] = []
        self.tags: list[str] = []
        self.styles: list[str] = []
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self._in_style = tag == "style"
        for k, v in attrs:
            if k in self.FETCHING and v is not None:
                self.refs.append((tag, k, v))
            if k == "style" and v:
                self.styles.append(v)

    def handle_endtag(self, tag):
        self._in_style = False if tag == "style" else self._in_style

    def handle_data(self, data):
        if self._in_style:
            self.styles.append(data)


def parse(text: str) -> Resources:
    p = Resources()
    p.feed(text)
    return p


def visible_text(text: str) -> str:
    """The report's text without scripts and styles, tags stripped, entities decoded."""
    text = re.sub(r"<script\b.*?</script>", " ", text, flags=re.S)
    text = re.sub(r"<style\b.*?</style>", " ", text, flags=re.S)
    return html.unescape(re.sub(r"<[^>]+>", " ", text))


def pinned_page(page):
    page.state.apply_preset("fig6")
    assert page.state.pin_current("paper's Fig. 6 stack")
    assert page.state.design.submit(mode="uniform", n=4, mass=0.05, stiffness=5e4, damping=2.0)
    assert page.state.pin_current("<i>four</i> plates")
    assert page.state.design.submit(n=5)
    return page


def test_the_report_references_nothing_on_the_network(page):
    text = report.report_html(pinned_page(page).state, now=NOW)
    parsed = parse(text)
    # Nothing is fetched at all: no <script src>, <link>, <img>, <iframe>; the only resources are inline.
    assert parsed.refs == [], parsed.refs[:5]
    assert "link" not in parsed.tags and "iframe" not in parsed.tags and "img" not in parsed.tags
    for css in parsed.styles:
        assert not re.search(r"url\(|@import", css), css[:200]
    assert text.count("<script") >= 2  # BokehJS and the plots' document, both inline


def test_the_report_holds_vis_cores_numbers_and_every_input(page):
    state = pinned_page(page).state
    text = report.report_html(state, now=NOW)
    words = visible_text(text)
    stack = state.design.stack
    assert f"stm-vis {vc.__version__}" in words and "2026-03-14 15:09 UTC" in words
    # key numbers, computed here with vis_core itself and worded as the page words them
    peak_f, peak_db = vc.main_peak(stack)
    iso = vc.isolation_frequency(stack, state.view.target_db)
    for shown in (wording.hz(peak_f), wording.db(peak_db), wording.hz(iso), wording.hz(float(vc.natural_frequencies(stack)[0]))):
        assert shown in words, shown
    # the budget's verdict on the budget tab's floor
    f = state.floor
    b = vc.noise_budget(stack, floor_of(f.values()), head_f0_hz=f.head_f0_hz, head_q=f.head_q, target_m=f.target_pm * 1e-12)
    assert ("PASSES" if b.passes else "FAILS") in words
    assert f"{b.gap_rms * 1e12:.3g} pm" in words
    # every pinned design is a column (labels as text, never markup)
    assert "paper's Fig. 6 stack" in words and "<i>four</i> plates" in words and "<i>four" not in text
    # every field of every tab's inputs, by its label
    for key, part in state.parts.items():
        if key == "page":
            continue
        for field in type(part).FIELDS.values():
            assert field.label in words, (key, field.label)
    # the paper comparison (a custom design: every case's claims)
    for case in vc.PAPER_CASES.values():
        assert case.figure in words


def test_a_preset_report_opens_its_paper_claims(page):
    page.state.apply_preset("fig5")
    text = report.report_html(page.state, now=NOW)
    assert '<details class="kp" open>' in text
    for r in vc.PAPER_CASES["fig5"].evaluate():
        assert html.escape(r.claim.quantity) in text


def test_the_embedded_design_file_loads_back(page):
    state = pinned_page(page).state
    text = report.report_html(state, now=NOW)
    m = re.search(r'<pre class="design">(.*?)</pre>', text, flags=re.S)
    assert m, "no design file in the report"
    other = SessionState()
    assert persistence.load_json(other, html.unescape(m.group(1)))
    assert other.design.stack == state.design.stack
    assert other.pins.pinned == state.pins.pinned


def test_the_largest_design_makes_a_bounded_report(page):
    s = page.state
    from stm_vis_app.design import N_MAX

    n = N_MAX
    assert s.design.submit(mode="per stage", n=n, masses=[0.01 * (i + 1) for i in range(n)], stiffnesses=[8e4] * n,
                           dampings=[3.5] * n, loss_factors=[0.0] * n)
    for i in range(6):
        assert s.pin_current(f"pin {i}")
    assert s.view.submit(stages=list(range(1, n + 1)), freq_range=(0.01, 1e6))
    text = report.report_html(s, now=NOW)
    size = len(text.encode("utf-8"))
    assert size < MAX_REPORT_BYTES, size


def test_the_download_button_gives_the_report(page):
    pinned_page(page)
    out = asyncio.run(page.export.report.callback())
    text = out.getvalue()
    assert text.startswith("<!DOCTYPE html>") and "Designs side by side" in text
    assert page.export.report.filename == "stm-vis-report.html"


def test_the_command_line_writes_the_report(page, tmp_path, capsys):
    design = tmp_path / "design.json"
    design.write_text(persistence.to_json(pinned_page(page).state), encoding="utf-8")
    out = tmp_path / "report.html"
    assert cli_main(["report", str(design), "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "Designs side by side" in text and "paper&#x27;s Fig. 6 stack" in text
    # a file that is not a design: one sentence, exit 2, nothing written
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"hello": 1}), encoding="utf-8")
    assert cli_main(["report", str(bad), "-o", str(tmp_path / "no.html")]) == 2
    err = capsys.readouterr().err
    assert "stm-vis: error:" in err and "not a design saved by stm-vis" in err
    assert not (tmp_path / "no.html").exists()
    assert cli_main(["report", str(tmp_path / "missing.json")]) == 2
    assert "cannot read the design file" in capsys.readouterr().err


def _input_rows(text: str) -> dict[str, str]:
    """The 'Every input' tables as {label: value} (labels are unique within the rows checked)."""
    section = text.split('id="inputs"', 1)[1]
    rows = re.findall(r'<tr><th scope="row">(.*?)</th><td>(.*?)</td></tr>', section, flags=re.S)
    return {html.unescape(k): html.unescape(v) for k, v in rows}


def test_every_input_reads_as_words_not_as_code(page):
    """Booleans, "none" indices, empty texts and the chain's JSON are written for a reader: the report
    said 'z feedback True', 'searched item -1', 'stage measured -1' and left the chain empty."""
    state = page.state
    rows = _input_rows(report.report_html(state, now=NOW))
    assert rows["z feedback"] == "yes"
    assert rows["line through (0, 0)"] == "no"
    assert rows["searched item"] == "none (no search run)"
    assert rows["stage measured"] == "the top stage"
    assert rows["searched parameter"] == "—"
    # the default chain ('' in the state) is the paper's Fig. 6 stack, listed as the chain list lists it
    assert rows["isolation chain"].startswith("1. viton 1 (spring and damper); 2. plate 1 (rigid mass)")
    shown = " ".join(rows.values())
    assert not re.search(r"\b(True|False)\b", shown), shown
    assert state.parts["sag"] and "<h3>Static sag</h3>" in report.report_html(state, now=NOW)
    # an edited chain is the one written, and a chosen stage is named
    assert state.instrument.submit(**preset_changes("oliva1998")[0])  # as choosing it on the page does
    assert state.measured.submit(stage=2)
    rows = _input_rows(report.report_html(state, now=NOW))
    assert rows["stage measured"] == "stage 2"
    first = vc.chain_preset("oliva1998").chain.items[0].label
    assert rows["isolation chain"].startswith(f"1. {first} ("), rows["isolation chain"]
