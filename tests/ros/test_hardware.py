"""The controllers track a hardware emulator, written apart from sim_plant, through the topic
contract alone (mower-launch --no-plant, ordinary parameters)."""

import json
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


def test_the_controllers_track_the_hardware_emulator_within_the_stated_band(tmp_path):
    import node_harness
    node_harness.executable('sim_plant')          # puts the workspace on AMENT_PREFIX_PATH
    proc = subprocess.Popen([emulator_executable()], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    out = OutputWatcher(proc)
    try:
        out.wait_for('hardware emulator:', 60)
        summary, traces, _ = launch(tmp_path, '--no-plant', '--scenario', 'circle',
                                    '--duration', '12', '--layout', 'processes')
    finally:
        assert stop_node(proc) == 0, out.text
    assert summary['graph']['pacing'] == 'realtime'
    emulator_bands_hold(traces)


def test_a_driver_class_loaded_by_name_runs_in_the_wheel_loop_process(tmp_path):
    # The robot's layout: the driver (here the emulator's class) and both motor controllers
    # in one process, so the 1 kHz loop never crosses a process boundary. The emulator is no
    # light driver (its physics runs in Python at 10 kHz, in the same interpreter as the
    # controllers), so on one core it starves them: what must hold at any speed is that it
    # is hosted and driven there, that nothing crashes and that no voltage leaves the battery.
    logs = tmp_path / 'logs'
    _, _, run = launch(
        tmp_path, '--no-plant', '--scenario', 'circle', '--duration', '12', '--layout',
        'wheels', '--driver', 'mower_sim.nodes.hardware_emulator:HardwareEmulatorNode',
        '--log-dir', str(logs), check=False)
    assert run.returncode in (0, 3), run.stderr
    summary = json.loads((tmp_path / 'run.json').read_text())
    assert summary['graph']['layout'] == 'wheels'
    assert set(summary['graph']['node_rss_MB']) == {'trajectory_publisher',
                                                    'kinematic_controller', 'wheel_loop'}
    assert 'hardware emulator:' in (logs / 'wheel_loop.log').read_text()
    traces = dict(np.load(tmp_path / 'run.npz'))
    # The loop ran the whole run and answered throughout (how many of the 12000 samples it
    # answers is the machine's speed: mower-sim bench-graph measures it, not this test).
    t = traces['t']
    assert traces['t_kin'][-1] >= 10.0 and t[-1] >= 11.0
    assert summary['graph']['motor_samples'] >= 1000
    for wheel in ('left', 'right'):
        v = traces[f'voltage_{wheel}']
        assert np.all(np.isfinite(v)) and np.abs(v).max() <= 24.0


def test_a_driver_path_that_cannot_be_loaded_is_refused_naming_it():
    from mower_sim.nodes.mower_graph import _hosted, _parser
    hosted = _hosted(_parser().parse_args(
        ['--nodes', 'left_motor_controller,right_motor_controller', '--driver',
         'mower_sim.nodes.hardware_emulator:HardwareEmulatorNode']))
    names = [name for name, _ in hosted]
    assert names == ['left_motor_controller', 'right_motor_controller', 'driver']
    for bad, says in (('nomodule:Driver', 'No module named'), ('mower_sim.graph:Nope', 'Nope'),
                      ('mower_sim.graph', 'expected MODULE:CLASS')):
        with pytest.raises(ValueError, match=says):
            _hosted(_parser().parse_args(['--driver', bad]))


def emulator_bands_hold(traces) -> None:
    t = traces['t_kin']
    assert t[-1] >= 10.0 and len(t) >= 90               # 10 Hz positioning
    # Band (wall clock, 10 Hz poses 20 ms late with 2 mm noise, 4096-count encoders):
    # from 8 s on the position error stays within 3 cm and the heading error within
    # 0.6 rad (the desired heading of (28)/(29) turns with the pose noise once the position
    # error is millimetres); the voltage stays within the 24 V battery and finite.
    late = t >= 8.0
    assert np.abs(traces['x_error'][late]).max() <= 0.03
    assert np.abs(traces['y_error'][late]).max() <= 0.03
    assert np.abs(traces['heading_error'][late]).max() <= 0.6
    for wheel in ('left', 'right'):
        v = traces[f'voltage_{wheel}']
        assert np.all(np.isfinite(v)) and np.abs(v).max() <= 24.0
