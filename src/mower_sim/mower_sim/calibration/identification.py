"""Identification of a wheel's motor model (18) from its voltage and its measured speed.

From voltage to speed the motor of (14)-(18) is ``x1'' = a x1' + b x1 + c u``: the transfer
function ``c / (s^2 - a s - b)``. Voltage and speed alone determine exactly these three
numbers (equivalently its two poles and its gain), which are all the speed law (41) and the
observer (20) use. The six physical constants of (17) (R, L, J, B, k_t, k_v) are not
determined by them: scaling J, B and k_t together changes none of a, b, c. So three must come
from elsewhere: R from a multimeter across the terminals, k_v from the datasheet (or from the
voltage a wheel spun by hand generates), J from the datasheet (it changes nothing the
controllers use); ``physical_model`` solves L, B and k_t from a, b, c and those three.

The fit is an output-error least-squares fit (``scipy.optimize.least_squares``): the model,
discretised exactly with the voltage held over each sample period, is driven by the recorded
voltages and its speed compared with the recorded one. The record need not start at rest: the
response to the unknown initial state (a combination of the model's two modes) is projected
out at each step of the search (variable projection). Samples missing from the record (a
best-effort encoder topic drops some) are left out of the comparison, their voltage held. Where
a period's voltage is not known at all, the record is cut there and each piece gets its own
initial state. The confidence intervals come from the Jacobian at the optimum (white residuals
assumed, which the encoder noise nearly is), at 95 %. A record that does not determine a, b
and c to ``MAX_RELATIVE_CI`` is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.optimize import least_squares
from scipy.signal import lfilter

from mower_control.errors import MowerError
from mower_control.laws.motor_model import MotorParams

# A parameter whose 95 % interval is wider than this (relative) is not identified.
MAX_RELATIVE_CI = 0.05
# Below these the record holds no excitation at all (robot standing still, driver off).
MIN_VOLTAGE_SPAN_V = 1.0
MIN_SPEED_SPAN_RAD_S = 0.2
Z95 = 1.959964
# A piece of record between two periods of unknown voltage shorter than this tells little
# once its own initial state is projected out.
MIN_PIECE_SAMPLES = 20


class IdentificationError(MowerError):
    """The record cannot identify the motor; the message says why."""


@dataclass(frozen=True)
class Identified:
    """a [1/s], b [1/s^2], c [rad/(V s^3)] of (18), their 95 % half-intervals, and the fit."""

    a: float
    b: float
    c: float
    ci_a: float
    ci_b: float
    ci_c: float
    rms_residual: float      # [rad/s]
    samples: int

    def relative_ci(self) -> dict[str, float]:
        return {'a': self.ci_a / abs(self.a), 'b': self.ci_b / abs(self.b),
                'c': self.ci_c / abs(self.c)}


def discrete_model(a: float, b: float, c: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator (in z^-1) of (18) from voltage to speed, the voltage held
    over each step ``dt`` [s] (zero-order hold, exact)."""
    A = np.array([[0.0, 1.0], [b, a]])
    B = np.array([0.0, c])
    # Van Loan: expm of [[A, B], [0, 0]] dt gives Ad and Bd together.
    m = np.zeros((3, 3))
    m[:2, :2] = A * dt
    m[:2, 2] = B * dt
    e = expm(m)
    ad, bd = e[:2, :2], e[:2, 2]
    # y_k = C x_k with C = [1, 0]: transfer function C (zI - Ad)^-1 Bd.
    den = np.array([1.0, -np.trace(ad), np.linalg.det(ad)])
    num = np.array([0.0, bd[0], ad[0, 1] * bd[1] - ad[1, 1] * bd[0]])
    return num, den


def simulate(a: float, b: float, c: float, voltage: np.ndarray, dt: float) -> np.ndarray:
    """Speeds at each sample [rad/s] from rest, ``voltage[k]`` held over ``[t_k, t_k+1)``."""
    num, den = discrete_model(a, b, c, dt)
    return lfilter(num, den, voltage)


def free_modes(a: float, b: float, dt: float, count: int) -> np.ndarray:
    """``(count, 2)``: the two modes of (18) sampled every ``dt``; any initial state's speed
    response is a combination of them (real poles, or a complex pair as cos and sin)."""
    poles = np.roots([1.0, -a, -b]) * dt          # s^2 - a s - b = 0, times dt
    k = np.arange(count)
    if abs(poles[0].imag) < 1e-12:
        return np.column_stack([np.exp(poles[0].real * k), np.exp(poles[1].real * k)])
    r, w = poles[0].real, abs(poles[0].imag)
    return np.column_stack([np.exp(r * k) * np.cos(w * k), np.exp(r * k) * np.sin(w * k)])


def pieces(voltage: np.ndarray, min_length: int = MIN_PIECE_SAMPLES) -> list[tuple[int, int]]:
    """``[(start, stop), ...]``: the runs of samples ``start .. stop - 1`` that the recorded
    voltages connect. A period k whose voltage is unknown (NaN: the driver's report of it is
    not in the bag) leaves the state at sample k + 1 unknown, so a new piece starts there;
    sample k still ends the piece before. Runs shorter than ``min_length`` samples are left
    out."""
    unknown = np.flatnonzero(~np.isfinite(voltage))
    starts = np.r_[0, unknown + 1]
    stops = np.r_[unknown + 1, len(voltage)]
    return [(int(a), int(b)) for a, b in zip(starts, stops) if b - a >= min_length]


def with_initial_state(a: float, b: float, c: float, voltage: np.ndarray, dt: float,
                       speed: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """The model's speeds for the recorded voltages, plus on each piece (``pieces``) the free
    response that best fits the ``seen`` samples of ``speed`` (its unknown initial state,
    projected out); NaN outside the pieces."""
    num, den = discrete_model(a, b, c, dt)
    out = np.full(len(voltage), np.nan)
    parts = pieces(voltage)
    longest = max((stop - start for start, stop in parts), default=0)
    modes = free_modes(a, b, dt, longest)
    for start, stop in parts:
        u = np.nan_to_num(voltage[start:stop])      # the last one acts after the piece
        forced = lfilter(num, den, u)
        m, use = modes[:stop - start], seen[start:stop]
        weights, *_ = np.linalg.lstsq(m[use], speed[start:stop][use] - forced[use],
                                      rcond=None)
        out[start:stop] = forced + m @ weights
    return out


def check_excitation(speed: np.ndarray, voltage: np.ndarray) -> None:
    """Refuse a record that cannot identify anything, saying why (``speed`` without the
    missing samples)."""
    if len(speed) < 100:
        raise IdentificationError(f'only {len(speed)} samples: record at least a few seconds '
                                  'of the calibrate scenario')
    v_span = float(np.ptp(voltage))
    if v_span < MIN_VOLTAGE_SPAN_V:
        raise IdentificationError(
            f'no excitation: the voltage spans {v_span:.3g} V (needs at least '
            f'{MIN_VOLTAGE_SPAN_V:g} V); was the calibrate scenario running and the driver on?')
    s_span = float(np.ptp(speed))
    if s_span < MIN_SPEED_SPAN_RAD_S:
        raise IdentificationError(
            f'no excitation: the wheel speed spans {s_span:.3g} rad/s under {v_span:.3g} V '
            f'(needs at least {MIN_SPEED_SPAN_RAD_S:g} rad/s); is the wheel blocked, or the '
            'encoder not read?')


def identify(speed: np.ndarray, voltage: np.ndarray, dt: float,
             guess: MotorParams = MotorParams()) -> Identified:
    """Fit a, b, c of (18) to one wheel's record.

    Parameters
    ----------
    speed : ndarray
        Measured wheel speed at each sample [rad/s]; NaN where the sample is missing.
    voltage : ndarray
        The voltage applied from each sample to the next [V]; NaN where it is not known
        (the record is then fitted in pieces, ``pieces``).
    dt : float
        Sample period [s].
    guess : MotorParams
        Where the search starts (the datasheet's motor).

    Raises
    ------
    IdentificationError
        If the record does not excite the motor enough to determine a, b and c.
    """
    speed = np.asarray(speed, dtype=float)
    voltage = np.asarray(voltage, dtype=float)
    parts = pieces(voltage)
    inside = np.zeros(len(speed), dtype=bool)
    for start, stop in parts:
        inside[start:stop] = True
    seen = np.isfinite(speed) & inside
    check_excitation(speed[seen], voltage[np.isfinite(voltage)])
    scale = float(np.std(speed[seen])) or 1.0

    # Search in logs: a < 0, b < 0, c > 0 always, and relative steps suit all three.
    def residual(p: np.ndarray) -> np.ndarray:
        a, b, c = -math.exp(p[0]), -math.exp(p[1]), math.exp(p[2])
        model = with_initial_state(a, b, c, voltage, dt, speed, seen)
        return (model[seen] - speed[seen]) / scale

    x0 = np.log([-guess.a, -guess.b, guess.c])
    fit = least_squares(residual, x0, method='lm', x_scale='jac')
    a, b, c = -math.exp(fit.x[0]), -math.exp(fit.x[1]), math.exp(fit.x[2])
    r = fit.fun * scale
    dof = max(1, len(r) - 3 - 2 * len(parts))    # a, b, c and each piece's initial state
    sigma2 = float(r @ r) / dof
    jac = fit.jac * scale
    try:
        cov = sigma2 * np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        cov = np.full((3, 3), np.inf)
    # Delta method: d(value) = |value| d(log value).
    half = Z95 * np.sqrt(np.maximum(np.diag(cov), 0.0)) * np.abs([a, b, c])
    result = Identified(a, b, c, float(half[0]), float(half[1]), float(half[2]),
                        math.sqrt(float(r @ r) / len(r)), len(r))
    wide = {k: v for k, v in result.relative_ci().items()
            if not math.isfinite(v) or v > MAX_RELATIVE_CI}
    if wide:
        names = ', '.join(f'{k} +-{100 * v:.3g} %' for k, v in wide.items())
        raise IdentificationError(
            f'the record does not excite the motor enough: 95 % intervals {names} (need '
            f'<= {100 * MAX_RELATIVE_CI:g} %); record the whole calibrate scenario, steps and '
            'PRBS, with the wheels free')
    return result


def physical_model(a: float, b: float, c: float, resistance: float, emf_constant: float,
                   inertia: float) -> MotorParams:
    """The motor constants that give ``a, b, c`` with the measured R, k_v and J.

    From (17)/(18): ``c = k_t / (L J)``, ``a = -(R/L + B/J)``, ``b = -(R B + k_v k_t)/(L J)``.
    Eliminating B and k_t leaves ``R^2 z^2 + R a z - (b + k_v c) = 0`` for ``z = 1/L``, whose
    positive root gives L; then ``B = -J (a + R/L)`` and ``k_t = c L J``.

    Raises
    ------
    IdentificationError
        If no positive L and B reproduce ``a, b, c`` with these R and k_v.
    """
    q = b + emf_constant * c
    disc = (resistance * a) ** 2 + 4.0 * resistance ** 2 * q
    if disc < 0.0:
        raise IdentificationError(f'no inductance gives a = {a:.4g}, b = {b:.4g}, c = {c:.4g} '
                                  f'with R = {resistance} Ohm and k_v = {emf_constant}: check '
                                  'them')
    z = (-resistance * a + math.sqrt(disc)) / (2.0 * resistance ** 2)
    if z <= 0.0:
        raise IdentificationError('the identified model needs a negative inductance with '
                                  f'R = {resistance} Ohm and k_v = {emf_constant}: check them')
    inductance = 1.0 / z
    damping = -inertia * (a + resistance / inductance)
    if damping < 0.0:
        raise IdentificationError(f'the identified model needs a negative damping ({damping:.4g}'
                                  f' N m s/rad) with R = {resistance} Ohm and k_v = '
                                  f'{emf_constant}: check them')
    return MotorParams(resistance=resistance, inductance=inductance, inertia=inertia,
                       emf_constant=emf_constant, torque_constant=c * inductance * inertia,
                       damping=damping)
