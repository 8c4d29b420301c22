"""Every user string is bounded before it is parsed, shown or logged."""

import logging
import math
import re
import time

import pytest

from stm_vis_app import coerce
from stm_vis_app.coerce import InputError
from stm_vis_app.safety import MAX_LOG_CHARS, bound_log_records
from stm_vis_app.session_state import SessionState

HUGE = "<" * 5_000_000  # what froze the old dashboard's worker for 24 s (a 5 MB string in a text box)


@pytest.mark.parametrize("part, name", [("view", "compare_n"), ("view", "trend_dampings"), ("design", "stiffness"),
                                        ("design", "preset"), ("view", "freq_range"), ("floor", "file_unit"),
                                        ("search", "criterion"), ("design", "masses")])
def test_a_huge_string_is_refused_unread_with_a_short_message(part, name):
    s = SessionState()
    t0 = time.perf_counter()
    assert not s.parts[part].submit(**{name: HUGE})
    seconds = time.perf_counter() - t0
    msg = s.parts[part].error
    assert len(msg) < 400, msg
    assert "5000000" in msg.replace(" ", "") or "characters" in msg  # says what it was, not the text
    assert re.search(r"at most \d+ characters", msg), msg  # and the limit it broke
    # 50 ms: far below what parsing, escaping or rendering 5 MB costs (seconds), far above a size check
    assert seconds < 0.05, seconds


def test_messages_quote_at_most_80_characters():
    typed = "1, 2, " + "x" * 500
    with pytest.raises(InputError) as info:
        coerce.number("K", typed, 1, 10)
    shown = str(info.value).split(": it takes")[0]
    assert len(shown) <= len("K cannot be ") + coerce.QUOTE_CHARS + 2  # the quotes around the text


def test_shown_is_printable_and_short():
    assert coerce.shown("a\x00b\nc") == "'a\ufffdb\ufffdc'"
    assert coerce.shown(b"12345") == "5 bytes"
    assert coerce.shown(list(range(1000))) == "a list of 1000 values"
    assert coerce.shown(float("nan")) == "NaN" and coerce.shown(None) == "(empty)"


def test_number_parsing():
    assert coerce.number("x", " 2.5e3 ", 0, 1e4) == 2500.0
    assert coerce.number("x", "\u22125", -10, 0) == -5.0  # a typographic minus sign
    assert coerce.number("n", "6", 1, 30, integer=True) == 6
    for bad in ("6.5", True, None, float("inf"), "nan", [1]):
        with pytest.raises(InputError):
            coerce.number("n", bad, 1, 30, integer=True)


def test_lists_are_bounded_before_their_items_are_read():
    with pytest.raises(InputError) as info:
        coerce.number_list("C values", list(range(10_000)), 0, 1e5, max_items=6)
    assert "10000 values" in str(info.value)


def test_log_records_are_truncated(caplog):
    logger = logging.getLogger("stm_vis.test")
    handler = logging.StreamHandler()
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        bound_log_records()
        record = logging.LogRecord("stm_vis.test", logging.ERROR, __file__, 1, "value %s", (HUGE,), None)
        for f in handler.filters:
            f.filter(record)
        assert len(record.getMessage()) < MAX_LOG_CHARS + 100
        try:
            raise ValueError(HUGE)
        except ValueError:
            import sys

            record = logging.LogRecord("stm_vis.test", logging.ERROR, __file__, 1, "failed", (), sys.exc_info())
        for f in handler.filters:
            f.filter(record)
        assert len(record.exc_text) < MAX_LOG_CHARS + 200
        logger.debug("not logged")
    finally:
        root.removeHandler(handler)


# -- numbers the page makes: 3 significant digits ------------------------------------------------

@pytest.mark.parametrize("x, rounded", [
    (10 ** 0.3, 2.0),  # a slider's position 0.3 → 1.9952623149688795 → 2
    (2 ** 0.5, 1.41),  # a preset's √2 Hz
    (1.7742957942003377e-05, 1.77e-05),  # a viton ring's mass from its torus volume
    (0.5011872336272722, 0.501),  # the frequency slider's 10**-0.3
    (81199.44575333172, 81200.0), (-3.14159, -3.14), (999.6, 1000.0),
    (0.0, 0.0), (math.inf, math.inf),
])
def test_round_sig(x, rounded):
    assert coerce.round_sig(x) == rounded


def test_round_sig_nan_stays_nan():
    assert math.isnan(coerce.round_sig(math.nan))


def test_readable_rounds_every_float_of_a_nested_value_and_nothing_else():
    data = {"a": 1.4142135623730951, "count": 3, "on": True, "label": "x", "items": [{"k": 81199.4}, 0.026], "none": None}
    assert coerce.readable(data) == {"a": 1.41, "count": 3, "on": True, "label": "x", "items": [{"k": 81200.0}, 0.026],
                                     "none": None}
    assert isinstance(coerce.readable(data)["count"], int) and coerce.readable((1.23456,)) == (1.23,)


@pytest.mark.parametrize("text, n", [("81200", 3), ("0.026", 2), ("1.77e-05", 3), ("1.4142135623730951", 17),
                                     ("0.5011872336272722", 16), ("1.50", 3), ("-5", 1), ("\u22125", 1), ("0", 1),
                                     ("abc", 0), ("", 0), ("4, 6", 0)])
def test_significant_digits(text, n):
    assert coerce.significant_digits(text) == n


def test_entry_text_reads_back_exactly():
    for x in (81200.0, 0.026, 1.77e-05, 1.4142135623730951, 6.89e10, -120.0, 3):
        assert float(coerce.entry_text(x)) == x
    assert coerce.entry_text(81200.0) == "81200" and coerce.entry_text(None) == ""
    # large whole numbers with a short exponent, as the page writes its bounds (1e7 and up)
    assert [coerce.entry_text(x) for x in (5e6, 1e7, 6.89e10, -1e8)] == ["5000000", "1e7", "6.89e10", "-1e8"]


def test_real_reads_text_and_numbers_and_names_what_is_no_number():
    assert coerce.real("K", " 5e4 ", "a number") == 5e4 and coerce.real("K", "\u22123", "a number") == -3.0
    assert coerce.real("K", 2, "a number") == 2.0 and math.isinf(coerce.real("K", "1e999", "a number"))
    for bad in ("abc", "", None, True, [1.0], "x" * 5000):
        with pytest.raises(InputError) as e:
            coerce.real("K", bad, "a number")
        assert str(e.value).startswith("K cannot be") and len(str(e.value)) < 200
    # a number out of range is quoted as the number read: -3, not '-3'
    with pytest.raises(InputError, match=r"^K cannot be -3: it takes a number from 1 to 10\.$"):
        coerce.number("K", "-3", 1, 10)
