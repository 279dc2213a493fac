"""Body twist <-> wheel speeds of the differential drive, eqs. (3)-(7), and speed limits."""

from mower_control._jit import kernel


@kernel
def body_from_wheels(n_left: float, n_right: float, wheel_radius: float,
                     half_track: float) -> tuple[float, float]:
    """Eq. (7): ``(v [m/s], omega [rad/s])`` from the wheel speeds [rad/s].

    ``half_track`` is L, half the distance between the drive wheels [m].
    """
    v = 0.5 * wheel_radius * (n_left + n_right)
    omega = wheel_radius * (n_right - n_left) / (2.0 * half_track)
    return v, omega


@kernel
def wheels_from_body(v: float, omega: float, wheel_radius: float,
                     half_track: float) -> tuple[float, float]:
    """Inverse of (7): wheel speeds ``(n_left, n_right)`` [rad/s] for a body twist."""
    return (v - half_track * omega) / wheel_radius, (v + half_track * omega) / wheel_radius


@kernel
def limited_wheel_speeds(v: float, omega: float, max_speed: float, max_rate: float,
                         max_wheel_speed: float, wheel_radius: float,
                         half_track: float) -> tuple[float, float, float]:
    """Wheel speeds for ``(v, omega)`` within the body and wheel limits, curvature kept.

    Both wheels are scaled by one factor, so the commanded curvature ``omega / v`` (the path
    the robot bends onto) is unchanged when a limit binds. A limit of 0 is no limit.

    Returns
    -------
    tuple of float
        ``(n_left, n_right, scale)`` with ``0 < scale <= 1``.
    """
    scale = 1.0
    if max_speed > 0.0 and abs(v) * scale > max_speed:
        scale = max_speed / abs(v)
    if max_rate > 0.0 and abs(omega) * scale > max_rate:
        scale = max_rate / abs(omega)
    n_left, n_right = wheels_from_body(v * scale, omega * scale, wheel_radius, half_track)
    peak = max(abs(n_left), abs(n_right))
    if max_wheel_speed > 0.0 and peak > max_wheel_speed:
        factor = max_wheel_speed / peak
        scale *= factor
        n_left *= factor
        n_right *= factor
    return n_left, n_right, scale
