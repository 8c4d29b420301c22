"""A /liveness monitor in a process of its own, for the attack and slow-client tests.

The monitor GETs a URL every ``period`` s for ``seconds`` s on a fixed schedule (open loop: a
frozen worker is late for every probe of the freeze, not just for one), from a chosen client
address, over TLS when the URL is https (with ``cafile`` as the trusted certificate). It runs
in its own process so that the attack's own client work cannot delay the probes. Each probe is
recorded as (time sent, latency [s]), with latency infinite when no 200 came within 5 s.

    python -m stm_vis_testkit.liveness URL SECONDS PERIOD [SOURCE [CAFILE]]

prints ``ready`` once it starts probing, then the JSON list of probes when it is done.
"""

from __future__ import annotations

import asyncio
import http.client
import json
import math
import ssl
import sys
import time
import urllib.parse
from concurrent.futures import ThreadPoolExecutor

PROBE_TIMEOUT_S = 5.0


def probe(url: str, sent: float, source: str = "127.0.0.1", cafile: str = "") -> list[float]:
    """One GET of ``url`` from ``source``: [time sent, latency [s] or inf]."""
    u = urllib.parse.urlsplit(url)
    try:
        if u.scheme == "https":
            context = ssl.create_default_context(cafile=cafile or None)
            c: http.client.HTTPConnection = http.client.HTTPSConnection(
                u.hostname, u.port, timeout=PROBE_TIMEOUT_S, source_address=(source, 0), context=context)
        else:
            c = http.client.HTTPConnection(u.hostname, u.port, timeout=PROBE_TIMEOUT_S, source_address=(source, 0))
        c.request("GET", u.path + (f"?{u.query}" if u.query else ""))
        r = c.getresponse()
        r.read()
        c.close()
        return [sent, time.time() - sent if r.status == 200 else math.inf]
    except Exception:  # refused, reset, timed out: unanswered
        return [sent, math.inf]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    url, seconds, period = args[0], float(args[1]), float(args[2])
    source = args[3] if len(args) > 3 else "127.0.0.1"
    cafile = args[4] if len(args) > 4 else ""
    # Enough threads that probes still leave on time while PROBE_TIMEOUT_S of them hang.
    with ThreadPoolExecutor(int(PROBE_TIMEOUT_S / period) + 4) as pool:
        futures, end = [], time.time() + seconds
        print("ready", flush=True)
        while time.time() < end:
            futures.append(pool.submit(probe, url, time.time(), source, cafile))
            time.sleep(period)
        print(json.dumps([f.result() for f in futures]))
    return 0


async def start(url: str, seconds: float, period: float = 0.05, source: str = "127.0.0.1", cafile: str = ""):
    """Start the monitor on ``url`` and return its process once it probes; :func:`samples`
    reads what it recorded."""
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "stm_vis_testkit.liveness", url, str(seconds), str(period), source, cafile,
        stdout=asyncio.subprocess.PIPE)
    assert proc.stdout is not None
    line = (await proc.stdout.readline()).strip()
    assert line == b"ready", f"the liveness monitor did not start: {line[:200]!r}"
    return proc


async def samples(proc) -> list[tuple[float, float]]:
    """The monitor's probes, once it has finished: [(time sent, latency [s] or inf)]."""
    out, _ = await proc.communicate()
    return [(t, lat) for t, lat in json.loads(out)]


if __name__ == "__main__":
    raise SystemExit(main())
