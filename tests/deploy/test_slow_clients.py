"""Slow floods: clients that hold connections open by being slow, against a worker and nginx.

* **Slowloris**: many connections that send a request head (a page GET, or a websocket
  upgrade) one byte at a time and never finish it.
* **Slow body**: a request whose body trickles in, or stops.
* **Slow readers**: clients that ask for a large answer (a library file, or a session's updates
  over the websocket) and never read it.

Before: a worker kept a connection that had not finished its request head for 3600 s
(Tornado's default, which `serve.sh` had lowered to 60 s) and a websocket whose client read
nothing for ever (Tornado buffers what is not read without limit, and Bokeh holds the session's
document lock until each message is written). Now the worker closes a request head or body not
received within ``STM_VIS_IDLE_TIMEOUT_S`` (10 s) and a websocket whose client has not taken
one message within ``STM_VIS_WS_SEND_TIMEOUT_S`` (30 s); nginx closes request heads after
``client_header_timeout`` (10 s), stalled bodies after ``client_body_timeout``, clients that do
not read after ``send_timeout`` (30 s), and counts each client's connections (``limit_conn``).

Every attack runs from its own client address on 127.0.0.1's /8, bounded in connections and
time, while a monitor process asks ``/liveness`` and another session moves a slider; the goals
are the issue's: ``/liveness`` p95 <= 250 ms and the other session's updates <= 1 s during the
attack, and bounded memory.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import math
import multiprocessing
import os
import socket
import ssl
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from stm_vis_testkit import liveness
from stm_vis_testkit.bokeh_client import Session
from stm_vis_testkit.flood import percentile
from stm_vis_testkit.server import LoadError, rss_bytes, serve

IDLE_TIMEOUT_S = 10.0  # deploy/worker.py's STM_VIS_IDLE_TIMEOUT_S default
NGINX_HEADER_TIMEOUT_S = 10.0  # deploy/nginx/stm-vis.conf: client_header_timeout
NGINX_SEND_TIMEOUT_S = 30.0  # deploy/nginx/stm-vis.conf: send_timeout
PROBE = {"name": "Slider", "css_class": "probe-slider"}


def run(coro, timeout: float = 180):
    return asyncio.run(asyncio.wait_for(coro, timeout))


_FRESH = itertools.count()


class Watch:
    """While an attack runs: /liveness probes (a child process) and another session's slider."""

    def __init__(self, liveness_url: str, probe_session: Session, *, seconds: float,
                 period: float = 0.05, source: str = "127.0.0.1", cafile: str = ""):
        self.args = (liveness_url, seconds, period, source, cafile)
        self.session = probe_session
        self.updates: list[float] = []
        self.liveness: list[float] = []

    async def __aenter__(self):
        self._proc = await liveness.start(*self.args)
        self._stop = asyncio.Event()
        self._task = asyncio.get_running_loop().create_task(self._slider())
        return self

    async def _slider(self):
        slider = self.session.find(**PROBE)
        # Never the value the slider has: setting it again is no change, Panel answers nothing,
        # and the wait would be counted as an update that never came. (The page starts at 10,
        # which is also the counter's first value: that was once mistaken for a stalled worker.)
        last = slider.get("attributes", {}).get("value")
        assert last is not None, "the probe slider's value is not in the document"
        while not self._stop.is_set():
            value = 10.0 + next(_FRESH) % 80
            if value == last:
                value = 10.0 + next(_FRESH) % 80
            last = value
            try:
                self.updates.append(await self.session.change(slider["id"], {"value": value, "value_throttled": value},
                                                              timeout=10))
            except LoadError:  # unanswered in 10 s: recorded as such, and the goals fail
                self.updates.append(math.inf)
            await asyncio.sleep(0.25)

    async def __aexit__(self, *exc):
        probes = await liveness.samples(self._proc)
        self._stop.set()
        await asyncio.wait_for(self._task, 60)
        self.liveness = [lat for _, lat in probes]
        return False

    def summary(self) -> dict:
        return {"liveness_n": len(self.liveness),
                "liveness_p95_ms": round(percentile(self.liveness, 95) * 1e3, 1),
                "liveness_max_ms": round(max(self.liveness) * 1e3, 1),
                "other_updates": len(self.updates),
                "other_update_max_s": round(max(self.updates), 3) if self.updates else None,
                "load": [round(x, 2) for x in os.getloadavg()]}

    def check_goals(self, summary: dict) -> None:
        # The goals, measured during the attack. The monitor's probes go out every
        # 50-100 ms whatever happens (open loop), so a stalled worker shows in them.
        assert len(self.liveness) >= 50 and not any(math.isinf(x) for x in self.liveness), summary
        assert percentile(self.liveness, 95) <= 0.25, summary
        assert len(self.updates) >= 5 and max(self.updates) <= 1.0, summary


async def open_tcp(host: str, port: int, source: str, tls: ssl.SSLContext | None):
    return await asyncio.open_connection(host, port, local_addr=(source, 0), ssl=tls,
                                         server_hostname=host if tls else None)


async def slowloris(host: str, port: int, *, source: str, connections: int, seconds: float,
                    head: bytes, tls: ssl.SSLContext | None = None, byte_every: float = 1.0,
                    ramp_s: float = 4.0) -> dict:
    """``connections`` connections, opened evenly over ``ramp_s`` s (as slowloris does: it needs
    no burst), that each send ``head`` and then one more header byte every ``byte_every`` s,
    never the blank line that ends the head; for ``seconds`` at most. Returns how long the
    server kept each one (inf: still open at the end) and the bytes it sent back."""
    start = time.monotonic()
    lifetimes: list[float] = []
    received = [0]

    async def one(i):
        await asyncio.sleep(ramp_s * i / connections)
        try:
            reader, writer = await open_tcp(host, port, source, tls)
        except OSError:
            lifetimes.append(0.0)  # refused at once
            return
        opened = time.monotonic()
        writer.write(head)
        try:
            while time.monotonic() - start < seconds:
                writer.write(b"a")  # X-Pad: aaaa... one byte at a time, never "\r\n\r\n"
                await writer.drain()
                with contextlib.suppress(asyncio.TimeoutError):
                    data = await asyncio.wait_for(reader.read(4096), byte_every)
                    received[0] += len(data)
                    if not data:  # the server closed it
                        lifetimes.append(time.monotonic() - opened)
                        return
            lifetimes.append(math.inf)
        except (OSError, ssl.SSLError):
            lifetimes.append(time.monotonic() - opened)
        finally:
            writer.close()
            with contextlib.suppress(Exception):
                await asyncio.wait_for(writer.wait_closed(), 2)

    await asyncio.gather(*(one(i) for i in range(connections)))
    return {"lifetimes": lifetimes, "received": received[0]}


def page_head(host: str, path: str, *, upgrade: bool = False, auth: dict | None = None) -> bytes:
    lines = [f"GET {path} HTTP/1.1", f"Host: {host}", "User-Agent: slowloris/1"]
    for k, v in (auth or {}).items():
        lines.append(f"{k}: {v}")
    if upgrade:
        lines += ["Upgrade: websocket", "Connection: Upgrade", "Sec-WebSocket-Version: 13",
                  "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==", f"Origin: http://{host}"]
    return ("\r\n".join(lines) + "\r\nX-Pad: ").encode()


async def slow_readers(host: str, port: int, path: str, *, source: str, connections: int, seconds: float,
                       tls: ssl.SSLContext | None = None, auth: dict | None = None, ramp_s: float = 2.0) -> dict:
    """``connections`` clients that ask for ``path`` with a 4 kB receive buffer and read nothing
    for ``seconds``; then each reads whatever the server still sends. Returns how many the
    server had closed by then."""
    socks = []
    for _ in range(connections):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connect: a small window
        s.bind((source, 0))
        s.setblocking(False)
        socks.append(s)
    loop = asyncio.get_running_loop()
    streams = []
    for s in socks:
        await asyncio.sleep(ramp_s / connections)  # opened evenly over ramp_s
        await loop.sock_connect(s, (host, port))
        reader, writer = await asyncio.open_connection(sock=s, ssl=tls, server_hostname=host if tls else None)
        head = [f"GET {path} HTTP/1.1", f"Host: {host}"] + [f"{k}: {v}" for k, v in (auth or {}).items()]
        writer.write(("\r\n".join(head) + "\r\n\r\n").encode())
        await writer.drain()
        streams.append((reader, writer))
    await asyncio.sleep(seconds)
    closed = 0
    for reader, writer in streams:
        # Drain what is there: a closed connection ends (EOF or reset) within the read.
        try:
            while True:
                data = await asyncio.wait_for(reader.read(1 << 20), 0.5)
                if not data:
                    closed += 1
                    break
        except TimeoutError:
            pass
        except (OSError, ssl.SSLError):
            closed += 1
        writer.close()
    return {"connections": connections, "closed": closed}


def _attack_in_child(name: str, kwargs: dict) -> dict:
    os.nice(10)  # the attacker as if on another machine: the server's work goes first
    cafile = kwargs.pop("cafile", None)
    if cafile:
        kwargs["tls"] = ssl.create_default_context(cafile=cafile)
    return asyncio.run(globals()[name](**kwargs))


async def in_child(name: str, **kwargs) -> dict:
    """Run the attack ``name`` (slowloris, slow_readers) in a process of its own: its client
    work (hundreds of connections, TLS handshakes) must not delay the other session's client,
    which runs in this process."""
    loop = asyncio.get_running_loop()
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        return await loop.run_in_executor(pool, _attack_in_child, name, kwargs)


def plotly_path() -> str:
    """The URL path of Panel's plotly.js (4.6 MB: more than the socket buffers take)."""
    import panel

    found = sorted(Path(panel.__file__).parent.glob("dist/bundled/plotlyplot/plotly-*.min.js"))
    assert found, "Panel ships no plotly.js"
    return f"/static/extensions/panel/bundled/plotlyplot/{found[-1].name}"


def finite(xs):
    return [x for x in xs if math.isfinite(x)]


# --------------------------------------------------------------------------- against a worker


#: A probe app with a second slider whose every move sends the client 2 MB (what a slow reader
#: is made to buffer), beside the probe slider of the other session (a 400-point line), and a
#: toggle that starts a push from the server: 1 MiB of text every 100 ms through a Panel pane,
#: which Panel writes to Tornado itself (what a periodic callback or a progress line does).
SLOW_APP = """
import os
import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource
from bokeh.plotting import figure

pn.extension()
f = np.logspace(0, 4, 400)
line = ColumnDataSource(dict(x=f, y=np.zeros_like(f)))
big = ColumnDataSource(dict(y=np.zeros(1)))
probe = pn.widgets.FloatSlider(name="probe", start=1, end=100, value=10, css_classes=["probe-slider"])
heavy = pn.widgets.FloatSlider(name="big", start=1, end=100, value=10, css_classes=["big-slider"])
probe.param.watch(lambda e: setattr(line, "data", dict(x=f, y=np.sin(f / e.new))), "value_throttled")
heavy.param.watch(lambda e: setattr(big, "data", dict(y=np.random.default_rng(int(e.new)).random(2**18))), "value_throttled")
plot = figure(height=200, width=300)
plot.line("x", "y", source=line)
plot.scatter(x=0, y="y", source=big)
text = pn.pane.Str("", css_classes=["push-text"])
push = pn.widgets.Toggle(name="push", css_classes=["push-toggle"])
pushing = []
def start_push(event):
    if event.new and not pushing:
        pushing.append(pn.state.add_periodic_callback(lambda: setattr(text, "object", os.urandom(2**19).hex()), 100))
push.param.watch(start_push, "value")
pn.Column(probe, heavy, push, pn.pane.Bokeh(plot), text).servable(title="slow")
"""


@pytest.fixture(scope="module")
def probe_worker(tmp_path_factory):
    app = tmp_path_factory.mktemp("slow-app") / "slow"
    app.mkdir()
    (app / "main.py").write_text(SLOW_APP)
    env = {"STM_VIS_LOG_LEVEL": "warning", "STM_VIS_WS_SEND_TIMEOUT_S": "5", "STM_VIS_WS_PING_S": "600"}
    with serve(app, env=env, log_dir=tmp_path_factory.mktemp("slow")) as server:
        yield server


def slowloris_summary(watch: Watch, attack: dict, rss_growth: int) -> dict:
    """What a slowloris run shows: the watch's goals, the connections and how many were cut,
    their shortest and longest lifetime [s], the bytes the attacker got back, the RSS growth."""
    lifetimes = attack["lifetimes"]
    return {**watch.summary(), "connections": len(lifetimes), "cut": len(finite(lifetimes)),
            "lifetime_min_s": round(min(lifetimes), 2), "lifetime_max_s": round(max(lifetimes), 2),
            "bytes_back": attack["received"], "rss_growth_mib": round(rss_growth / 2**20, 1)}


@pytest.mark.slow
@pytest.mark.parametrize("upgrade", [False, True], ids=["page", "websocket-upgrade"])
def test_slowloris_against_a_worker_is_cut_at_its_idle_timeout(probe_worker, upgrade):
    server = probe_worker
    host = f"127.0.0.1:{server.port}"
    path = f"/{server.app_name}/ws" if upgrade else f"/{server.app_name}"

    async def scenario():
        other = await Session(server.page_url).open()
        rss_before = rss_bytes(server.pid)
        async with Watch(f"{server.base_url}/liveness", other, seconds=14) as watch:
            attack = await in_child("slowloris", host="127.0.0.1", port=server.port, source="127.0.0.41",
                                    connections=300, seconds=16, head=page_head(host, path, upgrade=upgrade))
        rss_after = rss_bytes(server.pid)
        await other.close()
        return watch, attack, rss_before, rss_after

    watch, attack, rss_before, rss_after = run(scenario())
    lifetimes = attack["lifetimes"]
    summary = slowloris_summary(watch, attack, rss_after - rss_before)
    print("slowloris worker", path, summary)
    watch.check_goals(summary)
    # Every connection is closed by the worker at its idle timeout (the deadline of a request
    # head): within 3 s after it (the attacker sends a byte a second and notices within one
    # read). The attacker's clock starts once its connection is open and its head written, the
    # worker's at the accept, so a lifetime may be shorter than 10 s on a loaded machine, and
    # at least 2 s shows the worker did not refuse it at once. Before: kept 60 s (serve.sh's
    # former setting), 3600 s with Tornado's default.
    assert len(finite(lifetimes)) == len(lifetimes) == 300, summary
    assert 2 <= min(lifetimes) and max(lifetimes) <= IDLE_TIMEOUT_S + 3, summary
    assert attack["received"] == 0, summary  # no answer at all: nothing was asked
    assert rss_after - rss_before < 40 * 2**20, summary
    assert server.alive()


@pytest.mark.slow
def test_a_body_that_stops_is_cut_at_the_idle_timeout(probe_worker):
    server = probe_worker

    async def scenario():
        reader, writer = await open_tcp("127.0.0.1", server.port, "127.0.0.42", None)
        opened = time.monotonic()
        writer.write((f"POST /{server.app_name} HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\n"
                      "Content-Length: 10000\r\n\r\nabc").encode())
        await writer.drain()
        data = await asyncio.wait_for(reader.read(), 30)
        writer.close()
        return time.monotonic() - opened, data

    lasted, data = run(scenario())
    print("stalled body", {"closed_after_s": round(lasted, 2), "bytes_back": len(data)})
    assert IDLE_TIMEOUT_S - 1 <= lasted <= IDLE_TIMEOUT_S + 3, lasted
    assert len(data) < 1000, data[:200]


async def websocket_slow_reader(page_url: str, *, changes: int, source: str | None = None, **kw) -> dict:
    """A session that stops reading and keeps moving the big slider, each move answered with
    2 MB; returns when the server closed it."""
    attacker = await Session(page_url, source_ip=source, **kw).open()
    attacker._reader.cancel()  # the attacker reads nothing from now on
    with contextlib.suppress(asyncio.CancelledError):
        await attacker._reader
    attacker._ws.stream.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    slider = attacker.find("Slider", css_class="big-slider")
    sent, start, stalled_at = 0, time.monotonic(), None
    for i in range(changes):
        event = {"events": [{"kind": "ModelChanged", "model": {"id": slider["id"]}, "attr": "value_throttled",
                             "new": 1.0 + i % 97}]}
        try:  # one Bokeh message: header, metadata, content (the client's reader is gone)
            for frame in (json.dumps({"msgid": f"slow-{i}", "msgtype": "PATCH-DOC"}), "{}", json.dumps(event)):
                await asyncio.wait_for(attacker._ws.write_message(frame), 45)
        except Exception:  # noqa: BLE001 - closed, or stalled for good
            stalled_at = time.monotonic()
            break
        sent += 1
        await asyncio.sleep(0.1)  # past Panel's 50 ms debounce: every move is answered
    # Whether the server closed it: the client sees the close (or a reset) once it reads again.
    closed = False
    with contextlib.suppress(Exception):
        while True:
            msg = await asyncio.wait_for(attacker._ws.read_message(), 15)
            if msg is None:
                closed = True
                break
    return {"changes_sent": sent, "closed": closed,
            "stalled_after_s": round((stalled_at or time.monotonic()) - start, 2)}


async def pull_flood(page_url: str, *, requests: int) -> dict:
    """One websocket asking for its whole document again and again (PULL-DOC-REQ)."""
    attacker = await Session(page_url).open()
    answered = 0
    try:
        for _ in range(requests):
            await attacker.request("PULL-DOC-REQ", {}, 10)
            answered += 1
    except Exception:  # noqa: BLE001 - the server closed it
        pass
    await asyncio.wait_for(attacker.closed.wait(), 10)
    return {"answered": answered, "closed": attacker.closed.is_set()}


async def message_flood(page_url: str, *, messages: int) -> dict:
    """One websocket sending small valid messages (an empty PATCH-DOC) as fast as it can,
    never waiting for the answers."""
    attacker = await Session(page_url).open()
    sent = 0
    try:
        for i in range(messages):
            for frame in (json.dumps({"msgid": f"f{i}", "msgtype": "PATCH-DOC"}), "{}", '{"events": []}'):
                await attacker._ws.write_message(frame)
            sent += 1
    except Exception:  # noqa: BLE001 - the server closed it
        pass
    await asyncio.wait_for(attacker.closed.wait(), 15)
    return {"messages_sent": sent, "closed": attacker.closed.is_set()}


@pytest.mark.slow
def test_a_second_document_request_or_a_frame_flood_closes_the_websocket(probe_worker):
    """Asking for the whole document costs the worker a serialisation of every model of the
    session (the dashboard's: tens of ms) for a few bytes sent: BokehJS asks once per
    connection, and so may anyone. Tiny frames as fast as possible: STM_VIS_WS_FRAMES_PER_S."""
    server = probe_worker
    pulls = run(pull_flood(server.page_url, requests=50))
    flood = run(message_flood(server.page_url, messages=20_000))
    print("pull flood", pulls, "message flood", flood)
    assert pulls == {"answered": 0, "closed": True}, pulls  # the first came with open()
    # 20 000 messages are 60 000 frames: far over the burst of 2000 and 200 a second.
    assert flood["closed"] and flood["messages_sent"] < 20_000, flood
    log = server.log()
    assert "its client asked for the whole document again" in log and "its client sends too many messages" in log
    assert server.alive()


@pytest.mark.slow
def test_a_websocket_that_reads_nothing_is_closed(probe_worker):
    """The worker here closes a websocket after 5 s of a message not written (30 s by default)
    and pings only every 600 s, so that it is the send timeout that acts, not the ping."""
    server = probe_worker

    async def scenario():
        other = await Session(server.page_url).open()
        rss_before = rss_bytes(server.pid)
        async with Watch(f"{server.base_url}/liveness", other, seconds=12) as watch:
            attack = await websocket_slow_reader(server.page_url, changes=200, source="127.0.0.43")
        rss_after = rss_bytes(server.pid)
        # the session is usable again for others and the worker says why it closed the socket
        again = await Session(server.page_url).open()
        await again.close()
        await other.close()
        return watch, attack, rss_before, rss_after

    watch, attack, rss_before, rss_after = run(scenario())
    summary = {**watch.summary(), **attack, "rss_growth_mib": round((rss_after - rss_before) / 2**20, 1)}
    print("websocket slow reader", summary)
    assert len(watch.liveness) >= 50 and not any(math.isinf(x) for x in watch.liveness), summary
    assert percentile(watch.liveness, 95) <= 0.25, summary
    assert attack["closed"], summary
    assert "its client read nothing for 5 s" in server.log(), server.log()[-2000:]
    # What the worker buffered for it is bounded by the socket buffers and one message: RSS grew
    # by less than 40 MiB (a page session is ~10 MiB).
    assert rss_after - rss_before < 40 * 2**20, summary
    assert server.alive()
    # While the attacker's write is stalled (until the send timeout drops it) the other session
    # is answered as usual: its session lock and its socket are its own. (The updates once seen
    # "unanswered" here were the probe's first value, the slider's own: no change, no answer.)
    watch.check_goals(summary)


def test_panel_still_writes_pane_updates_to_tornado_itself():
    """Canary for deploy/worker.py's BoundedWrites: Panel sends a pane's update by calling
    Tornado's ``WebSocketHandler.write_message`` on the socket (holoviz/panel#1148, PR #1170),
    not through the handler's own ``write_message``, so the worker's send timeout never sees
    it and only a bound in the protocol, which every write passes, does. If this fails, Panel
    writes another way: check whether the bound is still what stops a server push."""
    import inspect

    from panel.io import document

    assert "WebSocketHandler.write_message(socket" in inspect.getsource(document.dispatch_tornado)


async def push_to_a_reader_of_nothing(page_url: str, *, seconds: float, source: str) -> dict:
    """A session that starts the server's push, then reads nothing for ``seconds`` and sends
    nothing either (so no reply of Bokeh's, and no send timeout, is involved); then whether the
    server has dropped it: it has if the connection ends within 5 s of reading again."""
    attacker = await Session(page_url, source_ip=source).open()
    toggle = attacker.find("Toggle", css_class="push-toggle")
    await attacker.request("PATCH-DOC", {"events": [{"kind": "ModelChanged", "model": {"id": toggle["id"]},
                                                     "attr": "active", "new": True}]})
    attacker._reader.cancel()  # reads nothing from now on
    with contextlib.suppress(asyncio.CancelledError):
        await attacker._reader
    await asyncio.sleep(seconds)
    closed, drained, end = False, 0, time.monotonic() + 5
    with contextlib.suppress(Exception):
        while time.monotonic() < end:
            msg = await asyncio.wait_for(attacker._ws.read_message(), max(0.1, end - time.monotonic()))
            if msg is None:
                closed = True
                break
            drained += len(msg)
    attacker._ws.close()
    return {"closed": closed, "drained_mib": round(drained / 2**20, 1)}


@pytest.fixture(scope="module")
def unbounded_worker(tmp_path_factory):
    """The probe app on a worker whose write bound is as high as it goes (1 GiB): the control."""
    app = tmp_path_factory.mktemp("slow-app-unbounded") / "slow"
    app.mkdir()
    (app / "main.py").write_text(SLOW_APP)
    env = {"STM_VIS_LOG_LEVEL": "warning", "STM_VIS_WS_PING_S": "600", "STM_VIS_WS_WRITE_BUFFER_BYTES": str(2**30)}
    with serve(app, env=env, log_dir=tmp_path_factory.mktemp("slow-unbounded")) as server:
        yield server


@pytest.mark.slow
@pytest.mark.parametrize("bound", ["default", "control"])
def test_a_server_push_to_a_websocket_that_reads_nothing_is_dropped_at_the_write_bound(probe_worker,
                                                                                        unbounded_worker, bound):
    """Panel writes a pane's updates to Tornado itself (holoviz/panel#1148), past Bokeh's write
    lock and the worker's send timeout, and without the session's lock: a push from the server
    (here 1 MiB every 100 ms) keeps writing to a client that reads nothing, and Tornado keeps
    all of it. The worker drops such a connection once more than STM_VIS_WS_WRITE_BUFFER_BYTES
    (8 MiB) wait. The control, the same attack on a worker with a 1 GiB bound, shows that the
    measurement can tell: there the connection stays and the worker's memory grows by tens of
    MiB in the same 8 s (only the ping, every 600 s here and 20 s by default, would end it)."""
    server = probe_worker if bound == "default" else unbounded_worker

    async def scenario():
        other = await Session(server.page_url).open()
        rss_before = rss_bytes(server.pid)
        async with Watch(f"{server.base_url}/liveness", other, seconds=8) as watch:
            attack = asyncio.get_running_loop().create_task(
                push_to_a_reader_of_nothing(server.page_url, seconds=8, source="127.0.0.45"))
            await asyncio.sleep(7.5)
            rss_held = rss_bytes(server.pid)
        result = await attack
        await other.close()
        return watch, result, rss_before, rss_held

    watch, attack, rss_before, rss_held = run(scenario())
    growth = rss_held - rss_before
    summary = {**watch.summary(), **attack, "rss_growth_mib": round(growth / 2**20, 1)}
    print("server push to a reader of nothing", bound, summary)
    watch.check_goals(summary)
    assert server.alive()
    if bound == "default":
        assert attack["closed"], summary
        assert "has not taken" in server.log(), server.log()[-2000:]
        # What waits for it is bounded: 8 MiB in the worker plus one push, beside the kernel's
        # socket buffers (a few MiB on loopback), and the session's own ~10 MiB.
        assert growth < 40 * 2**20, summary
    else:
        assert not attack["closed"], summary
        assert "has not taken" not in server.log()
        # 1 MiB every 100 ms for ~7 s, less what the kernel's buffers took: ~60 MiB.
        assert growth > 40 * 2**20, summary


@pytest.mark.slow
def test_slow_readers_of_a_library_file_cost_the_worker_little(probe_worker):
    """Direct to a worker, Tornado has no send timeout for HTTP answers: 100 clients that never
    read plotly.js (4.6 MB) keep their connections (nginx's send_timeout ends them behind
    nginx, and nginx caches library files). What they cost the worker while they hang is
    bounded: each holds one 64 kB chunk of the file, and the worker stays live. Their start is
    100 downloads of 4.6 MB at once (the kernel takes a few MB of each before the clients'
    windows close): that push is not held to the goals, because a fast client causes it just as
    well (it is a download flood: ~2 s of the loop here; nginx's cache and limit_req bound it)."""
    server = probe_worker

    async def scenario():
        other = await Session(server.page_url).open()
        rss_before = rss_bytes(server.pid)
        readers = asyncio.get_running_loop().create_task(slow_readers(
            "127.0.0.1", server.port, plotly_path(), source="127.0.0.44", connections=100, seconds=12))
        await asyncio.sleep(4)  # the push (not measured: see above)
        async with Watch(f"{server.base_url}/liveness", other, seconds=6) as held:
            pass
        rss_held = rss_bytes(server.pid)
        attack = await readers
        await other.close()
        return held, attack, rss_before, rss_held

    held, attack, rss_before, rss_held = run(scenario())
    summary = {**held.summary(), **attack, "rss_growth_mib": round((rss_held - rss_before) / 2**20, 1)}
    print("slow readers worker", summary)
    held.check_goals(summary)
    assert rss_held - rss_before < 40 * 2**20, summary
    assert server.alive()
