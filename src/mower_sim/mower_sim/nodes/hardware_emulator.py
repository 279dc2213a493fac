"""``hardware_emulator``: a stand-in for the real robot, written apart from ``sim_plant``.

It meets the hardware topic contract (README, "Hardware") the way a motor driver and a
positioning system would, and shares no code with the simulated plant: its own motor and body
integration (explicit midpoint steps of 0.25 ms), the wall clock, encoders of finite resolution
with noise, stamped on the dot of each period like a hardware timer, with the voltages applied
over that period in ``effort`` (as a driver that knows its PWM duty reports them), and
positioning at 10 Hz that arrives 20 ms after it was measured. The controllers run against it
with their ordinary parameters (``mower-launch --no-plant``).
"""

from __future__ import annotations

import functools
import math
import threading
import time
from typing import Any

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import JointState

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
            ('pose_rate', 10.0), ('pose_latency', 0.02), ('pose_noise', 0.002),
            ('x', 0.6), ('y', 1.0), ('yaw', 0.0), ('seed', 11),
            ('left_factors', [1.0] * 6), ('right_factors', [1.0] * 6))}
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
        self.pub_odom = self.create_publisher(Odometry, 'odom', reliable)
        for k, wheel in enumerate(('left', 'right')):
            self.create_subscription(JointState, f'{wheel}_wheel/voltage',
                                     functools.partial(self.on_voltage, k), reliable)
        self.pending: list[tuple[int, Odometry]] = []
        self.running = True
        self.thread = threading.Thread(target=self.loop, daemon=True)
        self.thread.start()
        self.get_logger().info('hardware emulator: encoders at '
                               f'{p["encoder_rate"]:.0f} Hz, positioning at '
                               f'{p["pose_rate"]:.0f} Hz, {p["pose_latency"] * 1e3:.0f} ms late')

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
        v = 0.5 * p['wheel_radius'] * (w[0] + w[1])
        omega = p['wheel_radius'] * (w[1] - w[0]) / p['track']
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
        pose_every = int(round(p['encoder_rate'] / p['pose_rate']))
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
            taken = Time(nanoseconds=start_ns + k * period_ns).to_msg()
            msg = JointState()
            msg.header.stamp = taken
            msg.name = ['left_wheel_joint', 'right_wheel_joint']
            msg.position = [round(a / res) * res for a in self.angle]
            msg.velocity = [w + self.rng.normal(0.0, p['speed_noise']) for w in self.w]
            msg.effort = applied        # the voltages held over the period this sample ends
            self.pub_joints.publish(msg)
            if k % pose_every == 0:
                odom = Odometry()
                odom.header.stamp = taken                # the time it was measured
                odom.header.frame_id = 'odom'
                odom.child_frame_id = 'base_link'
                odom.pose.pose.position.x = self.pose[0] + self.rng.normal(0, p['pose_noise'])
                odom.pose.pose.position.y = self.pose[1] + self.rng.normal(0, p['pose_noise'])
                odom.pose.pose.orientation.z = math.sin(0.5 * self.pose[2])
                odom.pose.pose.orientation.w = math.cos(0.5 * self.pose[2])
                self.pending.append((now.nanoseconds + int(p['pose_latency'] * 1e9), odom))
            while self.pending and self.pending[0][0] <= now.nanoseconds:
                self.pub_odom.publish(self.pending.pop(0)[1])

    def destroy_node(self) -> None:
        self.running = False
        self.thread.join(1.0)
        return super().destroy_node()


def main(args: list[str] | None = None) -> int:
    from mower_msgs_py.nodes.node_main import spin_node
    return spin_node(HardwareEmulatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
