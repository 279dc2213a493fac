"""Safety limits only tighten at run time; integers are doubles in every entry point.

Every field declared ``limit=True`` (the voltage clamp, the timeouts, the tracking, speed and
plausibility bounds, the fix gate) of every node that has one is changed live over the
standard SetParameters service: loosened and switched off (refused, naming the rule, the value
kept), then tightened (accepted, read back). The nodes run as real processes, alone.
"""

import math

import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from mower_control.supervision.node_settings import controller_groups
from mower_control.parameters import flatten_fields

from helpers import CONFIG
from node_harness import params_file, start_node, stop_node

SENSING = CONFIG / 'sensing' / 'rtk.yaml'       # the graph with the pose estimator

NODES = {'left_motor_controller': 'motor_controller',
         'kinematic_controller': 'kinematic_controller',
         'pose_estimator': 'pose_estimator'}


def limits(executable):
    return [f for cls in controller_groups()[executable].values()
            for f in flatten_fields(cls) if f.limit]


def test_every_node_with_a_safety_limit_declares_some():
    assert all(limits(e) for e in NODES.values())
    assert {'voltage_limit', 'max_tracking_error', 'setpoint_timeout', 'max_pose_std'} <= {
        f.name for e in NODES.values() for f in limits(e)}


@pytest.mark.parametrize('name', sorted(NODES))
def test_a_limit_is_refused_looser_or_off_and_taken_tighter(tmp_path, name):
    proc, out = start_node(name, params_file(tmp_path, files=[str(SENSING)]))
    rclpy.init()
    node = rclpy.create_node('limit_probe')
    try:
        client = AsyncParameterClient(node, name)
        assert client.wait_for_services(timeout_sec=60.0), out.text

        def call(future):
            rclpy.spin_until_future_complete(node, future, timeout_sec=30)
            assert future.done()
            return future.result()

        def get(field):
            return call(client.get_parameters([field])).values[0].double_value

        def set_(field, value):
            return call(client.set_parameters([Parameter(field, value=value)])).results[0]

        for f in limits(NODES[name]):
            old = get(f.name)
            looser = [v for v in (old * 2.0, 0.0) if v != old and
                      (f.high is None or v <= f.high) and (f.low is None or v >= f.low)]
            if old == 0.0:
                looser = []                  # off already: nothing is looser
            for value in looser:
                result = set_(f.name, value)
                assert not result.successful, f'{f.name}: {old} -> {value} accepted'
                assert 'is a safety limit: it may only be tightened' in result.reason
                assert get(f.name) == old
            tighter = old / 2.0 if old > 0.0 else (f.high or 1.0) / 2.0
            if f.low is not None:
                tighter = max(tighter, f.low)
            result = set_(f.name, tighter)
            assert result.successful, f'{f.name}: {old} -> {tighter}: {result.reason}'
            assert math.isclose(get(f.name), tighter)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        assert stop_node(proc) == 0, out.text


def test_an_integer_for_a_double_is_that_double_in_every_entry_point(tmp_path):
    import json
    import yaml
    from rcl_interfaces.msg import ParameterType

    from helpers import launch
    from node_harness import run
    # mower-sim --set (and --params, read by the same code): 40 runs as 40.0 does.
    outputs = []
    for value in ('40', '40.0'):
        out = tmp_path / f'{value}.json'
        done = run(['-m', 'mower_sim.cli', 'run', 'motor_step', '--set',
                    f'motors.eso_bandwidth={value}', '--json', str(out)], timeout=300)
        assert done.returncode == 0, done.stderr
        outputs.append(json.loads(out.read_text()))
    assert outputs[0] == outputs[1]
    # mower-launch --params: the graph runs with it.
    ints = tmp_path / 'ints.yaml'
    ints.write_text(yaml.safe_dump({'left_motor_controller': {'ros__parameters': {
        'eso_bandwidth': 40}}}))
    launch(tmp_path, '--scenario', 'circle', '--duration', '1', '--params', str(ints))
    # A node's own parameter file, then SetParameters: a double, 40.0, then 50.0.
    params = params_file(tmp_path, node_sets={'left_motor_controller': {'eso_bandwidth': 40}})
    proc, out = start_node('left_motor_controller', params)
    rclpy.init()
    node = rclpy.create_node('integer_probe')
    try:
        client = AsyncParameterClient(node, 'left_motor_controller')
        assert client.wait_for_services(timeout_sec=60.0), out.text

        def call(future):
            rclpy.spin_until_future_complete(node, future, timeout_sec=30)
            return future.result()
        got = call(client.get_parameters(['eso_bandwidth'])).values[0]
        assert (got.type, got.double_value) == (ParameterType.PARAMETER_DOUBLE, 40.0)
        assert call(client.set_parameters([Parameter('eso_bandwidth', value=50)])).results[
            0].successful
        got = call(client.get_parameters(['eso_bandwidth'])).values[0]
        assert (got.type, got.double_value) == (ParameterType.PARAMETER_DOUBLE, 50.0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        assert stop_node(proc) == 0, out.text
