"""No traceback reaches the page, and no log record grows with what a client sent.

* :func:`safe` wraps every callback: an unexpected exception is logged on the server (with its
  traceback) and the user sees one plain sentence on the state part it concerns; the session
  keeps working with the last good values.
* :func:`bound_log_records` truncates every log record of the process (message and traceback,
  whichever logger's handler writes it) to :data:`MAX_LOG_CHARS`, so a 5 MB value that some library puts into an exception message
  adds at most a few kB to the log.
"""

from __future__ import annotations

import functools
import logging

from stm_vis_app.coerce import clip_text

log = logging.getLogger("stm_vis.app")

#: Longest log record written [characters] (message plus traceback).
MAX_LOG_CHARS = 4000


def safe(part, fn, what: str = "that action"):
    """``fn`` wrapped so that any exception becomes a message on ``part`` instead of a crash."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except Exception as exc:  # noqa: BLE001 - the point is to catch everything
            log.exception("callback failed")
            report(part, exc, what)
            return None

    return wrapper


def report(part, exc: BaseException, what: str = "that action") -> None:
    try:
        text = clip_text(f"{type(exc).__name__}: {exc}", 200)
        suffix = getattr(part, "REFUSAL_SUFFIX", "") or ""
        part.param.update(error=f"Something went wrong with {what} ({text}). {suffix}".strip(),
                          error_count=part.error_count + 1)
    except Exception:  # noqa: BLE001
        log.exception("could not report an error")


class _Truncate(logging.Filter):
    """Cut a record's message and traceback to MAX_LOG_CHARS (formatted once, here)."""

    def filter(self, record: logging.LogRecord) -> bool:
        try:
            message = record.getMessage()
        except Exception:  # noqa: BLE001 - a broken format string is still logged
            message = str(record.msg)
        if len(message) > MAX_LOG_CHARS:
            message = message[:MAX_LOG_CHARS] + f"… [{len(message) - MAX_LOG_CHARS} more characters cut]"
        record.msg, record.args = message, None
        if record.exc_info and not record.exc_text:
            record.exc_text = logging.Formatter().formatException(record.exc_info)
        if record.exc_text and len(record.exc_text) > MAX_LOG_CHARS:
            cut = len(record.exc_text) - MAX_LOG_CHARS
            record.exc_text = record.exc_text[:MAX_LOG_CHARS // 2] + f"\n… [{cut} characters cut] …\n" + \
                record.exc_text[-MAX_LOG_CHARS // 2:]
        return True


_FILTER = _Truncate()


def bound_log_records() -> None:
    """Install the truncation on every handler of every logger (idempotent): the root's, and
    the ones libraries give their own loggers (Panel's ``panel`` logger has a handler of its own
    and does not propagate; it logged a 2 MB exception message whole)."""
    loggers = [logging.getLogger()] + [lg for lg in logging.root.manager.loggerDict.values()
                                       if isinstance(lg, logging.Logger)]
    for logger in loggers:
        for handler in logger.handlers:
            if _FILTER not in handler.filters:
                handler.addFilter(_FILTER)
