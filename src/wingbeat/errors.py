"""Exception types. Every invalid input raises a subclass of :class:`WingbeatError`.

All of them subclass :class:`ValueError` so callers that only know the
standard library can still catch them.
"""

from __future__ import annotations

import reprlib
from collections.abc import Iterator
from contextlib import contextmanager

_REPR = reprlib.Repr()  # (keyword arguments only from Python 3.12)
_REPR.maxlevel, _REPR.maxdict, _REPR.maxlist, _REPR.maxtuple = 3, 6, 6, 6
_REPR.maxstring = _REPR.maxother = 80


class WingbeatError(ValueError):
    """Base class of every error wingbeat raises for bad input."""


class DesignError(WingbeatError):
    """A design-file entry is invalid.

    The message always has the form ``<key path>: <problem> (got <value>; <allowed>)``
    so that a user can find and fix the entry.
    """

    def __init__(self, key: str, value: object, problem: str, allowed: str | None = None):
        self.key = key
        self.value = value
        self.problem = problem
        self.allowed = allowed
        msg = f"{_cut(key, 400)}: {_cut(problem)} (got {shown(value)}"
        msg += f"; {_cut(allowed)})" if allowed else ")"
        super().__init__(msg)


def shown(value: object) -> str:
    """``repr(value)`` cut to a readable length (long strings, deep or long tables): an
    error message stays one short line whatever the file holds."""
    try:
        return _REPR.repr(value)
    except RecursionError:
        return "<nested too deeply to show>"


def _cut(text: str, limit: int = 240) -> str:
    """``text`` cut to ``limit`` characters (a problem or an allowed-values text that
    quotes the file's own long values)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


class ParameterError(DesignError):
    """An invalid argument of a library object (a motor, a linkage, a wing, ...).

    ``key`` is the argument's name in the Python API (``torque_constant``, ``L1``,
    ``inertia_W``), not a design-file path: components do not know where in a file their
    values came from. The design layer builds components :func:`under` the key of their
    table, which re-raises the error at ``<table key>.<argument>``.
    """


@contextmanager
def under(key: str) -> Iterator[None]:
    """Build components at design key ``key``: a :class:`ParameterError` raised inside is
    re-raised as a :class:`DesignError` at ``key.<argument>`` (value, problem and allowed
    values unchanged); every other error passes through."""
    try:
        yield
    except ParameterError as err:
        raise DesignError(f"{key}.{err.key}" if err.key else key, err.value, err.problem,
                          err.allowed) from None  # fmt: skip


class AssemblyError(WingbeatError):
    """A mechanism cannot be assembled with the given dimensions."""


class DesignFileError(WingbeatError):
    """A design file cannot be read (missing, unreadable or not valid TOML)."""
