"""The pose estimator as the node (and the offline simulator) holds it: parameters, datum,
history and counters around the kernels of ``filter`` and ``history``.

The ``odom`` frame is east-north-up (ENU) about the datum (``datum_latitude``,
``datum_longitude``, ``datum_altitude``): x east, y north, yaw counter-clockwise from east
(REP-103, REP-105; robot_localization's navsat_transform uses the same convention). GNSS
fixes are converted to it with ``pymap3d`` (WGS-84), never with hand-written formulas.

**The initial pose** comes from parameters (``initial_x``, ``initial_y``, ``initial_yaw`` and
their standard deviations): a mower starts from its dock, whose pose is surveyed once. A
single fix gives no heading, and estimating it from the first motion would mean driving
blind until it converged, with blades turning. With a larger ``initial_heading_std`` the
filter still finds the heading from the fixes once the robot moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from mower_control import robot
from mower_control._jit import runtime
from mower_control.estimation.filter import (FIX_ACCEPTED, FIX_GATED, S_BIAS, S_OMEGA, S_SLIP,
                                             S_THETA, S_X, S_Y, STATE_SIZE, FilterConstants,
                                             position_std)
from mower_control.estimation.history import (FIX_AHEAD, FIX_OUT_OF_ORDER, FIX_TOO_OLD, M_HEAD,
                                              history_fix, history_start, history_tick,
                                              new_history)
from mower_control.parameters import check_fields, spec


def datum_latitude() -> Any:
    """The datum's fields, declared once for the estimator and the simulated receiver."""
    return spec(52.0, unit='deg', low=-90.0, high=90.0, read_only=True,
                description='Latitude of the odom origin (WGS-84).')


def datum_longitude() -> Any:
    return spec(13.0, unit='deg', low=-180.0, high=180.0, read_only=True,
                description='Longitude of the odom origin (WGS-84).')


def datum_altitude() -> Any:
    return spec(40.0, unit='m', low=-1e4, high=1e5, read_only=True,
                description='Ellipsoidal height of the odom origin.')


FIX_OUTCOMES = {FIX_ACCEPTED: 'accepted', FIX_GATED: 'gated', FIX_TOO_OLD: 'too_old',
                FIX_OUT_OF_ORDER: 'out_of_order', FIX_AHEAD: 'ahead'}


@dataclass(frozen=True)
class EstimatorParams:
    """The pose estimator's model: noise figures, lever arm, datum, gate and history."""

    wheel_radius: float = robot.wheel_radius()
    track_width: float = robot.track_width()
    kinematic_rate: float = robot.kinematic_rate()
    initial_x: float = spec(0.0, unit='m', low=-1e7, high=1e7,
                            description='x of base_link in odom at the start (the dock).')
    initial_y: float = spec(0.0, unit='m', low=-1e7, high=1e7,
                            description='y of base_link in odom at the start (the dock).')
    initial_yaw: float = spec(0.0, unit='rad', low=-2 * math.pi, high=2 * math.pi,
                              description='Heading at the start, counter-clockwise from east.')
    initial_position_std: float = spec(0.05, unit='m', low=1e-6, high=1e4,
                                       description='Standard deviation of the initial x and y.')
    initial_heading_std: float = spec(0.05, unit='rad', low=1e-6, high=math.pi,
                                      description='Standard deviation of the initial heading.')
    initial_bias_std: float = spec(0.02, unit='rad/s', low=1e-9, high=10.0,
                                   description='Standard deviation of the initial gyro bias.')
    wheel_speed_noise: float = spec(0.01, unit='rad/s', low=1e-6, high=100.0,
                                    description='Standard deviation of one encoder speed '
                                                'sample.')
    initial_slip_std: float = spec(0.05, unit='-', low=1e-6, high=1.0,
                                   description='Standard deviation of the initial slip '
                                               '(ground speed below wheel speed, 0.02 = 2 %).')
    slip_walk: float = spec(0.002, unit='1/sqrt(s)', low=1e-9, high=1.0,
                            description='Random-walk density of the slip (grass that gets '
                                        'wetter, a slope).')
    yaw_acceleration_noise: float = spec(1.0, unit='rad/s^2/sqrt(Hz)', low=1e-6, high=1e3,
                                         description='Density of the yaw acceleration: how '
                                                     'fast the yaw rate may change between '
                                                     'measurements.')
    gyro_noise: float = spec(0.005, unit='rad/s', low=1e-6, high=10.0,
                             description='Standard deviation of one gyro (z) sample.')
    gyro_bias_walk: float = spec(1e-4, unit='rad/s/sqrt(s)', low=1e-9, high=1.0,
                                 description='Random-walk density of the gyro bias.')
    antenna_x: float = spec(0.0, unit='m', low=-10.0, high=10.0,
                            description='GNSS antenna forward of base_link (lever arm).')
    antenna_y: float = spec(0.0, unit='m', low=-10.0, high=10.0,
                            description='GNSS antenna left of base_link (lever arm).')
    min_fix_std: float = spec(0.005, unit='m', low=1e-4, high=100.0,
                              description='Floor of a fix\'s standard deviation per axis (a '
                                          'receiver that reports less is not believed).')
    fix_gate: float = spec(13.8, limit=True, unit='-', low=0.1, high=1e6,
                           description='Chi-square bound (2 degrees of freedom) of a fix\'s '
                                       'innovation: 13.8 refuses 0.1 % of good fixes; a '
                                       'multipath jump is refused and counted.')
    datum_latitude: float = datum_latitude()
    datum_longitude: float = datum_longitude()
    datum_altitude: float = datum_altitude()
    # 2 s: with 0.5 s the fixes' noise still turned the circle's heading error past its
    # 0.01 rad band in its approach (3.5 s) in 14 of 50 Monte Carlo cases; 1 s in 1 of 3
    # of those, 2 s in none, with less voltage ripple and a smaller true error (the robot
    # follows less noise). A correction of centimetres after an outage takes seconds.
    output_time_constant: float = spec(2.0, unit='s', low=0.0, high=60.0,
                                       description='The published odom follows the motion at '
                                                   'once and closes the gap to the filter\'s '
                                                   'estimate (a fix\'s correction) with this '
                                                   'time constant: continuous, as REP-105 asks '
                                                   'of odom; 0 = publish the estimate.')
    output_max_speed: float = spec(0.05, unit='m/s', low=1e-4, high=100.0,
                                   description='Fastest the published position closes that '
                                               'gap (a correction after an outage).')
    output_max_turn_rate: float = spec(0.05, unit='rad/s', low=1e-4, high=100.0,
                                       description='Fastest the published heading closes its '
                                                   'gap.')
    history_length: float = spec(1.0, unit='s', low=0.05, high=60.0, read_only=True,
                                 description='How late a fix may arrive and still be fused at '
                                             'its stamp (the ticks kept to replay).')

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def history_ticks(self) -> int:
        """Ticks the history holds: ``history_length`` of ticks, plus the two at its ends."""
        return int(math.ceil(self.history_length * self.kinematic_rate)) + 2

    def constants(self) -> FilterConstants:
        """Flatten into the tuple the kernels take."""
        return FilterConstants(
            wheel_radius=self.wheel_radius, half_track=0.5 * self.track_width,
            wheel_speed_var=self.wheel_speed_noise ** 2, slip_q=self.slip_walk ** 2,
            yaw_acceleration_q=self.yaw_acceleration_noise ** 2,
            bias_q=self.gyro_bias_walk ** 2, gyro_var=self.gyro_noise ** 2,
            antenna_x=self.antenna_x, antenna_y=self.antenna_y,
            min_fix_var=self.min_fix_std ** 2, fix_gate=self.fix_gate,
            output_time_constant=self.output_time_constant,
            output_max_speed=self.output_max_speed,
            output_max_turn_rate=self.output_max_turn_rate)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """``(s0, P0)``: the dock's pose at rest, an unknown bias."""
        s0 = np.zeros(STATE_SIZE)
        s0[S_X], s0[S_Y], s0[S_THETA] = self.initial_x, self.initial_y, self.initial_yaw
        P0 = np.zeros((STATE_SIZE, STATE_SIZE))
        P0[S_X, S_X] = P0[S_Y, S_Y] = self.initial_position_std ** 2
        P0[S_THETA, S_THETA] = self.initial_heading_std ** 2
        P0[S_OMEGA, S_OMEGA] = (0.01) ** 2           # at rest: the wheels say so at once
        P0[S_BIAS, S_BIAS] = self.initial_bias_std ** 2
        P0[S_SLIP, S_SLIP] = self.initial_slip_std ** 2
        return s0, P0


class Datum:
    """The odom frame's origin on the WGS-84 ellipsoid: geodetic <-> local east, north."""

    def __init__(self, latitude: float, longitude: float, altitude: float) -> None:
        import pymap3d                       # imported here: only GNSS users need it
        self._pm = pymap3d
        self.origin = (latitude, longitude, altitude)

    def to_local(self, latitude: float, longitude: float,
                 altitude: float) -> tuple[float, float, float]:
        """``(east, north, up)`` [m] of a geodetic point [deg, deg, m]."""
        e, n, u = self._pm.geodetic2enu(latitude, longitude, altitude, *self.origin)
        return float(e), float(n), float(u)

    def to_geodetic(self, east: float, north: float,
                    up: float = 0.0) -> tuple[float, float, float]:
        """``(latitude [deg], longitude [deg], altitude [m])`` of a local point [m]."""
        lat, lon, alt = self._pm.enu2geodetic(east, north, up, *self.origin)
        return float(lat), float(lon), float(alt)


class Estimate(NamedTuple):
    """The newest estimate: pose, twist and covariance (state order of ``filter``)."""

    stamp: int                 # [ns]
    x: float                   # [m]
    y: float
    theta: float               # [rad], continuous
    linear_speed: float        # [m/s] (the wheels' through (7))
    angular_speed: float       # [rad/s]
    gyro_bias: float           # [rad/s]
    slip: float                # [-]
    covariance: np.ndarray     # (6, 6), a copy
    position_std: float        # [m], along the worst direction


class PoseEstimator:
    """The filter with its history and counters (what the ``pose_estimator`` node holds)."""

    def __init__(self, params: EstimatorParams) -> None:
        self.params = params
        self.c = params.constants()
        (self.stamps, self.states, self.covariances, self.inputs, self.meta,
         self.scratch) = new_history(params.history_ticks)
        self.started = False
        self.outcomes = {name: 0 for name in FIX_OUTCOMES.values()}
        self.last_d2 = math.nan
        self.last_fix_ns: int | None = None     # stamp of the last accepted fix
        s0, P0 = params.initial_state()
        self._tick = runtime(history_tick, self.c, *new_history(4), 1, 0.0, 0.0, 0.0, 0.0)
        self._start = runtime(history_start, self.c, *new_history(4), s0, P0, 0, 0.0, 0.0, 0.0,
                              0.0)
        self._fix = runtime(history_fix, self.c, *new_history(4), 0, 0.0, 0.0, 1.0, 1.0, 0.0)

    def set_params(self, params: EstimatorParams) -> None:
        """Adopt new noise figures, gate or lever arm; the history and state stay."""
        self.params = params
        self.c = params.constants()

    def tick(self, t_ns: int, left: float, right: float, gyro: float | None) -> None:
        """A tick at ``t_ns``: wheel speeds [rad/s] and the gyro [rad/s] (None: no IMU)."""
        g, has = (0.0, 0.0) if gyro is None else (gyro, 1.0)
        if not self.started:
            s0, P0 = self.params.initial_state()
            self._start(self.c, self.stamps, self.states, self.covariances, self.inputs,
                        self.meta, self.scratch, s0, P0, t_ns, left, right, g, has)
            self.started = True
            return
        self._tick(self.c, self.stamps, self.states, self.covariances, self.inputs, self.meta,
                   self.scratch, t_ns, left, right, g, has)

    def fix(self, stamp: int, east: float, north: float, var_east: float, var_north: float,
            cov_en: float = 0.0) -> str:
        """Fuse a fix of the antenna [m, m^2] measured at ``stamp`` [ns]; returns its outcome
        (a key of ``outcomes``: accepted, gated, too_old, out_of_order, ahead). A fix ahead of
        the newest tick is not counted: the caller offers it again after the next tick."""
        code, d2 = self._fix(self.c, self.stamps, self.states, self.covariances, self.inputs,
                             self.meta, self.scratch, stamp, east, north, var_east, var_north,
                             cov_en)
        outcome = FIX_OUTCOMES[int(code)]
        if outcome != 'ahead':
            self.outcomes[outcome] += 1
            self.last_d2 = float(d2)
        if outcome == 'accepted':
            self.last_fix_ns = stamp
        return outcome

    def estimate(self) -> Estimate:
        """The newest estimate."""
        head = int(self.meta[M_HEAD])
        s = self.states[head]
        P = self.covariances[head]
        return Estimate(int(self.stamps[head]), float(s[S_X]), float(s[S_Y]),
                        float(s[S_THETA]), float(self.inputs[head, 0]), float(s[S_OMEGA]),
                        float(s[S_BIAS]), float(s[S_SLIP]), P.copy(),
                        float(position_std(P)))
