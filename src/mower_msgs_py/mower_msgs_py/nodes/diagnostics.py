"""``/diagnostics`` from every node (diagnostic_msgs/DiagnosticArray), about once a second.

A node gives a function returning ``(level, message, values)``; ``values`` is a mapping of
names to numbers or strings (units in the names: ``input_age_s``); ``level`` is a
``mower_msgs_py.levels.Level`` (OK, WARN, ERROR: DiagnosticStatus's values). For a node with a
transport, the counts of its observer outbox are added (``observer_samples_dropped``,
``observer_publish_failures``).
"""

from __future__ import annotations

from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from mower_msgs_py.convert import set_stamp
from mower_msgs_py.levels import Level

OK, WARN, ERROR = Level.OK, Level.WARN, Level.ERROR
TOPIC = '/diagnostics'
PERIOD_S = 1.0


def _text(value: Any) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)


class Diagnostics:
    """Publishes one DiagnosticStatus for ``node`` every ``PERIOD_S`` of wall time.

    Stamped in the node's own time: its clock (sim time in a simulation), or ``now_ns`` where
    the node is the clock itself (the simulated plant's time is its step).
    """

    def __init__(self, node: Node, report: Callable[[], tuple[Level, str, dict]],
                 period: float = PERIOD_S, now_ns: Callable[[], int] | None = None) -> None:
        self._node = node
        self._report = report
        self._now_ns = now_ns
        self.failures = 0
        self._pub = node.create_publisher(DiagnosticArray, TOPIC, 10)
        self._timer = node.create_timer(period, self.publish,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self) -> None:
        level, message, values = self._report()
        transport = getattr(self._node, 'transport', None)
        if transport is not None:          # what the node's outbox could not send
            outbox = transport.outbox
            counts = outbox.counts(self._node.get_fully_qualified_name())
            values = {**values, **counts}
            if counts['observer_publish_failures'] and level == OK:
                level, message = WARN, f'{message}; observer publish failed: ' \
                    f'{outbox.last_error}'
        status = DiagnosticStatus(
            level=Level(level).wire(), name=self._node.get_fully_qualified_name(), message=message,
            hardware_id=self._node.get_fully_qualified_name(),
            values=[KeyValue(key=k, value=_text(v)) for k, v in values.items()])
        msg = DiagnosticArray(status=[status])
        if self._now_ns is None:
            msg.header.stamp = self._node.get_clock().now().to_msg()
        else:
            set_stamp(msg.header.stamp, self._now_ns())
        try:
            self._pub.publish(msg)
        except Exception as err:       # noqa: B902 - diagnostics never stop a node
            self.failures += 1
            self._node.get_logger().warn(f'diagnostics not published: {err}',
                                         throttle_duration_sec=10.0)


class RateMeter:
    """Events per second over the last diagnostics period (wall clock)."""

    def __init__(self) -> None:
        self._count = 0
        self._since = Clock(clock_type=ClockType.STEADY_TIME)
        self._t0 = self._since.now().nanoseconds

    def tick(self) -> None:
        self._count += 1

    def rate(self) -> float:
        now = self._since.now().nanoseconds
        rate = self._count / max((now - self._t0) * 1e-9, 1e-9)
        self._count, self._t0 = 0, now
        return rate
