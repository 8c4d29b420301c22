"""The 3D surface is drawn by WebGL (SwiftShader here) and shows the right data."""

from __future__ import annotations

import io

import pytest

from stm_vis_testkit import browser as bh
from tests.browser import reference_model as ref

pytestmark = pytest.mark.browser


def test_surface_renders_with_webgl(dashboard):
    page = dashboard.page
    host = page.locator(".plot-surface3d").first
    host.scroll_into_view_if_needed()
    canvas = page.locator(".plot-surface3d .js-plotly-plot .gl-container canvas").first
    canvas.wait_for(state="visible")
    bh.wait_for_quiet(page, quiet_ms=300)
    box = canvas.bounding_box()
    assert box and box["width"] > 200 and box["height"] > 200, box
    png = page.screenshot(clip=box, animations="disabled")
    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("RGB")
    assert img.size[0] > 200 and img.size[1] > 200, img.size
    # Non-blank: a drawn surface covers a good part of the scene with many Viridis colours.
    assert bh.nonblank_fraction(png) > 0.10, "the WebGL scene is (nearly) blank"
    colours = img.quantize(colors=256, method=Image.Quantize.FASTOCTREE).getcolors(256) or []
    assert len([c for c in colours if c[0] > 20]) > 30, "too few colours for a colour-mapped surface"


def test_surface_data_is_the_top_stage_over_k_and_f(dashboard):
    fig = dashboard.plotly()
    trace = fig["data"][0]
    assert trace["type"] == "surface"
    k, f, z = bh.surface_grid(fig)
    assert z.shape == (f.size, k.size) and k.size >= 150 and f.size >= 300  # the dashboard's surface: >= 150 K x 300 f
    for i in (0, k.size // 2, k.size - 1):  # every element at K = k[i]
        expected = ref.stage_db(ref.uniform(6, 0.03, k[i], 3.5), f)
        ref.assert_curve_matches(f, z[:, i], expected, atol_db=0.05, what=f"surface at K = {k[i]:.4g} N/m")


def _si(text: str) -> float:
    """'1.23 kN/m' / '456 Hz' -> 1230 / 456 (the hover's SI prefixes)."""
    import re

    m = re.fullmatch(r"([0-9.]+) ([kMG]?)(N/m|Hz)", text.strip())
    assert m, text
    return float(m.group(1)) * {"": 1.0, "k": 1e3, "M": 1e6, "G": 1e9}[m.group(2)]


def test_surface_hover_reads_in_newtons_per_metre_and_hertz(dashboard):
    import math

    fig = dashboard.plotly()
    k, f, _ = bh.surface_grid(fig)
    trace = dashboard.page.locator(".plot-surface3d .js-plotly-plot").first.evaluate(
        "(gd) => ({text: gd.data[0].text, hovertemplate: gd.data[0].hovertemplate})")
    text = trace["text"]
    assert len(text) == f.size and len(text[0]) == k.size
    assert "%{text}" in trace["hovertemplate"] and "10^" not in trace["hovertemplate"]
    for j, i in ((0, 0), (f.size // 3, k.size // 2), (f.size - 1, k.size - 1)):
        kk, ff = text[j][i].split("<br>")
        assert kk.startswith("K = ") and ff.startswith("f = ")
        # shown to 3 significant digits
        assert math.isclose(_si(kk[4:]), k[i], rel_tol=5e-3), (kk, k[i])
        assert math.isclose(_si(ff[4:]), f[j], rel_tol=5e-3), (ff, f[j])
    # the scene's axes say their units, and the ticks are values in those units (1k, 10k, not 3, 4)
    scene = fig["layout"]["scene"]
    assert scene["xaxis"]["title"]["text"] == "K [N/m]" and scene["yaxis"]["title"]["text"] == "f [Hz]"
    assert "10k" in scene["xaxis"]["ticktext"] and "1k" in scene["yaxis"]["ticktext"]
