"""The designs-side-by-side table: every shown number is vis_core's, for every pinned design."""

from __future__ import annotations

import html
import math
import re

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app.floor_inputs import floor_of
from stm_vis_app.page import Page
from stm_vis_app.views.compare import ATTENUATION_HZ


@pytest.fixture
def page():
    p = Page()
    yield p
    p.close()


def table(html_text: str) -> tuple[list[str], dict[str, list[str]]]:
    """(column labels, {row label: cells}) of the table as the page shows it."""
    head = [html.unescape(x) for x in re.findall(r'<th scope="col">(.*?)</th>', html_text)][1:]
    rows = {}
    for label, cells in re.findall(r'<tr><th scope="row">(.*?)</th>(.*?)</tr>', html_text):
        rows[html.unescape(label)] = [html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", cells)]
    return head, rows


def hz(text: str) -> float:
    value, unit = text.split()
    return float(value.replace("−", "-")) * {"Hz": 1.0, "kHz": 1e3, "MHz": 1e6}[unit]


def db(text: str) -> float:
    return float(text.split()[0].replace("−", "-"))


def pm(text: str) -> float:
    value, unit = text.split()
    return float(value) * {"fm": 1e-3, "pm": 1.0, "nm": 1e3, "µm": 1e6}[unit]


DESIGNS = [
    ("viton, 6 stages", dict(n=6, mass=0.03, stiffness=8.12e4, damping=3.5, loss_factor=0.0)),
    ("softer, 4 stages", dict(n=4, mass=0.1, stiffness=2e4, damping=10.0, loss_factor=0.0)),
    ("lossy rubber", dict(n=3, mass=0.05, stiffness=5e4, damping=0.0, loss_factor=0.2)),
]


def pin_designs(page):
    for label, values in DESIGNS:
        assert page.state.design.submit(mode="uniform", **values)
        assert page.state.pin_current(label)
    # the current design differs from every pin
    assert page.state.design.submit(n=8, mass=0.02, stiffness=1e5, damping=1.0, loss_factor=0.0)


def test_every_pinned_design_shows_vis_cores_numbers(page):
    pin_designs(page)
    head, rows = table(page.views["compare"].table.object)
    # a typed label gets the pin's number in front: a phone names each design's line by it
    assert head == ["current design"] + [f"pin {i}: {label}" for i, (label, _) in enumerate(DESIGNS, 1)]
    stacks = [page.state.design.stack] + [vc.Stack.uniform(v["n"], v["mass"], v["stiffness"], v["damping"], v["loss_factor"])
                                          for _, v in DESIGNS]
    f = page.state.floor
    floor = floor_of(f.values())
    for col, stack in enumerate(stacks):
        assert rows["n (stages)"][col] == str(stack.n)
        assert float(rows["M (plate mass)"][col].split()[0]) == pytest.approx(stack.masses[0], rel=5e-4)  # 4 digits
        assert float(rows["K (stiffness)"][col].split()[0]) == pytest.approx(stack.stiffnesses[0], rel=5e-4)
        assert float(rows["C (damping)"][col].split()[0]) == pytest.approx(stack.dampings[0], rel=5e-4)
        peak_f, peak_db = vc.main_peak(stack)
        # shown to 3 significant digits (wording.hz) and 0.1 dB (wording.db)
        assert hz(rows["main peak"][col]) == pytest.approx(peak_f, rel=5e-3)
        assert db(rows["main-peak gain"][col]) == pytest.approx(peak_db, abs=0.051)
        assert hz(rows["isolation at −120 dB"][col]) == pytest.approx(vc.isolation_frequency(stack, -120.0), rel=5e-3)
        top = vc.frequency_response(stack, np.asarray(ATTENUATION_HZ)).magnitude_db[-1]
        for i, fr in enumerate(ATTENUATION_HZ):
            label = f"gain at {fr:g} Hz"
            assert db(rows[label][col]) == pytest.approx(top[i], abs=0.051), label
        b = vc.noise_budget(stack, floor, head_f0_hz=f.head_f0_hz, head_q=f.head_q, target_m=f.target_pm * 1e-12)
        assert pm(rows["gap rms"][col]) == pytest.approx(b.gap_rms * 1e12, rel=5e-3)  # 3 digits
        assert rows["verdict (target 1 pm)"][col] == ("passes" if b.passes else "fails")


def test_the_table_follows_the_target_and_a_per_stage_design(page):
    assert page.state.view.submit(target_db=-100.0)
    assert page.state.design.submit(mode="per stage", masses=[0.1, 0.1, 0.6], stiffnesses=[8e4] * 3, dampings=[3.5] * 3,
                                    loss_factors=[0.0] * 3, n=3)
    page.state.pin_current("three plates")
    head, rows = table(page.views["compare"].table.object)
    assert rows["M (plate mass)"][1] == "0.1–0.6 kg (per stage)"
    stack = page.state.design.stack
    assert hz(rows["isolation at −100 dB"][1]) == pytest.approx(vc.isolation_frequency(stack, -100.0), rel=5e-3)
    assert rows["total mass"][1] == "0.8 kg"


def test_an_undamped_design_is_said_in_words_and_labels_are_text(page):
    assert page.state.design.submit(damping=0.0, loss_factor=0.0)
    assert page.state.pin_current("<b>undamped</b>")
    text = page.views["compare"].table.object
    assert "<b>undamped</b>" not in text and "&lt;b&gt;undamped&lt;/b&gt;" in text  # a label is shown as text
    _, rows = table(text)
    assert rows["main-peak gain"] == ["unbounded (undamped)"] * 2
    assert all(not re.search(r"\b(inf|nan)\b", c) for cells in rows.values() for c in cells)
    assert math.isfinite(hz(rows["isolation at −120 dB"][1]))


def test_the_card_shows_while_designs_are_pinned(page):
    view = page.views["compare"]
    assert view.card.visible is False and view.table.object == ""
    assert page.state.pin_current("one")
    assert view.card.visible is True and "one" in view.table.object
    page.state.pins.clear()
    assert view.card.visible is False


def test_every_cell_is_named_by_its_design_for_a_phone(page):
    # A phone shows the table as one block per number, each design a line named by data-label
    pin_designs(page)
    page.state.pin_current("pin 4: as typed")  # a label that already starts with its name keeps it as is
    text = page.views["compare"].table.object
    head, _ = table(text)
    assert head[0] == "current design" and head[-1] == "pin 4: as typed"
    names = ["current", "pin 1", "pin 2", "pin 3", "pin 4"]
    rows = re.findall(r'<tr><th scope="row">.*?</th>(.*?)</tr>', text)
    assert len(rows) >= 12
    for cells in rows:
        assert re.findall(r'<td data-label="(.*?)">', cells) == names


def test_a_gain_that_rounds_to_zero_is_written_0_db(page):
    # One stage, K = 10⁶ N/m on 0.03 kg: f0 = 919 Hz, so at 10 Hz |T| = 1/(1 − (10/919)²), +0.001 dB,
    # which the table wrote '+0.0 dB'; with the design itself pinned every signed cell is checked.
    assert page.state.design.submit(n=1, mass=0.03, stiffness=1e6, damping=0.1, loss_factor=0.0)
    assert page.state.pin_current("itself")
    _, rows = table(page.views["compare"].table.object)
    assert rows["gain at 10 Hz"] == ["0 dB", "0 dB"]
    for label, cells in rows.items():
        for cell in cells:
            assert not re.search(r"[+\-−]0(\.0*)? dB", cell), (label, cell)  # no sign on nothing
            assert "-" not in cell, (label, cell)  # a real minus sign, never a hyphen
