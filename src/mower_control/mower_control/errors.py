"""Exceptions of the control core, one place for all of them (their base, ``MowerError``, is
the interface package's, shared with the nodes' start-up errors)."""

from mower_msgs_py.errors import MowerError

__all__ = ['MowerError', 'ParameterError', 'PathError']


class ParameterError(MowerError, ValueError):
    """A parameter is unknown, of the wrong type, out of range, or inconsistent with another.

    The message always names the parameter (its dotted name) and the offending value.
    """


class PathError(ParameterError):
    """A mowing path cannot be built from the given lawn and motion parameters."""
