"""Helpers of the deployment tests (the fixtures are in conftest.py).

Everything listens on 127.0.0.1 (free ports), runs as child processes and is stopped at the
end of its fixture. Infrastructure tests (proxy, origins, entrypoint, load harness) serve a
*probe app* generated here into a temp dir, so that they test the deployment and not the
dashboard; the tests that need the dashboard itself serve app/ (``dashboard_dir``).

Missing tools fail under CI (env CI=true) and skip elsewhere: CI must never skip these.
"""

from __future__ import annotations

import contextlib
import os
import re
import ssl
import shutil
import subprocess
import textwrap
from pathlib import Path

import pytest


REPO = Path(__file__).resolve().parents[2]
APP_DIR = REPO / "app"
NGINX = shutil.which("nginx") or "/usr/sbin/nginx"
OPENSSL = shutil.which("openssl") or "/usr/bin/openssl"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
IN_CI = os.environ.get("CI", "").lower() in {"1", "true", "yes"}


def require(condition: bool, why: str) -> None:
    """Skip locally, but fail in CI, when a prerequisite is missing."""
    if condition:
        return
    if IN_CI:
        pytest.fail(f"CI must run this test, but: {why}", pytrace=False)
    pytest.skip(why)


def require_dashboard() -> Path:
    """app/, or the directory app named by STM_VIS_TEST_APP (e.g. a snapshot of a commit)."""
    app = Path(os.environ.get("STM_VIS_TEST_APP", APP_DIR))
    require((app / "main.py").is_file(), f"the dashboard {app}/main.py does not exist yet")
    return app


# The probe app: a slider whose value recomputes a line (a ColumnDataSource patch), the PID of
# the worker (to tell which process nginx chose), and a "heavy" button whose sweep either blocks
# the event loop (PROBE_HEAVY=blocking) or runs in a thread pool (PROBE_HEAVY=executor).
PROBE_MAIN = textwrap.dedent('''
    import asyncio, os, time
    from concurrent.futures import ThreadPoolExecutor

    import numpy as np
    import panel as pn
    from bokeh.models import ColumnDataSource
    from bokeh.plotting import figure

    pn.extension()
    EXECUTOR = pn.state.cache.setdefault("probe-executor", ThreadPoolExecutor(2))
    HEAVY_S = float(os.environ.get("PROBE_HEAVY_SECONDS", "3"))

    def sweep():
        a = np.random.default_rng(0).random((300, 300))
        end = time.perf_counter() + HEAVY_S
        n = 0
        while time.perf_counter() < end:
            np.linalg.solve(a + n * np.eye(300), a)
            n += 1
        return n

    f = np.logspace(0, 4, 400)
    slider = pn.widgets.FloatSlider(name="Probe stiffness", start=1, end=100, value=10,
                                    css_classes=["probe-slider"])
    source = ColumnDataSource(dict(x=f, y=np.zeros_like(f)))
    plot = figure(height=250, width=400)
    plot.line("x", "y", source=source)
    pid = pn.pane.Markdown(f"probe-pid-{os.getpid()}", css_classes=["probe-pid"])
    status = pn.pane.Markdown("idle", css_classes=["probe-status"])
    button = pn.widgets.Button(name="Heavy sweep", css_classes=["probe-heavy"])

    def update(event):
        source.data = dict(x=f, y=np.sin(f / event.new))

    async def heavy(event):
        if os.environ.get("PROBE_HEAVY", "executor") == "blocking":
            n = sweep()
        else:
            n = await asyncio.get_running_loop().run_in_executor(EXECUTOR, sweep)
        status.object = f"swept {n}"

    slider.param.watch(update, "value_throttled")
    button.on_click(heavy)
    pn.Column(slider, button, status, pid, pn.pane.Bokeh(plot)).servable(title="probe")
''')


def page_pid(html: str) -> int:
    match = re.search(r"probe-pid-(\d+)", html)
    assert match, "the probe page shows no worker PID"
    return int(match.group(1))



SITE_CONF = REPO / "deploy" / "nginx" / "stm-vis.conf"


def render_site_conf(upstream_ports: list[int], https_port: int, http_port: int,
                     cert: Path, key: Path) -> str:
    """deploy/nginx/stm-vis.conf with the test's ports and certificate (and nothing else)."""
    text = SITE_CONF.read_text()
    worker_lines = re.findall(r"^\s*server 127\.0\.0\.1:\d+ [^;]*;$", text, flags=re.M)
    assert len(worker_lines) >= 2, "stm-vis.conf should list at least two worker `server` lines"
    options = worker_lines[0].split(None, 2)[2]
    replacements = [
        (worker_lines[0] + "\n", "".join(f"    server 127.0.0.1:{p} {options}\n" for p in upstream_ports)),
        *((line + "\n", "") for line in worker_lines[1:]),
        ("    listen 80;\n", f"    listen 127.0.0.1:{http_port};\n"),
        ("    listen [::]:80;\n", ""),
        ("    listen 443 ssl;\n", f"    listen 127.0.0.1:{https_port} ssl;\n"),
        ("    listen [::]:443 ssl;\n", ""),
        ("/etc/ssl/stm-vis/fullchain.pem", str(cert)),
        ("/etc/ssl/stm-vis/privkey.pem", str(key)),
    ]
    for old, new in replacements:
        assert text.count(old) == 1, f"stm-vis.conf changed: expected one {old!r}"
        text = text.replace(old, new)
    return text


def nginx_main_conf(prefix: Path, site_conf: Path) -> str:
    """A top-level nginx.conf that keeps every file of this nginx inside ``prefix``."""
    return textwrap.dedent(f"""\
        worker_processes 1;
        pid {prefix}/nginx.pid;
        error_log {prefix}/error.log info;
        events {{ worker_connections 512; }}
        http {{
            access_log {prefix}/access.log;
            client_body_temp_path {prefix}/tmp/body;
            proxy_temp_path {prefix}/tmp/proxy;
            fastcgi_temp_path {prefix}/tmp/fastcgi;
            uwsgi_temp_path {prefix}/tmp/uwsgi;
            scgi_temp_path {prefix}/tmp/scgi;
            include {site_conf};
        }}
        """)


class Nginx:
    def __init__(self, prefix: Path, https_port: int, http_port: int, process: subprocess.Popen):
        self.prefix, self.https_port, self.http_port, self.process = prefix, https_port, http_port, process

    @property
    def url(self) -> str:
        return f"https://127.0.0.1:{self.https_port}"

    def error_log(self) -> str:
        path = self.prefix / "error.log"
        return path.read_text(errors="replace") if path.exists() else ""




@contextlib.contextmanager
def chromium_page(**context_options):
    """Headless Debian Chromium: yields (page, console messages, requested URLs)."""
    require(Path(CHROMIUM).exists(), f"chromium is not installed at {CHROMIUM} (apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        require(False, "playwright is not installed (pip install playwright)")
    console: list[str] = []
    requests: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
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


async def interference(url: str, heavy, probe_selector: dict, *, probe_period: float = 0.2,
                       tail: float = 0.5, **session_kwargs) -> tuple[float, list[float]]:
    """Run ``heavy(session)`` in one session while another moves a slider every
    ``probe_period`` s. Returns (seconds the heavy action took, the probe's latencies [s]).

    The probe's latency includes any time its message waited for the server's event loop, so
    a callback that blocks the loop shows up as a latency about as long as the block.
    """
    import asyncio
    import time

    from benchmarks.load import Session, slider_values

    heavy_session = await Session(url, **session_kwargs).open()
    probe_session = await Session(url, **session_kwargs).open()
    slider = probe_session.find(**probe_selector)
    values = slider_values(slider)
    latencies: list[float] = []
    done = asyncio.Event()

    async def probe():
        tick = 0
        while not done.is_set():
            value = values[tick % 2]
            latencies.append(await probe_session.change(
                slider["id"], {"value": value, "value_throttled": value}, timeout=60))
            tick += 1
            await asyncio.sleep(probe_period)

    # Warm the probe's own path first, so that its first latency is not an import or cache miss.
    for value in values:
        await probe_session.change(slider["id"], {"value": value, "value_throttled": value}, timeout=60)
    task = asyncio.get_running_loop().create_task(probe())
    await asyncio.sleep(tail)
    start = time.perf_counter()
    await heavy(heavy_session)
    heavy_s = time.perf_counter() - start
    await asyncio.sleep(tail)
    done.set()
    await asyncio.wait_for(task, 60)
    for s in (heavy_session, probe_session):
        await s.close()
    return heavy_s, latencies
