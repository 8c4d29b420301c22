"""vis_core.wording: numbers and counts in messages as a person writes them. Expected texts are
written out by hand (the rule: whole numbers below 10⁷ written out, others ×10ⁿ; a count agrees
with its noun), never recomputed with the code under test."""

from __future__ import annotations

import math

import pytest

from vis_core.wording import count, exact, number


@pytest.mark.parametrize(("x", "text"), [
    (1e9, "1×10⁹"), (123456789.0, "123456789"), (1e9 + 0.5, "1000000000.5"), (2.5, "2.5"), (-3.0, "−3"),
    (1e20, "1×10²⁰"), (1e-5, "1×10⁻⁵"), (81200.0, "81200"), (0.026, "0.026"), (6.89e10, "6.89×10¹⁰"),
    (0.0, "0"), (math.inf, "∞"), (-math.inf, "−∞"), (math.nan, "NaN"), (1e300, "1×10³⁰⁰"),
])
def test_exact_keeps_every_digit_and_no_e_notation(x, text):
    assert exact(x) == text


@pytest.mark.parametrize(("x", "digits", "text"), [
    (81234.0, 3, "81200"), (1.23456789e8, 3, "1.23×10⁸"), (-1.2e-5, 2, "−1.2×10⁻⁵"), (9999999.0, 7, "9999999"),
    (math.nan, 3, "—"),
])
def test_number_rounds_to_its_digits(x, digits, text):
    assert number(x, digits) == text


def test_counts_agree_with_their_noun():
    assert count(1, "load–deflection pair") == "1 load–deflection pair"
    assert count(2, "load–deflection pair") == "2 load–deflection pairs"
    assert count(0, "sample") == "0 samples"
    assert count(1, "dataset 58", "datasets 58") == "1 dataset 58"
    assert count(3, "dataset 58", "datasets 58") == "3 datasets 58"
