"""Parameter files read as rcl reads them (mower_sim/config/param_yaml.py), without ROS.

The expected values follow rcl_yaml_param_parser's rules (bool words, then C strtol, then C
strtod, else a string); tests/ros/test_param_yaml_rcl.py checks the same table against a real
node given the same file.
"""

import math

import pytest
from param_table import SCALARS, same

from mower_control.errors import ParameterError
from mower_sim.config import param_yaml


@pytest.mark.parametrize('text', sorted(SCALARS))
def test_an_unquoted_scalar_resolves_as_rcl_resolves_it(text):
    assert same(param_yaml.load(f'k: {text}', 'test')['k'], SCALARS[text])


def test_nan_is_a_double_and_a_quoted_scalar_is_always_a_string():
    assert math.isnan(param_yaml.load('k: .nan', 'test')['k'])
    assert param_yaml.load("k: '1e3'", 'test')['k'] == '1e3'
    assert param_yaml.load('k: "true"', 'test')['k'] == 'true'


def test_a_yaml_syntax_error_names_file_line_and_column():
    with pytest.raises(ParameterError) as err:
        param_yaml.load('a:\n  b: 1\n c: [2\n', 'lawn.yaml')
    assert str(err.value).startswith('lawn.yaml:3:')
    assert '\n' not in str(err.value)


def test_a_missing_file_and_a_folder_are_refused_by_name(tmp_path):
    with pytest.raises(ParameterError, match='no such parameter file'):
        param_yaml.read_text(tmp_path / 'nope.yaml')
    with pytest.raises(ParameterError, match='is a folder'):
        param_yaml.read_text(tmp_path)


def test_an_empty_value_is_refused_as_rcl_does():
    with pytest.raises(ParameterError, match='test:1:3: YAML: no value'):
        param_yaml.load('k:\n', 'test')
