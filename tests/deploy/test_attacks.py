"""Two attacks on a shared dashboard, reproduced against a real served worker (deploy/serve.sh).

1. A 5 MB string of ``<`` sent over the websocket into a text input. Before, the refusal held
   the value's full repr, which was markdown-escaped and rendered on the event loop: the worker
   froze for 24 s and 40 MB of error text went back to the sender. Now the value is refused by
   its length before it is read (stm_vis_app/coerce.py).
2. Searches outliving their sessions. Before, three sessions that started the largest design
   search (186 000 designs) and left pushed another user's default search from 0.5 s to 20 s;
   later, the searches were cancelled only when Bokeh discarded the closed tab's session, a
   minute after it closed, so two tabs could hold both search slots for that long. Now a
   search is cancelled as its page's websocket closes, and its slot is given back at once.

The machine is shared and loaded, so every timing bound is relative to a baseline taken in the
same run, on the same server, just before the attack.

The worker here accepts websocket messages of 11 MiB (uploads of 8 MiB: serve.sh sets 1.4 ×),
so that the 5 MB string reaches the app; with the default 1 MiB upload limit the socket would
close before the app saw it (tests/deploy/test_hostile.py checks that case).
"""

from __future__ import annotations

import asyncio
import contextlib
import html
import math
import os
import statistics
import time
from pathlib import Path

import pytest

from stm_vis_app.coerce import MAX_TEXT_CHARS
from stm_vis_testkit import liveness
from stm_vis_testkit.bokeh_client import Session, slider_values
from stm_vis_testkit.env import require_dashboard
from stm_vis_testkit.flood import percentile
from stm_vis_testkit.server import start_server

HUGE_CHARS = 5_000_000
MAX_SEARCHES = 2
#: serve.sh's own session lifetimes (check every 10 s, discard 60 s after the websocket went):
#: a closed tab's session lives ~60-70 s, so what the search test shows is the cancellation at
#: the websocket's close, not Bokeh's discard of the session.
ENV = {
    "STM_VIS_MAX_UPLOAD_BYTES": str(8 * 2**20),
    "STM_VIS_MAX_SEARCHES": str(MAX_SEARCHES),
    "STM_VIS_LOG_LEVEL": "info",
}
SESSION_LIFETIME_S = 60  # deploy/serve.sh's STM_VIS_UNUSED_SESSION_LIFETIME_MS default


def run(coro, timeout: float = 180):
    return asyncio.run(asyncio.wait_for(coro, timeout))


@pytest.fixture(scope="module")
def worker(tmp_path_factory):
    server = start_server(require_dashboard(), env=ENV, log_dir=tmp_path_factory.mktemp("attacks"))
    try:
        yield server
    finally:
        server.stop()


def children(pid: int) -> list[int]:
    kids: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(FileNotFoundError, ProcessLookupError):
            kids += [int(k) for k in (task / "children").read_text().split()]
    return kids


def search_processes(pid: int) -> list[int]:
    """The worker's search processes: children of its multiprocessing forkserver (a direct child
    of the worker that stays, as does multiprocessing's resource tracker)."""
    return [g for c in children(pid) for g in children(c)]


def texts(session: Session, since: int) -> list[str]:
    """Every string value the server sent the session after its ``since``-th patch."""
    return [e["new"] for _, events in session.patches[since:] for e in events
            if e.get("kind") == "ModelChanged" and isinstance(e.get("new"), str)]


# --------------------------------------------------------------------------- 1. a huge string


@pytest.mark.slow
@pytest.mark.parametrize("css_class, label, shown_value", [
    ("ctl-compare-n", "n values to compare", "4, 6, 8"),
    ("ctl-trend-c", "C values of the peak trend", None),
])
def test_a_5mb_string_in_a_text_input_is_refused_without_freezing_the_worker(worker, css_class, label, shown_value):
    async def scenario():
        attacker = await Session(worker.page_url).open()
        box = attacker.find("TextInput", css_class=css_class)
        before_value = box["attributes"].get("value")
        if shown_value is not None:
            assert before_value == shown_value
        await asyncio.sleep(2)  # the page's later stages, drawn after it opened
        revision = attacker.status_values.get("revision")
        errors = attacker.status_values.get("errors", 0)
        monitor = await liveness.start(f"{worker.base_url}/liveness", 5.0)
        await asyncio.sleep(2.0)  # the baseline: 2 s of probes before the attack
        since, received = len(attacker.patches), attacker.bytes_received
        attack_at = time.time()
        t0 = time.perf_counter()
        await attacker.request("PATCH-DOC", {"events": [{"kind": "ModelChanged", "model": {"id": box["id"]},
                                                         "attr": "value", "new": "<" * HUGE_CHARS}]}, 60)
        handled_s = time.perf_counter() - t0
        samples = await liveness.samples(monitor)
        baseline = [lat for t, lat in samples if t < attack_at]
        probes = [lat for t, lat in samples if t >= attack_at]
        await asyncio.sleep(1)  # the refusal's patch (the message, the box marked refused)
        reply_bytes = attacker.bytes_received - received
        sent = texts(attacker, since)
        status = dict(attacker.status_values)
        await attacker.close()
        return baseline, probes, handled_s, reply_bytes, sent, status, revision, errors, before_value

    baseline, probes, handled_s, reply_bytes, sent, status, revision, errors, before_value = run(scenario())
    summary = {"baseline_p95_ms": round(percentile(baseline, 95) * 1e3, 1),
               "during_p95_ms": round(percentile(probes, 95) * 1e3, 1),
               "during_max_ms": round(max(probes) * 1e3, 1), "handled_s": round(handled_s, 3),
               "reply_bytes": reply_bytes}
    print(summary)
    # The worker stays live: p95 during the attack within 3x its own baseline plus 100 ms (JSON
    # decoding 5 MB and copying it through Bokeh costs a few tens of ms per copy; the freeze
    # before was 24 s, every probe timed out). The baseline is this run's own, on this loaded machine.
    assert len(probes) >= 20, summary
    assert not any(math.isinf(p) for p in probes), summary
    assert percentile(probes, 95) <= 3 * percentile(baseline, 95) + 0.1, summary
    # The server handled the message (its ACK) in a second, not 24 s (one JSON parse of 5 MB:
    # ~0.1 s here under load).
    assert handled_s < 2.0, summary
    # The sender gets a short refusal: the message (~200 characters of HTML), the box's last good
    # value and the status, a few kB — not 40 MB, and not the 5 MB echoed back.
    assert reply_bytes < 20_000, summary
    messages = [t for t in sent if "msg danger" in t]
    assert messages, f"no refusal shown: {sent}"
    message = messages[-1]
    assert label in message and f"at most {MAX_TEXT_CHARS} characters" in message, message
    assert f"{HUGE_CHARS}" in message and "&lt;&lt;&lt;" not in message, message  # its length, not the text
    # The design is unchanged. The refused box keeps what was typed (marked refused, so that a
    # person can correct it: stm_vis_app/coerce.py), and the server never echoes the value back.
    assert status.get("revision") == revision, (status, revision)
    assert status.get("errors") == errors + 1, (status, errors)
    assert all("<" * 1000 not in s for s in sent), [s[:200] for s in sent[-5:]]
    assert worker.alive()
    # The log got nothing of the value: no line holds even 10 kB of "<".
    assert "<" * 10_000 not in worker.log()


@pytest.mark.slow
def test_a_2mb_value_for_the_preset_select_adds_little_to_the_log(worker):
    """Before: a 2 MB value sent to the preset Select added 4 MB to the server log (the value
    was logged twice). Panel refuses a value that is not one of the options, and its error record
    quotes the value: it went out whole through Panel's own log handler (2 MB) until every
    logger's handler got stm_vis_app.safety's cut to MAX_LOG_CHARS."""
    async def scenario():
        session = await Session(worker.page_url).open()
        select = session.find("CustomSelect", css_class="ctl-preset")  # Panel's Select
        await session.wait_idle(time.perf_counter(), -1, 60)  # the page's later stages have arrived
        await asyncio.sleep(1)
        log_before, received = len(worker.log()), session.bytes_received
        await session.request("PATCH-DOC", {"events": [{"kind": "ModelChanged", "model": {"id": select["id"]},
                                                        "attr": "value", "new": "x" * 2_000_000}]}, 60)
        await asyncio.sleep(1.5)  # the refusal, and anything logged after it
        reply = session.bytes_received - received
        await session.close()
        return len(worker.log()) - log_before, reply

    log_growth, reply = run(scenario())
    print("2 MB preset value:", {"log_growth_bytes": log_growth, "reply_bytes": reply})
    # A few access and warning lines (each record is cut to 4000 characters): far below the
    # 4 MB of before, and below the 2 MB that one copy of the value would be.
    assert log_growth < 20_000, log_growth
    assert reply < 20_000, reply
    assert "x" * 5000 not in worker.log()
    assert worker.alive()


# --------------------------------------------------------------------------- 2. searches outliving sessions


def search_done(session: Session):
    """A predicate on a patch: the session's search drew its result (the trade-off points)."""
    points = session.find("ColumnDataSource", title="search-points-src")["id"]
    return lambda events: any((e.get("model") or {}).get("id") == points for e in events
                              if isinstance(e.get("model"), dict))


async def default_search_s(session: Session) -> float:
    button = session.find("Button", css_class="btn-run-search")
    return await session.click(button["id"], timeout=120, until=search_done(session))


async def start_largest_search(session: Session) -> None:
    """The largest search the page allows: 400 plate masses × 1..30 stages = 186 000 designs."""
    for css_class, value in (("ctl-search-n-masses", 400), ("ctl-search-max-stages", 30)):
        box = session.find(css_class=css_class)
        await session.change(box["id"], {"value": str(value)}, wait=False)  # a text entry, as a user types it
    button = session.find("Button", css_class="btn-run-search")
    await session.click(button["id"], wait=False)


def busy_refusal(events) -> bool:
    return any(isinstance(e.get("new"), str) and "busy" in e["new"] and "try again" in e["new"] for e in events)


def summary_text(session: Session) -> str:
    """The search tab's summary as the session last saw it."""
    model = session.find("HTML", css_class="search-summary")
    text = model["attributes"].get("text", "")
    for _, events in session.patches:
        for e in events:
            if (e.get("model") or {}).get("id") == model["id"] and e.get("attr") == "text":
                text = e["new"]
    return html.unescape(text)  # Panel's HTML pane sends its markup escaped


async def slider_probe(session: Session, period: float, stop: asyncio.Event, out: list[float]) -> None:
    """Move the K slider between two values every ``period`` s; each latency to the first result."""
    slider = session.find("Slider", css_class="ctl-k")
    a, b = slider_values(slider)
    tick = 0
    while not stop.is_set():
        value = (a, b)[tick % 2]
        out.append(await session.change(slider["id"], {"value": value, "value_throttled": value},
                                        timeout=60, complete=False))
        tick += 1
        await asyncio.sleep(period)


@pytest.mark.slow
def test_a_search_is_cancelled_when_its_tab_closes(worker):
    """Two tabs start the largest search and close. Their searches stop as the websockets close
    (Bokeh's ``connection_lost``), not when Bokeh discards the sessions a minute later; during
    the attack the worker stays live and another user's updates stay quick."""
    async def scenario():
        search_tab = f"{worker.page_url}?tab=search"  # a link that opens the search tab
        victim = await Session(search_tab).open()
        other = await Session(worker.page_url).open()  # another user, on the design tab
        await asyncio.sleep(2)
        await default_search_s(victim)  # warm: imports, the first figure
        idle = [await default_search_s(victim) for _ in range(3)]
        attackers = [await Session(search_tab).open() for _ in range(MAX_SEARCHES)]
        for attacker in attackers:
            await start_largest_search(attacker)
        # The attack is real: the searches run in child processes of the worker ...
        deadline = time.monotonic() + 60
        while len(search_processes(worker.pid)) < MAX_SEARCHES:
            assert time.monotonic() < deadline, "the largest searches did not start"
            await asyncio.sleep(0.2)
        # ... and hold every search slot: the victim is told the server is busy.
        button = victim.find("Button", css_class="btn-run-search")
        await victim.click(button["id"], timeout=30, until=busy_refusal)
        # While both run: the worker's liveness, and another user's slider updates.
        monitor = await liveness.start(f"{worker.base_url}/liveness", 8.0)
        stop, updates = asyncio.Event(), []
        probe = asyncio.get_running_loop().create_task(slider_probe(other, 0.25, stop, updates))
        await asyncio.sleep(8.0)
        stop.set()
        await asyncio.wait_for(probe, 60)
        probes = [lat for _, lat in await liveness.samples(monitor)]
        still_running = len(search_processes(worker.pid))
        # The tabs close.
        closed_at = time.monotonic()
        for attacker in attackers:
            await attacker.close()
        while search_processes(worker.pid):
            assert time.monotonic() - closed_at < 30, "the closed tabs' searches still run"
            await asyncio.sleep(0.05)
        gone_s = time.monotonic() - closed_at
        # The slots are free: the victim's search runs at once (no "busy").
        start = len(victim.patches)
        after = [await default_search_s(victim)]
        free_s = time.monotonic() - closed_at
        refused = any(busy_refusal(events) for _, events in victim.patches[start:])
        after += [await default_search_s(victim) for _ in range(2)]
        # A page that reconnects to its session (same token, as BokehJS does) finds its search
        # stopped and may run it again.
        again = Session(search_tab)
        await again.connect(again.ws_url, attackers[0].token)
        reconnected = summary_text(again)
        run_button = again.find("Button", css_class="btn-run-search")["attributes"].get("disabled", False)
        await again.close()
        for s in (victim, other):
            await s.close()
        return dict(idle=idle, after=after, gone_s=gone_s, free_s=free_s, refused=refused,
                    probes=probes, updates=updates, still_running=still_running,
                    reconnected=reconnected, run_disabled=run_button)

    r = run(scenario(), 300)
    summary = {"idle_s": [round(x, 3) for x in r["idle"]], "after_s": [round(x, 3) for x in r["after"]],
               "children_gone_s": round(r["gone_s"], 2), "slot_free_s": round(r["free_s"], 2),
               "liveness_p95_ms": round(percentile(r["probes"], 95) * 1e3, 1),
               "liveness_max_ms": round(max(r["probes"]) * 1e3, 1),
               "other_update_max_s": round(max(r["updates"]), 3), "other_updates": len(r["updates"]),
               "load": os.getloadavg()}
    print("search attack:", summary)
    # The attack held both slots for the whole 8 s measured (else the goals below are vacuous).
    assert r["still_running"] == MAX_SEARCHES, summary
    # The goals during the attack: /liveness p95 <= 250 ms, the other user's updates <= 1 s.
    assert len(r["probes"]) >= 100 and not any(math.isinf(p) for p in r["probes"]), summary
    assert percentile(r["probes"], 95) <= 0.25, summary
    assert len(r["updates"]) >= 5 and max(r["updates"]) <= 1.0, summary
    # The search processes end within 5 s of the tabs closing: the websocket's close reaches the
    # app at once and the search loop looks at its cancel flag every 0.2 s; 5 s leaves room for a
    # loaded machine. Before, they ran until Bokeh discarded the session: 60-70 s here
    # (SESSION_LIFETIME_S plus one 10 s check), which is far outside this bound.
    assert r["gone_s"] < 5.0 < SESSION_LIFETIME_S, summary
    # The freed slots are usable at once: the victim's next search is not refused and finishes
    # (the default search takes ~0.2-0.5 s) within 10 s of the close.
    assert not r["refused"] and r["free_s"] < 10.0, summary
    # The victim's search after the attack, as fast as its idle search: the median within 2x the
    # idle median plus 0.5 s (machine noise; before, 0.5 s became 20 s).
    assert statistics.median(r["after"]) <= 2 * statistics.median(r["idle"]) + 0.5, summary
    # The reconnected page shows the search stopped, with its button usable again.
    assert "data-state='stopped'" in r["reconnected"] and not r["run_disabled"], summary
    assert worker.alive()
