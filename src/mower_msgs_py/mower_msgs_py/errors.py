"""The base of every error the project raises on purpose (no ROS imports).

It lives in the interface package, the one every other package depends on, so that an error of
the core (``mower_control.errors``) and an error of a node's start-up are caught alike.
"""


# The exit code of every command and node that refuses its input (parameters, options, files)
# before doing any work; each refusal names what it refused on stderr.
EXIT_BAD_INPUT = 2


class MowerError(Exception):
    """Base class of every error this project raises on purpose."""


class StartupParameterError(MowerError, ValueError):
    """A parameter from the files or the command line cannot be used; names it."""


class InputFileError(MowerError, ValueError):
    """A file given as input (a bag, a plan) cannot be read as what it should be; names it."""
