"""The law kernels step by step against the equations written out here (no filter, no hold):
the speed law (36)/(41) with each reaching law and the PID baseline, one-step closed forms of
the setpoint filter and the differentiator (35), the reaching laws' formulas, the heading's
boundaries (31) and the wheel limits. A kernel that computes something else fails here."""

import math

import numpy as np
import pytest

from mower_control.laws.differentiator import differentiator_step_euler
from mower_control.laws.eso import eso_step
from mower_control.laws.heading import continuous_heading
from mower_control.laws.reaching_laws import eerl, fprrl, ifprrl
from mower_control.laws.setpoint_filter import setpoint_filter_step, third_order_filter_step
from mower_control.laws.speed_controller import PidParams, SpeedController, SpeedControllerParams
from mower_control.laws.wheel_mapping import limited_wheel_speeds

DT = 1e-3


def reaching(law, p, s):
    if law == 'EERL':
        return eerl(s, p.ee_k, p.ee_delta, p.ee_alpha, p.ee_p, p.ee_varpi, p.ee_epsilon)
    if law == 'FPRRL':
        return fprrl(s, p.fp_k, p.fp_rho, p.fp_sigma, p.fp_varpi)
    return ifprrl(s, p.fp_k, p.fp_rho, p.fp_sigma, p.fp_varpi, p.fp_epsilon)


def filtered(p, state, setpoint, speed, dt):
    """x1d, x1d', x1d'': the setpoint filter within its rate bounds, the battery's steady
    acceleration of (18) at this speed, -(b x1 +- c U_plan) / a, among them."""
    if p.filter_bandwidth <= 0.0:
        return setpoint, 0.0, 0.0
    lo, hi = (-p.rate_limit, p.rate_limit) if p.rate_limit > 0.0 else (-math.inf, math.inf)
    if p.voltage_limit > 0.0:
        u_plan = p.voltage_margin * p.voltage_limit
        hi = min(hi, max(0.0, -(p.b * speed + p.c * u_plan) / p.a))
        lo = max(lo, min(0.0, -(p.b * speed - p.c * u_plan) / p.a))
    step = third_order_filter_step if p.third_order else setpoint_filter_step
    return step(state, setpoint, p.filter_bandwidth, lo, hi, dt)


def expected_voltages(law, params, inputs):
    """(u applied, u commanded, s4, d_hat, x1d, x1d', x1d'') per step, from the setpoint
    filter, (36), (41) and the PID law."""
    p = params.constants()
    plant = params.acceleration_source == 'plant'
    out = []
    x_hat = None
    integral, u_prev = 0.0, 0.0
    for k, (setpoint, speed, acceleration) in enumerate(inputs):
        dt = 0.0 if k == 0 else DT
        if x_hat is None:            # the first sample initialises the observer and filter
            x_hat = np.array([speed, acceleration if plant else 0.0, 0.0])
            state = np.array([speed, 0.0, 0.0] if p.third_order else [speed, 0.0])
        else:
            eso_step(x_hat, speed, u_prev, p.a, p.b, p.c, p.beta1, p.beta2, p.beta3, dt)
        x1d, x1d_dot, x1d_ddot = filtered(p, state, setpoint, speed, dt)
        x2 = acceleration if plant else x_hat[1]
        n_e, n_e_dot = x1d - speed, x1d_dot - x2
        s4 = p.c1 * n_e + n_e_dot                                       # (36)
        if law == 'PID':
            trial = integral + n_e * dt
            u = p.kp * n_e + p.ki * trial + p.kd * n_e_dot
            if p.voltage_limit <= 0.0 or abs(u) <= p.voltage_limit or u * n_e < 0.0:  # anti-windup
                integral = trial
        else:                                                           # (41), corrected
            u = (p.c1 * n_e_dot + x1d_ddot - p.a * x2 - p.b * speed - x_hat[2]
                 + reaching(law, p, s4)) / p.c
        u_prev = min(max(u, -p.voltage_limit), p.voltage_limit) if p.voltage_limit > 0 else u
        out.append((u_prev, u, s4, x_hat[2], x1d, x1d_dot, x1d_ddot))
    return np.array(out)


def wavy_inputs(n=400, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    return np.column_stack([8.0 * np.sin(9.0 * t) + 2.0,
                            3.0 * np.sin(7.0 * t) + rng.normal(0, 0.2, n),
                            40.0 * np.cos(7.0 * t)])


@pytest.mark.parametrize('law', ['IFPRRL', 'FPRRL', 'EERL', 'PID'])
@pytest.mark.parametrize('source', ['observer', 'plant'])
def test_the_speed_law_is_36_and_41_or_the_pid_step_by_step(law, source):
    params = SpeedControllerParams(control_law=law, acceleration_source=source,
                                   setpoint_filter_bandwidth=0.0, voltage_limit=24.0)
    got, want = stepped(params, law)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
    assert np.abs(got[:, 1]).max() > 24.0 and np.abs(got[:, 0]).max() == 24.0   # clamp used


def stepped(params, law, inputs=None):
    inputs = wavy_inputs() if inputs is None else inputs
    ctl = SpeedController(params)
    got = np.array([[o.voltage, o.command_voltage, o.surface, o.disturbance_estimate,
                     o.setpoint, o.setpoint_rate, o.setpoint_accel]
                    for o in (ctl.step(*row, DT) for row in inputs)])
    return got, expected_voltages(law, params, inputs)


@pytest.mark.parametrize('law', ['IFPRRL', 'PID'])
@pytest.mark.parametrize('options', [
    {'setpoint_filter_order': 2, 'setpoint_rate_limit': 0.0, 'voltage_limit': 0.0},
    {'setpoint_filter_order': 2, 'setpoint_rate_limit': 0.8, 'voltage_limit': 24.0},
    {'setpoint_filter_order': 2, 'setpoint_rate_limit': 0.0, 'voltage_limit': 6.0},
    {'setpoint_filter_order': 3, 'setpoint_rate_limit': 60.0, 'voltage_limit': 0.9},
])
def test_the_setpoint_filter_feeds_the_law_within_its_rate_and_battery_bounds(law, options):
    # Bandwidth 0.9/s (a setting below 1 binds too), a setpoint far beyond what the battery
    # can give at a low voltage limit: the filter's bounds bind, and the PID has a D term.
    params = SpeedControllerParams(control_law=law, setpoint_filter_bandwidth=0.9,
                                   pid=PidParams(kp=2.0, ki=5.0, kd=0.05), **options)
    inputs = wavy_inputs(300) * np.array([6.0, 1.0, 1.0])
    got, want = stepped(params, law, inputs)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
    assert got[0, 4] == inputs[0, 1] and got[0, 5] == got[0, 6] == 0.0  # starts at the speed


def test_the_four_laws_and_the_two_acceleration_sources_give_different_voltages():
    inputs = wavy_inputs(100)
    runs = {}
    for law in ('IFPRRL', 'FPRRL', 'EERL', 'PID'):
        # (PID's default kd = 0 leaves the acceleration out of it.)
        for source in ('observer', 'plant') if law != 'PID' else ('observer',):
            ctl = SpeedController(SpeedControllerParams(control_law=law,
                                                        acceleration_source=source))
            runs[law, source] = np.array([ctl.step(*row, DT)[1] for row in inputs])
    keys = list(runs)
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            assert not np.array_equal(runs[a], runs[b]), (a, b)


def test_a_linear_hold_ramps_the_setpoint_and_a_zero_hold_steps_it():
    zero = SpeedController(SpeedControllerParams(setpoint_hold='zero'), 0.01)
    linear = SpeedController(SpeedControllerParams(setpoint_hold='linear'), 0.01)
    for ctl in (zero, linear):
        ctl.step(0.0, 0.0, 0.0, DT)
    a, b = zero.step(5.0, 0.0, 0.0, DT), linear.step(5.0, 0.0, 0.0, DT)
    assert a.setpoint != b.setpoint


def test_one_step_of_the_setpoint_filter_is_its_semi_implicit_euler_form():
    state = np.array([1.0, 2.0])
    a, target, dt = 30.0, 4.0, 0.01
    rdd = -2.0 * a * a * (1.0 - target) - a * 2.0
    r, rd, got_rdd = setpoint_filter_step(state, target, a, -1e9, 1e9, dt)
    assert rd == pytest.approx(2.0 + dt * rdd, rel=1e-14)
    assert r == pytest.approx(1.0 + dt * rd, rel=1e-14) and got_rdd == pytest.approx(rdd)
    assert tuple(state) == (r, rd)
    # Rate-limited: r' stops at the bound and r'' is what reaching it took.
    state = np.array([1.0, 2.0])
    r, rd, got_rdd = setpoint_filter_step(state, target, a, -5.0, 10.0, dt)
    assert rd == 10.0 and got_rdd == pytest.approx((10.0 - 2.0) / dt)
    state = np.array([1.0, 2.0])
    r, rd, got_rdd = setpoint_filter_step(state, -target, a, -5.0, 10.0, dt)
    assert rd == -5.0 and got_rdd == pytest.approx((-5.0 - 2.0) / dt)
    unchanged = setpoint_filter_step(np.array([1.0, 2.0]), target, a, -5.0, 10.0, 0.0)
    assert unchanged == (1.0, 2.0, 0.0)


def test_one_euler_step_of_the_differentiator_35():
    xi = np.array([0.3, -1.2])
    a, signal, dt = 7.0, 0.5, 0.01
    got = differentiator_step_euler(xi, signal, a, dt)
    assert xi[0] == pytest.approx(0.3 + dt * -1.2, rel=1e-14)
    assert got == xi[1] == pytest.approx(-1.2 + dt * (-2 * a * a * (0.3 - signal) - a * -1.2),
                                         rel=1e-14)


def test_the_reaching_laws_are_their_formulas():
    s, k, delta, alpha, p, varpi, eps = 0.7, 2.0, 0.4, 1.5, 1.2, 0.3, 0.1
    assert eerl(s, k, delta, alpha, p, varpi, eps) == pytest.approx(
        k / (delta + (1 - delta) * math.exp(-alpha * s ** p)) * s ** varpi + eps * s, rel=1e-14)
    assert eerl(-s, k, delta, alpha, p, varpi, eps) == -eerl(s, k, delta, alpha, p, varpi, eps)
    rho, sigma = 0.5, 0.3
    assert fprrl(s, k, rho, sigma, varpi) == pytest.approx(k / (rho + sigma ** s) * s ** varpi)
    assert ifprrl(s, k, rho, sigma, varpi, eps) == pytest.approx(
        (k * s ** varpi + eps * s) / (rho + sigma ** s), rel=1e-14)


def test_the_heading_counter_at_its_exact_boundaries():
    # On the +x axis the direction is defined (angle 0), not "keep the previous one".
    assert continuous_heading(1.0, 0.0, 0.1, 0.0) == (0.0, 0.0, 0.0)
    # A jump of exactly pi (from pi to 0, or 0 to pi) is no wrap: the counter stays.
    assert continuous_heading(1.0, 0.0, math.pi, 0.0)[2] == 0.0
    assert continuous_heading(-1.0, 0.0, 0.0, 0.0)[2] == 0.0
    assert continuous_heading(0.0, 0.0, 1.3, 2.0) == (2.0 * 2 * math.pi + 1.3, 1.3, 2.0)


def test_the_wheel_limits_combine_their_factors_and_bind_below_one():
    # v limited to 0.5 of 1 m/s; then the wheels, 10 rad/s at r = 0.1 m, by a second factor.
    n_left, n_right, scale = limited_wheel_speeds(1.0, 4.0, 0.5, 0.0, 3.0, 0.1, 0.2)
    wheels = ((0.5 - 0.2 * 2.0) / 0.1, (0.5 + 0.2 * 2.0) / 0.1)        # 1 and 9 rad/s
    assert scale == pytest.approx(0.5 * 3.0 / 9.0)
    assert (n_left, n_right) == pytest.approx((wheels[0] / 3.0, 3.0))
    # Limits below 1 bind too (rate 0.5 rad/s, wheels 0.8 rad/s).
    assert limited_wheel_speeds(0.0, 2.0, 0.0, 0.5, 0.0, 0.1, 0.2)[2] == pytest.approx(0.25)
    assert limited_wheel_speeds(0.2, 0.0, 0.0, 0.0, 0.8, 0.1, 0.2)[:2] == \
        pytest.approx((0.8, 0.8))


def test_the_kinematic_wheel_setpoints_are_the_inverse_of_7_for_its_twist():
    from mower_control.laws.kinematic_controller import KinematicController, KinematicParams
    params = KinematicParams(max_linear_speed=0.0, max_angular_speed=0.0, max_wheel_speed=0.0)
    out = KinematicController(params).step(0.0, 0.05, 0.1, 0.0, 0.0, 0.0, 0.2, 0.01)
    half = 0.5 * params.track_width
    assert out.left_setpoint == pytest.approx(
        (out.linear_speed - half * out.angular_speed) / params.wheel_radius, rel=1e-12)
    assert out.right_setpoint == pytest.approx(
        (out.linear_speed + half * out.angular_speed) / params.wheel_radius, rel=1e-12)
    assert out.angular_speed != 0.0


@pytest.mark.parametrize('setting', [{'differentiator_start': 'zero'},
                                     {'differentiator_discretisation': 'euler'}])
def test_each_differentiator_setting_changes_the_heading_rate(setting):
    from mower_control.laws.kinematic_controller import KinematicController, KinematicParams

    def rates(params):
        ctl = KinematicController(params)
        out = []
        for k in range(20):            # the robot at rest, the reference on a circle round it
            a = 0.3 * k * 0.01
            out.append(ctl.step(0.0, 0.0, 0.0, 0.5 * math.cos(a), 0.5 * math.sin(a),
                                a + 0.5 * math.pi, 0.15, 0.01).desired_heading_rate)
        return out
    assert rates(KinematicParams()) != rates(KinematicParams(**setting))


@pytest.mark.parametrize('start, discretisation', [('theta_d', 'exact'), ('zero', 'exact'),
                                                   ('theta_d', 'euler')])
def test_the_heading_rate_is_the_differentiator_35_fed_the_desired_heading(
        start, discretisation):
    from mower_control.laws.differentiator import differentiator_step_exact
    from mower_control.laws.kinematic_controller import KinematicController, KinematicParams
    params = KinematicParams(differentiator_start=start,
                             differentiator_discretisation=discretisation)
    step = differentiator_step_exact if discretisation == 'exact' else differentiator_step_euler
    ctl = KinematicController(params)
    xi = None
    for k in range(15):                    # the robot at rest, the reference round it
        a = 0.3 * k * 0.01
        out = ctl.step(0.0, 0.0, 0.0, 0.5 * math.cos(a), 0.5 * math.sin(a), a + 0.5 * math.pi,
                       0.15, 0.01)
        if xi is None:                     # the first step starts it; its dt is not used
            xi = np.array([out.desired_heading if start == 'theta_d' else 0.0, 0.0])
            assert out.desired_heading_rate == 0.0
            continue
        want = step(xi, out.desired_heading, params.differentiator_bandwidth, 0.01)
        assert out.desired_heading_rate == want


def test_the_kinematic_twist_out_is_that_of_its_wheel_setpoints_when_a_limit_binds():
    from mower_control.laws.kinematic_controller import KinematicController, KinematicParams
    from mower_control.laws.wheel_mapping import body_from_wheels
    params = KinematicParams(max_wheel_speed=2.0)
    out = KinematicController(params).step(0.0, 0.3, 0.2, 1.0, 0.0, 0.0, 0.3, 0.01)
    assert out.limit_scale < 1.0
    assert (out.linear_speed, out.angular_speed) == pytest.approx(body_from_wheels(
        out.left_setpoint, out.right_setpoint, params.wheel_radius, 0.5 * params.track_width),
        rel=1e-12)


def test_live_geometry_is_refused_with_its_reason():
    from mower_control.errors import ParameterError
    from mower_control.laws.kinematic_controller import KinematicController, KinematicParams
    with pytest.raises(ParameterError, match='^wheel_radius and track_width are read-only$'):
        KinematicController(KinematicParams()).set_params(KinematicParams(track_width=0.5))


@pytest.mark.parametrize('yaw, want', [(0.3, 0.0), (7.0, 7.0), (-0.5, -0.5)])
def test_the_first_desired_heading_is_the_direction_of_31_or_the_robots_heading(yaw, want):
    # Reference straight along +x: theta_d = 0 exactly. The robot on a reference at rest (no
    # direction, u = 0): its own heading (its angle in [0, 2 pi) and the turns it is past).
    from mower_control.laws.kinematic_controller import KinematicController, KinematicParams
    ctl = KinematicController(KinematicParams())
    if want == 0.0:
        out = ctl.step(0.0, 0.0, yaw, 1.0, 0.0, 0.0, 0.1, 0.01)
    else:
        out = ctl.step(1.0, 2.0, yaw, 1.0, 2.0, 0.0, 0.0, 0.01)
    assert out.desired_heading == pytest.approx(want, abs=1e-12)
    if want != 0.0:
        # The reference moves off along the robot's heading: theta_d goes on from it, with
        # no turn of 2 pi (the angle kept for (31) is the heading's, in [0, 2 pi)).
        out = ctl.step(1.0, 2.0, yaw, 1.0 + 0.05 * math.cos(yaw), 2.0 + 0.05 * math.sin(yaw),
                       yaw, 0.5, 0.01)
        assert out.desired_heading == pytest.approx(yaw, abs=0.1)


def test_a_falling_setpoint_is_bounded_by_what_the_battery_can_brake():
    # From 30 rad/s the setpoint falls to -30: the filter's rate meets the lower bound
    # -(b x1 - c U_plan) / a of a 6 V battery.
    params = SpeedControllerParams(setpoint_filter_bandwidth=30.0, voltage_limit=6.0)
    n = 300
    inputs = np.column_stack([np.where(np.arange(n) < 20, 30.0, -30.0),
                              np.linspace(20.0, 5.0, n), np.zeros(n)])
    got, want = stepped(params, 'IFPRRL', inputs)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
    p = params.constants()
    lower = np.minimum(0.0, -(p.b * inputs[:, 1] - p.c * p.voltage_margin * 6.0) / p.a)
    assert np.any(np.isclose(got[1:, 5], lower[1:], rtol=1e-12))        # the bound bound


def test_the_soft_clip_knees_at_half_of_any_positive_bound():
    from mower_control.laws.setpoint_filter import soft_clip
    knee = 0.45                                     # half of the bound 0.9
    assert soft_clip(0.8, -0.9, 0.9) == pytest.approx(knee + knee * math.tanh((0.8 - knee) / knee))
    assert soft_clip(-0.8, -0.9, 0.9) == pytest.approx(-soft_clip(0.8, -0.9, 0.9))


def _kinematic(**options):
    from mower_control.laws.kinematic_controller import KinematicController, KinematicParams
    return KinematicController(KinematicParams(**options))


def test_the_heading_is_held_only_for_a_slow_reference_and_a_small_correction():
    # heading_hold_speed 0.05 m/s. First the robot is sent along 0.7 rad; then, with the
    # reference at 0.01 m/s, a correction of about 0.6 m/s along +y (|u| above the hold
    # speed): theta_d follows it. A correction of 1 mm with the reference at rest: theta_d is
    # held where it was.
    ctl = _kinematic(heading_hold_speed=0.05)
    first = ctl.step(0.0, 0.0, 0.7, 0.1 * math.cos(0.7), 0.1 * math.sin(0.7), 0.7, 0.2, 0.01)
    assert first.desired_heading == pytest.approx(0.7, abs=0.05)
    held = ctl.step(0.0, 0.0, 0.7, 1e-4 * math.cos(2.0), 1e-4 * math.sin(2.0), 0.7, 0.0, 0.01)
    assert held.desired_heading == first.desired_heading
    moved = ctl.step(0.0, 0.0, 0.7, 0.0, 0.02, 0.7, 0.01, 0.01)
    assert moved.desired_heading == pytest.approx(0.5 * math.pi, abs=0.2)


def test_gating_scales_the_speed_by_the_cosine_of_the_heading_error():
    args = (0.0, 0.0, 0.5, 0.3, 0.1, 0.0, 0.2, 0.01)
    on = _kinematic(heading_gating=True, max_linear_speed=0.0, max_angular_speed=0.0,
                    max_wheel_speed=0.0).step(*args)
    off = _kinematic(max_linear_speed=0.0, max_angular_speed=0.0, max_wheel_speed=0.0).step(*args)
    assert on.heading_error == off.heading_error != 0.0
    assert on.linear_speed == pytest.approx(off.linear_speed * math.cos(off.heading_error))


def test_a_layer_of_half_a_period_widens_a_thinner_boundary_layer():
    # A heading error of 1 mrad: outside a 1 urad layer (the switch saturates), inside the
    # layer of half a period, 0.5 eta3 dt = 2.5 mrad (the switch is proportional).
    thin = dict(heading_switch='saturation', heading_boundary_layer=1e-6)
    theta_d = _kinematic(**thin).step(0.0, 0.0, 0.0, 0.3, 0.05, 0.0, 0.2, 0.01).desired_heading
    args = (0.0, 0.0, theta_d + 1e-3, 0.3, 0.05, 0.0, 0.2, 0.01)

    def second_step(**options):                 # the first step's dt is not used
        ctl = _kinematic(**options)
        ctl.step(*args)
        return ctl.step(*args).angular_speed
    assert second_step(heading_layer_periods=0.5, **thin) != second_step(**thin)


def test_a_linear_hold_without_a_setpoint_period_holds_nothing():
    inputs = wavy_inputs(50)
    linear = SpeedController(SpeedControllerParams(setpoint_hold='linear'))
    zero = SpeedController(SpeedControllerParams(setpoint_hold='zero'))
    assert [linear.step(*row, DT) for row in inputs] == [zero.step(*row, DT) for row in inputs]
