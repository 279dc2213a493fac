"""``motor_exciter``: the calibration run, in place of the two motor controllers.

It answers each encoder sample on ``joint_states`` with a voltage on each
``<wheel>_wheel/voltage`` topic, stamped with the sample's stamp, as the motor controllers do
(docs/hardware.md): 0 V until the driver (and a recorder) hear every voltage topic, then the
voltage sequence of ``mower_control.excitation``. From the sequence's start it offers the same
controller state to observers, so a recorder or the launcher's monitor sees it as it sees a
controlled run (and the launcher times the run from there), and publishes ``mission_complete``
when the sequence is over (0 V from then on). ``mower-calibrate BAG`` identifies the motors from
the recorded voltages and speeds.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

from mower_control.excitation import ExcitationParams, excitation_voltage
from mower_control.nodes.parameter_set import ParameterSet
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes.node_main import spin_node
from mower_msgs_py.nodes.transport import RosTransport

SIGN = {'left': 1.0, 'right': -1.0}      # the right wheel turns the other way


class MotorExciterNode(Node):
    """Voltage sequence on both wheels, one answer per encoder sample."""

    def __init__(self, transport: Any = None, **kwargs: Any) -> None:
        super().__init__('motor_exciter', **kwargs)
        self.transport = transport or RosTransport()
        self.params = ParameterSet(self, {'excitation': ExcitationParams})
        self.excitation: ExcitationParams = self.params.current['excitation']
        self.bits = self.excitation.bits()
        self.start_ns: int | None = None
        self.answered = 0
        self.complete = False
        self.pub_voltage = {w: self.transport.publisher(self, JointState, topics.voltage_topic(w))
                            for w in topics.WHEELS}
        self.pub_state = {w: self.transport.observer(self, JointState,
                                                     topics.controller_state_topic(w))
                          for w in topics.WHEELS}
        self.pub_done = self.transport.publisher(self, Bool, topics.MISSION_COMPLETE)
        self.transport.subscribe(self, JointState, topics.JOINT_STATES, self.on_feedback)
        self.get_logger().info(f'calibration: {self.excitation.duration:.1f} s of steps of '
                               f'+-{self.excitation.step_voltage:g} V and a sequence of '
                               f'+-{self.excitation.prbs_voltage:g} V; lift the robot')

    def ready(self) -> bool:
        """Every voltage topic heard by the driver (and the recorder, if one is asked for)."""
        return all(pub.get_subscription_count() >= self.excitation.wait_for_subscribers
                   for pub in self.pub_voltage.values())

    def on_feedback(self, msg: JointState) -> None:
        stamp = convert.to_ns(msg.header.stamp)
        if self.start_ns is None and self.ready():
            self.start_ns = stamp
            self.get_logger().info('calibration: sequence started')
        t = -1.0 if self.start_ns is None else (stamp - self.start_ns) * 1e-9
        volts = excitation_voltage(self.excitation, self.bits, t)
        speeds = convert.joint_values(msg, 'velocity')
        self.answered += 1
        for wheel in topics.WHEELS:
            u = SIGN[wheel] * volts
            self.pub_voltage[wheel].publish(convert.voltage_command(stamp, wheel, u))
            if self.start_ns is None:
                continue        # observers see the run from the sequence's start
            speed = speeds.get(topics.JOINTS[wheel], 0.0)
            self.pub_state[wheel].offer(convert.channels, stamp, topics.MOTOR_CHANNELS,
                                        (0.0, 0.0, speed, 0.0, 0.0, 0.0, u, u,
                                         float(self.answered)))
        if not self.complete and t >= self.excitation.duration:
            self.complete = True
            self.pub_done.publish(Bool(data=True))
            self.get_logger().info(f'calibration complete: {self.answered} samples answered')


def main(args: list[str] | None = None) -> int:
    return spin_node(MotorExciterNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
