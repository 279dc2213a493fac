"""The lockstep barrier: a step is taken when both wheels answered it and the observers hold
the run up to the window."""

import pytest

from mower_sim.plant.lockstep import LockstepBarrier

P = 1_000_000     # 1 ms in ns


def test_a_step_is_due_only_once_both_wheels_answered_it():
    b = LockstepBarrier(P)
    assert b.add_voltage('left', 0, 1.5, k=0)
    assert not b.answered(0)
    assert b.add_voltage('right', 0, -2.0, k=0)
    assert b.answered(0) and b.take(0) == (1.5, -2.0)
    assert not b.answered(0)                      # taken


def test_an_answer_to_a_step_already_taken_is_ignored():
    b = LockstepBarrier(P)
    assert not b.add_voltage('left', 4 * P, 1.0, k=5)   # a re-sent step's answer
    assert b.add_voltage('left', 5 * P, 1.0, k=5)


def test_without_observers_every_step_may_be_published():
    b = LockstepBarrier(P, observers=0)
    assert all(b.observers_allow(k) for k in (0, 1, 10_000))


def test_before_any_observer_report_only_step_0_may_be_published():
    b = LockstepBarrier(P, observers=1, window=50)
    assert b.observers_allow(0)
    assert not b.observers_allow(1)               # step 0 is re-sent until it is held
    b.add_ack('monitor', 0)
    assert b.observers_allow(1) and b.observers_allow(50) and not b.observers_allow(51)


def test_the_window_follows_the_slowest_observer_and_acks_never_go_back():
    b = LockstepBarrier(P, observers=2, window=10)
    b.add_ack('monitor', 30 * P)
    assert not b.observers_allow(1)               # the second observer has said nothing
    b.add_ack('recorder', 5 * P)
    assert b.observers_allow(15) and not b.observers_allow(16)
    b.add_ack('recorder', 2 * P)                  # a repeated, older report
    assert b.observers_allow(15)
    b.add_ack('recorder', 40 * P)
    assert b.observers_allow(40) and not b.observers_allow(41)   # now the monitor's 30


def test_a_barrier_with_an_impossible_setting_is_refused():
    with pytest.raises(ValueError, match='window = 0'):
        LockstepBarrier(P, observers=1, window=0)
