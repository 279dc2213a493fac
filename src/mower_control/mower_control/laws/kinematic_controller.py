"""Kinematic (outer) controller: pose and reference -> wheel-speed setpoints, eqs. (26)-(35).

Per step:

1. position law (28)/(29): ``u1 = xd' - a1 tanh(b1 x_e)``, ``u2 = yd' - a2 tanh(b2 y_e)``
   (the print has ``tanh(b2 s1)`` in (29); docs/paper_notes.md M4), a1 and a2 optionally
   scheduled down with the reference speed;
2. continuous desired heading theta_d of ``(u1, u2)``, (30)/(31);
3. speed ``v = u1 / cos(theta_d)`` (32), i.e. ``|(u1, u2)|``, optionally times
   ``max(0, cos(theta_e))`` so the robot first turns toward the path;
4. theta_d' from the differentiator (35);
5. attitude law (34): ``omega = theta_d' - k3 s3 - eta3 sw(s3)``, ``s3 = theta_e``,
   with ``sw = sgn`` as printed, ``sat(s3 / phi)`` or ``tanh(s3 / phi)`` (boundary layer,
   optionally no thinner than ``heading_layer_periods * eta3 * dt``);
6. wheel speeds by the inverse of (7), scaled by one factor into the body and wheel limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mower_control import robot
from mower_control._jit import kernel, runtime
from mower_control.laws.differentiator import differentiator_step_euler, differentiator_step_exact
from mower_control.errors import ParameterError
from mower_control.geometry import TWO_PI, wrap_to_pi
from mower_control.laws.heading import continuous_heading, quadrant_angle
from mower_control.parameters import check_fields, spec
from mower_control.laws.reaching_laws import sign
from mower_control.laws.wheel_mapping import limited_wheel_speeds


# Switching function of the attitude law (34), codes for the step kernel.
SWITCH_SIGN = 0
SWITCH_SATURATION = 1
SWITCH_TANH = 2
SWITCH_CODES = {'sign': SWITCH_SIGN, 'saturation': SWITCH_SATURATION, 'tanh': SWITCH_TANH}


@dataclass(frozen=True)
class KinematicParams:
    """Parameters of the kinematic controller (YAML keys equal these names)."""

    x_speed_gain: float = spec(3.0, unit='m/s', low=1e-6, high=100.0,
                               description='a1 of the x position law (28).')
    x_error_gain: float = spec(10.0, unit='1/m', low=1e-6, high=1e4,
                               description='b1 of the x position law (28).')
    y_speed_gain: float = spec(3.0, unit='m/s', low=1e-6, high=100.0,
                               description='a2 of the y position law (29).')
    y_error_gain: float = spec(10.0, unit='1/m', low=1e-6, high=1e4,
                               description='b2 of the y position law (29).')
    heading_gain: float = spec(3.0, unit='1/s', low=0.0, high=1e4,
                               description='k3 of the attitude law (34) (printed "a3").')
    heading_switch_gain: float = spec(0.5, unit='rad/s', low=0.0, high=100.0,
                                      description='eta3 of the attitude law (34) '
                                                  '(printed "b3").')
    heading_switch: str = spec('sign', unit='-', choices=tuple(SWITCH_CODES),
                               description='sgn(s3) as printed, sat(s3/phi), or '
                                           'tanh(s3/phi) (smooth at the layer\'s edge).')
    heading_boundary_layer: float = spec(0.01, unit='rad', low=1e-9, high=10.0,
                                         description='phi of sat(s3/phi).')
    heading_layer_periods: float = spec(0.0, unit='-', low=0.0, high=100.0,
                                        description='Sampled-data bound on the layer: phi is '
                                                    'at least this many times eta3 dt, the '
                                                    'turn the switch term asks for in one '
                                                    'pose period; 0 = phi as given.')
    differentiator_bandwidth: float = spec(100.0, unit='1/s', low=1e-3, high=1e5,
                                           description='A of the differentiator (35).')
    differentiator_start: str = spec('theta_d', unit='-', choices=('theta_d', 'zero'),
                                     description='Initial xi1: theta_d(0), or 0 as printed '
                                                 '(gives a spike of theta_d\').')
    differentiator_discretisation: str = spec('exact', unit='-', choices=('exact', 'euler'),
                                              description='Exact zero-order-hold solution of '
                                                          '(35), or forward Euler.')
    heading_hold_speed: float = spec(0.0, unit='m/s', low=0.0, high=10.0,
                                     description='While the reference is this slow and '
                                                 '|(u1, u2)| too, the direction of (30) is '
                                                 'noise (the reference at rest, errors tiny): '
                                                 'theta_d is held; 0 = only at rest, u = 0.')
    heading_gating: bool = spec(False, unit='-',
                                description='Multiply v by max(0, cos(theta_e)).')
    max_linear_speed: float = spec(0.0, limit=True, unit='m/s', low=0.0, high=100.0,
                                   description='Body speed limit; 0 = none.')
    max_angular_speed: float = spec(0.0, limit=True, unit='rad/s', low=0.0, high=1000.0,
                                    description='Body yaw-rate limit; 0 = none.')
    max_wheel_speed: float = spec(0.0, limit=True, unit='rad/s', low=0.0, high=1e4,
                                  description='Wheel-speed limit; 0 = none.')
    position_gain_speed: float = spec(0.0, unit='m/s', low=0.0, high=100.0,
                                      description='Reference speed below which a1 and a2 '
                                                  'are scheduled down with it; 0 = none.')
    position_gain_floor: float = spec(0.1, unit='-', low=1e-3, high=1.0,
                                      description='Smallest fraction of a1, a2 the schedule '
                                                  'leaves (the reference at rest).')
    wheel_radius: float = robot.wheel_radius()
    track_width: float = robot.track_width()

    def __post_init__(self) -> None:
        check_fields(self)

    def constants(self) -> 'KinematicConstants':
        """Flatten into the tuple the step kernel takes."""
        return KinematicConstants(
            a1=self.x_speed_gain, b1=self.x_error_gain, a2=self.y_speed_gain,
            b2=self.y_error_gain, k3=self.heading_gain, eta3=self.heading_switch_gain,
            switch=SWITCH_CODES[self.heading_switch], phi=self.heading_boundary_layer,
            layer_periods=self.heading_layer_periods,
            diff_bandwidth=self.differentiator_bandwidth,
            diff_start_at_theta_d=self.differentiator_start == 'theta_d',
            diff_exact=self.differentiator_discretisation == 'exact',
            hold_speed=self.heading_hold_speed, gating=self.heading_gating,
            max_speed=self.max_linear_speed, max_rate=self.max_angular_speed,
            max_wheel_speed=self.max_wheel_speed, gain_speed=self.position_gain_speed,
            gain_floor=self.position_gain_floor, wheel_radius=self.wheel_radius,
            half_track=0.5 * self.track_width)


class KinematicConstants(NamedTuple):
    """Flat constants of the kinematic controller, as the step kernel takes them."""

    a1: float
    b1: float
    a2: float
    b2: float
    k3: float
    eta3: float
    switch: int
    phi: float
    layer_periods: float
    diff_bandwidth: float
    diff_start_at_theta_d: bool
    diff_exact: bool
    hold_speed: float
    gating: bool
    max_speed: float
    max_rate: float
    max_wheel_speed: float
    gain_speed: float
    gain_floor: float
    wheel_radius: float
    half_track: float


# Layout of the controller's state vector.
K_READY = 0        # 0 until the first pose arrived
K_THETA = 1        # continuous robot heading [rad] (odometry yaw unwrapped)
K_YAW = 2          # last odometry yaw [rad] in (-pi, pi]
K_PHI = 3          # last quadrant angle of (u1, u2) [rad] in [0, 2 pi)
K_TURNS = 4        # the counter n of (31)
K_XI1 = 5          # differentiator state xi1 [rad]
K_XI2 = 6          # differentiator state xi2 = theta_d' [rad/s]
KIN_STATE_SIZE = 7


class KinematicOutputs(NamedTuple):
    """What one step of ``kinematic_step`` returns."""

    left_setpoint: float           # left wheel-speed setpoint [rad/s]
    right_setpoint: float          # right wheel-speed setpoint [rad/s]
    linear_speed: float            # v of (32), after the limits [m/s]
    angular_speed: float           # omega of (34), after the limits [rad/s]
    x_error: float                 # x - x_ref [m]
    y_error: float                 # y - y_ref [m]
    heading_error: float           # theta - theta_d [rad]
    desired_heading: float         # theta_d of (31) [rad]
    desired_heading_rate: float    # theta_d' from the differentiator [rad/s]
    limit_scale: float             # factor the limits applied to (v, omega) [-]


KIN_OUT_NAMES = KinematicOutputs._fields


def new_kinematic_state() -> np.ndarray:
    """Return a fresh (uninitialised) kinematic-controller state vector."""
    return np.zeros(KIN_STATE_SIZE)


@kernel
def position_law(p: KinematicConstants, x_e: float, y_e: float, yaw_ref: float,
                 speed_ref: float) -> tuple[float, float]:
    """The commanded velocity (u1, u2) [m/s] of (28)/(29): the reference's feed-forward
    ``speed_ref (cos yaw_ref, sin yaw_ref)`` less a tanh correction of the position error."""
    # Gain scheduling of a1, a2 with the reference speed (position_gain_speed): the correction
    # speed a tanh(b e) stays a few times the path speed, so that (30) does not turn by
    # radians for millimetres on a slow turn.
    gain = 1.0
    if p.gain_speed > 0.0:
        gain = min(1.0, max(p.gain_floor, abs(speed_ref) / p.gain_speed))
    u1 = speed_ref * math.cos(yaw_ref) - gain * p.a1 * math.tanh(p.b1 * x_e)  # (28)
    u2 = speed_ref * math.sin(yaw_ref) - gain * p.a2 * math.tanh(p.b2 * y_e)  # (29), b2 y_e
    return u1, u2


@kernel
def desired_heading(p: KinematicConstants, st: np.ndarray, theta: float, u1: float, u2: float,
                    speed_ref: float) -> float:
    """theta_d [rad] of (30)/(31), continuous: the quadrant angle of (u1, u2) plus 2 n pi.

    Updates the counter and the last angle in ``st``; on the first step (``K_READY`` 0) it also
    starts the counter, the differentiator's state and sets ``K_READY``."""
    if st[K_READY] == 0.0:
        # The paper starts the counter n at 0; here n starts so that theta_d(0) lies within
        # pi of the robot's heading: the same in every scenario of the paper, and no needless
        # full turn when the path lies in quadrant IV of the robot.
        phi = quadrant_angle(u1, u2)
        if phi < 0.0:                      # no direction yet: keep the robot's heading
            phi = theta - TWO_PI * math.floor(theta / TWO_PI)
        turns: float = math.floor((theta - phi + math.pi) / TWO_PI)
        theta_d = phi + TWO_PI * turns
        st[K_XI1] = theta_d if p.diff_start_at_theta_d else 0.0
        st[K_XI2] = 0.0
        st[K_READY] = 1.0
    elif speed_ref <= p.hold_speed and u1 * u1 + u2 * u2 <= p.hold_speed * p.hold_speed:
        # Only where the reference itself is (nearly) at rest: on a slow turn a small |u| is
        # a correction in progress, and holding theta_d there steps it when released.
        phi, turns = st[K_PHI], st[K_TURNS]
        theta_d = TWO_PI * turns + phi
    else:
        theta_d, phi, turns = continuous_heading(u1, u2, st[K_PHI], st[K_TURNS])
    st[K_PHI] = phi
    st[K_TURNS] = turns
    return theta_d


@kernel
def attitude_law(p: KinematicConstants, theta_e: float, theta_d_dot: float, dt: float
                 ) -> float:
    """The yaw rate omega [rad/s] of (34) for the heading error ``theta_e`` (s3) [rad]."""
    # The layer of a sampled law (docs/chattering.md, "Positioning slower than the loop"): the
    # switch term holds its yaw rate for a whole pose period dt and turns the heading by up
    # to eta3 dt meanwhile. Inside a layer of a few such steps that turn is a fraction of
    # the layer; in a thinner one each sample overshoots the layer and the loop limit-cycles
    # (at 10 Hz positioning phi = 0.015 rad swung the wheels by 2.8 rad/s).
    layer = p.phi
    if p.layer_periods > 0.0:
        layer = max(layer, p.layer_periods * p.eta3 * dt)
    if p.switch == SWITCH_SATURATION:
        switch = min(1.0, max(-1.0, theta_e / layer))
    elif p.switch == SWITCH_TANH:
        switch = math.tanh(theta_e / layer)
    else:
        switch = sign(theta_e)
    return theta_d_dot - p.k3 * theta_e - p.eta3 * switch                   # (34)


@kernel
def kinematic_step(p: KinematicConstants, st: np.ndarray, x: float, y: float, yaw: float,
                   x_ref: float, y_ref: float, yaw_ref: float, speed_ref: float,
                   dt: float) -> KinematicOutputs:
    """One step of the kinematic controller: the position law (28)/(29), the desired heading
    (30)/(31) and its differentiator (35), the attitude law (34), the wheel mapping (7).

    Parameters
    ----------
    p : KinematicConstants
    st : ndarray, shape (KIN_STATE_SIZE,)
        Controller state, updated in place.
    x, y, yaw : float
        Measured pose [m, m, rad] (yaw in any 2 pi range; it is unwrapped here).
    x_ref, y_ref, yaw_ref, speed_ref : float
        Reference pose [m, m, rad] and its speed along the path [m/s]; the feed-forward
        velocity is ``speed_ref (cos yaw_ref, sin yaw_ref)``.
    dt : float
        Time since the previous step [s]; ignored on the first step.

    Returns
    -------
    KinematicOutputs
    """
    # Continuous robot heading.
    if st[K_READY] == 0.0:
        theta = yaw
        dt = 0.0
    else:
        theta = st[K_THETA] + wrap_to_pi(yaw - st[K_YAW])
    st[K_THETA] = theta
    st[K_YAW] = yaw

    x_e = x - x_ref
    y_e = y - y_ref
    u1, u2 = position_law(p, x_e, y_e, yaw_ref, speed_ref)
    theta_d = desired_heading(p, st, theta, u1, u2, speed_ref)
    if p.diff_exact:
        theta_d_dot = differentiator_step_exact(st[K_XI1:K_XI2 + 1], theta_d,
                                                p.diff_bandwidth, dt)
    else:
        theta_d_dot = differentiator_step_euler(st[K_XI1:K_XI2 + 1], theta_d,
                                                p.diff_bandwidth, dt)

    theta_e = theta - theta_d                                                # s3
    v = math.sqrt(u1 * u1 + u2 * u2)                                         # (32)
    if p.gating:
        v *= max(0.0, math.cos(theta_e))
    omega = attitude_law(p, theta_e, theta_d_dot, dt)

    n_left, n_right, scale = limited_wheel_speeds(v, omega, p.max_speed, p.max_rate,
                                                  p.max_wheel_speed, p.wheel_radius,
                                                  p.half_track)
    return KinematicOutputs(n_left, n_right, v * scale, omega * scale, x_e, y_e, theta_e,
                            theta_d, theta_d_dot, scale)


class KinematicController:
    """The kinematic controller with its state: what the kinematic node holds."""

    def __init__(self, params: KinematicParams) -> None:
        self.params = params
        self._constants = params.constants()
        self.state = new_kinematic_state()
        self._step = runtime(kinematic_step, self._constants, new_kinematic_state(), 0.0, 0.0,
                             0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def set_params(self, params: KinematicParams) -> None:
        """Adopt new (already validated) gains; geometry may not change at run time."""
        old = self.params
        if (params.wheel_radius, params.track_width) != (old.wheel_radius, old.track_width):
            raise ParameterError('wheel_radius and track_width are read-only')
        self.params = params
        self._constants = params.constants()

    def reset(self) -> None:
        """Forget headings and the differentiator; the next step re-initialises them."""
        self.state[:] = 0.0

    def step(self, x: float, y: float, yaw: float, x_ref: float, y_ref: float, yaw_ref: float,
             speed_ref: float, dt: float) -> KinematicOutputs:
        """Run one step of the kernel."""
        return self._step(self._constants, self.state, x, y, yaw, x_ref, y_ref, yaw_ref,
                          speed_ref, dt)
