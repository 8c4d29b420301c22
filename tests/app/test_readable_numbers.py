"""Every number the page shows in a box, a table cell or a link is one a person can read: at most
3 significant digits (stm_vis_app.coerce.READABLE_DIGITS, the sidebar slider's rule) for every
value the page makes itself, after presets, slider drags, a search's or a fit's "use" button and
a link opened in a new page; and a link opened again gives the same design.

Typed values are kept as typed (a person who types 81234 sees 81234), so every scenario here
changes the design only through what the page computes. The digits are counted with
``decimal.Decimal`` (trailing zeros of a whole number do not count), not by the app's helper.
"""

from __future__ import annotations

import dataclasses
import json
import math
import urllib.parse
from decimal import Decimal, InvalidOperation

import numpy as np
import panel as pn
import pytest
from panel.viewable import Viewable

import vis_core as vc
from stm_vis_app import coerce, persistence
from stm_vis_app.page import Page
from stm_vis_app.views import registry
from stm_vis_app.views.rubber import use_in_design

DIGITS = 3


def digits(text: str) -> int:
    """Significant digits of every number in ``text`` (a box may hold '4, 6, 8'): the most of them."""
    most = 0
    for word in str(text).replace(",", " ").replace(";", " ").split():
        try:
            d = Decimal(word.replace("\u2212", "-"))
        except InvalidOperation:
            continue
        if d.is_finite() and d != 0:
            most = max(most, len(d.normalize().as_tuple().digits))
    return most


def shown_numbers(page) -> list[tuple[str, str]]:
    """(where, text) of every text box of every open view, and every cell of the per-stage table."""
    out, seen = [], set()
    for name, view in page.views.items():
        try:
            root = view.panel()
        except Exception:  # noqa: BLE001 - a view whose panel needs a session-only object
            continue
        if not isinstance(root, Viewable):
            continue
        for w in root.select(pn.widgets.TextInput):
            if id(w) not in seen:
                seen.add(id(w))
                out.append((f"{name}: {w.label or w.css_classes[0]}", w.value))
        for t in root.select(pn.widgets.Tabulator):
            if id(t) not in seen:
                seen.add(id(t))
                for col in t.value.columns:
                    out += [(f"{name}: table {col} row {i + 1}", str(x)) for i, x in enumerate(t.value[col])]
    return out


def long_numbers(page) -> list[tuple[str, str]]:
    return [(where, text) for where, text in shown_numbers(page) if digits(text) > DIGITS]


def long_in_link(page) -> list[tuple[str, str]]:
    query = persistence.query_of(page.state)
    return [(k, v) for k, v in urllib.parse.parse_qsl(query) if k not in persistence.LINK_FILE_KEYS and digits(v) > DIGITS]


@pytest.fixture
def page():
    p = Page()
    for tab in registry.tabs():
        p.open_tab(tab.id)
    yield p
    p.close()


def assert_readable_and_link_round_trips(page, what: str, *, preset_chain: bool = True) -> None:
    assert not long_numbers(page), (what, long_numbers(page))
    assert not long_in_link(page), (what, long_in_link(page))
    other = Page()
    try:
        for tab in registry.tabs():
            other.open_tab(tab.id)
        said = persistence.apply_query(other.state, persistence.query_of(page.state))
        assert [m for m in said if "too large for a link" not in m] == [], what  # a file too large is named only
        for key, part in page.state.parts.items():
            ours, theirs = part.values(), other.state.parts[key].values()
            for name, field in type(part).FIELDS.items():
                if field.url is not None:
                    assert theirs[name] == ours[name], (what, key, name)
        # a link names the instrument preset and its chain comes with it; an edited chain is too
        # long for a link (design files carry it)
        if preset_chain:
            assert other.state.instrument.chain_text() == page.state.instrument.chain_text(), what
        assert not long_numbers(other), (what, long_numbers(other))
    finally:
        other.close()


def test_the_default_page(page):
    assert_readable_and_link_round_trips(page, "default")


@pytest.mark.parametrize("case", list(vc.PAPER_CASES))
def test_every_paper_preset(page, case):
    assert page.state.apply_preset(case)
    assert_readable_and_link_round_trips(page, case)


def test_slider_drags(page):
    c = page.views["controls"]
    view = page.state.view
    c.k.value = 4.3  # 10**4.3 = 19952.62...: K 2e4
    c.mass.value = -1.52
    c.c.value = 0.77
    c.freq.value = (-0.3, 3.71)  # both ends moved
    c.freq.value = (-0.3, 4.02)  # f max dragged: f min keeps its value
    assert view.freq_range[0] == 0.501 and page.state.design.stiffness == 2e4
    assert_readable_and_link_round_trips(page, "drags")


@pytest.mark.parametrize("preset", ["oliva1998", "okano1987", "spring_eddy", "esser2024"])
def test_every_instrument_preset_and_item(page, preset):
    iv = page.views["instrument-inputs"]
    iv.preset.value = preset
    assert page.state.instrument.preset == preset
    for i in range(len(page.state.instrument.items())):
        iv.items.value = i
        long = [(w.label, w.value) for w in iv.field_widgets if digits(w.value) > DIGITS]
        assert not long, (preset, i, long)
    assert_readable_and_link_round_trips(page, preset)


def test_the_instrument_search_best_value(page):
    page.open_tab("instrument")  # a hidden tab computes nothing
    iv, s = page.views["instrument-inputs"], page.state.instrument
    iv.items.value = 0
    iv.scan_field.value = json.dumps(["stiffness_n_per_m"])
    iv.scan_btn.clicks += 1
    scan = page.views["instrument-scan"]
    r = scan.drawn
    assert r.best is not None
    # "use the best value" with the best at a point of the geometric grid that has 16 digits
    # (here the best is the grid's end, 8120 N/m, which has 3 already)
    r = scan.drawn = dataclasses.replace(r, best=7)
    assert digits(repr(float(r.values[r.best]))) > DIGITS
    scan.use_best.clicks += 1
    k = s.items()[0]["stiffness_n_per_m"]
    # the best point, rounded to what its box shows: half a unit of the third digit at most
    assert abs(k - r.values[r.best]) <= 5e-3 * r.values[r.best] and digits(repr(k)) <= DIGITS
    assert iv.field_widgets[0].value == coerce.entry_text(k)
    assert_readable_and_link_round_trips(page, "instrument search", preset_chain=False)


def ringdown_csv(k=8.12e4, c=3.5, m=0.1) -> bytes:
    """A damped sine of a known ring (an exact record: the fit's numbers carry 16 digits)."""
    sigma, wn = c / (2 * m), math.sqrt(k / m)
    t = np.arange(0, 0.15, 1 / 50_000)
    x = 20.0 * np.exp(-sigma * t) * np.cos(math.sqrt(wn**2 - sigma**2) * t) + 3.0
    return ("time_s, displacement_um\n" + "\n".join(f"{a:.8g}, {b:.8g}" for a, b in zip(t, x)) + "\n").encode()


def load_csv(k=8.12e4) -> bytes:
    force = np.linspace(1.0, 12.0, 12)
    defl_mm = (force / k + 5e-6) * 1e3 + np.random.default_rng(1).normal(0, 2e-5, force.size)
    return ("force_N, deflection_mm\n" + "\n".join(f"{f:.6g}, {d:.9g}" for f, d in zip(force, defl_mm)) + "\n").encode()


@pytest.mark.parametrize("mode", ["uniform", "per stage"])
def test_the_rubber_fit_used_in_the_design(page, mode):
    r = page.state.rubber
    assert r.load_file(load_csv(), "ring.csv") and r.ring_file(ringdown_csv(), "ring-down.csv")
    if mode == "per stage":
        assert page.state.design.submit(mode="per stage")
    assert use_in_design(page.state)
    d = page.state.design
    assert abs(d.stiffness - r.stiffness_fit.stiffness) <= 5e-3 * r.stiffness_fit.stiffness  # rounded, not replaced
    assert_readable_and_link_round_trips(page, f"rubber fit, {mode}")


def test_the_measured_fit_used_in_the_design(page):
    true = vc.Stack.uniform(4, 0.05, 6.0e4, 0.0, 0.25)
    m = vc.simulate_transmissibility_measurement(true, np.logspace(0.3, 3, 300), seed=3)
    rows = ["frequency_Hz, magnitude_dB, coherence"]
    rows += [f"{f:.6g}, {20 * np.log10(a):.6f}, {c:.6f}" for f, a, c in zip(m.freq_hz, m.magnitude, m.coherence)]
    assert page.state.design.submit(n=4, mass=0.05, stiffness=9.0e4, damping=3.0, loss_factor=0.0)
    assert page.state.measured.load_file(("\n".join(rows) + "\n").encode(), "stack.csv", "csv")
    v = page.views["measured"]
    assert v.use_fit()
    fitted = v._fit.to_stack()
    np.testing.assert_allclose(page.state.design.stack.stiffnesses, fitted.stiffnesses, rtol=5e-3)  # rounded only
    assert_readable_and_link_round_trips(page, "measured fit")


def test_a_pick_on_the_map(page):
    class Tap:
        y = 12345.678901234
    page.open_tab("design")
    page.views["map"].tap(Tap())
    assert page.state.view.k_selected == 12300.0
    labels = [item.label.value for item in page.views["bode"].legend_items if item.visible]
    assert "K = 12300 N/m (chosen on the map)" in labels, labels  # was 'K = 1.23e+04 N/m'
    assert_readable_and_link_round_trips(page, "map pick")


def test_modes_of_a_nearly_undamped_stack_have_no_e_notation():
    from stm_vis_app.views.modes import compute_modes, modes_table_html, q_factor

    assert q_factor(1e-5) == "50000"  # was '5e+04'
    html = modes_table_html(compute_modes(vc.Stack.uniform(3, 0.03, 8.1e4, 1e-4)))
    assert "e-0" not in html and "e+0" not in html and "×10⁻" in html, html
