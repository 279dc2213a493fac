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
    cmd = [sys.executable, '-m', 'mower_sim.graph.launcher', '--no-progress', '--json',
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
    cmd = [sys.executable, '-m', 'mower_sim.graph.launcher', '--no-progress', '--json',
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


# -- a realtime circle against the offline simulator's -------------------------------------
DURATION = 5.0
# How far a realtime run's errors may lie from the offline run's, 2 s after its first pose on,
# the offline run shifted by the first pose's delay (a realtime graph's first pose may come
# late: the reference then has a head start, which the first seconds make up). Measured on a
# two-core machine (x86_64, 2.0 GHz, 2026-12-22) in 20 runs of tests/ros/test_realtime.py and
# test_observers.py (a slow observer), some beside a two-worker mutation run, first poses
# 0.00-1.48 s late, the processes layout answering from 35 % of the samples: x 0.1-17.5 mm,
# y 0.3-11 mm, heading 0.001-0.053 rad. The bands are 2.3 to 2.9 times the largest. A
# controller that sends 0 V leaves y at its 1 m start, 0.5 m or more off the offline run.
FOLLOW_X_M = 0.05
FOLLOW_Y_M = 0.03
FOLLOW_HEADING_RAD = 0.12
FOLLOW_FROM_S = 2.0        # after the first pose [s]
MIN_TRACKED_S = 3.0        # of sim time after the first pose (which may come late)


def follows_the_offline_circle(traces, offline) -> None:
    """The realtime run's tracking errors lie within the bands of the offline run's at the
    same time since the first pose, from ``FOLLOW_FROM_S`` after it; the voltages are finite."""
    t = traces['t_kin']
    t_off = offline.kin_col('t')
    delay = t[0] - t_off[0]
    # The run covers its whole duration of sim time, also where a busy machine slipped it (the
    # launcher waits for it): the last tick is one kinematic period before the end.
    assert t[-1] >= DURATION - 0.015 and t[-1] - t[0] >= MIN_TRACKED_S, (t[0], t[-1])
    late = t >= t[0] + FOLLOW_FROM_S
    for key, band in (('x_error', FOLLOW_X_M), ('y_error', FOLLOW_Y_M),
                      ('heading_error', FOLLOW_HEADING_RAD)):
        gaps = np.abs(traces[key][late] - np.interp(t[late] - delay, t_off, offline.kin_col(key)))
        worst = int(np.argmax(gaps))
        assert gaps[worst] <= band, f'{key} {gaps[worst]:.4f} off the offline run at ' \
                                    f't = {t[late][worst]:.2f} s (first pose at {t[0]:.2f} s)'
    for wheel in ('left', 'right'):
        assert np.all(np.isfinite(traces[f'voltage_{wheel}']))
