"""Running mower-launch and single nodes from the tests (real processes, real rclpy)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / 'config'


def launch(tmp_path: Path, *args: str, timeout: float = 600.0, check: bool = True):
    """Run ``mower-launch`` to the end; return (summary, traces, completed process)."""
    out_json, out_npz = tmp_path / 'run.json', tmp_path / 'run.npz'
    cmd = [sys.executable, '-m', 'mower_sim.launcher', '--no-progress', '--json',
           str(out_json), '--traces', str(out_npz), *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if check:
        assert proc.returncode == 0, f'mower-launch failed ({proc.returncode}):\n' \
                                     f'{proc.stdout}\n{proc.stderr}'
        summary = json.loads(out_json.read_text())
        if summary['graph']['unclean_stops']:
            # The launcher removed what they left in /dev/shm; say so in the test report.
            warnings.warn(f'nodes did not stop cleanly:\n{proc.stderr}')
        return summary, dict(np.load(out_npz)), proc
    return None, None, proc


def start_launch(tmp_path: Path, *args: str) -> tuple[subprocess.Popen, Path, Path]:
    """Start ``mower-launch`` in the background."""
    out_json, out_npz = tmp_path / 'run.json', tmp_path / 'run.npz'
    cmd = [sys.executable, '-m', 'mower_sim.launcher', '--no-progress', '--json',
           str(out_json), '--traces', str(out_npz), *args]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, out_json, out_npz


def stop(proc: subprocess.Popen, timeout: float = 15.0) -> int:
    """SIGINT, then wait; returns the exit code."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.terminate()
        return proc.wait(5)


class OutputWatcher:
    """Collects a process's output lines in a thread, so tests can wait for one."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.lines: list[str] = []
        self._thread = threading.Thread(target=self._read, args=(proc,), daemon=True)
        self._thread.start()
        self.proc = proc

    def _read(self, proc) -> None:
        for line in proc.stdout:
            self.lines.append(line)

    @property
    def text(self) -> str:
        return ''.join(self.lines)

    def wait_for(self, text: str, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if text in self.text:
                return
            if self.proc.poll() is not None:
                self._thread.join(2.0)
                if text in self.text:
                    return
                break
            time.sleep(0.05)
        raise AssertionError(f'{text!r} not seen within {timeout} s; output:\n{self.text}')
