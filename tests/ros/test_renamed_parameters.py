"""A renamed parameter's old name keeps working for one release, with a warning, in a node's
parameter file as in the offline tools (``RENAMED`` in mower_control/paths/path_params.py:
the lawn's and the plan's ``max_wheel_speed``, a ground speed in m/s, is ``max_ground_speed``;
the detour's ``lane_heading`` is ``stripe_angle`` and the lawn's ``headland_passes`` is
``headland_rings``)."""

import warnings

import pytest
import rclpy
import yaml
from rclpy.parameter_client import AsyncParameterClient

from mower_control.errors import ParameterError
from mower_control.parameters import RenamedParameter, from_mapping
from mower_control.paths.trajectory import TrajectoryParams

from node_harness import start_node, stop_node

NAME = 'trajectory_publisher'
LAWN = {'path': 'lawn', 'lawn': {'boundary': '0 0, 6 0, 6 4, 0 4', 'start_x': 0.5, 'start_y': 0.5}}


def node_file(tmp_path, **lawn):
    doc = {NAME: {'ros__parameters': dict(LAWN, lawn=dict(LAWN['lawn'], **lawn))}}
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def test_the_old_name_is_read_as_the_new_one_with_a_warning_offline():
    with pytest.warns(RenamedParameter, match='lawn.max_wheel_speed is renamed '
                                              'lawn.max_ground_speed'):
        params = from_mapping(TrajectoryParams, {'plan.max_wheel_speed': 0.3,
                                                 'lawn': {'max_wheel_speed': 0.5}})
    assert (params.lawn.max_ground_speed, params.plan.max_ground_speed) == (0.5, 0.3)
    with warnings.catch_warnings():
        warnings.simplefilter('error')       # the new name: no warning
        assert from_mapping(TrajectoryParams, {'lawn.max_ground_speed': 0.5}) == \
            from_mapping(TrajectoryParams, {'lawn.max_ground_speed': 0.5})
    with pytest.raises(ParameterError, match='are one parameter'):
        from_mapping(TrajectoryParams, {'lawn.max_wheel_speed': 0.5,
                                        'lawn.max_ground_speed': 0.5})


@pytest.mark.parametrize('old, new, value', [('detour.lane_heading', 'detour.stripe_angle', 0.5),
                                             ('lawn.headland_passes', 'lawn.headland_rings', 2)])
def test_every_renamed_field_reads_its_old_name_with_a_warning(old, new, value):
    with pytest.warns(RenamedParameter, match=f'{old} is renamed {new}'):
        params = from_mapping(TrajectoryParams, {old: value})
    group, field = new.split('.')
    assert getattr(getattr(params, group), field) == value
    with pytest.raises(ParameterError, match='are one parameter'):
        from_mapping(TrajectoryParams, {old: value, new: value})


def test_a_node_reads_the_old_name_from_its_parameter_file_and_says_so(tmp_path):
    proc, out = start_node(NAME, node_file(tmp_path, max_wheel_speed=0.5))
    rclpy.init()
    node = rclpy.create_node('test_renamed_parameters')
    try:
        out.wait_for('lawn.max_wheel_speed is renamed lawn.max_ground_speed', 60)
        client = AsyncParameterClient(node, NAME)
        assert client.wait_for_services(timeout_sec=60.0)
        future = client.get_parameters(['lawn.max_ground_speed'])
        rclpy.spin_until_future_complete(node, future, timeout_sec=60.0)
        assert future.result().values[0].double_value == 0.5
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        assert stop_node(proc) == 0, out.text


def test_a_node_given_both_names_refuses_to_start_naming_them(tmp_path):
    proc, out = start_node(NAME, node_file(tmp_path, max_wheel_speed=0.5, max_ground_speed=0.6))
    assert proc.wait(60) == 2, out.text
    out.wait_for('lawn.max_wheel_speed and lawn.max_ground_speed are one parameter', 10)
