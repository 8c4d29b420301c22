"""The report opens from disk with the network cut off, and its plots render.

The file is made the way a user makes it (the command line on a saved design file), opened as
``file://`` in Chromium with every request other than that file aborted, and read: no console
error, no request but the file itself, six Bokeh plots drawn (each canvas holds more than a
blank background), the sections a reader looks for. The screenshot is kept in test-artifacts/.
"""

from __future__ import annotations

import pytest

from stm_vis_app import persistence
from stm_vis_app.cli import main as cli_main
from stm_vis_app.session_state import SessionState
from stm_vis_testkit import browser as bh

pytestmark = pytest.mark.browser

PLOTS = 6  # Bode magnitude and phase, spectra, cumulative rms, map, peak trend

#: Per canvas, the share of pixels that differ from the background once the plot is drawn: axes,
#: grid and one curve already take more than 1 % of a 900×300 px canvas; a blank one has 0.
MIN_INK = 0.01

_CANVASES_JS = """
() => {
  const out = [];
  const walk = (root) => {
    for (const e of root.querySelectorAll('*')) {
      if (e.tagName === 'CANVAS' && e.width > 100 && e.height > 100) out.push(e);
      if (e.shadowRoot) walk(e.shadowRoot);
    }
  };
  walk(document);
  return out.map((c) => {
    const ctx = c.getContext('2d');
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let ink = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0 && (d[i] < 240 || d[i + 1] < 240 || d[i + 2] < 240)) ink++;
    return {w: c.width, h: c.height, ink: ink / (c.width * c.height)};
  });
}
"""


def make_report(tmp_path):
    state = SessionState()
    state.apply_preset("fig6")
    assert state.pin_current("paper's Fig. 6 stack")
    assert state.design.submit(n=4)
    design = tmp_path / "design.json"
    design.write_text(persistence.to_json(state), encoding="utf-8")
    out = tmp_path / "report.html"
    assert cli_main(["report", str(design), "-o", str(out)]) == 0
    return out


def test_the_report_renders_from_disk_without_network(browser, tmp_path):
    path = make_report(tmp_path)
    ctx = bh.new_context(browser, {"width": 1280, "height": 900})
    requests = []

    def route(r):
        requests.append(r.request.url)
        if r.request.url == path.as_uri():
            r.continue_()
        else:
            r.abort()

    ctx.route("**/*", route)
    try:
        page = ctx.new_page()
        console = bh.ConsoleLog(page)
        page.goto(path.as_uri(), wait_until="load")
        page.wait_for_function("() => window.Bokeh && Bokeh.documents.length === 1 && Bokeh.documents[0].is_idle",
                               timeout=30_000)
        page.wait_for_function(f"() => ({_CANVASES_JS})().filter((c) => c.ink > {MIN_INK}).length >= {PLOTS}",
                               timeout=30_000)
        canvases = page.evaluate(_CANVASES_JS)
        assert len([c for c in canvases if c["ink"] > MIN_INK]) >= PLOTS, canvases
        assert requests == [path.as_uri()], requests
        assert console.errors() == [], console.errors()
        text = page.inner_text("main")
        for heading in ("Key numbers", "Bode view", "Designs side by side", "Noise budget", "The paper says", "Every input"):
            assert heading in text, heading
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        page.screenshot(path=str(bh.ARTIFACTS_DIR / "report-offline.png"), full_page=True, animations="disabled")
    finally:
        ctx.close()
