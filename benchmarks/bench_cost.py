"""Cost per change: server CPU time and bytes sent for one change of each slider, today's app
against the dashboard before the update-pipeline rebuild, measured side by side in one run.

    .venv/bin/python benchmarks/bench_cost.py                  # 15 changes per slider and app
    .venv/bin/python benchmarks/bench_cost.py --changes 30 --json cost.json

The baseline is the dashboard of commit ``c3bb6a8`` (its ``app/`` and ``vis_core/``, extracted
with ``git archive`` into a temporary directory and served from there as it was: its own
``sys.path`` insert imports them). ``--baseline`` takes any commit: one whose dashboard is the
installed package ``stm_vis_app`` (e.g. ``--baseline main`` on a branch) is extracted with that
package and served with the temporary directory first on ``PYTHONPATH``, so it runs its own code. It needs plotly, which today's dashboard no longer uses:
``pip install -e ".[bench]"``.

Both apps are served by a plain ``panel serve`` on free 127.0.0.1 ports. For each slider, one
browser-like session per app (stm_vis_testkit.bokeh_client; it answers today's "painted"
reports as a page does, and that server work is counted) makes ``--changes`` changes, each a
design neither server has computed (a walk along the slider), waiting after each until every
view is redrawn. Per change: the server process's CPU time (user + system, /proc/PID/stat:
its event loop and its threads) and the bytes of every websocket frame it sent. The apps
alternate slider by slider, so machine load hits both alike. Goal: at most half of the
baseline, for every slider, in both CPU and bytes. Exit status 1 if a goal is missed.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

from stm_vis_testkit.bokeh_client import Session
from stm_vis_testkit.env import REPO
from stm_vis_testkit.load import fresh_value
from stm_vis_testkit.server import PanelServer

BASELINE = "c3bb6a8"
SLIDERS = ("ctl-n", "ctl-mass", "ctl-k", "ctl-c", "ctl-eta", "ctl-freq", "ctl-target")
GOAL_RATIO = 0.5
#: Bokeh model type of these sliders (both apps): a RangeSlider, not a Slider.
RANGE_SLIDERS = {"ctl-freq"}


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _has_package(commit: str) -> bool:
    return subprocess.run(["git", "-C", str(REPO), "cat-file", "-e", f"{commit}:stm_vis_app/__init__.py"],
                          capture_output=True).returncode == 0


def extract_baseline(commit: str, into: Path) -> Path:
    """``app/`` and ``vis_core/`` of ``commit`` under ``into`` (the baseline's own layout), and its
    ``stm_vis_app`` package where it has one."""
    archive = into / "baseline.tar"
    paths = ["app", "vis_core"] + (["stm_vis_app"] if _has_package(commit) else [])
    with open(archive, "wb") as fh:
        subprocess.run(["git", "-C", str(REPO), "archive", commit, *paths], stdout=fh, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return into / "app"


def change_value(slider: dict, tick: int):
    """A value no server computed yet (a range slider moves its lower handle)."""
    attrs = slider["attributes"]
    if isinstance(attrs.get("value"), list):
        hi = attrs["value"][1]
        lo = fresh_value(slider, tick, 0.2)
        return [min(lo, hi - 1.0), hi]
    return fresh_value(slider, tick, 0.2)


async def measure(url: str, pid: int, css: str, changes: int, timeout: float = 60.0) -> dict:
    session = await Session(url).open()
    try:
        await asyncio.sleep(1.0)  # the page's own follow-up messages (its first full draw)
        slider = session.find("RangeSlider" if css in RANGE_SLIDERS else "Slider", css_class=css)
        sent = []
        for tick in range(changes + 1):  # the first change is a warm-up (first use of that path)
            if tick == 1:
                c0 = cpu_seconds(pid)  # CPU time is counted in clock ticks (10 ms): summed over all changes
            value = change_value(slider, tick)
            b0 = session.bytes_received
            await session.change(slider["id"], {"value": value, "value_throttled": value}, timeout=timeout)
            await asyncio.sleep(0.15)  # trailing messages (status, acknowledgements) belong to this change
            if tick:
                sent.append(session.bytes_received - b0)
        cpu_ms = 1000 * (cpu_seconds(pid) - c0) / changes
        return {"cpu_ms": cpu_ms, "kB": statistics.fmean(sent) / 1000, "kB_median": statistics.median(sent) / 1000}
    finally:
        await session.close()


@contextlib.contextmanager
def _stopped_at_end(server: PanelServer):
    try:
        yield server
    finally:
        server.stop()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--changes", type=int, default=15, help="measured changes per slider and app")
    ap.add_argument("--baseline", default=BASELINE, help="commit of the dashboard to compare with")
    ap.add_argument("--sliders", nargs="*", default=list(SLIDERS))
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    try:
        import plotly  # noqa: F401 - the baseline dashboard imports it
    except ImportError:
        print("the baseline dashboard needs plotly: pip install -e '.[bench]'", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="stm-vis-baseline-") as tmp:
        old_app = extract_baseline(args.baseline, Path(tmp))
        saved = os.environ.get("PYTHONPATH")
        if (Path(tmp) / "stm_vis_app").is_dir():  # the baseline's own package, not the installed one
            os.environ["PYTHONPATH"] = tmp
        try:
            old = PanelServer(app_dir=old_app, log_path=Path(tmp) / "old.log").start()
        finally:
            if saved is None:
                os.environ.pop("PYTHONPATH", None)
            else:
                os.environ["PYTHONPATH"] = saved
        with _stopped_at_end(old), PanelServer(app_dir=REPO / "app", log_path=Path(tmp) / "new.log") as new:
            rows = {}
            for css in args.sliders:
                rows[css] = {}
                for name, server in (("baseline", old), ("today", new)):
                    rows[css][name] = asyncio.run(measure(server.url, server.process.pid, css, args.changes))
                    print(f"{css} {name}: {rows[css][name]}", flush=True)
    load = os.getloadavg()
    print(f"\nCost of one change (mean of {args.changes} fresh designs per slider), baseline {args.baseline} "
          f"vs today, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, {os.cpu_count()} CPUs")
    print(f"{'slider':<11} {'CPU base':>9} {'CPU now':>8} {'ratio':>6}   {'kB base':>8} {'kB now':>7} {'ratio':>6}  goal <= {GOAL_RATIO}")
    print("-" * 78)
    ok_all = True
    for css, r in rows.items():
        b, t = r["baseline"], r["today"]
        rc, rb = t["cpu_ms"] / b["cpu_ms"], t["kB"] / b["kB"]
        ok = rc <= GOAL_RATIO and rb <= GOAL_RATIO
        ok_all &= ok
        print(f"{css:<11} {b['cpu_ms']:>7.1f}ms {t['cpu_ms']:>6.1f}ms {rc:>6.2f}   {b['kB']:>7.1f} {t['kB']:>7.1f} {rb:>6.2f}  "
              f"{'met' if ok else 'MISSED'}")
    print("-" * 78)
    print("all goals met" if ok_all else "some goals MISSED")
    if args.json:
        args.json.write_text(json.dumps({"load_avg": load, "changes": args.changes, "baseline": args.baseline,
                                         "rows": rows, "time": time.time()}, indent=1))
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
