"""The cold page: from navigation to the first paint, to the Bode view painted, to every view drawn.

    .venv/bin/python benchmarks/bench_cold_page.py                 # 5 cold loads after one warm-up
    .venv/bin/python benchmarks/bench_cold_page.py --runs 9 --app /tmp/old/app --json cold.json
    git worktree add /tmp/before main~3                            # then, side by side in one run:
    .venv/bin/python benchmarks/bench_cold_page.py --baseline /tmp/before/app

``--baseline`` serves a second checkout's app beside this one (each server imports the
``stm_vis_app`` beside its app directory) and alternates the loads between the two, so both see
the same load on this shared machine; it prints both tables and the ratio of the medians.

Each load is a new browser context (an empty cache: every script, stylesheet and font is fetched,
as a colleague's first visit does) in headless Chromium on this machine, at 1400×900. Times are
the page's own ``performance.now()`` (milliseconds since navigation started):

* first contentful paint: the browser's ``first-contentful-paint`` entry (the loading skeleton);
* Bode painted: BokehJS reports the document idle (every view of the page rendered once) and
  ``bode-src-0`` holds the curve; two animation frames later;
* every view drawn: the status element reports every view current (``data-busy="false"``) and
  the 3D surface has drawn its data (plotly's ``plotly_afterplot`` with a non-empty surface);
  two animation frames later.

One warm-up load first (the server imports the app's modules for its first session). Goals:
Bode painted <= 1.5 s and every view drawn <= 3 s (medians). Exit status 1 if a goal is missed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import sys
import time
from pathlib import Path

from stm_vis_testkit import browser as bh

GOALS_MS = {"bode_painted": 1500.0, "all_drawn": 3000.0}

INIT_JS = """
(() => {
  const st = window.__cold = {fcp: null, bode: null, all: null};
  new PerformanceObserver((list) => {
    for (const e of list.getEntries()) if (e.name === 'first-contentful-paint') st.fcp = e.startTime;
  }).observe({type: 'paint', buffered: true});
  const deep = (sel, root) => {
    root = root || document;
    const hit = root.querySelector(sel);
    if (hit) return hit;
    for (const el of root.querySelectorAll('*')) if (el.shadowRoot) { const r = deep(sel, el.shadowRoot); if (r) return r; }
    return null;
  };
  const frames = (then) => requestAnimationFrame(() => requestAnimationFrame(then));
  const poll = () => {
    const doc = window.Bokeh && Bokeh.documents && Bokeh.documents[0];
    if (doc && st.bode === null && doc.is_idle) {
      const src = doc.get_model_by_name('bode-src-0');
      const data = src && (src.data instanceof Map ? src.data.get('db') : src.data.db);
      if (data && data.length) { st.bode = -1; frames(() => { st.bode = performance.now(); }); }
    }
    if (doc && st.all === null && st.bode !== null) {
      const status = deep('.app-status-inner');
      const gd = deep('.js-plotly-plot');
      const drawn = gd && gd.data && gd.data[0] && gd.data[0].z && gd.data[0].z.length && gd._fullLayout;
      if (status && status.dataset.busy === 'false' && drawn && gd.__stmAfter) {
        st.all = -1; frames(() => { st.all = performance.now(); });
      }
      if (gd && gd.on && !gd.__stmHooked) {
        gd.__stmHooked = true;
        // found after plotly already drew its data (the poll runs once a frame): drawn by now,
        // so the time taken is an upper bound by at most one frame
        if (drawn) gd.__stmAfter = true;
        gd.on('plotly_afterplot', () => { gd.__stmAfter = true; });
      }
    }
    if (st.all === null || st.all < 0) requestAnimationFrame(poll);
  };
  requestAnimationFrame(poll);
})();
"""


def one_load(browser, url: str, timeout_ms: int) -> dict:
    ctx = bh.new_context(browser)
    try:
        page = ctx.new_page()
        page.add_init_script(INIT_JS)
        console = bh.ConsoleLog(page)
        t0 = time.perf_counter()
        page.goto(url, wait_until="commit", timeout=timeout_ms)
        page.wait_for_function("() => window.__cold && window.__cold.all > 0", timeout=timeout_ms, polling=100)
        cold = page.evaluate("() => window.__cold")
        return {"fcp_ms": cold["fcp"], "bode_painted_ms": cold["bode"], "all_drawn_ms": cold["all"],
                "wall_s": time.perf_counter() - t0, "errors": console.errors()}
    finally:
        ctx.close()


def table(label: str, runs: list[dict]) -> tuple[dict, bool]:
    """Print one app's medians against the goals; returns (medians, every goal met)."""
    med = {k: statistics.median(r[k] for r in runs) for k in KEYS}
    print(f"\n{label}")
    print(f"{'from navigation to':<32} {'median':>8} {'min':>8} {'max':>8} {'goal':>9}  result")
    print("-" * 78)
    ok_all = True
    for key, name in KEYS.items():
        goal = GOALS_MS.get(key.removesuffix("_ms"))
        values = [r[key] for r in runs]
        verdict = "" if goal is None else ("met" if med[key] <= goal else "MISSED")
        ok_all &= goal is None or med[key] <= goal
        goal_s = "-" if goal is None else f"<={goal:.0f} ms"
        print(f"{name:<32} {med[key]:>6.0f}ms {min(values):>6.0f}ms {max(values):>6.0f}ms {goal_s:>9}  {verdict}")
    print("-" * 78)
    return med, ok_all


KEYS = {"fcp_ms": "first contentful paint", "bode_painted_ms": "Bode view painted", "all_drawn_ms": "every view drawn"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="measured cold loads of each app (after one warm-up each)")
    ap.add_argument("--app", type=Path, default=bh.APP_DIR, help="directory app to serve [app/]")
    ap.add_argument("--baseline", type=Path, help="a second checkout's app/, measured alternately in the same run")
    ap.add_argument("--timeout-ms", type=int, default=120_000)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)

    from playwright.sync_api import sync_playwright

    apps = {"app": args.app.resolve()}
    if args.baseline is not None:
        apps["baseline"] = args.baseline.resolve()
    runs: dict[str, list[dict]] = {name: [] for name in apps}
    with contextlib.ExitStack() as stack, sync_playwright() as pw:
        servers = {name: stack.enter_context(bh.PanelServer(app_dir=d, log_path=bh.ARTIFACTS_DIR / f"cold-{name}.log"))
                   for name, d in apps.items()}
        browser = bh.launch_chromium(pw)
        try:
            for server in servers.values():
                one_load(browser, server.url, args.timeout_ms)  # warm-up: the server's first session
            load_before = os.getloadavg()
            for i in range(args.runs):
                order = list(servers) if i % 2 == 0 else list(reversed(servers))  # neither always goes first
                for name in order:
                    runs[name].append(one_load(browser, servers[name].url, args.timeout_ms))
            version = browser.version
        finally:
            browser.close()
    load = os.getloadavg()
    print(f"\nCold page, headless Chromium {version}, {args.runs} loads of each app (new context each) after a warm-up, "
          f"{os.cpu_count()} CPUs, load average before {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
          f"after {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    med, ok_all = table(f"app {apps['app']}", runs["app"])
    print("all goals met" if ok_all else "some goals MISSED")
    if "baseline" in apps:
        base, _ = table(f"baseline {apps['baseline']} (the same run, loads alternating)", runs["baseline"])
        print("\nratio app / baseline (medians): " + ", ".join(f"{KEYS[k]} {med[k] / base[k]:.2f}" for k in KEYS))
    errors = [e for rs in runs.values() for r in rs for e in r["errors"]]
    if errors:
        print("page errors:\n" + "\n".join(errors[:10]), file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps({"runs": runs, "median": med, "load_avg": load, "load_avg_before": load_before,
                                         "apps": {k: str(v) for k, v in apps.items()}}, indent=1))
    return 0 if ok_all else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as exc:  # a failed measurement is not a missed goal
        print(f"benchmark failed: {exc!r}", file=sys.stderr)
        sys.exit(2)
