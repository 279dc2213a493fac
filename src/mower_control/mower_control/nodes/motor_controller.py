"""``motor_controller``: one wheel's ESO + sliding-mode speed law (run twice: left, right).

Event-driven: each encoder sample on ``joint_states`` is answered by one voltage on
``<wheel>_wheel/voltage``, stamped with the sample's stamp; ``dt`` comes from the stamps. The
wheel setpoint used is the newest one stamped strictly before the sample (a setpoint computed
from the odometry of step k acts from step k + 1, as in the offline simulator). In
``synchronous`` mode (lockstep simulation) the controller waits for that setpoint if it is due
and has not arrived yet.
"""

from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mower_control.node_settings import MotorNodeSettings
from mower_control.nodes.parameter_set import ParameterSet
from mower_control.speed_controller import SpeedController, SpeedControllerParams
from mower_msgs_py import convert, topics
from mower_msgs_py.node_main import spin_node
from mower_msgs_py.transport import RosTransport
from mower_msgs_py.ros_parameters import StartupParameterError


class MotorControllerNode(Node):
    """Speed controller of one wheel."""

    def __init__(self, transport=None, **kwargs) -> None:
        super().__init__('motor_controller', **kwargs)
        self.transport = transport or RosTransport()
        self.params = ParameterSet(self, {'law': SpeedControllerParams,
                                          'node': MotorNodeSettings}, self.on_params)
        settings: MotorNodeSettings = self.params.current['node']
        law: SpeedControllerParams = self.params.current['law']
        if law.acceleration_source == 'plant':
            raise StartupParameterError(
                f'{self.get_name()}: acceleration_source = plant needs the true wheel '
                'acceleration, which joint_states does not carry; use observer')
        self.wheel = settings.wheel or self._wheel_from_name()
        self.joint = topics.JOINTS[self.wheel]
        self.controller = SpeedController(law)
        self.motor_period_ns = int(round(1e9 / settings.motor_rate))
        self.kin_period_ns = int(round(1e9 / settings.kinematic_rate))
        self.synchronous = settings.synchronous
        self.last_feedback_ns: int | None = None
        self.last_output = None
        self.setpoints: list[tuple[int, float]] = []    # (stamp_ns, rad/s), newest last
        self.waiting: tuple[int, float, float] | None = None  # deferred (stamp, speed, since)
        publish = self.transport.publisher
        self.pub_voltage = publish(self, JointState, topics.voltage_topic(self.wheel))
        self.pub_state = publish(self, JointState, topics.controller_state_topic(self.wheel))
        self.transport.subscribe(self, JointState, topics.JOINT_STATES, self.on_feedback)
        self.transport.subscribe(self, JointState, topics.WHEEL_SETPOINTS, self.on_setpoint)
        if self.synchronous:
            self.create_timer(0.05, self.check_wait,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'{self.wheel} wheel, {law.control_law}, '
                               f'{"synchronous" if self.synchronous else "newest input"}')

    def _wheel_from_name(self) -> str:
        for wheel in topics.WHEELS:
            if self.get_name().startswith(wheel):
                return wheel
        raise StartupParameterError(f'{self.get_name()}: set parameter wheel (left or right); '
                                    'the node name does not start with left or right')

    def on_params(self, key, value) -> None:
        if key == 'law':
            self.controller.set_params(value)

    # -- inputs -------------------------------------------------------------------------------
    def on_setpoint(self, msg) -> None:
        values = convert.joint_values(msg, 'velocity')
        if self.joint not in values:
            return
        self.setpoints.append((convert.to_ns(msg.header.stamp), values[self.joint]))
        del self.setpoints[:-4]
        if self.waiting is not None and self._setpoint_ready(self.waiting[0]):
            stamp, speed, _ = self.waiting
            self.waiting = None
            self.compute(stamp, speed)

    def on_feedback(self, msg) -> None:
        stamp = convert.to_ns(msg.header.stamp)
        try:
            speed = msg.velocity[msg.name.index(self.joint)]
        except (ValueError, IndexError):
            return
        if stamp == self.last_feedback_ns and self.last_output is not None:
            self.publish(stamp, self.last_output)     # a re-sent sample: answer it again
            return
        if self.synchronous and not self._setpoint_ready(stamp):
            self.waiting = (stamp, speed, time.monotonic())
            return
        self.compute(stamp, speed)

    def _setpoint_ready(self, stamp: int) -> bool:
        """In lockstep the setpoint of the tick one motor period back must be in."""
        due = stamp - self.motor_period_ns
        if due < 0 or due % self.kin_period_ns != 0:
            return True
        return any(s == due for s, _ in self.setpoints)

    def check_wait(self) -> None:
        if self.waiting is not None and time.monotonic() - self.waiting[2] > \
                self.params.current['node'].sync_timeout:
            stamp, speed, _ = self.waiting
            self.waiting = None
            self.get_logger().warn(f'setpoint for t = {stamp * 1e-9:.3f} s did not arrive; '
                                   'using the newest')
            self.compute(stamp, speed)

    # -- the law ------------------------------------------------------------------------------
    def compute(self, stamp: int, speed: float) -> None:
        setpoint = 0.0
        for s, value in self.setpoints:
            if s < stamp:
                setpoint = value
        dt = 0.0 if self.last_feedback_ns is None else (stamp - self.last_feedback_ns) * 1e-9
        self.last_feedback_ns = stamp
        out = self.controller.step(setpoint, speed, 0.0, dt)
        self.last_output = (setpoint, speed, out)
        self.publish(stamp, self.last_output)

    def publish(self, stamp: int, output) -> None:
        setpoint, speed, out = output
        voltage, command, x1d, _, _, s4, n_e, d_hat = out
        self.pub_voltage.publish(convert.voltage_command(stamp, self.wheel, voltage))
        self.pub_state.publish(convert.channels(
            stamp, topics.MOTOR_CHANNELS, (setpoint, x1d, speed, n_e, s4, d_hat, voltage,
                                           command)))


def main(args=None) -> int:
    return spin_node(MotorControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
