"""No traceback reaches the page: every callback runs through :func:`safe`.

An unexpected exception is logged on the server (with its traceback) and the user sees
one plain sentence in ``msg-error``; the session keeps working with the last good design.
"""

from __future__ import annotations

import functools
import logging

log = logging.getLogger("stm_vis.app")


def safe(state, fn, what: str = "that action"):
    """``fn`` wrapped so that any exception becomes a message on ``state`` instead of a crash."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except Exception as exc:  # noqa: BLE001 - the point is to catch everything
            log.exception("callback failed")
            report(state, exc, what)
            return None

    return wrapper


def report(state, exc: BaseException, what: str = "that action") -> None:
    try:
        state.param.update(
            error=f"Something went wrong with {what} ({type(exc).__name__}: {exc}). "
                  "The plots keep the last valid design.",
            error_count=state.error_count + 1,
        )
    except Exception:  # noqa: BLE001
        log.exception("could not report an error")
