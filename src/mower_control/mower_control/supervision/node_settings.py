"""Settings of the controller nodes that are not control-law parameters (no rclpy here).

Each node declares these beside its component's parameters (``SpeedControllerParams``,
``KinematicParams``, ``TrajectoryParams``), from the same kind of validated dataclass.
"""

from __future__ import annotations

from dataclasses import dataclass

from mower_control import robot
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
    motor_rate: float = robot.motor_rate()
    kinematic_rate: float = robot.kinematic_rate()
    setpoint_timeout: float = spec(0.25, limit=True, unit='s', low=0.0, high=60.0,
                                   description='A setpoint older than this (by the stamps) '
                                               'gives 0 V; 0 disables. 0.25 s: two and a '
                                               'half periods of 10 Hz positioning.')
    feedback_timeout: float = spec(0.05, limit=True, unit='s', low=0.0, high=60.0,
                                   description='No encoder sample for this long (wall clock) '
                                               'publishes 0 V; the observer restarts when '
                                               'samples resume. 0 disables.')
    max_plausible_speed: float = spec(50.0, limit=True, unit='rad/s', low=0.0, high=1e4,
                                      description='Fastest physically possible wheel speed: a '
                                                  'sample beyond it is refused; 0 = none.')
    max_gap_periods: float = spec(20.0, limit=True, unit='-', low=0.0, high=1e6,
                                  description='A gap between encoder samples of more than this '
                                              'many motor periods is refused and the law '
                                              'restarts; 0 = no bound.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class KinematicNodeSettings:
    """Node-level settings of the kinematic controller."""

    synchronous: bool = spec(False, unit='-', read_only=True, description=_SYNC)
    sync_timeout: float = spec(2.0, unit='s', low=0.0, high=60.0,
                               description='Synchronous mode: longest wall time to wait for '
                                           'the reference matching an odometry stamp.')
    odom_timeout: float = spec(0.5, limit=True, unit='s', low=0.0, high=60.0,
                               description='No pose for this long (wall clock) publishes zero '
                                           'wheel setpoints; 0 disables.')
    reference_timeout: float = spec(0.1, limit=True, unit='s', low=0.0, high=60.0,
                                    description='A reference older than the pose by more than '
                                                'this (stamps) gives zero setpoints; 0 '
                                                'disables.')
    max_tracking_error: float = spec(2.0, limit=True, unit='m', low=0.0, high=1e4,
                                     description='A position error beyond this aborts the '
                                                 'mission: zero setpoints, latched; 0 '
                                                 'disables.')
    max_position: float = spec(1e4, limit=True, unit='m', low=0.0, high=1e9,
                               description='A pose farther than this from the origin is '
                                           'refused as impossible; 0 = no bound.')
    max_pose_std: float = spec(0.25, limit=True, unit='m', low=0.0, high=1e4,
                               description='A pose whose position standard deviation (its '
                                           'covariance, worst direction) exceeds this gives '
                                           'zero setpoints until a pose is back under it: '
                                           'the estimator dead-reckoned too long; 0 '
                                           'disables.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class EstimatorNodeSettings:
    """Node-level settings of the pose estimator."""

    synchronous: bool = spec(False, unit='-', read_only=True, description=_SYNC)
    sync_timeout: float = spec(2.0, unit='s', low=0.0, high=60.0,
                               description='Synchronous mode: longest wall time to wait for '
                                           'the gyro sample and the fixes due at a tick.')
    sync_fix_rate: float = spec(10.0, unit='Hz', low=0.0, high=1000.0, read_only=True,
                                description='Synchronous mode: the simulated receiver\'s rate '
                                            '(a fix, or a NO_FIX message, every period); 0 = '
                                            'no GNSS to wait for.')
    sync_fix_latency: float = spec(0.08, unit='s', low=0.0, high=10.0, read_only=True,
                                   description='Synchronous mode: the simulated receiver\'s '
                                               'latency: a tick waits for every fix measured '
                                               'this long before it.')
    expect_imu: bool = spec(True, unit='-', read_only=True,
                            description='An IMU publishes imu/data: synchronous ticks wait for '
                                        'its sample, and its silence is reported.')
    motor_rate: float = robot.motor_rate()
    sensor_timeout: float = spec(0.5, limit=True, unit='s', low=0.0, high=60.0,
                                 description='No encoder sample for this long (wall clock): '
                                             'no odom is published (the kinematic controller '
                                             'then stops); 0 disables.')
    max_plausible_speed: float = spec(50.0, limit=True, unit='rad/s', low=0.0, high=1e4,
                                      description='A wheel speed beyond this is refused as '
                                                  'impossible; 0 = none.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class TrajectoryNodeSettings:
    """Node-level settings of the trajectory publisher."""

    kinematic_rate: float = robot.kinematic_rate()
    path_sample_spacing: float = spec(0.05, unit='m', low=1e-3, high=10.0,
                                      description='Spacing of the poses of mow_path.')
    resume_window: float = spec(10.0, unit='s', low=0.0, high=600.0,
                                description='After an e-stop reset the mission resumes at the '
                                            'point of the path nearest the robot within this '
                                            'much mission time after where it stopped (the '
                                            'robot coasts on after its motors go to 0 V).')

    def __post_init__(self) -> None:
        check_fields(self)


# The control path's managed (lifecycle) nodes, in the order a manager brings them up: the
# estimator feeds the kinematic controller, which feeds the motor controllers
# (mower_control/nodes/lifecycle_manager.py).
MANAGED_NODES = ('pose_estimator', 'kinematic_controller', 'left_motor_controller',
                 'right_motor_controller')


def controller_groups() -> dict[str, dict[str, type]]:
    """Executable -> the parameter groups its node declares: the component's parameters
    (``'law'`` or ``'path'``) and the node settings (``'node'``).

    The one table of what each controller node declares: the nodes build their parameters from
    it, and ``mower_sim.config.files`` (which adds the simulated plant) reads the parameter files
    by it. A function, so that this module needs the components only when asked.
    """
    from mower_control.estimation import EstimatorParams
    from mower_control.laws.kinematic_controller import KinematicParams
    from mower_control.paths.trajectory import TrajectoryParams
    from mower_control.laws.speed_controller import SpeedControllerParams
    return {'trajectory_publisher': {'path': TrajectoryParams, 'node': TrajectoryNodeSettings},
            'kinematic_controller': {'law': KinematicParams, 'node': KinematicNodeSettings},
            'motor_controller': {'law': SpeedControllerParams, 'node': MotorNodeSettings},
            'pose_estimator': {'filter': EstimatorParams, 'node': EstimatorNodeSettings}}
