"""Gains change at run time through the standard parameter services; bad changes are refused."""

import time

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock

from mower_sim.config.files import load_config
from mower_sim.offline.scenarios import run_scenario

from helpers import start_launch, stop


@pytest.fixture
def ros_node():
    rclpy.init()
    node = rclpy.create_node('test_runtime_parameters')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def spin_until(node, condition, timeout):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, 'timed out'
        rclpy.spin_once(node, timeout_sec=0.05)


def call(node, future, timeout=60.0):
    # A service of a node busy with a lockstep run answers between its 1 kHz callbacks; on
    # a machine three times slower that takes seconds, not milliseconds.
    spin_until(node, future.done, timeout)
    return future.result()


def test_gain_change_takes_effect_and_bad_changes_are_refused_with_a_reason(tmp_path, ros_node):
    proc, out_json, out_npz = start_launch(tmp_path, '--scenario', 'circle')
    try:
        clock = {'t': -1.0}
        ros_node.create_subscription(
            Clock, '/clock', lambda m: clock.update(t=m.clock.sec + m.clock.nanosec * 1e-9), 10)
        motor = AsyncParameterClient(ros_node, 'left_motor_controller')
        kin = AsyncParameterClient(ros_node, 'kinematic_controller')
        assert motor.wait_for_services(timeout_sec=60.0)
        assert kin.wait_for_services(timeout_sec=60.0)
        spin_until(ros_node, lambda: clock['t'] >= 3.0, 120.0)

        t_request = clock['t']
        result = call(ros_node, motor.set_parameters([Parameter('surface_gain', value=20.0)]))
        t_reply = clock['t']
        assert result.results[0].successful, result.results[0].reason

        # Out of the declared range: refused, with the reason, node running.
        bad = call(ros_node, motor.set_parameters([Parameter('eso_bandwidth', value=-5.0)]))
        assert not bad.results[0].successful
        assert 'eso_bandwidth' in bad.results[0].reason or 'range' in bad.results[0].reason
        # A cross-field check of the core: a law that is not one of the four.
        law = call(ros_node, motor.set_parameters([Parameter('control_law', value='LQR')]))
        assert not law.results[0].successful
        assert "control_law = 'LQR': must be one of" in law.results[0].reason
        # Geometry is read-only.
        ro = call(ros_node, kin.set_parameters([Parameter('track_width', value=0.4)]))
        assert not ro.results[0].successful
        assert 'read-only' in ro.results[0].reason or 'read only' in ro.results[0].reason
        # The refused values were not applied.
        got = call(ros_node, motor.get_parameters(['eso_bandwidth', 'surface_gain']))
        assert [v.double_value for v in got.values] == [60.0, 20.0]

        assert proc.wait(300) == 0, proc.stderr.read()
    finally:
        stop(proc)
    traces = dict(np.load(out_npz))
    ref = run_scenario('circle', 'realizable', load_config('circle', 'realizable')).tracking
    v_graph, v_ref = traces['voltage_left'], ref.motor_col('voltage_left')
    differs = np.flatnonzero(v_graph != v_ref)
    assert len(differs) > 0
    t_change = traces['t'][differs[0]]
    # Identical until the change arrived, different from then on.
    assert t_request - 0.011 <= t_change <= t_reply + 0.011
    after = traces['t'] >= t_change
    assert np.mean(v_graph[after] != v_ref[after]) > 0.9
