"""Fixtures of the deployment tests: local panel servers, a probe app, nginx, a TLS cert.

Everything listens on 127.0.0.1 (free ports), runs as child processes and is stopped at the
end of its fixture. Helpers and the probe app are in the stm_vis_testkit package.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import ssl
import subprocess
import tempfile
from pathlib import Path

import pytest

from stm_vis_testkit.env import NGINX, OPENSSL, require, require_dashboard
from stm_vis_testkit.nginx import Nginx, nginx_main_conf, render_site_conf, write_htpasswd
from stm_vis_testkit.probe import write_probe_app
from stm_vis_testkit.server import Server, free_port, start_server, wait_http_ok


@pytest.fixture(scope="session")
def probe_app(tmp_path_factory) -> Path:
    return write_probe_app(tmp_path_factory.mktemp("probe"))


@pytest.fixture
def logs(tmp_path) -> Path:
    return tmp_path



@pytest.fixture(scope="session")
def tls_cert(tmp_path_factory) -> tuple[Path, Path]:
    require(Path(OPENSSL).exists(), "openssl is not installed (apt-get install openssl)")
    d = tmp_path_factory.mktemp("tls")
    cert, key = d / "fullchain.pem", d / "privkey.pem"
    subprocess.run([OPENSSL, "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
                    "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost",
                    "-keyout", str(key), "-out", str(cert)],
                   check=True, capture_output=True, timeout=60)
    return cert, key


@pytest.fixture(scope="session")
def nginx_probe_app(tmp_path_factory) -> Path:
    """The probe app under the dashboard's URL, /app, which deploy/nginx/stm-vis.conf names."""
    return write_probe_app(tmp_path_factory.mktemp("nginx-probe"), name="app")


@contextlib.contextmanager
def nginx_stack(app: Path, tls_cert: tuple[Path, Path], workdir: Path, workers: int = 2,
                env: dict[str, str] | None = None, users: dict[str, str] | None = None):
    """``workers`` workers of ``app`` for one public origin and Debian's nginx (non-daemon
    child) in front of them, rendered from deploy/nginx/stm-vis.conf: yields (Nginx, workers).
    ``users``: more logins (name: password) beside the test's own."""
    require(Path(NGINX).exists(), f"nginx is not installed at {NGINX} (apt-get install nginx)")
    assert app.name == "app", "deploy/nginx/stm-vis.conf serves the app at /app"
    https_port, http_port = free_port(), free_port()
    origins = f"127.0.0.1:{https_port},localhost:{https_port}"
    # Behind a proxy: a shared server, so one secret for both workers (a page built by one may
    # reconnect to the other), and the login is nginx's.
    env = {"STM_VIS_USE_XHEADERS": "1", "STM_VIS_LOG_LEVEL": "info", "STM_VIS_AUTH": "nginx",
           "STM_VIS_SECRET_KEY": secrets.token_urlsafe(32), **(env or {})}
    count, workers = workers, []
    process = None
    htpasswd_dir = None
    try:
        for _ in range(count):
            workers.append(start_server(app, origins=origins, env=env, log_dir=workdir))
        prefix = workdir / "nginx"
        (prefix / "tmp").mkdir(parents=True)
        os.chmod(workdir, 0o755)  # nginx's workers run unprivileged when it starts as root
        os.chmod(prefix, 0o755)
        site = prefix / "stm-vis.conf"
        # Read by nginx's unprivileged workers at each request, so outside pytest's 0700 tree.
        htpasswd_dir = Path(tempfile.mkdtemp(prefix="stm-vis-htpasswd-"))
        htpasswd_dir.chmod(0o755)
        htpasswd = write_htpasswd(htpasswd_dir / "htpasswd")
        for name, password in (users or {}).items():
            with open(htpasswd, "a") as entries:
                entries.write(write_htpasswd(htpasswd_dir / "one", name, password).read_text())
        # Written by nginx's unprivileged workers: outside pytest's 0700 tree too.
        cache = htpasswd_dir / "cache"
        cache.mkdir()
        os.chmod(cache, 0o777)
        text = render_site_conf([w.port for w in workers], https_port, http_port, *tls_cert, htpasswd=htpasswd)
        assert text.count("/var/cache/nginx/stm-vis ") == 1, "stm-vis.conf changed: expected its cache path once"
        site.write_text(text.replace("/var/cache/nginx/stm-vis ", f"{cache} "))
        main = prefix / "nginx.conf"
        main.write_text(nginx_main_conf(prefix, site))
        base = [NGINX, "-p", str(prefix), "-e", str(prefix / "error.log"), "-c", str(main)]
        check = subprocess.run([*base, "-t"], capture_output=True, text=True, timeout=30)
        assert check.returncode == 0, f"nginx -t failed:\n{check.stderr}"
        with open(prefix / "stderr.log", "wb") as stderr:
            process = subprocess.Popen([*base, "-g", "daemon off;"], stdout=subprocess.DEVNULL,
                                       stderr=stderr)
        proxy = Nginx(prefix, https_port, http_port, process)
        context = ssl.create_default_context(cafile=str(tls_cert[0]))
        wait_http_ok(f"{proxy.url}/liveness", 30, process, context=context)
        proxy.cafile = str(tls_cert[0])
        yield proxy, workers
    finally:
        if process is not None:
            process.terminate()
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(10)
        for worker in workers:
            worker.stop()
        if htpasswd_dir is not None:
            shutil.rmtree(htpasswd_dir, ignore_errors=True)


@pytest.fixture(scope="session")
def make_nginx_stack():
    """:func:`nginx_stack` for test modules: ``from conftest import`` would find whichever
    conftest.py pytest imported first under that name (tests/app's, when both run)."""
    return nginx_stack


@pytest.fixture(scope="module")
def nginx(nginx_probe_app, tls_cert, tmp_path_factory):
    """nginx + two probe workers shared by a module's tests that leave them as they found
    them (each test that spends a rate limit uses a client address of its own)."""
    with nginx_stack(nginx_probe_app, tls_cert, tmp_path_factory.mktemp("nginx")) as stack:
        yield stack


@pytest.fixture
def fresh_nginx(nginx_probe_app, tls_cert, tmp_path):
    """nginx + two probe workers of one test's own (it may kill them)."""
    with nginx_stack(nginx_probe_app, tls_cert, tmp_path) as stack:
        yield stack


@pytest.fixture(scope="module")
def dashboard_nginx(tls_cert, tmp_path_factory):
    """nginx in front of one dashboard worker, as the lab server runs it."""
    app = require_dashboard()
    with nginx_stack(app, tls_cert, tmp_path_factory.mktemp("dashboard-nginx"), workers=1,
                     env={"STM_VIS_LOG_LEVEL": "warning"}) as stack:
        yield stack


#: Settings of the shared dashboard server: closed sessions are discarded within ~2 s (so RSS
#: after close can be measured), and client messages over 4 MiB close the socket.
DASHBOARD_ENV = {
    "STM_VIS_CHECK_UNUSED_SESSIONS_MS": "1000",
    "STM_VIS_UNUSED_SESSION_LIFETIME_MS": "1000",
    "STM_VIS_WEBSOCKET_MAX_MESSAGE_BYTES": str(4 * 2**20),
    "STM_VIS_LOG_LEVEL": "warning",
}


@pytest.fixture(scope="session")
def dashboard(tmp_path_factory) -> Server:
    """app/ served once for the whole session through deploy/serve.sh on 127.0.0.1."""
    app = require_dashboard()
    server = start_server(app, env=DASHBOARD_ENV, log_dir=tmp_path_factory.mktemp("dashboard"))
    try:
        yield server
    finally:
        server.stop()
