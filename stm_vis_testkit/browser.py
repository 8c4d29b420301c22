"""Shared machinery for driving the dashboard in headless Chromium.

Used by the browser tests (through ``tests/browser/conftest.py``), the deployment tests, by
``benchmarks/bench_latency.py`` and by ``scripts/make_screenshots.py``, so that all of them see the
page the same way: a ``panel serve`` subprocess on a free 127.0.0.1 port
(:class:`stm_vis_testkit.server.PanelServer`), Debian's Chromium (Playwright cannot download its
own here), a fixed 1400×900 viewport at device_scale_factor=1.

How we know the page has updated: BokehJS calls every ``Document.on_change`` callback for each
change event; events applied from the server carry ``sync === false`` (local widget edits carry
``sync === true``).  ``install_change_hook`` records the server-applied ones with
``performance.now()`` time stamps, and ``wait_for_update`` waits until at least one arrived after an
action and then until the document has been quiet for a short while (one user action can produce
several messages: widget echo, curve data, numbers, the plotly figure).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

from stm_vis_testkit.env import (
    APP_DIR,
    ARTIFACTS_DIR,
    REPO,
    chromium_executable,
    in_ci,
    require,
)
from stm_vis_testkit.server import PanelServer, free_port

__all__ = ["APP_DIR", "ARTIFACTS_DIR", "REPO_ROOT", "PanelServer", "chromium_executable", "free_port", "in_ci"]

REPO_ROOT = REPO
REFERENCE_DIR = REPO / "tests" / "browser" / "reference"
VIEWPORT = {"width": 1400, "height": 900}

CHROMIUM_ARGS = [
    "--no-sandbox",  # we run as root in a container without user namespaces
    "--enable-unsafe-swiftshader",  # WebGL on the CPU (plotly's 3D surface); Chrome >= 144 needs it
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    # Keep rendering deterministic and do not let a backgrounded page be throttled.
    "--font-render-hinting=none",
    "--disable-lcd-text",
    "--disable-renderer-backgrounding",
    "--disable-background-timer-throttling",
    "--disable-backgrounding-occluded-windows",
]


# --------------------------------------------------------------------------------------------
# The browser
# --------------------------------------------------------------------------------------------

def launch_chromium(playwright, executable: str | None = None):
    executable = executable or chromium_executable()
    if executable is None:
        raise RuntimeError(
            "Chromium not found: install Debian's browser (apt-get install -y chromium) "
            "or set STM_VIS_CHROMIUM=/path/to/chromium"
        )
    return playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS, headless=True)


def new_context(browser, viewport: dict | None = None, *, mobile: bool = False):
    """A context of ``viewport``; ``mobile`` emulates a phone (meta viewport honoured, touch)."""
    extra = {"is_mobile": True, "has_touch": True} if mobile else {}
    return browser.new_context(
        viewport=viewport or VIEWPORT,
        **extra,
        device_scale_factor=1,
        reduced_motion="reduce",
        color_scheme="light",
        locale="en-US",
        timezone_id="UTC",
    )


#: Hosts a test page may load from: the test server's (every server here binds 127.0.0.1).
LOCAL_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})


def is_off_host(url: str) -> bool:
    """True for a network address outside this machine (data:, blob: and about: are local)."""
    parts = urllib.parse.urlsplit(url)
    return parts.scheme in ("http", "https", "ws", "wss") and parts.hostname not in LOCAL_HOSTS


class ConsoleLog:
    """Collects console messages, uncaught page errors, failed requests and any request that
    leaves this machine (a lab server may have no internet: the page must load everything from
    its own server, so an off-host request is an error even when it happens to succeed)."""

    # Messages that are not errors of our app (none known yet; add with a reason).
    IGNORED: tuple[str, ...] = ()

    def __init__(self, page):
        self.messages: list[tuple[str, str]] = []
        self._errors: list[str] = []
        self.page_errors: list[str] = []
        self.failed_requests: list[str] = []
        self.requests: list[str] = []
        self.off_host_requests: list[str] = []
        page.on("request", self._on_request)
        page.on("console", self._on_console)
        page.on("pageerror", self._on_page_error)
        page.on("requestfailed", self._on_request_failed)

    def _on_console(self, m) -> None:
        self.messages.append((m.type, m.text))
        if m.type == "error" and not any(i in m.text for i in self.IGNORED):
            loc = m.location or {}
            where = f" ({loc.get('url', '')}:{loc.get('lineNumber', '')})" if loc.get("url") else ""
            self._errors.append(f"console.error: {m.text}{where}")

    def _on_page_error(self, e) -> None:
        text = f"{e.name}: {e.message}\n{e.stack or ''}"
        self.page_errors.append(text)
        self._errors.append(f"uncaught {text}")

    def _on_request(self, r) -> None:
        self.requests.append(r.url)
        if is_off_host(r.url):
            self.off_host_requests.append(r.url)
            self._errors.append(f"off-host request: {r.method} {r.url[:300]}")

    def _on_request_failed(self, r) -> None:
        self.failed_requests.append(f"{r.method} {r.url}: {r.failure}")
        self._errors.append(f"request failed: {r.method} {r.url} ({r.failure})")

    def errors(self) -> list[str]:
        """Console errors, uncaught exceptions, failed and off-host requests, in the order they happened."""
        return list(self._errors)

    def saw(self, fragment: str) -> bool:
        return any(fragment in text for _, text in self.messages)


_HOOK_JS = """
() => {
  if (window.__stm) return true;
  if (!(window.Bokeh && Bokeh.documents && Bokeh.documents.length)) return false;
  const st = window.__stm = {count: 0, last: performance.now(), events: [], keydown: [], plotly: []};
  Bokeh.documents[0].on_change((ev) => {
    if (ev.sync !== false) return;        // only changes applied from the server
    const t = performance.now();
    st.count += 1; st.last = t;
    const rec = {t, frame: null, attr: ev.attr || null,
                 type: ev.model ? ev.model.type : ev.constructor.name,
                 name: ev.model ? (ev.model.name || null) : null, id: ev.model ? ev.model.id : null};
    st.events.push(rec);
    // BokehJS repaints in an animation frame after the data change; the second frame callback
    // runs once that frame has been produced: our "redrawn" time stamp.
    requestAnimationFrame(() => requestAnimationFrame(() => { rec.frame = performance.now(); }));
    if (st.events.length > 4000) st.events.splice(0, 2000);
  });
  const stamp = (e) => st.keydown.push({t: performance.now(), kind: e.type, key: e.key || null});
  document.addEventListener('keydown', stamp, true);
  document.addEventListener('pointerup', stamp, true);
  return true;
}
"""


def install_change_hook(page) -> None:
    page.wait_for_function(_HOOK_JS, timeout=30_000)


_PLOTLY_HOOK_JS = """
(gd) => {
  if (gd.__stmHooked) return;
  gd.__stmHooked = true;
  gd.on('plotly_afterplot', () => {
    const rec = {t: performance.now(), frame: null};
    window.__stm.plotly.push(rec);
    window.__stm.last = Math.max(window.__stm.last, rec.t);
    requestAnimationFrame(() => requestAnimationFrame(() => { rec.frame = performance.now(); }));
  });
}
"""


def install_plotly_hook(page, selector: str = ".js-plotly-plot") -> None:
    """Record each ``plotly_afterplot`` of the plotly graph(s) matching ``selector``."""
    loc = page.locator(selector)
    loc.first.wait_for(state="attached")
    for i in range(loc.count()):
        loc.nth(i).evaluate(_PLOTLY_HOOK_JS)


def change_count(page) -> int:
    return page.evaluate("window.__stm.count")


def wait_for_quiet(page, quiet_ms: int = 300, timeout_ms: int = 20_000) -> None:
    """Wait until no server change arrived for ``quiet_ms`` and two animation frames have passed."""
    page.wait_for_function(
        "(q) => window.__stm && (performance.now() - window.__stm.last) > q",
        arg=quiet_ms, timeout=timeout_ms, polling=50,
    )
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


def wait_for_update(page, action, *, quiet_ms: int = 300, timeout_ms: int = 20_000):
    """Run ``action()``, wait for at least one server change, then for quiet. Returns the events."""
    before = change_count(page)
    n_events_before = page.evaluate("window.__stm.events.length")
    action()
    page.wait_for_function("(n) => window.__stm.count > n", arg=before, timeout=timeout_ms, polling=20)
    wait_for_quiet(page, quiet_ms=quiet_ms, timeout_ms=timeout_ms)
    return page.evaluate("(k) => window.__stm.events.slice(k)", n_events_before)


# --------------------------------------------------------------------------------------------
# The dashboard's own "update finished" protocol (app/README_TESTING.md): `.app-status-inner`
# carries data-revision (accepted design changes), data-errors (refused inputs), data-busy.
# --------------------------------------------------------------------------------------------

_DEEP_QUERY_JS = """
window.__stmDeepQuery = window.__stmDeepQuery || function (sel, root) {
  root = root || document;
  const hit = root.querySelector(sel);
  if (hit) return hit;
  for (const el of root.querySelectorAll('*')) {
    if (el.shadowRoot) { const r = window.__stmDeepQuery(sel, el.shadowRoot); if (r) return r; }
  }
  return null;
};
"""

STATUS_SELECTOR = ".app-status-inner"


def status(page) -> dict:
    """The data-* attributes of the dashboard's status element (ints where numeric)."""
    raw = page.locator(STATUS_SELECTOR).first.evaluate("(el) => Object.assign({}, el.dataset)")
    return {k: (int(v) if v.lstrip("-").isdigit() else v) for k, v in raw.items()}


def wait_for_revision(page, action, *, timeout_ms: int = 30_000, quiet_ms: int = 200) -> dict:
    """Run ``action`` (one design change), wait until the revision grew and no view is busy."""
    before = status(page)
    action()
    page.evaluate(_DEEP_QUERY_JS)
    try:
        page.wait_for_function(
            """(r0) => { const el = window.__stmDeepQuery('.app-status-inner');
                         return el && Number(el.dataset.revision) > r0 && el.dataset.busy === 'false'; }""",
            arg=before["revision"], timeout=timeout_ms, polling=25,
        )
    except Exception as exc:
        if "Timeout" not in type(exc).__name__:
            raise
        raise AssertionError(
            f"the dashboard accepted no change within {timeout_ms / 1000:g} s of the action "
            f"(status before {before}, now {status(page)}; error shown: {error_text(page)!r})"
        ) from None
    wait_for_quiet(page, quiet_ms=quiet_ms, timeout_ms=timeout_ms)
    return status(page)


def wait_for_refusal(page, action, *, timeout_ms: int = 30_000, quiet_ms: int = 200) -> dict:
    """Run ``action`` (an input the app must refuse), wait until data-errors grew."""
    before = status(page)
    action()
    page.evaluate(_DEEP_QUERY_JS)
    try:
        page.wait_for_function(
            """(e0) => { const el = window.__stmDeepQuery('.app-status-inner');
                         return el && Number(el.dataset.errors) > e0; }""",
            arg=before["errors"], timeout=timeout_ms, polling=25,
        )
    except Exception as exc:
        if "Timeout" not in type(exc).__name__:
            raise
        raise AssertionError(
            f"the dashboard did not refuse the input within {timeout_ms / 1000:g} s "
            f"(status before {before}, now {status(page)})"
        ) from None
    wait_for_quiet(page, quiet_ms=quiet_ms, timeout_ms=timeout_ms)
    return status(page)


def error_text(page) -> str | None:
    """Text of the visible error message (`.msg-error`), None when none is visible."""
    loc = page.locator(".msg-error")
    for i in range(loc.count()):
        if loc.nth(i).is_visible():
            return loc.nth(i).evaluate(_SHADOW_TEXT_JS)
    return None


#: Visible text of a Panel pane: its content lives in the host's shadow root, next to <style>s.
_SHADOW_TEXT_JS = """
(el) => {
  const root = el.shadowRoot || el;
  return Array.from(root.childNodes)
    .filter((n) => !['STYLE', 'LINK', 'SCRIPT'].includes(n.nodeName))
    .map((n) => (n.innerText !== undefined ? n.innerText : n.textContent)).join(' ').trim();
}
"""


def pane_text(page, selector: str) -> str:
    return page.locator(selector).first.evaluate(_SHADOW_TEXT_JS)


@contextlib.contextmanager
def dashboard_page(browser, url: str, viewport: dict | None = None, *, mobile: bool = False,
                   timeout_ms: int = 60_000):
    """The dashboard at ``url`` opened in a context of its own (``new_context``: no cookies, no
    storage, ``mobile`` for a phone), with a :class:`ConsoleLog` attached before it loads; yields
    ``(page, console)`` and closes the context on exit, whatever the test did."""
    ctx = new_context(browser, viewport, mobile=mobile)
    try:
        page = ctx.new_page()
        page.set_default_timeout(timeout_ms)
        console = ConsoleLog(page)
        open_dashboard(page, url, timeout_ms=timeout_ms)
        yield page, console
    finally:
        ctx.close()


def open_dashboard(page, url: str, *, timeout_ms: int = 60_000) -> None:
    """Load the page and wait until Bokeh rendered everything and the server has gone quiet."""
    page.goto(url, wait_until="load", timeout=timeout_ms)
    page.wait_for_function(
        "() => window.Bokeh && Bokeh.documents && Bokeh.documents.length > 0 && Bokeh.documents[0].is_idle",
        timeout=timeout_ms, polling=50,
    )
    install_change_hook(page)
    page.locator(STATUS_SELECTOR).first.wait_for(state="attached", timeout=timeout_ms)
    page.evaluate(_DEEP_QUERY_JS)
    page.wait_for_function(
        "() => { const el = window.__stmDeepQuery('.app-status-inner'); return el && el.dataset.busy === 'false'; }",
        timeout=timeout_ms, polling=50,
    )
    wait_for_quiet(page, quiet_ms=500, timeout_ms=timeout_ms)


# --------------------------------------------------------------------------------------------
# Reading what the page shows
# --------------------------------------------------------------------------------------------

SOURCES_JS = """
() => {
  const out = [];
  for (const m of Bokeh.documents[0].all_models) {
    if (m.type !== 'ColumnDataSource') continue;
    const data = {};
    for (const [k, v] of (m.data instanceof Map ? m.data.entries() : Object.entries(m.data))) {
      data[k] = Array.from(v, (x) => (typeof x === 'number' ? x : Number(x)));
    }
    out.push({id: m.id, name: m.name, tags: m.tags, data});
  }
  return out;
}
"""


def column_data_sources(page) -> list[dict]:
    """Every ColumnDataSource in the page as {id, name, tags, data: {column: [floats]}}."""
    return page.evaluate(SOURCES_JS)


SOURCE_BY_NAME_JS = """
(name) => {
  const m = Bokeh.documents[0].get_model_by_name(name);
  if (!m) return null;
  // Columns are arrays or typed arrays of numbers, strings, or (multi_line) arrays of arrays.
  const conv = (x) => (x === null || typeof x === 'number' || typeof x === 'string') ? x
    : (ArrayBuffer.isView(x) || Array.isArray(x)) ? Array.from(x, conv) : Number(x);
  const data = {};
  for (const [k, v] of (m.data instanceof Map ? m.data.entries() : Object.entries(m.data))) {
    data[k] = Array.from(v, conv);
  }
  return data;
}
"""


def source_data(page, name: str) -> dict | None:
    """Columns of the ColumnDataSource called ``name`` (None if there is none)."""
    return page.evaluate(SOURCE_BY_NAME_JS, name)


PLOTLY_JS = """
(gd) => ({
  data: (gd.data || []).map((t) => ({type: t.type, name: t.name || null,
    x: t.x ? Array.from(t.x).flat(Infinity).map(Number) : null,
    y: t.y ? Array.from(t.y).flat(Infinity).map(Number) : null,
    z: t.z ? Array.from(t.z, (row) => Array.from(row, Number)) : null})),
  layout: JSON.parse(JSON.stringify(gd.layout || {})),
})
"""


def plotly_figure(page, selector: str = ".js-plotly-plot") -> dict:
    return page.locator(selector).first.evaluate(PLOTLY_JS)


def surface_grid(fig: dict):
    """(K [N/m], f [Hz], z [dB] rows = f) of the dashboard's surface trace.  On a 'log' scene axis
    the trace holds K and f; on a linear one it holds log10(K), log10(f) (app/views/surface.py:
    plotly resamples unequal raw steps, so the app sends the uniform log10 grid)."""
    import numpy as np

    trace, scene = fig["data"][0], fig["layout"].get("scene", {})
    x, y = np.asarray(trace["x"], float), np.asarray(trace["y"], float)
    if scene.get("xaxis", {}).get("type") != "log":
        x = 10.0 ** x
    if scene.get("yaxis", {}).get("type") != "log":
        y = 10.0 ** y
    return x, y, np.asarray(trace["z"], float)


FREEZE_CSS = """
*, *::before, *::after {
  transition: none !important; animation: none !important; caret-color: transparent !important;
  scroll-behavior: auto !important;
}
"""


def scroll_to_top(page) -> None:
    """Scroll the window and every scrolled container (the template's main area) to the top."""
    page.evaluate(
        """() => { window.scrollTo(0, 0);
                   document.querySelectorAll('*').forEach((el) => { if (el.scrollTop) el.scrollTop = 0; }); }"""
    )


def settle_for_screenshot(page) -> None:
    """Park the mouse, remove focus and motion, wait for fonts, quiet and two frames."""
    page.mouse.move(0, 0)
    page.evaluate("() => document.activeElement && document.activeElement.blur && document.activeElement.blur()")
    page.add_style_tag(content=FREEZE_CSS)
    page.evaluate("() => document.fonts.ready")
    # plotly's responsive resize is debounced; force it so the scene has its final size now.
    page.evaluate(
        """async () => {
             const found = [];
             const walk = (root) => { root.querySelectorAll('*').forEach((el) => {
               if (el.classList && el.classList.contains('js-plotly-plot')) found.push(el);
               if (el.shadowRoot) walk(el.shadowRoot); }); };
             walk(document);
             if (window.Plotly) { for (const gd of found) { await window.Plotly.Plots.resize(gd); } }
           }"""
    )
    wait_for_quiet(page, quiet_ms=500)


# --------------------------------------------------------------------------------------------
# Image comparison
# --------------------------------------------------------------------------------------------

@dataclass
class ImageDiff:
    differing_pixels: int
    total_pixels: int
    size_matches: bool
    diff_image: object | None  # PIL.Image

    @property
    def fraction(self) -> float:
        return self.differing_pixels / self.total_pixels if self.total_pixels else 1.0


def compare_images(actual_png: bytes | Path, reference_png: bytes | Path, *, threshold: float) -> ImageDiff:
    """pixelmatch (YIQ distance ``threshold`` in 0..1, anti-aliased pixels not counted)."""
    from PIL import Image
    from pixelmatch.contrib.PIL import pixelmatch

    def _open(x):
        return Image.open(io.BytesIO(x) if isinstance(x, (bytes, bytearray)) else x).convert("RGBA")

    actual, reference = _open(actual_png), _open(reference_png)
    if actual.size != reference.size:
        return ImageDiff(actual.size[0] * actual.size[1], actual.size[0] * actual.size[1], False, None)
    diff = Image.new("RGBA", actual.size)
    n = pixelmatch(actual, reference, diff, threshold=threshold, includeAA=False)
    return ImageDiff(n, actual.size[0] * actual.size[1], True, diff)


#: Browser reference -> the README picture that shows it. The picture is the same bytes as the
#: reference (a picture a test made and a person looked at), so updating a reference updates it.
README_PICTURES = {
    "screen-desktop-1400x900.png": "docs/screenshot-dashboard.png",
    "screen-phone-390x844.png": "docs/screenshot-phone.png",
    "worked-example-vc-c.png": "docs/screenshot-worked-example.png",
}


def updating_snapshots() -> bool:
    """STM_VIS_UPDATE_SNAPSHOTS=1: screenshot tests write their references instead of comparing."""
    return os.environ.get("STM_VIS_UPDATE_SNAPSHOTS", "") not in ("", "0")


def match_reference(actual: bytes, reference: str, *, artifact: str, threshold: float, max_fraction: float) -> None:
    """Fail unless the screenshot ``actual`` matches ``REFERENCE_DIR/reference`` (pixelmatch colour
    ``threshold``; at most ``max_fraction`` of the pixels may differ, the caller says why).

    On a failure the screenshot and the diff are kept as test-artifacts/<artifact>.actual.png and
    .diff.png. With STM_VIS_UPDATE_SNAPSHOTS=1 (refused in CI) the reference, and the README
    picture that shows it, are written instead: look at them before committing."""
    import pytest

    path = REFERENCE_DIR / reference
    if updating_snapshots():
        if in_ci():
            pytest.fail("STM_VIS_UPDATE_SNAPSHOTS is refused in CI: references are written locally, "
                        "looked at, and committed", pytrace=False)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(actual)
        if reference in README_PICTURES:
            (REPO_ROOT / README_PICTURES[reference]).write_bytes(actual)
        return
    assert path.is_file(), (f"no reference image {path}; create it with STM_VIS_UPDATE_SNAPSHOTS=1 (not in CI), "
                            "look at it, commit it")
    diff = compare_images(actual, path, threshold=threshold)
    if diff.size_matches and diff.fraction <= max_fraction:
        return
    ARTIFACTS_DIR.mkdir(exist_ok=True)
    kept = ARTIFACTS_DIR / f"{artifact}.actual.png"
    kept.write_bytes(actual)
    msg = f"{reference}: kept {kept}"
    if diff.diff_image is not None:
        diff.diff_image.save(ARTIFACTS_DIR / f"{artifact}.diff.png")
        msg += f" and {artifact}.diff.png"
    if not diff.size_matches:
        from PIL import Image

        pytest.fail(f"{msg}; image size {Image.open(kept).size} differs from the reference's "
                    f"{Image.open(path).size}", pytrace=False)
    pytest.fail(f"{msg}; {diff.differing_pixels} pixels ({diff.fraction:.3%}) differ, tolerance "
                f"{max_fraction:.3%} at pixelmatch threshold {threshold}", pytrace=False)


def nonblank_fraction(png: bytes, background=(255, 255, 255)) -> float:
    """Fraction of pixels that differ from a flat background (and from fully transparent)."""
    from PIL import Image, ImageChops

    img = Image.open(io.BytesIO(png)).convert("RGB")
    bg = Image.new("RGB", img.size, background)
    diff = ImageChops.difference(img, bg).convert("L").point(lambda v: 255 if v > 16 else 0)
    hist = diff.histogram()
    return hist[255] / (img.size[0] * img.size[1])


# --------------------------------------------------------------------------------------------
# Driving the controls (css class names from app/README_TESTING.md)
# --------------------------------------------------------------------------------------------

def slider_values(page, css_class: str) -> list[float]:
    """The unformatted value(s) of a noUiSlider (aria-valuenow is rounded for display)."""
    v = page.locator(f".{css_class} .noUi-target").first.evaluate("(el) => el.noUiSlider.get(true)")
    return [float(x) for x in (v if isinstance(v, list) else [v])]


def slider_handle(page, css_class: str, handle: int = 0):
    return page.locator(f".{css_class} .noUi-handle").nth(handle)


def press_slider(page, css_class: str, key: str = "ArrowRight", handle: int = 0, times: int = 1) -> None:
    """Move a noUiSlider handle with the keyboard (each press is a release: value_throttled)."""
    h = slider_handle(page, css_class, handle)
    h.focus()
    for _ in range(times):
        h.press(key)


def entry_input(page, css_class: str):
    return page.locator(f".{css_class} input").first


def fill_entry(page, css_class: str, text: str) -> None:
    """Type ``text`` into a Panel text/number entry and commit it with Enter."""
    box = entry_input(page, css_class)
    box.click()
    box.fill(text)
    box.press("Enter")


def entry_value(page, css_class: str) -> str:
    return entry_input(page, css_class).input_value()


def select_option(page, css_class: str, value: str) -> None:
    page.locator(f".{css_class} select").first.select_option(value)


# --------------------------------------------------------------------------------------------
# Screenshots of a preset case (shared by the screenshot tests and scripts/make_screenshots.py)
# --------------------------------------------------------------------------------------------

#: Elements whose content is not part of the picture we compare (they are painted over in a flat
#: colour): the status line shows revision counters, which depend on how we got to the state.
SCREENSHOT_MASKS = (".app-status",)


def preset_labels() -> dict[str, str]:
    """{case id: label shown in the preset selector}.  Panel's Select sends labels, not ids, so
    the label is what we pick: the app's own short names (stm_vis_app/views/controls.py)."""
    from stm_vis_app.views.controls import preset_options

    return {cid: label for label, cid in preset_options().items()}


def current_preset(page) -> str:
    """The case id of the preset selector's current option."""
    label = page.locator(".ctl-preset select").first.evaluate("(el) => el.options[el.selectedIndex].text")
    by_label = {v: k for k, v in preset_labels().items()}
    if label not in by_label:
        raise AssertionError(f"unknown preset option {label!r}; known: {sorted(by_label)}")
    return by_label[label]


def choose_preset(page, case_id: str) -> None:
    page.locator(".ctl-preset select").first.select_option(label=preset_labels()[case_id])


def reset_to_preset(page, case_id: str) -> None:
    """Bring every control to paper case ``case_id``, even if that preset is already chosen
    (view settings such as the frequency range do not leave a preset): via 'custom'."""
    if current_preset(page) == case_id:
        wait_for_revision(page, lambda: choose_preset(page, "custom"))
    if current_preset(page) != case_id:
        wait_for_revision(page, lambda: choose_preset(page, case_id))
    scroll_to_top(page)


def show_preset(page, case_id: str) -> None:
    """Choose a paper case in the preset selector and wait until every view has drawn it."""
    if current_preset(page) == case_id:
        return
    wait_for_revision(page, lambda: choose_preset(page, case_id))


#: Viewport of the screenshot tests: tall enough for the Bode view, the map, the 3D surface and
#: the peak trend of the design tab at once (the template scrolls inside its main area, so a
#: "full page" screenshot would not show more than the viewport).
SCREENSHOT_VIEWPORT = {"width": 1400, "height": 1700}


def open_case_page(browser, server_url: str, case_id: str, viewport: dict | None = None, *, mobile: bool = False):
    """A fresh session opened straight at paper case ``case_id`` (the app syncs ``?preset=``
    from the URL) in a new context of ``viewport``: no earlier state, no resize, so layouts that
    depend on history (Bokeh colour-bar widths, plotly scene size) cannot leak into a picture.
    Returns (context, page, console); close the context when done."""
    ctx = new_context(browser, viewport or SCREENSHOT_VIEWPORT, mobile=mobile)
    page = ctx.new_page()
    page.set_default_timeout(60_000)
    console = ConsoleLog(page)
    open_dashboard(page, f"{server_url}?preset={case_id}")
    if current_preset(page) != case_id:
        raise AssertionError(f"opening {server_url}?preset={case_id} shows preset {current_preset(page)!r}")
    return ctx, page, console


def capture(page, *, viewport: dict | None = None, full_page: bool = True, masks=SCREENSHOT_MASKS) -> bytes:
    """A PNG of the settled page, at ``viewport`` if given (the previous one is restored after):
    no animations, hidden caret, mouse parked, fonts loaded, plots re-laid out and quiet."""
    previous = page.viewport_size
    if viewport and viewport != previous:
        page.set_viewport_size(viewport)
        # Bokeh and plotly re-lay out on resize; plotly's afterplot marks "quiet" too.
        page.wait_for_timeout(300)
    try:
        scroll_to_top(page)
        settle_for_screenshot(page)
        mask = [page.locator(m) for m in masks if page.locator(m).count()]
        return page.screenshot(full_page=full_page, animations="disabled", caret="hide",
                               mask=mask, mask_color="#888888", scale="css")
    finally:
        if viewport and viewport != previous:
            page.set_viewport_size(previous)
            page.wait_for_timeout(300)
            wait_for_quiet(page, quiet_ms=300)


# --------------------------------------------------------------------------------------------
# Reading the key numbers (`.key-numbers`: cards of label/value and a line with the design)
# --------------------------------------------------------------------------------------------

def key_numbers(page) -> dict[str, str]:
    """{label: displayed value} of the key-number cards."""
    return page.locator(".key-numbers").first.evaluate(
        """(el) => Object.fromEntries(Array.from((el.shadowRoot || el).querySelectorAll('.kn-card'), (c) => [
             c.querySelector('.kn-label').textContent.trim(), c.querySelector('.kn-value').textContent.trim()]))"""
    )



def design_line(page) -> dict:
    """The design as the key numbers state it: n, M, K, C, eta (uniform) or n and per_stage=True."""
    text = page.locator(".key-numbers .kn-sub").first.inner_text()
    out: dict = {"text": text}
    m = re.search(r"n = (\d+)", text)
    out["n"] = int(m.group(1)) if m else None
    out["per_stage"] = "per-stage" in text
    for key, pat in (("M", r"M = ([-+0-9.eE]+) kg"), ("K", r"K = ([-+0-9.eE]+) N/m"),
                     ("C", r"C = ([-+0-9.eE]+) N·s/m"), ("eta", r"η = ([-+0-9.eE]+)")):
        m = re.search(pat, text)
        out[key] = float(m.group(1)) if m else None
    m = re.search(r"preset (\S+)", text)
    out["preset"] = m.group(1) if m else None
    return out


def parse_hz(text: str) -> float:
    """'925 Hz' / '9.25 kHz' -> Hz; '—' -> nan."""
    t = text.replace("\u2009", " ").strip()
    if t in ("—", "-", ""):
        return float("nan")
    value, unit = t.split()
    return float(value) * {"Hz": 1.0, "kHz": 1e3, "MHz": 1e6}[unit]


@contextlib.contextmanager
def chromium_page(**context_options):
    """Headless Debian Chromium: yields (page, console messages, requested URLs)."""
    chromium = chromium_executable()
    require(chromium is not None, "chromium is not installed (apt-get install chromium, or set STM_VIS_CHROMIUM)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        require(False, "playwright is not installed (pip install playwright)")
    console: list[str] = []
    requests: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS, headless=True)
        try:
            context = browser.new_context(ignore_https_errors=True,
                                          viewport={"width": 1280, "height": 900},
                                          **context_options)
            page = context.new_page()
            page.on("console", lambda m: console.append(m.text))
            page.on("request", lambda r: requests.append(r.url))
            yield page, console, requests
        finally:
            browser.close()
