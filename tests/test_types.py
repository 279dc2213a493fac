"""The three packages pass mypy with the repository's settings (mypy.ini)."""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_packages_pass_mypy():
    proc = subprocess.run([sys.executable, '-m', 'mypy', '--no-incremental'], cwd=REPO,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
