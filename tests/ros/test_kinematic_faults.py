"""Kinematic controller fail-safes: stale inputs, impossible poses, mission abort."""

import math

import pytest

from mower_control.geometry import quaternion_from_yaw
from mower_msgs_py import convert
from mower_msgs_py.levels import Level
from mower_msgs_py.nodes.diagnostics import ERROR, WARN

from node_harness import running_node, values

TICK = 10_000_000                 # one odometry period [ns]
NAME = '/kinematic_controller'


@pytest.fixture
def kinematic(tmp_path, request):
    overrides = {'odom_timeout': 0.0, **getattr(request, 'param', {})}
    with running_node(tmp_path, 'kinematic_controller', overrides, 'kinematic controller:',
                      lambda p: (p.odom, p.reference)) as probe:
        yield probe


def pose(stamp, x, y, yaw=0.0, v=0.0):
    return convert.odometry(stamp, x, y, *quaternion_from_yaw(yaw), v)


def answer(probe, stamp, x, y, timeout=2.0):
    """Send a pose; the setpoints answering it (None if none came)."""
    probe.odom.publish(pose(stamp, x, y))
    try:
        probe.spin_until(lambda: any(s[0] == stamp for s in probe.wheel_setpoints), timeout)
    except AssertionError:
        return None
    return next(s for s in probe.wheel_setpoints if s[0] == stamp)[1:]


def test_a_stale_reference_gives_zero_setpoints(kinematic):
    kinematic.deliver(kinematic.reference, pose(0, 1.0, 0.0, 0.0, 0.1))
    assert answer(kinematic, 0, 0.0, 0.0) != (0.0, 0.0)   # 1 m behind: drive
    assert answer(kinematic, 5 * TICK, 0.0, 0.0) != (0.0, 0.0)   # 50 ms old: fine
    assert answer(kinematic, 20 * TICK, 0.0, 0.0) == (0.0, 0.0)  # 200 ms old: stop
    status = kinematic.wait_status(NAME, lambda s: 'reference stale' in s.message)
    assert Level.of(status.level) == WARN


@pytest.mark.parametrize('x', [math.nan, math.inf, 1e7])
def test_a_non_finite_or_impossible_pose_is_refused_and_counted(kinematic, x):
    kinematic.deliver(kinematic.reference, pose(0, 1.0, 0.0, 0.0, 0.1))
    assert answer(kinematic, 0, 0.0, 0.0) is not None
    assert answer(kinematic, TICK, x, 0.0, timeout=0.5) is None    # no setpoint from it
    reason = 'non_finite' if not math.isfinite(x) else 'implausible'
    status = kinematic.wait_status(NAME, lambda s: f'refused_{reason}' in values(s))
    assert values(status)[f'refused_{reason}'] == '1' and Level.of(status.level) == WARN


def test_a_tracking_error_beyond_the_limit_aborts_the_mission(kinematic):
    kinematic.deliver(kinematic.reference, pose(0, 0.0, 0.0, 0.0, 0.1))
    assert answer(kinematic, 0, 1.0, 1.0) != (0.0, 0.0)           # 1.41 m: within 2 m
    assert answer(kinematic, TICK, 2.0, 1.5) == (0.0, 0.0)         # 2.5 m: abort
    kinematic.spin_until(lambda: kinematic.aborted, 5)
    assert 'max_tracking_error = 2.0 m' in kinematic.aborted[0]
    kinematic.deliver(kinematic.reference, pose(2 * TICK, 1.0, 1.0, 0.0, 0.1))
    assert answer(kinematic, 2 * TICK, 1.0, 1.0) == (0.0, 0.0)     # latched
    status = kinematic.wait_status(NAME, lambda s: 'mission aborted' in s.message)
    assert Level.of(status.level) == ERROR


@pytest.mark.parametrize('kinematic', [{'odom_timeout': 0.2}], indirect=True)
def test_lost_odometry_publishes_zero_setpoints(kinematic):
    kinematic.deliver(kinematic.reference, pose(0, 1.0, 0.0, 0.0, 0.1))
    assert answer(kinematic, 0, 0.0, 0.0) != (0.0, 0.0)
    n = len(kinematic.wheel_setpoints)
    kinematic.spin(0.5)                                            # no pose for 0.5 s
    assert kinematic.wheel_setpoints[n:] and kinematic.wheel_setpoints[-1][1:] == (0.0, 0.0)
    status = kinematic.wait_status(NAME, lambda s: 'no pose' in s.message)
    assert Level.of(status.level) == ERROR
