"""``kinematic_controller``: odometry + reference -> wheel-speed setpoints (eqs. (28)-(35), (7)).

Event-driven on ``odom``: each pose is answered by one ``wheel_speed_setpoints`` message stamped
with the pose's stamp, plus ``cmd_vel`` and ``tracking_error``; ``dt`` comes from the stamps.
The reference used is the one stamped like the pose (``synchronous``, lockstep simulation:
wait for it) or the newest one not later than the pose (hardware).

Fail-safe (README, "Faults"): a non-finite or impossible pose is refused and counted; a
reference older than ``reference_timeout`` gives zero setpoints; no pose for ``odom_timeout``
(wall clock) publishes zero setpoints; a position error beyond ``max_tracking_error`` aborts
the mission: zero setpoints from then on and the reason on ``mission_aborted``.
"""

from __future__ import annotations

import math
import time

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from mower_control.geometry import yaw_from_quaternion
from mower_control.guards import FeedbackGuard, is_stale
from mower_control.kinematic_controller import KinematicController
from mower_control.references import reference_ahead
from mower_control.node_settings import KinematicNodeSettings, controller_groups
from mower_control.nodes.parameter_set import ParameterSet
from mower_control.supervisors import Deferred, ReferenceBuffer, tracking_abort
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.node_main import spin_node
from mower_msgs_py.nodes.transport import RosTransport


class KinematicControllerNode(Node):
    """Outer loop: position law, desired heading, attitude law, wheel mapping."""

    def __init__(self, transport=None, **kwargs) -> None:
        super().__init__('kinematic_controller', **kwargs)
        self.transport = transport or RosTransport()
        self.params = ParameterSet(self, controller_groups()['kinematic_controller'],
                                   self.on_params)
        self.controller = KinematicController(self.params.current['law'])
        self.synchronous = self.settings.synchronous
        self.guard = FeedbackGuard(self.settings.max_position, 0)
        self.references = ReferenceBuffer()
        self.last_odom_ns: int | None = None
        self.last_odom_wall = time.monotonic()
        self.odom_lost = False
        self.last_messages = None
        self.waiting: Deferred[tuple[float, float, float]] = Deferred()  # a pose (x, y, yaw)
        self.aborted: str | None = None
        self.stale_references = 0
        self.reference_stale = False
        self.last_error = (0.0, 0.0, 0.0)
        self.rate = diagnostics.RateMeter()
        self.pub_setpoints = self.transport.publisher(self, JointState, topics.WHEEL_SETPOINTS)
        self.pub_cmd_vel = self.transport.observer(self, TwistStamped, topics.CMD_VEL)
        self.pub_error = self.transport.observer(self, JointState, topics.TRACKING_ERROR)
        self.pub_aborted = self.transport.publisher(self, String, topics.MISSION_ABORTED)
        self.transport.subscribe(self, Odometry, topics.ODOM, self.on_odom)
        self.transport.subscribe(self, Odometry, topics.REFERENCE, self.on_reference)
        self.create_timer(0.05, self.watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.diagnostics = diagnostics.Diagnostics(self, self.report)
        law = self.params.current['law']
        self.get_logger().info(f'kinematic controller: a = ({law.x_speed_gain}, '
                               f'{law.y_speed_gain}) m/s, b = ({law.x_error_gain}, '
                               f'{law.y_error_gain}) 1/m, {law.heading_switch} switch')

    @property
    def settings(self) -> KinematicNodeSettings:
        return self.params.current['node']

    def on_params(self, key, value) -> None:
        if key == 'law':
            self.controller.set_params(value)

    def on_reference(self, msg: Odometry) -> None:
        stamp, x, y, q, v, omega = convert.pose_of(msg)
        if not all(math.isfinite(c) for c in (x, y, v, omega, *q)):
            self.guard.refused['reference_non_finite'] += 1
            return
        self.references.add(stamp, (x, y, yaw_from_quaternion(*q), v, omega))
        if self.waiting.holds(stamp):
            _, pose = self.waiting.take()
            self.compute(stamp, *pose)

    def on_odom(self, msg: Odometry) -> None:
        stamp, x, y, q, _, _ = convert.pose_of(msg)
        if stamp == self.last_odom_ns and self.last_messages is not None:
            self.publish(self.last_messages)     # a re-sent pose: answer it again
            return
        if self.waiting.holds(stamp):
            return                  # re-sent while its reference is awaited: still waiting
        reason = self.guard.check(stamp, x, y, *q)
        if reason is not None:
            self.get_logger().warn(f'pose refused ({reason}): ({x!r}, {y!r}), stamp {stamp}',
                                   throttle_duration_sec=1.0)
            return
        self.last_odom_wall = time.monotonic()
        self.odom_lost = False
        yaw = yaw_from_quaternion(*q)
        if self.synchronous and stamp not in self.references:
            self.waiting.hold(stamp, (x, y, yaw), time.monotonic())
            return
        self.compute(stamp, x, y, yaw)

    def watchdog(self) -> None:
        now = time.monotonic()
        if self.waiting.expired(now, self.settings.sync_timeout):
            stamp, pose = self.waiting.take()
            self.get_logger().warn(f'reference for t = {stamp * 1e-9:.3f} s did not '
                                   'arrive; using the newest')
            self.compute(stamp, *pose)
        if not self.odom_lost and self.last_odom_ns is not None and \
                is_stale(int((now - self.last_odom_wall) * 1e9), self.settings.odom_timeout):
            self.odom_lost = True
            self.get_logger().error(f'no pose for {self.settings.odom_timeout} s: zero '
                                    'setpoints')
            self.publish_zero(self.get_clock().now().nanoseconds)
            self.controller.reset()
            self.last_odom_ns = None

    def compute(self, stamp: int, x: float, y: float, yaw: float) -> None:
        found = self.references.for_pose(stamp)
        if found is None:
            return                           # no reference yet: nothing to track
        ref_ns, ref = found
        if self.aborted:
            self.publish_zero(stamp)
            return
        if is_stale(stamp - ref_ns, self.settings.reference_timeout):
            self.stale_references += 1
            self.reference_stale = True
            self.get_logger().warn('reference stale: zero setpoints',
                                   throttle_duration_sec=1.0)
            self.publish_zero(stamp)
            return
        self.reference_stale = False
        dt = 0.0 if self.last_odom_ns is None else (stamp - self.last_odom_ns) * 1e-9
        self.last_odom_ns = stamp
        # The reference at the pose's time: the matching sample (lockstep), else the newest
        # earlier one carried forward by its feed-forward twist.
        x_ref, y_ref, yaw_ref = reference_ahead(*ref, (stamp - ref_ns) * 1e-9)
        out = self.controller.step(x, y, yaw, x_ref, y_ref, yaw_ref, ref[3], dt)
        self.last_error = (out.x_error, out.y_error, out.heading_error)
        reason = tracking_abort(out.x_error, out.y_error, self.settings.max_tracking_error)
        if reason is not None:
            self.abort(f'{reason} at t = {stamp * 1e-9:.2f} s')
            self.publish_zero(stamp)
            return
        if not all(math.isfinite(c) for c in out):
            self.guard.refused['non_finite_output'] += 1
            self.controller.reset()
            self.publish_zero(stamp)
            return
        self.rate.tick()
        v, omega = out.linear_speed, out.angular_speed
        self.publish((convert.wheel_setpoints(stamp, out.left_setpoint, out.right_setpoint),
                      (stamp, v, omega),
                      (stamp, topics.TRACKING_CHANNELS,
                       (out.x_error, out.y_error, out.heading_error, out.desired_heading,
                        out.desired_heading_rate, v, omega, out.limit_scale))))

    def abort(self, reason: str) -> None:
        self.aborted = reason
        self.get_logger().error(f'mission aborted: {reason}')
        self.pub_aborted.publish(String(data=reason))

    def publish_zero(self, stamp: int) -> None:
        self.publish((convert.wheel_setpoints(stamp, 0.0, 0.0), (stamp, 0.0, 0.0), None))

    def publish(self, messages) -> None:
        """``(setpoints message, cmd_vel values, tracking-error values or None)``: the
        setpoints now (control path), the others queued for observers."""
        self.last_messages = messages
        setpoints, twist, error = messages
        self.pub_setpoints.publish(setpoints)
        self.pub_cmd_vel.offer(convert.twist_stamped, *twist)
        if error is not None:
            self.pub_error.offer(convert.channels, *error)

    def report(self):
        level, message = diagnostics.OK, 'tracking'
        if self.guard.refused_total:
            level, message = diagnostics.WARN, 'inputs refused'
        if self.reference_stale:
            level, message = diagnostics.WARN, 'reference stale: zero setpoints'
        if self.odom_lost:
            level, message = diagnostics.ERROR, 'no pose: zero setpoints'
        if self.aborted:
            level, message = diagnostics.ERROR, f'mission aborted: {self.aborted}'
        values = {'loop_rate_hz': self.rate.rate(),
                  'input_age_s': time.monotonic() - self.last_odom_wall,
                  'x_error_m': self.last_error[0], 'y_error_m': self.last_error[1],
                  'heading_error_rad': self.last_error[2],
                  'stale_references': self.stale_references,
                  'refused_total': self.guard.refused_total}
        for reason, count in self.guard.refused.items():
            values[f'refused_{reason}'] = count
        return level, message, values


def main(args=None) -> int:
    return spin_node(KinematicControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
