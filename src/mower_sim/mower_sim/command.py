"""What every command of the suite does with its command line (no rclpy here).

``Parser``: argparse whose errors are one line, ``prog: error: ...``, exit code 2 (no usage
block), with a "did you mean" for a misspelled choice; the same exit code and form as a
refused parameter (``mower_control.errors.ParameterError``).
"""

from __future__ import annotations

import argparse
import re
from typing import NoReturn

from mower_control.errors import did_you_mean
from mower_msgs_py.errors import EXIT_BAD_INPUT


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` with one-line errors (subcommands get the same)."""

    def error(self, message: str) -> NoReturn:
        choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if choice:
            known = re.findall(r"'([^']*)'", choice.group(2))
            message += did_you_mean(choice.group(1), known)
        self.exit(EXIT_BAD_INPUT, f'{self.prog}: error: {message}\n')


def refuse(prog: str, message: str) -> int:
    """Print a refused input as one line and return the exit code for it."""
    import sys
    print(f'{prog}: error: {message}', file=sys.stderr)
    return EXIT_BAD_INPUT
