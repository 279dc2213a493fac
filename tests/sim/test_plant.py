"""Plant (14) and (7): steady states in closed form, straight and turning motion, integrator."""

import math

import numpy as np
import pytest

from mower_control.laws.motor_model import MotorParams
from mower_sim.studies.bench import integrator_error
from mower_sim.plant.disturbances import DisturbanceParams, NoiseSource
from mower_sim.plant.plant import (P_THETA, P_W_LEFT, P_W_RIGHT, P_X, P_Y, PlantParams, new_work,
                                   plant_step)


def run(plant, v_left, v_right, seconds, dt=1e-3):
    pc, st, work = plant.constants(), plant.initial_state(), new_work()
    for _ in range(int(round(seconds / dt))):
        plant_step(pc, st, v_left, v_right, 0.0, 0.0, dt, work)
    return st


def test_motor_settles_at_the_closed_form_steady_speed():
    plant = PlantParams()
    st = run(plant, 12.0, 12.0, 60.0)
    m = MotorParams()
    # Steady state of (14): omega = k_t U / (R B + k_t k_v).
    expected = m.torque_constant * 12.0 / (m.resistance * m.damping
                                           + m.torque_constant * m.emf_constant)
    assert st[P_W_LEFT] == pytest.approx(expected, rel=1e-6)
    assert m.steady_speed(12.0) == pytest.approx(expected, rel=1e-12)


def test_equal_wheels_drive_straight_and_opposite_wheels_turn_in_place():
    plant = PlantParams(initial_yaw=0.3)
    st = run(plant, 10.0, 10.0, 5.0)
    assert st[P_THETA] == pytest.approx(0.3, abs=1e-12)
    assert math.atan2(st[P_Y], st[P_X]) == pytest.approx(0.3, abs=1e-9)
    st = run(PlantParams(), -5.0, 5.0, 5.0)
    assert np.hypot(st[P_X], st[P_Y]) < 1e-12 and st[P_THETA] > 0.0   # counter-clockwise


def test_per_wheel_parameters_let_the_plant_differ_from_the_model():
    heavy = MotorParams(damping=2.0)
    st = run(PlantParams(left_motor=heavy), 10.0, 10.0, 60.0)
    assert st[P_W_LEFT] < st[P_W_RIGHT]


def test_rk4_at_1ms_agrees_with_a_ten_times_finer_step_on_the_circle():
    # Measured: 4e-11 m, 4e-10 rad, 8e-8 rad/s, 5e-6 A; bounds one decade above.
    err = integrator_error()
    assert err['integrator_max_position_error_m'] < 1e-9
    assert err['integrator_max_heading_error_rad'] < 1e-8
    assert err['integrator_max_speed_error_rad_s'] < 1e-6
    assert err['integrator_max_current_error_A'] < 1e-4


def test_noise_is_seeded_gaussian_and_bounded():
    p = DisturbanceParams(noise_std=1 / 3, noise_bound=1.0, seed=7)
    a, b = NoiseSource(p, 0).samples(20000), NoiseSource(p, 0).samples(20000)
    np.testing.assert_array_equal(a, b)                    # same seed, same noise
    assert not np.array_equal(a, NoiseSource(p, 1).samples(20000))   # wheels differ
    assert np.abs(a).max() <= 1.0
    assert np.std(a) == pytest.approx(1 / 3, rel=0.05)
