"""``kinematic_controller``: odometry + reference -> wheel-speed setpoints (eqs. (28)-(35), (7)).

Event-driven on ``odom``: each pose is answered by one ``wheel_speed_setpoints`` message stamped
with the pose's stamp, plus ``cmd_vel`` and ``tracking_error`` for observers; ``dt`` comes from the
stamps. Which reference a pose is tracked against, and the fail-safe rules (docs/faults.md), are
``KinematicSupervisor``'s (``mower_control/supervision/kinematic_supervisor.py``): this node
unpacks the messages, asks it, and publishes the setpoints, the abort reason, its logs and its
diagnostics.
"""

from __future__ import annotations

import functools
import time
from typing import Any

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from mower_control.estimation.filter import worst_std
from mower_control.geometry import yaw_from_quaternion
from mower_control.supervision.kinematic_supervisor import OK, WARN, Command, KinematicSupervisor
from mower_control.supervision.node_settings import controller_groups
from mower_control.nodes.parameter_set import ParameterSet
from mower_control.nodes.supervisor_log import SupervisorLogger
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.managed import ManagedNode
from mower_msgs_py.nodes.node_main import spin_node
from mower_msgs_py.nodes.transport import RosTransport


class KinematicControllerNode(ManagedNode):
    """Outer loop: position law, desired heading, attitude law, wheel mapping; a managed node
    (``mower_msgs_py.nodes.managed``).

    ``inactive`` it answers no pose (it publishes no setpoints); it still hears the references
    and the e-stop latches. ``deactivate`` sends zero setpoints once and restarts the law;
    ``activate`` tracks from the pose on, as a mission starts.
    """

    def __init__(self, transport: Any = None, **kwargs: Any) -> None:
        super().__init__('kinematic_controller', transport or RosTransport(), **kwargs)
        self.bring_up()

    def configure(self) -> None:
        self.params = ParameterSet(self, controller_groups()['kinematic_controller'],
                                   self.on_params)
        law = self.params.current['law']
        self.supervisor = KinematicSupervisor(law, self.params.current['node'],
                                              time.monotonic())
        self.rate = diagnostics.RateMeter()
        self.log = SupervisorLogger(self)
        self.pub_setpoints = self.transport.publisher(self, JointState, topics.WHEEL_SETPOINTS)
        self.pub_cmd_vel = self.transport.observer(self, TwistStamped, topics.CMD_VEL)
        self.pub_error = self.transport.observer(self, JointState, topics.TRACKING_ERROR)
        self.pub_aborted = self.transport.publisher(self, String, topics.MISSION_ABORTED)
        self.transport.subscribe(self, Odometry, topics.ODOM, self.on_odom)
        self.transport.subscribe(self, Odometry, topics.REFERENCE, self.on_reference)
        for wheel in topics.WHEELS:
            self.transport.subscribe(self, Bool, topics.e_stop_latched_topic(wheel),
                                     functools.partial(self.on_latched, wheel))
        self.create_timer(0.05, self.watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'kinematic controller: a = ({law.x_speed_gain}, '
                               f'{law.y_speed_gain}) m/s, b = ({law.x_error_gain}, '
                               f'{law.y_error_gain}) 1/m, {law.heading_switch} switch')

    def deactivate(self) -> None:
        self.publish(self.supervisor.deactivate(self.get_clock().now().nanoseconds))
        self.send([])

    def on_params(self, key: str, value: Any) -> None:
        if key == 'law':
            self.supervisor.set_law(value)
        elif key == 'node':            # the timeouts and limits that may change at run time
            self.supervisor.settings = value

    # -- inputs -------------------------------------------------------------------------------
    def on_reference(self, msg: Odometry) -> None:
        stamp, x, y, q, v, omega = convert.pose_of(msg)
        self.send(self.supervisor.reference(stamp, (x, y, yaw_from_quaternion(*q), v, omega),
                                            checked=q))

    def on_latched(self, wheel: str, msg: Bool) -> None:
        self.supervisor.e_stop_latched(wheel, bool(msg.data))
        self.send([])

    def on_odom(self, msg: Odometry) -> None:
        if not self.active:
            return                       # inactive: no pose is answered
        stamp, x, y, q, _, _ = convert.pose_of(msg)
        std = worst_std(*convert.position_covariance(msg))
        self.send(self.supervisor.pose(stamp, x, y, yaw_from_quaternion(*q), time.monotonic(),
                                       checked=q, position_std=std))

    def watchdog(self) -> None:
        if not self.active:
            return                       # inactive: no pose is awaited
        self.send(self.supervisor.watchdog(time.monotonic(), self.get_clock().now().nanoseconds))

    # -- outputs ------------------------------------------------------------------------------
    def send(self, commands: list[Command]) -> None:
        """Publish the setpoints now (control path), queue the rest for observers, then say
        an abort and the supervisor's logs (active only)."""
        if self.active:
            self.publish(commands)
        reason = self.supervisor.take_abort()
        if reason is not None:
            self.pub_aborted.publish(String(data=reason))
        self.log(self.supervisor.take_logs())

    def publish(self, commands: list[Command]) -> None:
        for c in commands:
            self.pub_setpoints.publish(convert.wheel_setpoints(c.stamp, c.left, c.right))
            self.pub_cmd_vel.offer(convert.twist_stamped, c.stamp, c.linear_speed,
                                   c.angular_speed)
            if c.tracking is not None:
                self.rate.tick()
                self.pub_error.offer(convert.channels, c.stamp, topics.TRACKING_CHANNELS,
                                     c.tracking)

    def report(self) -> tuple[diagnostics.Level, str, dict[str, Any]]:
        level, message, values = self.supervisor.status(time.monotonic())
        values['loop_rate_hz'] = self.rate.rate()
        if level == OK and values['loop_rate_hz'] == 0.0:    # never OK while nothing runs
            level, message = WARN, 'no pose tracked in the last second'
        return level, message, values


def main(args: list[str] | None = None) -> int:
    return spin_node(KinematicControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
