"""rosbag2 bags of the suite's topics, written and read with ``rosbags`` (no rclpy).

The bag is what Jazzy's ``ros2 bag record`` writes: a folder with ``metadata.yaml`` and one
MCAP file, CDR-serialised messages, each topic with its publisher's QoS. Besides the topics,
the launcher records ``mower_run`` (std_msgs/String, YAML: scenario, profile, overrides,
duration, pacing), so ``mower-report`` knows the bands and the path a run was scored against.
Bags are read with the suite's one reader, ``mower_msgs_py.bags``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Final

import yaml
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer

from mower_control.geometry import yaw_from_quaternion
from mower_msgs_py.bags import TYPESTORE, message_counts, read_messages, stamp_ns
from mower_sim.records.traces import TraceSet, WHEELS

RUN_TOPIC = 'mower_run'
BAG_VERSION: Final = 9                  # the metadata version Jazzy's rosbag2 writes
ROS_DISTRO: Final = 'jazzy'
_ZERO = QosTime(sec=0, nsec=0)


def bag_qos(reliable: bool, transient_local: bool, keep_all: bool, depth: int) -> Qos:
    """A publisher QoS in rosbags' terms (what ``offered_qos_profiles`` lists)."""
    return Qos(history=QosHistory.KEEP_ALL if keep_all else QosHistory.KEEP_LAST,
               depth=depth,
               reliability=QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               durability=(QosDurability.TRANSIENT_LOCAL if transient_local
                           else QosDurability.VOLATILE),
               deadline=_ZERO, lifespan=_ZERO, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=_ZERO, avoid_ros_namespace_conventions=False)


class BagWriter:
    """Writes serialised messages of several topics into one MCAP bag."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._writer = Writer(self.path, version=BAG_VERSION,
                              storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str, qos: Qos) -> None:
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=[qos])
        self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, data: bytes | memoryview) -> None:
        self._writer.write(self._connections[topic], stamp_ns, bytes(data))
        self.counts[topic] += 1

    def write_run_info(self, topic: str, stamp_ns: int, info: dict) -> None:
        """The run's scenario, profile and overrides, as YAML on ``topic``."""
        msg = TYPESTORE.types['std_msgs/msg/String'](data=yaml.safe_dump(info))
        self.write(topic, stamp_ns, TYPESTORE.serialize_cdr(msg, 'std_msgs/msg/String'))

    def close(self) -> None:
        """Finish the bag. The writer names itself (``rosbags``) as the distribution in
        ``metadata.yaml`` and offers no option for it; the file is then given the one the bag
        is for, as Jazzy's ``ros2 bag record`` writes it (the MCAP file's own copy of the
        metadata keeps the writer's name)."""
        self._writer.close()
        meta = self.path / 'metadata.yaml'
        text = meta.read_text()
        meta.write_text(text.replace('ros_distro: rosbags', f'ros_distro: {ROS_DISTRO}', 1))


def read_bag(path: Path) -> tuple[TraceSet, dict | None, dict[str, int]]:
    """The traces, the run information (if recorded) and the message count per topic
    (``mower_msgs_py.bags``, the suite's one bag reader)."""
    counts = message_counts(path)
    traces = TraceSet()
    info = None
    for topic, _, msg in read_messages(path, _traced):
        name = topic.rsplit('/', 2)
        leaf = name[-1]
        if topic.endswith(RUN_TOPIC):
            info = yaml.safe_load(msg.data)
        elif leaf == 'controller_state':
            traces.add_motor(name[-2][:-len('_wheel')], stamp_ns(msg), msg.position)
        elif leaf == 'tracking_error':
            traces.add_tracking(stamp_ns(msg), msg.position)
        else:
            q = msg.pose.pose.orientation
            traces.add_truth(stamp_ns(msg), msg.pose.pose.position.x,
                             msg.pose.pose.position.y,
                             yaw_from_quaternion(q.x, q.y, q.z, q.w))
    return traces, info, counts


def _traced(topic: str, kind: str) -> bool:
    """The topics ``read_bag`` makes traces of."""
    name = topic.rsplit('/', 2)
    if name[-1] == 'controller_state':
        return len(name) > 1 and name[-2].endswith('_wheel') and \
            name[-2][:-len('_wheel')] in WHEELS
    return topic.endswith(RUN_TOPIC) or name[-1] == 'tracking_error' or \
        topic.endswith('ground_truth/odom')
