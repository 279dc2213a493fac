"""How a controller node says what its supervisor decided: logs and diagnostic levels."""

from __future__ import annotations

import math
import time

from rclpy.node import Node

from mower_control.supervisors import ERROR, OK, WARN, Log
from mower_msgs_py.nodes import diagnostics

# A supervisor's status level -> diagnostic_msgs/DiagnosticStatus level.
LEVELS = {OK: diagnostics.OK, WARN: diagnostics.WARN, ERROR: diagnostics.ERROR}


class SupervisorLogger:
    """Logs a supervisor's lines with the node's logger; a kind that repeats, once a second."""

    def __init__(self, node: Node) -> None:
        self._logger = node.get_logger()
        self._last: dict[str, float] = {}       # repeating kind -> when last logged

    def __call__(self, logs: list[Log]) -> None:
        for log in logs:
            if log.repeats:
                now = time.monotonic()
                if now - self._last.get(log.repeats, -math.inf) < 1.0:
                    continue
                self._last[log.repeats] = now
            # One call per severity: rclpy binds a call site to one severity.
            if log.level == ERROR:
                self._logger.error(log.text)
            elif log.level == WARN:
                self._logger.warn(log.text)
            else:
                self._logger.info(log.text)
