"""The kinematic controller's decisions around its law (kinematic_supervisor.py), no ROS."""

import math

from mower_control.laws.kinematic_controller import KinematicParams
from mower_control.supervision.kinematic_supervisor import ERROR, OK, WARN, KinematicSupervisor
from mower_control.supervision.node_settings import KinematicNodeSettings

MS = 1_000_000
TICK = 10 * MS
AHEAD = (0.0, 0.0, 0.0, 0.1, 0.0)      # reference at the origin, heading +x at 0.1 m/s


def supervisor(**settings):
    return KinematicSupervisor(KinematicParams(), KinematicNodeSettings(**settings), started=0.0)


def test_a_pose_is_answered_with_setpoints_and_a_re_sent_one_with_the_same():
    s = supervisor()
    s.reference(0, AHEAD)
    first = s.pose(0, 0.0, 0.0, 0.0, now=0.0)
    assert len(first) == 1 and first[0].left > 0.0 and first[0].tracking is not None
    assert s.pose(0, 0.0, 0.0, 0.0, now=0.01) == first


def test_before_any_reference_there_is_nothing_to_track():
    assert supervisor().pose(0, 0.0, 0.0, 0.0, now=0.0) == []


def test_in_lockstep_a_pose_waits_for_its_own_reference_sample():
    s = supervisor(synchronous=True)
    s.reference(0, AHEAD)
    s.pose(0, 0.0, 0.0, 0.0, now=0.0)
    assert s.pose(TICK, 0.001, 0.0, 0.0, now=0.01) == []
    released = s.reference(TICK, (0.001, 0.0, 0.0, 0.1, 0.0))
    assert [c.stamp for c in released] == [TICK]
    assert released[0].tracking[0] == 0.0                   # tracked against its own sample


def test_a_pose_that_waited_past_sync_timeout_uses_the_newest_reference():
    s = supervisor(synchronous=True, sync_timeout=0.5, odom_timeout=0.0)
    s.reference(0, AHEAD)
    s.pose(0, 0.0, 0.0, 0.0, now=0.0)
    s.pose(TICK, 0.001, 0.0, 0.0, now=1.0)
    assert s.watchdog(now=1.2, clock_ns=0) == []
    assert [c.stamp for c in s.watchdog(now=1.6, clock_ns=0)] == [TICK]


def test_a_stale_reference_gives_zero_setpoints_and_is_counted():
    s = supervisor(reference_timeout=0.1)
    s.reference(0, AHEAD)
    assert s.pose(100 * MS, 0.01, 0.0, 0.0, now=0.0)[0].tracking is not None
    stale = s.pose(101 * MS, 0.01, 0.0, 0.0, now=0.0)
    assert (stale[0].left, stale[0].right, stale[0].tracking) == (0.0, 0.0, None)
    assert s.stale_references == 1
    assert s.status(0.0)[:2] == (WARN, 'reference stale: zero setpoints')


def test_a_position_error_beyond_the_limit_aborts_the_mission_for_good():
    s = supervisor(max_tracking_error=0.5)
    s.reference(0, AHEAD)
    aborted = s.pose(0, 0.0, 0.6, 0.0, now=0.0)
    assert aborted[0].tracking is None and aborted[0].left == 0.0
    assert s.take_abort() == 'position error 0.600 m beyond max_tracking_error = 0.5 m at ' \
        't = 0.00 s'
    assert s.take_abort() is None                          # said once
    s.reference(TICK, AHEAD)
    assert s.pose(TICK, 0.0, 0.0, 0.0, now=0.0)[0].left == 0.0   # latched, even back on path
    assert s.status(0.0)[0] == ERROR


def test_bad_poses_and_references_are_refused_and_counted():
    s = supervisor(max_position=100.0)
    s.reference(0, AHEAD)
    assert s.reference(TICK, (math.nan, 0.0, 0.0, 0.1, 0.0)) == []
    assert s.reference(TICK, AHEAD, checked=(0.0, 0.0, math.inf, 1.0)) == []
    assert s.pose(0, math.nan, 0.0, 0.0, now=0.0) == []
    assert s.pose(0, 500.0, 0.0, 0.0, now=0.0) == []
    assert s.guard.refused == {'reference_non_finite': 2, 'non_finite': 1, 'implausible': 1}
    assert s.status(0.0)[:2] == (WARN, 'inputs refused')


def test_no_pose_for_odom_timeout_gives_zero_setpoints_once():
    s = supervisor(odom_timeout=0.5)
    s.reference(0, AHEAD)
    s.pose(0, 0.0, 0.0, 0.0, now=1.0)
    assert s.watchdog(now=1.4, clock_ns=5) == []
    lost = s.watchdog(now=1.6, clock_ns=5)
    assert [(c.stamp, c.left, c.tracking) for c in lost] == [(5, 0.0, None)]
    assert s.watchdog(now=2.0, clock_ns=6) == []
    assert s.status(1.6)[:2] == (ERROR, 'no pose: zero setpoints')
    s.reference(TICK, AHEAD)
    assert s.pose(TICK, 0.0, 0.0, 0.0, now=2.0)[0].tracking is not None
    assert s.status(2.0)[0] == OK


def test_a_pose_too_uncertain_gives_zero_setpoints_until_it_is_certain_again():
    s = supervisor(max_pose_std=0.25)
    s.reference(0, AHEAD)
    assert s.pose(0, 0.0, 0.0, 0.0, now=0.0, position_std=0.1)[0].left > 0.0
    s.reference(TICK, AHEAD)
    stopped = s.pose(TICK, 0.0, 0.0, 0.0, now=0.01, position_std=0.3)
    assert stopped[0].left == stopped[0].right == 0.0 and stopped[0].tracking is None
    level, message, values = s.status(0.01)
    assert level == ERROR and 'pose uncertain' in message and values['pose_std_m'] == 0.3
    assert any('max_pose_std' in log.text for log in s.take_logs())
    s.reference(2 * TICK, AHEAD)
    assert s.pose(2 * TICK, 0.0, 0.0, 0.0, now=0.02, position_std=0.1)[0].left > 0.0
    assert s.status(0.02)[0] == OK


def test_a_pose_whose_covariance_is_not_finite_is_no_certainty():
    s = supervisor(max_pose_std=0.25)
    s.reference(0, AHEAD)
    assert s.pose(0, 0.0, 0.0, 0.0, now=0.0, position_std=math.nan)[0].left == 0.0


def test_while_a_wheel_is_e_stopped_setpoints_are_zero_and_the_law_restarts_on_the_reset():
    s = supervisor(max_tracking_error=0.5)
    s.reference(0, AHEAD)
    assert s.pose(0, 0.0, 0.0, 0.0, now=0.0)[0].left > 0.0
    s.e_stop_latched('left', True)
    s.e_stop_latched('right', True)
    s.reference(TICK, (5.0, 0.0, 0.0, 0.0, 0.0))   # far off: no abort judged while stopped
    stopped = s.pose(TICK, 0.0, 0.0, 0.0, now=0.01)
    assert (stopped[0].left, stopped[0].right, stopped[0].tracking) == (0.0, 0.0, None)
    assert s.status(0.01)[:2] == (WARN, 'robot e-stopped: zero setpoints, mission paused')
    s.e_stop_latched('left', False)                 # one wheel reset: still stopped
    assert s.pose(2 * TICK, 0.0, 0.0, 0.0, now=0.02)[0].tracking is None
    s.e_stop_latched('right', False)
    s.reference(3 * TICK, AHEAD)
    resumed = s.pose(3 * TICK, 0.0, 0.0, 0.0, now=0.03)[0]
    fresh = supervisor()
    fresh.reference(0, AHEAD)
    assert resumed[1:] == fresh.pose(0, 0.0, 0.0, 0.0, now=0.0)[0][1:]   # as at the start
    assert s.aborted is None


def test_poses_and_references_of_different_clocks_are_an_error_naming_both_stamps():
    s = supervisor()
    epoch = 1_766_361_600 * 1_000_000_000        # a reference stamped by the system clock
    s.reference(epoch, AHEAD)
    assert s.pose(TICK, 0.0, 0.0, 0.0, now=0.5) == []     # nothing at or before t = 0.01 s
    assert s.status(1.0)[0] == OK                           # not yet STALL_S
    s.watchdog(now=2.6, clock_ns=0)
    level, message, _ = s.status(2.6)
    assert level == ERROR and message.startswith('clock mismatch: poses stamped t = 0.01 s')
    assert 'use_sim_time' in message
    assert [log.level for log in s.take_logs()] == [ERROR]
    s.watchdog(now=2.7, clock_ns=0)
    assert s.take_logs() == []                              # said once


def test_no_pose_and_no_reference_are_each_named_after_the_stall_time():
    s = supervisor()
    assert s.status(2.5)[:2] == (WARN, 'waiting for poses on odom: none in 2 s')
    s.pose(0, 0.0, 0.0, 0.0, now=2.5)
    assert 'waiting for the reference' in s.status(5.0)[1]
