"""Plant: two permanent-magnet DC motors, eq. (14), driving the body, eq. (7).

State vector (``PLANT_STATE_SIZE`` floats):
``[i_left [A], omega_left [rad/s], i_right [A], omega_right [rad/s], x [m], y [m],
theta [rad], angle_left [rad], angle_right [rad]]``.

The motors are direct-drive (wheel speed = motor speed; the paper's J = 10.1 kg m^2 includes
the robot's reflected mass). Each wheel has its own ``MotorParams``, so the plant can differ
from the controllers' nominal model.

Integration: classical Runge-Kutta 4 over the control period with the voltages and
disturbances held (zero-order hold, as a PWM driver applies them), optionally split into
``substeps``. At 1 ms its error against a 10x finer step, on the voltages of a realizable
circle run, is 4e-11 m, 4e-10 rad of heading, 8e-8 rad/s of wheel speed and 5e-6 A of current
(the current has the fastest time constant, L/R = 10 ms); ``mower-sim bench`` prints it and
tests/sim/test_plant.py bounds it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mower_control._jit import kernel
from mower_control.laws.motor_model import MotorConstants, MotorParams, input_gain
from mower_control import robot
from mower_control.parameters import check_fields, group, spec
from mower_control.laws.wheel_mapping import body_from_wheels
from mower_sim.plant.disturbances import DisturbanceParams, disturbance_value
from mower_sim.plant.faults import FaultParams
from mower_sim.plant.sensing import SensingParams

P_I_LEFT = 0
P_W_LEFT = 1
P_I_RIGHT = 2
P_W_RIGHT = 3
P_X = 4
P_Y = 5
P_THETA = 6
P_ANGLE_LEFT = 7
P_ANGLE_RIGHT = 8
PLANT_STATE_SIZE = 9


@dataclass(frozen=True)
class PlantParams:
    """The simulated robot: motors, geometry, initial pose, disturbances and rates."""

    left_motor: MotorParams = group(MotorParams, description='Left drive motor.')
    right_motor: MotorParams = group(MotorParams, description='Right drive motor.')
    disturbance: DisturbanceParams = group(DisturbanceParams,
                                           description='Disturbances d(t) and load torques.')
    wheel_radius: float = robot.wheel_radius()
    track_width: float = robot.track_width()
    initial_x: float = spec(0.0, unit='m', low=-1e4, high=1e4, description='Initial x.')
    initial_y: float = spec(0.0, unit='m', low=-1e4, high=1e4, description='Initial y.')
    initial_yaw: float = spec(0.0, unit='rad', low=-2 * math.pi, high=2 * math.pi,
                              description='Initial heading.')
    motor_rate: float = robot.motor_rate()
    kinematic_rate: float = robot.kinematic_rate()
    substeps: int = spec(1, unit='-', low=1, high=1000,
                         description='RK4 steps per plant step.')
    slip: float = spec(0.0, unit='-', low=0.0, high=0.5,
                       description='Wheel slip: the body moves at (1 - slip) of the speeds '
                                   '(7) gives for its wheels (grass: 0.02); the encoders do '
                                   'not see it.')
    sensing: SensingParams = group(SensingParams,
                                   description='GNSS, gyro and the true pose instead of the '
                                               'true pose on odom (mower_sim.plant.sensing).')

    def __post_init__(self) -> None:
        check_fields(self)
        if self.sensing.enabled:
            self.sensing.check_rates(self.motor_rate, self.kinematic_rate)
        ratio = self.motor_rate / self.kinematic_rate
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            from mower_control.errors import ParameterError
            raise ParameterError(f'kinematic_rate = {self.kinematic_rate} Hz must divide '
                                 f'motor_rate = {self.motor_rate} Hz')

    @property
    def period_ns(self) -> int:
        """Plant step [ns]."""
        return int(round(1e9 / self.motor_rate))

    @property
    def odom_every(self) -> int:
        """Plant steps per odometry sample."""
        return int(round(self.motor_rate / self.kinematic_rate))

    def constants(self) -> 'PlantConstants':
        """Flatten into the tuple the step kernels take."""
        return PlantConstants(left=self.left_motor.constants(),
                              right=self.right_motor.constants(),
                              wheel_radius=self.wheel_radius, half_track=0.5 * self.track_width,
                              substeps=self.substeps, ground_factor=1.0 - self.slip)

    def initial_state(self) -> np.ndarray:
        """State vector at rest at the initial pose."""
        st = np.zeros(PLANT_STATE_SIZE)
        st[P_X], st[P_Y], st[P_THETA] = self.initial_x, self.initial_y, self.initial_yaw
        return st


class PlantConstants(NamedTuple):
    """Flat plant constants for the step kernels."""

    left: MotorConstants
    right: MotorConstants
    wheel_radius: float
    half_track: float
    substeps: int
    ground_factor: float      # 1 - slip: the body's speeds over those of (7) of its wheels


@kernel
def motor_derivative(m: MotorConstants, current: float, speed: float, voltage: float,
                     load_torque: float) -> tuple[float, float]:
    """Eq. (14): ``(di/dt [A/s], domega/dt [rad/s^2])``.

    The first row's back-EMF term is ``-(k_v / L_a) omega``; the print drops ``omega``
    (docs/paper_notes.md M1).
    """
    di = (voltage - m.resistance * current - m.emf_constant * speed) / m.inductance
    dw = (m.torque_constant * current - m.damping * speed - load_torque) / m.inertia
    return di, dw


@kernel
def body_rate(p: PlantConstants, s: np.ndarray) -> float:
    """The body's true yaw rate [rad/s] (slip included): what an ideal gyro reads."""
    return body_from_wheels(s[P_W_LEFT], s[P_W_RIGHT], p.wheel_radius,
                            p.half_track)[1] * p.ground_factor


@kernel
def motor_acceleration(m: MotorConstants, current: float, speed: float,
                       load_torque: float) -> float:
    """Wheel acceleration [rad/s^2] at this state: what an ideal accelerometer would read."""
    return (m.torque_constant * current - m.damping * speed - load_torque) / m.inertia


@kernel
def _plant_derivative(p: PlantConstants, s: np.ndarray, v_left: float, v_right: float,
                      load_left: float, load_right: float, out: np.ndarray) -> None:
    di_l, dw_l = motor_derivative(p.left, s[P_I_LEFT], s[P_W_LEFT], v_left, load_left)
    di_r, dw_r = motor_derivative(p.right, s[P_I_RIGHT], s[P_W_RIGHT], v_right, load_right)
    speed, rate = body_from_wheels(s[P_W_LEFT], s[P_W_RIGHT], p.wheel_radius,
                                   p.half_track)                          # (3), (5), (7)
    speed *= p.ground_factor                      # slip (exactly 1.0 without: same bits)
    rate *= p.ground_factor
    out[P_I_LEFT] = di_l
    out[P_W_LEFT] = dw_l
    out[P_I_RIGHT] = di_r
    out[P_W_RIGHT] = dw_r
    out[P_X] = speed * math.cos(s[P_THETA])                               # (1)
    out[P_Y] = speed * math.sin(s[P_THETA])
    out[P_THETA] = rate
    out[P_ANGLE_LEFT] = s[P_W_LEFT]
    out[P_ANGLE_RIGHT] = s[P_W_RIGHT]


@kernel
def plant_step(p: PlantConstants, state: np.ndarray, v_left: float, v_right: float,
               load_left: float, load_right: float, dt: float, work: np.ndarray) -> None:
    """Advance ``state`` (in place) by ``dt`` [s] with voltages [V] and loads [N m] held.

    ``work`` is scratch space of shape (5, PLANT_STATE_SIZE) so the step allocates nothing.
    """
    h = dt / p.substeps
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    n = state.shape[0]
    for _ in range(p.substeps):
        _plant_derivative(p, state, v_left, v_right, load_left, load_right, k1)
        for j in range(n):
            tmp[j] = state[j] + 0.5 * h * k1[j]
        _plant_derivative(p, tmp, v_left, v_right, load_left, load_right, k2)
        for j in range(n):
            tmp[j] = state[j] + 0.5 * h * k2[j]
        _plant_derivative(p, tmp, v_left, v_right, load_left, load_right, k3)
        for j in range(n):
            tmp[j] = state[j] + h * k3[j]
        _plant_derivative(p, tmp, v_left, v_right, load_left, load_right, k4)
        for j in range(n):
            state[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


def new_work() -> np.ndarray:
    """Scratch space for ``plant_step``."""
    return np.zeros((5, PLANT_STATE_SIZE))


# Layout of the disturbance-constant vector of ``drive_plant`` (see ``disturbance_vector``).
DIST_SIZE = 9


# Layout of the disturbance vector (``disturbance_vector``): (42)/(44) and the load torques.
D_STEP_TIME = 0         # [s]
D_STEP_AMPLITUDE = 1    # [rad/s^3]
D_SINE_AMPLITUDE = 2    # [rad/s^3]
D_SINE_FREQUENCY = 3    # [rad/s]
D_PHASE_LEFT = 4        # [rad]
D_PHASE_RIGHT = 5       # [rad]
D_NOISE_PERIOD = 6      # [s]
D_LOAD_LEFT = 7         # [N m]
D_LOAD_RIGHT = 8        # [N m]


def disturbance_vector(params: PlantParams) -> np.ndarray:
    """The plant's disturbance settings as ``drive_plant`` takes them (``D_*`` above)."""
    d = params.disturbance
    return np.array([d.step_time, d.step_amplitude, d.sine_amplitude, d.sine_frequency,
                     d.left_phase, d.right_phase, d.noise_period, d.left_load_torque,
                     d.right_load_torque])


@kernel
def noise_index(t: float, noise_period: float) -> int:
    """Index of the noise sample in force at time ``t`` [s]."""
    return int(t / noise_period + 1e-9)


@kernel
def drive_plant(p: PlantConstants, state: np.ndarray, dist: np.ndarray, t: float, v_left: float,
                v_right: float, noise_left: float, noise_right: float, dt: float,
                work: np.ndarray) -> tuple[float, float]:
    """Apply the voltages [V] over ``[t, t + dt)`` with the disturbances; advance ``state``.

    ``d(t)`` of (42)/(44) [rad/s^3] enters (18) where ``c u`` does, so it is applied as the
    equivalent voltage ``d / c`` of each wheel. The offline simulator and the ``sim_plant``
    node both call this. Returns ``(d_left, d_right)``.
    """
    d_l = disturbance_value(t, dist[D_STEP_TIME], dist[D_STEP_AMPLITUDE],
                            dist[D_SINE_AMPLITUDE], dist[D_SINE_FREQUENCY], dist[D_PHASE_LEFT],
                            noise_left)
    d_r = disturbance_value(t, dist[D_STEP_TIME], dist[D_STEP_AMPLITUDE],
                            dist[D_SINE_AMPLITUDE], dist[D_SINE_FREQUENCY], dist[D_PHASE_RIGHT],
                            noise_right)
    plant_step(p, state, v_left + d_l / input_gain(p.left), v_right + d_r / input_gain(p.right),
               dist[D_LOAD_LEFT], dist[D_LOAD_RIGHT], dt, work)
    return d_l, d_r


@dataclass(frozen=True)
class PlantNodeSettings:
    """How the ``sim_plant`` node paces the simulation (not part of the physics)."""

    pacing: str = spec('lockstep', unit='-', choices=('lockstep', 'realtime'), read_only=True,
                       description='lockstep: advance one step once both voltages answering '
                                   'it arrived (deterministic, as fast as the graph allows); '
                                   'realtime: wall clock, the newest voltages held.')
    stop_time: float = spec(0.0, unit='s', low=0.0, high=1e7, read_only=True,
                            description='Simulated time after which the plant stops stepping '
                                        '(0 = never).')
    resend_timeout: float = spec(0.5, unit='s', low=0.01, high=60.0,
                                 description='Lockstep: wall time without an answer after '
                                             'which the current step is published again.')
    start_timeout: float = spec(30.0, unit='s', low=0.1, high=600.0,
                                description='Lockstep: longest wait for the controllers to '
                                            'be discovered before starting anyway.')
    min_encoder_subscribers: int = spec(2, unit='-', low=0, high=100, read_only=True,
                                        description='Lockstep: subscribers of joint_states '
                                                    'to wait for (the motors; 3 with a '
                                                    'recorder).')
    min_pose_subscribers: int = spec(1, unit='-', low=0, high=100, read_only=True,
                                     description='Lockstep: subscribers of odom to wait for.')
    observers: int = spec(0, unit='-', low=0, high=10, read_only=True,
                          description='Observers publishing on topic observed (the '
                                      'launcher\'s monitor) to discover before starting; in '
                                      'lockstep they are part of the barrier: step k is '
                                      'published only once each holds every sample up to 50 '
                                      'steps before it (mower_sim.plant.lockstep).')
    realtime_max_slip: float = spec(0.05, unit='-', low=0.0, high=1.0,
                                    description='Realtime: sim-time slip, as a fraction of '
                                                'the wall time, beyond which the run says '
                                                'so (WARN and a note; the simulator\'s '
                                                'pacing, not a failure of the controllers).')
    realtime_min_answered: float = spec(0.95, unit='-', low=0.0, high=1.0,
                                        description='Realtime: smallest fraction of encoder '
                                                    'samples answered by both wheels in a run '
                                                    'that keeps up (below it: ERROR).')
    faults: FaultParams = group(FaultParams, description='Fault injection (tests).')

    def __post_init__(self) -> None:
        check_fields(self)


# The parameter groups the ``sim_plant`` node declares (``mower_sim.config.files.GROUPS``).
PLANT_GROUPS: dict[str, type] = {'plant': PlantParams, 'node': PlantNodeSettings}
