"""No silent stall: a graph that cannot run says why, by name, within its timeout.

The two stalls a user met: every node started by hand with ``use_sim_time:=false`` beside the
simulated plant (its poses stamped by ``/clock``, the references by the system clock), and a
robot's graph with no driver publishing ``joint_states``.
"""

import time

from mower_control.supervision.blocks import STALL_S
from mower_msgs_py.levels import Level
from mower_msgs_py.nodes.diagnostics import ERROR, OK, WARN

from helpers import start_launch, stop
from node_harness import Probe, params_file, start_node, stop_node

NODES = ('sim_plant', 'trajectory_publisher', 'kinematic_controller', 'left_motor_controller',
         'right_motor_controller')


def test_nodes_on_the_system_clock_beside_the_simulated_plant_report_a_clock_mismatch(
        tmp_path):
    params = params_file(tmp_path, node_sets={'sim_plant': {'start_timeout': 1.0}})
    started = [start_node(name, params) for name in NODES]    # all use_sim_time:=false
    probe = Probe('stall_probe')
    try:
        for name, (_, out) in zip(NODES, started):
            out.wait_for('[INFO]', 60)
        began = time.monotonic()
        # (Before the first reference and pose meet, it may say it waits for one: WARN.)
        status = probe.wait_status(
            '/kinematic_controller', lambda s: s.message.startswith('clock mismatch'), 30.0)
        waited = time.monotonic() - began
        assert Level.of(status.level) == ERROR
        assert status.message.startswith('clock mismatch: poses stamped t = ')
        assert 'use_sim_time' in status.message
        assert waited < STALL_S + 10.0
    finally:
        probe.close()
        codes = [stop_node(proc) for proc, _ in started]
    kinematic_log = started[2][1].text
    assert kinematic_log.count('clock mismatch') == 1   # logged once, not only in /diagnostics
    assert codes == [0] * len(NODES), [out.text for _, out in started]


def test_a_robot_graph_with_no_driver_names_the_missing_encoder_samples(tmp_path):
    proc, _, _ = start_launch(tmp_path, '--no-plant', '--pacing', 'realtime', '--layout',
                              'wheels', '--duration', '30')
    probe = Probe('stall_probe')
    try:
        for wheel in ('left', 'right'):
            status = probe.wait_status(
                f'/{wheel}_motor_controller',
                lambda s: 'waiting for encoder samples on joint_states' in s.message, 60.0)
            assert Level.of(status.level) == WARN
        # Not one status said OK, from the first (no loop rate of 0 at OK).
        for wheel in ('left', 'right'):
            seen = [s for s in probe.diagnostics if s.name == f'/{wheel}_motor_controller']
            assert seen and all(Level.of(s.level) != OK for s in seen), [s.message for s in seen]
    finally:
        probe.close()
        stop(proc)
