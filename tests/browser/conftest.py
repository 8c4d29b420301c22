"""Session fixtures for the browser tests: one ``panel serve app`` subprocess and one headless
Chromium per session, a fresh browser context + page per test (pytest-playwright is not used: it
would try to find Playwright's own downloaded browsers, which cannot be fetched here).

These tests never skip in CI (``CI`` set to anything but ''/0/false): a missing Chromium, a missing
Playwright or a missing dashboard is a failure there, and any skip of a ``browser`` test is turned
into a failure by ``pytest_runtest_makereport`` below.  Locally they skip with the reason.
"""

from __future__ import annotations

import contextlib
import re
from dataclasses import dataclass

import pytest

from stm_vis_testkit import browser as bh


def _unavailable(reason: str):
    if bh.in_ci():
        pytest.fail(f"browser tests cannot run in CI: {reason}", pytrace=False)
    pytest.skip(reason)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    setattr(item, f"rep_{report.when}", report)
    if report.skipped and bh.in_ci() and item.get_closest_marker("browser") is not None:
        report.outcome = "failed"
        report.longrepr = f"browser tests must not skip in CI, but this one skipped: {report.longrepr}"


@pytest.fixture(scope="package")
def chromium_path() -> str:
    path = bh.chromium_executable()
    if path is None:
        _unavailable(
            "Chromium not found (looked at $STM_VIS_CHROMIUM, /usr/bin/chromium, PATH); "
            "install it with `apt-get install -y chromium`"
        )
    return path


# Package scope, not session: Playwright's sync API keeps an asyncio loop running in the main
# thread while it is open, and the deploy tests that run after this folder need asyncio.run().
@pytest.fixture(scope="package")
def playwright_instance():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:  # pragma: no cover - depends on the environment
        _unavailable(f"playwright is not installed ({exc}); pip install -e '.[test]'")
    with sync_playwright() as pw:
        yield pw


@pytest.fixture(scope="package")
def browser(playwright_instance, chromium_path):
    b = bh.launch_chromium(playwright_instance, chromium_path)
    yield b
    b.close()


@pytest.fixture(scope="package")
def dashboard_server():
    if not (bh.APP_DIR / "main.py").is_file():
        _unavailable(f"the dashboard {bh.APP_DIR}/main.py does not exist")
    server = bh.PanelServer(app_dir=bh.APP_DIR)
    try:
        server.start()
    except Exception:
        server.stop()
        raise
    yield server
    server.stop()


#: Every test starts from this paper case (one uniform 6-stage design, one curve, compare off):
#: choosing a preset sets every control, so it is a full reset in one or two updates.
BASE_PRESET = "viton"


@dataclass
class Dashboard:
    """The open dashboard page and what it logged."""

    page: object
    console: bh.ConsoleLog
    url: str
    context: object = None
    allow_console_errors: bool = False
    errors_seen: int = 0  # console errors before the current test

    def change(self, action, **kw) -> dict:
        """Run ``action`` (an accepted design change) and wait until every view has drawn it."""
        return bh.wait_for_revision(self.page, action, **kw)

    def refuse(self, action, **kw) -> dict:
        """Run ``action`` (an input that must be refused) and wait until the refusal is counted."""
        return bh.wait_for_refusal(self.page, action, **kw)

    def status(self) -> dict:
        return bh.status(self.page)

    def source(self, name: str) -> dict | None:
        return bh.source_data(self.page, name)

    def sources(self):
        return bh.column_data_sources(self.page)

    def plotly(self, selector: str = ".plot-surface3d .js-plotly-plot"):
        return bh.plotly_figure(self.page, selector)

    def new_errors(self) -> list[str]:
        return self.console.errors()[self.errors_seen:]


def _safe_name(nodeid: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", nodeid)[-150:]


def _open(browser, server) -> Dashboard:
    ctx = bh.new_context(browser)
    page = ctx.new_page()
    page.set_default_timeout(30_000)
    console = bh.ConsoleLog(page)
    bh.open_dashboard(page, server.url)
    return Dashboard(page=page, console=console, url=server.url, context=ctx)


def _open_or_explain(browser, server) -> Dashboard:
    try:
        return _open(browser, server)
    except Exception as exc:  # noqa: BLE001 - explain with the server's side of the story
        raise RuntimeError(
            f"the dashboard did not open at {server.url}: {str(exc).splitlines()[0]}\n"
            f"--- end of {server.log_path} ---\n{server.log_text(3000)}"
        ) from None


@pytest.fixture(scope="package")
def shared_dashboard(browser, dashboard_server):
    """One page for the whole session: a dashboard session costs 10-25 s to open on 2 cores.

    If the page cannot be opened, every later test fails at once with the same explanation
    instead of waiting for its own timeout."""
    holder: dict = {"dash": None, "broken": None}
    try:
        holder["dash"] = _open_or_explain(browser, dashboard_server)
    except RuntimeError as exc:
        holder["broken"] = str(exc)
    yield holder
    if holder["dash"] is not None:
        holder["dash"].context.close()


@pytest.fixture
def dashboard(shared_dashboard, browser, dashboard_server, request):
    """The shared page, reset to BASE_PRESET; fails the test if the page logged errors meanwhile."""
    if shared_dashboard["broken"]:
        pytest.fail(shared_dashboard["broken"], pytrace=False)
    dash = shared_dashboard["dash"]
    try:
        healthy = not dash.page.is_closed() and bh.status(dash.page)["busy"] == "false"
    except Exception:  # noqa: BLE001 - a crashed or closed page
        healthy = False
    if not healthy:  # a previous test broke the page: start a new session
        with contextlib.suppress(Exception):
            dash.context.close()
        try:
            dash = shared_dashboard["dash"] = _open_or_explain(browser, dashboard_server)
        except RuntimeError as exc:
            shared_dashboard["broken"] = str(exc)
            pytest.fail(str(exc), pytrace=False)
    # Skip the reset when nothing was accepted since the last one and no refusal stands (read-only
    # tests); a standing refusal keeps its refused text in its entry until the preset answers it.
    if (dash.page.evaluate("() => window.__stmResetRevision") != bh.status(dash.page)["revision"]
            or bh.error_text(dash.page) is not None):
        bh.reset_to_preset(dash.page, BASE_PRESET)
        dash.page.evaluate("(r) => { window.__stmResetRevision = r; }", bh.status(dash.page)["revision"])
    bh.scroll_to_top(dash.page)
    dash.allow_console_errors = False
    dash.errors_seen = len(dash.console.errors())
    yield dash
    rep = getattr(request.node, "rep_call", None)
    if rep is not None and rep.failed:
        bh.ARTIFACTS_DIR.mkdir(exist_ok=True)
        stem = bh.ARTIFACTS_DIR / _safe_name(request.node.nodeid)
        with contextlib.suppress(Exception):  # the page may be gone; the failure itself is what matters
            dash.page.screenshot(path=f"{stem}.failure.png", full_page=True)
        (bh.ARTIFACTS_DIR / f"{stem.name}.console.txt").write_text(
            "\n".join(f"{k}: {t}" for k, t in dash.console.messages) + "\n" + "\n".join(dash.console.page_errors)
        )
    errors = [] if dash.allow_console_errors else dash.new_errors()
    if errors and rep is not None and rep.passed:
        pytest.fail("the page logged errors during this test:\n" + "\n".join(errors), pytrace=False)
