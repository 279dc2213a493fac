"""Parameter dataclasses and ROS 2 parameter files: every bad input is refused by name."""

import pytest

from mower_control.errors import ParameterError
from mower_control.parameters import flatten_fields, from_mapping
from mower_control.laws.speed_controller import SpeedControllerParams
from mower_sim.config.files import NODES, load_config, read_parameter_file


@pytest.mark.parametrize('mapping, message', [
    ({'eso_bandwidth': -1.0}, r'eso_bandwidth = -1.0: below the allowed range'),
    ({'eso_bandwidth': 'abc'}, r"eso_bandwidth = 'abc': expected a number"),
    ({'eso_bandwidth': True}, r'eso_bandwidth = True: expected a number'),
    ({'bogus': 1}, r'unknown parameter bogus'),
    ({'model.bogus': 2}, r'unknown parameter model.bogus'),
    ({'control_law': 'XYZ'}, r"control_law = 'XYZ': must be one of PID, EERL, FPRRL, IFPRRL"),
])
def test_bad_speed_controller_parameters_are_refused_naming_the_field(mapping, message):
    with pytest.raises(ParameterError, match=message):
        from_mapping(SpeedControllerParams, mapping)


def test_nested_and_dotted_keys_give_the_same_parameters():
    nested = from_mapping(SpeedControllerParams, {'model': {'damping': 1.5}})
    dotted = from_mapping(SpeedControllerParams, {'model.damping': 1.5})
    assert nested == dotted and nested.model.damping == 1.5


def test_every_field_of_every_node_has_a_unit_a_description_and_a_default():
    for cls in NODES.values():
        for f in flatten_fields(cls):
            assert f.unit and f.description, f.name
            if isinstance(f.default, float):
                assert f.low is not None and f.high is not None, f.name


def test_geometry_is_read_only():
    ro = {f.name for cls in NODES.values() for f in flatten_fields(cls) if f.read_only}
    assert {'wheel_radius', 'track_width'} <= ro


@pytest.mark.parametrize('sets, message', [
    (['left_motor_controller.bogus=1'], r'left_motor_controller: unknown parameter bogus'),
    (['nonode.x=1'], r"--set nonode.x=1: no node declares 'nonode.x'"),
    (['eso_bandwith=40'], r"no node declares 'eso_bandwith' \(did you mean 'eso_bandwidth'\?\)"),
    (['left_motor_controller.eso_bandwith=40'],
     r"unknown parameter eso_bandwith \(did you mean 'eso_bandwidth'\?\)"),
    (['kinematic_controller.heading_gain=-1'], r'heading_gain = -1.0: below'),
    (['trajectory_publisher.detour.turn_radius=0.1'], r'turn_radius = 0.1 m is below half'),
    (['sim_plant.kinematic_rate=300'], r'kinematic_rate = 300.0 Hz must divide'),
])
def test_bad_overrides_are_refused_naming_node_and_parameter(sets, message):
    with pytest.raises(ParameterError, match=message):
        load_config('detour', sets=sets)


def test_a_parameter_file_with_yaml_aliases_is_refused_like_rcl_does(tmp_path):
    f = tmp_path / 'alias.yaml'
    f.write_text('left_motor_controller:\n  ros__parameters: &p\n    eso_bandwidth: 50.0\n'
                 'right_motor_controller:\n  ros__parameters: *p\n')
    with pytest.raises(ParameterError, match='aliases'):
        read_parameter_file(f)


def test_a_parameter_file_for_an_unknown_node_is_refused(tmp_path):
    f = tmp_path / 'unknown.yaml'
    f.write_text('lawn_robot:\n  ros__parameters:\n    gain: 1.0\n')
    with pytest.raises(ParameterError, match="unknown node 'lawn_robot'"):
        read_parameter_file(f)


def test_later_files_and_sets_win(tmp_path):
    f = tmp_path / 'extra.yaml'
    f.write_text('left_motor_controller:\n  ros__parameters:\n    eso_bandwidth: 50.0\n')
    cfg = load_config('circle', 'realizable', [str(f)])
    assert cfg.build('left_motor_controller').eso_bandwidth == 50.0
    assert cfg.build('right_motor_controller').eso_bandwidth == 60.0
    cfg = load_config('circle', 'realizable', [str(f)], ['motors.eso_bandwidth=40'])
    assert cfg.build('left_motor_controller').eso_bandwidth == 40.0
    assert cfg.build('right_motor_controller').eso_bandwidth == 40.0


def test_shared_block_reaches_every_node_that_declares_the_key():
    cfg = load_config('circle', 'realizable', sets=['track_width=0.4'])
    assert cfg.build('kinematic_controller').track_width == 0.4
    assert cfg.build('sim_plant').track_width == 0.4


def test_a_node_less_set_reaches_every_node_that_declares_it_and_a_later_value_wins(tmp_path):
    # The profile sets eso_bandwidth in each motor controller's own block; a later shared
    # value still wins over those, on both nodes (README, "Configuration").
    config = load_config('circle', sets=['eso_bandwidth=40'])
    assert config.build('left_motor_controller').eso_bandwidth == 40.0
    assert config.build('right_motor_controller').eso_bandwidth == 40.0
    later = tmp_path / 'later.yaml'
    later.write_text('/**:\n  ros__parameters:\n    eso_bandwidth: 50.0\n'
                     'right_motor_controller:\n  ros__parameters:\n    eso_bandwidth: 70.0\n')
    config = load_config('circle', params_files=[str(later)])
    assert config.build('left_motor_controller').eso_bandwidth == 50.0    # later /** wins
    assert config.build('right_motor_controller').eso_bandwidth == 70.0   # same file: own wins
    config = load_config('circle', params_files=[str(later)],
                         sets=['right_motor_controller.eso_bandwidth=30'])
    assert config.build('right_motor_controller').eso_bandwidth == 30.0


def test_parameter_values_are_read_as_rcl_reads_them():
    config = load_config('circle', sets=['motors.eso_bandwidth=4e1', 'sim_plant.initial_x=.5'])
    assert config.build('left_motor_controller').eso_bandwidth == 40.0
    assert config.build('sim_plant').initial_x == 0.5
