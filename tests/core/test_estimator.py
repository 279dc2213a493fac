"""The pose estimator's filter against closed forms and invariants, and its late-fix replay."""

import math

import numpy as np
import pytest

from mower_control.errors import ParameterError
from mower_control.estimation import Datum, EstimatorParams, PoseEstimator
from mower_control.estimation.filter import (FIX_ACCEPTED, FIX_GATED, OUTPUT_SIZE, S_SLIP,
                                             S_THETA, S_X, S_Y, STATE_SIZE, antenna_position,
                                             correct_fix, predict, smooth_output, worst_std)
from mower_control.supervision.estimator_supervisor import EstimatorSupervisor
from mower_control.supervision.node_settings import EstimatorNodeSettings
from mower_msgs_py.levels import Level

TICK = 10_000_000       # ns: 100 Hz


def straight_state(slip: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    s = np.zeros(STATE_SIZE)
    s[S_SLIP] = slip
    return s, np.eye(STATE_SIZE) * 1e-4


def test_prediction_moves_at_the_ground_speed_along_the_heading():
    c = EstimatorParams().constants()
    s, P = straight_state(slip=0.02)
    s[S_THETA] = 0.3
    predict(c, s, P, 0.5, 0.1, np.zeros((STATE_SIZE, STATE_SIZE)))
    # (1 - slip) v dt along theta (omega = 0: the mid-point heading is theta)
    np.testing.assert_allclose([s[S_X], s[S_Y]],
                               0.98 * 0.05 * np.array([math.cos(0.3), math.sin(0.3)]),
                               rtol=1e-15)
    assert np.all(np.linalg.eigvalsh(P) > 0.0) and np.array_equal(P, P.T)


def test_prediction_by_zero_seconds_changes_nothing():
    c = EstimatorParams().constants()
    s, P = straight_state()
    s0, P0 = s.copy(), P.copy()
    predict(c, s, P, 1.0, 0.0, np.zeros((STATE_SIZE, STATE_SIZE)))
    assert np.array_equal(s, s0) and np.array_equal(P, P0)


def test_a_fix_pulls_the_position_by_the_kalman_gain_of_its_variance():
    # P_xx = R: the gain is 1/2 on each axis (no lever arm, no correlation).
    c = EstimatorParams().constants()
    s, P = straight_state()
    code, d2 = correct_fix(c, s, P, 0.02, -0.01, 1e-4, 1e-4, 0.0)
    assert code == FIX_ACCEPTED
    np.testing.assert_allclose([s[S_X], s[S_Y]], [0.01, -0.005], rtol=1e-12)
    np.testing.assert_allclose([P[S_X, S_X], P[S_Y, S_Y]], [0.5e-4, 0.5e-4], rtol=1e-12)
    np.testing.assert_allclose(d2, (0.02 ** 2 + 0.01 ** 2) / 2e-4, rtol=1e-12)


def test_the_lever_arm_puts_the_antenna_ahead_of_base_link():
    c = EstimatorParams(antenna_x=0.2, antenna_y=0.1).constants()
    np.testing.assert_allclose(antenna_position(c, 1.0, 2.0, math.pi / 2), (0.9, 2.2),
                               atol=1e-15)
    # A fix exactly where the antenna is: no innovation, nothing moves.
    s, P = straight_state()
    s[S_THETA] = math.pi / 2
    e, n = antenna_position(c, 0.0, 0.0, math.pi / 2)
    before = s.copy()
    code, d2 = correct_fix(c, s, P, e, n, 1e-4, 1e-4, 0.0)
    assert code == FIX_ACCEPTED and d2 == 0.0 and np.array_equal(s, before)


def test_a_fix_a_metre_off_is_gated_and_changes_nothing():
    c = EstimatorParams().constants()
    s, P = straight_state()
    s0, P0 = s.copy(), P.copy()
    code, d2 = correct_fix(c, s, P, 1.0, 0.0, 1e-4, 1e-4, 0.0)
    assert code == FIX_GATED and d2 > 1000.0
    assert np.array_equal(s, s0) and np.array_equal(P, P0)


def test_worst_std_is_the_larger_principal_axis():
    # [[2, 1], [1, 2]] has eigenvalues 1 and 3.
    assert worst_std(2.0, 1.0, 2.0) == pytest.approx(math.sqrt(3.0), rel=1e-15)
    assert worst_std(4.0, 0.0, 1.0) == 2.0


def drive(est: PoseEstimator, ticks: int, start: int = 0, left: float = 1.0,
          right: float = 1.2) -> None:
    for k in range(start, start + ticks):
        est.tick(k * TICK, left, right, 0.0667)


def test_a_late_fix_gives_the_bits_of_the_same_fix_on_time():
    params = EstimatorParams(antenna_x=0.2)
    on_time, late = PoseEstimator(params), PoseEstimator(params)
    drive(on_time, 11)
    assert on_time.fix(10 * TICK, 0.31, 0.02, 1e-4, 1e-4) == 'accepted'
    drive(on_time, 8, start=11)
    drive(late, 19)                               # the fix arrives 80 ms after its stamp
    assert late.fix(10 * TICK, 0.31, 0.02, 1e-4, 1e-4) == 'accepted'
    a, b = on_time.estimate(), late.estimate()
    assert a.stamp == b.stamp == 18 * TICK
    assert np.array_equal(a.covariance, b.covariance)
    assert (a.x, a.y, a.theta, a.slip) == (b.x, b.y, b.theta, b.slip)


def test_a_fix_between_two_ticks_is_fused_at_its_own_stamp():
    # Predicting to the stamp, fusing, predicting on: not the same as fusing at a tick.
    params = EstimatorParams()
    between, at_tick = PoseEstimator(params), PoseEstimator(params)
    drive(between, 20)
    drive(at_tick, 20)
    assert between.fix(10 * TICK + 4_000_000, 0.03, 0.0, 1e-4, 1e-4) == 'accepted'
    assert at_tick.fix(10 * TICK, 0.03, 0.0, 1e-4, 1e-4) == 'accepted'
    assert between.estimate().x != at_tick.estimate().x


def test_fixes_too_old_out_of_order_or_ahead_are_refused_and_counted():
    est = PoseEstimator(EstimatorParams(history_length=0.1))
    drive(est, 30)
    assert est.fix(2 * TICK, 0.0, 0.0, 1e-4, 1e-4) == 'too_old'
    assert est.fix(25 * TICK + 1, 0.03, 0.0, 1e-4, 1e-4) == 'accepted'
    assert est.fix(24 * TICK, 0.03, 0.0, 1e-4, 1e-4) == 'out_of_order'
    # In the same tick interval: its replay would start before the other and lose it.
    assert est.fix(25 * TICK + 2, 0.03, 0.0, 1e-4, 1e-4) == 'out_of_order'
    assert est.fix(26 * TICK, 0.03, 0.0, 1e-4, 1e-4) == 'accepted'
    # A fix on a tick is in that tick's stored state: the next may start from there.
    assert est.fix(26 * TICK + 1, 0.03, 0.0, 1e-4, 1e-4) == 'accepted'
    assert est.fix(31 * TICK, 0.03, 0.0, 1e-4, 1e-4) == 'ahead'
    assert est.outcomes == {'accepted': 3, 'gated': 0, 'too_old': 1, 'out_of_order': 2,
                            'ahead': 0}


def test_the_published_pose_is_continuous_and_reaches_the_estimate():
    c = EstimatorParams(output_time_constant=0.5, output_max_speed=0.05).constants()
    out = np.zeros(OUTPUT_SIZE)
    s = np.zeros(STATE_SIZE)
    smooth_output(c, out, s, 0.0, 0)                # the first tick: the estimate itself
    s[S_X] = 0.1                                    # a correction of 10 cm (after an outage)
    steps = []
    for k in range(1, 1001):
        before = out[0]
        smooth_output(c, out, s, 0.0, k * TICK)
        steps.append(out[0] - before)
    assert max(steps) <= 0.05 * 0.01 + 1e-15       # never faster than output_max_speed
    assert out[0] == pytest.approx(0.1, abs=1e-6)   # and there within 10 s


def test_without_a_time_constant_the_estimate_is_published():
    c = EstimatorParams(output_time_constant=0.0).constants()
    out = np.zeros(OUTPUT_SIZE)
    s = np.zeros(STATE_SIZE)
    smooth_output(c, out, s, 0.0, 0)
    s[S_X] = 0.3
    smooth_output(c, out, s, 0.0, TICK)
    assert out[0] == 0.3


def test_the_datum_round_trip_is_exact_to_a_micrometre():
    datum = Datum(52.0, 13.0, 40.0)
    lat, lon, alt = datum.to_geodetic(12.5, -7.25)
    e, n, u = datum.to_local(lat, lon, alt)
    assert abs(e - 12.5) < 1e-6 and abs(n + 7.25) < 1e-6 and abs(u) < 1e-6
    assert lat < 52.0 and lon > 13.0


def test_bad_parameters_name_the_field():
    with pytest.raises(ParameterError, match='gyro_noise'):
        EstimatorParams(gyro_noise=-1.0)
    with pytest.raises(ParameterError, match='datum_latitude'):
        EstimatorParams(datum_latitude=91.0)


def supervisor(**settings: object) -> EstimatorSupervisor:
    return EstimatorSupervisor(EstimatorParams(), EstimatorNodeSettings(**settings))


def test_a_synchronous_tick_waits_for_its_gyro_and_the_fix_due():
    sup = supervisor(synchronous=True, sync_fix_rate=10.0, sync_fix_latency=0.08)
    lat, lon, alt = sup.datum.to_geodetic(0.0, 0.0)
    assert sup.encoders(0, 0.0, 0.0, 0.0) == []            # waits for the gyro at t = 0
    assert len(sup.gyro(0, 0.0)) == 1                       # t = 0: no fix is due yet
    sup.encoders(80 * 1_000_000, 0.0, 0.0, 0.0)             # 80 ms: the fix of t = 0 is due
    assert sup.gyro(80 * 1_000_000, 0.0) == []
    out = sup.fix(0, 2, lat, lon, alt, 1e-4, 1e-4, 0.0, 2)
    assert len(out) == 1 and out[0].stamp == 80 * 1_000_000
    assert sup.estimator.outcomes['accepted'] == 1


def test_refused_encoder_samples_are_counted_and_answer_nothing():
    sup = supervisor()
    assert sup.encoders(0, float('nan'), 0.0, 0.0) == []
    assert sup.encoders(0, 100.0, 0.0, 0.0) == []
    assert len(sup.encoders(TICK, 0.0, 0.0, 0.0)) == 1
    assert sup.encoders(TICK // 2, 0.0, 0.0, 0.0) == []
    assert dict(sup.refused) == {'non_finite_speed': 1, 'implausible_speed': 1,
                                 'stamp_backwards': 1}


def test_a_no_fix_message_is_counted_and_fused_as_nothing():
    sup = supervisor()
    sup.encoders(0, 0.0, 0.0, 0.0)
    sup.fix(0, -1, math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, 0)
    sup.encoders(TICK, 0.0, 0.0, 0.0)
    assert sup.no_fix == 1 and sup.estimator.outcomes['accepted'] == 0
    level, message, values = sup.status(0.0)
    assert level == Level.WARN and 'dead reckoning' in message


def test_on_the_wall_clock_a_gyro_sample_later_than_its_tick_goes_into_the_next():
    sup = supervisor()
    sup.encoders(0, 0.0, 0.0, 0.0)
    sup.encoders(TICK, 0.0, 0.0, 0.0)
    sup.gyro(TICK - 1_000_000, 0.02)            # stamped before the tick, arrived after it
    sup.encoders(2 * TICK, 0.0, 0.0, 0.0)
    assert sup.estimator.inputs[sup.estimator.meta[1], 3] == 1.0       # the tick had a gyro
