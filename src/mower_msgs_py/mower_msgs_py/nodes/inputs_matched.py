"""A node's report on ``inputs_matched``: how many writers each of its control-input readers
is matched to (``topics.CONTROL_INPUTS``; the topic is described in ``mower_msgs_py.topics``).

DDS discovery is pairwise: a reader matches a writer when its own participant has discovered
that writer, whatever the rest of the graph has seen. Only the reader's node knows, so each
node says it, once per change (an event of its subscription, never a poll), on a latched topic
that a launcher joining late still reads. ``mower_sim.nodes.monitor.Monitor.unwired`` reads
the reports and holds the start of a realtime run until every control input is matched.
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from mower_msgs_py import topics
from mower_msgs_py.nodes.qos import profile


class InputsMatched:
    """The report of one node; ``events(topic)`` gives the callbacks of a reader of it."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._counts: dict[str, int] = {}
        self._pub = node.create_publisher(DiagnosticStatus, topics.INPUTS_MATCHED,
                                          profile(topics.INPUTS_MATCHED))

    def events(self, topic: str) -> SubscriptionEventCallbacks:
        """Event callbacks for a new reader of ``topic`` (reported unmatched until matched)."""
        name = self._node.resolve_topic_name(topic)
        self._counts[name] = 0
        self._publish()

        def on_matched(info: Any) -> None:
            self._counts[name] = int(info.current_count)
            self._publish()
        return SubscriptionEventCallbacks(matched=on_matched)

    def _publish(self) -> None:
        self._pub.publish(DiagnosticStatus(
            name=self._node.get_name(),
            values=[KeyValue(key=k, value=str(n)) for k, n in sorted(self._counts.items())]))


def read(msg: DiagnosticStatus) -> tuple[str, dict[str, int]]:
    """``(node name, {resolved topic: writers matched})`` of a report."""
    return msg.name, {kv.key: int(kv.value) for kv in msg.values}
