"""The motor controller's decisions around its law, no ROS
(mower_control/supervision/motor_supervisor.py)."""

import math

from mower_control.supervision.motor_supervisor import ERROR, OK, SAFE, WARN, MotorSupervisor
from mower_control.supervision.node_settings import MotorNodeSettings
from mower_control.laws.speed_controller import SpeedControllerParams

MS = 1_000_000


def supervisor(**settings):
    return MotorSupervisor(SpeedControllerParams(), MotorNodeSettings(**settings), started=0.0)


def volts(answers):
    return [v.volts for v in answers]


def test_a_sample_is_answered_by_the_law_and_a_re_sent_one_by_the_same_voltage():
    s = supervisor()
    s.setpoint(0, 2.0)
    first = s.sample(MS, 0.0, now=0.001)
    assert len(first) == 1 and first[0].stamp == MS and first[0].volts > 0.0
    assert first[0].answer.setpoint == 2.0
    assert s.sample(MS, 0.0, now=0.002) == first
    assert s.answered == 1


def test_in_lockstep_a_sample_waits_for_its_due_setpoint_and_goes_once_it_arrives():
    s = supervisor(synchronous=True)
    s.setpoint(0, 1.0)
    for k in range(1, 11):
        assert s.sample(k * MS, 0.0, now=k * 1e-3)
    assert s.sample(11 * MS, 0.0, now=0.011) == []        # needs the setpoint of 10 ms
    assert s.sample(11 * MS, 0.0, now=0.012) == []        # re-sent while waiting: still waits
    released = s.setpoint(10 * MS, 3.0)
    assert [v.stamp for v in released] == [11 * MS] and released[0].answer.setpoint == 3.0


def test_a_sample_that_waited_past_sync_timeout_uses_the_newest_setpoint():
    s = supervisor(synchronous=True, sync_timeout=0.5, feedback_timeout=0.0)
    s.setpoint(0, 1.0)
    s.sample(MS, 0.0, now=0.0)
    assert s.sample(11 * MS, 0.0, now=1.0) == []
    assert s.watchdog(now=1.2, clock_ns=0) == []
    late = s.watchdog(now=1.6, clock_ns=0)
    assert [v.stamp for v in late] == [11 * MS] and late[0].answer.setpoint == 1.0
    assert any('did not arrive' in log.text for log in s.take_logs())


def test_a_stale_setpoint_gives_exactly_zero_volts_and_is_counted():
    s = supervisor(setpoint_timeout=0.25)
    s.setpoint(0, 2.0)
    assert s.sample(250 * MS, 0.0, now=0.0)[0].volts != 0.0
    stale = s.sample(251 * MS, 0.0, now=0.0)
    assert stale[0].answer == SAFE and s.stale_setpoints == 1
    assert s.status(0.0)[:2] == (WARN, 'setpoint stale: 0 V')


def test_an_e_stop_latches_zero_volts_until_released_and_reset():
    s = supervisor()
    s.setpoint(0, 2.0)
    s.sample(MS, 0.0, now=0.0)
    stop = s.assert_e_stop(True)
    assert len(stop) == 1 and stop[0].answer is None and stop[0].volts == 0.0
    assert volts(s.sample(2 * MS, 0.0, now=0.0)) == [0.0]
    assert s.reset_e_stop()[0] is False                  # still asserted
    s.assert_e_stop(False)
    assert volts(s.sample(3 * MS, 0.0, now=0.0)) == [0.0]   # released, not reset: latched
    assert s.status(0.0)[:2] == (ERROR, 'e-stop latched: 0 V')
    assert s.reset_e_stop() == (True, 'e-stop reset')
    assert s.sample(4 * MS, 0.0, now=0.0)[0].volts > 0.0


def test_bad_samples_are_refused_counted_and_answered_with_the_last_safe_output():
    s = supervisor(max_plausible_speed=50.0)
    s.setpoint(0, 2.0)
    good = s.sample(MS, 0.0, now=0.0)[0].answer
    # The driver gets its answer: the last safe output, for the refused sample's stamp.
    assert [(v.stamp, v.answer) for v in s.sample(2 * MS, math.nan, now=0.0)] == [(2 * MS, good)]
    assert [(v.stamp, v.answer) for v in s.sample(3 * MS, 80.0, now=0.0)] == [(3 * MS, good)]
    assert s.sample(MS // 2, 0.0, now=0.0) == []             # stamped backwards
    assert s.guard.refused == {'non_finite': 1, 'implausible': 1, 'stamp_backwards': 1}
    s.refuse('missing_joint')
    s.setpoint(5 * MS, math.inf)
    s.setpoint(5 * MS, None)
    level, message, values = s.status(0.0)
    assert (level, message) == (WARN, 'inputs refused') and values['refused_total'] == 6


def test_no_encoder_sample_for_feedback_timeout_gives_zero_volts_then_resumes():
    s = supervisor(feedback_timeout=0.05)
    s.setpoint(0, 2.0)
    s.sample(MS, 0.0, now=1.0)
    assert s.watchdog(now=1.04, clock_ns=7) == []
    lost = s.watchdog(now=1.06, clock_ns=7)
    assert [(v.stamp, v.answer) for v in lost] == [(7, None)]
    assert s.status(1.06)[:2] == (ERROR, 'no encoder samples: 0 V')
    again = s.sample(100 * MS, 0.0, now=1.2)                # the observer starts afresh
    assert again[0].volts > 0.0 and s.status(1.2)[0] == OK


def test_one_wheel_is_not_reset_alone_while_the_other_is_latched_but_the_robot_reset_is():
    s = supervisor()
    s.setpoint(0, 2.0)
    s.assert_e_stop(True)
    s.assert_e_stop(False)
    s.peer_latched('right', True)
    ok, reason = s.reset_e_stop()
    assert not ok and 'right wheel' in reason and 'e_stop_reset' in reason
    assert volts(s.sample(MS, 0.0, now=0.0)) == [0.0]          # still latched: 0 V
    assert s.reset_e_stop(robot_wide=True) == (True, 'e-stop reset')
    assert s.sample(2 * MS, 0.0, now=0.0)[0].volts > 0.0


def test_with_the_other_wheel_clear_a_wheel_resets_alone():
    s = supervisor()
    s.assert_e_stop(True)
    s.assert_e_stop(False)
    s.peer_latched('right', True)
    s.peer_latched('right', False)
    assert s.reset_e_stop() == (True, 'e-stop reset')


def test_no_encoder_sample_and_no_setpoint_are_each_named_after_the_stall_time():
    s = supervisor()
    assert s.status(1.0)[0] == OK
    s.watchdog(2.5, 0)
    assert s.status(2.5)[:2] == (WARN, 'waiting for encoder samples on joint_states: none '
                                       'received (no driver?)')
    assert [log.level for log in s.take_logs()] == [WARN]
    s.sample(MS, 0.0, now=2.6)
    assert 'no wheel setpoint received on wheel_speed_setpoints' in s.status(2.6)[1]
    s.setpoint(MS, 1.0)
    assert s.status(2.7)[0] == OK
