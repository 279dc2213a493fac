"""``motor_controller``: one wheel's ESO + sliding-mode speed law (run twice: left, right).

Event-driven: each encoder sample on ``joint_states`` is answered by one voltage on
``<wheel>_wheel/voltage``, stamped with the sample's stamp; ``dt`` comes from the stamps. The
subscription keeps the newest sample only (``topics.NEWEST_SENSOR``): a controller that falls
behind skips to it. What to answer, and the fail-safe rules (docs/faults.md), are
``MotorSupervisor``'s (``mower_control/supervision/motor_supervisor.py``): this node
unpacks the messages, asks it, and publishes the voltages, its state for observers, its logs
and its diagnostics.
"""

from __future__ import annotations

import functools
import time
from typing import Any

from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty
from std_srvs.srv import Trigger

from mower_control.supervision.motor_supervisor import OK, WARN, MotorSupervisor, Voltage
from mower_control.supervision.node_settings import MotorNodeSettings, controller_groups
from mower_control.nodes.parameter_set import ParameterSet
from mower_control.nodes.supervisor_log import SupervisorLogger
from mower_control.laws.speed_controller import SpeedControllerParams
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.managed import ManagedNode
from mower_msgs_py.nodes.node_main import spin_node
from mower_msgs_py.nodes.qos import profile as qos_profile
from mower_msgs_py.nodes.ros_parameters import StartupParameterError
from mower_msgs_py.nodes.transport import RosTransport


class MotorControllerNode(ManagedNode):
    """Speed controller of one wheel, a managed node (``mower_msgs_py.nodes.managed``).

    ``inactive`` it answers no encoder sample (it publishes no voltage: in lockstep the plant
    waits for it, on a robot the driver's command timeout holds 0 V); it still hears the
    setpoints and the e-stop. ``activate`` restarts the law from rest, as a mission starts;
    ``deactivate`` sends exactly 0 V at once and answers nothing more.
    """

    def __init__(self, transport: Any = None, **kwargs: Any) -> None:
        super().__init__('motor_controller', transport or RosTransport(), **kwargs)
        self.bring_up()

    def configure(self) -> None:
        self.params = ParameterSet(self, controller_groups()['motor_controller'],
                                   self.on_params)
        settings: MotorNodeSettings = self.params.current['node']
        law: SpeedControllerParams = self.params.current['law']
        if law.acceleration_source == 'plant':
            raise StartupParameterError(
                f'{self.get_name()}: acceleration_source = plant needs the true wheel '
                'acceleration, which joint_states does not carry; use observer')
        self.wheel = settings.wheel or self._wheel_from_name()
        self.joint = topics.JOINTS[self.wheel]
        self.supervisor = MotorSupervisor(law, settings, time.monotonic())
        self.states_offered = 0           # controller states handed to observers (by stamp)
        self.last_state_ns = -1
        self.rate = diagnostics.RateMeter()
        self.log = SupervisorLogger(self)
        self.pub_voltage = self.transport.publisher(self, JointState,
                                                    topics.voltage_topic(self.wheel))
        self.pub_state = self.transport.observer(self, JointState,
                                                 topics.controller_state_topic(self.wheel))
        self.transport.subscribe(self, JointState, topics.JOINT_STATES, self.on_feedback,
                                 qos_profile(topics.NEWEST_SENSOR))
        self.transport.subscribe(self, JointState, topics.WHEEL_SETPOINTS, self.on_setpoint)
        self.transport.subscribe(self, Bool, topics.E_STOP, self.on_e_stop)
        # The e-stop is the robot's: report this wheel's latch, hear the other wheel's.
        self.pub_latched = self.transport.publisher(self, Bool,
                                                    topics.e_stop_latched_topic(self.wheel))
        self.reported_latch: bool | None = None
        for wheel in topics.WHEELS:
            if wheel != self.wheel:
                self.transport.subscribe(self, Bool, topics.e_stop_latched_topic(wheel),
                                         functools.partial(self.on_peer_latched, wheel))
        self.create_service(Trigger, topics.RESET_E_STOP, self.on_reset_e_stop)
        self.transport.subscribe(self, Empty, topics.E_STOP_RESET, self.on_robot_reset)
        self.create_timer(0.01, self.watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.send([])                      # the latch's first report (not latched)
        self.get_logger().info(f'{self.wheel} wheel, {law.control_law}, '
                               f'{"synchronous" if settings.synchronous else "newest input"}')

    def activate(self) -> None:
        self.supervisor.restart()

    def deactivate(self) -> None:
        self.publish(self.supervisor.deactivate(self.get_clock().now().nanoseconds))
        self.send([])

    def _wheel_from_name(self) -> str:
        for wheel in topics.WHEELS:
            if self.get_name().startswith(wheel):
                return wheel
        raise StartupParameterError(f'{self.get_name()}: set parameter wheel (left or right); '
                                    'the node name does not start with left or right')

    def on_params(self, key: str, value: Any) -> None:
        if key == 'law':
            self.supervisor.set_law(value)
        elif key == 'node':            # the timeouts and limits that may change at run time
            self.supervisor.settings = value

    # -- inputs -------------------------------------------------------------------------------
    def on_setpoint(self, msg: JointState) -> None:
        value = convert.joint_values(msg, 'velocity').get(self.joint)
        self.send(self.supervisor.setpoint(convert.to_ns(msg.header.stamp), value))

    def on_feedback(self, msg: JointState) -> None:
        if not self.active:
            return                       # inactive: no sample is answered
        try:
            speed = msg.velocity[msg.name.index(self.joint)]
        except (ValueError, IndexError):
            self.supervisor.refuse('missing_joint')
            return
        self.send(self.supervisor.sample(convert.to_ns(msg.header.stamp), speed,
                                         time.monotonic()))

    def on_peer_latched(self, wheel: str, msg: Bool) -> None:
        self.supervisor.peer_latched(wheel, bool(msg.data))

    def on_e_stop(self, msg: Bool) -> None:
        self.send(self.supervisor.assert_e_stop(bool(msg.data)))

    def on_reset_e_stop(self, request: Trigger.Request,
                        response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = self.supervisor.reset_e_stop()
        self.send([])
        return response

    def on_robot_reset(self, msg: Empty) -> None:
        """The robot's reset (``e_stop_reset``): every motor controller resets at once."""
        success, message = self.supervisor.reset_e_stop(robot_wide=True)
        if not success:
            self.get_logger().warn(f'e_stop_reset refused: {message}')
        self.send([])

    def watchdog(self) -> None:
        if not self.active:
            return                       # inactive: no sample is awaited
        self.send(self.supervisor.watchdog(time.monotonic(), self.get_clock().now().nanoseconds))

    # -- outputs ------------------------------------------------------------------------------
    def send(self, voltages: list[Voltage]) -> None:
        """Publish the supervisor's answers (the control path; active only), a change of the
        e-stop latch, then the logs."""
        if self.active:
            self.publish(voltages)
        latched = self.supervisor.e_stop.latched
        if latched != self.reported_latch:
            self.pub_latched.publish(Bool(data=latched))
            self.reported_latch = latched
        self.log(self.supervisor.take_logs())

    def publish(self, voltages: list[Voltage]) -> None:
        for v in voltages:
            self.pub_voltage.publish(convert.voltage_command(v.stamp, self.wheel, v.volts))
            if v.answer is not None:
                self.rate.tick()
                self.offer_state(v)

    def offer_state(self, v: Voltage) -> None:
        """For observers only: queued, built and sent when no input is waiting."""
        assert v.answer is not None
        if v.stamp != self.last_state_ns:         # not a re-sent answer
            self.states_offered += 1
            self.last_state_ns = v.stamp
        setpoint, speed, law = v.answer
        self.pub_state.offer(convert.channels, v.stamp, topics.MOTOR_CHANNELS,
                             (setpoint, law.setpoint, speed, law.speed_error, law.surface,
                              law.disturbance_estimate, law.voltage, law.command_voltage,
                              float(self.states_offered)))

    def report(self) -> tuple[diagnostics.Level, str, dict[str, Any]]:
        level, message, values = self.supervisor.status(time.monotonic())
        values.update({'loop_rate_hz': self.rate.rate(), 'states_offered': self.states_offered,
                       'last_state_stamp_ns': self.last_state_ns})
        if level == OK and values['loop_rate_hz'] == 0.0:    # never OK while nothing runs
            level, message = WARN, 'no encoder sample answered in the last second'
        return level, message, values


def main(args: list[str] | None = None) -> int:
    return spin_node(MotorControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
