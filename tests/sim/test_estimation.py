"""The pose estimator in the loop, offline: a robot's own sensing (config/sensing/rtk.yaml:
RTK-GNSS at 10 Hz, 1 cm, 80 ms late, a gyro with a drifting bias, 2 % slip) instead of the
paper's perfect pose, scored against the true pose."""

import numpy as np
import pytest
from scipy.stats import chi2

from mower_sim.config.files import load_config
from mower_sim.offline.scenarios import estimation, run_scenario
from mower_sim.offline.columns import KIN_COLUMNS, MOTOR_COLUMNS
from mower_sim.offline.simulator import simulate_tracking

RTK = ['config/sensing/rtk.yaml']
K = KIN_COLUMNS.index


def run(scenario, sets=(), params=RTK):
    config = load_config(scenario, 'realizable', params, list(sets))
    return run_scenario(scenario, 'realizable', config)


def true_position_error(kin):
    """|true position - reference| at every tick (x_error = x - x_ref)."""
    return np.hypot(kin[:, K('true_x')] - kin[:, K('x')] + kin[:, K('x_error')],
                    kin[:, K('true_y')] - kin[:, K('y')] + kin[:, K('y_error')])


@pytest.mark.parametrize('scenario', ['circle', 'detour'])
def test_with_real_sensing_the_robot_tracks_the_truth_with_smooth_voltages(scenario):
    s = run(scenario).summary
    assert s['in_band_until_end']
    # Measured: circle 1.4 cm / 0.009 rad, detour 1.3 cm / 0.013 rad; jitter 0.18 V,
    # ripple 0.24 V (circle) and 0.80 V (detour, its junctions).
    assert s['true_max_position_error_m'] <= 0.02
    assert s['true_max_heading_error_rad'] <= 0.03
    assert s['estimator_max_position_error_m'] <= 0.01
    for side in ('left', 'right'):
        assert s['voltage_jitter_V'][side] <= 0.5
        assert s['transient_ripple_V'][side] <= 1.0
    assert s['gnss_fixes']['accepted'] >= 0.99 * s['duration_s'] * 10.0 - 1


def test_the_perfect_pose_is_what_the_controllers_track_without_sensing():
    kin = run('circle', params=[]).tracking.kin
    for name in ('x', 'y', 'theta'):
        assert np.array_equal(kin[:, K(name)], kin[:, K('true_' + name)])
    assert not np.any(kin[:, K('position_std')])


def nees_of_runs(runs: int, sets=()) -> np.ndarray:
    """NEES of (x, y, theta) at every tick from 2 s on, of ``runs`` seeded circles, each with
    its own sensor noise, gyro bias at the start and slip (drawn from its seed)."""
    eps = []
    for seed in range(runs):
        draw = np.random.default_rng(seed)
        config = load_config('circle', 'realizable', RTK, [
            f'sim_plant.sensing.seed={seed}', 'mower_sim.duration=20',
            f'sim_plant.sensing.gyro_bias={float(draw.normal(0.0, 0.01))!r}',
            f'sim_plant.slip={float(draw.uniform(0.0, 0.04))!r}', *sets])
        kin = simulate_tracking(config.build('kinematic_controller'),
                                config.build('left_motor_controller'),
                                config.build('right_motor_controller'),
                                config.build('sim_plant'), config.build('trajectory_publisher'),
                                20.0, **estimation(config)).kin
        e = np.stack([kin[:, K('filter_x')] - kin[:, K('true_x')],
                      kin[:, K('filter_y')] - kin[:, K('true_y')],
                      np.angle(np.exp(1j * (kin[:, K('filter_theta')]
                                            - kin[:, K('true_theta')])))], axis=1)
        P = np.empty((len(kin), 3, 3))
        for i, name in enumerate(('var_x', 'var_y', 'var_theta')):
            P[:, i, i] = kin[:, K(name)]
        P[:, 0, 1] = P[:, 1, 0] = kin[:, K('cov_xy')]
        P[:, 0, 2] = P[:, 2, 0] = kin[:, K('cov_x_theta')]
        P[:, 1, 2] = P[:, 2, 1] = kin[:, K('cov_y_theta')]
        eps.append(np.einsum('ki,ki->k', e, np.linalg.solve(P, e[..., None])[..., 0]))
    return np.array(eps)[:, 200:]


def consistency(eps: np.ndarray) -> tuple[float, float, float, float, float]:
    """``(mean, low, high, inside, above)``: the average NEES over runs and ticks, the
    two-sided 95 % bounds of the average over runs (chi-square with 3 N degrees of freedom,
    over N), and the fractions of ticks whose average over the runs lies inside and above."""
    runs = eps.shape[0]
    low, high = chi2.ppf(0.025, 3 * runs) / runs, chi2.ppf(0.975, 3 * runs) / runs
    mean = eps.mean(axis=0)
    return (float(mean.mean()), low, high, float(np.mean((mean >= low) & (mean <= high))),
            float(np.mean(mean > high)))


def test_the_filter_is_consistent_over_fifty_seeded_runs():
    """Bar-Shalom's NEES test over 50 Monte Carlo runs: the average NEES lies within its 95 %
    chi-square bounds, and never sits above them (a filter too sure of itself).

    Measured: average 2.78, inside at 87-93 % of the ticks, above at 0-2 %: the runs' errors
    are correlated from tick to tick, so the fraction inside varies with the noise drawn;
    the ticks outside lie below the bound, where the filter is a little cautious (the
    published pose's smoothing changes the path, not the filter)."""
    mean, low, high, inside, above = consistency(nees_of_runs(50))
    assert low <= mean <= high, (mean, low, high)
    assert inside >= 0.8 and above <= 0.05, (inside, above)


def test_a_filter_that_trusts_its_gyro_too_much_fails_the_consistency_test():
    # The gyro's noise taken ten times smaller than it is: the heading grows overconfident.
    mean, low, high, inside, above = consistency(
        nees_of_runs(20, ['pose_estimator.gyro_noise=0.0005',
                          'pose_estimator.yaw_acceleration_noise=0.006']))
    assert mean > high or above > 0.05


def test_a_ten_second_outage_mid_stripe_drifts_centimetres_and_rejoins_smoothly():
    sets = ['mower_sim.duration=70', 'sim_plant.sensing.outage_start=40',
            'sim_plant.sensing.outage_duration=10']
    result = run('detour', sets)
    kin, s = result.tracking.kin, result.summary
    t = kin[:, K('t')]
    assert s['gnss_fixes']['no_fix'] == 100                 # 10 s of NO_FIX at 10 Hz
    end = np.searchsorted(t, 50.0)
    assert true_position_error(kin)[end] <= 0.10             # measured 0.4 cm
    # The correction when fixes return reaches the wheels as a drift, not a step.
    for side in ('left', 'right'):
        assert s['transient_ripple_V'][side] <= 1.0            # measured 0.25 V
    assert s['in_band_until_end']


def test_a_fix_a_metre_off_is_refused_and_moves_nothing():
    jump = ['mower_sim.duration=10', 'sim_plant.sensing.multipath_time=5.0']
    lost = ['mower_sim.duration=10', 'sim_plant.sensing.outage_start=4.95',
            'sim_plant.sensing.outage_duration=0.1']          # that one fix never came
    a, b = run('circle', jump), run('circle', lost)
    assert a.summary['gnss_fixes']['gated'] == 1 and b.summary['gnss_fixes']['no_fix'] == 1
    assert np.array_equal(a.tracking.motor, b.tracking.motor)
    assert np.array_equal(a.tracking.kin, b.tracking.kin)


def test_a_pose_too_uncertain_stops_the_wheels_until_fixes_return():
    # Dead reckoning made fast to drift (slip_walk), a bound the robot can meet at rest.
    sets = ['mower_sim.duration=70', 'sim_plant.sensing.outage_start=20',
            'sim_plant.sensing.outage_duration=30', 'kinematic_controller.max_pose_std=0.03',
            'pose_estimator.slip_walk=0.02', 'pose_estimator.initial_position_std=0.01',
            'pose_estimator.initial_heading_std=0.01']
    result = run('detour', sets)
    kin, motor = result.tracking.kin, result.tracking.motor
    t, tm = kin[:, K('t')], motor[:, MOTOR_COLUMNS.index('t')]
    std = kin[:, K('position_std')]
    over = t[std > 0.03]
    assert 20.0 < over[0] < 50.0 and over[-1] < 50.2       # over the bound only in the outage
    setpoint = motor[:, MOTOR_COLUMNS.index('setpoint_left')]
    stopped = (tm > over[0] + 0.05) & (tm < over[-1])
    assert np.all(setpoint[stopped] == 0.0)                 # zero setpoints while uncertain
    assert abs(motor[-1, MOTOR_COLUMNS.index('speed_left')]) > 0.5       # and on again
    assert result.summary['in_band_until_end']
