"""Reaching laws (38), (39) and EERL: s(t) against closed forms, and their order from one s(0)."""

import math

import numpy as np
import pytest

from mower_control.laws.reaching_laws import eerl, fprrl, ifprrl, sign
from mower_control.laws.speed_controller import EerlParams, FprrlParams


def integrate(rate, s0, t_end, dt=1e-5):
    """RK4 of ds/dt = -rate(s); returns (t, s)."""
    n = int(round(t_end / dt))
    s = np.empty(n + 1)
    s[0] = s0
    for k in range(n):
        x = s[k]
        k1 = -rate(x)
        k2 = -rate(x + 0.5 * dt * k1)
        k3 = -rate(x + 0.5 * dt * k2)
        k4 = -rate(x + dt * k3)
        s[k + 1] = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.arange(n + 1) * dt, s


def power_law_reach_time(s0, gain, linear, varpi):
    """Closed-form time for ds/dt = -gain |s|^varpi - linear s to reach 0 (varpi < 1)."""
    if linear == 0.0:
        return s0 ** (1 - varpi) / (gain * (1 - varpi))
    return math.log(1 + linear * s0 ** (1 - varpi) / gain) / ((1 - varpi) * linear)


def first_below(t, s, level):
    return t[np.argmax(np.abs(s) <= level)]


def test_sign_of_zero_is_zero():
    assert sign(0.0) == 0.0 and sign(2.5) == 1.0 and sign(-1e-300) == -1.0


def test_fprrl_with_sigma_one_reaches_zero_at_the_closed_form_time():
    # sigma = 1 makes sigma^|s| = 1: ds/dt = -k/(rho+1) |s|^varpi, finite-time reaching.
    k, rho, varpi, s0 = 10.0, 0.1, 0.3, 5.0
    t, s = integrate(lambda x: fprrl(x, k, rho, 1.0, varpi), s0, 1.0)
    expected = power_law_reach_time(s0, k / (rho + 1), 0.0, varpi)
    assert first_below(t, s, 1e-6) == pytest.approx(expected, rel=2e-3)


def test_ifprrl_with_sigma_one_follows_the_closed_form_of_power_plus_linear_law():
    k, rho, varpi, eps, s0 = 10.0, 0.1, 0.3, 1.0, 5.0
    gain, linear = k / (rho + 1), eps / (rho + 1)
    t, s = integrate(lambda x: ifprrl(x, k, rho, 1.0, varpi, eps), s0, 1.0)
    # z = s^(1 - varpi) obeys dz/dt = -(1 - varpi)(gain + linear z): exponential in closed form.
    z = (s0 ** (1 - varpi) + gain / linear) * np.exp(-(1 - varpi) * linear * t) - gain / linear
    before = z > 0.05
    np.testing.assert_allclose(s[before], z[before] ** (1 / (1 - varpi)), rtol=1e-6)
    expected = power_law_reach_time(s0, gain, linear, varpi)
    assert first_below(t, s, 1e-6) == pytest.approx(expected, rel=2e-3)


def test_eerl_with_alpha_zero_is_the_power_plus_linear_law():
    # alpha = 0: exp(0) = 1, the denominator is 1 and R = k |s|^varpi sgn(s) + epsilon s.
    k, delta, varpi, eps = 0.2, 0.1, 0.3, 10.0
    for s in (-3.0, -0.01, 0.0, 0.5, 7.0):
        expected = k * abs(s) ** varpi * np.sign(s) + eps * s
        assert eerl(s, k, delta, 0.0, 10.0, varpi, eps) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize('law', ['eerl', 'fprrl', 'ifprrl'])
def test_each_law_is_odd_and_drives_s_toward_zero(law):
    f, e = FprrlParams(), EerlParams()
    rates = {'eerl': lambda s: eerl(s, e.k, e.delta, e.alpha, e.p, e.varpi, e.epsilon),
             'fprrl': lambda s: fprrl(s, f.k, f.rho, f.sigma, f.varpi),
             'ifprrl': lambda s: ifprrl(s, f.k, f.rho, f.sigma, f.varpi, f.epsilon)}
    rate = rates[law]
    for s in np.linspace(-20, 20, 81):
        assert rate(-s) == pytest.approx(-rate(s), abs=1e-12)
        assert rate(s) * s >= 0.0          # V = s^2/2 never grows
    t, s = integrate(rate, 10.0, 2.0, dt=1e-4)
    assert np.all(np.diff(s) <= 1e-12) and np.all(s >= -1e-9)  # monotone, no crossing


def test_from_the_same_s0_ifprrl_reaches_first_then_fprrl_then_eerl():
    # Table 1's constants, s(0) = 20 rad/s^2 (the surface of the 0 -> 2 rad/s step, c1 = 10).
    f, e = FprrlParams(), EerlParams()
    s0, level = 20.0, 0.2
    times = {}
    for name, rate in {
            'EERL': lambda s: eerl(s, e.k, e.delta, e.alpha, e.p, e.varpi, e.epsilon),
            'FPRRL': lambda s: fprrl(s, f.k, f.rho, f.sigma, f.varpi),
            'IFPRRL': lambda s: ifprrl(s, f.k, f.rho, f.sigma, f.varpi, f.epsilon)}.items():
        t, s = integrate(rate, s0, 3.0, dt=1e-4)
        times[name] = first_below(t, s, level)
    assert times['IFPRRL'] < times['FPRRL'] < times['EERL']
    # IFPRRL = FPRRL plus a linear term: its rate is larger at every s != 0.
    for s in np.linspace(0.01, 20, 50):
        assert ifprrl(s, f.k, f.rho, f.sigma, f.varpi, f.epsilon) > \
            fprrl(s, f.k, f.rho, f.sigma, f.varpi)
