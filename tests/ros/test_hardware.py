"""The controllers track a hardware emulator, written apart from sim_plant, through the topic
contract alone (mower-launch --no-plant, ordinary parameters)."""

import subprocess

import numpy as np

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
    # in one process, so the 1 kHz loop never crosses a process boundary.
    summary, traces, _ = launch(
        tmp_path, '--no-plant', '--scenario', 'circle', '--duration', '12', '--layout',
        'wheels', '--driver', 'mower_sim.nodes.hardware_emulator:HardwareEmulatorNode',
        '--log-dir', str(tmp_path / 'logs'))
    assert summary['graph']['layout'] == 'wheels'
    assert set(summary['graph']['node_rss_MB']) == {'trajectory_publisher',
                                                    'kinematic_controller', 'wheel_loop'}
    assert 'hardware emulator:' in (tmp_path / 'logs' / 'wheel_loop.log').read_text()
    emulator_bands_hold(traces)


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
