"""The pose estimator's extended Kalman filter: wheel odometry (7), a gyro and GNSS fixes.

State ``s`` (``STATE_SIZE`` floats) and its covariance ``P`` (6 x 6):
``[x [m], y [m], theta [rad], omega [rad/s], gyro_bias [rad/s], slip [-]]``: the pose of
``base_link`` in ``odom`` (REP-105), its yaw rate, the bias of the IMU's z gyro, and the
wheels' slip (ground speed = (1 - slip) x the speed of (7); 0.02 on wet grass). ``theta`` is
kept continuous (never wrapped); the node publishes it as a quaternion.

Slip is a state, not noise: it persists for minutes on one lawn, and a filter that took it as
white noise of the wheel speeds grew overconfident (a mean NEES of 160 instead of 3 in a
2 %-slip test) while its heading drifted between fixes.

- **Prediction** (``predict``) over ``dt`` from the body speed of the wheels through (7),
  ``v = R (n_r + n_l) / 2``, times ``1 - slip``: a unicycle step at the mid-point heading,
  with the encoders' noise along the heading; the yaw rate is a random walk
  (``yaw_acceleration_noise``), bias and slip too.
- **Yaw-rate corrections**: the wheels measure ``omega / (1 - slip)`` through (7),
  ``R (n_r - n_l) / (2L)`` (``correct_wheel_rate``); the gyro measures ``omega + gyro_bias``
  (``correct_gyro``). Fusing both as measurements of the one yaw rate lets the filter weigh
  them, and their difference makes bias and slip observable (the bias is an offset, the
  slip a factor of the rate; along a straight line the fixes give the slip from the speed).
- **GNSS** (``correct_fix``): a fix measures the antenna, at ``(antenna_x, antenna_y)`` in
  ``base_link`` (the lever arm), with the receiver's own covariance (a float fix is worse);
  an innovation whose squared Mahalanobis distance exceeds ``fix_gate`` (chi-square with 2
  degrees of freedom) is refused (multipath).

Why plain numpy and not filterpy: the offline simulator compiles these kernels into its loop
(numba) and the ROS node runs them interpreted, with the same bits (``mower_control._jit``).
filterpy's ``ExtendedKalmanFilter`` is a Python class around ``np.dot`` and ``linalg.inv``:
numba cannot compile it into the loop, and ``np.dot`` in numba goes through BLAS, whose
rounding need not equal numpy's. Written as elementwise row and column operations, a tick
costs about 120 us interpreted and 3 us compiled, a fix's replay included (``mower-sim
bench``).

Lagged measurements (``mower_control.estimation.history``) re-run these kernels from the
state stored at a fix's stamp.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mower_control._jit import kernel

S_X = 0
S_Y = 1
S_THETA = 2
S_OMEGA = 3
S_BIAS = 4
S_SLIP = 5
STATE_SIZE = 6

# What ``correct_fix`` returns.
FIX_ACCEPTED = 0
FIX_GATED = 1          # the innovation failed the chi-square gate (multipath, a jump)


class FilterConstants(NamedTuple):
    """Flat constants of the filter, as the kernels take them (``EstimatorParams.constants``).

    Variances are in the squared units of their quantity; densities per second.
    """

    wheel_radius: float        # R [m]
    half_track: float          # L [m]
    wheel_speed_var: float     # variance of one wheel's measured speed [(rad/s)^2]
    slip_q: float              # density of the slip's random walk [1/s]
    yaw_acceleration_q: float  # density of the yaw acceleration [rad^2/s^3]
    bias_q: float              # density of the gyro bias walk [rad^2/s^3]
    gyro_var: float            # variance of one gyro sample [(rad/s)^2]
    antenna_x: float           # lever arm in base_link [m]
    antenna_y: float
    min_fix_var: float         # floor of a fix's variance per axis [m^2]
    fix_gate: float            # chi-square bound of a fix's innovation (2 dof) [-]
    output_time_constant: float  # of the published pose's approach to the estimate [s]
    output_max_speed: float      # of that approach [m/s]
    output_max_turn_rate: float  # [rad/s]


@kernel
def body_speed(c: FilterConstants, left: float, right: float) -> tuple[float, float]:
    """``(v [m/s], omega [rad/s])`` of the wheel speeds [rad/s] through (7)."""
    v = 0.5 * c.wheel_radius * (right + left)
    omega = 0.5 * c.wheel_radius * (right - left) / c.half_track
    return v, omega


@kernel
def symmetrise(P: np.ndarray) -> None:
    """Make ``P`` exactly symmetric (in place): the mean of it and its transpose."""
    P[:, :] = 0.5 * (P + P.T)


@kernel
def predict(c: FilterConstants, s: np.ndarray, P: np.ndarray, v_wheels: float, dt: float,
            work: np.ndarray) -> None:
    """Advance ``s`` and ``P`` (in place) by ``dt`` [s] at the wheels' body speed
    ``v_wheels`` [m/s] of (7).

    ``work`` is scratch of shape (6, 6). The ground speed is ``v = (1 - slip) v_wheels``; a
    mid-point unicycle step of (1): ``x += v dt cos(theta + omega dt / 2)``,
    ``theta += omega dt``; then ``P = F P F^T + Q``.
    """
    if dt <= 0.0:
        return
    half = 0.5 * s[S_OMEGA] * dt
    heading = s[S_THETA] + half
    cos_h = math.cos(heading)
    sin_h = math.sin(heading)
    step_w = v_wheels * dt
    step = (1.0 - s[S_SLIP]) * step_w
    s[S_X] += step * cos_h
    s[S_Y] += step * sin_h
    s[S_THETA] += 2.0 * half
    # F = I + the Jacobian's off-diagonal terms: x and y on theta, omega and slip; theta on
    # omega.
    f_xt = -step * sin_h
    f_yt = step * cos_h
    f_xw = 0.5 * dt * f_xt
    f_yw = 0.5 * dt * f_yt
    f_xs = -step_w * cos_h
    f_ys = -step_w * sin_h
    # Whole rows and columns at a time: the same operations per element compiled (numba) and
    # interpreted (numpy), where an interpreted loop over elements cost 10 times as much.
    work[:, :] = P                                      # work = F P
    work[S_X] += f_xt * P[S_THETA] + f_xw * P[S_OMEGA] + f_xs * P[S_SLIP]
    work[S_Y] += f_yt * P[S_THETA] + f_yw * P[S_OMEGA] + f_ys * P[S_SLIP]
    work[S_THETA] += dt * P[S_OMEGA]
    P[:, :] = work                                      # P = (F P) F^T
    P[:, S_X] += f_xt * work[:, S_THETA] + f_xw * work[:, S_OMEGA] + f_xs * work[:, S_SLIP]
    P[:, S_Y] += f_yt * work[:, S_THETA] + f_yw * work[:, S_OMEGA] + f_ys * work[:, S_SLIP]
    P[:, S_THETA] += dt * work[:, S_OMEGA]
    # Q: the encoders' noise along the heading; the yaw rate a random walk (its integral into
    # theta: the discrete white-noise-acceleration terms); bias and slip random walks.
    var_v = (0.5 * c.wheel_radius) ** 2 * 2.0 * c.wheel_speed_var
    gx = dt * cos_h
    gy = dt * sin_h
    P[S_X, S_X] += var_v * gx * gx
    P[S_X, S_Y] += var_v * gx * gy
    P[S_Y, S_X] += var_v * gx * gy
    P[S_Y, S_Y] += var_v * gy * gy
    q = c.yaw_acceleration_q
    P[S_THETA, S_THETA] += q * dt * dt * dt / 3.0
    P[S_THETA, S_OMEGA] += q * dt * dt / 2.0
    P[S_OMEGA, S_THETA] += q * dt * dt / 2.0
    P[S_OMEGA, S_OMEGA] += q * dt
    P[S_BIAS, S_BIAS] += c.bias_q * dt
    P[S_SLIP, S_SLIP] += c.slip_q * dt
    symmetrise(P)


@kernel
def correct_scalar(s: np.ndarray, P: np.ndarray, innovation: float, a: int, h_a: float,
                   b: int, h_b: float, variance: float) -> float:
    """A scalar measurement whose Jacobian has two entries, ``h_a`` at state ``a`` and
    ``h_b`` at ``b``, its ``innovation`` and noise ``variance``: the Kalman update of ``s``
    and ``P`` in place. Returns the squared Mahalanobis distance of the innovation."""
    ph = P[:, a] * h_a + P[:, b] * h_b                   # P H^T
    s_var = variance + (h_a * ph[a] + h_b * ph[b])       # H P H^T + R
    gain = ph / s_var
    s += gain * innovation
    for i in range(STATE_SIZE):
        P[i] -= gain[i] * ph
    symmetrise(P)
    return innovation * innovation / s_var


@kernel
def wheel_rate_variance(c: FilterConstants) -> float:
    """Variance of the yaw rate the encoders give through (7) [(rad/s)^2]."""
    g = 0.5 * c.wheel_radius / c.half_track
    return g * g * 2.0 * c.wheel_speed_var


@kernel
def correct_wheel_rate(c: FilterConstants, s: np.ndarray, P: np.ndarray,
                       omega_wheels: float) -> float:
    """The wheels' yaw rate of (7) [rad/s]: they turn faster than the body by the slip,
    ``omega_wheels = omega / (1 - slip)``."""
    g = 1.0 - s[S_SLIP]
    return correct_scalar(s, P, omega_wheels - s[S_OMEGA] / g, S_OMEGA, 1.0 / g, S_SLIP,
                          s[S_OMEGA] / (g * g), wheel_rate_variance(c))


@kernel
def correct_gyro(c: FilterConstants, s: np.ndarray, P: np.ndarray, gyro: float) -> float:
    """The gyro's yaw rate [rad/s]: ``omega + gyro_bias``."""
    return correct_scalar(s, P, gyro - s[S_OMEGA] - s[S_BIAS], S_OMEGA, 1.0, S_BIAS, 1.0,
                          c.gyro_var)


@kernel
def correct_fix(c: FilterConstants, s: np.ndarray, P: np.ndarray, east: float, north: float,
                var_east: float, var_north: float, cov_en: float) -> tuple[int, float]:
    """A GNSS fix of the antenna at ``(east, north)`` [m] in ``odom``, covariance
    ``[[var_east, cov_en], [cov_en, var_north]]`` [m^2] (each variance floored at
    ``min_fix_var``).

    Returns ``(FIX_ACCEPTED or FIX_GATED, d2)``, ``d2`` the squared Mahalanobis distance of
    the innovation; a gated fix changes nothing.
    """
    cos_t = math.cos(s[S_THETA])
    sin_t = math.sin(s[S_THETA])
    ax, ay = c.antenna_x, c.antenna_y
    # h(s): the antenna in odom; H: its Jacobian (rows e, n; columns x, y, theta).
    nu_e = east - (s[S_X] + cos_t * ax - sin_t * ay)
    nu_n = north - (s[S_Y] + sin_t * ax + cos_t * ay)
    h_et = -sin_t * ax - cos_t * ay
    h_nt = cos_t * ax - sin_t * ay
    ph_e = P[:, S_X] + h_et * P[:, S_THETA]            # P H_e^T
    ph_n = P[:, S_Y] + h_nt * P[:, S_THETA]            # P H_n^T
    s_ee = ph_e[S_X] + h_et * ph_e[S_THETA] + max(var_east, c.min_fix_var)
    s_nn = ph_n[S_Y] + h_nt * ph_n[S_THETA] + max(var_north, c.min_fix_var)
    s_en = ph_n[S_X] + h_et * ph_n[S_THETA] + cov_en
    det = s_ee * s_nn - s_en * s_en
    if not det > 0.0:
        return FIX_GATED, math.inf
    i_ee = s_nn / det
    i_nn = s_ee / det
    i_en = -s_en / det
    d2 = nu_e * (i_ee * nu_e + i_en * nu_n) + nu_n * (i_en * nu_e + i_nn * nu_n)
    if not d2 <= c.fix_gate:
        return FIX_GATED, d2
    k_e = ph_e * i_ee + ph_n * i_en                     # K = P H^T S^-1
    k_n = ph_e * i_en + ph_n * i_nn
    s += k_e * nu_e + k_n * nu_n
    for i in range(STATE_SIZE):
        P[i] -= k_e[i] * ph_e + k_n[i] * ph_n
    symmetrise(P)
    return FIX_ACCEPTED, d2


@kernel
def worst_std(var_x: float, cov_xy: float, var_y: float) -> float:
    """Standard deviation of a position along its worst direction [m]: the square root of
    the larger eigenvalue of ``[[var_x, cov_xy], [cov_xy, var_y]]`` [m^2]."""
    mean = 0.5 * (var_x + var_y)
    spread = math.sqrt(0.25 * (var_x - var_y) * (var_x - var_y) + cov_xy * cov_xy)
    return math.sqrt(max(0.0, mean + spread))


@kernel
def position_std(P: np.ndarray) -> float:
    """``worst_std`` of the x-y block of ``P`` [m]."""
    return worst_std(P[S_X, S_X], P[S_X, S_Y], P[S_Y, S_Y])


@kernel
def antenna_position(c: FilterConstants, x: float, y: float,
                     theta: float) -> tuple[float, float]:
    """Where the antenna is [m] when ``base_link`` is at ``(x, y, theta)``."""
    cos_t = math.cos(theta)
    sin_t = math.sin(theta)
    return (x + cos_t * c.antenna_x - sin_t * c.antenna_y,
            y + sin_t * c.antenna_x + cos_t * c.antenna_y)


# The published pose (``smooth_output``): ``[x, y, theta, started, stamp [ns]]``.
OUTPUT_SIZE = 5


@kernel
def smooth_output(c: FilterConstants, out: np.ndarray, s: np.ndarray, v_wheels: float,
                  t_ns: int) -> None:
    """Move the published pose ``out`` (in place) to the filter's state ``s`` without jumps.

    REP-105 asks of ``odom`` that it be continuous: a fix moves the filter's estimate by
    millimetres at once, and at the circle's 0.1 m/s a step of 0.4 mm turns the desired
    heading of (28)-(30) by 14 mrad, which the differentiator (35) turns into a spike of the
    wheel setpoints. So the published pose follows the filter's motion over the tick (its
    ground speed and yaw rate, a mid-point step as in ``predict``) and closes the rest of the
    gap to the filter's estimate with ``output_time_constant`` [s], at most
    ``output_max_speed`` [m/s] and ``output_max_turn_rate`` [rad/s]: after an outage the
    correction of centimetres reaches the wheels as a slow drift, not a step. A time
    constant of 0 publishes the estimate itself. ``t_ns``: the tick's stamp.
    """
    dt = (t_ns - out[4]) * 1e-9
    out[4] = t_ns
    if out[3] < 0.5 or c.output_time_constant <= 0.0:
        out[0] = s[S_X]
        out[1] = s[S_Y]
        out[2] = s[S_THETA]
        out[3] = 1.0
        return
    turn = s[S_OMEGA] * dt
    heading = out[2] + 0.5 * turn
    step = (1.0 - s[S_SLIP]) * v_wheels * dt
    x = out[0] + step * math.cos(heading)
    y = out[1] + step * math.sin(heading)
    theta = out[2] + turn
    gain = dt / (c.output_time_constant + dt)
    dx = gain * (s[S_X] - x)
    dy = gain * (s[S_Y] - y)
    dtheta = gain * (s[S_THETA] - theta)
    reach = c.output_max_speed * dt
    length = math.sqrt(dx * dx + dy * dy)
    if length > reach:
        dx *= reach / length
        dy *= reach / length
    turn_reach = c.output_max_turn_rate * dt
    dtheta = min(turn_reach, max(-turn_reach, dtheta))
    out[0] = x + dx
    out[1] = y + dy
    out[2] = theta + dtheta
