"""``trajectory_publisher``: the mowing path and its time-parameterised reference.

Publishes the whole mission once on ``mow_path`` (latched), the reference pose with its
feed-forward twist on ``reference`` at ``kinematic_rate``, and ``mission_complete`` (latched:
false, then true once the reference has come to rest at the end of the path).

With ``use_sim_time`` the reference is sampled at every ``/clock`` time that is a multiple of
the period, stamped with that time, so a lockstep run samples exactly the times the offline
simulator samples. Without it a wall-clock timer drives it, time 0 being the first tick.
"""

from __future__ import annotations

import math
from typing import Any

from nav_msgs.msg import Odometry, Path as PathMsg
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Bool

from mower_control.geometry import quaternion_from_yaw
from mower_control.node_settings import TrajectoryNodeSettings, controller_groups
from mower_control.nodes.parameter_set import ParameterSet
from mower_control.references import build_path, reference_at
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.node_main import spin_node
from mower_msgs_py.nodes.transport import RosTransport


class TrajectoryPublisherNode(Node):
    """Reference generator of the mission."""

    def __init__(self, transport: Any = None, **kwargs: Any) -> None:
        super().__init__('trajectory_publisher', **kwargs)
        self.transport = transport or RosTransport()
        self.params = ParameterSet(self, controller_groups()['trajectory_publisher'])
        settings: TrajectoryNodeSettings = self.params.current['node']
        self.path = build_path(self.params.current['path'])
        self.period_ns = int(round(1e9 / settings.kinematic_rate))
        self.pub_ref = self.transport.publisher(self, Odometry, topics.REFERENCE)
        self.pub_path = self.transport.publisher(self, PathMsg, topics.MOW_PATH)
        self.pub_done = self.transport.publisher(self, Bool, topics.MISSION_COMPLETE)
        self.complete = False
        self.pub_done.publish(Bool(data=False))
        self.pub_path.publish(self._path_message(settings.path_sample_spacing))
        self.wall_start_ns: int | None = None
        if self.get_parameter('use_sim_time').value:
            self.transport.subscribe(self, ClockMsg, topics.CLOCK, self.on_clock, 10)
        else:
            self.steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(self.period_ns * 1e-9, self.on_wall_tick, clock=self.steady)
        self.published = 0
        self.last_t = 0.0
        self.diagnostics = diagnostics.Diagnostics(self, self.report)
        length = f'{self.path.length:.2f} m' if math.isfinite(self.path.length) else 'endless'
        self.get_logger().info(f'{self.params.current["path"].path}: {length}, '
                               f'{self.path.duration:.1f} s')

    def _path_message(self, spacing: float) -> PathMsg:
        duration = self.path.duration if math.isfinite(self.path.duration) else \
            2 * math.pi / max(self.params.current['path'].circle.angular_rate, 1e-9)
        speed = max(float(self.path.phases[:, 2].max()), 1e-6)
        count = max(2, int(duration * speed / spacing) + 1)
        poses = []
        for i in range(count):
            r = reference_at(self.path.segments, self.path.phases, duration * i / (count - 1))
            poses.append((r.x, r.y, *quaternion_from_yaw(r.yaw)))
        return convert.path_message(0, poses)

    def on_clock(self, msg: ClockMsg) -> None:
        ns = convert.to_ns(msg.clock)
        if ns % self.period_ns == 0:
            self.publish_at(ns, ns)

    def on_wall_tick(self) -> None:
        now = self.steady.now().nanoseconds
        if self.wall_start_ns is None:
            self.wall_start_ns = now
        self.publish_at(now - self.wall_start_ns, self.get_clock().now().nanoseconds)

    def publish_at(self, ns: int, stamp_ns: int) -> None:
        """Publish the reference at mission time ``ns``, stamped ``stamp_ns``."""
        t = ns * 1e-9
        r = reference_at(self.path.segments, self.path.phases, t)
        qz, qw = quaternion_from_yaw(r.yaw)
        self.pub_ref.publish(convert.odometry(stamp_ns, r.x, r.y, qz, qw, r.speed, r.yaw_rate))
        self.published += 1
        self.last_t = t
        if not self.complete and t >= self.path.duration:
            self.complete = True
            self.pub_done.publish(Bool(data=True))
            self.get_logger().info(f'mission complete at t = {t:.2f} s')

    def report(self) -> tuple[int, str, dict[str, Any]]:
        t = self.last_t
        message = 'mission complete' if self.complete else f'reference at t = {t:.2f} s'
        return diagnostics.OK, message, {'references_published': self.published,
                                         'mission_time_s': t,
                                         'mission_duration_s': self.path.duration}


def main(args: list[str] | None = None) -> int:
    return spin_node(TrajectoryPublisherNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
