"""No observer slows, blocks or stops the control path (a plotter, a recorder, a slow
subscriber): lockstep runs stay equal to the offline simulator, realtime runs go on."""

import json
import re
import signal
import subprocess
import sys

import numpy as np
import pytest

from mower_sim.reports.scenario_report import to_jsonable

from helpers import DURATION, OutputWatcher, follows_the_offline_circle, launch

SLOW_TOPICS = ('left_wheel/controller_state', 'tracking_error', 'joint_states')


def slow_observer(qos: str) -> tuple[subprocess.Popen, OutputWatcher]:
    """A subscriber that sleeps 50 ms in every callback, on three busy topics."""
    proc = subprocess.Popen([sys.executable, '-m', 'mower_sim.nodes.slow_observer', '--qos',
                             qos, '--sleep', '0.05', *SLOW_TOPICS],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = OutputWatcher(proc)
    out.wait_for('slow observer of', 90)
    return proc, out


def stop_observer(proc, out) -> str:
    proc.send_signal(signal.SIGINT)
    assert proc.wait(60) == 0, out.text
    return out.text


@pytest.mark.parametrize('qos, layout', [('keep_last', 'processes'), ('keep_all', 'processes'),
                                         ('keep_last', 'all'), ('keep_all', 'all')])
def test_a_slow_observer_leaves_a_lockstep_run_equal_to_the_offline_simulator(
        tmp_path, offline_circle, qos, layout):
    proc, out = slow_observer(qos)
    try:
        summary, traces, _ = launch(tmp_path, '--scenario', 'circle', '--duration',
                                    str(DURATION), '--layout', layout)
    finally:
        text = stop_observer(proc, out)
    assert 'received' in text
    ref = offline_circle.tracking
    assert len(traces['t']) == len(ref.motor_col('t'))
    for wheel in ('left', 'right'):
        np.testing.assert_array_equal(traces[f'voltage_{wheel}'],
                                      ref.motor_col(f'voltage_{wheel}'))
        np.testing.assert_array_equal(traces[f'speed_{wheel}'], ref.motor_col(f'speed_{wheel}'))
    np.testing.assert_array_equal(traces['heading_error'], ref.kin_col('heading_error'))
    graph = summary.pop('graph')
    assert graph['complete'] and graph['missing_motor_samples'] == 0
    assert summary == to_jsonable(offline_circle.summary)


@pytest.mark.parametrize('qos, layout', [('keep_all', 'processes'), ('keep_last', 'wheels')])
def test_with_a_slow_observer_a_realtime_run_goes_on_and_tracks(
        tmp_path, offline_circle, qos, layout):
    proc, out = slow_observer(qos)
    try:
        _, _, run = launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                           '--duration', str(DURATION), '--layout', layout, check=False)
    finally:
        text = stop_observer(proc, out)
    traces = dict(np.load(tmp_path / 'run.npz'))
    # No node died (that would be exit 1); 3 would mean the machine could not keep up,
    # which the run then says, with its reason, on stderr and in the JSON.
    assert run.returncode in (0, 3), run.stderr
    summary = json.loads((tmp_path / 'run.json').read_text())
    graph = summary['graph']
    assert (run.returncode == 3) == (not graph['complete'])
    if run.returncode == 3:
        assert 'mower-launch: error:' in run.stderr
    drops = graph['observer_samples_dropped']
    assert set(drops) == {'trajectory_publisher', 'kinematic_controller',
                          'left_motor_controller', 'right_motor_controller', 'sim_plant'}
    assert all(isinstance(n, int) and n >= 0 for n in drops.values())
    # The observer lost what it could not take (DDS keeps the newest for it), the control
    # path nothing: the robot tracks the circle as the offline run does.
    received = [int(n) for n in re.findall(r"': (\d+)", text.split('received')[-1])]
    assert len(received) == len(SLOW_TOPICS) and max(received) < 0.5 * 1000 * DURATION
    assert graph['realtime']['samples_published'] > 0
    follows_the_offline_circle(traces, offline_circle.tracking)
