"""Topic names, QoS profiles, frame ids and joint names of the mower node suite.

All names are relative, so ``--namespace /mower1`` moves a whole robot. Units follow REP-103
(m, s, rad, rad/s, V); frames follow REP-105 (``odom`` -> ``base_link``).

| topic | type | from -> to | QoS |
|---|---|---|---|
| mow_path | nav_msgs/Path | trajectory -> any | reliable, transient local, 1 |
| plan | nav_msgs/Path | planner -> trajectory (``path: path``) | reliable, transient local, 1 |
| lawn_markers | visualization_msgs/MarkerArray | trajectory -> RViz | latched (as mow_path) |
| reference | nav_msgs/Odometry | trajectory -> kinematic | reliable, 10 |
| mission_complete | std_msgs/Bool | trajectory -> launcher | reliable, transient local, 1 |
| odom | nav_msgs/Odometry | estimator (or the plant's true pose) -> kinematic | reliable, 10 |
| joint_states | sensor_msgs/JointState | encoders (plant) -> motors, estimator | sensor data |
| gnss/fix | sensor_msgs/NavSatFix | receiver (plant, driver) -> estimator | reliable, 10 |
| imu/data | sensor_msgs/Imu | IMU (plant, driver) -> estimator | sensor data |
| ground_truth/odom | nav_msgs/Odometry | simulation, emulator -> scoring only | observer |
| wheel_speed_setpoints | sensor_msgs/JointState | kinematic -> motors | reliable, 10 |
| cmd_vel | geometry_msgs/TwistStamped | kinematic -> any | observer |
| tracking_error | sensor_msgs/JointState (channels) | kinematic -> any | observer |
| <wheel>_wheel/voltage | sensor_msgs/JointState (effort = V) | motor -> plant | reliable, 10 |
| <wheel>_wheel/controller_state | JointState (channels) | motor -> any | observer |
| observed | std_msgs/Header | launcher's monitor -> plant (lockstep) | reliable, 10 |
| inputs_matched | diagnostic_msgs/DiagnosticStatus | every node -> launcher | latched |
| /clock | rosgraph_msgs/Clock | plant -> all | reliable, 10 |
| e_stop | std_msgs/Bool | operator -> motors | reliable, transient local, 1 |
| e_stop_reset | std_msgs/Empty | operator -> motors | reliable, 10 |
| <wheel>_wheel/e_stop_latched | std_msgs/Bool | motor -> controllers, trajectory | latched |
| mission_aborted | std_msgs/String | kinematic -> launcher | reliable, transient local, 1 |
| /diagnostics | diagnostic_msgs/DiagnosticArray | every node, 1 Hz | reliable, 10 |

The voltage command is a ``sensor_msgs/JointState`` with one joint (``left_wheel_joint`` or
``right_wheel_joint``) whose ``effort`` holds the motor voltage in **volts** (not N m), stamped
with the stamp of the encoder sample it answers. No standard ROS message carries a stamped
voltage: ``std_msgs/Float64`` has no stamp, and ``control_msgs`` is not a standard package.
JointState is stamped, names its joint (so a driver can check it got the right wheel), and every
tool (``ros2 topic echo``, PlotJuggler, Foxglove, rosbag2) reads it. In the same units, a
driver may report in the ``effort`` of each ``joint_states`` sample the voltage it drove each
motor with over the period that sample ends; ``mower-calibrate`` prefers that to the commands.

Tracking error and controller state are ``sensor_msgs/JointState`` messages used as stamped
named channels: ``name`` lists the quantities (``TRACKING_CHANNELS``, ``MOTOR_CHANNELS``) and
``position`` holds their values, so a plotter shows e.g. ``/tracking_error/x_error``.

**Observer topics** (``OBSERVER_TOPICS``) are for plotters, recorders and the launcher's
monitor, never for control. Their writers are reliable keep-last 100 and publish through a
non-blocking outbox (``mower_msgs_py.outbox``), so a slow reader can never block or fail the
node that computes a voltage: a keep-all writer would wait for the slowest reader and then fail
the publish. Depth 100 is 0.1 s of 1 kHz samples: more than the lockstep plant lets the
monitor fall behind (``mower_sim.plant.lockstep.OBSERVER_WINDOW``, 50 steps, plus a tick of 10 and
re-sent answers), so the monitor loses nothing in lockstep; a realtime reader that pauses for
longer loses the oldest samples on its side. A reader that wants everything asks for keep-all
on its side (``MONITOR``); that cannot slow the writer.

``observed`` (std_msgs/Header): an observer that is part of the lockstep barrier (the
launcher's monitor) reports in ``stamp`` the newest sample time up to which it holds every
sample, and its name in ``frame_id``.

``inputs_matched`` (diagnostic_msgs/DiagnosticStatus, one latched message per node): the node's
name in ``name``, and for each of its DDS readers of a control input (``CONTROL_INPUTS``) the
resolved topic and how many writers that reader is matched to. Discovery is pairwise: the
launcher seeing every node does not mean the motor controllers have matched the kinematic
controller's writer (once that took half a second, and the robot stood while its reference
ran on). The launcher's monitor says "ready" (``observed``) only once every such reader whose
topic has a writer reports a match, and the realtime plant starts its clock on that.
"""

from typing import NamedTuple


class QosSpec(NamedTuple):
    """A topic's QoS as plain data (``mower_msgs_py.nodes.qos.profile`` makes the rclpy one)."""

    reliable: bool
    transient_local: bool
    keep_all: bool
    depth: int


MOW_PATH = 'mow_path'
PLAN = 'plan'                        # nav_msgs/Path: an external plan (path: path)
LAWN_MARKERS = 'lawn_markers'        # visualization_msgs/MarkerArray: lawn, zones, plan
REFERENCE = 'reference'
MISSION_COMPLETE = 'mission_complete'
ODOM = 'odom'
GNSS_FIX = 'gnss/fix'                # sensor_msgs/NavSatFix: the GNSS antenna
IMU = 'imu/data'                     # sensor_msgs/Imu: the gyro's z rate is used
GROUND_TRUTH = 'ground_truth/odom'   # nav_msgs/Odometry: the true pose (never for control)
JOINT_STATES = 'joint_states'
WHEEL_SETPOINTS = 'wheel_speed_setpoints'
CMD_VEL = 'cmd_vel'
TRACKING_ERROR = 'tracking_error'
CLOCK = '/clock'
OBSERVED = 'observed'                # std_msgs/Header: lockstep observer progress
INPUTS_MATCHED = 'inputs_matched'    # diagnostic_msgs/DiagnosticStatus: a node's readers
E_STOP = 'e_stop'                    # std_msgs/Bool: true = stop every motor (latched)
MISSION_ABORTED = 'mission_aborted'  # std_msgs/String: why the kinematic controller stopped
RESET_E_STOP = '~/reset_e_stop'      # std_srvs/Trigger of each motor controller
# std_msgs/Empty: reset the e-stop of every motor controller of the robot at once (an action,
# so volatile: a late joiner must not take an old reset for a new one).
E_STOP_RESET = 'e_stop_reset'

# tf2_msgs/TFMessage (REP-105): odom -> base_link at the pose rate, from the node that
# publishes the pose on odom; base_link -> the sensors and wheels once, latched.
TF = '/tf'
TF_STATIC = '/tf_static'

ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'
GNSS_FRAME = 'gnss_link'
IMU_FRAME = 'imu_link'
WHEELS = ('left', 'right')
JOINTS = {'left': 'left_wheel_joint', 'right': 'right_wheel_joint'}
WHEEL_FRAMES = {'left': 'left_wheel_link', 'right': 'right_wheel_link'}


def voltage_topic(wheel: str) -> str:
    """Topic of the voltage command of one wheel ('left' or 'right')."""
    return f'{wheel}_wheel/voltage'


def e_stop_latched_topic(wheel: str) -> str:
    """Topic on which one wheel's motor controller reports its e-stop latch (true: latched).
    While either wheel's is true the robot is stopped: the reference holds and the kinematic
    controller sends zero setpoints (``mower_control.supervision.blocks.RobotStop``)."""
    return f'{wheel}_wheel/e_stop_latched'


def controller_state_topic(wheel: str) -> str:
    """Topic of the state of one wheel's speed controller."""
    return f'{wheel}_wheel/controller_state'


# Quantities of the named-channel messages, in order (units in brackets).
TRACKING_CHANNELS = ('x_error',            # [m] x - x_ref
                     'y_error',            # [m] y - y_ref
                     'heading_error',      # [rad] theta - theta_d (s3)
                     'desired_heading',    # [rad] theta_d (31)
                     'desired_heading_rate',  # [rad/s] xi2 of (35)
                     'linear_speed',       # [m/s] v after gating and limits
                     'angular_speed',      # [rad/s] omega after limits
                     'limit_scale',        # [-] factor the limits applied (1 = none)
                     'x',                  # [m] the pose tracked (for the coverage report)
                     'y')                  # [m]
MOTOR_CHANNELS = ('setpoint',              # [rad/s] raw wheel setpoint
                  'filtered_setpoint',     # [rad/s] x1d
                  'speed',                 # [rad/s] measured x1
                  'speed_error',           # [rad/s] n_e = x1d - x1
                  'surface',               # [rad/s^2] s4 (36)
                  'disturbance_estimate',  # [rad/s^3] x3_hat of the ESO
                  'voltage',               # [V] applied (after the clamp)
                  'command_voltage',       # [V] before the clamp
                  'sequence')              # [-] states offered so far (a gap: one lost)

RELIABLE = QosSpec(reliable=True, transient_local=False, keep_all=False, depth=10)
# Writers of observer topics: keep-last, never blocking (see the module's docstring).
OBSERVER = QosSpec(reliable=True, transient_local=False, keep_all=False, depth=100)
# A reader that wants every sample it is sent (the launcher's monitor, a recorder).
MONITOR = QosSpec(reliable=True, transient_local=False, keep_all=True, depth=1000)
LATCHED = QosSpec(reliable=True, transient_local=True, keep_all=False, depth=1)
# rclpy's sensor-data profile (REP-2003): best effort, volatile, keep last 5.
SENSOR = QosSpec(reliable=False, transient_local=False, keep_all=False, depth=5)
# A control loop's reader of a sensor stream (the motor controllers on joint_states): keep
# the newest sample only. A controller that falls behind then answers the newest sample
# instead of working through samples the driver has already replaced: on a busy two-core
# machine the backlog of keep-last-5 cost the CPU that the kinematic path needed, its
# setpoints went stale (0 V) and the hardware emulator's circle left its 3 cm band.
# Lockstep loses nothing: its plant sends the next sample only once both were answered.
NEWEST_SENSOR = QosSpec(reliable=False, transient_local=False, keep_all=False, depth=1)

# Topic -> QoS of its publisher; the launcher's monitor and a bag recorder use the same.
QOS = {MOW_PATH: LATCHED, PLAN: LATCHED, LAWN_MARKERS: LATCHED, REFERENCE: RELIABLE,
       MISSION_COMPLETE: LATCHED, ODOM: RELIABLE, GNSS_FIX: RELIABLE, IMU: SENSOR,
       GROUND_TRUTH: OBSERVER,
       JOINT_STATES: SENSOR, WHEEL_SETPOINTS: RELIABLE, CMD_VEL: OBSERVER,
       TRACKING_ERROR: OBSERVER, E_STOP: LATCHED, E_STOP_RESET: RELIABLE, MISSION_ABORTED: LATCHED,
       OBSERVED: RELIABLE, INPUTS_MATCHED: LATCHED}
for _w in WHEELS:
    QOS[voltage_topic(_w)] = RELIABLE
    QOS[controller_state_topic(_w)] = OBSERVER
    QOS[e_stop_latched_topic(_w)] = LATCHED
QOS[CLOCK] = RELIABLE
QOS['/diagnostics'] = RELIABLE
# tf2_ros's own: the broadcaster keeps the last 100, the static broadcaster latches its one.
QOS[TF] = QosSpec(reliable=True, transient_local=False, keep_all=False, depth=100)
QOS[TF_STATIC] = LATCHED

# Topic -> its message type, as rosbag2 names it (every topic a bag of a run holds).
MESSAGE_TYPES = {MOW_PATH: 'nav_msgs/msg/Path', PLAN: 'nav_msgs/msg/Path',
                 REFERENCE: 'nav_msgs/msg/Odometry',
                 MISSION_COMPLETE: 'std_msgs/msg/Bool', ODOM: 'nav_msgs/msg/Odometry',
                 GNSS_FIX: 'sensor_msgs/msg/NavSatFix', IMU: 'sensor_msgs/msg/Imu',
                 GROUND_TRUTH: 'nav_msgs/msg/Odometry',
                 JOINT_STATES: 'sensor_msgs/msg/JointState',
                 WHEEL_SETPOINTS: 'sensor_msgs/msg/JointState',
                 CMD_VEL: 'geometry_msgs/msg/TwistStamped',
                 TRACKING_ERROR: 'sensor_msgs/msg/JointState', E_STOP: 'std_msgs/msg/Bool',
                 E_STOP_RESET: 'std_msgs/msg/Empty',
                 MISSION_ABORTED: 'std_msgs/msg/String', CLOCK: 'rosgraph_msgs/msg/Clock',
                 INPUTS_MATCHED: 'diagnostic_msgs/msg/DiagnosticStatus',
                 '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
                 TF: 'tf2_msgs/msg/TFMessage', TF_STATIC: 'tf2_msgs/msg/TFMessage'}
for _w in WHEELS:
    MESSAGE_TYPES[voltage_topic(_w)] = 'sensor_msgs/msg/JointState'
    MESSAGE_TYPES[controller_state_topic(_w)] = 'sensor_msgs/msg/JointState'
    MESSAGE_TYPES[e_stop_latched_topic(_w)] = 'std_msgs/msg/Bool'


# The control path's inputs: a run's clock starts once every reader of them is matched to
# the topic's writers (``inputs_matched`` above). Sensor streams, setpoints, voltages.
CONTROL_INPUTS = (REFERENCE, ODOM, JOINT_STATES, GNSS_FIX, IMU, WHEEL_SETPOINTS) + tuple(
    voltage_topic(w) for w in WHEELS)

# Topics only observers read: published through the outbox, never on the control path.
OBSERVER_TOPICS = (CMD_VEL, TRACKING_ERROR, GROUND_TRUTH) + tuple(controller_state_topic(w)
                                                                  for w in WHEELS)


def message_class(type_name: str) -> type:
    """The Python class of ``pkg/msg/Type``."""
    import importlib
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)
