"""The realtime ledger: slip, unanswered and late samples, latency percentiles, bounded."""

import math

from mower_sim.plant.realtime import ANSWER_HORIZON, LatencyHistogram, RealtimeLedger

P = 1_000_000


def test_a_run_whose_samples_are_all_answered_in_time_keeps_up():
    ledger = RealtimeLedger(P)
    for k in range(3000):
        ledger.sent(k * P, k * P)
        ledger.voltage('left', k * P, k * P + 100_000)
        ledger.voltage('right', k * P, k * P + 200_000)
    now = 3000 * P
    assert ledger.answered == 3000 and ledger.late == 0
    assert ledger.keeping_up(now) and ledger.problem(now) is None
    assert 190 <= ledger.latency.percentile_us(50) <= 215     # 200 us, to one bin


def test_samples_one_wheel_never_answers_make_the_run_fall_behind():
    ledger = RealtimeLedger(P, min_answered=0.95)
    for k in range(3000):
        ledger.sent(k * P, k * P)
        ledger.voltage('left', k * P, k * P + 100_000)
        if k % 10:                               # the right wheel misses one in ten
            ledger.voltage('right', k * P, k * P + 100_000)
    now = 3000 * P
    assert math.isclose(ledger.answered_fraction(), 0.9, abs_tol=0.01)
    assert not ledger.keeping_up(now)
    assert 'answered by both wheels' in ledger.problem(now)
    assert len(ledger._pending) <= ANSWER_HORIZON               # memory stays bounded


def test_sim_time_slip_beyond_the_limit_is_stated_after_the_first_second_not_failed():
    ledger = RealtimeLedger(P, max_slip=0.05)
    ledger.sent(0, 0)
    ledger.slipped(200 * P)
    assert ledger.slip_note(500 * P) is None            # too early to judge
    note = ledger.slip_note(2000 * P)
    assert 'tracking figures' in note and 'stand' in note
    assert ledger.values(2000 * P)['slip_fraction'] == 0.1      # the one figure
    assert ledger.problem(2000 * P) is None and ledger.keeping_up(2000 * P)


def test_an_answer_later_than_one_period_counts_as_late():
    ledger = RealtimeLedger(P)
    ledger.sent(0, 0)
    ledger.voltage('left', 0, 3 * P)
    ledger.voltage('right', 0, 3 * P)
    assert ledger.answered == 1 and ledger.late == 1
    assert 'over 1 samples' in ledger.summary()


def test_the_latency_histogram_gives_percentiles_to_within_one_bin():
    h = LatencyHistogram()
    for us in range(1, 1001):
        h.add(us * 1000)
    assert math.isclose(h.percentile_us(50), 500, rel_tol=0.07)
    assert math.isclose(h.percentile_us(99), 990, rel_tol=0.07)
    assert h.percentile_us(100) == 1000.0 and math.isnan(LatencyHistogram().percentile_us(50))
