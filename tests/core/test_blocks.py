"""What the controller nodes decide besides their laws (supervision/blocks.py), without ROS."""

import pytest

from mower_control.supervision.blocks import (Deferred, EStopLatch, ReferenceBuffer,
                                              SetpointSchedule, tracking_abort)

MS = 1_000_000
MOTOR, KIN = 1 * MS, 10 * MS      # 1 kHz encoder samples, 100 Hz kinematic ticks


def schedule(*setpoints):
    s = SetpointSchedule(MOTOR, KIN)
    for stamp, value in setpoints:
        s.add(stamp, value)
    return s


def test_a_sample_uses_the_newest_setpoint_stamped_strictly_before_it():
    s = schedule((0, 1.0), (10 * MS, 2.0))
    assert s.for_sample(10 * MS, 0.0).value == 1.0      # the tick's own setpoint acts next step
    assert s.for_sample(11 * MS, 0.0) == (2.0, 10 * MS, False)


def test_before_any_setpoint_the_wheel_is_held_at_rest_and_nothing_is_stale():
    assert SetpointSchedule(MOTOR, KIN).for_sample(5 * MS, 0.01) == (0.0, None, False)


def test_a_setpoint_older_than_the_timeout_is_stale_and_a_zero_timeout_never_is():
    s = schedule((0, 1.0))
    assert not s.for_sample(50 * MS, 0.05).stale        # exactly the timeout: still fresh
    assert s.for_sample(51 * MS, 0.05).stale
    assert not s.for_sample(10_000 * MS, 0.0).stale


def test_in_lockstep_a_sample_right_after_a_tick_is_due_only_once_that_setpoint_is_in():
    s = schedule((0, 1.0))
    assert not s.due_in(11 * MS)       # needs the setpoint of the tick at 10 ms
    s.add(10 * MS, 2.0)
    assert s.due_in(11 * MS)
    assert s.due_in(12 * MS)           # between ticks: nothing new is due
    assert s.due_in(0)                 # the first sample needs nothing


def test_only_the_newest_setpoints_are_held():
    s = schedule(*[(k * KIN, float(k)) for k in range(10)])
    assert not s.due_in(KIN + MOTOR)                   # forgotten: 4 held
    assert s.for_sample(100 * MS, 0.0).value == 9.0


def test_an_asserted_e_stop_latches_until_released_and_reset():
    e = EStopLatch()
    assert e.set(True) and e.latched
    assert not e.set(True)                             # latched already: not again
    assert e.reset() == (False, 'e_stop is still asserted: release it (publish false) first')
    assert e.latched
    assert not e.set(False) and e.latched              # releasing alone keeps it latched
    assert e.reset() == (True, 'e-stop reset') and not e.latched
    assert e.reset() == (True, 'no e-stop latched')


def test_a_pose_is_tracked_against_its_own_reference_else_the_newest_earlier_one():
    refs = ReferenceBuffer()
    assert refs.for_pose(0) is None                    # nothing to track yet
    refs.add(0, (0.0, 0.0, 0.0, 0.1, 0.0))
    refs.add(10 * MS, (1.0, 0.0, 0.0, 0.1, 0.0))
    assert refs.for_pose(10 * MS) == (10 * MS, (1.0, 0.0, 0.0, 0.1, 0.0))
    assert refs.for_pose(25 * MS)[0] == 10 * MS
    assert 10 * MS in refs and 20 * MS not in refs


def test_the_reference_buffer_forgets_the_oldest_beyond_its_size():
    refs = ReferenceBuffer()
    for k in range(ReferenceBuffer.KEEP + 5):
        refs.add(k * KIN, (float(k), 0.0, 0.0, 0.0, 0.0))
    assert len(refs) == ReferenceBuffer.KEEP and 0 not in refs
    assert refs.for_pose(0) is None


def test_a_held_input_is_released_once_and_expires_after_its_timeout():
    d: Deferred[float] = Deferred()
    assert d.stamp is None and not d.expired(100.0, 1.0)
    d.hold(7, 0.5, since=10.0)
    assert d.holds(7) and not d.holds(8) and d.stamp == 7
    assert not d.expired(11.0, 1.0) and d.expired(11.5, 1.0)
    assert d.take() == (7, 0.5)
    assert d.stamp is None
    with pytest.raises(LookupError):
        d.take()


def test_the_mission_is_aborted_beyond_the_position_error_limit_only():
    assert tracking_abort(0.3, 0.4, 0.5) is None
    assert tracking_abort(0.3, 0.41, 0.5) == \
        'position error 0.508 m beyond max_tracking_error = 0.5 m'
    assert tracking_abort(100.0, 0.0, 0.0) is None      # 0: never
