"""Reading rosbag2 bags of the suite's topics: the one bag reader of every tool (no rclpy).

``rosbags.highlevel.AnyReader`` decodes each message with the definitions the bag carries, so a
bag recorded by Jazzy's ``ros2 bag record`` on a robot reads as one written by
``mower-launch --record`` (``mower_sim.records.bag`` writes those, with ``TYPESTORE``). A bag
that carries no definitions is decoded with Jazzy's. ``mower-report`` (the traces of a run),
``mower-calibrate`` (encoder samples and voltages) and an external plan given as a bag
(``mower_msgs_py.plan_files``) all read through ``read_messages``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Iterator

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from mower_msgs_py.errors import InputFileError

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def _checked(path: str | Path) -> Path:
    path = Path(path)
    if not path.is_dir():
        raise InputFileError(f'{path}: no such bag folder')
    if not (path / 'metadata.yaml').is_file():
        raise InputFileError(f'{path}: not a rosbag2 bag (no metadata.yaml)')
    return path


def _unreadable(path: Path, err: Exception) -> InputFileError:
    return InputFileError(f'{path}: cannot be read as a rosbag2 bag ({err})')


def read_messages(path: str | Path, wanted: Callable[[str, str], bool]
                  ) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log time [ns], message)`` of each message of the bag folder ``path`` on a
    topic ``wanted(topic, message type)`` accepts, in log-time order, decoded. A folder that is
    not a readable bag raises ``InputFileError`` naming it."""
    path = _checked(path)
    try:
        with AnyReader([path], default_typestore=TYPESTORE) as reader:
            connections = [c for c in reader.connections if wanted(c.topic, c.msgtype)]
            for conn, log_time, raw in reader.messages(connections=connections):
                yield conn.topic, int(log_time), reader.deserialize(raw, conn.msgtype)
    except InputFileError:
        raise
    except Exception as err:         # rosbags raises its own errors for a broken bag
        raise _unreadable(path, err) from None


def message_counts(path: str | Path) -> dict[str, int]:
    """How many messages the bag holds per topic (from its index, nothing decoded)."""
    path = _checked(path)
    counts: dict[str, int] = {}
    try:
        with AnyReader([path], default_typestore=TYPESTORE) as reader:
            for conn in reader.connections:
                counts[conn.topic] = counts.get(conn.topic, 0) + conn.msgcount
    except Exception as err:
        raise _unreadable(path, err) from None
    return counts


def stamp_ns(msg: Any) -> int:
    """A message's header stamp in integer nanoseconds."""
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
