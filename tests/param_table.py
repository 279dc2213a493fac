"""Scalars of a parameter file and what rcl makes of them: the table that
tests/sim/test_param_yaml.py and tests/ros/test_param_yaml_rcl.py share."""

import math

# Unquoted scalar -> what rcl makes of it (YAML 1.1, PyYAML's default, differs on most).
SCALARS = {
    '1e3': 1000.0, '4e1': 40.0, '.5': 0.5, '-0.0': -0.0, '+2.5': 2.5, '1.': 1.0,
    '1_000': '1_000', '017': 15, '08': 8.0, '0x1A': 26, '-12': -12, '+7': 7, '0': 0,
    '99999999999999999999': 1e20, '1e999': '1e999', 'inf': math.inf, '-Infinity': -math.inf,
    '.inf': math.inf, '-.INF': -math.inf, '0x1p3': 8.0,
    'y': True, 'Yes': True, 'ON': True, 'true': True, 'n': False, 'off': False, 'False': False,
    'null': 'null', '~': '~', 'abc': 'abc', '1:2': '1:2', '2026-12-16': '2026-12-16',
}


def same(a, b):
    """Equal in type and value; for doubles also in sign (-0.0) and NaN-ness."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or \
            (a == b and math.copysign(1, a) == math.copysign(1, b))
    return type(a) is type(b) and a == b
