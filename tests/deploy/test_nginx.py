"""deploy/nginx/stm-vis.conf, run by Debian's nginx in front of `panel serve` workers.

The site config is used as written; only ports, the listen address (127.0.0.1), the certificate
paths and the password file are substituted (stm_vis_testkit.nginx.render_site_conf asserts each
of those lines exists, so the test fails rather than silently testing something else).

Before (the issue): no Content-Security-Policy, frame-ancestors, nosniff or Referrer-Policy (a page
on another origin framed the app, websocket included); server_tokens on; TLS 1.2 accepted
AES128-SHA and AES256-GCM-SHA384 (no forward secrecy); 20 wrong passwords went through in 0.18 s;
/liveness?endpoint=/app built a page per request through the proxy.
"""

from __future__ import annotations

import asyncio
import contextlib
import http.server
import json
import re
import subprocess
import threading
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

import pytest
from tornado.httpclient import AsyncHTTPClient, HTTPClientError, HTTPRequest

from stm_vis_testkit.bokeh_client import Session
from stm_vis_testkit.browser import chromium_page
from stm_vis_testkit.env import NGINX, OPENSSL, require
from stm_vis_testkit.nginx import TEST_PASSWORD, TEST_USER, basic_auth_header, nginx_main_conf
from stm_vis_testkit.probe import page_pid
from stm_vis_testkit.server import free_port

FOREIGN_URL = re.compile(r'(?:src|href)="(https?:)?//')
AUTH = basic_auth_header()
CREDENTIALS = {"username": TEST_USER, "password": TEST_PASSWORD}


def run(coro, timeout: float = 60):
    return asyncio.run(asyncio.wait_for(coro, timeout))


def session_pid(session: Session) -> int:
    return page_pid(json.dumps(session.doc))


def session(proxy, **kw) -> Session:
    return Session(f"{proxy.url}/app", ca_certs=proxy.cafile, headers=AUTH, **kw)


async def moved(session: Session, value: float) -> float:
    slider = session.find("Slider", css_class="probe-slider")
    return await session.change(slider["id"], {"value": value, "value_throttled": value}, timeout=10)


async def fetch(proxy, path: str, *, headers: dict | None = None, source_ip: str | None = None,
                method: str = "GET", body: str | None = None):
    request = HTTPRequest(f"{proxy.url}{path}", method=method, body=body, headers=headers or {},
                          ca_certs=proxy.cafile, network_interface=source_ip,
                          follow_redirects=False, request_timeout=60)
    return await AsyncHTTPClient().fetch(request, raise_error=False)


# --------------------------------------------------------------------------- basics


def test_rendered_config_passes_nginx_t(nginx):
    """The fixture ran `nginx -t` on the rendered file; it also started and answers."""
    proxy, _ = nginx
    assert "emerg" not in proxy.error_log()


def test_http_redirects_to_https(nginx):
    proxy, _ = nginx

    class NoRedirect(urllib.request.HTTPRedirectHandler):
        def redirect_request(self, *args, **kwargs):
            return None

    opener = urllib.request.build_opener(NoRedirect)
    with pytest.raises(urllib.error.HTTPError) as info:
        opener.open(f"http://127.0.0.1:{proxy.http_port}/app", timeout=10)
    assert info.value.code == 301
    assert info.value.headers["Location"].startswith("https://127.0.0.1")
    assert info.value.headers["Server"] == "nginx"  # server_tokens off: no version


def test_page_and_websocket_through_tls_proxy(nginx):
    proxy, workers = nginx

    async def scenario():
        s = session(proxy)
        html = await s.fetch_page()
        await s.open()
        latency = await moved(s, 42.0)
        await s.close()
        return html, s, latency

    html, s, latency = run(scenario())
    # Every script and stylesheet comes from the app's own server (relative URLs), no CDN.
    assert not FOREIGN_URL.search(html), "the page loads a resource from another host"
    assert "static/js/bokeh" in html
    assert session_pid(s) in {w.pid for w in workers}
    assert latency < 5
    assert not s.errors


def test_same_client_sticks_to_one_worker(nginx):
    """The page GET and the websocket of one client reach the same process (hash upstream)."""
    proxy, workers = nginx

    async def pids():
        found = []
        for _ in range(4):
            s = await session(proxy, source_ip="127.0.0.1").open()
            found.append(session_pid(s))
            await s.close()
        return found

    assert len(set(run(pids()))) == 1


async def _clients_on_each_worker(proxy, workers) -> dict[int, tuple[str, Session]]:
    """One open session per worker, each from its own loopback source address."""
    found: dict[int, tuple[str, Session]] = {}
    for last in range(2, 60):
        source = f"127.0.0.{last}"
        s = await session(proxy, source_ip=source).open()
        pid = session_pid(s)
        if pid in found:
            await s.close()
        else:
            found[pid] = (source, s)
        if len(found) == len(workers):
            return found
    raise AssertionError("60 source addresses all hashed to one worker")


@pytest.mark.slow
def test_killing_one_worker_leaves_the_others_sessions_working(fresh_nginx):
    proxy, workers = fresh_nginx

    async def scenario():
        clients = await _clients_on_each_worker(proxy, workers)
        victim, survivor = workers[0], workers[1]
        victim_source, victim_session = clients[victim.pid]
        _, survivor_session = clients[survivor.pid]
        assert await moved(victim_session, 20.0) < 5
        assert await moved(survivor_session, 20.0) < 5

        victim.kill()  # SIGKILL: a crash, not a shutdown
        await asyncio.wait_for(victim_session.closed.wait(), 10)

        # The other worker's user goes on as if nothing happened ...
        for value in (30.0, 40.0, 50.0):
            assert await moved(survivor_session, value) < 5
        assert not survivor_session.closed.is_set()
        # ... and the crashed worker's user gets a working session from the survivor on reload.
        fresh = await session(proxy, source_ip=victim_source).open()
        assert session_pid(fresh) == survivor.pid
        assert await moved(fresh, 60.0) < 5
        for s in (fresh, survivor_session):
            await s.close()

    run(scenario(), timeout=120)


def test_foreign_origin_is_refused_through_the_proxy(nginx):
    proxy, _ = nginx

    async def scenario():
        with pytest.raises(HTTPClientError) as info:
            await session(proxy, origin="https://evil.example", source_ip="127.0.0.70").open()
        return info.value.code

    assert run(scenario()) == 403


# --------------------------------------------------------------------------- the login


def test_no_page_without_the_password(nginx):
    proxy, _ = nginx

    async def scenario():
        return {name: (await fetch(proxy, "/app", headers=headers, source_ip="127.0.0.71")).code
                for name, headers in (("none", {}), ("wrong", basic_auth_header(TEST_USER, "guess")),
                                      ("right", AUTH))}

    assert run(scenario()) == {"none": 401, "wrong": 401, "right": 200}


def test_twenty_wrong_passwords_in_a_burst_get_429(nginx):
    """Each password try is a request for the page (or anything but the public library files),
    limited to 30 a minute per client and login with a burst of 5: of 20 sent at once, at most 6
    are checked. The limit counts tries, not failures, so a right password in the burst is refused
    too: guessing runs at 30 tries a minute at most."""
    proxy, _ = nginx

    async def scenario():
        burst = [fetch(proxy, "/app", headers=basic_auth_header(TEST_USER, f"guess-{i}"),
                       source_ip="127.0.0.72") for i in range(20)]
        codes = [r.code for r in await asyncio.gather(*burst)]
        right_after = (await fetch(proxy, "/app", headers=AUTH, source_ip="127.0.0.72")).code
        other_client = (await fetch(proxy, "/app", headers=AUTH, source_ip="127.0.0.73")).code
        return codes, right_after, other_client

    codes, right_after, other_client = run(scenario())
    assert set(codes) == {401, 429}, codes
    assert codes.count(401) <= 6 and codes.count(429) >= 14, codes
    assert right_after == 429 and other_client == 200


def test_twenty_wrong_logins_at_panels_form_get_429(nginx):
    """The same for Panel's login form (STM_VIS_AUTH=basic or oauth): 10 a minute, burst 5."""
    proxy, _ = nginx

    async def scenario():
        body = urllib.parse.urlencode({"username": TEST_USER, "password": "guess"})
        burst = [fetch(proxy, "/login", method="POST", body=body, source_ip="127.0.0.74")
                 for _ in range(20)]
        return [r.code for r in await asyncio.gather(*burst)]

    codes = run(scenario())
    assert codes.count(429) >= 14, codes


def test_liveness_is_public_and_takes_no_endpoint(nginx):
    """Monitors outside reach plain /liveness; ?endpoint= (Panel built a page for it) does not
    reach a worker at all."""
    proxy, _ = nginx

    async def scenario():
        plain = await fetch(proxy, "/liveness", source_ip="127.0.0.75")
        checks = [await fetch(proxy, path, headers=AUTH, source_ip="127.0.0.75")
                  for path in ("/liveness?endpoint=/app", "/liveness?endpoint=%2Fapp", "/liveness?x")]
        return plain, checks

    plain, checks = run(scenario())
    assert plain.code == 200 and json.loads(plain.body) == {"/liveness": True}
    assert [c.code for c in checks] == [404, 404, 404]


def test_the_password_does_not_reach_the_workers(nginx):
    """nginx drops Authorization before proxying; the worker's token allowlist would keep it
    out of the page anyway (tests/deploy/test_sessions.py)."""
    proxy, _ = nginx
    from bokeh.util.token import get_token_payload

    async def scenario():
        s = session(proxy, source_ip="127.0.0.76")
        html = await s.fetch_page()
        return get_token_payload(re.search(r'"token"\s*:\s*"([^"]+)"', html).group(1))

    payload = run(scenario())
    assert payload["headers"] == {} and payload["cookies"] == {}
    assert TEST_PASSWORD not in repr(payload)


# --------------------------------------------------------------------------- headers


HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "SAMEORIGIN",
    "Referrer-Policy": "same-origin",
    "Strict-Transport-Security": "max-age=31536000",
}


def csp_directives(value: str) -> dict[str, list[str]]:
    return {part.split()[0]: part.split()[1:] for part in (p.strip() for p in value.split(";")) if part}


def test_security_headers_are_sent_on_every_answer(nginx):
    """`always`: on the page, on a library file, and on refusals (401, 404, 429)."""
    proxy, _ = nginx

    async def scenario():
        answers = {
            "page": await fetch(proxy, "/app", headers=AUTH, source_ip="127.0.0.77"),
            "static": await fetch(proxy, "/static/js/bokeh.min.js", source_ip="127.0.0.77"),
            "401": await fetch(proxy, "/app", source_ip="127.0.0.77"),
            "404": await fetch(proxy, "/liveness?endpoint=/app", source_ip="127.0.0.77"),
        }
        burst = await asyncio.gather(*(fetch(proxy, "/app", source_ip="127.0.0.78") for _ in range(15)))
        answers["429"] = next(r for r in burst if r.code == 429)
        return answers

    answers = run(scenario())
    assert {k: r.code for k, r in answers.items()} == {"page": 200, "static": 200, "401": 401,
                                                       "404": 404, "429": 429}
    for name, response in answers.items():
        for header, value in HEADERS.items():
            assert response.headers.get(header) == value, (name, header, response.headers)
        assert response.headers["Server"] == "nginx", (name, response.headers["Server"])
        csp = csp_directives(response.headers["Content-Security-Policy"])
        assert csp["frame-ancestors"] == ["'self'"] and csp["object-src"] == ["'none'"], name
        assert "'unsafe-inline'" not in csp["script-src"], name


def test_every_script_of_the_page_carries_this_answers_nonce(nginx):
    proxy, _ = nginx

    async def scenario():
        return [await fetch(proxy, "/app", headers=AUTH, source_ip="127.0.0.79") for _ in range(2)]

    nonces = []
    for page in run(scenario()):
        script_src = csp_directives(page.headers["Content-Security-Policy"])["script-src"]
        nonce = next(s for s in script_src if s.startswith("'nonce-"))[len("'nonce-"):-1]
        assert re.fullmatch(r"[0-9a-f]{32}", nonce), nonce  # $request_id: 128 random bits
        html = page.body.decode()
        scripts = re.findall(r"<script\b[^>]*>", html)
        assert scripts and all(f'nonce="{nonce}"' in tag for tag in scripts), scripts
        nonces.append(nonce)
    assert nonces[0] != nonces[1]


# --------------------------------------------------------------------------- TLS


def s_client(port: int, *args: str) -> subprocess.CompletedProcess:
    require(Path(OPENSSL).exists(), "openssl is not installed")
    return subprocess.run([OPENSSL, "s_client", "-connect", f"127.0.0.1:{port}", "-servername",
                           "127.0.0.1", *args], input="", capture_output=True, text=True, timeout=30)


def negotiated(result: subprocess.CompletedProcess) -> str | None:
    """The cipher of a completed handshake, None if there was none."""
    match = re.search(r"Cipher (?:is|\s*:) (\S+)", result.stdout)
    return None if match is None or match.group(1) in ("(NONE)", "0000") else match.group(1)


#: Offered alone with TLS 1.2, each must be refused: no forward secrecy (RSA key exchange),
#: CBC instead of an AEAD, or finite-field DHE (left out of the Mozilla list here).
REFUSED_TLS12 = ["AES128-SHA", "AES256-GCM-SHA384", "AES128-GCM-SHA256", "ECDHE-RSA-AES128-SHA",
                 "ECDHE-RSA-AES256-SHA384", "DHE-RSA-AES128-GCM-SHA256"]
ACCEPTED_TLS12 = ["ECDHE-RSA-AES128-GCM-SHA256", "ECDHE-RSA-AES256-GCM-SHA384",
                  "ECDHE-RSA-CHACHA20-POLY1305"]


@pytest.fixture(scope="module")
def permissive_tls(tls_cert, tmp_path_factory):
    """Control: an nginx that accepts every cipher and protocol OpenSSL has. The same client
    commands succeed against it, so a refusal by the shipped file is the file's doing."""
    require(Path(NGINX).exists(), "nginx is not installed")
    prefix = tmp_path_factory.mktemp("permissive")
    (prefix / "tmp").mkdir()
    port = free_port()
    site = prefix / "site.conf"
    site.write_text(f"""server {{
        listen 127.0.0.1:{port} ssl;
        ssl_certificate {tls_cert[0]}; ssl_certificate_key {tls_cert[1]};
        ssl_protocols TLSv1 TLSv1.1 TLSv1.2 TLSv1.3;
        ssl_ciphers ALL:@SECLEVEL=0;
        ssl_dhparam {prefix / 'dh.pem'};
        return 200 "ok";
    }}""")
    subprocess.run([OPENSSL, "dhparam", "-dsaparam", "-out", str(prefix / "dh.pem"), "2048"],
                   check=True, capture_output=True, timeout=120)
    main = prefix / "nginx.conf"
    main.write_text(nginx_main_conf(prefix, site))
    process = subprocess.Popen([NGINX, "-p", str(prefix), "-e", str(prefix / "error.log"), "-c", str(main),
                                "-g", "daemon off;"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 20
        while negotiated(s_client(port)) is None:
            assert time.monotonic() < deadline and process.poll() is None, "control nginx did not start"
            time.sleep(0.2)
        yield port
    finally:
        process.terminate()
        process.wait(10)


@pytest.mark.parametrize("cipher", REFUSED_TLS12)
def test_weak_tls12_ciphers_are_refused(nginx, permissive_tls, cipher):
    proxy, _ = nginx
    args = ("-tls1_2", "-cipher", f"{cipher}:@SECLEVEL=0")
    assert negotiated(s_client(permissive_tls, *args)) == cipher, "the client cannot even offer it"
    assert negotiated(s_client(proxy.https_port, *args)) is None


@pytest.mark.parametrize("protocol", ["-tls1", "-tls1_1"])
def test_tls_before_12_is_refused(nginx, permissive_tls, protocol):
    proxy, _ = nginx
    args = (protocol, "-cipher", "DEFAULT:@SECLEVEL=0")
    assert negotiated(s_client(permissive_tls, *args)) is not None
    assert negotiated(s_client(proxy.https_port, *args)) is None


@pytest.mark.parametrize("cipher", ACCEPTED_TLS12)
def test_forward_secret_aead_ciphers_work(nginx, cipher):
    proxy, _ = nginx
    assert negotiated(s_client(proxy.https_port, "-tls1_2", "-cipher", cipher)) == cipher


def test_tls13_works_and_tls12_sessions_get_no_ticket(nginx, permissive_tls):
    proxy, _ = nginx
    assert negotiated(s_client(proxy.https_port, "-tls1_3")) is not None
    # The control server issues a ticket to the same client; the shipped file does not.
    assert "TLS session ticket lifetime hint" in s_client(permissive_tls, "-tls1_2").stdout
    assert "TLS session ticket lifetime hint" not in s_client(proxy.https_port, "-tls1_2").stdout


# --------------------------------------------------------------------------- framing


@contextlib.contextmanager
def evil_site(target: str):
    """A page on another origin (127.0.0.2, plain http) that frames ``target``."""
    page = (f'<!doctype html><title>evil</title><p>framed:</p>'
            f'<iframe id="victim" src="{target}" width="800" height="600"></iframe>').encode()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):  # noqa: N802 - http.server's name
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.end_headers()
            self.wfile.write(page)

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.2", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.2:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()


def framed_app_loaded(page) -> bool:
    """True when the iframe shows the app (its document has Bokeh's root)."""
    frame = page.frame_locator("#victim")
    try:
        frame.locator(".probe-pid").first.wait_for(timeout=15_000)
        return True
    except Exception:  # noqa: BLE001 - playwright's TimeoutError: nothing rendered
        return False


@pytest.mark.browser
def test_a_page_on_another_origin_cannot_frame_the_app(nginx):
    proxy, workers = nginx
    # Control: the same page frames a worker that has no nginx in front (no headers): it works,
    # so the test would notice if the proxy's headers went missing.
    direct = f"http://127.0.0.1:{workers[0].port}/app"
    with evil_site(direct) as evil, chromium_page() as (page, console, _):
        page.goto(evil, wait_until="load", timeout=30_000)
        assert framed_app_loaded(page), f"control: the bare worker could not be framed; {console[-5:]}"
    with evil_site(f"{proxy.url}/app") as evil, \
            chromium_page(http_credentials=CREDENTIALS) as (page, console, _):
        page.goto(evil, wait_until="load", timeout=30_000)
        assert not framed_app_loaded(page), "a page on another origin framed the app"
        assert any("frame-ancestors" in m for m in console), console[-5:]


@pytest.mark.browser
def test_browser_renders_through_tls_proxy_with_local_resources_only(nginx):
    """Headless Chromium: page renders, its websocket opens, every request stays on the host."""

    proxy, _ = nginx
    with chromium_page(http_credentials=CREDENTIALS) as (page, console, requests):
        page.goto(f"{proxy.url}/app", wait_until="load", timeout=30_000)
        page.wait_for_selector(".probe-pid", timeout=30_000)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and not any("is now open" in m for m in console):
            page.wait_for_timeout(200)
        assert any("is now open" in m for m in console), f"no websocket opened; console: {console}"
        own = (proxy.url, f"blob:{proxy.url}", "data:")
        foreign = [r for r in requests if not r.startswith(own)]
        assert not foreign, f"requests left the server: {foreign[:5]}"
        assert not [m for m in console if "Content Security Policy" in m], console

