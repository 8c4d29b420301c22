"""deploy/nginx/stm-vis.conf against slow clients, and its limits for a lab behind one address.

Slow floods through nginx (the only way a client off the machine reaches a worker): request
heads sent byte by byte (slowloris) for the page and for the websocket upgrade, and clients
that never read an answer. nginx closes a head not complete within ``client_header_timeout``
(10 s) and a client that has read nothing for ``send_timeout`` (30 s); while that goes on, the
monitor's ``/liveness`` through nginx and another user's slider stay within the issue's goals.

Connection and websocket limits: a login's open websockets (``limit_conn``, 20), its websocket
upgrades (``limit_req``, 60 a minute, burst 20), an address's upgrades whatever the login
(600 a minute, burst 100), a login's open connections (64, held by downloads it does not read),
and the worker's websocket ping (a client that never answers is dropped) through nginx.

A lab behind one NAT address: every student comes from the same address. nginx's limits count
per address *and* login (``$binary_remote_addr$remote_user``), with a per-address ceiling above
them, so twenty students all get in, and one who goes over their own limit is refused alone,
with a short page that says what to do.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import socket
import ssl
import time

import pytest
from test_slow_clients import (
    NGINX_HEADER_TIMEOUT_S,
    NGINX_SEND_TIMEOUT_S,
    Watch,
    finite,
    in_child,
    page_head,
    plotly_path,
    slowloris_summary,
)
from tornado.httpclient import HTTPClientError

from stm_vis_testkit.bokeh_client import TOKEN_RE, Session
from stm_vis_testkit.nginx import basic_auth_header
from stm_vis_testkit.server import rss_bytes

STUDENTS = {f"student{i:02d}": f"pw-{i:02d}-lab" for i in range(20)}
MALLORY = ("mallory", "pw-mallory")


def run(coro, timeout: float = 240):
    return asyncio.run(asyncio.wait_for(coro, timeout))


#: The lab's workers ping every 5 s (20 s by default) so that the ping test takes seconds; every
#: other client here answers pings as a browser does (Tornado's client, in its read loop).
LAB_PING_S = 5.0


@pytest.fixture(scope="module")
def lab(nginx_probe_app, tls_cert, tmp_path_factory, make_nginx_stack):
    """nginx and two probe workers, with twenty students and mallory in the password file."""
    with make_nginx_stack(nginx_probe_app, tls_cert, tmp_path_factory.mktemp("lab"),
                     users={**STUDENTS, MALLORY[0]: MALLORY[1]},
                     env={"STM_VIS_WS_PING_S": f"{LAB_PING_S:g}"}) as stack:
        yield stack


def user_session(proxy, user: str, password: str, source: str) -> Session:
    return Session(f"{proxy.url}/app", ca_certs=proxy.cafile, headers=basic_auth_header(user, password),
                   source_ip=source)


# --------------------------------------------------------------------------- slow floods


@pytest.mark.slow
@pytest.mark.parametrize("upgrade", [False, True], ids=["page", "websocket-upgrade"])
def test_slowloris_through_nginx_is_cut_at_client_header_timeout(lab, upgrade):
    proxy, workers = lab
    host = f"127.0.0.1:{proxy.https_port}"
    source = "127.0.0.51" if upgrade else "127.0.0.52"
    user, password = next(iter(STUDENTS.items()))

    async def scenario():
        other = await user_session(proxy, user, password, "127.0.0.53").open()
        rss_before = sum(rss_bytes(w.pid) for w in workers)
        async with Watch(f"{proxy.url}/liveness", other, seconds=14, period=0.1, source="127.0.0.54",
                         cafile=proxy.cafile) as watch:
            attack = await in_child("slowloris", host="127.0.0.1", port=proxy.https_port, source=source,
                                    connections=200, seconds=16, cafile=proxy.cafile,
                                    head=page_head(host, "/app/ws" if upgrade else "/app", upgrade=upgrade,
                                                   auth=basic_auth_header()))
        rss_after = sum(rss_bytes(w.pid) for w in workers)
        await other.close()
        return watch, attack, rss_before, rss_after

    watch, attack, rss_before, rss_after = run(scenario())
    lifetimes = attack["lifetimes"]
    summary = slowloris_summary(watch, attack, rss_after - rss_before)  # every worker's RSS summed
    print("slowloris nginx", summary)
    watch.check_goals(summary)
    # nginx ends every head at client_header_timeout (10 s; the attacker notices within its 1 s
    # read, plus a loaded machine's slack). The attacker's clock starts after its TLS handshake,
    # nginx's at the connection's accept, so a lifetime may be shorter than 10 s by the time 200
    # handshakes took (a few seconds here), never longer. Nothing of it reaches a worker.
    assert len(finite(lifetimes)) == len(lifetimes) == 200, summary
    assert 2 <= min(lifetimes) and max(lifetimes) <= NGINX_HEADER_TIMEOUT_S + 4, summary
    assert attack["received"] < 200 * 1024, summary  # at most a short 408 each
    assert rss_after - rss_before < 20 * 2**20, summary


@pytest.mark.slow
def test_slow_readers_through_nginx_are_dropped_at_send_timeout(lab):
    """100 clients ask for plotly.js (4.6 MB) and read nothing. nginx serves it from its cache
    (the workers send it once) and drops each client after send_timeout (30 s)."""
    proxy, workers = lab
    user, password = list(STUDENTS.items())[1]
    async def scenario():
        other = await user_session(proxy, user, password, "127.0.0.56").open()
        rss_before = sum(rss_bytes(w.pid) for w in workers)
        async with Watch(f"{proxy.url}/liveness", other, seconds=10, period=0.1, source="127.0.0.57",
                         cafile=proxy.cafile) as watch:
            readers = asyncio.get_running_loop().create_task(in_child(
                "slow_readers", host="127.0.0.1", port=proxy.https_port, path=plotly_path(), source="127.0.0.55",
                connections=100, seconds=NGINX_SEND_TIMEOUT_S + 8, cafile=proxy.cafile))
            await asyncio.sleep(10)
        rss_held = sum(rss_bytes(w.pid) for w in workers)
        attack = await readers
        await other.close()
        return watch, attack, rss_before, rss_held

    watch, attack, rss_before, rss_held = run(scenario())
    summary = {**watch.summary(), **attack, "workers_rss_growth_mib": round((rss_held - rss_before) / 2**20, 1)}
    print("slow readers nginx", summary)
    watch.check_goals(summary)
    # Every one dropped within send_timeout + 8 s (a loaded machine's slack).
    assert attack["closed"] == attack["connections"] == 100, summary
    assert rss_held - rss_before < 40 * 2**20, summary


# --------------------------------------------------------------------------- a lab behind one address


@pytest.mark.slow
def test_twenty_students_behind_one_address_all_get_in_and_one_over_the_limit_is_refused_alone(lab):
    proxy, _ = lab
    nat = "127.0.0.60"  # the lab's one address

    async def scenario():
        sessions = []
        for user, password in STUDENTS.items():  # students arrive within seconds of each other
            sessions.append(await user_session(proxy, user, password, nat).open())
            await asyncio.sleep(0.2)
        # every one works: a slider change comes back
        latencies = []
        for s in sessions:
            slider = s.find("Slider", css_class="probe-slider")
            latencies.append(await s.change(slider["id"], {"value": 42.0, "value_throttled": 42.0}, timeout=20))
        # mallory, from the same address, asks for 20 pages at once: her burst is 5
        burst = await asyncio.gather(*(fetch(proxy, "/app", MALLORY, nat) for _ in range(20)))
        # ... and the students still get pages (each has a limit of their own)
        after = [await fetch(proxy, "/app", (u, p), nat) for u, p in list(STUDENTS.items())[:5]]
        for s in sessions:
            await s.close()
        return latencies, burst, after

    latencies, burst, after = run(scenario())
    codes = [code for code, _ in burst]
    refused = [body for code, body in burst if code == 429]
    summary = {"students_in": len(latencies), "slowest_update_s": round(max(latencies), 3),
               "mallory": {c: codes.count(c) for c in set(codes)}, "students_after": [c for c, _ in after],
               "refusal_bytes": len(refused[0]) if refused else None}
    print("lab behind one address", summary)
    assert len(latencies) == 20 and all(math.isfinite(x) for x in latencies), summary
    # Mallory: at most her burst of 5 pages (+1 for the rate during the burst) is served, fewer
    # than the 8 page builds a worker lets wait, so she alone cannot make it answer "busy".
    assert codes.count(429) >= 14 and set(codes) == {200, 429}, summary
    # The refusal is short and says what happened and what to do.
    assert len(refused[0]) < 1024, summary
    text = refused[0].decode()
    assert "Too many requests" in text and "Wait a minute" in text, text
    assert [c for c, _ in after] == [200] * 5, summary


@pytest.mark.slow
def test_a_client_inventing_logins_is_held_by_the_per_address_ceiling(lab):
    """Limits count what the client claims to be (before the password is checked): a new name
    per request would get a fresh limit each time, so one address has a ceiling of its own
    (300 pages a minute, burst 60) whatever the names."""
    proxy, _ = lab

    async def scenario():
        t0 = time.monotonic()
        answers = await asyncio.gather(*(fetch(proxy, "/app", (f"nobody{i}", "guess"), "127.0.0.61") for i in range(100)))
        return answers, time.monotonic() - t0

    answers, took = run(scenario())
    codes = [code for code, _ in answers]
    summary = {**{c: codes.count(c) for c in set(codes)}, "seconds": round(took, 2)}
    print("invented logins", summary)
    assert set(codes) == {401, 429}, summary
    # At most the burst (60) plus the rate (5 a second) over the time the 100 took are checked.
    assert codes.count(401) <= 61 + 5 * took + 1 and codes.count(429) >= 20, summary


async def fetch(proxy, path: str, login: tuple[str, str], source: str) -> tuple[int, bytes]:
    from tornado.httpclient import AsyncHTTPClient, HTTPClientError, HTTPRequest

    request = HTTPRequest(f"{proxy.url}{path}", headers=basic_auth_header(*login), ca_certs=proxy.cafile,
                          network_interface=source, request_timeout=30)
    try:
        response = await AsyncHTTPClient().fetch(request)
        return response.code, response.body
    except HTTPClientError as error:
        return error.code, error.response.body if error.response is not None else b""


# --------------------------------------------------------------------------- connections and websockets


def nginx_refusals(proxy, zone: str) -> int:
    """How many refusals nginx logged for ``zone`` (limit_req and limit_conn log each one)."""
    return proxy.error_log().count(f'zone "{zone}"')


async def page_token(proxy, login: tuple[str, str], source: str) -> str:
    html = await user_session(proxy, *login, source).fetch_page()
    match = TOKEN_RE.search(html)
    assert match, html[:300]
    return match.group(1)


async def upgrade(proxy, login: tuple[str, str], source: str, token: str) -> tuple[int, Session | None]:
    """One websocket upgrade through nginx: (101, the open session) or (refusal code, None)."""
    session = user_session(proxy, *login, source)
    try:
        await session.connect(session.ws_url, token)
    except HTTPClientError as error:
        return error.code, None
    return 101, session


@pytest.mark.slow
def test_a_login_holds_at_most_twenty_websockets(lab):
    """``limit_conn stm_vis_ws_conn 20``: twenty websockets of one login from one address open
    (within the upgrade burst of 20), the 21st is refused by the connection limit (nginx's log
    names that zone, not the rate's), another login from the same address still gets one, and
    once one of the twenty closes the login may open one again."""
    proxy, _ = lab
    nat, login = "127.0.0.70", list(STUDENTS.items())[2]

    async def scenario():
        token = await page_token(proxy, login, nat)
        opened = []
        for _ in range(20):  # twenty tabs' websockets, each to the same session: a page per tab would spend the page limit
            code, session = await upgrade(proxy, login, nat, token)
            assert code == 101, code
            opened.append(session)
        conn_before, rate_before = nginx_refusals(proxy, "stm_vis_ws_conn"), nginx_refusals(proxy, "stm_vis_ws")
        over, _ = await upgrade(proxy, login, nat, token)
        await asyncio.sleep(0.5)  # nginx writes its log line
        conn_refused = nginx_refusals(proxy, "stm_vis_ws_conn") - conn_before
        rate_refused = nginx_refusals(proxy, "stm_vis_ws") - rate_before
        other_code, other = await upgrade(proxy, list(STUDENTS.items())[3], nat,
                                          await page_token(proxy, list(STUDENTS.items())[3], nat))
        await opened.pop().close()
        await asyncio.sleep(1.5)  # nginx sees the close; the upgrade rate regains a request a second
        again_code, again = await upgrade(proxy, login, nat, token)
        for session in [*opened, other, again]:
            if session is not None:
                await session.close()
        return over, conn_refused, rate_refused, other_code, again_code

    over, conn_refused, rate_refused, other_code, again_code = run(scenario())
    summary = {"21st": over, "conn_refusals_logged": conn_refused, "rate_refusals_logged": rate_refused,
               "other_login": other_code, "after_one_closed": again_code}
    print("websockets per login", summary)
    assert over == 429 and conn_refused == 1 and rate_refused == 0, summary
    assert other_code == 101 and again_code == 101, summary


@pytest.mark.slow
def test_websocket_upgrades_are_rate_limited_per_login_and_per_address(lab):
    """``limit_req stm_vis_ws`` (60 a minute per login, burst 20): 30 upgrades at once from one
    login, each refused by the worker (a token it did not sign: 403, so no connection stays
    open to count), get at most 21 answers from the worker and 429 for the rest.
    ``stm_vis_ws_ip`` (600 a minute per address, burst 100): 150 upgrades at once with a new
    invented login each (every one a 401 from nginx's password check, which comes after the
    limits) are held by the address's ceiling."""
    proxy, _ = lab
    login = list(STUDENTS.items())[4]

    async def scenario():
        t0 = time.monotonic()
        one_login = await asyncio.gather(*(upgrade(proxy, login, "127.0.0.71", "not-a-token") for _ in range(30)))
        took_login = time.monotonic() - t0
        t0 = time.monotonic()
        invented = await asyncio.gather(*(upgrade(proxy, (f"nobody{i}", "guess"), "127.0.0.72", "not-a-token")
                                          for i in range(150)))
        return [c for c, _ in one_login], took_login, [c for c, _ in invented], time.monotonic() - t0

    one_login, took_login, invented, took_invented = run(scenario())
    summary = {"one_login": {c: one_login.count(c) for c in set(one_login)}, "one_login_s": round(took_login, 2),
               "invented": {c: invented.count(c) for c in set(invented)}, "invented_s": round(took_invented, 2)}
    print("websocket upgrade rates", summary)
    # The burst (20) plus the one the rate allows, plus one a second while the 30 were sent.
    assert set(one_login) == {403, 429} and one_login.count(403) <= 21 + took_login + 1, summary
    assert set(invented) == {401, 429}, summary
    assert invented.count(401) <= 101 + 10 * took_invented + 1 and invented.count(429) >= 20, summary


async def held_downloads(proxy, path: str, *, login: tuple[str, str], source: str, connections: int) -> list[int]:
    """``connections`` requests for ``path`` by clients with a 4 kB receive window that read the
    status line and nothing more, all open at once; the status of each, then all are closed."""
    tls = ssl.create_default_context(cafile=proxy.cafile)
    auth = basic_auth_header(*login)
    streams, codes = [], []
    loop = asyncio.get_running_loop()
    for _ in range(connections):
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connect: a small window
        sock.bind((source, 0))
        sock.setblocking(False)
        await loop.sock_connect(sock, ("127.0.0.1", proxy.https_port))
        reader, writer = await asyncio.open_connection(sock=sock, ssl=tls, server_hostname="127.0.0.1")
        head = [f"GET {path} HTTP/1.1", f"Host: 127.0.0.1:{proxy.https_port}"] + [f"{k}: {v}" for k, v in auth.items()]
        writer.write(("\r\n".join(head) + "\r\n\r\n").encode())
        await writer.drain()
        streams.append((reader, writer))
    for reader, _ in streams:
        line = await asyncio.wait_for(reader.readline(), 20)
        codes.append(int(line.split()[1]) if line.startswith(b"HTTP/") else 0)
    for _, writer in streams:
        writer.close()
        with contextlib.suppress(Exception):
            await asyncio.wait_for(writer.wait_closed(), 2)
    return codes


@pytest.mark.slow
def test_a_login_holds_at_most_64_connections(lab):
    """``limit_conn stm_vis_conn 64``: 70 downloads of plotly.js (4.6 MB, from nginx's cache) by
    one login from one address that read nothing keep their connections busy: 64 are served,
    6 refused with 429, and nginx's log names the connection zone."""
    proxy, _ = lab
    login = list(STUDENTS.items())[5]
    before = nginx_refusals(proxy, "stm_vis_conn")

    async def scenario():
        codes = await held_downloads(proxy, plotly_path(), login=login, source="127.0.0.73", connections=70)
        await asyncio.sleep(0.5)
        return codes

    codes = run(scenario())
    refused = nginx_refusals(proxy, "stm_vis_conn") - before
    summary = {**{c: codes.count(c) for c in set(codes)}, "conn_refusals_logged": refused}
    print("connections per login", summary)
    assert codes.count(200) == 64 and codes.count(429) == 6, summary
    assert refused == 6, summary


async def silent_websocket(proxy, login: tuple[str, str], source: str) -> float:
    """A websocket through nginx that reads what comes but never answers a ping (no pong, no
    frame at all); seconds until the connection ends."""
    token = await page_token(proxy, login, source)
    tls = ssl.create_default_context(cafile=proxy.cafile)
    reader, writer = await open_tcp_tls(proxy, source, tls)
    head = ["GET /app/ws HTTP/1.1", f"Host: 127.0.0.1:{proxy.https_port}", "Upgrade: websocket",
            "Connection: Upgrade", "Sec-WebSocket-Version: 13", "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
            f"Origin: https://127.0.0.1:{proxy.https_port}", f"Sec-WebSocket-Protocol: bokeh, {token}"]
    head += [f"{k}: {v}" for k, v in basic_auth_header(*login).items()]
    writer.write(("\r\n".join(head) + "\r\n\r\n").encode())
    await writer.drain()
    status = await asyncio.wait_for(reader.readline(), 20)
    assert b" 101 " in status, status
    opened = time.monotonic()
    try:
        while await asyncio.wait_for(reader.read(65536), 4 * LAB_PING_S + 15):
            pass
    finally:
        writer.close()
    return time.monotonic() - opened


async def open_tcp_tls(proxy, source: str, tls: ssl.SSLContext):
    return await asyncio.open_connection("127.0.0.1", proxy.https_port, local_addr=(source, 0), ssl=tls,
                                         server_hostname="127.0.0.1")


@pytest.mark.slow
def test_a_websocket_that_never_answers_a_ping_is_closed_through_nginx(lab):
    """The worker pings every STM_VIS_WS_PING_S (5 s here) and closes a websocket whose pong has
    not come within as long (Tornado's websocket_ping_timeout); after its close frame it waits
    5 s for the client's answer, then drops the connection, and nginx passes that on. A client
    that reads but never answers is gone within 2 × 5 + 5 s; one that answers (Tornado's client,
    as a browser) is still there, and its slider still answered."""
    proxy, _ = lab
    login = list(STUDENTS.items())[6]

    async def scenario():
        polite = await user_session(proxy, *list(STUDENTS.items())[7], "127.0.0.75").open()
        lasted = await silent_websocket(proxy, login, "127.0.0.74")
        slider = polite.find("Slider", css_class="probe-slider")
        answered = await polite.change(slider["id"], {"value": 33.0, "value_throttled": 33.0}, timeout=10)
        still_open = not polite.closed.is_set()
        await polite.close()
        return lasted, still_open, answered

    lasted, still_open, answered = run(scenario())
    summary = {"silent_lasted_s": round(lasted, 2), "polite_open": still_open, "polite_update_s": round(answered, 3),
               "load": [round(x, 2) for x in __import__("os").getloadavg()]}
    print("websocket ping through nginx", summary)
    # At least interval + timeout (10 s) less the page-to-upgrade gap; at most that plus Tornado's
    # 5 s close wait and 3 s of a loaded machine's slack. The polite client outlived it (> 10 s).
    assert 2 * LAB_PING_S - 1 <= lasted <= 2 * LAB_PING_S + 5 + 3, summary
    assert still_open, summary
