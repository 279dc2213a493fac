"""Linear second-order differentiator of the desired heading, eq. (35).

    xi1' = xi2,   xi2' = -2 A^2 (xi1 - n) - A xi2,   theta_d' ~ xi2.

Its poles are ``A (-1 +- j sqrt(7)) / 2`` (natural frequency sqrt(2) A, damping 0.354).
"""

import math

import numpy as np

from mower_control._jit import kernel

SQRT7_HALF = 0.5 * math.sqrt(7.0)


@kernel
def differentiator_step_exact(xi: np.ndarray, signal: float, bandwidth: float,
                              dt: float) -> float:
    """Advance ``xi = [xi1, xi2]`` (in place) by ``dt`` [s] with the input held (exact ZOH).

    The closed form of the damped oscillation: stable for every ``dt``, unlike forward Euler,
    which diverges at A = 100 and 100 Hz (docs/paper_notes.md D3).
    """
    if dt <= 0.0:
        return xi[1]
    sigma = 0.5 * bandwidth
    wd = SQRT7_HALF * bandwidth
    wn2 = 2.0 * bandwidth * bandwidth
    e0 = xi[0] - signal
    v0 = xi[1]
    decay = math.exp(-sigma * dt)
    cs = math.cos(wd * dt)
    sn = math.sin(wd * dt)
    xi[0] = signal + decay * (e0 * cs + (v0 + sigma * e0) / wd * sn)
    xi[1] = decay * (v0 * cs - (sigma * v0 + wn2 * e0) / wd * sn)
    return xi[1]


@kernel
def differentiator_step_euler(xi: np.ndarray, signal: float, bandwidth: float,
                              dt: float) -> float:
    """Advance ``xi`` by one forward-Euler step of (35) (kept to show why it is not used)."""
    if dt <= 0.0:
        return xi[1]
    x1, x2 = xi[0], xi[1]
    xi[0] = x1 + dt * x2
    xi[1] = x2 + dt * (-2.0 * bandwidth * bandwidth * (x1 - signal) - bandwidth * x2)
    return xi[1]
