"""Speed controller (36)/(41) and kinematic controller (28)-(34): closed-loop invariants."""

import math

import numpy as np
import pytest

from mower_control.laws.kinematic_controller import KinematicController, KinematicParams
from mower_control.laws.motor_model import MotorParams
from mower_control.laws.speed_controller import S_U, SpeedController, SpeedControllerParams


def test_surface_dynamics_follow_the_reaching_law_on_the_nominal_model():
    # With the plant equal to the model (18), its acceleration measured and no disturbance,
    # the corrected law (41) imposes ds4/dt = -R(s4) of IFPRRL (39).
    from mower_control.laws.reaching_laws import ifprrl
    m = MotorParams()
    ctl = SpeedController(SpeedControllerParams(acceleration_source='plant', voltage_limit=0.0,
                                                setpoint_filter_bandwidth=0.0))
    p = ctl.params.fprrl
    dt, x1, x2 = 1e-5, 0.0, 0.0
    s_prev = None
    for k in range(2000):
        u, _, _, _, _, s, _, _ = ctl.step(2.0, x1, x2, dt)
        if s_prev is not None and k > 5:
            assert (s - s_prev) / dt == pytest.approx(
                -ifprrl(s_prev, p.k, p.rho, p.sigma, p.varpi, p.epsilon), rel=2e-2)
        s_prev = s
        # Exact motor over dt with the current's fast dynamics neglected: x2' = a x2 + b x1 + c u.
        acc = m.a * x2 + m.b * x1 + m.c * u
        x1, x2 = x1 + dt * x2 + 0.5 * dt * dt * acc, x2 + dt * acc


def test_voltage_is_clamped_and_the_observer_is_fed_the_clamped_voltage():
    ctl = SpeedController(SpeedControllerParams(voltage_limit=24.0))
    for _ in range(50):
        u, command, *_ = ctl.step(9.0, 0.0, 0.0, 1e-3)
        assert abs(u) <= 24.0
        assert ctl.state[S_U] == u
    assert command > 24.0 or command == u


def test_first_step_ignores_dt_and_reset_reinitialises():
    first = SpeedController(SpeedControllerParams()).step(1.0, 0.5, 0.0, 1e-3)
    ctl = SpeedController(SpeedControllerParams())
    assert ctl.step(1.0, 0.5, 0.0, 123.0) == first
    ctl.step(1.0, 0.6, 0.0, 1e-3)
    ctl.reset()
    assert ctl.step(1.0, 0.5, 0.0, 1e-3) == first


def test_on_the_reference_the_kinematic_controller_outputs_the_feed_forward():
    params = KinematicParams(max_linear_speed=0.0, max_angular_speed=0.0, max_wheel_speed=0.0)
    kin = KinematicController(params)
    out = kin.step(1.0, 2.0, 0.4, 1.0, 2.0, 0.4, 0.1, 0.01)
    assert out.linear_speed == pytest.approx(0.1)
    assert out.angular_speed == pytest.approx(0.0, abs=1e-12)
    assert out.left_setpoint == pytest.approx(0.1 / params.wheel_radius)
    assert out.right_setpoint == pytest.approx(0.1 / params.wheel_radius)
    assert out.desired_heading == pytest.approx(0.4)


def test_position_law_points_the_desired_heading_at_the_reference():
    # Robot 0.5 m to the right (-y) of a reference at rest: u = (0, +a2 tanh(b2 0.5)), theta_d
    # = pi/2; the heading error -pi/2 makes the attitude law turn left (omega > 0).
    kin = KinematicController(KinematicParams(heading_gating=True))
    out = kin.step(0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01)
    assert out.desired_heading == pytest.approx(math.pi / 2)
    assert out.heading_error == pytest.approx(-math.pi / 2)
    assert out.angular_speed > 0.0
    assert out.linear_speed == pytest.approx(0.0, abs=1e-12)   # gated: cos(theta_e) = 0


def test_initial_turn_counter_puts_theta_d_within_pi_of_the_robot_heading():
    for yaw in np.linspace(-3.0, 3.0, 13):
        kin = KinematicController(KinematicParams())
        # Reference straight ahead along -x: phi = pi; theta_d within pi of the robot's yaw.
        theta_d = kin.step(0.0, 0.0, yaw, -0.01, -0.001, math.pi, 0.0, 0.01)[7]
        assert abs(theta_d - yaw) <= math.pi + 1e-9


@pytest.mark.parametrize('switch, shape', [('sign', np.sign),
                                           ('saturation', lambda z: np.clip(z, -1.0, 1.0)),
                                           ('tanh', np.tanh)])
def test_the_attitude_law_34_switches_with_the_chosen_function(switch, shape):
    # On the reference position, heading off by theta_e: theta_d' = 0 on the first step, so
    # (34) gives omega = -k3 theta_e - eta3 sw(theta_e / phi).
    params = KinematicParams(heading_switch=switch, heading_boundary_layer=0.015,
                             max_linear_speed=0.0, max_angular_speed=0.0, max_wheel_speed=0.0)
    for theta_e in (-0.2, -0.01, 0.004, 0.015, 0.03):
        out = KinematicController(params).step(0.0, 0.0, 0.3 + theta_e, 0.0, 0.0, 0.3, 0.1,
                                               0.01)
        assert out.heading_error == pytest.approx(theta_e)
        expected = -params.heading_gain * theta_e - params.heading_switch_gain * shape(
            theta_e / params.heading_boundary_layer)
        assert out.angular_speed == pytest.approx(expected, abs=1e-12)


def test_the_boundary_layer_is_no_thinner_than_the_turn_of_a_few_pose_periods():
    # heading_layer_periods m: the layer of (34) is max(phi, m eta3 dt), dt the step's period.
    # At 100 Hz 3 eta3 dt = 0.015 rad = phi (the realizable profile): nothing changes; at 10 Hz
    # the layer is 0.15 rad; off (m = 0), phi whatever the period.
    theta_e = 0.03
    for periods, dt, layer in ((3.0, 0.01, 0.015), (3.0, 0.1, 0.15), (3.0, 0.5, 0.75),
                               (0.0, 0.1, 0.015)):
        params = KinematicParams(heading_switch='tanh', heading_boundary_layer=0.015,
                                 heading_layer_periods=periods, max_linear_speed=0.0,
                                 max_angular_speed=0.0, max_wheel_speed=0.0)
        kin = KinematicController(params)
        kin.step(0.0, 0.0, 0.3, 0.0, 0.0, 0.3, 0.1, 0.0)     # theta_d = 0.3, xi1 = theta_d
        out = kin.step(0.0, 0.0, 0.3 + theta_e, 0.0, 0.0, 0.3, 0.1, dt)
        assert out.heading_error == pytest.approx(theta_e)
        expected = out.desired_heading_rate - params.heading_gain * theta_e \
            - params.heading_switch_gain * math.tanh(theta_e / layer)
        assert out.angular_speed == pytest.approx(expected, abs=1e-12)


def test_position_gains_are_scheduled_down_with_the_reference_speed():
    # Robot 2 cm to the right (-y) of a reference that moves along +x: theta_d of (30) is the
    # direction of u = (v_ref - 0, -a2 g tanh(b2 y_e)), g the scheduled fraction of a1, a2.
    params = KinematicParams(position_gain_speed=0.1, position_gain_floor=0.1)
    a2, b2 = params.y_speed_gain, params.y_error_gain
    for speed, g in ((0.5, 1.0), (0.1, 1.0), (0.05, 0.5), (0.01, 0.1), (0.0, 0.1)):
        out = KinematicController(params).step(0.0, -0.02, 0.0, 0.0, 0.0, 0.0, speed, 0.01)
        u2 = -a2 * g * math.tanh(b2 * -0.02)
        assert out.desired_heading == pytest.approx(math.atan2(u2, speed), abs=1e-12)
    # Off (the default): the printed law.
    plain = KinematicParams()
    out = KinematicController(plain).step(0.0, -0.02, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01)
    u2 = -plain.y_speed_gain * math.tanh(plain.y_error_gain * -0.02)
    assert out.desired_heading == pytest.approx(math.atan2(u2, 0.01))


def test_the_desired_heading_is_held_only_while_the_reference_itself_is_slow():
    # u = (u1, 2 mm/s): the robot a little to the right of its reference, and on the slow
    # turn also a little ahead of it, so that |u| is below the hold speed there too.
    params = KinematicParams(heading_hold_speed=0.005)
    y_err = -math.atanh(0.002 / params.y_speed_gain) / params.y_error_gain
    for speed_ref, u1, held in ((0.0, 0.0, True), (0.004, 0.004, True), (0.01, 0.001, False)):
        x_err = math.atanh((speed_ref - u1) / params.x_speed_gain) / params.x_error_gain
        kin = KinematicController(params)
        first = kin.step(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.01).desired_heading   # 0 rad
        out = kin.step(x_err, y_err, 0.0, 0.0, 0.0, 0.0, speed_ref, 0.01)
        assert math.hypot(u1, 0.002) <= params.heading_hold_speed
        expected = first if held else math.atan2(0.002, u1)
        assert out.desired_heading == pytest.approx(expected, abs=1e-9), speed_ref


def _speed_run(ctl, n=200, dt=1e-3):
    return np.array([ctl.step(3.0 * math.sin(0.01 * k), 0.5, 0.0, dt) for k in range(n)])


def test_live_speed_gains_act_as_a_controller_built_with_them_from_the_same_state():
    # setpoint_hold 'linear' needs the setpoint period, which set_params keeps.
    old = SpeedControllerParams(setpoint_hold='linear', setpoint_filter_bandwidth=50.0)
    new = SpeedControllerParams(setpoint_hold='linear', setpoint_filter_bandwidth=80.0,
                                voltage_limit=12.0)
    live, fresh = SpeedController(old, 0.01), SpeedController(new, 0.01)
    _speed_run(live, 100)
    fresh.state[:] = live.state
    live.set_params(new)
    assert live.setpoint_period == 0.01 and live.params is new
    np.testing.assert_array_equal(_speed_run(live), _speed_run(fresh))
    assert not np.array_equal(_speed_run(SpeedController(old, 0.01)),
                              _speed_run(SpeedController(new, 0.01)))


def test_live_kinematic_gains_act_as_a_controller_built_with_them_and_geometry_is_fixed():
    from mower_control.errors import ParameterError
    old, new = KinematicParams(), KinematicParams(heading_gain=5.0, x_error_gain=4.0)
    live, fresh = KinematicController(old), KinematicController(new)

    def run(ctl, n=100):
        return np.array([ctl.step(0.01 * k, 0.2, 0.1, 0.01 * k + 0.1, 0.0, 0.0, 0.3, 0.01)
                         for k in range(n)])
    run(live)
    fresh.state[:] = live.state
    live.set_params(new)
    assert live.params is new
    np.testing.assert_array_equal(run(live), run(fresh))
    for geometry in ({'wheel_radius': 0.2}, {'track_width': 0.5}):
        with pytest.raises(ParameterError, match='read-only'):
            live.set_params(KinematicParams(**geometry))


def test_a_composed_process_steps_the_compiled_laws_with_the_same_outputs(monkeypatch):
    # After compile_in_this_process() the controllers step the kernels compiled (warmed up by a
    # call with example arguments of the kernel's types): the same outputs as interpreted.
    import os
    from mower_control import _jit
    interpreted = (_speed_run(SpeedController(SpeedControllerParams(), 0.01)),
                   KinematicController(KinematicParams()).step(0.1, 0.2, 0.1, 0.3, 0.0, 0.0,
                                                               0.3, 0.01))
    monkeypatch.setattr(_jit, '_compiled_here', True)
    monkeypatch.setattr(_jit, '_dispatchers', {})
    speed = SpeedController(SpeedControllerParams(), 0.01)
    kinematic = KinematicController(KinematicParams())
    if os.environ.get('NUMBA_DISABLE_JIT', '0') == '0':
        assert {type(speed._step).__name__, type(kinematic._step).__name__} == {'CPUDispatcher'}
        assert speed._step.signatures and kinematic._step.signatures
    np.testing.assert_array_equal(_speed_run(speed), interpreted[0])
    assert kinematic.step(0.1, 0.2, 0.1, 0.3, 0.0, 0.0, 0.3, 0.01) == interpreted[1]
