"""Desired heading (30)/(31), quaternion round trip, the differentiator (35)."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from mower_control.laws.differentiator import differentiator_step_euler, differentiator_step_exact
from mower_control.geometry import quaternion_from_yaw, wrap_to_pi, yaw_from_quaternion
from mower_control.laws.heading import continuous_heading, quadrant_angle


def test_quadrant_angle_equals_atan2_modulo_two_pi_in_every_quadrant_and_on_the_axes():
    rng = np.random.default_rng(0)
    points = list(rng.normal(size=(500, 2)) * 3)
    points += [(1, 0), (0, 1), (-1, 0), (0, -1), (2, 1e-12), (2, -1e-12)]
    for u1, u2 in points:
        assert quadrant_angle(u1, u2) == pytest.approx(math.atan2(u2, u1) % (2 * math.pi),
                                                       abs=1e-12)


def test_quadrant_angle_of_the_zero_vector_is_flagged_undefined():
    assert quadrant_angle(0.0, 0.0) < 0.0


def test_theta_d_is_continuous_through_many_turns_both_ways():
    # (u1, u2) rotates five turns counter-clockwise, then seven clockwise.
    angle = np.concatenate([np.linspace(0.3, 0.3 + 10 * math.pi, 4000),
                            np.linspace(0.3 + 10 * math.pi, 0.3 - 4 * math.pi, 5600)])
    previous, turns = quadrant_angle(math.cos(angle[0]), math.sin(angle[0])), 0.0
    theta = []
    for a in angle:
        th, previous, turns = continuous_heading(math.cos(a), math.sin(a), previous, turns)
        theta.append(th)
    np.testing.assert_allclose(theta, angle, atol=1e-9)
    assert np.max(np.abs(np.diff(theta))) < 0.01


def test_theta_d_crosses_from_quadrant_iv_to_i_without_a_jump():
    prev, turns = quadrant_angle(1.0, -0.01), 0.0          # just below the u1 axis: ~2 pi
    th, prev, turns = continuous_heading(1.0, 0.01, prev, turns)  # just above: ~0 + 2 pi
    assert turns == 1.0
    assert th == pytest.approx(2 * math.pi + math.atan(0.01))
    th, prev, turns = continuous_heading(1.0, -0.01, prev, turns)  # and back (I -> IV)
    assert turns == 0.0 and th == pytest.approx(2 * math.pi - math.atan(0.01))


def test_theta_d_keeps_the_last_direction_when_the_vector_vanishes():
    th, phi, turns = continuous_heading(0.0, 0.0, 1.2, 3.0)
    assert (th, phi, turns) == (pytest.approx(6 * math.pi + 1.2), 1.2, 3.0)


def test_yaw_survives_the_quaternion_round_trip_and_wraps_to_pi():
    for yaw in np.linspace(-3 * math.pi, 3 * math.pi, 101):
        q = quaternion_from_yaw(yaw)
        back = yaw_from_quaternion(0.0, 0.0, *q)
        assert abs(wrap_to_pi(back - yaw)) < 1e-12      # same angle (+-pi are one)
        assert -math.pi <= wrap_to_pi(yaw) <= math.pi


def differentiator_matrix(bandwidth):
    return np.array([[0.0, 1.0], [-2.0 * bandwidth ** 2, -bandwidth]])


def test_exact_differentiator_step_equals_the_matrix_exponential_of_35():
    a, dt, signal = 100.0, 0.01, 0.7
    xi = np.array([0.1, -3.0])
    expected = expm(differentiator_matrix(a) * dt) @ (xi - [signal, 0.0]) + [signal, 0.0]
    differentiator_step_exact(xi, signal, a, dt)
    np.testing.assert_allclose(xi, expected, rtol=1e-12, atol=1e-12)


def test_exact_differentiator_tracks_the_slope_of_a_ramp():
    # For theta_d = w t, xi1 follows with a constant lag: it advances w dt per step. Its rate
    # xi2 at the sample instants is constant; with the input held it equals w only for
    # A dt << 1 (at A dt = 1 the staircase input shows).
    a, w = 100.0, 0.4
    for dt, tolerance in ((1e-4, 0.01), (1e-2, 0.2)):
        xi = np.zeros(2)
        steps = int(round(0.5 / dt))
        for k in range(steps):
            before = xi[0]
            rate = differentiator_step_exact(xi, w * k * dt, a, dt)
        assert xi[0] - before == pytest.approx(w * dt, rel=1e-6)
        assert rate == pytest.approx(w, rel=tolerance)


def test_forward_euler_of_35_diverges_at_a_100_and_100_hz_and_the_exact_step_does_not():
    a, dt = 100.0, 0.01
    assert max(abs(np.linalg.eigvals(np.eye(2) + dt * differentiator_matrix(a)))) > 1.0
    euler, exact = np.array([1.0, 0.0]), np.array([1.0, 0.0])
    for _ in range(100):
        differentiator_step_euler(euler, 0.0, a, dt)
        differentiator_step_exact(exact, 0.0, a, dt)
    assert abs(euler[0]) > 1e6 and abs(exact[0]) < 1e-6
