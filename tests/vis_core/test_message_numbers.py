"""Numbers in vis_core's messages and descriptions in their odd cases: sizes in bytes, very small
and very large values, a stiffness above 10⁴ (where ``:.4g`` wrote 8.12e+04). The expected texts
are written out by hand, never recomputed with the code under test."""

from __future__ import annotations

import pytest

import vis_core as vc
from vis_core.springs import CoilSpring
from vis_core.wording import byte_count, data_size, size_and_limit


@pytest.mark.parametrize(("n", "text"), [
    (0, "0 bytes"), (1, "1 byte"), (999, "999 bytes"), (1000, "1 kB"), (1499, "1.5 kB"), (999_499, "999 kB"),
    (999_999, "1 MB"),  # rounds up into the next unit, never '1000 kB'
    (1_048_576, "1.05 MB"), (2_100_000, "2.1 MB"), (3_000_000_000, "3 GB"),
])
def test_data_size(n, text):
    assert data_size(n) == text


def test_byte_count_is_grouped_and_agrees_with_its_noun():
    assert byte_count(1) == "1 byte"
    assert byte_count(2_000_000) == "2,000,000 bytes"
    assert byte_count(999) == "999 bytes"


def test_a_size_just_over_its_limit_is_told_in_full_bytes():
    assert size_and_limit(2_100_000, 2_000_000) == ("2.1 MB", "2 MB")
    # one byte over: '2 MB, the limit is 2 MB' would read as no reason at all
    assert size_and_limit(2_000_001, 2_000_000) == ("2,000,001 bytes", "2,000,000 bytes")
    assert size_and_limit(1_049_000, 1_048_576) == ("1,049,000 bytes", "1,048,576 bytes")


def test_a_floor_file_too_large_says_its_size_as_people_write_it():
    with pytest.raises(vc.DataFileError) as exc:
        vc.read_floor_spectrum(b"1, 1\n" * 420_000, max_bytes=2_000_000)
    assert "file too large: 2.1 MB, the limit is 2 MB" in str(exc.value), str(exc.value)
    assert "2100000" not in str(exc.value)


def test_a_spring_message_writes_a_tiny_wire_without_e_notation():
    with pytest.raises(vc.StackValueError) as exc:
        CoilSpring(wire_diameter_m=5e-5, coil_diameter_m=4e-5, active_turns=8)
    # what is valid, as the page shows it (the parameter=value part is the API's, as code spells it)
    assert exc.value.valid == "a mean coil diameter > the wire diameter 5×10⁻⁵ m", exc.value.valid


def test_a_spring_description_writes_its_stiffness_in_full():
    spring = CoilSpring(wire_diameter_m=2e-3, coil_diameter_m=12e-3, active_turns=3)
    text = spring.describe()
    assert "e+0" not in text and "e-0" not in text, text
    # K = G d⁴ / (8 D³ N_a) with music wire's G ≈ 81.7 GPa: 31 520 N/m to the 4 digits written
    # (':.4g' wrote it 3.152e+04)
    assert "K = 31520 N/m" in text, text


def test_a_rubber_without_a_name_is_labelled_by_its_constants():
    from vis_core import design_space as ds

    assert ds.rubber_label(ds.RubberProperties(8.12e4, 3.5)) == "K 81200 N/m, C 3.5 N·s/m, η 0"
    assert ds.rubber_label(ds.RubberProperties(1e6, 0.0, 1e-5)) == "K 1000000 N/m, C 0 N·s/m, η 1×10⁻⁵"
