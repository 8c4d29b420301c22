"""Load benchmark: N concurrent dashboard sessions, each moving a slider R times a second.

    .venv/bin/python benchmarks/load.py                       # goal: 20 sessions x 2/s x 60 s
    .venv/bin/python benchmarks/load.py --sessions 3 --duration 5
    .venv/bin/python benchmarks/load.py --url https://host/app --pid 1234 --settle 80

Each session is what a browser tab is to the server: an HTTP GET of the page (which creates the
session and carries its token), the Bokeh websocket on ``<page>/ws``, and BokehJS's
``document_ready`` event. A session changes a slider's ``value`` and ``value_throttled``
together (what a browser sends when a drag ends), by default the mass slider (M moves every
view: Bode, surface, ridge, peak trend), alternating between two values, or with --fresh a new
value each time (so the server's result caches cannot answer). It measures the *update
latency*: from sending that PATCH-DOC to receiving the server's first PATCH-DOC carrying
recomputed data (new ColumnDataSource columns or a Plotly pane's ``data``). Changes follow
the session's R-per-second clock as a user's drag does: the next change waits for the last
one's first result (so that each change is its own revision), not for its slower views, which
the server computes for the newest design only. A first result slower than 1/R delays the next
change, so the achieved rate is reported beside the requested one (and must be >= 95 % of it),
and an update not answered within --update-timeout is an error. For the dashboard it also
measures, afterwards from the status log, the *complete* latency of every change: until its
``.app-status`` first reported every view drawn at that change's revision or a later one
(data-busy="false", app/README_TESTING.md).

Memory: resident set size (RSS) of the server process and its children (``--num-procs``) is
read from psutil when installed, else /proc/PID/status. The *idle baseline* is taken after
one warm-up session has come and gone (the first session imports the app's modules, which
is not a per-session cost); then RSS with all sessions open, and RSS after they closed and
the server discarded them (--unused-session-lifetime). Bokeh's sliders example keeps most of
its growth after sessions close (bokeh #11477): this is the number that catches a leak.

Without --url the benchmark starts the dashboard itself through deploy/serve.sh on a free
127.0.0.1 port, with short session time-outs so that closed sessions are discarded quickly.
Traffic only ever goes to the URL given or to that local server. Exit status 0 when the goals
hold (no error, the rate achieved, p95 <= --max-p95, RSS after close within --max-rss-growth
of the baseline).

The client speaks Bokeh's websocket protocol directly with Tornado (no bokeh.client Document
per session): twenty full client-side Documents would cost the 2-core machine as much CPU as
the server under test.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import dataclasses
import json
import os
import re
import signal
import socket
import ssl
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from bokeh.client.websocket import WebSocketClientConnectionWrapper
from bokeh.protocol import Protocol
from bokeh.protocol.receiver import Receiver
from tornado.httpclient import AsyncHTTPClient, HTTPClientError, HTTPRequest
from tornado.websocket import WebSocketClosedError, websocket_connect

REPO = Path(__file__).resolve().parents[1]
SERVE_SH = REPO / "deploy" / "serve.sh"

#: Event kinds and ModelChanged attributes that carry a recomputed result: new curve data
#: (ColumnDataSource columns, a Plotly pane's ``data``), not widgets mirroring the slider, not
#: status text or loading spinners.
RESULT_EVENT_KINDS = frozenset({"ColumnDataChanged", "ColumnsStreamed", "ColumnsPatched"})
RESULT_ATTRS = frozenset({"data"})
TOKEN_RE = re.compile(r'"token"\s*:\s*"([^"]+)"')
#: The dashboard's machine-readable status (app/README_TESTING.md): ``.app-status-inner``
#: with data-revision and data-busy; Panel's HTML pane may send it HTML-escaped.
_Q = r'(?:"|&quot;|\\")'
STATUS_RE = re.compile(rf"app-status-inner{_Q}?[^>]*?data-revision={_Q}(\d+){_Q}.*?data-busy={_Q}(true|false)")


class LoadError(RuntimeError):
    """A session could not be opened or the server misbehaved."""


# --------------------------------------------------------------------------- server processes


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket() as sock:
        sock.bind((host, 0))
        return sock.getsockname()[1]


def rss_bytes(pid: int, children: bool = True) -> int:
    """Resident set size of ``pid`` (and its child processes) [bytes]."""
    try:
        import psutil
    except ImportError:
        psutil = None
    if psutil is not None:
        proc = psutil.Process(pid)
        procs = [proc] + (proc.children(recursive=True) if children else [])
        total = 0
        for p in procs:
            with contextlib.suppress(psutil.NoSuchProcess):
                total += p.memory_info().rss
        return total
    pids = [pid] + (_proc_children(pid) if children else [])
    total = 0
    for p in pids:
        with contextlib.suppress(FileNotFoundError, ProcessLookupError):
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1]) * 1024
    return total


def _proc_children(pid: int) -> list[int]:
    found: list[int] = []
    todo = [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            with contextlib.suppress(FileNotFoundError):
                kids = [int(k) for k in (task / "children").read_text().split()]
                found += kids
                todo += kids
    return found


@dataclasses.dataclass
class Server:
    """A `panel serve` started through deploy/serve.sh (see :func:`serve`)."""

    process: subprocess.Popen
    port: int
    host: str
    app_name: str
    log_path: Path
    env: dict[str, str]

    @property
    def pid(self) -> int:
        return self.process.pid

    @property
    def base_url(self) -> str:
        return f"http://{self.host}:{self.port}"

    @property
    def page_url(self) -> str:
        return f"{self.base_url}/{self.app_name}"

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.process.poll() is None

    def stop(self, timeout: float = 10.0) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout)

    def kill(self) -> None:
        """SIGKILL: a crashed worker, no clean shutdown."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait(10)


def wait_http_ok(url: str, timeout: float, process: subprocess.Popen | None = None,
                 context: ssl.SSLContext | None = None) -> None:
    deadline = time.monotonic() + timeout
    last: Exception | None = None
    while time.monotonic() < deadline:
        if process is not None and process.poll() is not None:
            raise LoadError(f"server exited with {process.returncode} before {url} answered")
        try:
            with urllib.request.urlopen(url, timeout=2, context=context) as response:
                if response.status == 200:
                    return
        except OSError as error:
            last = error
        time.sleep(0.2)
    raise LoadError(f"{url} did not answer 200 within {timeout} s (last error: {last})")


def start_server(app_dir: Path | str, *, port: int | None = None, host: str = "127.0.0.1",
                 origins: str | None = None, env: dict[str, str] | None = None,
                 args: tuple[str, ...] = (), log_dir: Path | None = None,
                 timeout: float = 90.0) -> Server:
    """Start deploy/serve.sh for ``app_dir`` and wait until /liveness answers."""
    app_dir = Path(app_dir).resolve()
    port = port or free_port(host)
    log_dir = Path(log_dir or tempfile.mkdtemp(prefix="stm-vis-serve-"))
    log_path = log_dir / f"panel-{port}.log"
    full_env = dict(os.environ)
    # serve.sh execs `panel`: the one of the interpreter running this code.
    full_env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{full_env.get('PATH', '')}"
    full_env.update({
        "STM_VIS_APP": str(app_dir),
        "STM_VIS_ADDRESS": host,
        "STM_VIS_PORT": str(port),
        "STM_VIS_ALLOWED_ORIGINS": origins or f"{host}:{port},localhost:{port}",
        "BOKEH_RESOURCES": "server",
    })
    full_env.update(env or {})
    with open(log_path, "wb") as log:
        process = subprocess.Popen(["sh", str(SERVE_SH), *args], cwd=app_dir.parent, env=full_env,
                                   stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    server = Server(process, port, host, app_dir.name, log_path, full_env)
    try:
        prefix = full_env.get("STM_VIS_PREFIX", "").strip("/")
        wait_http_ok(f"{server.base_url}/{prefix + '/' if prefix else ''}liveness", timeout, process)
    except BaseException:
        server.stop()
        raise LoadError(f"server did not start; log:\n{server.log()[-4000:]}") from None
    return server


@contextlib.contextmanager
def serve(app_dir: Path | str, **kwargs: Any) -> Iterator[Server]:
    server = start_server(app_dir, **kwargs)
    try:
        yield server
    finally:
        server.stop()


# --------------------------------------------------------------------------- websocket client


def iter_models(node: Any) -> Iterator[dict]:
    """Every serialized Bokeh model (``{"type": "object", "name", "id", ...}``) inside ``node``."""
    stack = [node]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            if item.get("type") == "object" and "id" in item and "name" in item:
                yield item
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)


def _is_result(events: list[dict], exclude_ids: set[str]) -> bool:
    for event in events:
        model_id = (event.get("model") or {}).get("id") if isinstance(event.get("model"), dict) else None
        if model_id in exclude_ids:
            continue
        kind = event.get("kind")
        if kind in RESULT_EVENT_KINDS:
            return True
        if kind == "ModelChanged" and event.get("attr") in RESULT_ATTRS:
            return True
    return False


class Session:
    """One browser-like session: page GET, then the Bokeh websocket protocol."""

    def __init__(self, page_url: str, *, origin: str | None = None, source_ip: str | None = None,
                 ca_certs: str | None = None, timeout: float = 60.0,
                 cookies: str | None = None) -> None:
        self.page_url = page_url
        parts = urllib.parse.urlsplit(page_url)
        self.origin = origin or f"{parts.scheme}://{parts.netloc}"
        self.source_ip = source_ip
        self.ca_certs = ca_certs
        self.timeout = timeout
        self.cookies = cookies
        self.doc: dict = {}
        self.models: dict[str, dict] = {}
        self.patches: list[tuple[float, list[dict]]] = []
        self.errors: list[str] = []
        #: (revision, busy) of the dashboard's .app-status, when the app has one
        self.status: tuple[int, bool] | None = None
        self.status_at = 0.0
        #: every status seen: (perf_counter time, revision, busy)
        self.status_log: list[tuple[float, int, bool]] = []
        self.closed = asyncio.Event()
        self._ws = None
        self._wrapper: WebSocketClientConnectionWrapper | None = None
        self._receiver = Receiver(Protocol())
        self._replies: dict[str, asyncio.Future] = {}
        self._patch_event = asyncio.Event()
        self.last_complete: float | None = None
        self._reader: asyncio.Task | None = None

    def _request(self, url: str, **kwargs: Any) -> HTTPRequest:
        headers = {"Origin": self.origin, "User-Agent": "stm-vis-load/1"}
        if self.cookies:
            headers["Cookie"] = self.cookies
        return HTTPRequest(url, headers=headers, network_interface=self.source_ip,
                           ca_certs=self.ca_certs, request_timeout=self.timeout,
                           connect_timeout=self.timeout, **kwargs)

    async def fetch_page(self) -> str:
        response = await AsyncHTTPClient().fetch(self._request(self.page_url))
        return response.body.decode("utf-8", errors="replace")

    async def open(self) -> Session:
        html = await self.fetch_page()
        match = TOKEN_RE.search(html)
        if match is None:
            raise LoadError(f"no session token in the page at {self.page_url}")
        parts = urllib.parse.urlsplit(self.page_url)
        scheme = "wss" if parts.scheme == "https" else "ws"
        ws_url = urllib.parse.urlunsplit((scheme, parts.netloc, parts.path.rstrip("/") + "/ws", "", ""))
        await self.connect(ws_url, match.group(1))
        return self

    async def connect(self, ws_url: str, token: str) -> None:
        """Open the websocket (raises HTTPClientError e.g. 403 for a refused Origin)."""
        self._ws = await asyncio.wait_for(
            websocket_connect(self._request(ws_url), subprotocols=["bokeh", token],
                              max_message_size=64 * 2**20),
            self.timeout)
        # Browsers disable Nagle's algorithm; without this each 3-frame message waits for a
        # delayed ACK and every round trip gains ~40-90 ms that no browser would see.
        self._ws.stream.set_nodelay(True)
        self._wrapper = WebSocketClientConnectionWrapper(self._ws)
        ack = await asyncio.wait_for(self._read_message(), self.timeout)
        if ack is None or ack.msgtype != "ACK":
            raise LoadError(f"expected ACK, got {ack and ack.msgtype}")
        self._reader = asyncio.get_running_loop().create_task(self._read_loop())
        reply = await self.request("PULL-DOC-REQ", {})
        self.doc = reply.content["doc"]
        self.models = {m["id"]: m for m in iter_models(self.doc)}
        if not self.doc.get("roots"):
            raise LoadError("the server sent an empty document: the app raised while building "
                            "the page (see the server log)")
        # What BokehJS sends once the page is rendered: Panel runs its onload callbacks and
        # only then treats the session as loaded (without it, some updates are never sent).
        await self.request("PATCH-DOC", {"events": [{
            "kind": "MessageSent", "msg_type": "bokeh_event",
            "msg_data": {"type": "event", "name": "document_ready", "values": {}}}]})
        for model in self.models.values():
            text = model.get("attributes", {}).get("text")
            if isinstance(text, str) and "app-status" in text:
                self._note_status([{"kind": "ModelChanged", "new": text}])

    async def _read_message(self):
        while True:
            fragment = await self._ws.read_message()
            if fragment is None:
                return None
            message = await self._receiver.consume(fragment)
            if message is not None:
                return message

    async def _read_loop(self) -> None:
        try:
            while True:
                message = await self._read_message()
                if message is None:
                    break
                reqid = message.header.get("reqid")
                if message.msgtype == "PATCH-DOC":
                    events = message.content.get("events", [])
                    self.patches.append((time.perf_counter(), events))
                    self._note_status(events)
                    self._patch_event.set()
                elif message.msgtype == "ERROR":
                    self.errors.append(f"server ERROR: {message.content.get('text')}")
                if reqid in self._replies and not self._replies[reqid].done():
                    self._replies[reqid].set_result(message)
        except Exception as error:  # noqa: BLE001 - recorded, the session is over
            self.errors.append(f"read loop: {error!r}")
        finally:
            self.closed.set()
            for future in self._replies.values():
                if not future.done():
                    future.set_exception(LoadError("connection closed"))
                    future.exception()  # retrieved by request(), or by nobody: no warning

    def _note_status(self, events: list[dict]) -> None:
        for event in events:
            new = event.get("new")
            if event.get("kind") == "ModelChanged" and isinstance(new, str) and "app-status" in new:
                match = STATUS_RE.search(new)
                if match:
                    self.status = (int(match.group(1)), match.group(2) == "true")
                    self.status_at = time.perf_counter()
                    self.status_log.append((self.status_at, *self.status))

    async def request(self, msgtype: str, content: dict, timeout: float | None = None):
        future = asyncio.get_running_loop().create_future()
        msgid = uuid.uuid4().hex
        self._replies[msgid] = future
        if self._ws is None or self.closed.is_set():
            raise LoadError("session is closed")
        try:
            await self._ws.write_message(json.dumps({"msgid": msgid, "msgtype": msgtype}))
            await self._ws.write_message("{}")
            await self._ws.write_message(json.dumps(content))
        except WebSocketClosedError:
            self._replies.pop(msgid, None)
            raise LoadError(f"{msgtype}: the server closed the connection") from None
        try:
            reply = await asyncio.wait_for(future, timeout or self.timeout)
        finally:
            self._replies.pop(msgid, None)
        if reply.msgtype == "ERROR":
            raise LoadError(f"{msgtype}: server ERROR {reply.content.get('text')}")
        return reply

    def find(self, name: str | None = None, *, title: str | None = None,
             css_class: str | None = None) -> dict:
        """First model matching Bokeh type ``name`` (``Button`` also finds Panel's
        ``panel.models.widgets.Button``), ``title`` and/or a CSS class."""
        for model in self.models.values():
            attrs = model.get("attributes", {})
            if name is not None and model["name"] != name and not model["name"].endswith("." + name):
                continue
            if title is not None and attrs.get("title") != title and attrs.get("name") != title:
                continue
            if css_class is not None and css_class not in (attrs.get("css_classes") or []):
                continue
            return model
        raise LoadError(f"no model name={name!r} title={title!r} css_class={css_class!r}; "
                        f"types here: {sorted({m['name'] for m in self.models.values()})}")

    async def change(self, model_id: str, values: dict[str, Any], *,
                     timeout: float | None = None, wait: bool = True, complete: bool = True) -> float:
        """Set attributes of a model; seconds until the server's first result patch arrives.

        When the app has the dashboard's status element and ``complete`` is set,
        :attr:`last_complete` is then the time until it reported every view redrawn
        (``data-busy="false"`` at a new revision).
        """
        events = [{"kind": "ModelChanged", "model": {"id": model_id}, "attr": attr, "new": new}
                  for attr, new in values.items()]
        start_index = len(self.patches)
        revision = self.status[0] if self.status else None
        self.last_complete = None
        t0 = time.perf_counter()
        await self.request("PATCH-DOC", {"events": events}, timeout)
        if not wait:
            return 0.0
        first = await self.wait_result(t0, start_index, {model_id}, timeout or self.timeout)
        if revision is not None and complete:
            self.last_complete = await self.wait_idle(t0, revision, timeout or self.timeout)
        return first

    async def wait_idle(self, t0: float, revision: int, timeout: float) -> float:
        """Seconds from ``t0`` until the status shows a revision after ``revision``, not busy."""
        deadline = t0 + timeout
        while not (self.status and self.status[0] > revision and not self.status[1]):
            remaining = deadline - time.perf_counter()
            if remaining <= 0 or self.closed.is_set():
                raise LoadError(f"status not idle after revision {revision} within {timeout} s "
                                f"(last {self.status})")
            self._patch_event.clear()
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(self._patch_event.wait(), min(remaining, 0.5))
        return self.status_at - t0

    async def click(self, model_id: str, event: str = "button_click", *, wait: bool = True,
                    timeout: float | None = None,
                    until: Callable[[list[dict]], bool] | None = None) -> float:
        """Send a model event such as a Button's ``button_click``; seconds until a patch
        for which ``until(events)`` holds (default: a result patch)."""
        content = {"events": [{"kind": "MessageSent", "msg_type": "bokeh_event",
                               "msg_data": {"type": "event", "name": event,
                                            "values": {"type": "map", "entries": [["model", {"id": model_id}]]}}}]}
        start_index = len(self.patches)
        t0 = time.perf_counter()
        await self.request("PATCH-DOC", content, timeout)
        if not wait:
            return 0.0
        return await self.wait_result(t0, start_index, {model_id}, timeout or self.timeout, until)

    async def wait_result(self, t0: float, start_index: int, exclude_ids: set[str],
                          timeout: float, until: Callable[[list[dict]], bool] | None = None) -> float:
        deadline = t0 + timeout
        index = start_index
        while True:
            while index < len(self.patches):
                arrived, events = self.patches[index]
                index += 1
                if (until(events) if until else _is_result(events, exclude_ids)):
                    return arrived - t0
            remaining = deadline - time.perf_counter()
            if remaining <= 0 or self.closed.is_set():
                raise LoadError(f"no result patch within {timeout} s"
                                + (" (connection closed)" if self.closed.is_set() else ""))
            self._patch_event.clear()
            if index < len(self.patches):
                continue
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(self._patch_event.wait(), remaining)

    async def close(self) -> None:
        if self._ws is not None:
            self._ws.close(1000, "done")
        if self._reader is not None:
            with contextlib.suppress(asyncio.TimeoutError, asyncio.CancelledError):
                await asyncio.wait_for(self._reader, 5)


def slider_value_at(model: dict, fraction: float) -> float:
    """The value ``fraction`` (0..1) of the way along a slider's range, on one of its steps."""
    attrs = model.get("attributes", {})
    start, end = attrs.get("start", 0.0), attrs.get("end", 1.0)
    step = attrs.get("step") or 0
    value = start + fraction * (end - start)
    return start + round((value - start) / step) * step if step else value


def slider_values(model: dict) -> tuple[float, float]:
    """Two values well inside a slider's range, so that every change is a real change."""
    attrs = model.get("attributes", {})
    start, end = attrs.get("start", 0.0), attrs.get("end", 1.0)
    step = attrs.get("step") or 0
    a, b = slider_value_at(model, 0.3), slider_value_at(model, 0.7)
    if isinstance(start, int) and isinstance(end, int) and float(step).is_integer():
        a, b = int(a), int(b)
    if a == b:
        a, b = start, end
    return a, b


# --------------------------------------------------------------------------- load run


@dataclasses.dataclass
class LoadResult:
    sessions: int
    rate_hz: float
    duration_s: float
    updates: int
    errors: list[str]
    latencies_s: list[float]
    open_s: list[float]
    complete_s: list[float] = dataclasses.field(default_factory=list)
    rss_start: int | None = None
    rss_idle: int | None = None
    rss_loaded: int | None = None
    rss_after: int | None = None
    #: RSS after each further round of the same load (``rounds`` > 1): growth from round to
    #: round is a leak, while a first-round rise that then stays flat is the allocator's and the
    #: caches' high-water mark.
    rss_after_rounds: list[int] = dataclasses.field(default_factory=list)

    def percentile(self, q: float, data: list[float] | None = None) -> float:
        """Nearest-rank percentile of the first-result latencies (or of ``data``)."""
        data = sorted(self.latencies_s if data is None else data)
        if not data:
            return float("nan")
        return data[min(len(data) - 1, max(0, round(q / 100 * len(data) + 0.5) - 1))]

    rounds: int = 1

    @property
    def achieved_rate_hz(self) -> float:
        total = self.sessions * self.duration_s * self.rounds
        return self.updates / total if total else 0.0

    @property
    def rss_per_session(self) -> float | None:
        if self.rss_loaded is None or self.rss_idle is None or not self.sessions:
            return None
        return (self.rss_loaded - self.rss_idle) / self.sessions

    @property
    def rss_growth(self) -> float | None:
        if self.rss_after is None or not self.rss_idle:
            return None
        return self.rss_after / self.rss_idle - 1

    def summary(self) -> dict[str, Any]:
        mib = 2**20
        return {
            "sessions": self.sessions, "rate_hz": self.rate_hz, "duration_s": self.duration_s,
            "updates": self.updates, "achieved_rate_hz": round(self.achieved_rate_hz, 3),
            "errors": len(self.errors), "first_errors": self.errors[:5],
            "latency_p50_s": round(self.percentile(50), 4),
            "latency_p95_s": round(self.percentile(95), 4),
            "latency_max_s": round(max(self.latencies_s), 4) if self.latencies_s else None,
            "complete_p50_s": round(self.percentile(50, self.complete_s), 4) if self.complete_s else None,
            "complete_p95_s": round(self.percentile(95, self.complete_s), 4) if self.complete_s else None,
            "open_p50_s": round(statistics.median(self.open_s), 3) if self.open_s else None,
            "rss_start_mib": self.rss_start and round(self.rss_start / mib, 1),
            "rss_idle_mib": self.rss_idle and round(self.rss_idle / mib, 1),
            "rss_loaded_mib": self.rss_loaded and round(self.rss_loaded / mib, 1),
            "rss_per_session_mib": (None if self.rss_per_session is None
                                    else round(self.rss_per_session / mib, 2)),
            "rss_after_close_mib": self.rss_after and round(self.rss_after / mib, 1),
            "rss_growth_vs_idle": None if self.rss_growth is None else round(self.rss_growth, 3),
            "rss_after_each_round_mib": [round(r / mib, 1) for r in
                                         ([self.rss_after] if self.rss_after else []) + self.rss_after_rounds],
        }


async def _open_session(url: str, kwargs: dict, result: LoadResult) -> Session | None:
    t0 = time.perf_counter()
    try:
        session = await Session(url, **kwargs).open()
    except (LoadError, HTTPClientError, OSError, asyncio.TimeoutError) as error:
        result.errors.append(f"open: {error!r}")
        return None
    result.open_s.append(time.perf_counter() - t0)
    return session


def complete_latency(status_log: list[tuple[float, int, bool]], sent_at: float,
                     revision: int) -> float | None:
    """Seconds from ``sent_at`` until the status first showed every view drawn at ``revision``
    or later (a later change drawn in full also shows this one); None if it never did."""
    for t, rev, busy in status_log:
        if t >= sent_at and rev >= revision and not busy:
            return t - sent_at
    return None


def fresh_value(model: dict, tick: int, offset: float) -> float:
    """The ``tick``-th value of a walk through the middle 40 % of a slider's range that does not
    repeat for hundreds of steps (golden-ratio steps, rounded to the slider's step): a
    design the server has not computed yet, so its caches do not answer."""
    frac = (offset + tick * 0.6180339887498949) % 1.0
    return slider_value_at(model, 0.3 + 0.4 * frac)


async def _drive(session: Session, selector: dict, rate: float, duration: float,
                 result: LoadResult, timeout: float, fresh: bool = False, offset: float = 0.0) -> None:
    """Change the slider every 1/rate s, as a user dragging it does: the next change does not
    wait for the slower views (surface, peak trend) of the last one, which the server then
    computes for the newest design only. It does wait for the last change's first result
    (so that each change is its own revision and latencies can be matched); a first result
    slower than 1/rate shows as an achieved rate below the requested one."""
    try:
        slider = session.find(**selector)
    except LoadError as error:
        result.errors.append(str(error))
        return
    values = slider_values(slider)
    interval = 1.0 / rate
    start = time.perf_counter()
    tick = 0
    sent: list[tuple[float, int | None]] = []  # (time sent, revision of its first result)
    while time.perf_counter() - start < duration:
        value = fresh_value(slider, tick, offset) if fresh else values[tick % 2]
        t_sent = time.perf_counter()
        try:
            latency = await session.change(slider["id"], {"value": value, "value_throttled": value},
                                           timeout=timeout, complete=False)
        except (LoadError, asyncio.TimeoutError, OSError) as error:
            result.errors.append(f"update: {error!r}")
            if session.closed.is_set():
                return
        else:
            result.latencies_s.append(latency)
            sent.append((t_sent, session.status[0] if session.status else None))
            result.updates += 1
        tick += 1
        delay = start + tick * interval - time.perf_counter()
        if delay > 0:
            await asyncio.sleep(delay)
    # Let the last change finish, then match every change with the first full redraw after it.
    if sent and sent[-1][1] is not None:
        with contextlib.suppress(LoadError):
            await session.wait_idle(sent[-1][0], sent[-1][1] - 1, timeout)
        for t_sent, revision in sent:
            done = complete_latency(session.status_log, t_sent, revision)
            if done is None:
                result.errors.append(f"update: revision {revision} was never drawn in full")
            else:
                result.complete_s.append(done)
    result.errors.extend(session.errors)


async def run_load(page_url: str, *, sessions: int = 20, rate: float = 2.0, duration: float = 60.0,
                   selector: dict | None = None, pids: list[int] = (), settle: float = 5.0,
                   warmup: bool = True, update_timeout: float = 10.0, open_concurrency: int = 2,
                   log: Callable[[str], None] = lambda s: None, rounds: int = 1,
                   fresh: bool = False, **session_kwargs: Any) -> LoadResult:
    """Run the load and measure it (see the module docstring). With ``rounds`` > 1 the same
    load is repeated; latencies and errors accumulate, RSS is noted after each round."""
    selector = selector or {"name": "Slider"}
    result = LoadResult(sessions, rate, duration, 0, [], [], [], rounds=rounds)

    def measure() -> int | None:
        return sum(rss_bytes(pid) for pid in pids) if pids else None

    result.rss_start = measure()
    if warmup:
        log("warm-up session")
        warm = LoadResult(1, rate, 2.0, 0, [], [], [])
        session = await _open_session(page_url, session_kwargs, warm)
        if session is not None:
            await _drive(session, selector, rate, 2.0, warm, update_timeout)
            await session.close()
        if warm.errors:
            result.errors += [f"warm-up: {e}" for e in warm.errors]
            return result
        await _settle(settle, measure)
    result.rss_idle = measure()

    gate = asyncio.Semaphore(open_concurrency)

    async def guarded() -> Session | None:
        async with gate:
            return await _open_session(page_url, session_kwargs, result)

    for round_ in range(rounds):
        log(f"round {round_ + 1}/{rounds}: opening {sessions} sessions")
        opened = [s for s in await asyncio.gather(*(guarded() for _ in range(sessions))) if s]
        log(f"{len(opened)} open; driving {rate}/s for {duration} s")
        await asyncio.gather(*(_drive(s, selector, rate, duration, result, update_timeout,
                                      fresh=fresh, offset=(i + round_ * len(opened)) / (len(opened) * rounds))
                               for i, s in enumerate(opened)))
        if round_ == 0:
            result.rss_loaded = measure()
        for s in opened:
            await s.close()
        log("closed; waiting for the server to discard the sessions")
        await _settle(settle, measure)
        if round_ == 0:
            result.rss_after = measure()
        else:
            result.rss_after_rounds.append(measure())
    return result


async def _settle(seconds: float, measure: Callable[[], int | None]) -> None:
    """Wait ``seconds``, then until RSS stops changing by more than 1 % (at most 3 s more)."""
    await asyncio.sleep(seconds)
    last = measure()
    if last is None:
        return
    for _ in range(6):
        await asyncio.sleep(0.5)
        now = measure()
        if abs(now - last) <= 0.01 * last:
            return
        last = now


# --------------------------------------------------------------------------- command line


def _parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--app", default=str(REPO / "app"), help="app directory to serve [app/]")
    p.add_argument("--url", help="page URL of a running server instead of starting one")
    p.add_argument("--pid", type=int, action="append", default=[], help="server PID(s) for RSS")
    p.add_argument("--sessions", type=int, default=20)
    p.add_argument("--rate", type=float, default=2.0, help="slider changes per second per session")
    p.add_argument("--duration", type=float, default=60.0, help="seconds of load")
    p.add_argument("--slider-title", help="slider to move (its label)")
    p.add_argument("--slider-class", default="ctl-mass",
                   help="CSS class of the slider to move [ctl-mass: M moves every view]; '' = the first slider")
    p.add_argument("--fresh", action="store_true",
                   help="every change a new value (a design nobody computed yet) instead of two alternating ones")
    p.add_argument("--num-procs", type=int, default=1, help="--num-procs of the started server")
    p.add_argument("--num-threads", type=int, help="--num-threads of the started server")
    p.add_argument("--settle", type=float, help="seconds to wait for sessions to be discarded")
    p.add_argument("--rounds", type=int, default=1, help="repeat the load (leak vs high-water)")
    p.add_argument("--update-timeout", type=float, default=10.0, help="an update slower is an error")
    p.add_argument("--max-p95", type=float, default=1.0, help="goal: p95 latency [s]")
    p.add_argument("--max-rss-growth", type=float, default=0.20, help="goal: RSS after close vs idle")
    p.add_argument("--json", help="write the summary here")
    return p.parse_args(argv)


def check_goals(result: LoadResult, max_p95: float, max_rss_growth: float,
                min_rate_fraction: float = 0.95) -> list[str]:
    failed = []
    if result.errors:
        failed.append(f"{len(result.errors)} errors")
    if result.achieved_rate_hz < min_rate_fraction * result.rate_hz:
        failed.append(f"achieved {result.achieved_rate_hz:.2f} changes/s per session < "
                      f"{min_rate_fraction:.0%} of the {result.rate_hz:g}/s asked")
    if not result.latencies_s or result.percentile(95) > max_p95:
        failed.append(f"p95 {result.percentile(95):.3f} s > {max_p95} s")
    if result.rss_growth is not None and result.rss_growth > max_rss_growth:
        failed.append(f"RSS after close {result.rss_growth:+.1%} vs idle > {max_rss_growth:.0%}")
    return failed


def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    selector: dict[str, Any] = {"name": "Slider"}
    if args.slider_title:
        selector["title"] = args.slider_title
    if args.slider_class:
        selector["css_class"] = args.slider_class
    log = lambda s: print(f"[load {time.strftime('%H:%M:%S')}] {s}", file=sys.stderr)  # noqa: E731

    with contextlib.ExitStack() as stack:
        if args.url:
            url, pids, settle = args.url, args.pid, args.settle if args.settle is not None else 80.0
        else:
            env = {"STM_VIS_CHECK_UNUSED_SESSIONS_MS": "1000",
                   "STM_VIS_UNUSED_SESSION_LIFETIME_MS": "1000",
                   "STM_VIS_NUM_PROCS": str(args.num_procs), "STM_VIS_LOG_LEVEL": "warning"}
            if args.num_threads:
                env["STM_VIS_NUM_THREADS"] = str(args.num_threads)
            server = stack.enter_context(serve(args.app, env=env))
            log(f"serving {args.app} on {server.page_url} (pid {server.pid})")
            url, pids = server.page_url, [server.pid]
            settle = args.settle if args.settle is not None else 4.0
        result = asyncio.run(run_load(url, sessions=args.sessions, rate=args.rate,
                                      duration=args.duration, selector=selector, pids=pids,
                                      settle=settle, log=log, rounds=args.rounds,
                                      update_timeout=args.update_timeout, fresh=args.fresh))
    summary = result.summary()
    failed = check_goals(result, args.max_p95, args.max_rss_growth)
    summary["goals_failed"] = failed
    text = json.dumps(summary, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
