"""``sim_plant``: both DC motors and the body; stands in for the encoders and positioning.

Publishes ``joint_states`` (encoders, every motor step, with the voltages applied over the
step it ends in ``effort``), ``odom`` (positioning, every ``odom_every`` steps) and
``/clock``; receives ``<wheel>_wheel/voltage``. A hardware driver replaces it by meeting the
same topic contract (docs/hardware.md). With ``sensing.enabled`` it publishes, instead of
``odom``, what a robot's sensors give (``mower_sim.plant.sensing``): ``gnss/fix`` (NavSatFix,
late), ``imu/data`` (the gyro, every tick) and the true pose on ``ground_truth/odom``; the pose
estimator makes ``odom`` of them.

Pacing:
- ``lockstep``: step k is published, the plant waits for both voltages stamped t_k, applies
  them over [t_k, t_k+1) and publishes step k+1 (``mower_sim.plant.lockstep``: with ``observers``,
  also once the launcher's monitor holds the run up to 50 steps before). Deterministic and
  as fast as the graph allows. It starts once the controllers are discovered, and
  re-publishes the current step (and the last odometry tick) when no answer came within
  ``resend_timeout``, so a message lost before matching costs a delay, not the run. The
  controllers answer a re-sent sample with their previous output.
- ``realtime``: a thread advances the plant on the wall clock, holding the newest voltages;
  ``mower_sim.plant.realtime`` counts sim-time slip and unanswered samples, and the plant reports
  ERROR on /diagnostics when the run does not keep up.

``/clock`` is published at every odometry tick (the times at which anything but the motor
loop happens), so sim time advances in steps of the positioning period.
"""

from __future__ import annotations

import functools
import math
import threading
import time
from typing import Any, Sequence

from nav_msgs.msg import Odometry
from tf2_msgs.msg import TFMessage
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState, NavSatFix
from std_msgs.msg import Header

from mower_control._jit import runtime
from mower_control.estimation import Datum
from mower_control.geometry import quaternion_from_yaw
from mower_control.nodes.parameter_set import ParameterSet
from mower_control.laws.wheel_mapping import body_from_wheels
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.node_main import running, spin_node
from mower_msgs_py.nodes.transport import RosTransport
from mower_sim.plant.disturbances import NoiseSource
from mower_sim.plant.faults import FaultInjector
from mower_sim.plant.lockstep import LockstepBarrier
from mower_sim.plant.plant import (D_NOISE_PERIOD, P_ANGLE_LEFT, P_ANGLE_RIGHT, P_THETA,
                                   P_W_LEFT, P_W_RIGHT, P_X, P_Y, PLANT_GROUPS,
                                   PlantNodeSettings, PlantParams, body_rate,
                                   disturbance_vector, drive_plant, new_work, noise_index)
from mower_sim.plant.sensing import STATUS_NO_FIX, Gnss, Gyro
from mower_sim.plant.realtime import NOT_KEEPING_UP, RealtimeLedger

SUPERVISE_PERIOD = 0.02   # s of wall time between checks for discovery and lost answers


class SimPlantNode(Node):
    """The simulated robot."""

    def __init__(self, transport: Any = None, **kwargs: Any) -> None:
        super().__init__('sim_plant', **kwargs)
        self.transport = transport or RosTransport()
        self.params = ParameterSet(self, PLANT_GROUPS)
        plant: PlantParams = self.params.current['plant']
        self.settings: PlantNodeSettings = self.params.current['node']
        self.constants = plant.constants()
        self.state = plant.initial_state()
        self.last_odom: Odometry | None = None   # the pose of the last tick, for re-sends
        self.work = new_work()
        self.dist = disturbance_vector(plant)
        self._drive = runtime(drive_plant, self.constants, plant.initial_state(), self.dist, 0.0,
                              0.0, 0.0, 0.0, 0.0, 1e-3, new_work())
        self.noise = (NoiseSource(plant.disturbance, 0), NoiseSource(plant.disturbance, 1))
        self.period_ns = plant.period_ns
        self.odom_every = plant.odom_every
        self.wheel_radius, self.half_track = plant.wheel_radius, 0.5 * plant.track_width
        self.stop_step = (int(round(self.settings.stop_time * 1e9 / self.period_ns))
                          if self.settings.stop_time > 0 else -1)
        self.k = 0
        lockstep = self.settings.pacing == 'lockstep'
        self.barrier = LockstepBarrier(self.period_ns, self.settings.observers if lockstep
                                       else 0)
        self.held = {w: 0.0 for w in topics.WHEELS}        # realtime: newest voltage
        self.refused = 0
        self.ledger = RealtimeLedger(self.period_ns, self.settings.realtime_max_slip,
                                     self.settings.realtime_min_answered)
        self.ledger_lock = threading.Lock()      # the pacing thread and the executor's
        self.behind: str | None = None           # realtime: why the run does not keep up
        self.pub_clock = self.transport.publisher(self, ClockMsg, topics.CLOCK, 10)
        self.pub_joints = self.transport.publisher(self, JointState, topics.JOINT_STATES)
        self.sensing = plant.sensing
        if self.sensing.enabled:
            self.gnss = Gnss(self.sensing, plant.motor_rate)
            self.gyro = Gyro(self.sensing, plant.kinematic_rate)
            self.datum = Datum(self.sensing.datum_latitude, self.sensing.datum_longitude,
                               self.sensing.datum_altitude)
            self.in_flight: list[tuple[int, NavSatFix]] = []     # (arrival step, message)
            self.last_imu: Imu | None = None
            self.pub_fix = self.transport.publisher(self, NavSatFix, topics.GNSS_FIX)
            self.pub_imu = self.transport.publisher(self, Imu, topics.IMU)
            self.pub_truth = self.transport.observer(self, Odometry, topics.GROUND_TRUTH)
            self.pose_publishers = [self.pub_fix, self.pub_imu]
        else:
            self.pub_odom = self.transport.publisher(self, Odometry, topics.ODOM)
            self.pose_publishers = [self.pub_odom]
            # The pose as a transform, odom -> base_link, with each pose (REP-105); the
            # robot's frames once, latched. With sensing the pose estimator publishes both.
            self.pub_tf = self.transport.publisher(self, TFMessage, topics.TF)
            self.pub_tf_static = self.transport.publisher(self, TFMessage, topics.TF_STATIC)
            self.pub_tf_static.publish(convert.robot_frames(
                0, self.half_track, self.sensing.antenna_x, self.sensing.antenna_y))
        for wheel in topics.WHEELS:
            self.transport.subscribe(self, JointState, topics.voltage_topic(wheel),
                                     functools.partial(self.on_voltage, wheel))
        if self.settings.observers:
            self.transport.subscribe(self, Header, topics.OBSERVED, self.on_observed)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.faults = FaultInjector(self.settings.faults)
        self.sample_lost = False          # lockstep: the current step's sample was dropped
        self.applied = (0.0, 0.0)         # voltages applied over the last step [V]
        self.delayed: list = []           # realtime: (due wall ns, publisher, message)
        self.resends = 0
        self.published_samples = 0
        self.published_poses = 0
        self.rate = diagnostics.RateMeter()
        self.diagnostics = diagnostics.Diagnostics(  # stamped in simulated time, like the rest
            self, self.report, now_ns=lambda: self.k * self.period_ns)
        self.started = False
        self.finished = False
        self.created = time.monotonic()
        self.last_progress = time.monotonic()
        self.last_voltage_wall: float | None = None     # the newest voltage received
        if self.settings.pacing == 'lockstep':
            self.create_timer(SUPERVISE_PERIOD, self.supervise, clock=self.steady)
        else:
            # A thread keeps the 1 kHz beat (an executor timer fires late under load);
            # voltages arrive in the executor's thread and are only stored.
            self.running = True
            self.pacer = threading.Thread(target=self.realtime_loop, daemon=True)
            self.pacer.start()
        self.get_logger().info(f'{self.settings.pacing} pacing, {1e9 / self.period_ns:.0f} Hz '
                               f'motors, odometry every {self.odom_every} steps')

    # -- voltages -----------------------------------------------------------------------------
    def on_voltage(self, wheel: str, msg: JointState) -> None:
        volts = msg.effort[0] if len(msg.effort) == 1 else math.nan
        if not math.isfinite(volts):
            self.refused += 1
            self.get_logger().warn(f'{wheel} voltage {volts!r} refused: 0 V applied',
                                   throttle_duration_sec=1.0)
            volts = 0.0
        stamp = convert.to_ns(msg.header.stamp)
        self.last_voltage_wall = time.monotonic()
        if self.settings.pacing == 'realtime':
            self.held[wheel] = volts
            with self.ledger_lock:
                self.ledger.voltage(wheel, stamp, time.monotonic_ns())
            return
        if self.barrier.add_voltage(wheel, stamp, volts, self.k):
            self.try_advance()

    def on_observed(self, msg: Header) -> None:
        self.barrier.add_ack(msg.frame_id, convert.to_ns(msg.stamp))
        if self.settings.pacing == 'lockstep':
            self.try_advance()

    def try_advance(self) -> None:
        barrier = self.barrier
        while not self.finished and self.started:
            if not barrier.observers_allow(self.k + 1):
                return                      # the monitor is too far behind: wait for it
            if self.sample_lost:
                # Nobody got this step's encoder sample, so nobody answers it: the driver
                # holds the last voltages, as a motor driver does.
                volts = self.applied
            elif barrier.answered(self.k):
                volts = barrier.take(self.k)
            else:
                return
            self.advance(*volts)
            self.last_progress = time.monotonic()
            self.publish_step()

    # -- the physics --------------------------------------------------------------------------
    def advance(self, v_left: float, v_right: float) -> None:
        """Apply the voltages over [t_k, t_k+1) and move to step k + 1."""
        t = self.k * self.period_ns * 1e-9
        i = noise_index(t, self.dist[D_NOISE_PERIOD])
        self._drive(self.constants, self.state, self.dist, t, v_left, v_right,
                    self.noise[0].sample(i), self.noise[1].sample(i), self.period_ns * 1e-9,
                    self.work)
        self.applied = (v_left, v_right)
        self.rate.tick()
        self.k += 1
        if self.k == self.stop_step:
            self.finished = True
            self.get_logger().info(f'stop time reached after {self.k} steps')

    def publish_step(self, resend: bool = False) -> None:
        if self.finished:
            return
        t_ns = self.k * self.period_ns
        st = self.state
        tick = self.k % self.odom_every == 0
        realtime = self.settings.pacing == 'realtime'
        if resend:
            self.resends += 1
            if not tick:
                last_tick = (self.k // self.odom_every) * self.odom_every * self.period_ns
                self.pub_clock.publish(convert.clock_message(last_tick))
                if self.sensing.enabled:
                    if self.last_imu is not None:
                        self.pub_imu.publish(self.last_imu)
                elif self.last_odom is not None:
                    self.pub_odom.publish(self.last_odom)
                    self.published_poses += 1
        if tick:
            self.pub_clock.publish(convert.clock_message(t_ns))
            v, omega = body_from_wheels(st[P_W_LEFT], st[P_W_RIGHT], self.wheel_radius,
                                        self.half_track)
            qz, qw = quaternion_from_yaw(st[P_THETA])
            self.last_odom = convert.odometry(t_ns, st[P_X], st[P_Y], qz, qw, v, omega)
            if self.sensing.enabled:
                if resend and self.last_imu is not None:
                    self.pub_imu.publish(self.last_imu)
                else:
                    self.publish_gyro(t_ns, self.k // self.odom_every)
                    self.pub_truth.offer(lambda msg: msg, self.last_odom)
            # Lockstep drops encoder samples only: a lost pose would stall the barrier.
            elif not (realtime and self.faults.drop()):
                self.send(self.pub_odom, self.last_odom)
                self.send(self.pub_tf, convert.pose_transform(self.last_odom))
                self.published_poses += 1
        if self.sensing.enabled and not resend:
            self.publish_fixes(t_ns)
        angles: Sequence[float] = (st[P_ANGLE_LEFT], st[P_ANGLE_RIGHT])
        speeds: Sequence[float] = (st[P_W_LEFT], st[P_W_RIGHT])
        if self.settings.faults.active:
            angles, speeds = self.faults.encoder(t_ns * 1e-9, angles, speeds)
        msg = convert.wheel_joint_states(t_ns, angles, speeds, self.applied)
        self.sample_lost = not resend and self.faults.drop()
        if self.sample_lost:
            return                              # lockstep: try_advance holds the voltages
        if realtime:
            with self.ledger_lock:
                self.ledger.sent(t_ns, time.monotonic_ns())
        self.send(self.pub_joints, msg)
        self.published_samples += 1

    def publish_gyro(self, t_ns: int, tick: int) -> None:
        """The IMU's sample of this tick: the body's yaw rate with the gyro's bias and noise."""
        rate = self.gyro.sample(tick, body_rate(self.constants, self.state))
        self.last_imu = convert.imu_rate(t_ns, rate, self.sensing.gyro_noise ** 2)
        self.pub_imu.publish(self.last_imu)

    def publish_fixes(self, t_ns: int) -> None:
        """Measure a fix on its step; publish those whose latency has passed (in order)."""
        st = self.state
        if self.k % self.gnss.every == 0:
            fix = self.gnss.measure(self.k // self.gnss.every, st[P_X], st[P_Y], st[P_THETA])
            if fix.status == STATUS_NO_FIX:
                lat = lon = alt = math.nan
            else:
                lat, lon, alt = self.datum.to_geodetic(fix.east, fix.north)
            self.in_flight.append((fix.arrival_step, convert.nav_sat_fix(
                fix.stamp, fix.status, lat, lon, alt, fix.variance)))
        while self.in_flight and self.in_flight[0][0] <= self.k:
            self.pub_fix.publish(self.in_flight.pop(0)[1])
            self.published_poses += 1

    def send(self, publisher: Any, msg: Any) -> None:
        """Publish now, or after ``faults.delay`` (realtime)."""
        delay = self.settings.faults.delay
        if delay > 0.0 and self.settings.pacing == 'realtime':
            self.delayed.append((time.monotonic_ns() + int(delay * 1e9), publisher, msg))
        else:
            publisher.publish(msg)

    def flush_delayed(self) -> None:
        now = time.monotonic_ns()
        while self.delayed and self.delayed[0][0] <= now:
            _, publisher, msg = self.delayed.pop(0)
            publisher.publish(msg)

    def report(self) -> tuple[diagnostics.Level, str, dict[str, Any]]:
        level, message = diagnostics.OK, f'{self.settings.pacing}, step {self.k}'
        if self.refused:
            level, message = diagnostics.WARN, 'non-finite voltages refused (0 V applied)'
        if self.finished:
            message = f'stopped at t = {self.k * self.period_ns * 1e-9:.3f} s'
        values: dict[str, float | int | str] = {
            'loop_rate_hz': self.rate.rate(), 'sim_time_s': self.k * self.period_ns * 1e-9,
            # Wall time since the newest voltage (since the start before the first).
            'input_age_s': time.monotonic() - (self.last_voltage_wall or self.created),
            'voltage_left_V': self.applied[0], 'voltage_right_V': self.applied[1],
            'refused_voltages': self.refused, 'resends': self.resends,
            'dropped_samples': self.faults.dropped, 'corrupted_samples': self.faults.corrupted}
        if self.settings.pacing == 'realtime':
            now = time.monotonic_ns()
            with self.ledger_lock:
                values.update(self.ledger.values(now))
                problem = self.ledger.problem(now)
                note = self.ledger.slip_note(now)
            values['keeping_up'] = 'no' if problem else 'yes'
            if note and level == diagnostics.OK:
                level, message = diagnostics.WARN, f'{message}; {note}'
            if problem:
                if self.behind is None:
                    self.get_logger().error(f'realtime run does not keep up: {problem}')
                self.behind = problem
                refused = f'; {message}' if level == diagnostics.WARN else ''
                level, message = diagnostics.ERROR, NOT_KEEPING_UP + problem + refused
        return level, message, values

    def destroy_node(self) -> None:
        self.get_logger().info(f'published {self.published_samples} encoder samples and '
                               f'{self.published_poses} poses in {self.k} steps '
                               f'({self.resends} re-sent steps)')
        if self.settings.pacing == 'realtime':
            self.running = False
            self.pacer.join(1.0)
            with self.ledger_lock:
                self.get_logger().info(self.ledger.summary())
        return super().destroy_node()

    # -- pacing -------------------------------------------------------------------------------
    def _discovered(self) -> bool:
        s = self.settings
        return (self.pub_joints.get_subscription_count() >= s.min_encoder_subscribers
                and all(p.get_subscription_count() >= s.min_pose_subscribers
                        for p in self.pose_publishers)
                and all(self.count_publishers(topics.voltage_topic(w)) >= 1
                        for w in topics.WHEELS)
                and self.count_publishers(topics.OBSERVED) >= s.observers)

    def supervise(self) -> None:
        now = time.monotonic()
        if not self.started:
            if self._discovered() or now - self.created > self.settings.start_timeout:
                self.started = True
                self.last_progress = now
                self.publish_step()
                self.try_advance()
            return
        if not self.finished and now - self.last_progress > self.settings.resend_timeout:
            self.last_progress = now
            self.publish_step(resend=True)

    def realtime_loop(self) -> None:
        """Advance one step per period of wall time, publish every step.

        The clock starts once the controllers are discovered and the observers (the
        launcher's monitor) said they are matched, or after ``start_timeout``, so a slow
        start does not count as the robot standing still.
        """
        def ready() -> bool:        # the observers said they are matched
            return len(self.barrier.acks) >= self.settings.observers
        while self.running and running() and not (self._discovered() and ready()) and \
                time.monotonic() - self.created < self.settings.start_timeout:
            time.sleep(SUPERVISE_PERIOD)
        waited = '' if self._discovered() and ready() else \
            f' after start_timeout ({self.settings.start_timeout} s), not all discovered'
        self.get_logger().info(f'clock started{waited}')
        start = time.monotonic_ns()
        self.publish_step()
        while self.running and running() and not self.finished:
            deadline = start + (self.k + 1) * self.period_ns
            delay = deadline - time.monotonic_ns()
            if delay > 0:
                time.sleep(delay * 1e-9)
            elif -delay > 10 * self.period_ns:
                # More than 10 steps behind the wall clock: let sim time slip rather than
                # integrate a burst the controllers would see as a jump.
                start += -delay
                with self.ledger_lock:
                    self.ledger.slipped(-delay)
            self.advance(self.held['left'], self.held['right'])
            self.publish_step()
            self.flush_delayed()


def main(args: list[str] | None = None) -> int:
    return spin_node(SimPlantNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
