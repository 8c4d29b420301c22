"""One `panel serve` worker of the shared lab server, with admission control.

deploy/serve.sh runs ``python deploy/worker.py serve app --...``: Panel's own ``panel serve``
command line (every option works as documented by Panel and Bokeh), started through a subclass
of Panel's ``serve`` subcommand that adds what a server shared by a lab needs and Panel does not
have (deploy/README.md, "Threat model"):

* **Admission control.** A worker runs every session on one event loop, and building a page
  (running the app's code for a new session) holds that loop for a second or more. A flood of
  page requests therefore froze every other user of the worker for as long as it lasted. Here
  every request that would build a session (the page, Bokeh's ``autoload.js``, and a websocket
  whose session is gone, e.g. after a restart) passes one :class:`AdmissionGate` per process:

  - at most ``STM_VIS_MAX_SESSIONS`` live sessions;
  - page builds run one at a time, at most ``STM_VIS_MAX_PAGE_BUILDS`` waiting or building, and
    they may take at most ``STM_VIS_PAGE_BUILD_SHARE`` of the event loop's time;
  - a page request waits ``STM_VIS_PAGE_BUILD_DELAY_MS`` before its build starts, so that a burst
    is seen whole before any of it is built; when more page requests arrive than may wait, the
    worker builds none of those waiting and answers every page request "busy" for
    ``STM_VIS_BUSY_RETRY_S`` (a flood costs it a few milliseconds per request, never a build);
  - what is refused gets a small HTTP 503 page with ``Retry-After`` that retries by itself.

  Websockets whose session must be re-created (reconnects after a restart) queue instead of
  tripping the "busy" state: their browsers retry in lockstep, and a refusal of all would refuse
  all of them again at the next attempt.
* **Session ids chosen by the server only.** ``?bokeh-session-id=``, ``?bokeh-token=`` and the
  ``Bokeh-Session-Id`` header are refused on the page (with signed ids, a valid id learnt from
  another user would still let its holder join that user's session); websockets with a token
  that is not signed by this server's secret are refused before the handshake.
* **Nothing sensitive in the session token.** The token in the page carries the request headers
  and cookies that Bokeh is told to include: here only the allowlists ``STM_VIS_SESSION_HEADERS``
  and ``STM_VIS_SESSION_COOKIES`` (empty by default: the app reads none), never
  ``Authorization``, ``Cookie`` or Panel's login cookies.
* **Idle and slow connections end.** An HTTP connection that has not sent its whole request
  head within ``STM_VIS_IDLE_TIMEOUT_S`` (a slowloris client), stalls its body that long, or sits
  idle that long between requests is closed (Tornado keeps them an hour by default: its
  ``idle_connection_timeout`` is also its deadline for the request head). Websockets are pinged
  every ``STM_VIS_WS_PING_S`` and closed when a pong does not come back within that time, and a
  websocket whose client does not read what the server sends (a slow reader: Tornado's write
  buffer has no limit, and Bokeh holds the session's document lock until a message is written)
  is closed when one message has not gone out within ``STM_VIS_WS_SEND_TIMEOUT_S``, or when
  more than ``STM_VIS_WS_WRITE_BUFFER_BYTES`` wait to be sent to it (Panel writes many updates
  straight to Tornado, past the handler and its timeout: only a bound there sees them).
* **A cheap liveness endpoint.** ``/liveness`` answers from the event loop and nothing else;
  Panel's ``/liveness?endpoint=/app`` built a whole page per request and is refused.
* **No ``*`` origin**, from the command line or ``BOKEH_ALLOW_WS_ORIGIN``.

Every limit is read once, at start-up, from the environment by :func:`read_limits`; a malformed
or out-of-range value stops the worker with a message naming it (a typo must not silently remove
a protection). deploy/README.md lists them with their defaults.

The handlers are Panel's own (``panel.io.server.DocHandler``, ``WSHandler``,
``AutoloadJsHandler``) with one check added in front; they are put in Bokeh's per-application
route table (``bokeh.server.urls.per_app_patterns``) before the server is built, which is how
Panel itself replaces Bokeh's handlers. tests/deploy/test_admission.py checks that table's layout
so that a Panel or Bokeh upgrade that changes it fails there first.
"""

from __future__ import annotations

import argparse
import asyncio
import collections
import dataclasses
import html
import json
import logging
import math
import os
import random
import sys
import time
from collections.abc import Callable, Mapping

log = logging.getLogger("stm_vis.worker")

#: Request headers and cookies that must never be copied into a session token (the token sits in
#: the page's HTML, where any script of the page can read it, and in logs of whoever saves it).
FORBIDDEN_TOKEN_HEADERS = frozenset({"authorization", "proxy-authorization", "cookie"})
#: Panel's login cookies (basic auth and OAuth): each is a credential.
FORBIDDEN_TOKEN_COOKIES = frozenset({"user", "id_token", "access_token", "refresh_token", "oauth_expiry"})


class SettingError(ValueError):
    """A worker setting from the environment is malformed or out of range."""


# --------------------------------------------------------------------------- settings


@dataclasses.dataclass(frozen=True)
class Limits:
    """The worker's own limits (deploy/README.md, "Limits"); see :func:`read_limits`."""

    #: Live sessions per worker (open tabs, plus closed ones not yet discarded).
    max_sessions: int = 40
    #: Page builds waiting or in progress per worker; more at once trips the "busy" state.
    max_page_builds: int = 8
    #: Largest share of the event loop's time that page builds may take (0 < share <= 1).
    page_build_share: float = 0.5
    #: How long a page request waits before its build starts, so that a burst is seen whole [s].
    page_build_delay_s: float = 0.15
    #: After more page requests than ``max_page_builds`` arrived at once: how long every page
    #: request is answered "busy", and the Retry-After it is told [s].
    busy_retry_s: float = 5.0
    #: HTTP connections idle this long, or this slow to send their request head or body, are
    #: closed [s] (what a browser sends in one go; nginx's client_header_timeout is the same).
    idle_timeout_s: float = 10.0
    #: Websocket ping interval; a connection whose pong is this late is closed [s].
    ws_ping_s: float = 20.0
    #: A websocket message not written out within this long (the client reads nothing) closes
    #: the connection [s]; nginx's send_timeout is the same.
    ws_send_timeout_s: float = 30.0
    #: What one websocket may have waiting to be sent (written by the server, not yet taken by
    #: the kernel for its client) [bytes]; beyond, the connection is dropped. The dashboard's
    #: first page and its first views come to ~0.5 MB in all (largest message 0.25 MB,
    #: measured); the surface and the map at the grid limit are 200 000 16-bit codes, 0.4 MB each.
    ws_write_buffer_bytes: int = 8 * 2**20
    #: Websocket frames a connection may send per second on average (a Bokeh message is three
    #: or more), and in one burst; beyond, the connection is closed.
    ws_frames_per_s: float = 200.0
    ws_frame_burst: int = 2000
    #: Request headers / cookies copied into the session token (what the app reads).
    session_headers: tuple[str, ...] = ()
    session_cookies: tuple[str, ...] = ()


_BOUNDS: dict[str, tuple[str, float, float]] = {
    # field: (environment variable, lowest, highest)
    "max_sessions": ("STM_VIS_MAX_SESSIONS", 1, 10_000),
    "max_page_builds": ("STM_VIS_MAX_PAGE_BUILDS", 1, 1_000),
    "page_build_share": ("STM_VIS_PAGE_BUILD_SHARE", 0.01, 1.0),
    "page_build_delay_s": ("STM_VIS_PAGE_BUILD_DELAY_MS", 0, 5_000),
    "busy_retry_s": ("STM_VIS_BUSY_RETRY_S", 1, 3_600),
    "idle_timeout_s": ("STM_VIS_IDLE_TIMEOUT_S", 1, 3_600),
    "ws_ping_s": ("STM_VIS_WS_PING_S", 1, 600),
    "ws_send_timeout_s": ("STM_VIS_WS_SEND_TIMEOUT_S", 1, 600),
    "ws_write_buffer_bytes": ("STM_VIS_WS_WRITE_BUFFER_BYTES", 2**20, 2**30),
    "ws_frames_per_s": ("STM_VIS_WS_FRAMES_PER_S", 1, 100_000),
    "ws_frame_burst": ("STM_VIS_WS_FRAME_BURST", 10, 1_000_000),
}
_MILLISECONDS = {"page_build_delay_s"}


def _name_list(raw: str) -> tuple[str, ...]:
    return tuple(part for part in (p.strip() for p in raw.replace(",", " ").split()) if part)


def check_token_allowlists(headers: tuple[str, ...] | list[str] | None,
                           cookies: tuple[str, ...] | list[str] | None) -> None:
    """Refuse allowlists that would put a credential into the session token."""
    bad_headers = sorted(h for h in headers or () if h.lower() in FORBIDDEN_TOKEN_HEADERS)
    if bad_headers:
        raise SettingError(f"session token headers {bad_headers}: these carry credentials and must "
                           "stay out of the token in the page; the app reads none of them")
    bad_cookies = sorted(c for c in cookies or () if c in FORBIDDEN_TOKEN_COOKIES)
    if bad_cookies:
        raise SettingError(f"session token cookies {bad_cookies}: Panel's login cookies are "
                           "credentials and must stay out of the token in the page")


def read_limits(environ: Mapping[str, str] = os.environ) -> Limits:
    """The worker's limits from ``STM_VIS_*`` variables (defaults in :class:`Limits`)."""
    values: dict[str, object] = {}
    defaults = Limits()
    for field, (name, lo, hi) in _BOUNDS.items():
        raw = environ.get(name, "").strip()
        if not raw:
            continue
        kind = type(getattr(defaults, field))
        try:
            value = int(raw) if kind is int else float(raw)
        except ValueError:
            raise SettingError(f"{name}={raw[:40]!r} is not a{'n integer' if kind is int else ' number'}") from None
        if not (lo <= value <= hi) or (isinstance(value, float) and not math.isfinite(value)):
            raise SettingError(f"{name}={raw[:40]} is outside {lo:g}..{hi:g}")
        values[field] = value / 1000 if field in _MILLISECONDS else value
    values["session_headers"] = _name_list(environ.get("STM_VIS_SESSION_HEADERS", ""))
    values["session_cookies"] = _name_list(environ.get("STM_VIS_SESSION_COOKIES", ""))
    check_token_allowlists(values["session_headers"], values["session_cookies"])
    return dataclasses.replace(defaults, **values)


# --------------------------------------------------------------------------- admission


class Busy(Exception):
    """A request the worker will not build a session for now; ``retry_after`` in seconds."""

    def __init__(self, reason: str, retry_after: float):
        super().__init__(reason)
        self.reason = reason
        self.retry_after = max(1, math.ceil(retry_after))


class _Ticket:
    """One admitted build: waits for its turn, then holds the build slot until released."""

    __slots__ = ("gate", "turn", "earliest", "breaks_on_trip", "started", "released")

    def __init__(self, gate: AdmissionGate, earliest: float, breaks_on_trip: bool):
        self.gate = gate
        self.turn: asyncio.Future = asyncio.get_running_loop().create_future()
        self.earliest = earliest
        self.breaks_on_trip = breaks_on_trip
        self.started: float | None = None
        self.released = False

    def release(self) -> None:
        if not self.released:
            self.released = True
            self.gate._finished(self)


class AdmissionGate:
    """Admission of the requests that build a session, for one worker process (one event loop).

    Builds run one at a time in arrival order. ``page`` admissions trip the "busy" state when
    the queue is full; ``reconnect`` admissions (a websocket whose session must be re-created)
    are only refused when the queue is full. Both count towards ``max_sessions``.
    """

    def __init__(self, limits: Limits, clock: Callable[[], float] = time.monotonic):
        self.limits = limits
        self.clock = clock
        self._queue: collections.deque[_Ticket] = collections.deque()
        self._building: _Ticket | None = None
        self._next_build_at = 0.0
        self._busy_until = 0.0
        self._wakeup: asyncio.TimerHandle | None = None
        #: refusals by reason since start, and builds done (for the log and the tests)
        self.refused: collections.Counter[str] = collections.Counter()
        self.builds = 0
        self._last_build_s = 1.0  # until a build has been timed
        self._last_report = 0.0

    @property
    def pending(self) -> int:
        """Builds waiting or in progress."""
        return len(self._queue) + (self._building is not None)

    def busy_for(self) -> float:
        """Seconds until page requests are admitted again (0 when they are)."""
        return max(0.0, self._busy_until - self.clock())

    # -- admission --------------------------------------------------------------------
    async def page(self, live_sessions: int) -> _Ticket:
        """Wait for the turn of a page build; raises :class:`Busy` instead of waiting too long."""
        now = self.clock()
        if now < self._busy_until:
            raise self._refuse("busy", self._busy_until - now)
        self._check_sessions(live_sessions)
        if self.pending >= self.limits.max_page_builds:
            self._trip(now)
            raise self._refuse("burst", self.limits.busy_retry_s)
        return await self._wait(_Ticket(self, now + self.limits.page_build_delay_s, breaks_on_trip=True))

    async def reconnect(self, live_sessions: int) -> _Ticket:
        """Wait for the turn of a session re-created for a websocket (no burst detection)."""
        self._check_sessions(live_sessions)
        if self.pending >= self.limits.max_page_builds:
            raise self._refuse("queue", self._expected_wait())
        return await self._wait(_Ticket(self, self.clock(), breaks_on_trip=False))

    def _check_sessions(self, live_sessions: int) -> None:
        if live_sessions + self.pending >= self.limits.max_sessions:
            # A closed tab's session is discarded within --unused-session-lifetime; a minute is
            # the order of magnitude (deploy/serve.sh's default lifetime is 60 s).
            raise self._refuse("sessions", max(self.limits.busy_retry_s, 30.0))

    async def _wait(self, ticket: _Ticket) -> _Ticket:
        self._queue.append(ticket)
        self._dispatch()
        try:
            await ticket.turn
        except BaseException:
            if ticket in self._queue:
                self._queue.remove(ticket)
            if self._building is ticket:
                ticket.release()
            self._dispatch()
            raise
        return ticket

    def _trip(self, now: float) -> None:
        """More page requests than may wait: build none of those waiting, refuse all for a while."""
        self._busy_until = now + self.limits.busy_retry_s
        waiting = self.pending
        kept: collections.deque[_Ticket] = collections.deque()
        for ticket in self._queue:
            if ticket.breaks_on_trip:
                self.refused["burst"] += 1
                ticket.turn.set_exception(Busy("burst", self.limits.busy_retry_s))
            else:
                kept.append(ticket)
        self._queue = kept
        log.warning("page requests arrive faster than this worker builds pages: answering "
                    "'busy' for %.0f s (builds waiting or running: %d of %d)",
                    self.limits.busy_retry_s, waiting, self.limits.max_page_builds)

    def _refuse(self, reason: str, retry_after: float) -> Busy:
        self.refused[reason] += 1
        now = self.clock()
        if now - self._last_report >= 10:  # one line per 10 s however many are refused
            self._last_report = now
            log.warning("refusing session builds: %s (so far: %s)", reason, dict(self.refused))
        return Busy(reason, retry_after)

    def _expected_wait(self) -> float:
        """Seconds until the queue has room again, from the last build's duration."""
        return max(1.0, self.pending * self._last_build_s / self.limits.page_build_share)

    # -- the build slot ---------------------------------------------------------------
    def _dispatch(self) -> None:
        if self._wakeup is not None:
            self._wakeup.cancel()
            self._wakeup = None
        while self._queue and self._queue[0].turn.done():  # cancelled waiters
            self._queue.popleft()
        if self._building is not None or not self._queue:
            return
        head = self._queue[0]
        start_at = max(head.earliest, self._next_build_at)
        now = self.clock()
        if now < start_at:
            self._wakeup = asyncio.get_running_loop().call_later(start_at - now, self._dispatch)
            return
        self._queue.popleft()
        self._building = head
        head.started = now
        head.turn.set_result(head)

    def _finished(self, ticket: _Ticket) -> None:
        if self._building is ticket:
            self._building = None
            now = self.clock()
            took = now - (ticket.started or now)
            self.builds += 1
            self._last_build_s = took
            # Builds take at most `share` of the loop: after a build of d s, wait d(1/share - 1).
            self._next_build_at = now + took * (1 / self.limits.page_build_share - 1)
        self._dispatch()


# --------------------------------------------------------------------------- HTTP answers


BUSY_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta http-equiv="refresh" content="{retry}">
<title>stm-vis: server busy</title></head>
<body style="font-family: system-ui, sans-serif; margin: 3em; color: #1f3b73">
<h1 style="font-size: 1.3em">The server is busy</h1>
<p>{why} This page tries again in {retry} seconds.</p>
</body></html>
"""

_WHY = {
    "sessions": "It has as many open sessions as it may hold.",
    "busy": "Many pages were asked for at once.",
    "burst": "Many pages were asked for at once.",
    "queue": "Many sessions are being restored at once.",
}


def busy_response(handler, busy: Busy, *, html_page: bool = True) -> None:
    """Answer ``handler``'s request with 503 and a Retry-After, without building anything.

    The page retries by itself after the Retry-After plus up to as long again at random, so
    that a crowd refused together does not come back together.
    """
    retry = busy.retry_after + random.randint(0, busy.retry_after)
    handler.clear()
    handler.set_status(503)
    handler.set_header("Retry-After", str(busy.retry_after))
    handler.set_header("Cache-Control", "no-store")
    if html_page:
        handler.set_header("Content-Type", "text/html; charset=utf-8")
        handler.finish(BUSY_PAGE.format(retry=retry, why=html.escape(_WHY.get(busy.reason, ""))))
    else:
        handler.set_header("Content-Type", "text/plain; charset=utf-8")
        handler.finish("server busy, retry later\n")


#: Ways a client could name the session it wants instead of letting the server choose one.
CHOSEN_ID_ARGUMENTS = ("bokeh-session-id", "bokeh-token")
CHOSEN_ID_HEADER = "Bokeh-Session-Id"


def chose_session_id(request) -> bool:
    return (any(name in request.arguments for name in CHOSEN_ID_ARGUMENTS)
            or CHOSEN_ID_HEADER in request.headers)


def token_from_subprotocols(header: str | None) -> str | None:
    """Bokeh's token from ``Sec-WebSocket-Protocol: bokeh, <token>`` (None if absent)."""
    parts = [p.strip() for p in (header or "").split(",")]
    return parts[1] if len(parts) == 2 and parts[0] == "bokeh" and parts[1] else None


# --------------------------------------------------------------------------- handlers


def build_handlers(gate: AdmissionGate) -> dict[str, type]:
    """Panel's page, autoload and websocket handlers with admission control in front, and a
    liveness handler; keyed by their route in Bokeh's per-application table."""
    import tornado.escape
    from bokeh.util.token import check_token_signature, get_session_id, get_token_payload
    from panel.io.server import AutoloadJsHandler, DocHandler, WSHandler
    from tornado.web import HTTPError, RequestHandler, authenticated
    from tornado.websocket import WebSocketClosedError, WebSocketProtocol13

    send_timeout = gate.limits.ws_send_timeout_s
    write_bound = gate.limits.ws_write_buffer_bytes
    frame_rate, frame_burst = gate.limits.ws_frames_per_s, gate.limits.ws_frame_burst

    def live_sessions(handler) -> int:
        return len(list(handler.application_context.sessions))

    class _GatedBuild:
        """The check in front of a handler whose ``get`` builds a new session."""

        async def _gated_get(self, parent_get, *args, **kwargs):
            if chose_session_id(self.request):
                raise HTTPError(403, reason="Session ids are chosen by the server")
            try:
                ticket = await gate.page(live_sessions(self))
            except Busy as busy:
                busy_response(self, busy, html_page=isinstance(self, DocHandler))
                return
            try:
                await parent_get(*args, **kwargs)
            finally:
                ticket.release()

    class GatedDocHandler(_GatedBuild, DocHandler):
        @authenticated
        async def get(self, *args, **kwargs):
            await self._gated_get(super().get, *args, **kwargs)

    class GatedAutoloadJsHandler(_GatedBuild, AutoloadJsHandler):
        @authenticated
        async def get(self, *args, **kwargs):
            await self._gated_get(super().get, *args, **kwargs)

    class BoundedWrites(WebSocketProtocol13):
        """Tornado's websocket protocol with a bound on what waits to be sent to the client.

        Every message to the browser passes here: Bokeh's (through the handler's
        ``write_message`` below, with its send timeout) and Panel's, which calls Tornado's
        ``WebSocketHandler.write_message`` itself so that a callback's updates go out at once
        (holoviz/panel#1148, PR #1170): past the handler, its write lock and its timeout, and
        without holding the session's lock, so a server-side push (a periodic callback, a
        progress line) keeps writing to a client that reads nothing. Tornado buffers what the
        kernel does not take without limit (its IOStream's ``max_write_buffer_size``,
        tornadoweb/tornado PR #1000, is never set for a websocket). A message's bytes count from
        its write until its future resolves (Tornado resolves it once the kernel took the last
        byte); past ``STM_VIS_WS_WRITE_BUFFER_BYTES`` the connection is dropped.
        tests/deploy/test_tornado_canary.py fails when Tornado changes what this subclass relies on.
        """

        waiting = 0

        def write_message(self, message, binary=False):
            if isinstance(message, dict):
                message = tornado.escape.json_encode(message)
            data = tornado.escape.utf8(message)  # what Tornado sends (it does the same)
            if self.waiting + len(data) > write_bound:
                self.handler._drop_client(f"has not taken {self.waiting / 2**20:.1f} MiB sent to it")
                raise WebSocketClosedError()
            future = super().write_message(data, binary)
            size = len(data)
            self.waiting += size
            future.add_done_callback(lambda _f: self._taken(size))
            return future

        def _taken(self, n: int) -> None:
            self.waiting -= n

    class GatedWSHandler(WSHandler):
        _ticket: _Ticket | None = None
        _frames_left: float = float(frame_burst)
        _frames_at: float = 0.0
        _pulls = 0

        async def prepare(self):
            await super().prepare()  # Panel: 403 for an unauthenticated upgrade
            if self._finished:
                return
            app = self.application
            token = token_from_subprotocols(self.request.headers.get("Sec-WebSocket-Protocol"))
            if token is None or not check_token_signature(token, secret_key=app.secret_key,
                                                          signed=app.sign_sessions):
                log.info("websocket refused: missing or unsigned session token")
                raise HTTPError(403, reason="Invalid session token")
            expiry = get_token_payload(token).get("session_expiry")
            if not isinstance(expiry, (int, float)) or time.time() >= expiry:
                raise HTTPError(403, reason="Expired session token")
            session_id = get_session_id(token)
            if any(s.id == session_id for s in self.application_context.sessions):
                return  # the session exists: nothing to build
            try:
                self._ticket = await gate.reconnect(live_sessions(self))
            except Busy as busy:
                busy_response(self, busy, html_page=False)
                return
            # The ticket is released once _async_open has built the session, or when the
            # connection ends first; a handshake that never completes must not hold the slot.
            asyncio.get_running_loop().call_later(60, self._release_ticket)

        def _release_ticket(self) -> None:
            if self._ticket is not None:
                self._ticket.release()

        async def _async_open(self, token: str) -> None:
            try:
                await super()._async_open(token)
            finally:
                self._release_ticket()

        def on_connection_close(self) -> None:
            self._release_ticket()
            super().on_connection_close()

        def get_websocket_protocol(self):
            protocol = super().get_websocket_protocol()
            if type(protocol) is WebSocketProtocol13:
                return BoundedWrites(self, False, protocol.params)
            return protocol  # None: a websocket version Tornado refuses

        async def on_message(self, fragment):
            """Bokeh's, behind two checks: at most ``STM_VIS_WS_FRAMES_PER_S`` frames a second
            (burst ``STM_VIS_WS_FRAME_BURST``), and the whole document (PULL-DOC-REQ: a few
            bytes that make the worker serialise every model of the session) once per
            connection, which is what BokehJS asks. Either broken closes the connection, and
            nothing more from a connection being closed is handled."""
            if self._closing_for:
                return None
            now = time.monotonic()
            self._frames_left = min(frame_burst, self._frames_left + (now - self._frames_at) * frame_rate)
            self._frames_at = now
            if self._frames_left < 1:
                return self._refuse_client("sends too many messages")
            self._frames_left -= 1
            if isinstance(fragment, str) and len(fragment) < 512 and "PULL-DOC-REQ" in fragment:
                try:
                    header = json.loads(fragment)
                except ValueError:
                    header = None
                if isinstance(header, dict) and header.get("msgtype") == "PULL-DOC-REQ":
                    self._pulls += 1
                    if self._pulls > 1:
                        return self._refuse_client("asked for the whole document again")
            return await super().on_message(fragment)

        def _refuse_client(self, why: str) -> None:
            if not self._closing_for:
                self._closing_for = why
                log.warning("websocket closed: its client %s", why)
                self.close(1008, f"the client {why}")

        def _drop_client(self, why: str) -> None:
            """Close at once, without the closing handshake, a connection whose client reads
            nothing: it would not read the close frame either (Tornado would wait 5 s for its
            answer, handling whatever the client still sends)."""
            if not self._closing_for:
                self._closing_for = why
                log.warning("websocket closed: its client %s", why)
            stream = getattr(self.ws_connection, "stream", None)
            if stream is not None:
                stream.close()

        _closing_for = ""

        async def write_message(self, message, binary=False, locked=True):
            """Bokeh's write, closing a connection whose client has not taken one message within
            ``STM_VIS_WS_SEND_TIMEOUT_S``: Tornado buffers what the client does not read without
            limit, and Bokeh awaits each write holding the session's document lock."""
            write = asyncio.ensure_future(super().write_message(message, binary, locked))
            loop = asyncio.get_running_loop()
            waited = 0.0
            # Counted in slices of 1 s, each worth at most 1 s however late it ends: while the
            # loop itself is held (a page build, a burst of downloads), a client that cannot be
            # written to is not the one at fault, and its connection must not be closed for it.
            while not write.done():
                began = loop.time()
                await asyncio.wait({write}, timeout=1.0)
                if write.done():
                    break
                waited += min(loop.time() - began, 1.0)
                if waited >= send_timeout:
                    # The pending write fails when the stream closes; nobody awaits it any more.
                    write.add_done_callback(lambda f: f.cancelled() or f.exception())
                    self._drop_client(f"read nothing for {send_timeout:.0f} s")
                    raise WebSocketClosedError()
            return write.result()

    class LivenessHandler(RequestHandler):
        """``GET /liveness``: 200 from the event loop. ``?endpoint=`` (Panel builds a page for it)
        is refused: a page request is the check that a page builds."""

        def get(self):
            self.set_header("Content-Type", "application/json")
            self.set_header("Cache-Control", "no-store")
            if self.request.arguments:
                raise HTTPError(400, reason="liveness takes no arguments")
            self.finish({self.request.path: True})

    return {"/?": GatedDocHandler, "/autoload.js": GatedAutoloadJsHandler, "/ws": GatedWSHandler,
            "liveness": LivenessHandler}


def install_handlers(handlers: dict[str, type]) -> None:
    """Put the gated handlers into Bokeh's per-application route table (read by every
    ``BokehTornado`` built afterwards), in place of Panel's; Panel replaces Bokeh's the same way."""
    from bokeh.server.urls import per_app_patterns

    routes = {route: i for i, (route, *_rest) in enumerate(per_app_patterns)}
    missing = {"/?", "/autoload.js", "/ws"} - set(routes)
    if missing:
        raise RuntimeError(f"Bokeh's per-application routes changed (no {sorted(missing)}): "
                           "deploy/worker.py must be updated for this Panel/Bokeh version")
    for route in ("/?", "/autoload.js", "/ws"):
        i = routes[route]
        per_app_patterns[i] = (route, handlers[route], *per_app_patterns[i][2:])


# --------------------------------------------------------------------------- the command


def refuse_wildcard_origins(origins: list[str] | None, environ: Mapping[str, str]) -> None:
    sources = {"--allow-websocket-origin": origins or [],
               "BOKEH_ALLOW_WS_ORIGIN": (environ.get("BOKEH_ALLOW_WS_ORIGIN") or "").split(",")}
    for source, values in sources.items():
        if any("*" in value for value in values):
            raise SettingError(f"{source} contains '*': list the hosts the browser shows instead")


def make_serve_command():
    """Panel's ``serve`` subcommand with this worker's limits and handlers."""
    from panel.command.serve import Serve

    class WorkerServe(Serve):
        name = "serve"
        limits: Limits

        def invoke(self, args: argparse.Namespace):
            if args.liveness:
                raise SettingError("--liveness would replace the worker's own /liveness, whose "
                                   "?endpoint= is refused (it builds a page per request)")
            if args.session_ids != "signed":
                raise SettingError("the worker needs --session-ids signed (a secret in "
                                   "BOKEH_SECRET_KEY, the same for every worker)")
            refuse_wildcard_origins(args.allow_websocket_origin, os.environ)
            check_token_allowlists(args.include_headers, args.include_cookies)
            if args.exclude_headers is not None or args.exclude_cookies is not None:
                raise SettingError("--exclude-headers/--exclude-cookies cannot keep every credential "
                                   "out; the worker uses allowlists (STM_VIS_SESSION_HEADERS, "
                                   "STM_VIS_SESSION_COOKIES)")
            self.limits = read_limits()
            self.gate = AdmissionGate(self.limits)
            self.handlers = build_handlers(self.gate)
            install_handlers(self.handlers)
            return super().invoke(args)

        def customize_kwargs(self, args, server_kwargs):
            kwargs = super().customize_kwargs(args, server_kwargs)
            limits = self.limits
            # Allowlists of what goes into the session token; the command line may add names.
            kwargs["include_headers"] = list(args.include_headers or limits.session_headers)
            kwargs["include_cookies"] = list(args.include_cookies or limits.session_cookies)
            kwargs.setdefault("extra_patterns", []).append((r"/liveness", self.handlers["liveness"]))
            http = dict(kwargs.get("http_server_kwargs") or {})
            http.setdefault("idle_connection_timeout", limits.idle_timeout_s)
            http.setdefault("body_timeout", limits.idle_timeout_s)
            kwargs["http_server_kwargs"] = http
            # Tornado's own websocket ping closes a connection whose pong is late; it replaces
            # Bokeh's keep-alive ping, which only sends.
            kwargs["websocket_ping_interval"] = limits.ws_ping_s
            kwargs["websocket_ping_timeout"] = limits.ws_ping_s
            kwargs["keep_alive_milliseconds"] = 0
            # Bokeh has configured logging by now, and set the level of its own logger only.
            log.setLevel(logging.getLogger("bokeh").level)
            log.info("worker limits: %s", limits)
            return kwargs

    return WorkerServe


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] != "serve":
        print("usage: worker.py serve APP [panel serve options]", file=sys.stderr)
        return 2
    parser = argparse.ArgumentParser(prog="stm-vis worker", description=__doc__.split("\n\n")[0])
    command = make_serve_command()(parser=parser)
    args = parser.parse_args(argv[1:])
    try:
        result = command.invoke(args)
    except SettingError as error:
        print(f"worker.py: {error}", file=sys.stderr)
        return 2
    return 0 if result in (None, True) else 1


if __name__ == "__main__":
    sys.exit(main())
