"""Exceptions of the control core, one place for all of them."""


class MowerError(Exception):
    """Base class of every error this project raises on purpose."""


class ParameterError(MowerError, ValueError):
    """A parameter is unknown, of the wrong type, out of range, or inconsistent with another.

    The message always names the parameter (its dotted name) and the offending value.
    """


class PathError(ParameterError):
    """A mowing path cannot be built from the given lawn and motion parameters."""
