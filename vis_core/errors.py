"""Exceptions raised by vis_core.

Every error raised at the public boundary subclasses :class:`ValueError`, so callers
that only know the standard library can still catch it, and names the parameter,
the value received and what would have been valid.
"""

from __future__ import annotations


class StackValueError(ValueError):
    """A parameter of a stack, a frequency grid or a sweep is out of its valid range.

    Attributes
    ----------
    parameter : str
        Name of the offending parameter, as the caller spelled it.
    value : object
        The value received (possibly an array; ``repr`` is shortened in the message).
    valid : str
        Human-readable description of what is accepted.
    """

    def __init__(self, parameter: str, value: object, valid: str):
        self.parameter = parameter
        self.value = value
        self.valid = valid
        super().__init__(f"{parameter}={_short_repr(value)} is invalid: {valid}")


class GridTooLargeError(StackValueError):
    """A requested grid would exceed the documented memory limit."""


class DataFileError(ValueError):
    """A measurement or spectrum file could not be read; says what and where."""

    def __init__(self, message: str, line: int | None = None, column: str | None = None):
        self.line = line
        self.column = column
        where = []
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column {column!r}")
        prefix = f"{', '.join(where)}: " if where else ""
        super().__init__(prefix + message)


def _short_repr(value: object, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
