"""``motor_controller``: one wheel's ESO + sliding-mode speed law (run twice: left, right).

Event-driven: each encoder sample on ``joint_states`` is answered by one voltage on
``<wheel>_wheel/voltage``, stamped with the sample's stamp; ``dt`` comes from the stamps. The
wheel setpoint used is the newest one stamped strictly before the sample (a setpoint computed
from the odometry of step k acts from step k + 1, as in the offline simulator). In
``synchronous`` mode (lockstep simulation) the controller waits for that setpoint if it is due
and has not arrived yet.

Fail-safe (README, "Faults"): the voltage is clamped to ``voltage_limit``; a setpoint older
than ``setpoint_timeout`` (by the stamps) or a latched ``e_stop`` gives exactly 0 V; no encoder
sample for ``feedback_timeout`` (wall clock) publishes 0 V and restarts the observer when
samples resume; a sample that is not finite, not plausible, stamped backwards or after a long
gap is refused and counted, and the last safe output is repeated. A non-finite output of the
law is never published (0 V instead, counted).
"""

from __future__ import annotations

import math
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from mower_control.guards import DT_TOO_LONG, IMPLAUSIBLE, NON_FINITE, FeedbackGuard, is_stale
from mower_control.node_settings import MotorNodeSettings, controller_groups
from mower_control.nodes.parameter_set import ParameterSet
from mower_control.speed_controller import SpeedController, SpeedControllerParams, SpeedOutputs
from mower_control.supervisors import Deferred, EStopLatch, SetpointSchedule
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.node_main import spin_node
from mower_msgs_py.nodes.ros_parameters import StartupParameterError
from mower_msgs_py.nodes.transport import RosTransport

# (setpoint [rad/s], speed [rad/s], the law's outputs) of an answered sample.
Output = tuple[float, float, SpeedOutputs]
SAFE: Output = (0.0, 0.0, SpeedOutputs(*(0.0,) * len(SpeedOutputs._fields)))   # a 0 V answer


class MotorControllerNode(Node):
    """Speed controller of one wheel."""

    def __init__(self, transport=None, **kwargs) -> None:
        super().__init__('motor_controller', **kwargs)
        self.transport = transport or RosTransport()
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
        self.controller = SpeedController(law)
        motor_period_ns = int(round(1e9 / settings.motor_rate))
        self.synchronous = settings.synchronous
        self.guard = FeedbackGuard(settings.max_plausible_speed,
                                   int(settings.max_gap_periods * motor_period_ns))
        self.last_feedback_ns: int | None = None    # stamp of the last sample answered
        self.last_feedback_wall = time.monotonic()
        self.feedback_lost = False
        self.last_output: Output | None = None
        self.setpoints = SetpointSchedule(motor_period_ns,
                                          int(round(1e9 / settings.kinematic_rate)))
        self.waiting: Deferred[float] = Deferred()      # a sample (its speed) awaiting a setpoint
        self.e_stop = EStopLatch()
        self.stale_setpoints = 0          # samples answered with 0 V for a stale setpoint
        self.setpoint_stale = False       # the newest setpoint is stale now
        self.bad_outputs = 0
        self.saturated = 0
        self.answered = 0
        self.states_offered = 0           # controller states handed to observers (by stamp)
        self.last_state_ns = -1
        self.rate = diagnostics.RateMeter()
        publish = self.transport.publisher
        self.pub_voltage = publish(self, JointState, topics.voltage_topic(self.wheel))
        self.pub_state = self.transport.observer(self, JointState,
                                                 topics.controller_state_topic(self.wheel))
        self.transport.subscribe(self, JointState, topics.JOINT_STATES, self.on_feedback)
        self.transport.subscribe(self, JointState, topics.WHEEL_SETPOINTS, self.on_setpoint)
        self.transport.subscribe(self, Bool, topics.E_STOP, self.on_e_stop)
        self.create_service(Trigger, topics.RESET_E_STOP, self.on_reset_e_stop)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.01, self.watchdog, clock=steady)
        self.diagnostics = diagnostics.Diagnostics(self, self.report)
        self.get_logger().info(f'{self.wheel} wheel, {law.control_law}, '
                               f'{"synchronous" if self.synchronous else "newest input"}')

    def _wheel_from_name(self) -> str:
        for wheel in topics.WHEELS:
            if self.get_name().startswith(wheel):
                return wheel
        raise StartupParameterError(f'{self.get_name()}: set parameter wheel (left or right); '
                                    'the node name does not start with left or right')

    @property
    def settings(self) -> MotorNodeSettings:
        return self.params.current['node']

    def on_params(self, key, value) -> None:
        if key == 'law':
            self.controller.set_params(value)

    # -- inputs -------------------------------------------------------------------------------
    def on_setpoint(self, msg) -> None:
        values = convert.joint_values(msg, 'velocity')
        value = values.get(self.joint)
        if value is None or not math.isfinite(value):
            self.guard.refused['setpoint_non_finite' if value is not None else
                               'setpoint_missing_joint'] += 1
            return
        self.setpoints.add(convert.to_ns(msg.header.stamp), value)
        held = self.waiting.stamp
        if held is not None and self.setpoints.due_in(held):
            self.compute(*self.waiting.take())      # the sample this setpoint was awaited by

    def on_e_stop(self, msg: Bool) -> None:
        if self.e_stop.set(bool(msg.data)):
            self.get_logger().error('e-stop asserted: 0 V until reset')
            self.publish_safe(self.last_feedback_ns)

    def on_reset_e_stop(self, request, response):
        was_latched = self.e_stop.latched
        response.success, response.message = self.e_stop.reset()
        if was_latched and not self.e_stop.latched:
            self.restart()
            self.get_logger().info('e-stop reset: control resumes')
        return response

    def on_feedback(self, msg) -> None:
        stamp = convert.to_ns(msg.header.stamp)
        try:
            speed = msg.velocity[msg.name.index(self.joint)]
        except (ValueError, IndexError):
            self.guard.refused['missing_joint'] += 1
            return
        if stamp == self.last_feedback_ns and self.last_output is not None:
            self.publish(stamp, self.last_output)     # a re-sent sample: answer it again
            return
        if self.waiting.holds(stamp):
            return                  # re-sent while its setpoint is awaited: still waiting
        reason = self.guard.check(stamp, speed)
        if reason is not None:
            self.get_logger().warn(f'encoder sample refused ({reason}): speed {speed!r}, '
                                   f'stamp {stamp}; last safe output kept',
                                   throttle_duration_sec=1.0)
            if reason == DT_TOO_LONG:
                self.restart()
            elif reason in (NON_FINITE, IMPLAUSIBLE) and self.last_output is not None:
                self.publish(stamp, self.last_output)  # the driver needs an answer
            return
        self.last_feedback_wall = time.monotonic()
        if self.feedback_lost:
            self.feedback_lost = False
            self.get_logger().info('encoder samples resumed: observer restarted')
        if self.synchronous and not self.setpoints.due_in(stamp):
            self.waiting.hold(stamp, speed, time.monotonic())
            return
        self.compute(stamp, speed)

    def watchdog(self) -> None:
        now = time.monotonic()
        if self.waiting.expired(now, self.settings.sync_timeout):
            stamp, speed = self.waiting.take()
            self.get_logger().warn(f'setpoint for t = {stamp * 1e-9:.3f} s did not arrive; '
                                   'using the newest')
            self.compute(stamp, speed)
        if not self.feedback_lost and self.last_output is not None and \
                is_stale(int((now - self.last_feedback_wall) * 1e9),
                         self.settings.feedback_timeout):
            self.feedback_lost = True
            self.get_logger().error(f'no encoder sample for {self.settings.feedback_timeout} '
                                    's: 0 V')
            self.restart()
            self.publish_safe(self.get_clock().now().nanoseconds)

    # -- the law ------------------------------------------------------------------------------
    def restart(self) -> None:
        """Forget the observer, filter and last stamp: the next sample starts afresh."""
        self.controller.reset()
        self.guard.restart()
        self.last_feedback_ns = None
        self.last_output = None

    def compute(self, stamp: int, speed: float) -> None:
        if self.e_stop.latched:
            self.answer_safe(stamp)
            return
        setpoint, _, stale = self.setpoints.for_sample(stamp, self.settings.setpoint_timeout)
        if stale:
            self.stale_setpoints += 1
            self.setpoint_stale = True
            self.get_logger().warn('setpoint stale: 0 V', throttle_duration_sec=1.0)
            self.answer_safe(stamp)
            return
        self.setpoint_stale = False
        dt = 0.0 if self.last_feedback_ns is None else (stamp - self.last_feedback_ns) * 1e-9
        out = self.controller.step(setpoint, speed, 0.0, dt)
        if not all(math.isfinite(v) for v in out):
            self.bad_outputs += 1
            self.get_logger().error(f'law produced {out.voltage!r} V: 0 V, observer restarted')
            self.restart()
            self.answer_safe(stamp)
            return
        self.last_feedback_ns = stamp
        self.last_output = (setpoint, speed, out)
        self.answered += 1
        if abs(out.command_voltage) > abs(out.voltage):           # the clamp bound
            self.saturated += 1
        self.publish(stamp, self.last_output)

    def answer_safe(self, stamp: int) -> None:
        """Answer the sample at ``stamp`` with exactly 0 V; the law restarts afterwards."""
        self.controller.reset()
        self.last_feedback_ns = stamp
        self.last_output = SAFE
        self.publish(stamp, SAFE)

    def publish_safe(self, stamp: int | None) -> None:
        self.pub_voltage.publish(convert.voltage_command(stamp or 0, self.wheel, 0.0))

    def publish(self, stamp: int, output: Output) -> None:
        setpoint, speed, out = output
        self.rate.tick()
        self.pub_voltage.publish(convert.voltage_command(stamp, self.wheel, out.voltage))
        if stamp != self.last_state_ns:         # not a re-sent answer
            self.states_offered += 1
            self.last_state_ns = stamp
        # For observers only: queued, built and sent when no input is waiting.
        self.pub_state.offer(convert.channels, stamp, topics.MOTOR_CHANNELS,
                             (setpoint, out.setpoint, speed, out.speed_error, out.surface,
                              out.disturbance_estimate, out.voltage, out.command_voltage,
                              float(self.states_offered)))

    # -- diagnostics --------------------------------------------------------------------------
    def report(self):
        level, message = diagnostics.OK, 'running'
        if self.guard.refused_total or self.bad_outputs:
            level, message = diagnostics.WARN, 'inputs refused'
        if self.setpoint_stale:
            level, message = diagnostics.WARN, 'setpoint stale: 0 V'
        if self.feedback_lost:
            level, message = diagnostics.ERROR, 'no encoder samples: 0 V'
        if self.e_stop.latched:
            level, message = diagnostics.ERROR, 'e-stop latched: 0 V'
        law = (self.last_output or SAFE)[2]
        values = {'loop_rate_hz': self.rate.rate(),
                  'input_age_s': time.monotonic() - self.last_feedback_wall,
                  'saturation_fraction': self.saturated / max(self.answered, 1),
                  'disturbance_estimate_rad_s3': law.disturbance_estimate,
                  'voltage_V': law.voltage,
                  'stale_setpoints': self.stale_setpoints, 'bad_outputs': self.bad_outputs,
                  'refused_total': self.guard.refused_total,
                  'states_offered': self.states_offered,
                  'last_state_stamp_ns': self.last_state_ns,
                  'e_stop': 'latched' if self.e_stop.latched else 'clear'}
        for reason, count in self.guard.refused.items():
            values[f'refused_{reason}'] = count
        return level, message, values


def main(args=None) -> int:
    return spin_node(MotorControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
