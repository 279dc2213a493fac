"""Wheel-setpoint filters: (x1d, x1d', x1d'') for the motor law (41).

The law (41) needs the first and second derivative of each wheel-speed setpoint. The
kinematic loop updates the setpoint as a staircase (100 Hz by default); taking its
derivatives as zero makes the cascade limit-cycle (docs/paper_notes.md D1). Two stages
make the triple:

1. ``first_order_hold`` (optional) turns the staircase into a continuous line through the
   samples, one setpoint period late: a step of the staircase no longer reaches the filter.
2. A filter with a bound on the rate ``r'`` (the wheel acceleration the setpoint may ask for):

   * ``setpoint_filter_step``, second order, of the form of the paper's differentiator (35),
     ``r'' = -2 A^2 (r - n) - A r'``. Its ``r''`` steps wherever its input's slope steps,
     and x1d'' enters the voltage (41) directly: each step is a step of ``x1d'' / c`` volts.
   * ``third_order_filter_step``, three poles at ``-A``. Its ``r''`` is continuous for any
     input, and its ``r'''`` too for a continuous input, so the voltage of (41) takes
     neither steps nor kinks from the setpoint (docs/chattering.md).

Both are discretised semi-implicitly (the highest derivative first), so ``r'`` is exactly the
per-step slope of ``r`` and ``r''`` exactly that of ``r'``.
"""

import math

import numpy as np

from mower_control._jit import kernel


@kernel
def setpoint_filter_step(state: np.ndarray, target: float, bandwidth: float, rate_low: float,
                         rate_high: float, dt: float) -> tuple[float, float, float]:
    """Advance the filter ``state = [r, r']`` (in place) towards ``target`` [rad/s].

    Parameters
    ----------
    state : ndarray, shape (2,)
        Filtered setpoint [rad/s] and its rate [rad/s^2].
    target : float
        Raw setpoint from the kinematic controller [rad/s].
    bandwidth : float
        ``A`` [1/s]; the filter's natural frequency is ``sqrt(2) A``.
    rate_low, rate_high : float
        Bounds of ``r'`` [rad/s^2] for this step (``rate_low <= 0 <= rate_high``).
    dt : float
        Step [s]; 0 leaves the state unchanged.

    Returns
    -------
    tuple of float
        ``(r, r', r'')`` after the step.
    """
    r, rd = state[0], state[1]
    if dt <= 0.0:
        return r, rd, 0.0
    rdd = -2.0 * bandwidth * bandwidth * (r - target) - bandwidth * rd
    rd_new = rd + dt * rdd
    if rd_new > rate_high:
        rd_new = rate_high
    elif rd_new < rate_low:
        rd_new = rate_low
    rdd = (rd_new - rd) / dt
    r_new = r + dt * rd_new
    state[0] = r_new
    state[1] = rd_new
    return r_new, rd_new, rdd


@kernel
def first_order_hold(hold: np.ndarray, target: float, period: float, dt: float) -> float:
    """The value at this step of a straight ramp towards the newest sample ``target``.

    ``hold = [start, target, age]`` is updated in place. A new sample starts a new ramp from
    where the old one is now, so the output is continuous however the samples are timed
    (late, early, missing); it reaches each sample ``period`` [s] after it arrived. A sample
    equal to the previous one needs no new ramp: it lies on the same line.
    """
    age = hold[2] + dt
    if target != hold[1]:
        hold[0] = hold[0] + (hold[1] - hold[0]) * min(1.0, age / period)
        hold[1] = target
        age = 0.0
    hold[2] = age
    return hold[0] + (hold[1] - hold[0]) * min(1.0, age / period)


@kernel
def soft_clip(x: float, low: float, high: float) -> float:
    """``x`` clipped to ``[low, high]`` (``low <= 0 <= high``) with a continuous slope.

    The identity up to half of each bound, then a tanh knee that approaches the bound.
    """
    if x > 0.5 * high:
        if high <= 0.0:
            return 0.0
        knee = 0.5 * high
        return knee + knee * math.tanh((x - knee) / knee)
    if x < 0.5 * low:
        if low >= 0.0:
            return 0.0
        knee = 0.5 * low
        return knee + knee * math.tanh((x - knee) / knee)
    return x


@kernel
def third_order_filter_step(state: np.ndarray, target: float, bandwidth: float,
                            rate_low: float, rate_high: float,
                            dt: float) -> tuple[float, float, float]:
    """Advance ``state = [r, r', r'']`` (in place) towards ``target`` [rad/s].

    Three nested loops, each three times faster than the one around it: the wanted rate
    ``soft_clip(A/3 (n - r))`` within the rate bounds, the wanted ``r''`` =
    ``A (wanted rate - r')``, and ``r''`` relaxing to it at ``3 A``. Without the bound that
    is ``r''' = A^3 (n - r) - 3 A^2 r' - 3 A r''``: three poles at ``-A``, no overshoot of a
    step, a lag of ``3 / A`` behind a ramp. The bound acts through the wanted rate with a soft
    knee, so that leaving it does not step ``r''`` either; ``r'`` may pass a bound that falls
    quickly by what its ``r''`` needs to turn.

    Parameters
    ----------
    state : ndarray, shape (3,)
    target : float
        Input: the held setpoint [rad/s].
    bandwidth : float
        ``A`` [1/s].
    rate_low, rate_high : float
        Bounds of ``r'`` [rad/s^2] for this step (``rate_low <= 0 <= rate_high``).
    dt : float
        Step [s]; 0 leaves the state unchanged.

    Returns
    -------
    tuple of float
        ``(r, r', r'')`` after the step.
    """
    r, rd, rdd = state[0], state[1], state[2]
    if dt <= 0.0:
        return r, rd, rdd
    w = bandwidth
    rd_want = soft_clip((w / 3.0) * (target - r), rate_low, rate_high)
    rdd_want = w * (rd_want - rd)
    rdd_new = rdd_want + (rdd - rdd_want) * math.exp(-3.0 * w * dt)   # exact over the step
    rd_new = rd + dt * rdd_new
    r_new = r + dt * rd_new
    state[0] = r_new
    state[1] = rd_new
    state[2] = rdd_new
    return r_new, rd_new, rdd_new
