"""The node graph in lockstep equals the offline simulator bit for bit, in every layout."""

import numpy as np
import pytest

from mower_sim.config.files import load_config
from mower_sim.reports.scenario_report import to_jsonable
from mower_sim.offline.scenarios import run_scenario

from helpers import launch

# A detour of two 1 m stripes and one half-circle turn (at 0.1 m/s: about 37 s).
SHORT_DETOUR = ['trajectory_publisher.detour.lawn_length=1.0',
                'trajectory_publisher.detour.lawn_width=3.0',
                'trajectory_publisher.detour.turn_speed=0.1']


# A robot's own sensing: the plant publishes GNSS fixes, a gyro and its true pose, and the
# pose estimator makes odom of them (in the wheel loop of the wheels layout).
RTK = ['config/sensing/rtk.yaml']


def offline(scenario, sets, params=()):
    return run_scenario(scenario, 'realizable',
                        load_config(scenario, 'realizable', list(params), sets=sets))


@pytest.mark.parametrize('scenario, sets, layout, params', [
    ('circle', [], 'processes', []), ('detour', SHORT_DETOUR, 'processes', []),
    ('circle', [], 'all', []), ('circle', [], 'wheels', []),
    ('circle', [], 'wheels', RTK), ('circle', ['mower_sim.duration=8'], 'processes', RTK)],
    ids=['circle', 'detour_two_stripes', 'circle_composed', 'circle_wheel_loop',
         'circle_sensing_wheel_loop', 'circle_sensing_processes'])
def test_lockstep_graph_traces_and_metrics_equal_the_offline_simulator(tmp_path, scenario,
                                                                       sets, layout, params):
    args = ['--scenario', scenario, '--layout', layout]
    for s in sets:
        args += ['--set', s]
    for p in params:
        args += ['--params', p]
    summary, traces, _ = launch(tmp_path, *args)
    ref = offline(scenario, sets, params)
    run = ref.tracking
    if scenario == 'detour':
        # Two stripes and one turn: a clothoid, the arc and a clothoid.
        assert len(run.path.segments) == 5 and np.count_nonzero(run.path.segments[:, 6]) == 2
    assert len(traces['t']) == len(run.motor_col('t'))
    # A synchronous estimator that gave up waiting for an input went ahead without it: the
    # traces cannot be equal (said first, being the cause).
    assert summary['graph'].get('estimator', {}).get('late_ticks', 0) == 0, summary['graph']
    for wheel in ('left', 'right'):
        np.testing.assert_array_equal(traces[f'setpoint_{wheel}'],
                                      run.motor_col(f'setpoint_{wheel}'))
        np.testing.assert_array_equal(traces[f'voltage_{wheel}'],
                                      run.motor_col(f'voltage_{wheel}'))
        np.testing.assert_array_equal(traces[f'command_voltage_{wheel}'],
                                      run.motor_col(f'command_{wheel}'))
        np.testing.assert_array_equal(traces[f'speed_{wheel}'], run.motor_col(f'speed_{wheel}'))
    for name in ('x_error', 'y_error', 'heading_error', 'x', 'y'):
        np.testing.assert_array_equal(traces[name], run.kin_col(name))
    graph = summary.pop('graph')
    if params:
        # The estimator's fix counts: offline in the summary, the graph's on /diagnostics.
        fixes = ref.summary.pop('gnss_fixes')
        assert summary['true_max_position_error_m'] is not None
        # (/diagnostics is once a wall second: its last count may be of a little earlier.)
        assert 0 < graph['estimator']['fixes_accepted'] <= fixes['accepted']
    assert graph['pacing'] == 'lockstep' and graph['layout'] == layout
    # The monitor is part of the barrier: it holds the run from step 0, on any machine.
    assert graph['complete'] and graph['missing_motor_samples'] == 0
    assert summary == to_jsonable(ref.summary)
