"""ESO (20), (24): eigenvalues at -omega_o, exact error decay, RK4 against expm."""

import numpy as np
import pytest
from scipy.linalg import expm

from mower_control.laws.eso import eso_gains, eso_step
from mower_control.laws.motor_model import MotorParams


def error_matrix(a, b, beta1, beta2, beta3):
    """Error dynamics e' = E e of (22) for e = x_hat - x and a constant disturbance."""
    return np.array([[-beta1, 1.0, 0.0],
                     [b - beta2, a, 1.0],
                     [-beta3, 0.0, 0.0]])


@pytest.mark.parametrize('bandwidth', [20.0, 60.0, 150.0])
def test_gains_place_all_three_error_eigenvalues_at_minus_omega_o(bandwidth):
    m = MotorParams()
    E = error_matrix(m.a, m.b, *eso_gains(m.a, m.b, bandwidth))
    # Characteristic polynomial (lambda + w)^3 = l^3 + 3 w l^2 + 3 w^2 l + w^3, eq. (25).
    np.testing.assert_allclose(np.poly(E), [1, 3 * bandwidth, 3 * bandwidth ** 2,
                                            bandwidth ** 3], rtol=1e-9)


@pytest.mark.parametrize('bandwidth', [30.0, 60.0])
def test_error_for_a_constant_disturbance_decays_as_the_closed_form_at_rate_omega_o(bandwidth):
    m = MotorParams()
    a, b, c = m.a, m.b, m.c
    beta = eso_gains(a, b, bandwidth)
    d, u = 3.0, 5.0                        # disturbance [rad/s^3] and voltage [V], constant
    x1 = -(c * u + d) / b                  # the motor at rest at its steady speed: y constant
    x = np.array([x1, 0.0, d])
    xh = np.zeros(3)                       # the observer knows nothing yet
    dt = 1e-3
    steps = int(round(25.0 / bandwidth / dt))   # omega_o t = 25 at the end
    E = error_matrix(a, b, *beta)
    e0 = xh - x
    t = np.arange(1, steps + 1) * dt
    e3 = np.empty(steps)
    peak = 0.0
    for k in range(steps):
        eso_step(xh, x1, u, a, b, c, *beta, dt)
        expected = expm(E * t[k]) @ e0
        peak = max(peak, np.abs(expected).max())
        # RK4 = the 4th-order Taylor polynomial of expm: within 1e-5 of the largest error.
        np.testing.assert_allclose(xh - x, expected, rtol=0, atol=1e-5 * peak)
        e3[k] = xh[2] - d
    # A triple eigenvalue at -omega_o: e(t) = P(t) exp(-omega_o t) with P of degree 2, so
    # e3 exp(omega_o t) is a quadratic in t. The same fit with 0.9 omega_o does not hold.
    for rate, fits in ((bandwidth, True), (0.9 * bandwidth, False)):
        q = e3 * np.exp(rate * t)
        residual = q - np.polyval(np.polyfit(t, q, 2), t)
        assert (np.abs(residual).max() < 1e-3 * np.abs(q).max()) == fits
    assert xh[2] == pytest.approx(d, rel=1e-3)     # d_hat -> d


def test_rk4_step_matches_the_matrix_exponential_of_the_observer():
    m = MotorParams()
    beta = eso_gains(m.a, m.b, 60.0)
    y, u, dt = 1.3, 7.0, 1e-3
    xh = np.array([0.2, -4.0, 11.0])
    # Augmented linear system z' = M z with z = (x_hat, 1).
    b1, b2, b3 = beta
    M = np.array([[-b1, 1.0, 0.0, b1 * y],
                  [b2 * -1 + m.b, m.a, 1.0, b2 * y + m.c * u],
                  [-b3, 0.0, 0.0, b3 * y],
                  [0.0, 0.0, 0.0, 0.0]])
    expected = (expm(M * dt) @ np.append(xh, 1.0))[:3]
    eso_step(xh, y, u, m.a, m.b, m.c, *beta, dt)
    np.testing.assert_allclose(xh, expected, rtol=1e-5, atol=1e-9)
