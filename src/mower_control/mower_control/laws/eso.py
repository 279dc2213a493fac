"""Third-order extended state observer of the motor model, eqs. (19)-(25).

The observer estimates ``x1`` (speed [rad/s]), ``x2`` (acceleration [rad/s^2]) and the
lumped disturbance ``x3 = d(t)`` of eq. (18) [rad/s^3] (its estimate is ``x3_hat``; the text
after (25) says ``x2_hat``: docs/paper_notes.md M3) from the measured speed ``y`` and the
voltage ``u`` actually applied to the motor (after any clamp: the observer then sees what the
motor saw, which is its anti-windup).
"""

import numpy as np

from mower_control._jit import kernel


def eso_gains(a: float, b: float, bandwidth: float) -> tuple[float, float, float]:
    """Observer gains from the bandwidth ``omega_o`` [rad/s], eq. (24).

    They place all three eigenvalues of the error dynamics (22) at ``-omega_o``:
    ``(lambda + omega_o)^3``, eq. (25).

    Returns
    -------
    tuple of float
        ``(beta1 [1/s], beta2 [1/s^2], beta3 [1/s^3])``.
    """
    w = bandwidth
    return 3.0 * w + a, 3.0 * w * w + 3.0 * a * w + a * a + b, w ** 3


@kernel
def eso_derivative(x1h: float, x2h: float, x3h: float, y: float, u: float, a: float, b: float,
                   c: float, beta1: float, beta2: float,
                   beta3: float) -> tuple[float, float, float]:
    """Right-hand side of the observer, eq. (20)."""
    e1 = x1h - y
    return (x2h - beta1 * e1,
            x3h - beta2 * e1 + b * x1h + a * x2h + c * u,
            -beta3 * e1)


@kernel
def eso_step(xh: np.ndarray, y: float, u: float, a: float, b: float, c: float, beta1: float,
             beta2: float, beta3: float, dt: float) -> None:
    """Advance the estimate ``xh`` (array of 3, in place) by ``dt`` [s].

    ``y`` and ``u`` are held over the step. Classical Runge-Kutta 4: for this linear system
    it equals the 4th-order Taylor polynomial of the exact transition matrix. At the 1 ms
    motor period and omega_o = 60 rad/s that matches the matrix exponential to a few 1e-7
    relative (tests/core/test_eso.py): the observer is non-normal (beta3 = omega_o^3), so the
    error is larger than (omega_o dt)^5 / 120 suggests, and far below the sensor noise.
    """
    x1, x2, x3 = xh[0], xh[1], xh[2]
    k1 = eso_derivative(x1, x2, x3, y, u, a, b, c, beta1, beta2, beta3)
    h = 0.5 * dt
    k2 = eso_derivative(x1 + h * k1[0], x2 + h * k1[1], x3 + h * k1[2],
                        y, u, a, b, c, beta1, beta2, beta3)
    k3 = eso_derivative(x1 + h * k2[0], x2 + h * k2[1], x3 + h * k2[2],
                        y, u, a, b, c, beta1, beta2, beta3)
    k4 = eso_derivative(x1 + dt * k3[0], x2 + dt * k3[1], x3 + dt * k3[2],
                        y, u, a, b, c, beta1, beta2, beta3)
    s = dt / 6.0
    xh[0] = x1 + s * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
    xh[1] = x2 + s * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
    xh[2] = x3 + s * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
