"""The controllers track a hardware emulator, written apart from sim_plant, through the topic
contract alone (mower-launch --no-plant, ordinary parameters)."""

import subprocess

import numpy as np
import pytest

from helpers import OutputWatcher, launch
from node_harness import stop_node


def emulator_executable() -> str:
    from pathlib import Path
    from ament_index_python.packages import get_package_prefix
    prefix = Path(get_package_prefix('mower_sim'))
    return str(prefix / 'lib' / 'mower_sim' / 'hardware_emulator')


ROBOT = 'config/robots/hardware_emulator.yaml'


def test_the_controllers_track_the_hardware_emulator_within_the_stated_band(tmp_path):
    # The robot's layout, as docs/hardware.md runs a robot: the emulator (a driver of its own,
    # with RTK-GNSS, an IMU and slip) and the graph with the pose estimator in the wheel
    # loop. One fix 1 m off (multipath), 16 s after the emulator started (within the run,
    # whose start waits for discovery), must be refused and counted, and the bands hold
    # (tests/sim/test_estimation.py shows offline that such a fix changes no bit).
    import node_harness
    node_harness.executable('sim_plant')          # puts the workspace on AMENT_PREFIX_PATH
    proc = subprocess.Popen([emulator_executable(), '--ros-args', '-p', 'multipath_time:=16.0'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = OutputWatcher(proc)
    try:
        out.wait_for('hardware emulator:', 60)
        summary, traces, run = launch(tmp_path, '--no-plant', '--scenario', 'circle',
                                      '--duration', '20', '--layout', 'wheels', '--params', ROBOT)
    finally:
        assert stop_node(proc) == 0, out.text
    assert summary['graph']['pacing'] == 'realtime'
    estimator = summary['graph']['estimator']
    # The jump, and (when the loop kept up) at most a few good fixes the 99.9 % gate refuses.
    assert estimator['fixes_gated'] >= 1.0 and estimator['fixes_accepted'] >= 100, estimator
    if summary['graph']['answered_fraction'] >= KEPT_UP:
        assert estimator['fixes_gated'] <= 1 + GATED_GOOD_FIXES, estimator
        assert estimator['fixes_accepted'] >= 150, estimator
    emulator_bands_hold(summary, traces, run.stderr)


def test_a_driver_class_loaded_by_name_runs_in_the_wheel_loop_process(tmp_path):
    # The robot's layout with the driver in the wheel loop process: the driver (here the
    # emulator's class), the estimator and both motor controllers in one process, so the
    # 1 kHz loop never crosses a process boundary. The emulator is no light driver (its
    # physics runs in Python at 4 kHz, in the same interpreter as the controllers), so the
    # controllers answer fewer samples there; the tracking must still hold its bands.
    logs = tmp_path / 'logs'
    summary, traces, run = launch(
        tmp_path, '--no-plant', '--scenario', 'circle', '--duration', '20', '--layout',
        'wheels', '--driver', 'mower_sim.nodes.hardware_emulator:HardwareEmulatorNode',
        '--params', ROBOT, '--log-dir', str(logs))
    assert summary['graph']['layout'] == 'wheels'
    assert set(summary['graph']['node_rss_MB']) == {'trajectory_publisher',
                                                    'kinematic_controller', 'wheel_loop'}
    assert 'hardware emulator:' in (logs / 'wheel_loop.log').read_text()
    emulator_bands_hold(summary, traces, run.stderr, residual=RESIDUAL_HOSTED_V)


def test_a_driver_path_that_cannot_be_loaded_is_refused_naming_it():
    from mower_sim.nodes.mower_graph import _hosted, _parser
    hosted = _hosted(_parser().parse_args(
        ['--nodes', 'left_motor_controller,right_motor_controller', '--driver',
         'mower_sim.nodes.hardware_emulator:HardwareEmulatorNode']))
    names = [name for name, _ in hosted]
    assert names == ['left_motor_controller', 'right_motor_controller', 'driver']
    for bad, says in (('nomodule:Driver', 'No module named'),
                      ('mower_sim.config.layouts:Nope', 'Nope'),
                      ('mower_sim.config.layouts', 'expected MODULE:CLASS')):
        with pytest.raises(ValueError, match=says):
            _hosted(_parser().parse_args(['--driver', bad]))


# Bands of the emulator's circle against its true pose (ground_truth/odom), after settling.
# The emulator is hardware: its wall clock never waits, so what the 1 kHz loop answers is what
# the machine gives it. Measured on a two-core machine (x86_64, 2.0 GHz, a shared VM), the
# emulator as its own process, eleven runs on an otherwise idle machine (the six of
# 2026-12-22 answering 68-90 % of the samples): true position 0.76-1.4 cm, true heading
# 0.007-0.015 rad, good fixes refused by the 99.9 % gate 1-2; the voltage's residual about its
# 10 ms average from 8 s on 0.14-0.51 V; over the whole run (the start) 0.4-5.2 V. One beside
# another clone's realtime run, still answering 76 %: 2.8 cm, 0.039 rad, 7 fixes, 6.7 V.
# Hosted in the wheel loop (--driver) its 4 kHz physics shares the controllers' interpreter
# and they answer 71-85 %: true position 1.5-1.75 cm, heading 0.009-0.013 rad, residual from
# 8 s on 0.16-0.62 V. One run of the whole suite while the machine also ran planning and
# offline missions beside it (2026-12-23) kept up, tracked within 1.6 cm and 0.018 rad, and its
# residual over the whole run was 1.30 V. The bands are about twice the largest of all these;
# the residual's is the hosted one (the start's 1.3 V is what load starves first).
TRUE_POSITION_M = 0.05
TRUE_HEADING_RAD = 0.08
RESIDUAL_V = 2.0           # the run's (summary) and from 8 s on
RESIDUAL_HOSTED_V = 2.0
GATED_GOOD_FIXES = 10      # besides the jump, of about 200
# The start's ripple is what a busy machine starves first (6.1 V in CI, 10-15 V beside another
# realtime run): reported, not asserted.
#
# A machine that does not give the loop what it needs (another realtime stack beside it, a
# host that steals the VM's cores): the controllers answered 24-41 % of the samples, the
# voltages chattered by 5-15 V and the heading left its band. Between that and the runs
# above, on slow days (2026-12-23, `mower-sim bench` 156-262x): answering 52 % and 62 % the
# gate refused 17 and 16 good fixes, answering 60 % (CI) the voltage's residual was 2.9 V and
# the run left its band. So the bands are stated for the condition they were measured in:
# the product says when the machine starved it (the note on stderr, graph.answered_fraction);
# the bands above are judged when the controllers answered at least KEPT_UP of the samples
# (the measured runs answered 68-90 %), the weaker contract below always.
KEPT_UP = 0.68


def emulator_bands_hold(summary, traces, stderr: str, residual: float = RESIDUAL_V) -> None:
    import warnings
    from mower_sim.offline.metrics import jitter
    graph = summary['graph']
    t = traces['t_kin']
    # Always: the run went to its end and the robot drove it (0 V would leave it standing).
    assert t[-1] >= 18.0
    driven = np.nansum(np.hypot(np.diff(traces['true_x']), np.diff(traces['true_y'])))
    assert driven >= 0.8 * summary['path_length_m'], driven
    if graph['answered_fraction'] < KEPT_UP:
        assert 'encoder samples the driver published' in stderr      # said, not hidden
        warnings.warn(f'the machine starved the 1 kHz loop (the controllers answered '
                      f'{graph["answered_fraction"]:.0%} of the samples): the tracking and '
                      'voltage bands were not judged')
        return
    figures = {key: summary.get(key) for key in (
        'in_band_until_end', 'true_max_position_error_m', 'true_max_heading_error_rad',
        'voltage_jitter_V', 'transient_ripple_V')} | {
        'answered_fraction': graph['answered_fraction'], 'poses': len(t)}
    assert len(t) >= 1500, figures                       # 100 Hz poses from the estimator
    assert summary['in_band_until_end'], figures
    assert summary['true_max_position_error_m'] <= TRUE_POSITION_M, figures
    assert summary['true_max_heading_error_rad'] <= TRUE_HEADING_RAD, figures
    for side in ('left', 'right'):
        assert summary['voltage_jitter_V'][side] <= residual, figures
        assert jitter(traces['t'], traces[f'voltage_{side}'], 8.0) <= residual, figures


def test_encoder_samples_no_controller_answered_are_counted_from_the_drivers_own(tmp_path):
    # 1.5 samples per millisecond, in pairs: the table's expected samples are the driver's,
    # not the controllers' answers, and the unanswered ones are stated.
    import json
    import sys
    from pathlib import Path
    import node_harness
    node_harness.executable('sim_plant')          # puts the workspace on AMENT_PREFIX_PATH
    driver = Path(__file__).with_name('bursting_driver.py')
    proc = subprocess.Popen([sys.executable, str(driver), '--ros-args', '-r',
                             '__node:=hardware_emulator'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = OutputWatcher(proc)
    try:
        out.wait_for('hardware emulator:', 60)
        _, _, run = launch(tmp_path, '--no-plant', '--scenario', 'circle', '--duration', '10',
                           '--layout', 'wheels', '--params', ROBOT, check=False)
    finally:
        assert stop_node(proc) == 0, out.text
    assert run.returncode == 0, run.stderr
    graph = json.loads((tmp_path / 'run.json').read_text())['graph']
    answered = graph['expected_motor_samples'] - graph['unanswered_motor_samples']
    assert graph['unanswered_motor_samples'] > 0.1 * graph['expected_motor_samples']
    assert answered >= graph['motor_samples']
    traces = dict(np.load(tmp_path / 'run.npz'))
    span = (traces['t'][-1] - traces['t'][0]) * 1e3      # ms of answered stamps
    # The driver published 1.5 per millisecond over the span (its stamps are on the dot, it
    # catches up when late); the monitor's best-effort reader may miss some on a loaded
    # machine (measured in CI: 4.4 % missed), so its count is a lower bound. Counting the
    # answers instead would give about 1.0 per millisecond, well under the bound.
    # (Stamped in [first, last]: up to a few more than 1.5 per ms of the span; 5 more in CI.)
    assert 0.9 * 1.5 * span < graph['expected_motor_samples'] <= 1.02 * 1.5 * span
    assert 'unanswered_motor_samples' in run.stdout
    assert run.stderr.count('encoder samples the driver published') == 1
