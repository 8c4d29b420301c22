"""A browser-less client of a Bokeh/Panel server: what a browser tab is to the server.

:class:`Session` fetches the page (which creates the session and carries its token), opens the
websocket ``<page>/ws`` with the subprotocols ``bokeh`` and the token, waits for ACK, pulls the
document (PULL-DOC-REQ) and sends BokehJS's ``document_ready`` event. It then changes model
attributes with PATCH-DOC messages, as a widget would, or with values no widget would send, and
times the server's replies: the first PATCH-DOC that carries recomputed data, and the
dashboard's ``.app-status`` reporting every view drawn (app/README_TESTING.md).

It speaks the protocol with Tornado directly (no client-side ``bokeh.document.Document`` per
session): twenty full client documents would cost a 2-core machine as much CPU as the server
under test.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import re
import time
import urllib.parse
import uuid
from collections.abc import Callable, Iterator
from typing import Any

from bokeh.client.websocket import WebSocketClientConnectionWrapper
from bokeh.protocol import Protocol
from bokeh.protocol.receiver import Receiver
from tornado.httpclient import AsyncHTTPClient, HTTPRequest
from tornado.websocket import WebSocketClosedError, websocket_connect

from stm_vis_testkit.server import LoadError

__all__ = ["LoadError", "Session", "interference", "iter_models", "slider_value_at", "slider_values"]

#: Event kinds and ModelChanged attributes that carry a recomputed result: new curve data
#: (ColumnDataSource columns, a Plotly pane's ``data``), not widgets mirroring the slider, not
#: status text or loading spinners.
RESULT_EVENT_KINDS = frozenset({"ColumnDataChanged", "ColumnsStreamed", "ColumnsPatched"})
RESULT_ATTRS = frozenset({"data"})
TOKEN_RE = re.compile(r'"token"\s*:\s*"([^"]+)"')
#: The status of older dashboards (an HTML pane: ``.app-status-inner`` with data-revision and
#: data-busy; Panel's HTML pane may send it HTML-escaped). Today's dashboard has a status
#: component whose data model carries ``revision``, ``complete``, ``busy`` and ``seq``
#: (app/README_TESTING.md).
_Q = r'(?:"|&quot;|\\")'
STATUS_RE = re.compile(rf"app-status-inner{_Q}?[^>]*?data-revision={_Q}(\d+){_Q}.*?data-busy={_Q}(true|false)")
#: Today's status element is a Bokeh ``Div`` (css class ``app-status``) whose text is that span with
#: every value as a data attribute; the page acknowledges a message that asks for it
#: (``data-ack`` grows) by setting the Div's ``tags`` to ``[ack]`` (app/README_TESTING.md).
STATUS_ATTR_RE = re.compile(r'data-([a-z0-9-]+)="([^"]*)"')
_STATUS_FIXED = {"revision", "complete", "errors", "tab", "search-state", "search-runs", "seq", "ack", "busy"}


def parse_status_text(text: str) -> dict[str, Any]:
    """The values of a status span: ints where they are numbers, ``busy`` a bool, the views' own
    revisions under ``views``."""
    values: dict[str, Any] = {"views": {}}
    for name, raw in STATUS_ATTR_RE.findall(text):
        value: Any = raw == "true" if name == "busy" else (int(raw) if raw.lstrip("-").isdigit() else raw)
        if name in _STATUS_FIXED:
            values[name.replace("-", "_")] = value
        else:
            values["views"][name] = value
    return values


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
                 cookies: str | None = None, headers: dict[str, str] | None = None,
                 ack_paints: bool = True) -> None:
        self.page_url = page_url
        parts = urllib.parse.urlsplit(page_url)
        self.origin = origin or f"{parts.scheme}://{parts.netloc}"
        self.source_ip = source_ip
        self.ca_certs = ca_certs
        self.timeout = timeout
        self.cookies = cookies
        #: extra request headers of the page GET and the websocket (e.g. Authorization)
        self.headers = dict(headers or {})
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
        #: a message is three websocket frames: one writer at a time, or two messages interleave
        self._write_lock = asyncio.Lock()
        #: the status component (today's dashboard): its model id, its data model's id and values
        self.status_model_id: str | None = None
        self.status_data_id: str | None = None
        self.status_div_id: str | None = None
        self._ack_asked = 0
        self.status_values: dict[str, Any] = {}
        #: (perf_counter time, complete revision) every time the status' complete revision changed
        self.complete_log: list[tuple[float, int]] = []
        #: answer the page's "painted" acknowledgements as a browser does (after two frames)
        self.ack_paints = ack_paints
        self.acks_sent = 0
        #: bytes received on the websocket (every frame: headers, contents and binary buffers)
        self.bytes_received = 0
        #: the session token of the page (set by :meth:`open`)
        self.token: str | None = None

    @property
    def ws_url(self) -> str:
        parts = urllib.parse.urlsplit(self.page_url)
        scheme = "wss" if parts.scheme == "https" else "ws"
        return urllib.parse.urlunsplit((scheme, parts.netloc, parts.path.rstrip("/") + "/ws", "", ""))

    def _request(self, url: str, **kwargs: Any) -> HTTPRequest:
        headers = {"Origin": self.origin, "User-Agent": "stm-vis-load/1", **self.headers}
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
        self.token = match.group(1)
        await self.connect(self.ws_url, self.token)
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
            attrs = model.get("attributes", {})
            text = attrs.get("text")
            if "app-status" in (attrs.get("css_classes") or []) and isinstance(text, str) and "app-status-inner" in text:
                self.status_model_id = self.status_div_id = model["id"]
                self._note_status_div(text)
            elif isinstance(text, str) and "app-status" in text:
                self._note_status([{"kind": "ModelChanged", "new": text}])
            data = attrs.get("data")
            if "app-status" in (attrs.get("css_classes") or []) and isinstance(data, dict) and "id" in data:
                self.status_model_id, self.status_data_id = model["id"], data["id"]
                values = self.models.get(data["id"], {}).get("attributes", {})
                # attributes at their default are not sent: revision 0, complete 0, not busy, seq 0
                self.status_values = {k: values.get(k, d) for k, d in
                                      (("revision", 0), ("complete", 0), ("busy", False), ("seq", 0))}
                self._status_changed()

    async def _read_message(self):
        while True:
            fragment = await self._ws.read_message()
            if fragment is None:
                return None
            self.bytes_received += len(fragment) if isinstance(fragment, (bytes, str)) else 0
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

    def _status_changed(self) -> None:
        v = self.status_values
        if v.get("revision") is None:
            return
        self.status = (int(v["revision"]), bool(v.get("busy")))
        self.status_at = time.perf_counter()
        self.status_log.append((self.status_at, *self.status))
        complete = v.get("complete")
        if complete is not None and (not self.complete_log or self.complete_log[-1][1] != complete):
            self.complete_log.append((self.status_at, int(complete)))

    def _note_status_div(self, text: str) -> None:
        self.status_values = parse_status_text(text)
        self._status_changed()
        ack = self.status_values.get("ack", 0)
        if self.ack_paints and isinstance(ack, int) and ack > self._ack_asked:
            self._ack_asked = ack
            self._schedule_ack(ack, tags=True)

    def _note_status(self, events: list[dict]) -> None:
        if self.status_div_id is not None:
            for event in events:
                model = event.get("model")
                if (isinstance(model, dict) and model.get("id") == self.status_div_id and event.get("attr") == "text"
                        and event.get("kind") == "ModelChanged" and isinstance(event.get("new"), str)):
                    self._note_status_div(event["new"])
            return
        changed = False
        for event in events:
            model = event.get("model")
            if (self.status_data_id is not None and isinstance(model, dict) and model.get("id") == self.status_data_id
                    and event.get("kind") == "ModelChanged"):
                self.status_values[event.get("attr")] = event.get("new")
                changed = True
                if event.get("attr") == "seq" and self.ack_paints:
                    self._schedule_ack(event.get("new"))
        if changed:
            self._status_changed()
        for event in events:
            new = event.get("new")
            if event.get("kind") == "ModelChanged" and isinstance(new, str) and "app-status" in new:
                match = STATUS_RE.search(new)
                if match:
                    self.status = (int(match.group(1)), match.group(2) == "true")
                    self.status_at = time.perf_counter()
                    self.status_log.append((self.status_at, *self.status))

    def _schedule_ack(self, seq, tags: bool = False) -> None:
        """What the page does two animation frames after it applied a message (~33 ms at 60 Hz)."""
        async def ack():
            await asyncio.sleep(2 / 60)
            with contextlib.suppress(LoadError, asyncio.TimeoutError, OSError):
                if tags:  # today's status Div
                    await self._send("PATCH-DOC", {"events": [{"kind": "ModelChanged", "model": {"id": self.status_div_id},
                                                               "attr": "tags", "new": [seq]}]})
                else:  # the status component of the dashboard before it (a JSComponent's data_event)
                    await self.send_event("data_event", self.status_model_id, {"painted": seq}, wait=False)
                self.acks_sent += 1

        asyncio.get_running_loop().create_task(ack())

    async def send_event(self, name: str, model_id: str, data: dict | None = None, *, wait: bool = True,
                         timeout: float | None = None):
        """A Bokeh model event, as BokehJS sends it (e.g. a component's ``data_event``)."""
        entries = [["model", {"id": model_id}]]
        if data is not None:
            entries.append(["data", data])
        content = {"events": [{"kind": "MessageSent", "msg_type": "bokeh_event",
                               "msg_data": {"type": "event", "name": name, "values": {"type": "map", "entries": entries}}}]}
        if wait:
            return await self.request("PATCH-DOC", content, timeout)
        await self._send("PATCH-DOC", content)
        return None

    async def _send(self, msgtype: str, content: dict) -> None:
        if self._ws is None or self.closed.is_set():
            raise LoadError("session is closed")
        try:
            async with self._write_lock:
                await self._ws.write_message(json.dumps({"msgid": uuid.uuid4().hex, "msgtype": msgtype}))
                await self._ws.write_message("{}")
                await self._ws.write_message(json.dumps(content))
        except WebSocketClosedError:
            raise LoadError(f"{msgtype}: the server closed the connection") from None

    async def request(self, msgtype: str, content: dict, timeout: float | None = None):
        future = asyncio.get_running_loop().create_future()
        msgid = uuid.uuid4().hex
        self._replies[msgid] = future
        if self._ws is None or self.closed.is_set():
            raise LoadError("session is closed")
        try:
            async with self._write_lock:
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
                                + (" (connection closed)" if self.closed.is_set() else "")
                                + (f" (status {self.status_values})" if self.status_values else ""))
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


async def interference(url: str, heavy, probe_selector: dict, *, probe_period: float = 0.2,
                       tail: float = 0.5, **session_kwargs) -> tuple[float, list[float]]:
    """Run ``heavy(session)`` in one session while another moves a slider every
    ``probe_period`` s. Returns (seconds the heavy action took, the probe's latencies [s]).

    The probe's latency includes any time its message waited for the server's event loop, so
    a callback that blocks the loop shows up as a latency about as long as the block.
    """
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
