"""rclpy ``QoSProfile`` of a topic of the suite, from its plain ``topics.QosSpec``."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from mower_msgs_py import topics


def profile(topic_or_spec: str | topics.QosSpec) -> QoSProfile:
    """The QoS profile of a topic name of ``topics.QOS``, or of a ``QosSpec``."""
    spec = topics.QOS[topic_or_spec] if isinstance(topic_or_spec, str) else topic_or_spec
    return QoSProfile(
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable else
        ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else
        DurabilityPolicy.VOLATILE,
        history=HistoryPolicy.KEEP_ALL if spec.keep_all else HistoryPolicy.KEEP_LAST,
        depth=spec.depth)
