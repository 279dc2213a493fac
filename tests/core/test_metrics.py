"""Metrics against closed forms; a quantity never reached is None."""

import math

import numpy as np
import pytest

from mower_sim.offline.metrics import (arrival_time, jitter, max_abs_after, moving_average,
                                       overshoot_pct, reaching_time, saturation_fraction,
                                       settle_time)


def test_settle_time_of_an_exponential_is_its_closed_form():
    t = np.arange(0.0, 10.0, 1e-3)
    assert settle_time(t, np.exp(-t), 0.01) == pytest.approx(math.log(100.0), abs=1e-3)


def test_settle_time_is_none_when_the_last_sample_is_outside_the_band():
    t = np.arange(0.0, 10.0, 1e-3)
    assert settle_time(t, np.exp(-t) + (t > 9.99) * 1.0, 0.01) is None


def test_settle_time_counts_a_late_excursion():
    t = np.arange(0.0, 10.0, 1e-3)
    e = np.exp(-t) + ((t > 6.0) & (t < 7.0)) * 0.5
    assert settle_time(t, e, 0.01) == pytest.approx(7.0, abs=2e-3)


def test_recovery_time_is_measured_from_the_start_given():
    t = np.arange(0.0, 10.0, 1e-3)
    e = np.where(t < 5.0, 0.0, np.exp(-(t - 5.0)))
    assert settle_time(t, e, 0.01, start=5.0) == pytest.approx(math.log(100.0), abs=2e-3)


def test_overshoot_arrival_and_reaching_of_a_second_order_response():
    zeta, wn = 0.5, 10.0
    t = np.arange(0.0, 3.0, 1e-4)
    wd = wn * math.sqrt(1 - zeta ** 2)
    k = zeta / math.sqrt(1 - zeta ** 2)
    y = 2.0 * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + k * np.sin(wd * t)))
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))
    assert overshoot_pct(y, 2.0) == pytest.approx(expected, rel=1e-4)
    assert overshoot_pct(np.minimum(y, 2.0), 2.0) == 0.0
    assert arrival_time(t, y, 2.0) < math.pi / wd
    assert reaching_time(t, 4.0 * np.exp(-5 * t)) == pytest.approx(math.log(100) / 5, abs=1e-3)
    assert arrival_time(t, 0.5 * y, 2.0) is None


def test_jitter_of_a_square_wave_is_its_amplitude_and_of_a_ramp_zero():
    t = np.arange(0.0, 2.0, 1e-3)
    square = 0.003 * np.where(np.arange(len(t)) % 2 == 0, 1.0, -1.0)
    # The 10 ms average spans 11 samples, whose mean is +-1/11 of the square wave.
    assert jitter(t, 5.0 + square, 0.5, 1.5) == pytest.approx(0.003 * 12 / 11, rel=1e-9)
    assert jitter(t, 3.0 * t, 0.5, 1.5) == pytest.approx(0.0, abs=1e-9)


def test_saturation_fraction_counts_samples_beyond_the_limit():
    command = np.array([[0.0, 30.0], [25.0, 1.0], [1.0, 2.0], [-24.5, 0.0]])
    assert saturation_fraction(command, 24.0) == pytest.approx(3 / 8)
    assert saturation_fraction(command, 0.0) == 0.0


def test_transient_ripple_sees_chatter_in_a_manoeuvre_that_the_steady_jitter_leaves_out():
    from mower_sim.offline.metrics import tracking_summary
    t = np.arange(0.0, 10.0, 1e-3)
    smooth = 5.0 + np.sin(0.5 * t)
    chatter = np.where((t > 1.0) & (t < 2.0), 3.0 * np.sign(np.sin(2 * np.pi * 100 * t)), 0.0)
    voltage = np.column_stack([smooth + chatter, smooth])
    t_kin = t[::10]
    zero = np.zeros_like(t_kin)
    s = tracking_summary(t_kin, zero, zero, zero, t, voltage, voltage, voltage, 24.0)
    # By definition the jitter residual from 0.2 s on: it sees the +-3 V burst...
    assert s['transient_ripple_V']['left'] == jitter(t, voltage[:, 0], 0.2) > 2.5
    assert s['transient_ripple_V']['right'] < 1e-3
    assert s['voltage_jitter_V']['left'] < 1e-3          # ...the steady second half does not


def test_the_moving_average_spans_ten_milliseconds_of_time_whatever_the_sample_rate():
    # For samples t + k h, k = -n..n, the mean of (t + k h)^2 is t^2 + h^2 n (n + 1) / 3.
    # A realtime controller that answered every second sample (h = 2 ms) has n = 2 in 10 ms:
    # 2 h^2 (an average over 11 samples would span 20 ms: 10 h^2, five times as much).
    for h, n in ((1e-3, 5), (2e-3, 2)):
        t = np.arange(0, 1.0, h)
        excess = moving_average(t, t ** 2, 0.010)[100:-100] - t[100:-100] ** 2
        np.testing.assert_allclose(excess, h * h * n * (n + 1) / 3, rtol=1e-6)


def test_the_time_average_of_a_regular_grid_is_the_average_of_its_samples():
    t = np.arange(0, 0.1, 1e-3)
    x = np.random.default_rng(2).standard_normal(len(t))
    avg = moving_average(t, x, 0.010)
    np.testing.assert_allclose(avg[20], x[15:26].mean(), rtol=1e-14)
    np.testing.assert_allclose(avg[0], x[:6].mean(), rtol=1e-14)


def test_a_run_whose_first_pose_came_late_settles_at_the_same_time_of_the_run():
    # The same errors, observed from 1.02 s on (a realtime graph's first pose): the settle
    # time is a time of the run, and the largest error after it the same.
    t = np.arange(0.0, 10.0, 0.01)
    e = 0.5 * np.exp(-t) * np.cos(3.0 * t)
    late = t >= 1.02
    whole = settle_time(t, e, 0.01)
    seen = settle_time(t[late], e[late], 0.01)
    assert whole == seen and whole > 1.02
    assert max_abs_after(t[late], e[late], seen) == max_abs_after(t, e, whole)
