"""Every number and sentence the page builds reads as words in its odd cases: an undamped
(C = 0) peak, a target never reached, a head requirement of 0 Hz (any head) or ∞ (none), a key
number that lies off the plot. No "inf", "nan" or a bare "any" reaches the page."""

from __future__ import annotations

import math
import re

import pytest

import vis_core as vc
from stm_vis_app import results, wording
from stm_vis_app.page import Page
from stm_vis_app.views.keys import key_values, off_plot_notes

#: What must never appear in a built sentence: Python's spellings of the odd floats, a lone
#: "any" where a value belongs, an unfinished "= ." and doubled blanks.
BROKEN = re.compile(r"\binf\b|\bnan\b|= any\b|=\s*[.,]|\s{2,}|×\s*conservative", re.IGNORECASE)


def readable(text: str) -> bool:
    return not BROKEN.search(text)


@pytest.mark.parametrize("x, text", [(63.04, "63 Hz"), (925.0, "925 Hz"), (9250.0, "9.25 kHz"), (1.2e6, "1.2 MHz"),
                                     (math.nan, "—"), (math.inf, "—")])
def test_frequencies(x, text):
    assert wording.hz(x) == text


def test_undamped_peak_is_called_unbounded():
    s = vc.Stack.uniform(6, 0.03, 8.1e4, 0.0, 0.0)  # C = 0, η = 0: the model's peak is infinite
    keys = results.key_numbers(s, -120.0)
    assert keys.main_peak_db == math.inf  # vis_core says so; the page must put it in words
    values = key_values(keys, -120.0)
    assert values["main-peak gain"] == "unbounded (undamped)"
    assert values["main peak"] == "63 Hz"  # the first natural frequency 2√(K/M)·sin(π/26)/2π


def test_a_damped_peak_has_its_gain():
    keys = results.key_numbers(vc.Stack.uniform(6, 0.03, 8.1e4, 5.0, 0.0), -120.0)
    assert key_values(keys, -120.0)["main-peak gain"].endswith(" dB")
    assert key_values(keys, -120.0)["main-peak gain"][0] == "+"


def test_no_peak_and_target_not_reached_are_words():
    keys = results.KeyNumbers(first_resonance_hz=10.0, main_peak_hz=math.nan, main_peak_db=math.nan,
                              isolation_hz=math.nan, head_resonance_hz=math.nan, total_mass_kg=1.0,
                              natural_frequencies_hz=None)
    values = key_values(keys, -400.0)
    assert values["main peak"] == "none above 0 dB"
    assert values["main-peak gain"] == "none above 0 dB"
    assert values["isolation at −400 dB"] == "not reached"
    assert values["head resonance needed (10×)"] == "— (target not reached)"
    assert all(readable(v) for k, v in values.items() if k != "raw")


def test_key_numbers_off_the_plot_say_where_they_are():
    keys = results.key_numbers(vc.Stack.uniform(6, 0.03, 8.1e4, 5.0, 0.0), -120.0)  # isolation ≈ 925 Hz
    assert off_plot_notes(keys, -120.0, (1.0, 1e4)) == {}
    notes = off_plot_notes(keys, -120.0, (1.0, 500.0))
    assert notes == {"isolation at −120 dB": "above the plot's 500 Hz"}
    assert off_plot_notes(keys, -120.0, (100.0, 1e4))["first resonance"] == "below the plot's 100 Hz"
    assert wording.extended_range((1.0, 500.0), keys.isolation_hz) == (1.0, 10_000.0)
    assert wording.extended_range((100.0, 1e4), keys.first_resonance_hz) == (10.0, 1e4)


@pytest.mark.parametrize("f0", [0.0, math.inf, math.nan, 800.0, 4370.0, 8000.0, 41_100.0])
@pytest.mark.parametrize("q", [3.0, 10.0])
def test_fig6_sentence_reads_well_in_every_case(f0, q):
    text = wording.fig6_rule_sentence(target_pm=10.0, head_q=q, f0_min_hz=f0)
    assert readable(text), text
    assert text.endswith(".")
    if f0 == 0:
        assert "whatever the head's resonance" in text and "not needed" in text
    elif not math.isfinite(f0):
        assert "no head resonance" in text
    elif f0 < 8000:
        assert "more than needed" in text
    elif f0 > 8000:
        assert "too low" in text


def test_fig6_sentence_of_the_reported_case():
    # Gap target 10 pm and Q = 3 once read "f0 = any … the rule is inf× conservative".
    answer = vc.fig6_head_question(head_q=3.0, target_m=10e-12)
    text = wording.fig6_rule_sentence(target_pm=10.0, head_q=3.0, f0_min_hz=float(answer.requirement.f0_min_hz))
    assert readable(text), text


@pytest.mark.parametrize("floor_f0", [0.0, math.inf, 41_100.0])
@pytest.mark.parametrize("rule", [4370.0, math.nan])
def test_two_head_figures_in_one_place(floor_f0, rule):
    text = wording.two_head_figures(rule_hz=rule, target_db=-120.0, floor_f0_hz=floor_f0, floor_label="VC-C",
                                    target_pm=1.0, head_q=10.0)
    assert readable(text), text
    assert "10×" in text and "lowest head f0" in text and "VC-C" in text
    assert "issue" not in text


def test_budget_tab_sentences_at_odd_inputs():
    """The reported case end to end: the budget tab at gap target 10 pm and Q = 3, and C = 0."""
    page = Page()
    try:
        page.open_tab("budget")
        for change in ({"target_pm": 10.0, "head_q": 3.0}, {"target_pm": 1e-3, "head_q": 100.0}):
            assert page.state.floor.submit(**change)
            page.state.design.submit(damping=0.0)
            fig6 = page.views["budget"].fig6.object
            verdict = page.views["budget"].verdict.object
            text = re.sub(r"<[^>]+>", " ", fig6 + verdict)
            text = re.sub(r"\s+", " ", text)
            assert readable(text.replace("  ", " ")), text
            assert "issue" not in text
    finally:
        page.close()


def test_the_paper_strip_has_no_internal_jargon():
    for case in vc.PAPER_CASES.values():
        for claim in case.claims:
            assert "issue" not in (claim.note + claim.quote).lower(), claim.note


@pytest.mark.parametrize("part, change", [
    ("design", {"stiffness": -7}), ("design", {"mass": ""}), ("design", {"n": 2.5}), ("design", {"damping": "abc"}),
    ("view", {"compare_n": "4, x"}), ("view", {"freq_range": (100.0, 10.0)}), ("floor", {"floor_source": "file"}),
    ("floor", {"target_pm": 0}),
])
def test_refusals_are_written_for_a_person(part, change):
    from stm_vis_app.session_state import SessionState

    s = SessionState()
    assert not s.parts[part].submit(**change)
    msg = s.parts[part].error
    if change == {"floor_source": "file"}:  # valid later: the sentence says what to do first
        assert "no measured floor file yet" in msg and "upload" in msg, msg
    else:
        assert " cannot be " in msg and ("it takes" in msg or "lower end" in msg), msg
    for code_like in ("was refused", "expected ", "source = ", "1e+06", "= (empty)"):
        assert code_like not in msg, msg
    assert msg.endswith(".")


def test_numbers_in_messages_are_written_out():
    from stm_vis_app.coerce import fmt

    assert (fmt(1e6), fmt(1e5), fmt(0.0001), fmt(0), fmt(1e-5), fmt(1e8)) == ("1,000,000", "100,000", "0.0001", "0",
                                                                              "1×10⁻⁵", "1×10⁸")


def test_blank_separated_lists_are_accepted():
    from stm_vis_app.session_state import SessionState

    s = SessionState()
    assert s.view.submit(compare_n="4 6 8") and s.view.compare_n == [4, 6, 8]
    assert s.view.submit(trend_dampings="1 10  100") and s.view.trend_dampings == [1.0, 10.0, 100.0]


@pytest.mark.parametrize("x, digits, text", [(30000.0, 4, "30000"), (1.2e-5, 2, "1.2×10⁻⁵"), (2.94e5, 3, "294000"),
                                             (1e7, 3, "1×10⁷"), (-0.5, 3, "−0.5"), (0.026, 3, "0.026"),
                                             (math.inf, 3, "—"), (math.nan, 3, "—")])
def test_numbers_never_read_like_python(x, digits, text):
    assert wording.number(x, digits) == text


@pytest.mark.parametrize("design", [
    dict(n=1, mass=0.03, stiffness=8.1e4, damping=0.0, loss_factor=0.0),  # one stage, undamped: unbounded peak
    dict(n=30, mass=1000.0, stiffness=1.0, damping=0.0, loss_factor=0.0),  # huge: 30 t on 1 N/m
    dict(n=6, mass=1e-4, stiffness=1e6, damping=1e5, loss_factor=10.0),  # tiny plates, huge damping
    dict(n=6, mass=0.03, stiffness=8.1e4, damping=0.0, loss_factor=0.3),  # C = 0, hysteretic only
    dict(n=6, mass=0.03, stiffness=8.1e4, damping=5.0, loss_factor=0.0),
])
def test_the_key_strip_and_the_design_tab_read_well_for_odd_designs(design):
    page = Page()
    try:
        assert page.state.design.submit(**design), page.state.design.error
        page.state.view.submit(target_db=-400.0 if design["n"] == 1 else -120.0)  # a target a single stage misses
        keys = page.views["keys"]
        texts = [re.sub(r"<[^>]+>", " ", x) for x in (keys.numbers.object, page.views["sag"].note.object,
                                                      page.views["sag"].table.object, page.views["sag"].warning.text,
                                                      page.views["modes"].table.object)]
        texts += [page.messages.info_text, page.messages.error_text, page.state.design.short_label()]
        for text in texts:
            text = re.sub(r"\s+", " ", text)
            assert readable(text), text
            assert not re.search(r"\de[+-]\d", text), text  # 1e+06 is Python's, not a person's
        if design["damping"] == 0 and design["loss_factor"] == 0:
            assert keys.drawn["main-peak gain"] == "unbounded (undamped)"
    finally:
        page.close()


# --- Every unit boundary: a number that rounds up to 1000 of a unit is written in the next ------

from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from stm_vis_app.views.budget import fmt_len  # noqa: E402
from tests.vis_core.test_wording import read_back  # noqa: E402  (one reader of printed numbers)


@pytest.mark.parametrize(("fn", "x", "text"), [
    (fmt_len, 0.9995, "1 m"),  # the gap the browser walk found as '1000 mm'
    (fmt_len, 0.99996e-3, "1 mm"), (fmt_len, 0.99996e-6, "1 µm"), (fmt_len, 0.9996e-12, "1 pm"),
    (fmt_len, 0.9994, "999 mm"),
    (wording.hz, 999.6, "1 kHz"), (wording.hz, 999_600.0, "1 MHz"), (wording.hz, 999.4, "999 Hz"),
    (wording.length, 0.9995, "1 m"), (wording.length, 9.9996e-3, "1 cm"), (wording.length, 0.99996e-3, "1 mm"),
    (wording.length, 0.0, "0 m"),
])
def test_a_number_that_rounds_up_is_written_in_the_next_unit(fn, x, text):
    assert fn(x) == text


@pytest.mark.parametrize(("fn", "units", "lo", "hi"), [
    (wording.hz, wording.FREQUENCY_UNITS, 1.0, 999.0e6),  # 1 Hz to just under 1000 MHz
    (wording.length, wording.SAG_UNITS, 1e-6, 999.0),  # 1 µm to just under 1000 m
    (fmt_len, wording.DISPLACEMENT_UNITS, 1e-15, 999.0),  # 1 fm to just under 1000 m
], ids=["hz", "sag length", "gap length"])
def test_every_unit_shows_a_number_under_1000_that_reads_back(fn, units, lo, hi):
    # Over the whole range of each formatter (log-uniform, every unit boundary in it): the number
    # shown is in [1, 1000) of its unit, and reads back within 3 significant digits' rounding:
    # half a unit of the third digit, at most 5e-3 of a number whose first digit is ≥ 1; the
    # 1e-12 on top is float noise of x/scale, not rounding.
    @given(e=st.floats(min_value=math.log10(lo), max_value=math.log10(hi)), negative=st.booleans())
    def check(e, negative):
        x = (-1 if negative else 1) * 10.0 ** e
        shown, scale = read_back(fn(x), units)
        assert 1 <= abs(shown) < 1000, (x, fn(x))
        assert shown * scale == pytest.approx(x, rel=5e-3 + 1e-12), (x, fn(x))

    check()


# --- A gain that rounds to zero has no sign -------------------------------------------------------

@pytest.mark.parametrize(("x", "text"), [(0.0, "0 dB"), (-0.0, "0 dB"), (0.04, "0 dB"), (-0.049, "0 dB"),
                                         (0.06, "+0.1 dB"), (-0.06, "−0.1 dB"), (34.2, "+34.2 dB"),
                                         (-120.0, "−120.0 dB"), (math.nan, "—"), (math.inf, "—")])
def test_a_gain_that_rounds_to_zero_reads_0_db(x, text):
    assert wording.db(x) == text


# --- A negative number on the page has a real minus sign (U+2212), as the rest of the page writes it

#: An ASCII hyphen used as a minus: '-120 dB' (a word's hyphen, 'Floor-to-tip', is followed by a letter).
HYPHEN_MINUS = re.compile(r"(?<![\w.])-\d")


def shown_text(html_text: str) -> str:
    """What a person reads of an HTML pane: the text between the tags (data-* values are for
    machines and stay ASCII)."""
    return re.sub(r"<[^>]+>", " ", html_text)


def test_negative_numbers_on_the_page_have_a_real_minus_sign():
    page = Page()
    try:
        assert page.state.view.submit(target_db=-120.0)
        keys = page.views["keys"]
        assert "isolation at −120 dB" in keys.drawn  # the key strip's label, as the compare table writes it
        assert page.views["bode"].target_label.text == "target −120 dB"
        page.open_tab("damping")
        page.open_tab("instrument")
        texts = {"keys": keys.numbers.object, "damping": page.views["damping"].table.object,
                 "instrument loop": page.views["instrument"].loop_text.object}
        assert re.search(r"−\d+ dB/decade \(−20n\)", shown_text(texts["damping"])), texts["damping"]  # negative slopes shown
        for name, text in texts.items():
            assert not HYPHEN_MINUS.search(shown_text(text)), (name, shown_text(text))
    finally:
        page.close()
