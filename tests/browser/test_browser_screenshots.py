"""The Fig. 2, Fig. 4(b) and Fig. 6 preset cases look like the committed reference images.

References live in tests/browser/reference/<case>.png. After an intended visual change, look at
the new images and refresh them with

    STM_VIS_UPDATE_SNAPSHOTS=1 .venv/bin/pytest tests/browser -k screenshot

(refused when CI is set: CI must compare, never write). On a mismatch the actual image and a diff
image (differing pixels in red) are kept in test-artifacts/.
"""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh

pytestmark = pytest.mark.browser

CASES = ("fig2", "fig4b", "fig6")

# Tolerance.  PIXEL_THRESHOLD is pixelmatch's per-pixel YIQ colour distance (0..1) below which two
# pixels count as equal; 0.1 is pixelmatch's default and absorbs the sub-visible colour rounding of
# font antialiasing and of Skia's and SwiftShader's rasterisers (pixelmatch also skips pixels it
# classifies as antialiasing).  MAX_DIFF_FRACTION bounds the pixels that may still differ.
# Measured on this machine (fresh sessions, presets in another order than the references were
# made): 0 differing pixels at threshold 0.1 and <= 3 at threshold 0 -- the 3D surface is drawn
# by WebGL on SwiftShader (CPU), whose triangle edges are not guaranteed bit-identical, and text
# may land a pixel off under another machine's font hinting.  0.1 % of 1400x1700 is 2 380 pixels:
# a moved curve, a changed axis range, a re-laid-out card or a missing plot differs by far more
# (leaving a preset hides "The paper says": 9 % of the pixels), while one changed digit of a key
# number (~150 px) may pass -- the numbers are asserted exactly by the other tests.
PIXEL_THRESHOLD = 0.1
MAX_DIFF_FRACTION = 0.001

#: The page as a person sees it on each size of screen (the paper's Fig. 6 case): a desktop, a
#: 1024 px laptop and a phone in portrait with mobile emulation (meta viewport honoured).
SCREENS = {"desktop-1400x900": ({"width": 1400, "height": 900}, False),
           "laptop-1024x768": ({"width": 1024, "height": 768}, False),
           "phone-390x844": ({"width": 390, "height": 844}, True)}


@pytest.mark.parametrize("case_id", CASES)
def test_screenshot_preset_matches_reference(browser, dashboard_server, case_id):
    # A fresh session per picture, opened at the preset (?preset=...) in a context that already
    # has the screenshot viewport: what other tests did to the shared page cannot show here.
    ctx, page, console = bh.open_case_page(browser, dashboard_server.url, case_id)
    try:
        actual = bh.capture(page, full_page=False)
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
    compare_with_reference(actual, case_id)


@pytest.mark.parametrize("screen", list(SCREENS))
def test_screenshot_at_every_screen_size_matches_reference(browser, dashboard_server, screen):
    viewport, mobile = SCREENS[screen]
    ctx, page, console = bh.open_case_page(browser, dashboard_server.url, "fig6", viewport=viewport, mobile=mobile)
    try:
        actual = bh.capture(page, full_page=False)
        assert console.errors() == [], console.errors()
    finally:
        ctx.close()
    bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
    (bh.ARTIFACTS_DIR / f"screen-{screen}.png").write_bytes(actual)  # to look at, pass or fail
    compare_with_reference(actual, f"screen-{screen}")


def compare_with_reference(actual: bytes, case_id: str) -> None:
    bh.match_reference(actual, f"{case_id}.png", artifact=f"screenshot-{case_id}", threshold=PIXEL_THRESHOLD,
                       max_fraction=MAX_DIFF_FRACTION)
