"""rosbag2 bags of the suite's topics, written and read with ``rosbags`` (no rclpy).

The bag is what Jazzy's ``ros2 bag record`` writes: a folder with ``metadata.yaml`` and one
MCAP file, CDR-serialised messages, each topic with its publisher's QoS. Besides the topics,
the launcher records ``mower_run`` (std_msgs/String, YAML: scenario, profile, overrides,
duration, pacing), so ``mower-report`` knows the bands and the path a run was scored against.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Final

import yaml
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from mower_control.errors import MowerError
from mower_control.geometry import yaw_from_quaternion
from mower_sim.traces import TraceSet, WHEELS

RUN_TOPIC = 'mower_run'
BAG_VERSION: Final = 9                  # the metadata version Jazzy's rosbag2 writes
ROS_DISTRO: Final = 'jazzy'
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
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


def _stamp(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def read_bag(path: Path) -> tuple[TraceSet, dict | None, dict[str, int]]:
    """The traces, the run information (if recorded) and the message count per topic."""
    path = Path(path)
    if not path.is_dir():
        raise MowerError(f'{path}: no such bag folder')
    if not (path / 'metadata.yaml').is_file():
        raise MowerError(f'{path}: not a rosbag2 bag (no metadata.yaml)')
    try:
        return _read_bag(path)
    except (ReaderError, OSError, KeyError, ValueError) as err:
        raise MowerError(f'{path}: cannot be read as a rosbag2 bag ({err})') from None


def _read_bag(path: Path) -> tuple[TraceSet, dict | None, dict[str, int]]:
    traces = TraceSet()
    info = None
    counts: dict[str, int] = {}
    with Reader(Path(path)) as reader:
        for conn in reader.connections:
            counts[conn.topic] = counts.get(conn.topic, 0) + conn.msgcount
        for conn, _, raw in reader.messages():
            name = conn.topic.rsplit('/', 2)
            leaf = name[-1]
            if conn.topic.endswith(RUN_TOPIC):
                run: Any = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
                info = yaml.safe_load(run.data)
            elif leaf == 'controller_state' and name[-2].endswith('_wheel'):
                wheel = name[-2][:-len('_wheel')]
                if wheel in WHEELS:
                    msg: Any = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
                    traces.add_motor(wheel, _stamp(msg), msg.position)
            elif leaf == 'tracking_error':
                msg = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
                traces.add_tracking(_stamp(msg), msg.position)
            elif conn.topic.endswith('ground_truth/odom'):
                msg = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
                q = msg.pose.pose.orientation
                traces.add_truth(_stamp(msg), msg.pose.pose.position.x,
                                 msg.pose.pose.position.y,
                                 yaw_from_quaternion(q.x, q.y, q.z, q.w))
    return traces, info, counts
