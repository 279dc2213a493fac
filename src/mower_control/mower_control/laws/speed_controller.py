"""Wheel-speed controller: ESO plus sliding-mode law (36)-(41), or the PID baseline.

One controller drives one motor. Per step it

1. advances the ESO (20) with the voltage applied over the last step and the new speed,
2. holds the raw wheel setpoint between its samples (as it came, or first-order) and filters
   it into ``(x1d, x1d', x1d'')`` (optional, see ``setpoint_filter``), with a rate bound the
   battery can actually deliver,
3. evaluates the surface (36) ``s4 = c1 n_e + n_e'`` with ``n_e = x1d - x1``,
4. computes the corrected law (41)
   ``u = (c1 n_e' + x1d'' - a x2 - b x1 - d_hat + R(s4)) / c``
   (printed with ``c1 n_e`` and exponent ``sigma``; docs/paper_notes.md M6, M7),
   or ``u = K_p n_e + K_i int(n_e) + K_d n_e'`` for PID,
5. clamps ``u`` to the battery voltage (none in the ``paper`` profile).

``x2`` (acceleration) comes from the observer (``x2_hat``, for hardware) or from the plant
(its true acceleration, which is what the paper's figures behave like; docs/paper_notes.md V3).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mower_control._jit import kernel, runtime
from mower_control.laws.eso import eso_gains, eso_step
from mower_control.laws.motor_model import MotorParams
from mower_control.parameters import check_fields, group, spec
from mower_control.laws.reaching_laws import (LAW_CODES, LAW_PID, eerl, fprrl, ifprrl, LAW_EERL,
                                              LAW_FPRRL)
from mower_control.laws.setpoint_filter import (first_order_hold, setpoint_filter_step,
                                                third_order_filter_step)


@dataclass(frozen=True)
class FprrlParams:
    """FPRRL (38) and IFPRRL (39) constants, Table 1 (FPRRL and Improved FPRRL rows)."""

    k: float = spec(10.0, unit='rad^(1-varpi)/s^(2-2 varpi)', low=0.0, high=1e6,
                    description='Gain k of the fractional power term.')
    rho: float = spec(0.1, unit='-', low=1e-6, high=1.0,
                      description='rho in (38)/(39), 0 < rho < 1.')
    sigma: float = spec(0.01, unit='-', low=1e-9, high=0.1,
                        description='Base sigma of sigma^|s4| in (38)/(39), 0 < sigma < 0.1.')
    varpi: float = spec(0.3, unit='-', low=1e-6, high=1.0,
                        description='Exponent varpi of |s4| (Table 1 prints it as sigma).')
    epsilon: float = spec(1.0, unit='1/s', low=0.0, high=1e6,
                          description='Gain epsilon of the added proportional term (IFPRRL, '
                                      '39); unused by FPRRL.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class EerlParams:
    """EERL constants, Table 1 (EERL row)."""

    k: float = spec(0.2, unit='-', low=0.0, high=1e6, description='Gain k.')
    delta: float = spec(0.1, unit='-', low=1e-6, high=1.0, description='delta, 0 < delta < 1.')
    alpha: float = spec(20.0, unit='-', low=0.0, high=1e6,
                        description='alpha of exp(-alpha|s|^p).')
    p: float = spec(10.0, unit='-', low=0.0, high=100.0, description='Exponent p of |s4|^p.')
    varpi: float = spec(0.3, unit='-', low=1e-6, high=1.0, description='Exponent varpi of |s4|.')
    epsilon: float = spec(10.0, unit='1/s', low=0.0, high=1e6,
                          description='Gain epsilon of the proportional term.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class PidParams:
    """PID baseline, Table 1 (PID row): ``u = K_p n_e + K_i int n_e dt + K_d n_e'``."""

    kp: float = spec(8.0, unit='V s/rad', low=0.0, high=1e6, description='Proportional gain K_p.')
    ki: float = spec(30.0, unit='V/rad', low=0.0, high=1e6,
                     description='Integral gain K_i (Table 1 prints it as T_I = 30).')
    kd: float = spec(0.0, unit='V s^2/rad', low=0.0, high=1e6, description='Derivative gain K_d.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class SpeedControllerParams:
    """Everything one wheel-speed controller needs (YAML keys equal these names)."""

    control_law: str = spec('IFPRRL', unit='-', choices=tuple(LAW_CODES),
                            description='Speed law: IFPRRL (39, the paper), FPRRL (38), EERL or '
                                        'PID.')
    surface_gain: float = spec(10.0, unit='1/s', low=1e-6, high=1e4,
                               description='c1 of the sliding surface (36), c1 > 0 (not printed; '
                                           '10 reproduces Figs. 12-13).')
    eso_bandwidth: float = spec(60.0, unit='rad/s', low=1e-3, high=1e4,
                                description='ESO bandwidth omega_o, eq. (24).')
    acceleration_source: str = spec('observer', unit='-', choices=('observer', 'plant'),
                                    description='x2 in (41): the ESO estimate x2_hat (hardware) '
                                                'or the measured acceleration (reproduction).')
    voltage_limit: float = spec(24.0, limit=True, unit='V', low=0.0, high=1e4,
                                description='Clamp of the applied voltage; 0 = no clamp '
                                            '(the paper profile only).')
    setpoint_filter_bandwidth: float = spec(0.0, unit='1/s', low=0.0, high=1e4,
                                            description='A of the wheel-setpoint filter; 0 = '
                                                        'setpoint used raw, derivatives zero.')
    setpoint_rate_limit: float = spec(0.0, limit=True, unit='rad/s^2', low=0.0, high=1e6,
                                      description='Bound of the filtered setpoint rate; 0 = none.')
    setpoint_hold: str = spec('zero', unit='-', choices=('zero', 'linear'),
                              description='The setpoint between its samples: zero = as it '
                                          'came (a staircase); linear = a first-order hold '
                                          'that reaches each sample one setpoint period '
                                          '(1 / kinematic_rate) after it arrived.')
    setpoint_filter_order: int = spec(2, unit='-', low=2, high=3,
                                      description='2: the filter of the form of (35), whose '
                                                  'x1d\'\' steps with the slope of its input; '
                                                  '3: three poles at -A, continuous x1d\'\'.')
    setpoint_voltage_margin: float = spec(0.9, unit='-', low=0.05, high=1.0,
                                          description='Fraction of voltage_limit the rate bound '
                                                      'may plan to use at the present speed.')
    model: MotorParams = group(MotorParams, description='Nominal motor model of the law and ESO.')
    fprrl: FprrlParams = group(FprrlParams, description='FPRRL / IFPRRL constants.')
    eerl: EerlParams = group(EerlParams, description='EERL constants.')
    pid: PidParams = group(PidParams, description='PID constants.')

    def __post_init__(self) -> None:
        check_fields(self)

    def constants(self, setpoint_period: float = 0.0) -> 'SpeedLawConstants':
        """Flatten into the tuple the step kernel takes (gains derived here, once).

        ``setpoint_period`` [s] is the period of the setpoint samples (1 / kinematic_rate),
        the ramp time of ``setpoint_hold: linear``; 0 (a constant setpoint) holds it as it is.
        """
        m = self.model
        a, b, c = m.a, m.b, m.c
        beta1, beta2, beta3 = eso_gains(a, b, self.eso_bandwidth)
        f, e, p = self.fprrl, self.eerl, self.pid
        return SpeedLawConstants(
            law=LAW_CODES[self.control_law], c1=self.surface_gain,
            fp_k=f.k, fp_rho=f.rho, fp_sigma=f.sigma, fp_varpi=f.varpi, fp_epsilon=f.epsilon,
            ee_k=e.k, ee_delta=e.delta, ee_alpha=e.alpha, ee_p=e.p, ee_varpi=e.varpi,
            ee_epsilon=e.epsilon,
            kp=p.kp, ki=p.ki, kd=p.kd,
            a=a, b=b, c=c, beta1=beta1, beta2=beta2, beta3=beta3,
            plant_acceleration=self.acceleration_source == 'plant',
            voltage_limit=self.voltage_limit, filter_bandwidth=self.setpoint_filter_bandwidth,
            rate_limit=self.setpoint_rate_limit, voltage_margin=self.setpoint_voltage_margin,
            hold_period=setpoint_period if self.setpoint_hold == 'linear' else 0.0,
            third_order=self.setpoint_filter_order == 3)


class SpeedLawConstants(NamedTuple):
    """Flat constants of one speed controller, as the step kernel takes them."""

    law: int
    c1: float
    fp_k: float
    fp_rho: float
    fp_sigma: float
    fp_varpi: float
    fp_epsilon: float
    ee_k: float
    ee_delta: float
    ee_alpha: float
    ee_p: float
    ee_varpi: float
    ee_epsilon: float
    kp: float
    ki: float
    kd: float
    a: float
    b: float
    c: float
    beta1: float
    beta2: float
    beta3: float
    plant_acceleration: bool
    voltage_limit: float
    filter_bandwidth: float
    rate_limit: float
    voltage_margin: float
    hold_period: float
    third_order: bool


# Layout of the controller's state vector (float64 array of STATE_SIZE).
S_READY = 0      # 0 until the first measurement initialised the state
S_X1_HAT = 1     # ESO speed estimate [rad/s]
S_X2_HAT = 2     # ESO acceleration estimate [rad/s^2]
S_X3_HAT = 3     # ESO disturbance estimate d_hat [rad/s^3]
S_U = 4          # voltage applied over the last step [V]
S_INTEGRAL = 5   # PID integral of n_e [rad]
S_R = 6          # filtered setpoint x1d [rad/s]
S_R_DOT = 7      # its rate x1d' [rad/s^2]
S_R_DDOT = 8     # and x1d'' [rad/s^3] (third-order filter)
S_HOLD_START = 9   # first-order hold: where the present ramp started [rad/s]
S_HOLD_TARGET = 10  # the sample it ramps to [rad/s]
S_HOLD_AGE = 11    # time since that sample arrived [s]
STATE_SIZE = 12


class SpeedOutputs(NamedTuple):
    """What one step of ``speed_control_step`` returns."""

    voltage: float                 # applied voltage u, after the clamp [V]
    command_voltage: float         # u of (41) before the clamp [V]
    setpoint: float                # x1d [rad/s]
    setpoint_rate: float           # x1d' [rad/s^2]
    setpoint_accel: float          # x1d'' [rad/s^3]
    surface: float                 # s4 of (36) [rad/s^2]
    speed_error: float             # n_e = x1d - x1 [rad/s]
    disturbance_estimate: float    # d_hat, the ESO's third state [rad/s^3]


OUT_NAMES = SpeedOutputs._fields


def new_state() -> np.ndarray:
    """Return a fresh (uninitialised) controller state vector."""
    return np.zeros(STATE_SIZE)


@kernel
def reaching_term(p: SpeedLawConstants, s: float) -> float:
    """``R(s4)`` of the selected sliding-mode law [rad/s^2]."""
    if p.law == LAW_EERL:
        return eerl(s, p.ee_k, p.ee_delta, p.ee_alpha, p.ee_p, p.ee_varpi, p.ee_epsilon)
    if p.law == LAW_FPRRL:
        return fprrl(s, p.fp_k, p.fp_rho, p.fp_sigma, p.fp_varpi)
    return ifprrl(s, p.fp_k, p.fp_rho, p.fp_sigma, p.fp_varpi, p.fp_epsilon)


@kernel
def speed_control_step(p: SpeedLawConstants, st: np.ndarray, setpoint: float, speed: float,
                       acceleration: float, dt: float) -> SpeedOutputs:
    """One step of the wheel-speed controller.

    Parameters
    ----------
    p : SpeedLawConstants
    st : ndarray, shape (STATE_SIZE,)
        Controller state, updated in place.
    setpoint : float
        Raw wheel-speed setpoint [rad/s].
    speed : float
        Measured wheel speed x1 [rad/s].
    acceleration : float
        Measured wheel acceleration [rad/s^2]; used only with ``plant_acceleration``.
    dt : float
        Time since the previous step [s]; ignored on the first step.

    Returns
    -------
    SpeedOutputs
    """
    if st[S_READY] == 0.0:
        st[S_X1_HAT] = speed
        st[S_X2_HAT] = acceleration if p.plant_acceleration else 0.0
        st[S_X3_HAT] = 0.0
        st[S_U] = 0.0
        st[S_INTEGRAL] = 0.0
        st[S_R] = speed
        st[S_R_DOT] = 0.0
        st[S_R_DDOT] = 0.0
        st[S_HOLD_START] = setpoint
        st[S_HOLD_TARGET] = setpoint
        st[S_HOLD_AGE] = p.hold_period
        st[S_READY] = 1.0
        dt = 0.0
    else:
        eso_step(st[S_X1_HAT:S_X3_HAT + 1], speed, st[S_U], p.a, p.b, p.c,
                 p.beta1, p.beta2, p.beta3, dt)

    if p.hold_period > 0.0:
        setpoint = first_order_hold(st[S_HOLD_START:S_HOLD_AGE + 1], setpoint, p.hold_period,
                                    dt)
    # Setpoint and its derivatives (x1d, x1d', x1d'').
    if p.filter_bandwidth > 0.0:
        lo, hi = -1e300, 1e300
        if p.rate_limit > 0.0:
            lo, hi = -p.rate_limit, p.rate_limit
        if p.voltage_limit > 0.0:
            # The steady acceleration of (18) at this speed, x2 = -(b x1 + c U)/a, bounds
            # what the battery can deliver; plan with a margin below the clamp.
            u_plan = p.voltage_margin * p.voltage_limit
            hi = min(hi, max(0.0, -(p.b * speed + p.c * u_plan) / p.a))
            lo = max(lo, min(0.0, -(p.b * speed - p.c * u_plan) / p.a))
        if p.third_order:
            x1d, x1d_dot, x1d_ddot = third_order_filter_step(st[S_R:S_R_DDOT + 1], setpoint,
                                                             p.filter_bandwidth, lo, hi, dt)
        else:
            x1d, x1d_dot, x1d_ddot = setpoint_filter_step(st[S_R:S_R_DOT + 1], setpoint,
                                                          p.filter_bandwidth, lo, hi, dt)
    else:
        x1d, x1d_dot, x1d_ddot = setpoint, 0.0, 0.0

    x2 = acceleration if p.plant_acceleration else st[S_X2_HAT]
    d_hat = st[S_X3_HAT]
    n_e = x1d - speed
    n_e_dot = x1d_dot - x2
    s4 = p.c1 * n_e + n_e_dot                                   # (36)

    if p.law == LAW_PID:
        integral = st[S_INTEGRAL] + n_e * dt
        u = p.kp * n_e + p.ki * integral + p.kd * n_e_dot
        # Anti-windup: keep the integral only while the output is not pushed into the clamp.
        if p.voltage_limit <= 0.0 or abs(u) <= p.voltage_limit or u * n_e < 0.0:
            st[S_INTEGRAL] = integral
    else:
        # (41) as corrected: c1 n_e' (printed c1 n_e), -a x2 - b x1 (printed +), R(s4).
        u = (p.c1 * n_e_dot + x1d_ddot - p.a * x2 - p.b * speed - d_hat
             + reaching_term(p, s4)) / p.c

    u_applied = u
    if p.voltage_limit > 0.0:
        if u_applied > p.voltage_limit:
            u_applied = p.voltage_limit
        elif u_applied < -p.voltage_limit:
            u_applied = -p.voltage_limit
    st[S_U] = u_applied
    return SpeedOutputs(u_applied, u, x1d, x1d_dot, x1d_ddot, s4, n_e, d_hat)


class SpeedController:
    """A speed controller with its state: what a motor-controller node holds.

    ``step`` runs the kernel the offline simulator compiles, interpreted (``mower_control._jit``).
    """

    def __init__(self, params: SpeedControllerParams, setpoint_period: float = 0.0) -> None:
        self.params = params
        self.setpoint_period = setpoint_period
        self._constants = params.constants(setpoint_period)
        self.state = new_state()
        self._step = runtime(speed_control_step, self._constants, new_state(), 0.0, 0.0, 0.0,
                             0.0)

    def set_params(self, params: SpeedControllerParams) -> None:
        """Adopt new (already validated) parameters; the observer state is kept."""
        self.params = params
        self._constants = params.constants(self.setpoint_period)

    def reset(self) -> None:
        """Forget the observer, filter and integral; the next step re-initialises them."""
        self.state[:] = 0.0

    def step(self, setpoint: float, speed: float, acceleration: float,
             dt: float) -> SpeedOutputs:
        """Run one step of the kernel."""
        return self._step(self._constants, self.state, setpoint, speed, acceleration, dt)
