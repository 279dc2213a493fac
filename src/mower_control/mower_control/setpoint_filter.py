"""Second-order wheel-setpoint filter: (x1d, x1d', x1d'') for the motor law (41).

The law (41) needs the first and second derivative of each wheel-speed setpoint. The
kinematic loop updates the setpoint as a staircase (100 Hz by default); taking its
derivatives as zero makes the cascade limit-cycle (docs/paper_notes.md
D1). The filter has the form of the paper's differentiator (35),

    r'' = -2 A^2 (r - n) - A r',

with a bound on the rate r' (the wheel acceleration the setpoint may ask for), so it hands
the law a consistent triple. Discretised semi-implicitly (rate first, then value), so
``r'`` is exactly the per-step slope of ``r`` and ``r''`` exactly that of ``r'``.
"""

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
