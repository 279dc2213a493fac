"""A recorded lockstep run read back with rosbags equals what was published, and
``mower-report`` on the bag gives the launcher's own metrics."""

import json
import re
import sys
import subprocess

import numpy as np
import yaml

from mower_msgs_py import topics
from mower_sim.records import traces as trace_module
from mower_sim.records.bag import read_bag

from helpers import launch


def test_a_recorded_run_holds_every_message_and_reports_the_launchers_metrics(tmp_path):
    bag = tmp_path / 'bag'
    logs = tmp_path / 'logs'
    summary, traces, proc = launch(tmp_path, '--scenario', 'circle', '--duration', '3',
                                   '--record', str(bag), '--log-dir', str(logs),
                                   '--layout', 'processes')
    # The Jazzy layout: metadata.yaml (version 9, MCAP) and one .mcap file.
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['ros_distro'] == 'jazzy'
    assert len(list(bag.glob('*.mcap'))) == 1
    names = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert {'/joint_states', '/odom', '/left_wheel/voltage', '/right_wheel/controller_state',
            '/tracking_error', '/wheel_speed_setpoints', '/cmd_vel', '/reference',
            '/mow_path', '/clock', '/diagnostics', '/mower_run'} <= set(names)
    assert 'offered_qos_profiles' in names['/joint_states']['topic_metadata']

    # Counts: what the plant says it published, and one state per motor step.
    plant_log = (logs / 'sim_plant.log').read_text()
    samples, poses, resent = map(int, re.search(
        r'published (\d+) encoder samples and (\d+) poses in \d+ steps \((\d+) re-sent',
        plant_log).groups())
    assert names['/joint_states']['message_count'] == samples
    assert names['/odom']['message_count'] == poses
    assert samples - resent == 3000 and poses - resent <= 300 <= poses
    # Every step is answered once; a re-sent step adds at most one answer more: none when
    # the first copy went out before the controller had matched (lost, as the re-send is for).
    for wheel in ('left', 'right'):
        for topic in (f'/{wheel}_wheel/controller_state', f'/{wheel}_wheel/voltage'):
            assert 3000 <= names[topic]['message_count'] <= 3000 + resent, (topic, resent)
    assert 300 <= names['/tracking_error']['message_count'] <= 300 + resent

    # Contents: the bag's traces are the launcher's, value for value.
    recorded, info, _ = read_bag(bag)
    arrays = recorded.arrays()
    for key in ('voltage_left', 'command_voltage_right', 'speed_left', 'x_error',
                'heading_error', 't', 't_kin'):
        np.testing.assert_array_equal(arrays[key], traces[key])
    assert info['scenario'] == 'circle' and info['duration'] == 3.0

    # Every node's /diagnostics is stamped in its own time: simulated time here, the plant's
    # (it is the clock) included.
    from rosbags.rosbag2 import Reader
    from mower_sim.records.bag import TYPESTORE
    stamps = {}
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic == '/diagnostics':
                msg = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
                name = msg.status[0].name.rsplit('/', 1)[-1]
                stamps.setdefault(name, []).append(msg.header.stamp.sec)
    assert {'sim_plant', 'left_motor_controller', 'kinematic_controller'} <= set(stamps)
    assert all(0 <= s <= 4 for values in stamps.values() for s in values), stamps

    # mower-report gives the launcher's own metrics.
    out = tmp_path / 'report.json'
    rep = subprocess.run([sys.executable, '-m', 'mower_sim.reports.report_bag', str(bag), '--json',
                          str(out), '--plot', str(tmp_path / 'report.png')],
                         capture_output=True, text=True)
    assert rep.returncode == 0, rep.stderr
    reported = json.loads(out.read_text())
    reported.pop('bag')
    summary.pop('graph')
    assert reported == summary
    assert (tmp_path / 'report.png').stat().st_size > 10_000


def test_the_trace_channels_match_the_topic_contract():
    assert trace_module.MOTOR_CHANNELS == topics.MOTOR_CHANNELS
    assert trace_module.TRACKING_CHANNELS == topics.TRACKING_CHANNELS


def test_a_composed_recorded_run_on_one_core_completes_and_its_bag_reports_the_run(tmp_path):
    # Everything on one core: the recorder is slower than the graph, which must neither stop
    # the graph (a keep-all writer used to fail its publish) nor cost the bag a sample.
    bag, out = tmp_path / 'bag', tmp_path / 'run.json'
    run = subprocess.run(['taskset', '-c', '0', sys.executable, '-m', 'mower_sim.graph.launcher',
                          '--no-progress', '--json', str(out), '--scenario', 'circle',
                          '--compose', '--record', str(bag)],
                         capture_output=True, text=True, timeout=1200)
    assert run.returncode == 0, run.stderr
    summary = json.loads(out.read_text())
    assert summary['graph']['complete'] and summary['graph']['motor_samples'] == 20000
    rep = subprocess.run([sys.executable, '-m', 'mower_sim.reports.report_bag', str(bag), '--json',
                          str(tmp_path / 'report.json')], capture_output=True, text=True)
    assert rep.returncode == 0, rep.stderr
    reported = json.loads((tmp_path / 'report.json').read_text())
    assert reported.pop('bag')['motor_samples'] == 20000
    summary.pop('graph')
    assert reported == summary


def test_a_bag_of_a_run_with_sensing_reports_the_errors_against_the_truth(tmp_path):
    # The plant publishes GNSS, gyro and its true pose; the bag holds them, and mower-report
    # scores the run against ground_truth/odom as the launcher did.
    bag = tmp_path / 'bag'
    summary, _, _ = launch(tmp_path, '--scenario', 'circle', '--duration', '6', '--record',
                           str(bag), '--params', 'config/sensing/rtk.yaml')
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    assert 58 <= counts['/gnss/fix'] <= 61          # 10 Hz, each 80 ms late
    assert counts['/imu/data'] >= 600 and counts['/odom'] >= 600     # every tick (re-sends)
    assert counts['/ground_truth/odom'] >= 590
    rep = subprocess.run([sys.executable, '-m', 'mower_sim.reports.report_bag', str(bag), '--json',
                          str(tmp_path / 'report.json')], capture_output=True, text=True)
    assert rep.returncode == 0, rep.stderr
    reported = json.loads((tmp_path / 'report.json').read_text())
    assert reported['true_max_position_error_m'] is not None
    for key in ('true_max_position_error_m', 'true_max_heading_error_rad',
                'estimator_max_position_error_m', 'estimator_rms_position_error_m'):
        assert reported[key] == summary[key]
