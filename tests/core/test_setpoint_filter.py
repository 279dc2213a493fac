"""The setpoint pipeline of the motor law: first-order hold and the third-order filter."""

import math

import numpy as np
import pytest

from mower_control.laws.setpoint_filter import (first_order_hold, setpoint_filter_step, soft_clip,
                                                third_order_filter_step)
from mower_control.laws.speed_controller import (S_R, SpeedControllerParams, new_state,
                                                 speed_control_step)

DT = 1e-3        # motor period [s]
T = 0.01         # setpoint period [s]


def staircase(values, every=10):
    return np.repeat(np.asarray(values, dtype=float), every)


def hold_all(samples, period=T, dt=DT):
    hold = np.array([samples[0], samples[0], period])
    return np.array([first_order_hold(hold, float(v), period, dt) for v in samples])


def test_a_staircase_held_first_order_is_the_line_through_its_samples_one_period_late():
    values = np.array([0.0, 1.0, 3.0, 2.0, 2.0, 5.0])
    out = hold_all(staircase(values))
    k = np.arange(len(out))
    # Sample i arrives at step 10 i and is reached 10 steps later: linear interpolation.
    expected = np.interp(k, 10 * np.arange(len(values)) + 10, values, left=values[0])
    np.testing.assert_allclose(out, expected, atol=1e-12)


def test_the_hold_is_continuous_however_the_samples_are_timed():
    rng = np.random.default_rng(5)
    gaps = rng.integers(3, 25, size=40)              # early, late and missing samples
    raw = np.concatenate([np.full(g, v) for g, v in zip(gaps, rng.normal(0, 5, size=40))]
                         + [np.full(20, 1.5)])
    out = hold_all(raw)
    # Never a step: each motor step moves by at most one sample's jump over one period.
    biggest_jump = np.abs(np.diff(raw)).max()
    assert np.abs(np.diff(out)).max() <= biggest_jump * DT / T * (1 + 1e-12)
    assert out[-1] == pytest.approx(raw[-1])         # the last sample is held at the end


def test_soft_clip_is_the_identity_inside_half_the_bounds_and_never_leaves_them():
    x = np.linspace(-100, 100, 20001)
    y = np.array([soft_clip(v, -4.0, 10.0) for v in x])
    inside = (x >= -2.0) & (x <= 5.0)
    np.testing.assert_array_equal(y[inside], x[inside])
    assert y.max() <= 10.0 and y.min() >= -4.0
    slope = np.diff(y) / np.diff(x)
    assert np.abs(np.diff(slope)).max() < 1e-2       # no corner anywhere
    assert soft_clip(3.0, -1.0, 0.0) == 0.0 and soft_clip(-3.0, 0.0, 1.0) == 0.0


def test_the_third_order_filter_follows_three_poles_at_minus_a():
    a, dt = 100.0, 1e-5
    st = np.zeros(3)
    t = np.arange(1, 8001) * dt
    r = np.array([third_order_filter_step(st, 1.0, a, -1e300, 1e300, dt)[0] for _ in t])
    # Step response of (A / (s + A))^3: no overshoot.
    closed = 1.0 - np.exp(-a * t) * (1.0 + a * t + 0.5 * (a * t) ** 2)
    assert np.abs(r - closed).max() < 2e-3
    assert r.max() <= 1.0 + 1e-12


def test_the_third_order_filter_lags_a_ramp_by_three_over_a():
    a = 100.0
    st = np.zeros(3)
    t = np.arange(1, 3001) * DT
    r = np.array([third_order_filter_step(st, 2.0 * tk, a, -1e300, 1e300, DT)[0] for tk in t])
    assert 2.0 * t[-1] - r[-1] == pytest.approx(2.0 * 3.0 / a, abs=2.0 * 2 * DT)


def test_held_first_order_the_third_order_filter_gives_x1d_ddot_without_steps():
    from mower_sim.offline.metrics import jitter
    # The 100 Hz setpoints of a wheel that accelerates at 5 rad/s^2 and then brakes.
    k = np.arange(200)
    raw = staircase(np.where(k < 100, 0.05 * k, 10.0 - 0.05 * k))
    held = hold_all(raw)

    def x1d_ddot(order, source):
        st = np.zeros(order)
        step = third_order_filter_step if order == 3 else setpoint_filter_step
        return np.array([step(st, float(v), 100.0, -20.0, 20.0, DT)[2] for v in source])
    t = np.arange(len(raw)) * DT
    c = 85.1                 # x1d'' / c is a voltage in (41): c = 85.1 rad/(V s^3)

    def ripple(x, start, end):            # the jitter metric of that voltage [V]
        return jitter(t, x / c, start, end)
    # On the ramp: the second-order filter of the staircase puts a 10 ms saw of volts on the
    # voltage; held first-order and filtered to third order, nothing is left.
    assert ripple(x1d_ddot(2, raw), 0.2, 0.9) > 5.0
    assert ripple(x1d_ddot(3, held), 0.2, 0.9) < 1e-3
    # Where the acceleration reverses (1 s), a third-order filter turns four times smoother
    # than a second-order one fed the same held setpoint.
    assert ripple(x1d_ddot(3, held), 0.9, 1.3) < 0.25 * ripple(x1d_ddot(2, held), 0.9, 1.3)


def test_the_speed_law_uses_the_hold_only_with_a_setpoint_period():
    p = SpeedControllerParams(setpoint_hold='linear', setpoint_filter_order=3,
                              setpoint_filter_bandwidth=100.0)
    held, raw = p.constants(setpoint_period=T), p.constants()
    assert held.hold_period == T and raw.hold_period == 0.0 and held.third_order
    # A setpoint step: with the hold the filter's input ramps, so it moves later.
    outs = {}
    for name, c in (('held', held), ('raw', raw)):
        st = new_state()
        speed_control_step(c, st, 0.0, 0.0, 0.0, DT)
        for _ in range(5):
            speed_control_step(c, st, 1.0, 0.0, 0.0, DT)
        outs[name] = st[S_R]
    assert 0.0 < outs['held'] < outs['raw']


def test_the_filter_order_is_validated():
    from mower_control.errors import ParameterError
    with pytest.raises(ParameterError, match='setpoint_filter_order = 4'):
        SpeedControllerParams(setpoint_filter_order=4)
    assert math.isfinite(SpeedControllerParams(setpoint_filter_order=3).constants().c)
