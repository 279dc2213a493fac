"""``hardware_emulator``: a stand-in for the real robot, written apart from ``sim_plant``.

It meets the hardware topic contract (docs/hardware.md) the way a motor driver, an RTK-GNSS
receiver and an IMU would, and shares no code with the simulated plant: its own motor and body
integration (explicit midpoint steps of 0.25 ms), the wall clock, encoders of finite resolution
with noise, stamped on the dot of each period like a hardware timer, with the voltages applied
over that period in ``effort`` (as a driver that knows its PWM duty reports them). Its sensing
is a real robot's, by default:

- ``gnss/fix`` (sensor_msgs/NavSatFix) at 10 Hz: the antenna, 0.2 m ahead of ``base_link``,
  with 1 cm of noise per axis (RTK fixed), arriving 80 ms after it was measured; a float
  episode, an outage (NO_FIX) and a multipath jump can be switched on by parameters;
- ``imu/data`` (sensor_msgs/Imu) at 100 Hz: the yaw rate with 0.005 rad/s of noise and a bias
  of 0.01 rad/s that drifts (a random walk);
- the wheels slip: the body moves 2 % slower than the wheels' speeds say (``slip``);
- the true pose on ``ground_truth/odom`` (for scoring; no controller reads it).

The controllers run against it with their ordinary parameters and the pose estimator
(``mower-launch --no-plant``).
"""

from __future__ import annotations

import functools
import math
import threading
import time
from typing import Any

import numpy as np
import rclpy
import pymap3d
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import Imu, JointState, NavSatFix, NavSatStatus

SUBSTEPS = 4
MOTOR_KEYS = ('resistance', 'inductance', 'inertia', 'emf', 'torque', 'damping')


class HardwareEmulatorNode(Node):
    """Two DC motors, a body, encoders and a positioning system, on the wall clock."""

    def __init__(self, transport: Any = None, **kwargs: Any) -> None:
        """``transport`` is ignored (plain rclpy, as a vendor's driver would be): the class
        can also be hosted in the wheel loop process (``mower_graph --driver
        mower_sim.nodes.hardware_emulator:HardwareEmulatorNode``)."""
        super().__init__('hardware_emulator', **kwargs)
        p = {name: self.declare_parameter(name, value).value for name, value in (
            ('resistance', 2.0), ('inductance', 0.02), ('inertia', 10.1), ('emf', 1.8),
            ('torque', 17.2), ('damping', 1.19), ('wheel_radius', 0.1), ('track', 0.3),
            ('encoder_rate', 1000.0), ('encoder_counts', 4096), ('speed_noise', 0.005),
            ('x', 0.6), ('y', 1.0), ('yaw', 0.0), ('seed', 11),
            ('left_factors', [1.0] * 6), ('right_factors', [1.0] * 6),
            ('slip', 0.02),                                # ground speed below wheel speed
            # GNSS (RTK): rate [Hz], latency [s], noise per axis [m], antenna in base_link [m]
            ('gnss_rate', 10.0), ('gnss_latency', 0.08), ('gnss_noise', 0.01),
            ('antenna_x', 0.2), ('antenna_y', 0.0),
            ('datum_latitude', 52.0), ('datum_longitude', 13.0), ('datum_altitude', 40.0),
            # episodes [s] (a duration of 0, a negative time: none)
            ('float_start', 0.0), ('float_duration', 0.0), ('float_noise', 0.3),
            ('outage_start', 0.0), ('outage_duration', 0.0),
            ('multipath_time', -1.0), ('multipath_offset', 1.0),
            # IMU: rate [Hz], gyro noise [rad/s], bias [rad/s], bias walk [rad/s/sqrt(s)]
            ('imu_rate', 100.0), ('gyro_noise', 0.005), ('gyro_bias', 0.01),
            ('gyro_bias_walk', 1e-4))}
        self.p = p
        # Each wheel's motor: the shared constants times its factors (resistance, inductance,
        # inertia, emf, torque, damping), so a test can make the wheels differ by known amounts.
        self.motor = []
        for side in ('left', 'right'):
            factors = [float(f) for f in p[f'{side}_factors']]
            if len(factors) != len(MOTOR_KEYS) or not all(math.isfinite(f) and f > 0.0
                                                          for f in factors):
                raise ValueError(f'{side}_factors = {factors}: six positive numbers, the '
                                 f'factors of {", ".join(MOTOR_KEYS)}')
            self.motor.append({k: p[k] * f for k, f in zip(MOTOR_KEYS, factors)})
        self.rng = np.random.default_rng(p['seed'])
        # state: currents [A], speeds [rad/s], angles [rad], pose [m, m, rad]
        self.i = [0.0, 0.0]
        self.w = [0.0, 0.0]
        self.angle = [0.0, 0.0]
        self.pose = [p['x'], p['y'], p['yaw']]
        self.u = [0.0, 0.0]
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_joints = self.create_publisher(JointState, 'joint_states',
                                                qos_profile_sensor_data)
        self.pub_fix = self.create_publisher(NavSatFix, 'gnss/fix', reliable)
        self.pub_imu = self.create_publisher(Imu, 'imu/data', qos_profile_sensor_data)
        self.pub_truth = self.create_publisher(Odometry, 'ground_truth/odom', reliable)
        self.bias = p['gyro_bias']
        for k, wheel in enumerate(('left', 'right')):
            self.create_subscription(JointState, f'{wheel}_wheel/voltage',
                                     functools.partial(self.on_voltage, k), reliable)
        self.pending: list[tuple[int, NavSatFix]] = []
        self.running = True
        self.thread = threading.Thread(target=self.loop, daemon=True)
        self.thread.start()
        self.get_logger().info('hardware emulator: encoders at '
                               f'{p["encoder_rate"]:.0f} Hz, GNSS at {p["gnss_rate"]:.0f} Hz '
                               f'({p["gnss_latency"] * 1e3:.0f} ms late, '
                               f'{p["gnss_noise"] * 100:.1f} cm), IMU at '
                               f'{p["imu_rate"]:.0f} Hz, {p["slip"] * 100:.0f} % slip')

    def on_voltage(self, k: int, msg: JointState) -> None:
        if len(msg.effort) == 1 and math.isfinite(msg.effort[0]):
            self.u[k] = max(-24.0, min(24.0, msg.effort[0]))    # the driver's own clamp

    def derivative(self, i: list[float], w: list[float], theta: float,
                   u: list[float]) -> tuple[list[float], list[float], tuple[float, float, float]]:
        p, m = self.p, self.motor
        di = [(u[k] - m[k]['resistance'] * i[k] - m[k]['emf'] * w[k]) / m[k]['inductance']
              for k in range(2)]
        dw = [(m[k]['torque'] * i[k] - m[k]['damping'] * w[k]) / m[k]['inertia']
              for k in range(2)]
        ground = 1.0 - p['slip']               # the wheels slip on the grass
        v = ground * 0.5 * p['wheel_radius'] * (w[0] + w[1])
        omega = ground * p['wheel_radius'] * (w[1] - w[0]) / p['track']
        return di, dw, (v * math.cos(theta), v * math.sin(theta), omega)

    def integrate(self, dt: float) -> list[float]:
        """Move on by ``dt`` [s] with the newest voltages held; returns those voltages."""
        h = dt / SUBSTEPS
        u = list(self.u)
        for _ in range(SUBSTEPS):                  # explicit midpoint (RK2)
            di, dw, dp = self.derivative(self.i, self.w, self.pose[2], u)
            im = [self.i[k] + 0.5 * h * di[k] for k in range(2)]
            wm = [self.w[k] + 0.5 * h * dw[k] for k in range(2)]
            thm = self.pose[2] + 0.5 * h * dp[2]
            di, dw, dp = self.derivative(im, wm, thm, u)
            for k in range(2):
                self.angle[k] += h * wm[k]
                self.i[k] += h * di[k]
                self.w[k] += h * dw[k]
            for j in range(3):
                self.pose[j] += h * dp[j]
        return u

    def loop(self) -> None:
        p = self.p
        period = 1.0 / p['encoder_rate']
        fix_every = int(round(p['encoder_rate'] / p['gnss_rate']))
        imu_every = int(round(p['encoder_rate'] / p['imu_rate']))
        res = 2 * math.pi / p['encoder_counts']
        start = time.monotonic()
        start_ns = self.get_clock().now().nanoseconds
        period_ns = int(round(period * 1e9))
        k = 0
        while self.running and rclpy.ok():
            k += 1
            delay = start + k * period - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            applied = self.integrate(period)
            now = self.get_clock().now()
            # Stamped when the sample was taken, as a hardware timer samples: every period on
            # the dot, even when this process reads it late.
            taken_ns = start_ns + k * period_ns
            taken = Time(nanoseconds=taken_ns).to_msg()
            msg = JointState()
            msg.header.stamp = taken
            msg.name = ['left_wheel_joint', 'right_wheel_joint']
            msg.position = [round(a / res) * res for a in self.angle]
            msg.velocity = [w + self.rng.normal(0.0, p['speed_noise']) for w in self.w]
            msg.effort = applied        # the voltages held over the period this sample ends
            self.pub_joints.publish(msg)
            if k % imu_every == 0:
                self.pub_imu.publish(self.imu_sample(taken, imu_every * period))
                self.pub_truth.publish(self.true_pose(taken))
            if k % fix_every == 0:
                self.pending.append((now.nanoseconds + int(p['gnss_latency'] * 1e9),
                                     self.fix(taken, k * period)))
            while self.pending and self.pending[0][0] <= now.nanoseconds:
                self.pub_fix.publish(self.pending.pop(0)[1])

    def imu_sample(self, taken: Any, dt: float) -> Imu:
        """The gyro: the body's yaw rate, a drifting bias and white noise [rad/s]."""
        p = self.p
        self.bias += p['gyro_bias_walk'] * math.sqrt(dt) * self.rng.normal()
        omega = (1.0 - p['slip']) * p['wheel_radius'] * (self.w[1] - self.w[0]) / p['track']
        msg = Imu()
        msg.header.stamp = taken
        msg.header.frame_id = 'imu_link'
        msg.orientation_covariance[0] = -1.0            # no orientation (REP-145)
        msg.linear_acceleration_covariance[0] = -1.0
        msg.angular_velocity.z = omega + self.bias + self.rng.normal(0.0, p['gyro_noise'])
        msg.angular_velocity_covariance[8] = p['gyro_noise'] ** 2
        return msg

    def true_pose(self, taken: Any) -> Odometry:
        odom = Odometry()
        odom.header.stamp = taken
        odom.header.frame_id = 'odom'
        odom.child_frame_id = 'base_link'
        odom.pose.pose.position.x = self.pose[0]
        odom.pose.pose.position.y = self.pose[1]
        odom.pose.pose.orientation.z = math.sin(0.5 * self.pose[2])
        odom.pose.pose.orientation.w = math.cos(0.5 * self.pose[2])
        return odom

    def fix(self, taken: Any, t: float) -> NavSatFix:
        """The receiver's fix of the antenna at time ``t`` [s] of the run (its episodes)."""
        p = self.p
        msg = NavSatFix()
        msg.header.stamp = taken
        msg.header.frame_id = 'gnss_link'
        msg.status.service = NavSatStatus.SERVICE_GPS
        if p['outage_duration'] > 0 and p['outage_start'] <= t < p['outage_start'] + \
                p['outage_duration']:
            msg.status.status = NavSatStatus.STATUS_NO_FIX
            msg.latitude = msg.longitude = msg.altitude = math.nan
            msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
            return msg
        std, status = p['gnss_noise'], NavSatStatus.STATUS_GBAS_FIX
        if p['float_duration'] > 0 and p['float_start'] <= t < p['float_start'] + \
                p['float_duration']:
            std, status = p['float_noise'], NavSatStatus.STATUS_FIX
        x, y, yaw = self.pose
        east = x + math.cos(yaw) * p['antenna_x'] - math.sin(yaw) * p['antenna_y']
        north = y + math.sin(yaw) * p['antenna_x'] + math.cos(yaw) * p['antenna_y']
        east += self.rng.normal(0.0, std)
        north += self.rng.normal(0.0, std)
        if p['multipath_time'] >= 0 and abs(t - p['multipath_time']) < 0.5 / p['gnss_rate']:
            east += p['multipath_offset']
        lat, lon, alt = pymap3d.enu2geodetic(east, north, 0.0, p['datum_latitude'],
                                             p['datum_longitude'], p['datum_altitude'])
        msg.status.status = status
        msg.latitude, msg.longitude, msg.altitude = float(lat), float(lon), float(alt)
        var = std * std
        msg.position_covariance = [var, 0.0, 0.0, 0.0, var, 0.0, 0.0, 0.0, 4.0 * var]
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
        return msg

    def destroy_node(self) -> None:
        self.running = False
        self.thread.join(1.0)
        return super().destroy_node()


def main(args: list[str] | None = None) -> int:
    from mower_msgs_py.nodes.node_main import spin_node
    return spin_node(HardwareEmulatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
