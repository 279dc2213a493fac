"""Output files of the command-line tools, checked before any work is done.

Every ``--json``, ``--plot``, ``--traces`` and ``--out`` file is checked by argparse
(``type=output_file``) when the command line is read: a path that cannot be written is a
one-line usage error (exit 2), not a traceback after a run of minutes. Nothing is created by
the check.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def output_file(text: str) -> str:
    """``text`` if a file can be written there, else ``argparse.ArgumentTypeError``."""
    path = Path(text)
    folder = path.parent if str(path.parent) else Path('.')
    if path.is_dir():
        raise argparse.ArgumentTypeError(f'cannot write {text}: it is a directory')
    if not folder.is_dir():
        raise argparse.ArgumentTypeError(f'cannot write {text}: no directory {folder}')
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists() and
                                                    not os.access(path, os.W_OK)):
        raise argparse.ArgumentTypeError(f'cannot write {text}: permission denied')
    return text
