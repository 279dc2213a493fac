"""The launcher's node processes: found through the ament index, started, stopped, measured.

No rclpy here.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

from mower_control.errors import ParameterError
from mower_msgs_py.errors import EXIT_BAD_INPUT
from mower_sim.config.layouts import NodeSpec, ProcessSpec

LOG_TAIL_LINES = 15


def peak_rss_mb(pid: int) -> float | None:
    """Peak resident memory [MB] of a live process (VmHWM), None if it is gone."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmHWM:'):
                return round(int(line.split()[1]) / 1024.0, 1)
    except OSError:
        pass
    return None


def ament_prefixes(repo: Path) -> list[str]:
    """``AMENT_PREFIX_PATH`` plus the workspace of a source checkout (``ros2_ws/install``)."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    install = repo / 'ros2_ws' / 'install'
    if install.is_dir():
        for pkg in sorted(install.iterdir()):
            if (pkg / 'share' / 'ament_index').is_dir() and str(pkg) not in prefixes:
                prefixes.append(str(pkg))
    return prefixes


def resolve_executable(spec: NodeSpec | ProcessSpec) -> str:
    """``<prefix>/lib/<package>/<executable>`` through the ament index, as ``ros2 run``."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        prefix = get_package_prefix(spec.package)
    except PackageNotFoundError:
        raise ParameterError(f'package {spec.package!r} is not in the ament index: build the '
                             'workspace (./setup.sh builds ros2_ws/) and source '
                             'ros2_ws/install/setup.bash, or set AMENT_PREFIX_PATH') from None
    exe = Path(prefix) / 'lib' / spec.package / spec.executable
    if not os.access(exe, os.X_OK):
        raise ParameterError(f'{exe} is missing or not executable')
    return str(exe)


class Child:
    """One node process, its log file and how it ended."""

    def __init__(self, spec: NodeSpec | ProcessSpec, argv: list[str], env: dict[str, str],
                 logdir: Path):
        self.spec = spec
        self.log_path = logdir / f'{spec.name}.log'
        self.log = open(self.log_path, 'w')
        self.was_running = True
        self.proc = subprocess.Popen(argv, env=env, stdout=self.log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL)

    def tail(self, lines: int = LOG_TAIL_LINES) -> str:
        if not self.log.closed:
            self.log.flush()
        text = self.log_path.read_text(errors='replace').splitlines()
        return '\n'.join(f'    {line}' for line in text[-lines:])

    def stop(self) -> None:
        self.was_running = self.proc.poll() is None     # else its end is already reported
        if self.was_running:
            self.proc.send_signal(signal.SIGINT)

    def wait(self, deadline: float) -> str | None:
        """Wait for the process to end after ``stop``; escalate to SIGTERM, then SIGKILL.

        Returns None if it ended cleanly, else what went wrong (for the launcher to show):
        a process that needed SIGKILL or died by another signal skipped its DDS cleanup and
        may have left shared-memory segments in /dev/shm.
        """
        problem = None
        try:
            self.proc.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            problem = 'did not stop after SIGINT'
            self.proc.terminate()
            try:
                self.proc.wait(3.0)
            except subprocess.TimeoutExpired:
                problem += ', nor 3 s after SIGTERM; killed'
                self.proc.kill()        # last resort; may leave /dev/shm segments
                self.proc.wait()
        code = self.proc.returncode
        # 0: stopped; 2: refused its parameters (reported as it happened); -SIGINT: stopped
        # while still importing, before it installed its handler (and had no DDS yet).
        if problem is None and code not in (0, EXIT_BAD_INPUT, -signal.SIGINT) \
                and self.was_running:
            problem = (f'died by signal {-code}' if code < 0 else f'ended with code {code}') \
                + ' while stopping'
        self.log.close()
        return problem
