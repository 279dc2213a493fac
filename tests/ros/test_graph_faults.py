"""Faults of the whole graph: bad parameter files, a node killed mid-run, lost and corrupt
samples; and /diagnostics from every node."""

import os
import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
import rclpy

from helpers import launch, start_launch, stop
from conftest import our_processes

SHORT_DETOUR = ['--set', 'trajectory_publisher.detour.lawn_length=1.0',
                '--set', 'trajectory_publisher.detour.lawn_width=3.0',
                '--set', 'trajectory_publisher.detour.turn_speed=0.1']


@pytest.mark.parametrize('content, message', [
    ('left_motor_controller:\n  ros__parameters:\n    eso_bandwith: 50.0\n',
     'unknown parameter eso_bandwith'),
    ('left_motor_controller:\n  ros__parameters:\n    eso_bandwidth: fast\n',
     "eso_bandwidth = 'fast': expected a number"),
    ('left_motor_controller:\n  ros__parameters:\n    eso_bandwidth: -5.0\n',
     'eso_bandwidth = -5.0: below the allowed range'),
    ('trajectory_publisher:\n  ros__parameters:\n    detour:\n      turn_radius: 0.1\n',
     'detour.turn_radius = 0.1 m is below half the track width'),
], ids=['unknown_key', 'wrong_type', 'out_of_range', 'cross_field'])
def test_a_bad_parameter_file_stops_the_launch_before_any_node_starts(tmp_path, content,
                                                                      message):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(content)
    _, _, proc = launch(tmp_path, '--params', str(bad), check=False, timeout=60)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert not our_processes()


def test_a_node_refusing_its_parameters_at_start_ends_the_launch_naming_it(tmp_path):
    # Valid for the core, refused by the node (joint_states carries no acceleration).
    _, _, proc = launch(tmp_path, '--scenario', 'circle', '--set',
                        'motors.acceleration_source=plant', check=False, timeout=120)
    assert proc.returncode == 2
    assert 'left_motor_controller' in proc.stderr or 'right_motor_controller' in proc.stderr
    assert 'acceleration_source = plant' in proc.stderr
    assert not our_processes()


def test_a_node_killed_mid_run_stops_the_graph_and_the_launcher_names_it(tmp_path):
    logs = tmp_path / 'logs'
    proc, _, _ = start_launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                              '--duration', '60', '--log-dir', str(logs), '--layout',
                              'processes')
    try:
        deadline = time.monotonic() + 60
        victim = None
        while victim is None and time.monotonic() < deadline:
            victim = next((p for p, c in our_processes().items()
                           if 'kinematic_controller' in c and str(logs) in c), None)
            time.sleep(0.2)
        assert victim is not None
        # Mid-run: the controller has read its parameters and said so in its log.
        log = logs / 'kinematic_controller.log'
        while time.monotonic() < deadline and not (
                log.exists() and 'kinematic controller:' in log.read_text()):
            time.sleep(0.05)
        assert 'kinematic controller:' in log.read_text()
        os.kill(victim, signal.SIGTERM)      # a crash that still lets DDS clean up
        code = proc.wait(60)
        stderr = proc.stderr.read()
    finally:
        stop(proc)
    assert code == 1
    assert 'node kinematic_controller exited' in stderr
    assert 'its last log lines' in stderr


def test_every_node_publishes_diagnostics_about_once_a_second(tmp_path):
    proc, _, _ = start_launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                              '--duration', '8')
    rclpy.init()
    node = rclpy.create_node('diagnostics_probe')
    seen: dict[str, list] = {}
    node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: [
        seen.setdefault(s.name, []).append((time.monotonic(), s)) for s in m.status], 10)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.05)
            if len(seen) >= 5 and all(len(v) >= 4 for v in seen.values()):
                break
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        stop(proc)
    names = {'/trajectory_publisher', '/kinematic_controller', '/left_motor_controller',
             '/right_motor_controller', '/sim_plant'}
    assert names <= set(seen)
    for name in names:
        times = [t for t, _ in seen[name]]
        assert 0.7 <= np.median(np.diff(times)) <= 1.5          # about 1 Hz
        keys = {kv.key for kv in seen[name][-1][1].values}
        assert {'loop_rate_hz', 'input_age_s'} <= keys or name == '/trajectory_publisher'
    motor = {kv.key for kv in seen['/left_motor_controller'][-1][1].values}
    assert {'saturation_fraction', 'disturbance_estimate_rad_s3', 'refused_total'} <= motor
    kin = {kv.key for kv in seen['/kinematic_controller'][-1][1].values}
    assert {'x_error_m', 'y_error_m', 'heading_error_rad'} <= kin


def test_with_10_percent_of_encoder_samples_dropped_the_detour_stays_in_band(tmp_path):
    summary, traces, _ = launch(tmp_path, '--scenario', 'detour', *SHORT_DETOUR,
                                '--set', 'sim_plant.faults.drop_fraction=0.1')
    # Band: after the robot has settled onto the path (t >= 6 s), x and y within 2 cm and
    # theta within 0.05 rad, junction included.
    t = traces['t_kin']
    late = t >= 6.0
    assert np.abs(traces['x_error'][late]).max() <= 0.02
    assert np.abs(traces['y_error'][late]).max() <= 0.02
    assert np.abs(traces['heading_error'][late]).max() <= 0.05
    for wheel in ('left', 'right'):
        v = traces[f'voltage_{wheel}']
        assert np.all(np.isfinite(v))
    # About a tenth of the 1 kHz samples went unanswered (held by the plant).
    expected = summary['duration_s'] * 1000
    assert 0.85 * expected <= len(traces['t']) <= 0.95 * expected


def test_nan_bursts_and_coarse_encoders_never_reach_a_motor(tmp_path):
    summary, traces, _ = launch(tmp_path, '--scenario', 'circle', '--duration', '10',
                                '--set', 'sim_plant.faults.nan_burst_period=0.5',
                                '--set', 'sim_plant.faults.nan_burst_length=0.004',
                                '--set', 'sim_plant.faults.encoder_counts=4096',
                                '--set', 'sim_plant.faults.speed_resolution=0.01')
    for wheel in ('left', 'right'):
        v = traces[f'voltage_{wheel}']
        assert np.all(np.isfinite(v))
    assert summary['settle_time_s']['x'] is not None
    assert np.abs(traces['x_error'][traces['t_kin'] > 5]).max() <= 0.02


def test_a_non_finite_voltage_never_reaches_the_simulated_motor(tmp_path):
    from sensor_msgs.msg import JointState
    from mower_msgs_py import convert, topics
    from mower_msgs_py.levels import Level
    from mower_msgs_py.nodes.qos import profile
    from mower_msgs_py.nodes.diagnostics import WARN
    from node_harness import Probe, params_file, start_node, stop_node, values
    # A plant with no controllers answers nothing: its keep-up verdict is not what is tested.
    proc, out = start_node('sim_plant', params_file(
        tmp_path, node_sets={'sim_plant': {'realtime_min_answered': 0.0}}))
    probe = Probe()
    try:
        out.wait_for('realtime pacing', 60)
        pub = probe.node.create_publisher(JointState, topics.voltage_topic('left'),
                                          profile(topics.voltage_topic('left')))
        probe.wait_matched(pub)
        # A broken controller's stream of NaN, sent until the plant's status counts a refusal:
        # a writer matched first may see its first samples skipped by a reader that matches it
        # later (measured on a loaded machine: 20 sent at once, none received). A starved
        # plant may report late.
        start = len(probe.diagnostics)

        def refused():
            pub.publish(convert.voltage_command(0, 'left', float('nan')))
            return any(s.name == '/sim_plant' and int(values(s).get('refused_voltages', '0')) >= 1
                       for s in probe.diagnostics[start:])
        probe.spin_until(refused, timeout=90)
        status = next(s for s in probe.diagnostics[start:] if s.name == '/sim_plant' and
                      int(values(s).get('refused_voltages', '0')) >= 1)
        assert 'refused' in status.message, status.message
        assert Level.of(status.level) == WARN
        assert values(status)['voltage_left_V'] == '0'
        assert int(values(status)['refused_voltages']) >= 1
    finally:
        probe.close()
        assert stop_node(proc) == 0, out.text
