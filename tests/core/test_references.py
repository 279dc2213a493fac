"""References: the circle (43), the detour lawn path, its speed profile, refused inputs."""

import math

import numpy as np
import pytest

from mower_control.errors import ParameterError, PathError
from mower_control.paths.references import (CircleParams, DetourParams, circle_path, detour_path,
                                            reference_at)
from mower_control.paths.trajectory import TrajectoryParams, build_path


def sample(path, dt, t_end=None):
    t_end = path.duration if t_end is None else t_end
    t = np.arange(0.0, t_end + dt, dt)
    return t, np.array([reference_at(path.segments, path.phases, tk) for tk in t])


def test_circle_reference_equals_eq_43():
    path = circle_path(CircleParams())
    t, ref = sample(path, 0.01, 70.0)
    np.testing.assert_allclose(ref[:, 0], 1.0 + np.sin(0.1 * t), atol=1e-9)
    np.testing.assert_allclose(ref[:, 1], 1.0 + np.cos(0.1 * t), atol=1e-9)
    # Heading of the velocity of (43): atan2(-sin, cos) = -0.1 t; speed w r; yaw rate -w.
    np.testing.assert_allclose(np.unwrap(ref[:, 2]), -0.1 * t, atol=1e-9)
    np.testing.assert_allclose(ref[:, 3], 0.1)
    np.testing.assert_allclose(ref[:, 4], -0.1)


@pytest.mark.parametrize('turn_speed', [0.1, 0.01])
def test_detour_reference_is_continuous_in_pose_heading_and_speed(turn_speed):
    d = DetourParams(turn_speed=turn_speed)
    path = detour_path(d)
    dt = 0.01
    t, ref = sample(path, dt)
    step = np.hypot(np.diff(ref[:, 0]), np.diff(ref[:, 1]))
    assert step.max() <= d.line_speed * dt * (1 + 1e-9)
    yaw_step = np.abs(np.diff(np.unwrap(ref[:, 2])))
    assert yaw_step.max() <= d.line_speed / d.turn_radius * dt * (1 + 1e-9)
    assert np.abs(np.diff(ref[:, 3])).max() <= d.max_acceleration * dt * (1 + 1e-9)
    # The feed-forward speed is the derivative of the position (central difference).
    speed_fd = np.hypot(*np.gradient(ref[:, :2], dt, axis=0).T)
    np.testing.assert_allclose(speed_fd[1:-1], ref[1:-1, 3], atol=2e-3)
    assert ref[-1, 3] == 0.0 and ref[0, 3] == d.line_speed


def test_detour_over_the_papers_lawn_has_five_stripes_joined_by_half_circles():
    d = DetourParams()                       # 6 m x 10 m, margin 1 m, turn radius 0.5 m
    path = detour_path(d)
    assert d.stripe_count == 5
    assert path.length == pytest.approx(5 * 10.0 + 4 * math.pi * 0.5)
    ref = reference_at(path.segments, path.phases, path.duration + 1.0)
    assert (ref[0], ref[1]) == (pytest.approx(10.0), pytest.approx(5.0))  # last stripe ends there
    t, samples = sample(path, 0.05)
    assert samples[:, 1].min() >= 1.0 - 1e-9 and samples[:, 1].max() <= 5.0 + 1e-9


def test_detour_speed_profile_without_acceleration_bound_steps_like_the_paper():
    d = DetourParams(max_acceleration=0.0, turn_speed=0.01)
    path = detour_path(d)
    assert path.duration == pytest.approx(50.0 / 0.1 + 4 * math.pi * 0.5 / 0.01)


def test_turn_radius_below_half_the_track_width_is_refused_naming_it():
    with pytest.raises(PathError, match=r'detour.turn_radius = 0.1 m is below half the track'):
        TrajectoryParams(detour=DetourParams(turn_radius=0.1), track_width=0.3)


def test_lawn_too_small_for_one_stripe_is_refused_naming_it():
    with pytest.raises(PathError, match=r'detour.lawn_width = 1.5 m is too small'):
        DetourParams(lawn_width=1.5, edge_margin=1.0)


@pytest.mark.parametrize('field', ['line_speed', 'turn_speed'])
@pytest.mark.parametrize('value', [0.0, -0.1])
def test_non_positive_speed_is_refused_naming_it(field, value):
    with pytest.raises(ParameterError, match=field):
        DetourParams(**{field: value})


def test_circle_with_non_positive_radius_is_refused():
    with pytest.raises(ParameterError, match='radius'):
        build_path(TrajectoryParams(path='circle', circle=CircleParams(radius=0.0)))


def test_a_rotated_lawn_mowed_to_the_right_stays_inside_its_rectangle():
    # Any size, a 30 degree stripe angle, stripes laid to the right of the first one.
    d = DetourParams(lawn_length=8.0, lawn_width=5.0, edge_margin=1.0, start_x=2.0,
                     start_y=3.0, stripe_angle=math.pi / 6, turn_side='right',
                     turn_radius=0.5, turn_speed=0.1)
    assert d.stripe_count == 4                     # (5 - 2 * 1) / (2 * 0.5) + 1
    path = detour_path(d)
    _, ref = sample(path, 0.05)
    c, s = math.cos(d.stripe_angle), math.sin(d.stripe_angle)
    along = (ref[:, 0] - d.start_x) * c + (ref[:, 1] - d.start_y) * s
    across = -(ref[:, 0] - d.start_x) * s + (ref[:, 1] - d.start_y) * c
    r = d.turn_radius
    assert along.min() >= -r - 1e-9 and along.max() <= d.lawn_length + r + 1e-9
    assert across.max() <= 1e-9                                  # all to the right
    assert across.min() >= -(d.stripe_count - 1) * 2 * r - 1e-9    # inside the margins
    # Mowed area: the stripes cover the lawn between the margins.
    assert path.length == pytest.approx(4 * 8.0 + 3 * math.pi * r)


def test_a_reference_carried_forward_moves_along_its_heading_and_turns_at_its_rate():
    from mower_control.paths.references import reference_ahead
    assert reference_ahead(1.0, 2.0, 0.3, 0.5, 0.2, 0.0) == (1.0, 2.0, 0.3)
    x, y, yaw = reference_ahead(1.0, 2.0, math.pi / 2, 0.5, 0.2, 0.02)
    np.testing.assert_allclose((x, y, yaw), (1.0, 2.01, math.pi / 2 + 0.004), atol=1e-12)


def test_a_clothoid_equals_fresnels_integrals():
    from scipy.special import fresnel
    from mower_control.paths.references import pose_along
    radius, length = 0.5, 0.2                        # curvature 0 -> 1/R over L
    for ds in (0.05, 0.2):
        scale = math.sqrt(math.pi * radius * length)   # A sqrt(pi), A^2 = R L
        s_f, c_f = fresnel(ds / scale)
        x, y, yaw = pose_along(0.0, 0.0, 0.0, 0.0, 1.0 / (radius * length), ds)
        assert (x, y) == (pytest.approx(scale * c_f, abs=1e-14),
                          pytest.approx(scale * s_f, abs=1e-14))
        assert yaw == pytest.approx(ds * ds / (2.0 * radius * length))


@pytest.mark.parametrize('turn_speed', [0.1, 0.01])
def test_transitions_make_the_curvature_continuous_and_keep_the_stripes(turn_speed):
    plain = detour_path(DetourParams(turn_speed=turn_speed))
    d = DetourParams(turn_speed=turn_speed, transition_length=0.2)
    path = detour_path(d)
    seg = path.segments
    stripes = seg[(seg[:, 5] == 0.0) & (seg[:, 6] == 0.0)]
    np.testing.assert_array_equal(stripes[:, [1, 2, 3, 4]],
                                  plain.segments[plain.segments[:, 5] == 0.0][:, [1, 2, 3, 4]])
    # Every junction: the piece's end pose is the next one's start, the curvature does not step.
    from mower_control.paths.references import pose_along
    for a, b in zip(seg[:-1], seg[1:]):
        x, y, yaw = pose_along(a[2], a[3], a[4], a[5], a[6], a[1])
        assert math.hypot(x - b[2], y - b[3]) < 1e-12 and abs(yaw - b[4]) < 1e-12
        assert a[5] + a[6] * a[1] == pytest.approx(b[5], abs=1e-12)
    # The sampled yaw rate v kappa has no steps: per sample of dt it changes by at most
    # (v^2 kappa' + a kappa) dt, with v at most the turn speed wherever kappa is not 0.
    dt = 0.01
    rate_steps = np.abs(np.diff(sample(path, dt)[1][:, 4]))
    bound = (turn_speed ** 2 * np.abs(seg[:, 6]).max()
             + d.max_acceleration * np.abs(seg[:, 5]).max()) * dt
    assert rate_steps.max() <= bound * (1 + 1e-6)
    # Without transitions it steps by the turn's whole yaw rate at each junction.
    plain_steps = np.abs(np.diff(sample(plain, dt)[1][:, 4]))
    assert plain_steps.max() >= 0.99 * turn_speed / d.turn_radius


def test_the_arc_of_a_turn_with_transitions_keeps_the_turn_two_radii_wide():
    from scipy.special import fresnel
    from mower_control.paths.references import turn_arc_radius
    r = turn_arc_radius(0.5, 0.2)
    assert r == pytest.approx(0.5 - 0.2 ** 2 / (24 * 0.5), abs=1e-4) and r < 0.5
    scale = math.sqrt(math.pi * r * 0.2)
    half_width = scale * fresnel(0.2 / scale)[0] + r * math.cos(0.2 / (2 * r))
    assert half_width == pytest.approx(0.5, abs=1e-14)
    assert turn_arc_radius(0.5, 0.0) == 0.5


def test_transitions_too_long_for_the_turn_are_refused_naming_them():
    with pytest.raises(PathError, match=r'detour.transition_length = 2.0 m'):
        DetourParams(transition_length=2.0)
    with pytest.raises(PathError, match=r'detour.transition_length = 0.3 m makes the arc'):
        TrajectoryParams(detour=DetourParams(turn_radius=0.16, transition_length=0.3))


def test_the_distance_covered_is_the_integral_of_the_speed_and_stops_at_the_length():
    import numpy as np
    from mower_control.paths.references import DetourParams, reference_at
    from mower_control.paths.trajectory import TrajectoryParams, build_path
    path = build_path(TrajectoryParams(path='detour', detour=DetourParams()))
    times = np.linspace(0.0, path.duration, 20001)
    speeds = np.array([reference_at(path.segments, path.phases, t).speed for t in times])
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (speeds[1:] + speeds[:-1])
                                                * np.diff(times))])
    covered = np.array([path.distance_at(t) for t in times])
    assert np.abs(covered - integral).max() < 1e-3
    assert path.distance_at(30.0) == 3.0                  # 30 s of the 0.1 m/s first stripe
    assert path.distance_at(path.duration + 100.0) == path.length
