"""``kinematic_controller``: odometry + reference -> wheel-speed setpoints (eqs. (28)-(35), (7)).

Event-driven on ``odom``: each pose is answered by one ``wheel_speed_setpoints`` message stamped
with the pose's stamp, plus ``cmd_vel`` and ``tracking_error``; ``dt`` comes from the stamps.
The reference used is the one stamped like the pose (``synchronous``, lockstep simulation:
wait for it) or the newest one not later than the pose (hardware).
"""

from __future__ import annotations

import time

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mower_control.geometry import yaw_from_quaternion
from mower_control.kinematic_controller import KinematicController, KinematicParams
from mower_control.node_settings import KinematicNodeSettings
from mower_control.nodes.parameter_set import ParameterSet
from mower_msgs_py import convert, topics
from mower_msgs_py.node_main import spin_node
from mower_msgs_py.transport import RosTransport

KEEP_REFERENCES = 64


class KinematicControllerNode(Node):
    """Outer loop: position law, desired heading, attitude law, wheel mapping."""

    def __init__(self, transport=None, **kwargs) -> None:
        super().__init__('kinematic_controller', **kwargs)
        self.transport = transport or RosTransport()
        self.params = ParameterSet(self, {'law': KinematicParams,
                                          'node': KinematicNodeSettings}, self.on_params)
        self.controller = KinematicController(self.params.current['law'])
        self.synchronous = self.params.current['node'].synchronous
        self.references: dict[int, tuple[float, float, float, float]] = {}
        self.last_odom_ns: int | None = None
        self.last_messages = None
        self.waiting = None          # (stamp, x, y, yaw, since)
        self.pub_setpoints = self.transport.publisher(self, JointState, topics.WHEEL_SETPOINTS)
        self.pub_cmd_vel = self.transport.publisher(self, TwistStamped, topics.CMD_VEL)
        self.pub_error = self.transport.publisher(self, JointState, topics.TRACKING_ERROR)
        self.transport.subscribe(self, Odometry, topics.ODOM, self.on_odom)
        self.transport.subscribe(self, Odometry, topics.REFERENCE, self.on_reference)
        if self.synchronous:
            self.create_timer(0.05, self.check_wait,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        law = self.params.current['law']
        self.get_logger().info(f'kinematic controller: a = ({law.x_speed_gain}, '
                               f'{law.y_speed_gain}) m/s, b = ({law.x_error_gain}, '
                               f'{law.y_error_gain}) 1/m, {law.heading_switch} switch')

    def on_params(self, key, value) -> None:
        if key == 'law':
            self.controller.set_params(value)

    def on_reference(self, msg: Odometry) -> None:
        stamp, x, y, q, v, _ = convert.pose_of(msg)
        self.references[stamp] = (x, y, yaw_from_quaternion(*q), v)
        if len(self.references) > KEEP_REFERENCES:
            del self.references[min(self.references)]
        if self.waiting is not None and self.waiting[0] == stamp:
            pending, self.waiting = self.waiting, None
            self.compute(*pending[:4])

    def on_odom(self, msg: Odometry) -> None:
        stamp, x, y, q, _, _ = convert.pose_of(msg)
        if stamp == self.last_odom_ns and self.last_messages is not None:
            for pub, m in zip((self.pub_setpoints, self.pub_cmd_vel, self.pub_error),
                              self.last_messages):
                pub.publish(m)              # a re-sent pose: answer it again
            return
        yaw = yaw_from_quaternion(*q)
        if self.synchronous and stamp not in self.references:
            self.waiting = (stamp, x, y, yaw, time.monotonic())
            return
        self.compute(stamp, x, y, yaw)

    def check_wait(self) -> None:
        if self.waiting is not None and time.monotonic() - self.waiting[4] > \
                self.params.current['node'].sync_timeout:
            pending, self.waiting = self.waiting, None
            self.get_logger().warn(f'reference for t = {pending[0] * 1e-9:.3f} s did not '
                                   'arrive; using the newest')
            self.compute(*pending[:4])

    def _reference_for(self, stamp: int):
        if stamp in self.references:
            return self.references[stamp]
        older = [s for s in self.references if s <= stamp]
        if older:
            return self.references[max(older)]
        return None

    def compute(self, stamp: int, x: float, y: float, yaw: float) -> None:
        ref = self._reference_for(stamp)
        if ref is None:
            return                           # no reference yet: nothing to track
        dt = 0.0 if self.last_odom_ns is None else (stamp - self.last_odom_ns) * 1e-9
        self.last_odom_ns = stamp
        out = self.controller.step(x, y, yaw, ref[0], ref[1], ref[2], ref[3], dt)
        n_left, n_right, v, omega = out[0], out[1], out[2], out[3]
        messages = (convert.wheel_setpoints(stamp, n_left, n_right),
                    convert.twist_stamped(stamp, v, omega),
                    convert.channels(stamp, topics.TRACKING_CHANNELS,
                                     (out[4], out[5], out[6], out[7], out[8], v, omega,
                                      out[9])))
        self.last_messages = messages
        for pub, m in zip((self.pub_setpoints, self.pub_cmd_vel, self.pub_error), messages):
            pub.publish(m)


def main(args=None) -> int:
    return spin_node(KinematicControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
