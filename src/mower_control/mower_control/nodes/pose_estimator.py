"""``pose_estimator``: wheel encoders, a gyro and GNSS fixes -> ``odom`` (with covariance).

Subscribes to ``joint_states`` (the wheel speeds of (7)), ``imu/data`` (the z gyro) and
``gnss/fix`` (sensor_msgs/NavSatFix, converted to ``odom`` about the datum with pymap3d);
publishes ``odom`` (nav_msgs/Odometry, ``odom`` -> ``base_link``, pose and twist covariance)
at the kinematic rate, stamped with the tick's encoder sample, so the kinematic controller
tracks it as it tracks the simulated plant's pose. The filter and its rules are
``mower_control.estimation`` (``EstimatorSupervisor``); this node unpacks the messages, asks
it, publishes and reports on ``/diagnostics``.
"""

from __future__ import annotations

import time
from typing import Any

from nav_msgs.msg import Odometry
from tf2_msgs.msg import TFMessage
from rclpy.clock import Clock, ClockType
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState, NavSatFix

from mower_control.estimation.estimator import EstimatorParams
from mower_control.estimation.filter import S_OMEGA, S_THETA, S_X, S_Y
from mower_control.supervision.estimator_supervisor import EstimatorSupervisor, Published
from mower_control.geometry import quaternion_from_yaw
from mower_control.supervision.node_settings import EstimatorNodeSettings, controller_groups
from mower_control.nodes.parameter_set import ParameterSet
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.managed import ManagedNode
from mower_msgs_py.nodes.node_main import spin_node
from mower_msgs_py.nodes.transport import RosTransport

# Odometry's 6 x 6 covariances are over (x, y, z, roll, pitch, yaw): the filter's x, y and
# theta go to 0, 1 and 5; z, roll and pitch are the plane's (known: this tiny variance).
_ODOM_INDEX = {S_X: 0, S_Y: 1, S_THETA: 5}
PLANAR_VARIANCE = 1e-9


def pose_covariance(P: Any) -> list[float]:
    """The 36 values of Odometry's pose covariance from the filter's covariance."""
    out = [0.0] * 36
    for i in (2, 3, 4):
        out[i * 7] = PLANAR_VARIANCE
    for a, i in _ODOM_INDEX.items():
        for b, j in _ODOM_INDEX.items():
            out[i * 6 + j] = float(P[a, b])
    return out


def twist_covariance(P: Any) -> list[float]:
    """The 36 values of Odometry's twist covariance: the yaw rate's (the others planar)."""
    out = [0.0] * 36
    for i in (0, 1, 2, 3, 4):
        out[i * 7] = PLANAR_VARIANCE
    out[35] = float(P[S_OMEGA, S_OMEGA])
    return out


class PoseEstimatorNode(ManagedNode):
    """The pose estimator (an EKF of wheel odometry, gyro and GNSS), a managed node
    (``mower_msgs_py.nodes.managed``).

    Configured, it fuses every input whether active or not, so the robot's pose is not lost
    while the controllers are paused; only ``active`` it publishes ``odom`` and ``/tf``.
    """

    def __init__(self, transport: Any = None, **kwargs: Any) -> None:
        super().__init__('pose_estimator', transport or RosTransport(), **kwargs)
        self.bring_up()

    def configure(self) -> None:
        self.params = ParameterSet(self, controller_groups()['pose_estimator'], self.on_params)
        params: EstimatorParams = self.params.current['filter']
        settings: EstimatorNodeSettings = self.params.current['node']
        self.supervisor = EstimatorSupervisor(params, settings)
        self.rate = diagnostics.RateMeter()
        self.pub_odom = self.transport.publisher(self, Odometry, topics.ODOM)
        # Each pose as odom -> base_link on /tf (REP-105), the robot's frames on /tf_static
        # (latched; again when a live change moves the antenna).
        self.pub_tf = self.transport.publisher(self, TFMessage, topics.TF)
        self.pub_tf_static = self.transport.publisher(self, TFMessage, topics.TF_STATIC)
        self.publish_frames(params)
        # Raw (serialised) samples: only a tick's sample, one in ten, is deserialised; the
        # others are told apart by the stamp at the head of their bytes (wheel_ticks).
        self.transport.subscribe(self, JointState, topics.JOINT_STATES, self.on_joint_states,
                                 raw=True)
        self.transport.subscribe(self, Imu, topics.IMU, self.on_imu)
        self.transport.subscribe(self, NavSatFix, topics.GNSS_FIX, self.on_fix)
        self.create_timer(0.05, self.watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'pose estimator: datum ({params.datum_latitude}, {params.datum_longitude}), '
            f'antenna at ({params.antenna_x}, {params.antenna_y}) m, start at '
            f'({params.initial_x}, {params.initial_y}, {params.initial_yaw})')

    def publish_frames(self, params: EstimatorParams) -> None:
        self.pub_tf_static.publish(convert.robot_frames(
            self.get_clock().now().nanoseconds, 0.5 * params.track_width, params.antenna_x,
            params.antenna_y))

    def on_params(self, key: str, value: Any) -> None:
        if key == 'filter':
            self.supervisor.set_params(value)
            self.publish_frames(value)
        elif key == 'node':
            self.supervisor.settings = value

    def on_joint_states(self, msg: JointState | bytes) -> None:
        # Nine samples in ten are no tick's: told apart by the stamp alone, before anything
        # else is unpacked (from DDS the raw bytes, in a composed process the message).
        if isinstance(msg, bytes):
            if not self.supervisor.is_tick_candidate(convert.stamp_of_serialised(msg)):
                return
            msg = deserialize_message(msg, JointState)
        elif not self.supervisor.is_tick_candidate(convert.to_ns(msg.header.stamp)):
            return
        speeds = convert.joint_values(msg, 'velocity')
        left = speeds.get(topics.JOINTS['left'], float('nan'))
        right = speeds.get(topics.JOINTS['right'], float('nan'))
        self.send(self.supervisor.encoders(convert.to_ns(msg.header.stamp), left, right,
                                           time.monotonic()))

    def on_imu(self, msg: Imu) -> None:
        self.send(self.supervisor.gyro(convert.to_ns(msg.header.stamp),
                                       msg.angular_velocity.z))

    def on_fix(self, msg: NavSatFix) -> None:
        self.send(self.supervisor.fix(*convert.fix_of(msg)))

    def watchdog(self) -> None:
        self.send(self.supervisor.watchdog(time.monotonic()))

    def send(self, poses: list[Published]) -> None:
        for p in poses if self.active else ():
            qz, qw = quaternion_from_yaw(p.theta)
            odom = convert.odometry_with_covariance(
                p.stamp, p.x, p.y, qz, qw, p.linear_speed, p.angular_speed,
                pose_covariance(p.covariance), twist_covariance(p.covariance))
            self.pub_odom.publish(odom)
            self.pub_tf.publish(convert.pose_transform(odom))
            self.rate.tick()

    def report(self) -> tuple[diagnostics.Level, str, dict[str, Any]]:
        level, message, values = self.supervisor.status(time.monotonic())
        values['loop_rate_hz'] = self.rate.rate()
        return level, message, values


def main(args: list[str] | None = None) -> int:
    return spin_node(PoseEstimatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
