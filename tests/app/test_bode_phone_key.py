"""The Bode view's legend on a phone: a list under the magnitude plot that names the same
curves as the canvas legend, drawn the same way (colour, dash), with user text escaped.

Which of the two a screen shows is decided in the browser (a media query and a CustomJS):
tests/browser/test_browser_layout.py checks that on a phone and a desktop.
"""

from __future__ import annotations

import re

import vis_core as vc
from stm_vis_app.views import bode


def canvas_legend(b) -> list[str]:
    """The canvas legend's shown labels, in its order (the stages' entry is one per stage)."""
    out = []
    for item in b.legend.items:
        if not item.visible:
            continue
        if getattr(item.label, "field", None) == "label":
            out += list(b.stage_src.data["label"])
        else:
            out.append(item.label.value)
    return out


def key_labels(b) -> list[str]:
    return [label for label, *_ in b.key_entries()]


def test_the_phone_key_names_what_the_canvas_legend_names(page):
    b = page.views["bode"]
    assert key_labels(b) == canvas_legend(b) == ["stage 6 (top), current design"]
    assert page.state.view.submit(stages=[1, 3], freq_range=(1.0, 1e5))  # the plates bend below 100 kHz
    assert page.state.view.submit(compare="n values", compare_n=[4, 8])
    labels = key_labels(b)
    assert labels == canvas_legend(b)
    assert labels[0].startswith("stage 6 (top)") and {"stage 1", "stage 3", "n = 4", "n = 8"} <= set(labels)
    assert labels[-1].startswith("model not valid >")
    # every entry is in the list the browser gets, in that order
    text = re.sub(r"<[^>]+>", "|", b.key.text)
    found = [t for t in text.split("|") if t]
    assert [t.replace("&gt;", ">") for t in found] == labels


def test_the_phone_key_draws_each_curve_as_the_plot_does(page):
    b = page.views["bode"]
    s = page.state.design.stack
    for i, label in enumerate(["a", "b", "c"]):
        assert page.state.pins.pin(s.with_stiffness(s.stiffnesses[0] * (1 + 0.2 * (i + 1))), label)
    assert page.state.view.submit(compare="pinned")
    entries = {label: (color, list(dash)) for label, color, dash, _ in b.key_entries()}
    drawn = {r.name: (r.glyph.line_color, list(r.glyph.line_dash)) for r in b.mag_lines if r.visible}
    assert [entries[x] for x in "abc"] == [drawn[x] for x in "abc"]
    assert [entries[x][0] for x in "abc"] == bode.PIN_COLORS[:3]
    dashes = re.findall(r'stroke-dasharray="([^"]*)"', b.key.text)
    assert len(set(dashes)) == 3  # the three pins, each its own dash (the top stage is solid: none)


def test_user_text_in_the_phone_key_is_escaped(page):
    s = page.state.design.stack
    assert page.state.pins.pin(s.with_stiffness(5e4), "<img src=x onerror=alert(1)>")
    assert page.state.view.submit(compare="pinned")
    text = page.views["bode"].key.text
    assert "<img" not in text and "&lt;img src=x onerror=alert(1)&gt;" in text


def test_the_phone_key_lists_a_measurement_as_points_and_the_invalid_range_as_a_band(page):
    b = page.views["bode"]
    assert page.state.view.submit(freq_range=(1.0, 1e5))
    m = vc.frequency_response(page.state.design.stack, [10.0, 100.0, 1000.0])

    class Measured:  # the fields show_measurement reads
        freq_hz = m.freq_hz
        magnitude = 10 ** (m.magnitude_db[0] / 20)
        has_phase = False
        label = "m"

    b.show_measurement(Measured, "floor.csv")
    kinds = {label: kind for label, _c, _d, kind in b.key_entries()}
    assert kinds["measured: floor.csv"] == "points"
    assert [k for label, k in kinds.items() if label.startswith("model not valid")] == ["band"]
    assert b.key.text.count("<circle") == 2 and b.key.text.count("<rect") == 1


def test_the_magnitude_plot_has_one_legend(page):
    # The other stages' entry (legend_field) goes into the named legend, not a second one.
    from bokeh.models import Legend

    assert page.state.view.submit(stages=[1, 2])
    assert list(page.views["bode"].mag.select(type=Legend)) == [page.views["bode"].legend]
