"""``trajectory_publisher``: the mowing path and its time-parameterised reference.

Publishes the whole mission on ``mow_path`` (latched), the reference pose with its
feed-forward twist on ``reference`` at ``kinematic_rate``, ``mission_complete`` (latched:
false, then true once the reference has come to rest at the end of the path), and for a lawn
or an external plan ``lawn_markers`` (latched MarkerArray: boundary, keep-out zones grown by
the robot's half width and clearance, the plan) for RViz and Foxglove.

The circle, the detour and a lawn (``path: lawn``) are planned at start-up. With use_sim_time
the reference is sampled at every ``/clock`` time that is a multiple of the period, stamped
with that time, so a lockstep run samples exactly the times the offline simulator samples.
Without it a wall-clock timer drives it, time 0 being the first tick.

``path: path`` follows external plans: ``nav_msgs/Path`` on ``plan`` (reliable, transient
local: a planner that published once before this node started is heard), or ``plan.file`` at
start. The reference is published at each pose on ``odom``, stamped with it. Until a plan is
accepted it holds the robot where it is (zero speed: no motion). A plan is checked
(``mower_control.paths.plans``: frame, finite, jumps, turn radius, distance from the robot) and
refused with the reason (a log line and ``/diagnostics``), or followed from its point nearest
the robot at the pose it arrives at, replacing the one before.

While a motor controller reports its e-stop latched (``<wheel>_wheel/e_stop_latched``) the
mission pauses: mission time stands and the reference holds its pose with zero twist. On the
reset it resumes at the path's point nearest the robot's pose on ``odom`` (within
``resume_window``), at the path's speed there, as a mission starts
(``mower_control.paths.mission_clock``).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from nav_msgs.msg import Odometry, Path as PathMsg
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Bool
from visualization_msgs.msg import MarkerArray

from mower_control.errors import PathError
from mower_control.geometry import quaternion_from_yaw, yaw_from_quaternion
from mower_control.paths.mission_clock import MissionClock, resume_time
from mower_control.supervision.node_settings import TrajectoryNodeSettings, controller_groups
from mower_control.nodes.parameter_set import ParameterSet
from mower_control.paths.references import ReferencePath, reference_at
from mower_control.paths.trajectory import build_path
from mower_control.supervision.blocks import RobotStop
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.node_main import spin_node
from mower_msgs_py.nodes.transport import RosTransport

# Marker and mow_path poses at most this many (a hectare's plan is kilometres long).
MAX_PATH_POSES = 20000


class TrajectoryPublisherNode(Node):
    """Reference generator of the mission."""

    def __init__(self, transport: Any = None, **kwargs: Any) -> None:
        super().__init__('trajectory_publisher', **kwargs)
        self.transport = transport or RosTransport()
        self.params = ParameterSet(self, controller_groups()['trajectory_publisher'])
        self.settings: TrajectoryNodeSettings = self.params.current['node']
        self.trajectory = self.params.current['path']
        self.kind = self.trajectory.path
        self.period_ns = int(round(1e9 / self.settings.kinematic_rate))
        self.pub_ref = self.transport.publisher(self, Odometry, topics.REFERENCE)
        self.pub_path = self.transport.publisher(self, PathMsg, topics.MOW_PATH)
        self.pub_done = self.transport.publisher(self, Bool, topics.MISSION_COMPLETE)
        self.pub_markers = self.transport.publisher(self, MarkerArray, topics.LAWN_MARKERS)
        self.complete = False
        self.pub_done.publish(Bool(data=False))
        self.published = 0
        self.last_t = 0.0
        self.path: ReferencePath | None = None
        self.t0_ns = 0                         # mission time 0 of the current path
        # External plans: received, accepted, refused, the one waiting for a pose.
        self.plans = {'received': 0, 'accepted': 0, 'refused': 0}
        self.refusal = ''
        self.pending: np.ndarray | None = None
        self.hold: tuple[float, float, float] | None = None
        self.speed = 0.0                       # reference speed now (a new plan starts at it)
        self.mission = MissionClock()
        self.robot_stop = RobotStop()
        self.clock_ns = 0                      # the newest time the mission was sampled at
        self.pose: tuple[float, float] | None = None     # the robot's, for a resume
        for wheel in topics.WHEELS:
            self.transport.subscribe(self, Bool, topics.e_stop_latched_topic(wheel),
                                     functools.partial(self.on_latched, wheel))
        self.transport.subscribe(self, Odometry, topics.ODOM, self.on_odom)
        if self.kind == 'path':
            self.transport.subscribe(self, PathMsg, topics.PLAN, self.on_plan)
            if self.trajectory.plan.file:
                from mower_msgs_py.plan_files import read_plan_file
                self.plans['received'] += 1
                self.pending = read_plan_file(self.trajectory.plan.file)
            self.get_logger().info('path: waiting for a plan on '
                                   f'{self.resolve_topic_name(topics.PLAN)}')
        else:
            self.path = build_path(self.trajectory)
            self._publish_path()
            if self.get_parameter('use_sim_time').value:
                self.transport.subscribe(self, ClockMsg, topics.CLOCK, self.on_clock, 10)
            else:
                self.steady = Clock(clock_type=ClockType.STEADY_TIME)
                self.wall_start_ns: int | None = None
                self.create_timer(self.period_ns * 1e-9, self.on_wall_tick, clock=self.steady)
            length = f'{self.path.length:.2f} m' if math.isfinite(self.path.length) else \
                'endless'
            self.get_logger().info(f'{self.kind}: {length}, {self.path.duration:.1f} s')
        self.diagnostics = diagnostics.Diagnostics(self, self.report)

    # -- the path and its markers ---------------------------------------------------------
    def _publish_path(self, stamp_ns: int = 0) -> None:
        assert self.path is not None
        path = self.path
        duration = path.duration if math.isfinite(path.duration) else \
            2 * math.pi / max(self.trajectory.circle.angular_rate, 1e-9)
        speed = max(float(path.phases[:, 2].max()), 1e-6)
        count = max(2, min(MAX_PATH_POSES, int(duration * speed /
                                               self.settings.path_sample_spacing) + 1))
        samples = [reference_at(path.segments, path.phases, duration * i / (count - 1))
                   for i in range(count)]
        self.pub_path.publish(convert.path_message(
            stamp_ns, [(r.x, r.y, *quaternion_from_yaw(r.yaw)) for r in samples]))
        if self.kind in ('lawn', 'path'):
            strips = [('plan', 0, [(r.x, r.y) for r in samples], (0.2, 0.4, 0.8, 1.0), 0.02)]
            if self.kind == 'lawn':
                strips += self._lawn_strips()
            self.pub_markers.publish(convert.line_markers(stamp_ns, strips))

    def _lawn_strips(self) -> list[tuple]:
        from mower_control.paths.lawn import plan_lawn
        plan = plan_lawn(self.trajectory.lawn, 0.5 * self.trajectory.track_width)
        strips: list[tuple] = [('lawn', 0, list(plan.lawn.exterior.coords), (0, 0, 0, 1), 0.05)]
        for k, zone in enumerate(plan.keep_outs):
            strips.append(('keep_outs', k, list(zone.exterior.coords), (0.8, 0.1, 0.1, 1), 0.05))
        for k, ring in enumerate(plan.free.interiors):
            strips.append(('inflated_keep_outs', k, list(ring.coords), (0.8, 0.5, 0.1, 1), 0.02))
        strips.append(('free_space', 0, list(plan.free.exterior.coords), (0.1, 0.6, 0.1, 1), 0.02))
        return strips

    # -- the circle, the detour, a lawn: sampled on the clock ------------------------------
    def on_clock(self, msg: ClockMsg) -> None:
        ns = convert.to_ns(msg.clock)
        if ns % self.period_ns == 0:
            self.publish_at(ns, ns)

    def on_wall_tick(self) -> None:
        now = self.steady.now().nanoseconds
        if self.wall_start_ns is None:
            self.wall_start_ns = now
        self.publish_at(now - self.wall_start_ns, self.get_clock().now().nanoseconds)

    def on_latched(self, wheel: str, msg: Bool) -> None:
        """A motor controller's e-stop latch: the mission pauses while any one holds."""
        if not self.robot_stop.set(wheel, bool(msg.data)):
            return
        if self.robot_stop.stopped:
            self.mission.stop(self.clock_ns)
            t = (self.mission.at(self.clock_ns) - self.t0_ns) * 1e-9
            self.get_logger().warn(f'robot e-stopped: mission paused at t = {t:.2f} s')
        else:
            self._resume()

    def _resume(self) -> None:
        """The mission goes on from the path's point nearest the robot."""
        stopped = self.mission.stopped_at
        if stopped is None or self.path is None or self.pose is None:
            self.mission.resume(self.clock_ns)
            self.get_logger().info('e-stop reset: mission resumes')
            return
        t0 = (stopped - self.t0_ns) * 1e-9
        t = resume_time(self.path, t0, *self.pose, self.settings.resume_window)
        self.mission.resume(self.clock_ns, stopped + int(round((t - t0) * 1e9)))
        self.get_logger().info(f'e-stop reset: mission resumes at t = {t:.2f} s, the path\'s '
                               f'point nearest the robot (it stopped at t = {t0:.2f} s)')

    def publish_at(self, clock_ns: int, stamp_ns: int, t0_ns: int = 0) -> None:
        """Publish the reference at the mission time of clock time ``clock_ns`` (less
        ``t0_ns``, the mission time the path started at), stamped ``stamp_ns``."""
        assert self.path is not None
        self.clock_ns = clock_ns
        t = (self.mission.at(clock_ns) - t0_ns) * 1e-9
        r = reference_at(self.path.segments, self.path.phases, t)
        qz, qw = quaternion_from_yaw(r.yaw)
        speed, yaw_rate = (0.0, 0.0) if self.mission.stopped else (r.speed, r.yaw_rate)
        self.pub_ref.publish(convert.odometry(stamp_ns, r.x, r.y, qz, qw, speed, yaw_rate))
        self.published += 1
        self.last_t = t
        self.speed = speed
        if not self.complete and t >= self.path.duration:
            self.complete = True
            self.pub_done.publish(Bool(data=True))
            self.get_logger().info(f'mission complete at t = {t:.2f} s')

    # -- external plans ---------------------------------------------------------------------
    def on_plan(self, msg: PathMsg) -> None:
        self.plans['received'] += 1
        frame, points = convert.path_points(msg)
        expected = self.trajectory.plan.frame_id
        if frame != expected:
            self._refuse(f'plan in frame {frame!r}, not {expected!r}')
            return
        self.pending = np.array(points, dtype=float).reshape(-1, 2)

    def on_odom(self, msg: Odometry) -> None:
        stamp, x, y, q, _, _ = convert.pose_of(msg)
        self.pose = (x, y)
        if self.kind != 'path':
            return                       # only kept for a resume after an e-stop
        self.clock_ns = stamp
        if self.pending is not None:
            self._start_plan(self.pending, stamp, x, y)
            self.pending = None
        if self.path is None:
            if self.hold is None:
                self.hold = (x, y, yaw_from_quaternion(*q))
            hx, hy, hyaw = self.hold
            qz, qw = quaternion_from_yaw(hyaw)
            self.pub_ref.publish(convert.odometry(stamp, hx, hy, qz, qw, 0.0, 0.0))
            self.published += 1
            return
        self.publish_at(stamp, stamp, self.t0_ns)

    def _start_plan(self, points: np.ndarray, stamp: int, x: float, y: float) -> None:
        from mower_control.paths.plans import fit_plan
        try:
            path = fit_plan(points, self.trajectory.plan, 0.5 * self.trajectory.track_width,
                            (x, y), start_speed=self.speed)
        except PathError as err:
            self._refuse(str(err))
            return
        replaced = self.path is not None
        self.path, self.t0_ns, self.hold = path, self.mission.at(stamp), None
        self.plans['accepted'] += 1
        self.refusal = ''
        if self.complete:
            self.complete = False
            self.pub_done.publish(Bool(data=False))
        self._publish_path(stamp)
        self.get_logger().info(f'plan {"replaced" if replaced else "accepted"}: '
                               f'{path.length:.2f} m, {path.duration:.1f} s from '
                               f'({x:.2f}, {y:.2f})')

    def _refuse(self, reason: str) -> None:
        self.plans['refused'] += 1
        self.refusal = reason
        what = 'the current plan goes on' if self.path is not None else 'holding still'
        self.get_logger().error(f'plan refused ({what}): {reason}')

    def report(self) -> tuple[diagnostics.Level, str, dict[str, Any]]:
        t = self.last_t
        level = diagnostics.OK
        if self.kind == 'path' and self.path is None:
            message = 'holding still: no plan yet'
        else:
            message = 'mission complete' if self.complete else f'reference at t = {t:.2f} s'
        if self.refusal:
            level, message = diagnostics.WARN, f'plan refused: {self.refusal}; {message}'
        if self.mission.stopped:
            level, message = diagnostics.WARN, f'robot e-stopped: mission paused; {message}'
        values: dict[str, Any] = {'references_published': self.published, 'mission_time_s': t,
                                  'e_stop_pauses': self.mission.stops,
                                  'mission_duration_s': self.path.duration if self.path
                                  else 0.0}
        if self.kind == 'path':
            values.update({f'plans_{k}': v for k, v in self.plans.items()})
            values['last_refusal'] = self.refusal
        return level, message, values


def main(args: list[str] | None = None) -> int:
    return spin_node(TrajectoryPublisherNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
