"""The page loads everything from its own server: a lab server often has no internet.

Panel writes its component stylesheets (theme CSS, the loading spinner's css/loading.css) with
its CDN address and rewrites them to the server only for what is in the page when it renders
(holoviz/panel#7073; stm_vis_app/compat.py). Every browser test already fails on an off-host
request (stm_vis_testkit.browser.ConsoleLog); this one walks every tab of a fresh page and moves
a slider, so each view, each tab's first build and a redraw have been requested.
"""

from __future__ import annotations

import pytest

from stm_vis_testkit import browser as bh
from tests.browser.test_floor_to_tip import TAB, open_tab

pytestmark = pytest.mark.browser


def test_the_detector_tells_off_host_from_local(dashboard_server):
    assert bh.is_off_host("https://cdn.holoviz.org/panel/1.9.4/dist/css/loading.css")
    assert bh.is_off_host("wss://example.org/app/ws")
    assert not bh.is_off_host(dashboard_server.url) and not bh.is_off_host("data:image/png;base64,AAAA")


def test_every_tab_and_a_redraw_load_only_from_this_server(dashboard_server, browser):
    with bh.dashboard_page(browser, dashboard_server.url) as (page, console):
        for tab in TAB:
            open_tab(page, tab)
        open_tab(page, "design")
        bh.wait_for_revision(page, lambda: bh.press_slider(page, "ctl-mass", "ArrowRight"))
        page.wait_for_timeout(500)  # requests a redraw's stylesheets would make start at once
        assert len(console.requests) > 10, console.requests  # the recorder saw the page load
        assert any("/static/" in u for u in console.requests)  # BokehJS and Panel's CSS, from the server
        assert console.off_host_requests == [], console.off_host_requests
        assert console.errors() == []
