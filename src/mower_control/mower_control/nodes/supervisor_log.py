"""How a controller node logs what its supervisor decided."""

from __future__ import annotations

import math
import time

from rclpy.node import Node

from mower_control.supervision.blocks import ERROR, WARN, Log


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
