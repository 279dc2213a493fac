"""The sources pass flake8 with ament's settings (.flake8: line length 99)."""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_sources_and_tests_pass_flake8():
    proc = subprocess.run([sys.executable, '-m', 'flake8', 'src', 'tests'], cwd=REPO,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
