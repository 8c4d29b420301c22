"""The 3D surface is drawn by WebGL (SwiftShader here), shows the right data, reads in N/m and Hz,
and has its relief: lighting, iso-dB and constant-K contour lines and a floor."""

from __future__ import annotations

import io
import math
import re

import numpy as np
import pytest

from stm_vis_testkit import browser as bh
from tests.browser import reference_model as ref
from tests.browser.test_browser_screenshots import compare_with_reference

pytestmark = pytest.mark.browser

#: The scene's floor (stm_vis_app/views/surface_map.py FLOOR_DB), restated: a test of the number
#: the page shows, not of the constant.
FLOOR_DB = -200.0

#: What the page hands plotly for the surface: the trace's lighting, contours, colour limits and
#: hover text, and the scene's axes and camera.
TRACE_JS = """(gd) => { const t = gd.data[0], s = gd.layout.scene;
  return {lighting: t.lighting, lightposition: t.lightposition, contours: t.contours, cmin: t.cmin, cmax: t.cmax,
          text: t.text, hovertemplate: t.hovertemplate, zaxis: s.zaxis, xaxis: s.xaxis, yaxis: s.yaxis,
          eye: s.camera.eye}; }"""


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


def _trace(dashboard) -> dict:
    return dashboard.page.locator(".plot-surface3d .js-plotly-plot").first.evaluate(TRACE_JS)


_MINUS = "\u2212"


def _db(text: str) -> float:
    """The dB of a hover text's last line: '−123.4 dB' or '−312.0 dB (below the scene: drawn at −200.0 dB)'."""
    m = re.match(rf"([{_MINUS}-]?[0-9.]+) dB", text.split("<br>")[-1])
    assert m, text
    return float(m.group(1).replace(_MINUS, "-"))


def test_surface_data_is_the_top_stage_over_k_and_f(dashboard):
    fig = dashboard.plotly()
    trace = fig["data"][0]
    assert trace["type"] == "surface"
    k, f, z = bh.surface_grid(fig)
    assert z.shape == (f.size, k.size) and k.size >= 150 and f.size >= 300  # the dashboard's surface: >= 150 K x 300 f
    t = _trace(dashboard)
    # The paper's viton stack goes below the floor at 10 kHz (the reference says so), so the floor
    # is FLOOR_DB: deeper values are drawn on it, and the hover says their true value.
    assert t["cmin"] == FLOOR_DB
    for i in (0, k.size // 2, k.size - 1):  # every element at K = k[i]
        expected = ref.stage_db(ref.uniform(6, 0.03, k[i], 3.5), f)
        what = f"surface at K = {k[i]:.4g} N/m"
        # 0.05 dB: the 16-bit codes' half step over this grid's whole −3000 … +40 dB range is
        # ~0.023 dB (stm_vis_app/encoding.py), plus assert_curve_matches's own 0.02 dB
        ref.assert_curve_matches(f, z[:, i], np.maximum(expected, FLOOR_DB), atol_db=0.05, what=what + " (drawn)")
        shown = np.array([_db(t["text"][j][i]) for j in range(f.size)])
        # 0.1 dB: the hover shows one decimal (0.05) on top of the 0.05 dB above
        ref.assert_curve_matches(f, shown, expected, atol_db=0.1, what=what + " (hover)")
    assert (ref.stage_db(ref.uniform(6, 0.03, k[-1], 3.5), f) < FLOOR_DB).any()  # the floor is used here


def _si(text: str) -> float:
    """'1.23 kN/m' / '456 Hz' -> 1230 / 456 (the hover's SI prefixes)."""
    m = re.fullmatch(r"([0-9.]+) ([kMG]?)(N/m|Hz)", text.strip())
    assert m, text
    return float(m.group(1)) * {"": 1.0, "k": 1e3, "M": 1e6, "G": 1e9}[m.group(2)]


def _tick(text: str) -> float:
    """'100k' -> 1e5 (the scene's tick labels)."""
    m = re.fullmatch(r"([0-9.]+)([kMG]?)", text)
    assert m, text
    return float(m.group(1)) * {"": 1.0, "k": 1e3, "M": 1e6, "G": 1e9}[m.group(2)]


def test_surface_hover_reads_in_newtons_per_metre_and_hertz(dashboard):
    fig = dashboard.plotly()
    k, f, z = bh.surface_grid(fig)
    trace = _trace(dashboard)
    text = trace["text"]
    assert len(text) == f.size and len(text[0]) == k.size
    assert trace["hovertemplate"].startswith("%{text}") and "10^" not in trace["hovertemplate"]
    below = 0
    for j, i in ((0, 0), (f.size // 3, k.size // 2), (f.size - 1, k.size - 1), (f.size - 1, 0)):
        kk, ff, db = text[j][i].split("<br>")
        assert kk.startswith("K = ") and ff.startswith("f = ")
        # shown to 3 significant digits
        assert math.isclose(_si(kk[4:]), k[i], rel_tol=5e-3), (kk, k[i])
        assert math.isclose(_si(ff[4:]), f[j], rel_tol=5e-3), (ff, f[j])
        if z[j, i] > trace["cmin"]:  # above the floor: the drawn value, to one decimal
            assert db == f"{z[j, i]:.1f} dB".replace("-", _MINUS), (db, z[j, i])
        else:  # on the floor: the true value, and a word that it is drawn higher
            below += 1
            assert db.endswith(f"(below the scene: drawn at {trace['cmin']:.1f} dB)".replace("-", _MINUS)), db
            assert _db(db) < trace["cmin"], db
    assert below >= 1  # the stiffest K at 10 kHz lies below the floor
    # the scene's axes say their units, and the ticks are values in those units (1k, 10k, not 3, 4)
    for axis, title, grid in (("xaxis", "K [N/m]", k), ("yaxis", "f [Hz]", f)):
        a = trace[axis]
        assert a["title"]["text"] == title
        values = [_tick(s) for s in a["ticktext"]]
        np.testing.assert_allclose(np.log10(values), a["tickvals"], rtol=0, atol=1e-9)  # each label at its value
        assert grid[0] * (1 - 1e-6) <= min(values) and max(values) <= grid[-1] * (1 + 1e-6)
        assert 3 <= len(values) <= 8, a["ticktext"]  # few enough not to collide
    assert "10k" in trace["xaxis"]["ticktext"] and "1k" in trace["yaxis"]["ticktext"]


def test_surface_has_lighting_contours_and_a_floor(dashboard):
    t = _trace(dashboard)
    k, f, z = bh.surface_grid(dashboard.plotly())
    # lighting for relief: less ambient light than plotly's default 0.8, so the faces of the peaks shade
    light = t["lighting"]
    assert light["ambient"] < 0.8 and light["diffuse"] >= 0.5 and light["specular"] <= 0.2, light
    assert set(t["lightposition"]) == {"x", "y", "z"} and t["lightposition"]["z"] > 0  # from above
    c = t["contours"]
    # iso-dB lines every 20 dB over the drawn range; the paper's −120 dB goal is one of them
    zc = c["z"]
    assert zc["show"] and zc["size"] == 20 and not zc["highlight"]
    assert t["cmin"] < zc["start"] <= t["cmin"] + 20 and zc["end"] == t["cmax"]
    assert zc["start"] <= -120 <= zc["end"] and (-120 - zc["start"]) % 20 == 0
    # the Bode curve of every decade of K: K = 1, 10, ..., 1e5 N/m (x holds log10 K)
    xc = c["x"]
    assert xc["show"] and xc["size"] == 1 and (xc["start"], xc["end"]) == (0, 5), xc
    assert not c["y"].get("show", False)
    # the floor: nothing drawn below it, a little room under it, and no dB tick where the z and f
    # axes meet (its label collided with the f axis's first tick)
    assert z.min() == pytest.approx(t["cmin"], abs=1e-3) and z.max() == pytest.approx(t["cmax"], abs=0.05)
    lo, hi = t["zaxis"]["range"]
    span = t["cmax"] - t["cmin"]
    assert lo < t["cmin"] and hi > t["cmax"] and (t["cmin"] - lo) < 0.05 * span
    assert t["zaxis"]["tickvals"] and min(t["zaxis"]["tickvals"]) > t["cmin"] + 0.1 * span


#: The 3D card as a person sees it: the paper's Fig. 4(a) case (C = 1 N·s/m: the sharpest ridges)
#: on a desktop, and Fig. 4(b) in a phone's card (the camera steps back so the axes fit).
SURFACE_CASES = {"surface3d-fig4a-1400": ("fig4a", {"width": 1400, "height": 900}, False),
                 "surface3d-fig4b-phone": ("fig4b", {"width": 390, "height": 844}, True)}


@pytest.mark.parametrize("case", list(SURFACE_CASES))
def test_screenshot_of_the_3d_surface_matches_reference(browser, dashboard_server, case):
    preset, viewport, mobile = SURFACE_CASES[case]
    ctx, page, console = bh.open_case_page(browser, dashboard_server.url, preset, viewport=viewport, mobile=mobile)
    try:
        host = page.locator(".plot-surface3d").first
        host.scroll_into_view_if_needed()
        page.locator(".plot-surface3d .js-plotly-plot .gl-container canvas").first.wait_for(state="visible")
        gd = page.locator(".plot-surface3d .js-plotly-plot").first
        page.wait_for_function("(gd) => gd.data && gd.data[0] && gd.data[0].z && gd.data[0].z.length > 0",
                               arg=gd.element_handle(), polling=100)
        eye = gd.evaluate("(gd) => gd.layout.scene.camera.eye")
        width = host.bounding_box()["width"]
        if width < 480:  # a narrow card: the camera stands further back than on a desktop's 490 px card
            assert math.hypot(eye["x"], eye["y"], eye["z"]) > 1.1 * math.hypot(1.6, 1.9, 0.8), (width, eye)
        bh.settle_for_screenshot(page)
        host.scroll_into_view_if_needed()
        actual = host.screenshot(animations="disabled", caret="hide")
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
    bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
    (bh.ARTIFACTS_DIR / f"{case}.png").write_bytes(actual)  # to look at, pass or fail
    compare_with_reference(actual, case)
