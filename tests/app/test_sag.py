"""Static sag on the design tab: each element's deflection under the plates above it against the
closed form x_i = g·Σ_{j≥i} M_j / K_i, and the strain check in words for its odd cases."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import vis_core as vc
from stm_vis_app import wording
from stm_vis_app.page import Page
from stm_vis_app.views.sag import compute_sag, sag_notes

G = 9.80665  # standard gravity [m/s²] (CGPM 1901), written out here, not taken from the code


def closed_form(masses, stiffnesses) -> np.ndarray:
    masses, stiffnesses = np.asarray(masses, float), np.asarray(stiffnesses, float)
    above = np.cumsum(masses[::-1])[::-1]  # Σ_{j≥i} M_j
    return G * above / stiffnesses


@pytest.mark.parametrize("case", ["fig6", "viton", "fig3"])
def test_deflections_are_the_closed_form(case):
    s = vc.PAPER_CASES[case].stack
    r = compute_sag((s, None))
    # Two sums and a division in float64: agreement to a few ulp, 1e-12 leaves room for the order.
    np.testing.assert_allclose(r.deflections_m, closed_form(s.masses, s.stiffnesses), rtol=1e-12)
    np.testing.assert_allclose(r.loads_n, G * np.cumsum(s.masses[::-1])[::-1], rtol=1e-12)
    assert r.total_m == pytest.approx(closed_form(s.masses, s.stiffnesses).sum(), rel=1e-12)
    assert r.strains is None


def test_per_stage_stiffnesses_are_used_element_by_element():
    s = vc.Stack([0.1, 0.2, 0.5], [1e4, 2e4, 5e4], [1.0, 1.0, 1.0])
    r = compute_sag((s, 2.0))
    x = closed_form([0.1, 0.2, 0.5], [1e4, 2e4, 5e4])  # 0.8 g/1e4, 0.7 g/2e4, 0.5 g/5e4
    np.testing.assert_allclose(r.deflections_m, x, rtol=1e-12)
    np.testing.assert_allclose(r.strains, x / 2e-3, rtol=1e-12)


def readable(text: str) -> bool:
    return not re.search(r"\binf\b|\bnan\b|\s{2,}|—", text, re.IGNORECASE)


@pytest.mark.parametrize("n, mass, k, h_mm, expect", [
    (6, 0.03, 8.1e4, None, "needs the rubber's geometry"),  # no geometry
    (6, 0.03, 8.1e4, 1.3, "inside the 15 % linear range"),  # the paper's rings: 1.7 %
    (1, 100.0, 1.0, 10.0, "crush"),  # huge: 981 m of sag
    (1, 1e-4, 1e6, 1000.0, "inside"),  # tiny: sub-nanometre
    (30, 1e3, 1e6, 1.0, "crush"),
])
def test_sag_sentences_read_well_in_odd_cases(n, mass, k, h_mm, expect):
    r = compute_sag((vc.Stack.uniform(n, mass, k, 0.0, 0.0), h_mm))
    text, warning = sag_notes(r)
    assert readable(text + warning), text + warning
    assert expect in text + warning
    if n == 1:
        assert "the only element" in text and "element 1" not in text


def test_strain_at_the_limit_is_inside_and_just_above_is_a_warning():
    assert wording.strain_verdict(worst_strain=0.15, worst_element=1, limit=0.15, n=6) == ""
    above = wording.strain_verdict(worst_strain=0.151, worst_element=2, limit=0.15, n=6)
    assert above.startswith("Element 2 is compressed by 15.1 % of its height, beyond the 15 % linear range")


@pytest.mark.parametrize("x, text", [(21.8e-6, "21.8 µm"), (1.77e-3, "1.77 mm"), (0.045, "4.5 cm"), (981.0, "981 m"),
                                     (0.0, "0 m"), (math.inf, "—")])
def test_lengths(x, text):
    assert wording.length(x) == text


def test_the_card_follows_the_design_and_the_height():
    p = Page()
    try:
        v = p.views["sag"]
        assert "needs the rubber's geometry" in v.note.object.replace("&#x27;", "'")
        v.height.value = "1.3"
        assert p.state.sag.rubber_height_mm == 1.3 and "strain x/h" in v.table.object
        assert not v.warning.pane.visible
        p.state.design.submit(stiffness=1000.0)  # 1.77 N on 1 kN/m: 1.8 mm on a 1.3 mm ring
        assert v.warning.pane.visible and "element 1 is compressed" in v.warning.text
        v.height.value = "20"  # a taller pad: 8.8 %, inside the range again
        assert not v.warning.pane.visible
        v.height.value = "abc"
        assert "unloaded rubber height h cannot be 'abc'" in v.message.text
        v.height.value = ""  # blank: not known
        assert p.state.sag.rubber_height_mm is None and v.message.text == ""
    finally:
        p.close()


def test_the_height_travels_in_the_link():
    p = Page(query="h=1.3")
    try:
        assert p.state.sag.rubber_height_mm == 1.3
    finally:
        p.close()


def test_several_elements_beyond_the_limit_are_counted():
    text = wording.strain_verdict(worst_strain=0.4, worst_element=1, limit=0.15, n=6, beyond=3)
    assert text.startswith("3 of the 6 elements are beyond the 15 % linear range; element 1 is compressed by 40 %")
    text = wording.strain_verdict(worst_strain=2.0, worst_element=1, limit=0.15, n=6, beyond=6)
    assert text.startswith("All 6 elements are beyond the 15 % linear range; element 1 is compressed by more than")
