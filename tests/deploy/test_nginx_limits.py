"""deploy/nginx/stm-vis.conf against slow clients, and its limits for a lab behind one address.

Slow floods through nginx (the only way a client off the machine reaches a worker): request
heads sent byte by byte (slowloris) for the page and for the websocket upgrade, and clients
that never read an answer. nginx closes a head not complete within ``client_header_timeout``
(10 s) and a client that has read nothing for ``send_timeout`` (30 s); while that goes on, the
monitor's ``/liveness`` through nginx and another user's slider stay within the issue's goals.

A lab behind one NAT address: every student comes from the same address. nginx's limits count
per address *and* login (``$binary_remote_addr$remote_user``), with a per-address ceiling above
them, so twenty students all get in, and one who goes over their own limit is refused alone,
with a short page that says what to do.
"""

from __future__ import annotations

import asyncio
import math
import time

import pytest
from conftest import nginx_stack
from test_slow_clients import (
    NGINX_HEADER_TIMEOUT_S,
    NGINX_SEND_TIMEOUT_S,
    Watch,
    finite,
    in_child,
    page_head,
    plotly_path,
)

from stm_vis_testkit.bokeh_client import Session
from stm_vis_testkit.nginx import basic_auth_header
from stm_vis_testkit.server import rss_bytes

STUDENTS = {f"student{i:02d}": f"pw-{i:02d}-lab" for i in range(20)}
MALLORY = ("mallory", "pw-mallory")


def run(coro, timeout: float = 240):
    return asyncio.run(asyncio.wait_for(coro, timeout))


@pytest.fixture(scope="module")
def lab(nginx_probe_app, tls_cert, tmp_path_factory):
    """nginx and two probe workers, with twenty students and mallory in the password file."""
    with nginx_stack(nginx_probe_app, tls_cert, tmp_path_factory.mktemp("lab"),
                     users={**STUDENTS, MALLORY[0]: MALLORY[1]}) as stack:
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
    summary = {**watch.summary(), "connections": len(lifetimes), "cut": len(finite(lifetimes)),
               "lifetime_min_s": round(min(lifetimes), 2), "lifetime_max_s": round(max(lifetimes), 2),
               "bytes_back": attack["received"], "workers_rss_growth_mib": round((rss_after - rss_before) / 2**20, 1)}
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
