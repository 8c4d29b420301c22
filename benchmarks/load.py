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
recomputed data (new ColumnDataSource columns or a Plotly pane's ``data``). With --drag N a
session drags instead: N-1 changes of ``value`` alone (steps of a drag, which the dashboard
computes on coarser grids while the drag lasts) and then a release with ``value_throttled``;
"every view redrawn" is then measured for the releases (a drag step is drawn in full only after
its release). Changes follow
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

The client (stm_vis_testkit.bokeh_client) speaks Bokeh's websocket protocol directly with
Tornado (no bokeh.client Document per session): twenty full client-side Documents would cost the
2-core machine as much CPU as the server under test.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from stm_vis_testkit.env import REPO
from stm_vis_testkit.load import check_goals, run_load
from stm_vis_testkit.server import serve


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
    p.add_argument("--drag", type=int, default=0, metavar="N",
                   help="drags of N changes: N-1 of value alone (drag steps, computed coarse), then a release "
                        "(value_throttled); every view redrawn is then measured for the releases [0: every change a release]")
    p.add_argument("--num-procs", type=int, default=None,
                   help="worker processes of the started server [deploy/serve.sh's default, STM_VIS_NUM_PROCS]")
    p.add_argument("--num-threads", type=int, help="--num-threads of the started server")
    p.add_argument("--settle", type=float, help="seconds to wait for sessions to be discarded")
    p.add_argument("--rounds", type=int, default=1, help="repeat the load (leak vs high-water)")
    p.add_argument("--update-timeout", type=float, default=10.0, help="an update slower is an error")
    p.add_argument("--max-p95", type=float, default=1.0, help="goal: first result p95 [s]")
    p.add_argument("--max-complete-p95", type=float, default=3.0, help="goal: every view redrawn p95 [s]")
    p.add_argument("--max-rss-growth", type=float, default=0.20, help="goal: RSS after close vs idle")
    p.add_argument("--json", help="write the summary here")
    return p.parse_args(argv)


def print_goals(result, summary: dict, args) -> None:
    """The goals beside the figures, one line each."""
    rate = result.achieved_rate_hz
    rows = [
        ("errors", f"{len(result.errors)}", "0", not result.errors),
        ("changes per session [/s]", f"{rate:.2f} of {args.rate:g} ({rate / args.rate:.0%})", ">= 95 %",
         rate >= 0.95 * args.rate),
        ("first result p50 / p95 [s]", f"{summary['latency_p50_s']} / {summary['latency_p95_s']}", f"p95 <= {args.max_p95:g}",
         result.latencies_s and result.percentile(95) <= args.max_p95),
        ("every view redrawn p50 / p95 [s]", f"{summary['complete_p50_s']} / {summary['complete_p95_s']}",
         f"p95 <= {args.max_complete_p95:g}",
         bool(result.complete_s) and result.percentile(95, result.complete_s) <= args.max_complete_p95),
        ("RSS idle -> loaded -> after [MiB]", f"{summary['rss_idle_mib']} -> {summary['rss_loaded_mib']} -> "
         f"{summary['rss_after_close_mib']} ({summary['rss_growth_vs_idle']:+.1%})" if summary["rss_growth_vs_idle"] is not None
         else "-", f"<= +{args.max_rss_growth:.0%}",
         result.rss_growth is None or result.rss_growth <= args.max_rss_growth),
    ]
    if summary.get("idle_p95_s") is not None:
        rows.append(("no view busy p50 / p95 [s] (stricter)", f"{summary['idle_p50_s']} / {summary['idle_p95_s']}", "-", True))
    load = summary["load_avg"]
    print(f"\nLoad: {args.sessions} sessions x {args.rate:g} changes/s x {args.duration:g} s"
          f"{' (every change a new design)' if args.fresh else ''}"
          f"{f', drags of {args.drag} (every view redrawn: the releases)' if args.drag >= 2 else ''}, load average {load[0]} {load[1]} {load[2]}")
    for name, figure, goal, ok in rows:
        print(f"  {name:<40} {figure:<34} {goal:<12} {'' if goal == '-' else ('met' if ok else 'MISSED')}")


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
                   "STM_VIS_UNUSED_SESSION_LIFETIME_MS": "1000", "STM_VIS_LOG_LEVEL": "warning"}
            if args.num_procs is not None:
                env["STM_VIS_NUM_PROCS"] = str(args.num_procs)
            if args.num_threads:
                env["STM_VIS_NUM_THREADS"] = str(args.num_threads)
            server = stack.enter_context(serve(args.app, env=env))
            log(f"serving {args.app} on {server.page_url} (pid {server.pid})")
            url, pids = server.page_url, [server.pid]
            settle = args.settle if args.settle is not None else 10.0
        result = asyncio.run(run_load(url, sessions=args.sessions, rate=args.rate,
                                      duration=args.duration, selector=selector, pids=pids,
                                      settle=settle, log=log, rounds=args.rounds,
                                      update_timeout=args.update_timeout, fresh=args.fresh, drag=args.drag))
    summary = result.summary()
    failed = check_goals(result, args.max_p95, args.max_rss_growth, max_complete_p95=args.max_complete_p95)
    summary["goals_failed"] = failed
    summary["load_avg"] = [round(x, 2) for x in os.getloadavg()]
    summary["fresh"] = args.fresh
    summary["drag"] = args.drag
    text = json.dumps(summary, indent=2)
    print(text)
    print_goals(result, summary, args)
    if args.json:
        Path(args.json).write_text(text + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
