"""The load run behind ``benchmarks/load.py``: N sessions, each changing a slider R times a second.

Each session is a :class:`stm_vis_testkit.bokeh_client.Session`. A change sets a slider's
``value`` and ``value_throttled`` together (what a browser sends when a drag ends), alternating
between two values or, with ``fresh``, a new value each time (so that the server's result caches
cannot answer). With ``drag`` = N ≥ 2 a session drags instead: N − 1 changes of ``value`` alone
(the steps of a drag, which the dashboard computes on its coarser drag grids) and then one with
``value_throttled`` (the release); the complete latency is then measured for the releases only
(a step of a drag is drawn in full only after its release). Changes follow the session's clock as a drag does: the next change waits for the
last one's first result, not for its slower views, which the server computes for the newest design
only. :class:`LoadResult` holds the first-result latencies, the complete latencies read from the
dashboard's status log, the achieved rate, errors and the server's memory before, during and after
the sessions; :func:`check_goals` compares it with the goals. The command line and the full
description are in ``benchmarks/load.py``.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import statistics
import time
from collections.abc import Callable
from typing import Any

from tornado.httpclient import HTTPClientError

from stm_vis_testkit.bokeh_client import (
    LoadError,
    Session,
    slider_value_at,
    slider_values,
)
from stm_vis_testkit.server import rss_bytes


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
    #: seconds until the status was not busy at this revision or later (stricter: also waits for
    #: every newer change a session made meanwhile); only where ``complete_s`` uses the status'
    #: per-view revisions
    idle_s: list[float] = dataclasses.field(default_factory=list)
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
            "idle_p50_s": round(self.percentile(50, self.idle_s), 4) if self.idle_s else None,
            "idle_p95_s": round(self.percentile(95, self.idle_s), 4) if self.idle_s else None,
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
    """Seconds from ``sent_at`` until the status first showed no view busy at ``revision`` or
    later (a later change drawn in full also shows this one); None if it never did."""
    for t, rev, busy in status_log:
        if t >= sent_at and rev >= revision and not busy:
            return t - sent_at
    return None


def every_view_latency(complete_log: list[tuple[float, int]], sent_at: float, revision: int) -> float | None:
    """Seconds from ``sent_at`` until every view showed ``revision`` or a later one (the status'
    ``complete`` revision, app/README_TESTING.md); None if it never did."""
    for t, complete in complete_log:
        if t >= sent_at and complete >= revision:
            return t - sent_at
    return None


def fresh_value(model: dict, tick: int, offset: float) -> float:
    """The ``tick``-th value of a walk through the middle 40 % of a slider's range that does not
    repeat for hundreds of steps (golden-ratio steps, rounded to the slider's step): a
    design the server has not computed yet, so its caches do not answer."""
    frac = (offset + tick * 0.6180339887498949) % 1.0
    return slider_value_at(model, 0.3 + 0.4 * frac)


async def _drive(session: Session, selector: dict, rate: float, duration: float,
                 result: LoadResult, timeout: float, fresh: bool = False, offset: float = 0.0,
                 drag: int = 0) -> None:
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
        release = drag < 2 or (tick + 1) % drag == 0 or time.perf_counter() - start + interval >= duration
        t_sent = time.perf_counter()
        try:
            change = {"value": value, "value_throttled": value} if release else {"value": value}
            latency = await session.change(slider["id"], change, timeout=timeout, complete=False)
        except (LoadError, asyncio.TimeoutError, OSError) as error:
            result.errors.append(f"update: {error!r}")
            if session.closed.is_set():
                result.errors.extend(session.errors)  # why it closed
                return
        else:
            result.latencies_s.append(latency)
            if release:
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
            idle = complete_latency(session.status_log, t_sent, revision)
            done = every_view_latency(session.complete_log, t_sent, revision) if session.complete_log else idle
            if done is None:
                result.errors.append(f"update: revision {revision} was never drawn in full")
            else:
                result.complete_s.append(done)
            if session.complete_log and idle is not None:
                result.idle_s.append(idle)
    result.errors.extend(session.errors)


async def run_load(page_url: str, *, sessions: int = 20, rate: float = 2.0, duration: float = 60.0,
                   selector: dict | None = None, pids: list[int] = (), settle: float = 5.0,
                   warmup: bool = True, update_timeout: float = 10.0, open_concurrency: int = 2,
                   log: Callable[[str], None] = lambda s: None, rounds: int = 1,
                   fresh: bool = False, drag: int = 0, **session_kwargs: Any) -> LoadResult:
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
                                      fresh=fresh, offset=(i + round_ * len(opened)) / (len(opened) * rounds),
                                      drag=drag)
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


async def _settle(seconds: float, measure: Callable[[], int | None], steady_s: float = 5.0,
                  max_s: float = 60.0) -> None:
    """Wait ``seconds``, then until RSS has stayed within 1 % for ``steady_s`` (at most ``max_s``
    more). The server discards closed sessions on its unused-session check and then spends
    seconds destroying their documents with its event loop busy, so RSS can sit still at the
    loaded level before it falls: one quiet half second (the earlier rule) read a server that
    had not freed anything yet (20 sessions: +95 % "after close" where 5 s later it was +9 %)."""
    await asyncio.sleep(seconds)
    last = measure()
    if last is None:
        return
    steady_since = time.monotonic()
    deadline = steady_since + max_s
    while time.monotonic() < deadline:
        await asyncio.sleep(0.5)
        now = measure()
        if abs(now - last) > 0.01 * last:
            last, steady_since = now, time.monotonic()
        elif time.monotonic() - steady_since >= steady_s:
            return


# --------------------------------------------------------------------------- command line


def check_goals(result: LoadResult, max_p95: float, max_rss_growth: float,
                min_rate_fraction: float = 0.95, max_complete_p95: float | None = None) -> list[str]:
    failed = []
    if max_complete_p95 is not None and (not result.complete_s or result.percentile(95, result.complete_s) > max_complete_p95):
        failed.append(f"every view redrawn p95 {result.percentile(95, result.complete_s):.3f} s > {max_complete_p95} s")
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
