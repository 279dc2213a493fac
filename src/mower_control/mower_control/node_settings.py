"""Settings of the controller nodes that are not control-law parameters (no rclpy here).

Each node declares these beside its component's parameters (``SpeedControllerParams``,
``KinematicParams``, ``TrajectoryParams``), from the same kind of validated dataclass.
"""

from __future__ import annotations

from dataclasses import dataclass

from mower_control.parameters import check_fields, spec

_SYNC = ('True when the inputs come from a lockstep simulation whose stamps line up: compute '
         'only once the input with the matching stamp has arrived, so the run is deterministic. '
         'False (hardware, realtime): use the newest input.')


@dataclass(frozen=True)
class MotorNodeSettings:
    """Node-level settings of a motor controller (``left_motor_controller``, ...)."""

    wheel: str = spec('', unit='-', choices=('', 'left', 'right'), read_only=True,
                      description='Wheel driven by this controller; empty = from the node name '
                                  '(left_... / right_...).')
    synchronous: bool = spec(False, unit='-', read_only=True, description=_SYNC)
    sync_timeout: float = spec(2.0, unit='s', low=0.0, high=60.0,
                               description='Synchronous mode: longest wall time to wait for '
                                           'the matching setpoint before using the newest.')
    motor_rate: float = spec(1000.0, unit='Hz', low=0.1, high=1e5, read_only=True,
                             description='Encoder (joint_states) rate.')
    kinematic_rate: float = spec(100.0, unit='Hz', low=0.1, high=1e5, read_only=True,
                                 description='Rate of the wheel setpoints (odometry rate).')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class KinematicNodeSettings:
    """Node-level settings of the kinematic controller."""

    synchronous: bool = spec(False, unit='-', read_only=True, description=_SYNC)
    sync_timeout: float = spec(2.0, unit='s', low=0.0, high=60.0,
                               description='Synchronous mode: longest wall time to wait for '
                                           'the reference matching an odometry stamp.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class TrajectoryNodeSettings:
    """Node-level settings of the trajectory publisher."""

    kinematic_rate: float = spec(100.0, unit='Hz', low=0.1, high=1e5, read_only=True,
                                 description='Rate of the reference (the odometry rate).')
    path_sample_spacing: float = spec(0.05, unit='m', low=1e-3, high=10.0,
                                      description='Spacing of the poses of mow_path.')

    def __post_init__(self) -> None:
        check_fields(self)
