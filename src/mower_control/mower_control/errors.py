"""Exceptions of the control core, one place for all of them (their base, ``MowerError``, is
the interface package's, shared with the nodes' start-up errors)."""

import difflib
from typing import Iterable

from mower_msgs_py.errors import MowerError

__all__ = ['MowerError', 'ParameterError', 'PathError', 'did_you_mean']


class ParameterError(MowerError, ValueError):
    """A parameter is unknown, of the wrong type, out of range, or inconsistent with another.

    The message always names the parameter (its dotted name) and the offending value.
    """


class PathError(ParameterError):
    """A mowing path cannot be built from the given lawn and motion parameters."""


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``known`` to a misspelled ``name``, else
    an empty string; for the end of an error message."""
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f' (did you mean {close[0]!r}?)' if close else ''
