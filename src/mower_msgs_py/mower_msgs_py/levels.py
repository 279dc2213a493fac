"""The level of a node's status and of a line it logs, one enum for both (no ROS imports).

The values are diagnostic_msgs/DiagnosticStatus's (OK 0, WARN 1, ERROR 2), so a level goes
onto ``/diagnostics`` as it is (``wire``) and comes back from a received status (``of``). A log
line at ``OK`` reports no problem and is logged as info.
"""

from __future__ import annotations

import enum


class Level(enum.IntEnum):
    OK = 0
    WARN = 1
    ERROR = 2

    def wire(self) -> bytes:
        """The level as DiagnosticStatus.level holds it (one byte)."""
        return bytes([self.value])

    @classmethod
    def of(cls, level: bytes | int) -> Level:
        """The level of a received DiagnosticStatus (a byte; rclpy may give an int)."""
        return cls(level[0] if isinstance(level, (bytes, bytearray)) else int(level))
