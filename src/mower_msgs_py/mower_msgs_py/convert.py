"""Standard messages <-> plain values (floats, integer nanoseconds), once, at the edge.

Times are integer nanoseconds everywhere (``dt = (t1 - t0) * 1e-9``), so the nodes form
exactly the ``dt`` the offline simulator forms. Headings travel as quaternions; this module
takes and gives the quaternion's ``(z, w)`` and the nodes convert with the core's
``quaternion_from_yaw`` / ``yaw_from_quaternion``, the very functions the offline simulator
applies (so both decode to the same bits). This package depends on ROS only; ``mower_control``
and ``mower_sim`` depend on it.
"""

from __future__ import annotations

import struct
from array import array
from typing import Any, Iterable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TransformStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, NavSatFix, NavSatStatus
from tf2_msgs.msg import TFMessage

from mower_msgs_py.topics import (BASE_FRAME, GNSS_FRAME, IMU_FRAME, JOINTS, ODOM_FRAME,
                                  WHEEL_FRAMES)

NS_PER_S = 1_000_000_000


def to_ns(stamp: Time) -> int:
    """``builtin_interfaces/Time`` -> integer nanoseconds."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def to_stamp(ns: int) -> Time:
    """Integer nanoseconds -> ``builtin_interfaces/Time``."""
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def clock_message(ns: int) -> Clock:
    return Clock(clock=to_stamp(ns))


def odometry(ns: int, x: float, y: float, qz: float, qw: float, v: float = 0.0,
             omega: float = 0.0, frame: str = ODOM_FRAME, child: str = BASE_FRAME) -> Odometry:
    """Planar pose [m, m, quaternion (z, w)] and body twist [m/s, rad/s] as Odometry."""
    msg = Odometry()
    msg.header.stamp = to_stamp(ns)
    msg.header.frame_id = frame
    msg.child_frame_id = child
    msg.pose.pose.position.x = float(x)
    msg.pose.pose.position.y = float(y)
    msg.pose.pose.orientation.z = float(qz)
    msg.pose.pose.orientation.w = float(qw)
    msg.twist.twist.linear.x = float(v)
    msg.twist.twist.angular.z = float(omega)
    return msg


Quaternion = tuple[float, float, float, float]


def transform(ns: int, parent: str, child: str, x: float, y: float, z: float = 0.0,
              qz: float = 0.0, qw: float = 1.0) -> TransformStamped:
    """A planar transform [m, quaternion (z, w)] of ``child`` in ``parent``."""
    msg = TransformStamped()
    msg.header.stamp = to_stamp(ns)
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x = float(x)
    msg.transform.translation.y = float(y)
    msg.transform.translation.z = float(z)
    msg.transform.rotation.z = float(qz)
    msg.transform.rotation.w = float(qw)
    return msg


def pose_transform(msg: Odometry) -> TFMessage:
    """The pose of an Odometry as its transform (``odom`` -> ``base_link``), stamped alike."""
    p = msg.pose.pose
    t = TransformStamped()
    t.header = msg.header
    t.child_frame_id = msg.child_frame_id
    t.transform.translation.x = p.position.x
    t.transform.translation.y = p.position.y
    t.transform.translation.z = p.position.z
    t.transform.rotation = p.orientation
    return TFMessage(transforms=[t])


def robot_frames(ns: int, half_track: float, antenna_x: float, antenna_y: float,
                 imu_x: float = 0.0, imu_y: float = 0.0) -> TFMessage:
    """base_link -> the GNSS antenna, the IMU and each wheel (at its axle, ``half_track``
    [m] either side of base_link, the axle's middle): the robot's static frames."""
    return TFMessage(transforms=[
        transform(ns, BASE_FRAME, GNSS_FRAME, antenna_x, antenna_y),
        transform(ns, BASE_FRAME, IMU_FRAME, imu_x, imu_y),
        transform(ns, BASE_FRAME, WHEEL_FRAMES['left'], 0.0, half_track),
        transform(ns, BASE_FRAME, WHEEL_FRAMES['right'], 0.0, -half_track)])


def pose_of(msg: Odometry) -> tuple[int, float, float, Quaternion, float, float]:
    """``(stamp_ns, x, y, (qx, qy, qz, qw), v, omega)`` of an Odometry message."""
    p = msg.pose.pose
    q = p.orientation
    return (to_ns(msg.header.stamp), p.position.x, p.position.y, (q.x, q.y, q.z, q.w),
            msg.twist.twist.linear.x, msg.twist.twist.angular.z)


def odometry_with_covariance(ns: int, x: float, y: float, qz: float, qw: float, v: float,
                             omega: float, pose_cov: Sequence[float],
                             twist_cov: Sequence[float]) -> Odometry:
    """``odometry`` with its covariances: ``pose_cov`` and ``twist_cov`` are the 36 values
    (row-major 6 x 6 over x, y, z, roll, pitch, yaw) of nav_msgs/Odometry."""
    msg = odometry(ns, x, y, qz, qw, v, omega)
    msg.pose.covariance = array('d', pose_cov)
    msg.twist.covariance = array('d', twist_cov)
    return msg


def position_covariance(msg: Odometry) -> tuple[float, float, float]:
    """``(var_x, cov_xy, var_y)`` [m^2] of an Odometry message's pose covariance."""
    c = msg.pose.covariance
    return c[0], c[1], c[7]


def nav_sat_fix(ns: int, status: int, latitude: float, longitude: float, altitude: float,
                variance: float) -> NavSatFix:
    """A GNSS fix [deg, deg, m] with a diagonal covariance of ``variance`` [m^2] per
    horizontal axis (ENU; up four times that), stamped when it was measured."""
    msg = NavSatFix()
    msg.header.stamp = to_stamp(ns)
    msg.header.frame_id = GNSS_FRAME
    msg.status.status = status
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = latitude, longitude, altitude
    if status == NavSatStatus.STATUS_NO_FIX:
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    else:
        msg.position_covariance = array('d', [variance, 0.0, 0.0, 0.0, variance, 0.0,
                                              0.0, 0.0, 4.0 * variance])
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return msg


def fix_of(msg: NavSatFix) -> tuple[int, int, float, float, float, float, float, float, int]:
    """``(stamp_ns, status, latitude, longitude, altitude, var_east, var_north, cov_en,
    covariance_type)`` of a NavSatFix (ENU covariance, row-major)."""
    c = msg.position_covariance
    return (to_ns(msg.header.stamp), msg.status.status, msg.latitude, msg.longitude,
            msg.altitude, c[0], c[4], c[1], msg.position_covariance_type)


def imu_rate(ns: int, rate: float, variance: float) -> Imu:
    """An IMU sample that reports its z gyro [rad/s] (orientation not provided, REP-145:
    ``orientation_covariance[0] = -1``; no accelerometer)."""
    msg = Imu()
    msg.header.stamp = to_stamp(ns)
    msg.header.frame_id = IMU_FRAME
    msg.orientation_covariance[0] = -1.0
    msg.angular_velocity.z = rate
    msg.angular_velocity_covariance[8] = variance
    msg.linear_acceleration_covariance[0] = -1.0
    return msg


def stamp_of_serialised(data: bytes) -> int:
    """The header stamp [ns] of a serialised message that starts with a
    ``std_msgs/Header`` (JointState, Odometry, ...): CDR's 4-byte encapsulation, then
    ``sec`` (int32) and ``nanosec`` (uint32), in the byte order the encapsulation names."""
    order = '<' if data[1] & 1 else '>'
    sec, nanosec = struct.unpack_from(order + 'iI', data, 4)
    return sec * NS_PER_S + nanosec


def set_stamp(stamp: Time, ns: int) -> None:
    """Write integer nanoseconds into an existing ``builtin_interfaces/Time``."""
    stamp.sec, stamp.nanosec = divmod(ns, NS_PER_S)


def joint_state(ns: int, names: Iterable[str], position: Sequence[float] = (),
                velocity: Sequence[float] = (), effort: Sequence[float] = ()) -> JointState:
    """A JointState built on the per-step path: the values go in as ``array('d')``, which the
    message takes without checking element by element (a third less time than lists)."""
    msg = JointState()
    set_stamp(msg.header.stamp, ns)
    msg.name = list(names)
    if position:
        msg.position = array('d', position)
    if velocity:
        msg.velocity = array('d', velocity)
    if effort:
        msg.effort = array('d', effort)
    return msg


def wheel_joint_states(ns: int, angles: Sequence[float], speeds: Sequence[float],
                       applied: Sequence[float] = ()) -> JointState:
    """Encoder sample: wheel angles [rad] and speeds [rad/s], left then right; ``applied``
    (optional, in ``effort``): the voltages [V] the driver held over the period that ended
    with this sample."""
    return joint_state(ns, (JOINTS['left'], JOINTS['right']), angles, speeds, applied)


def wheel_setpoints(ns: int, left: float, right: float) -> JointState:
    """Wheel-speed setpoints [rad/s] in ``velocity``."""
    return joint_state(ns, (JOINTS['left'], JOINTS['right']), velocity=(left, right))


def voltage_command(ns: int, wheel: str, volts: float) -> JointState:
    """The voltage [V] of one wheel's motor, in ``effort``; ``ns`` is the answered stamp."""
    return joint_state(ns, (JOINTS[wheel],), effort=(volts,))


def channels(ns: int, names: Iterable[str], values: Sequence[float]) -> JointState:
    """Stamped named channels: ``name`` = quantities, ``position`` = their values."""
    return joint_state(ns, names, position=values)


def joint_values(msg: JointState, field: str) -> dict[str, float]:
    """``{joint_name: value}`` of one field (``position``, ``velocity``, ``effort``)."""
    values = getattr(msg, field)
    return dict(zip(msg.name, values))


def twist_stamped(ns: int, v: float, omega: float, frame: str = BASE_FRAME) -> TwistStamped:
    msg = TwistStamped()
    msg.header.stamp = to_stamp(ns)
    msg.header.frame_id = frame
    msg.twist.linear.x = float(v)
    msg.twist.angular.z = float(omega)
    return msg


def path_message(ns: int, poses: Iterable[tuple[float, float, float, float]],
                 frame: str = ODOM_FRAME) -> Path:
    """``nav_msgs/Path`` from rows ``(x, y, qz, qw)``."""
    msg = Path()
    msg.header.stamp = to_stamp(ns)
    msg.header.frame_id = frame
    for x, y, qz, qw in poses:
        p = PoseStamped()
        p.header = msg.header
        p.pose.position.x = float(x)
        p.pose.position.y = float(y)
        p.pose.orientation.z = float(qz)
        p.pose.orientation.w = float(qw)
        msg.poses.append(p)
    return msg


def line_markers(ns: int, strips: Iterable[tuple[str, int, Sequence[tuple[float, float]],
                                                 tuple[float, float, float, float], float]],
                 frame: str = ODOM_FRAME) -> Any:
    """``visualization_msgs/MarkerArray`` of LINE_STRIP markers, from rows
    ``(namespace, id, points (x, y), colour (r, g, b, a), width [m])``."""
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, MarkerArray
    out = MarkerArray()
    for namespace, ident, points, (r, g, b, a), width in strips:
        m = Marker()
        m.header.stamp = to_stamp(ns)
        m.header.frame_id = frame
        m.ns, m.id = namespace, ident
        m.type, m.action = Marker.LINE_STRIP, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x = float(width)
        m.color = ColorRGBA(r=float(r), g=float(g), b=float(b), a=float(a))
        m.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in points]
        out.markers.append(m)
    return out


Strip = tuple[str, list[tuple[float, float]], tuple[float, float, float, float], float]


def marker_strips(msg: Any) -> list[Strip]:
    """``(namespace, points (x, y), colour (r, g, b, a), width [m])`` of each LINE_STRIP of
    a ``visualization_msgs/MarkerArray`` (``line_markers`` read back)."""
    from visualization_msgs.msg import Marker
    out: list[Strip] = []
    for m in msg.markers:
        if m.type == Marker.LINE_STRIP and m.action == Marker.ADD:
            colour = (m.color.r, m.color.g, m.color.b, m.color.a)
            out.append((m.ns, [(p.x, p.y) for p in m.points], colour, m.scale.x))
    return out


def path_points(msg: Path) -> tuple[str, list[tuple[float, float]]]:
    """Frame and ``(x, y)`` of each pose of a ``nav_msgs/Path``."""
    return msg.header.frame_id, [(p.pose.position.x, p.pose.position.y) for p in msg.poses]
