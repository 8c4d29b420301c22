"""Run vis_core.design_search (or robust_design_search) in a child process and stream progress and the result back.

Why a process: design_search's Python loop over stages runs many small numpy operations
that hold the GIL most of the time, so a thread alone slowed every other session's updates
(measured: a design change took 8.6 s instead of < 1 s during a 6 000-design search on two
cores). A child process holds its own GIL. The child imports only vis_core (no UI), and the
"forkserver" start method with vis_core preloaded makes each child cheap after the first.

Messages on the pipe: ("progress", done, total), then ("result", DesignSearchResult or RobustDesignSearchResult) or
("error", "TypeName: message").
"""

from __future__ import annotations

import multiprocessing
import os
import time

import vis_core as vc

_CTX = None

#: Niceness the search process adds to its own: a search shares the worker's cores with the
#: event loop that serves every session, and the loop must win (its liveness and every other
#: user's updates); a search only finishes a little later.
SEARCH_NICENESS = 10


def context():
    """The forkserver context with vis_core preloaded (created once per server process)."""
    global _CTX
    if _CTX is None:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["vis_core", "stm_vis_app.search_worker"])
        _CTX = ctx
    return _CTX


def search(rubber, requirement, limits, progress=None, robustness=None):
    """vis_core.design_search, or with ``robustness`` = (spread, draws, min probability)
    vis_core.robust_design_search (its progress: the start and the end only)."""
    if robustness is None:
        return vc.design_search(rubber, requirement, limits, progress=progress)
    spread, draws, min_probability = robustness
    if progress is not None:
        progress(0, 1)
    result = vc.robust_design_search(rubber, spread, requirement, limits, draws=draws, min_probability=min_probability)
    if progress is not None:
        progress(1, 1)
    return result


def run(conn, rubber, requirement, limits, robustness=None) -> None:
    """Child process: search, sending at most ~10 progress messages a second."""
    try:
        os.nice(SEARCH_NICENESS)
    except OSError:  # not permitted here: the search still runs, at the worker's priority
        pass
    last = [0.0]

    def progress(done, total):
        now = time.perf_counter()
        if now - last[0] > 0.1 or done == total:
            last[0] = now
            conn.send(("progress", int(done), int(total)))

    try:
        result = search(rubber, requirement, limits, progress, robustness)
        conn.send(("result", result))
    except Exception as exc:  # noqa: BLE001 - reported to the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


class SearchCancelled(RuntimeError):
    """The search was cancelled (its session ended)."""


def search_in_process(rubber, requirement, limits, robustness=None, progress=None, timeout_s: float = 600.0,
                      cancelled=lambda: False):
    """:func:`search` in a child process; ``progress(done, total)`` is called in *this* thread.

    Blocks the calling (worker) thread, not the GIL: the pipe's recv releases it. When
    ``cancelled()`` becomes true (checked every 0.2 s) the child is terminated and
    :class:`SearchCancelled` raised.
    """
    ctx = context()
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=run, args=(child, rubber, requirement, limits, robustness), daemon=True)
    proc.start()
    child.close()
    deadline = time.monotonic() + timeout_s
    try:
        while True:
            if cancelled():
                raise SearchCancelled("the search was cancelled")
            if time.monotonic() > deadline:
                raise TimeoutError(f"the search took longer than {timeout_s:g} s")
            if not parent.poll(0.2):
                continue
            try:
                msg = parent.recv()
            except EOFError:
                raise RuntimeError(f"the search process ended unexpectedly (exit code {proc.exitcode})") from None
            if msg[0] == "progress":
                if progress is not None:
                    progress(msg[1], msg[2])
            elif msg[0] == "result":
                return msg[1]
            else:
                raise RuntimeError(msg[1])
    finally:
        parent.close()
        if cancelled() and proc.is_alive():  # only our own child, by its handle
            proc.terminate()
        proc.join(timeout=5)
        if proc.is_alive():  # only our own child, by its handle
            proc.terminate()
            proc.join(timeout=5)
