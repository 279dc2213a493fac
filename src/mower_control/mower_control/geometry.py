"""Angles and planar orientation (REP-103: x forward, z up, yaw counter-clockwise)."""

import math

from mower_control._jit import kernel

TWO_PI = 2.0 * math.pi


@kernel
def wrap_to_pi(angle: float) -> float:
    """Wrap ``angle`` [rad] into [-pi, pi)."""
    return angle - TWO_PI * math.floor((angle + math.pi) / TWO_PI)


@kernel
def quaternion_from_yaw(yaw: float) -> tuple[float, float]:
    """Return ``(z, w)`` of the unit quaternion of a rotation by ``yaw`` [rad] about z."""
    half = 0.5 * yaw
    return math.sin(half), math.cos(half)


@kernel
def yaw_from_quaternion(qx: float, qy: float, qz: float, qw: float) -> float:
    """Yaw [rad] in (-pi, pi] of a quaternion (ROS order x, y, z, w)."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


@kernel
def yaw_round_trip(yaw: float) -> float:
    """The yaw a receiver decodes from an ``Odometry`` message that carried ``yaw``.

    The offline simulator passes every heading through this, so its numbers equal those of the
    node graph, where headings travel as quaternions.
    """
    qz, qw = quaternion_from_yaw(yaw)
    return yaw_from_quaternion(0.0, 0.0, qz, qw)
