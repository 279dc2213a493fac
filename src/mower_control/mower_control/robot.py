"""The robot's geometry and loop rates: declared once, used by every component that needs them.

Every node that needs one declares it under the same name, and the parameter files' shared
``/**`` block sets it once for all of them (a node that does not use a shared parameter ignores
it). Each dataclass that needs one takes its field from the functions here, so the unit, range
and description are written once.
"""

from __future__ import annotations

from typing import Any

from mower_control.parameters import spec

# The parameters of the shared ``/**`` block; any other parameter a node does not declare is
# an error (a typo).
SHARED_PARAMETERS = ('use_sim_time', 'wheel_radius', 'track_width', 'motor_rate',
                     'kinematic_rate')


def wheel_radius() -> Any:
    return spec(0.1, unit='m', low=1e-3, high=10.0, read_only=True,
                description='Drive-wheel radius R, eq. (7).')


def track_width() -> Any:
    return spec(0.3, unit='m', low=1e-3, high=10.0, read_only=True,
                description='Distance 2L between the drive wheels, eq. (7).')


def motor_rate() -> Any:
    return spec(1000.0, unit='Hz', low=1.0, high=1e5, read_only=True,
                description='Rate of the motor loop: plant steps, encoder samples '
                            '(joint_states) and voltages.')


def kinematic_rate() -> Any:
    return spec(100.0, unit='Hz', low=0.1, high=1e5, read_only=True,
                description='Rate of the positioning (odometry), the reference and the wheel '
                            'setpoints; must divide motor_rate.')
