"""Tracking scenarios: the circle (43) and the whole detour, realizable and as printed."""

import numpy as np
import pytest

from mower_sim.offline.bands import BANDS, BATTERY_V, SETTLED_BAND
from mower_sim.config.files import load_config
from mower_sim.offline.scenarios import run_scenario
from mower_sim.offline.columns import MOTOR_COLUMNS


def run(scenario, profile='realizable', sets=()):
    return run_scenario(scenario, profile, load_config(scenario, profile, sets=sets))


def applied_voltages(result):
    m = result.tracking.motor
    return m[:, [MOTOR_COLUMNS.index('voltage_left'), MOTOR_COLUMNS.index('voltage_right')]]


def assert_settled_by(summary, bands):
    s = summary['settle_time_s']
    assert s['x'] is not None and s['x'] <= bands.settle_x
    assert s['y'] is not None and s['y'] <= bands.settle_y
    assert s['theta'] is not None and s['theta'] <= bands.settle_theta
    assert summary['in_band_until_end'] is True


@pytest.fixture(scope='module')
def circle():
    return run('circle')


def test_realizable_circle_never_applies_more_than_the_battery(circle):
    assert np.abs(applied_voltages(circle)).max() <= BATTERY_V
    assert circle.summary['peak_abs_voltage_V']['left'] <= BATTERY_V


def test_realizable_circle_settles_within_its_bands_and_stays(circle):
    assert_settled_by(circle.summary, BANDS['circle'])
    after = circle.summary['max_abs_error_after_settle']
    assert max(after['x'], after['y'], after['theta']) <= SETTLED_BAND


def test_realizable_circle_voltage_jitter_is_at_most_20_mV(circle):
    for side in ('left', 'right'):
        assert circle.summary['voltage_jitter_V'][side] <= BANDS['circle'].jitter


def test_realizable_circle_has_no_chattering_in_its_start_manoeuvre(circle):
    # The residual of the jitter metric over the whole run from 0.2 s: the turn onto the
    # circle, the clamp at the start and the approach at 3.5 s included (9.3 / 14.4 V with the
    # staircase setpoints and the second-order filter).
    for side in ('left', 'right'):
        assert circle.summary['transient_ripple_V'][side] <= BANDS['circle'].transient_ripple


@pytest.mark.parametrize('turn_speed', [0.1, 0.01])
def test_realizable_detour_whole_path_stays_in_band_within_24_V(turn_speed):
    result = run('detour', sets=[f'trajectory_publisher.detour.turn_speed={turn_speed}'])
    summary = result.summary
    # The whole path: the run lasts until the reference has come to rest at the end.
    assert summary['duration_s'] >= 56.28 / 0.1
    assert np.abs(applied_voltages(result)).max() <= BATTERY_V
    assert_settled_by(summary, BANDS['detour'])
    for side in ('left', 'right'):
        assert summary['voltage_jitter_V'][side] <= BANDS['detour'].jitter
        # Start and every junction included (13 V at 0.1 m/s turns with curvature steps).
        assert summary['transient_ripple_V'][side] <= BANDS['detour'].transient_ripple
    # In band at every line-to-arc junction (in_band_until_end covers them; check directly).
    kin = result.tracking
    t = kin.kin_col('t')
    start = max(summary['settle_time_s'].values())
    for event in result_path_events(result):
        near = (t > event - 0.5) & (t < event + 2.0) & (t >= start)
        assert np.abs(kin.kin_col('x_error')[near]).max() <= SETTLED_BAND
        assert np.abs(kin.kin_col('y_error')[near]).max() <= SETTLED_BAND
        assert np.abs(kin.kin_col('heading_error')[near]).max() <= SETTLED_BAND


def result_path_events(result):
    return [e for e in result.tracking.path.event_times if e > 10.0]


def test_paper_circle_runs_and_reports_the_voltage_and_wheel_speed_it_needs():
    summary = run('circle', 'paper').summary
    # Printed gains, sgn and no limits: it tracks, but asks for hundreds of kilovolts.
    assert summary['peak_command_voltage_V']['left'] > 1e4
    assert summary['peak_abs_voltage_V']['left'] == summary['peak_command_voltage_V']['left']
    assert summary['peak_wheel_speed_rad_s'] > 50.0
    assert summary['saturation_fraction'] == 0.0      # no clamp in the paper profile


@pytest.mark.parametrize('periods, holds', [(3.0, True), (0.0, False)])
def test_10_hz_positioning_tracks_the_circle_without_a_heading_limit_cycle(periods, holds):
    # Positioning at 10 Hz (RTK GPS, the hardware emulator): with the layer of (34) no thinner
    # than 3 eta3 dt the heading settles and the wheels hold the circle's steady speeds; with
    # phi = 0.015 rad as at 100 Hz (periods = 0) the sampled law limit-cycles: theta_e swings
    # by +-0.12 rad and the wheel setpoints by 2.8 rad/s (docs/chattering.md).
    result = run('circle', sets=['kinematic_rate=10',
                                 f'kinematic_controller.heading_layer_periods={periods}'])
    tr = result.tracking
    late = tr.kin_col('t') >= 8.0
    heading = np.abs(tr.kin_col('heading_error')[late]).max()
    swing = np.ptp(tr.motor_col('setpoint_left')[tr.motor_col('t') >= 8.0])
    position = max(np.abs(tr.kin_col('x_error')[late]).max(),
                   np.abs(tr.kin_col('y_error')[late]).max())
    if holds:
        assert heading <= 0.02 and swing <= 0.1 and position <= 0.002
        assert np.abs(applied_voltages(result)).max() <= BATTERY_V
    else:
        assert heading >= 0.1 and swing >= 2.0


def test_a_graph_run_whose_first_pose_came_late_scores_as_the_offline_run(circle):
    # A realtime graph's first pose 0.8 s late (before any error settled): the graph's scorer
    # (summary_from_traces, what mower-launch and mower-report run) on the offline circle's
    # traces from 0.8 s on gives the offline run's settle times and largest errors after
    # settling (both are times of the run, not of the first sample).
    from mower_sim.reports.run_metrics import summary_from_traces
    result, config = circle, load_config('circle', 'realizable')
    run = result.tracking
    late = run.kin_col('t') >= 0.8
    traces = {'t_kin': run.kin_col('t')[late], 't': run.motor_col('t')}
    for key in ('x_error', 'y_error', 'heading_error'):
        traces[key] = run.kin_col(key)[late]
    for key in ('voltage', 'speed'):
        for side in ('left', 'right'):
            traces[f'{key}_{side}'] = run.motor_col(f'{key}_{side}')
    for side in ('left', 'right'):
        traces[f'command_voltage_{side}'] = run.motor_col(f'command_{side}')
    graph = summary_from_traces('circle', 'realizable', config, result.summary['duration_s'],
                                traces)
    offline = result.summary
    assert min(offline['settle_time_s'].values()) > 0.8
    assert graph['settle_time_s'] == offline['settle_time_s']
    assert graph['max_abs_error_after_settle'] == offline['max_abs_error_after_settle']
