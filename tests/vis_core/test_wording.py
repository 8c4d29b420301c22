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


# --- in_units: a value that rounds up across a unit boundary is written in the next unit --------

from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from vis_core.wording import in_units  # noqa: E402

LENGTHS = (("m", 1.0), ("mm", 1e-3), ("µm", 1e-6))
_SUPER = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")


def read_back(text: str, units) -> tuple[float, float]:
    """(the printed number, its unit's scale) of an in_units text such as '−1.2 mm'."""
    value, name = text.rsplit(" ", 1)
    value = value.replace("−", "-")
    if "×10" in value:
        mantissa, exponent = value.split("×10")
        value = f"{mantissa}e{exponent.translate(_SUPER)}"
    return float(value), dict(units)[name]


@pytest.mark.parametrize(("x", "text"), [
    (0.9995, "1 m"), (0.9994, "999 mm"), (0.99996e-3, "1 mm"), (-0.9995, "−1 m"), (1.0, "1 m"), (999e-3, "999 mm"),
    (2.5e-9, "0.0025 µm"),  # below the smallest unit: its unit, not a bigger one
    (2500.0, "2500 m"),  # above the largest: its unit (there is no bigger one to go to)
    (0.0, "0 µm"), (math.nan, "—"), (math.inf, "—"),
])
def test_in_units_goes_to_the_next_unit_when_the_number_rounds_up_to_it(x, text):
    assert in_units(x, LENGTHS) == text


@given(x=st.floats(min_value=1e-6, max_value=990.0, allow_nan=False, allow_infinity=False),
       digits=st.integers(min_value=2, max_value=5), negative=st.booleans())
def test_in_units_prints_a_number_under_1000_that_reads_back_within_its_rounding(x, digits, negative):
    # From the smallest unit up to 990 of the largest (which rounds under 1000 even to 2 digits;
    # beyond the largest unit there is none to go to), the number shown is in [1, 1000)
    # of its unit, and reads back within the rounding to `digits` significant digits: half a unit
    # of the last digit is at most 5×10^-digits of a number whose first digit is at least 1.
    # The 1e-12 beyond that is float noise of x/scale (a few ulps), not rounding.
    x = -x if negative else x
    shown, scale = read_back(in_units(x, LENGTHS, digits), LENGTHS)
    assert 1 <= abs(shown) < 1000, (x, shown)
    assert shown * scale == pytest.approx(x, rel=5 * 10.0 ** -digits + 1e-12)
