"""One wheel's speed controller with every decision around its law, without ROS.

``MotorSupervisor`` is what the ``motor_controller`` node does, minus the messages: the node
unpacks an input, calls the matching method with the stamp (integer ns) and the wall-clock time
(``time.monotonic()``), and publishes the ``Voltage`` answers it gets back, then logs
``take_logs()``. The rules (docs/faults.md):

- a sample uses the newest setpoint stamped strictly before it (``SetpointSchedule``); in
  ``synchronous`` mode (lockstep) a sample whose setpoint is due waits for it, at most
  ``sync_timeout``;
- the voltage is clamped by the law; a setpoint older than ``setpoint_timeout`` (stamps) or a
  latched e-stop gives exactly 0 V;
- the e-stop is the robot's: a reset of this wheel alone (``~/reset_e_stop``) is refused while
  the other wheel's latch holds (``peer_latched``), since one wheel driven against one held
  at 0 V turns the robot on the spot; the robot's reset (``e_stop_reset``) resets both;
- no encoder sample for ``feedback_timeout`` (wall clock) gives 0 V and restarts the observer
  when samples resume;
- a sample that is not finite, not plausible, stamped backwards or after a long gap is refused
  and counted, and the last safe output is repeated; a re-sent sample is answered again;
- a non-finite output of the law is never published (0 V instead, counted);
- no encoder sample, or no setpoint, for ``STALL_S`` from the start is said at WARN, naming the
  topic it waits for (a graph without a driver, a kinematic controller not running).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from mower_control.supervision.guards import (DT_TOO_LONG, IMPLAUSIBLE, NON_FINITE,
                                              NON_FINITE_OUTPUT, FeedbackGuard, is_stale)
from mower_control.supervision.node_settings import MotorNodeSettings
from mower_control.laws.speed_controller import (SpeedController, SpeedControllerParams,
                                                 SpeedOutputs)
from mower_control.supervision.blocks import (ERROR, INFO, OK, STALL_S, WARN, Deferred, EStopLatch,
                                              Log, RobotStop, SetpointSchedule)
from mower_msgs_py.levels import Level

__all__ = ['ERROR', 'INFO', 'OK', 'WARN', 'Answer', 'Log', 'MotorSupervisor', 'SAFE', 'Voltage']


class Answer(NamedTuple):
    """An answered encoder sample: what the observers see of it."""

    setpoint: float        # the raw wheel setpoint used [rad/s]
    speed: float           # the measured speed [rad/s]
    law: SpeedOutputs      # the law's outputs (all 0 for a 0 V answer)


SAFE = Answer(0.0, 0.0, SpeedOutputs(*(0.0,) * len(SpeedOutputs._fields)))


class Voltage(NamedTuple):
    """A voltage for the motor driver, stamped with the sample it answers [ns]."""

    stamp: int
    answer: Answer | None  # None: an unsolicited 0 V (an e-stop, no encoder samples)

    @property
    def volts(self) -> float:
        return 0.0 if self.answer is None else self.answer.law.voltage


class MotorSupervisor:
    """The speed controller of one wheel and its fail-safe rules (see the module doc)."""

    def __init__(self, law: SpeedControllerParams, settings: MotorNodeSettings,
                 started: float) -> None:
        self.settings = settings
        self.controller = SpeedController(law, setpoint_period=1.0 / settings.kinematic_rate)
        motor_period_ns = int(round(1e9 / settings.motor_rate))
        self.guard = FeedbackGuard(settings.max_plausible_speed,
                                   int(settings.max_gap_periods * motor_period_ns))
        self.setpoints = SetpointSchedule(motor_period_ns,
                                          int(round(1e9 / settings.kinematic_rate)))
        self.waiting: Deferred[float] = Deferred()     # a sample (its speed) awaiting a setpoint
        self.e_stop = EStopLatch()
        self.peers = RobotStop()           # the other wheels' latches, as they report them
        self.last_feedback_ns: int | None = None   # stamp of the last sample answered
        self.last_feedback_wall = started        # wall time of the last sample [s]
        self.last_answer: Answer | None = None
        self.feedback_lost = False
        self.setpoint_stale = False      # the newest sample's setpoint was stale
        self.stale_setpoints = 0         # samples answered with 0 V for a stale setpoint
        self.saturated = 0
        self.answered = 0
        self.started = started
        self.heard = False               # any encoder sample received
        self.stall: str | None = None    # what it waits for, once said
        self._logs: list[Log] = []

    def take_logs(self) -> list[Log]:
        logs, self._logs = self._logs, []
        return logs

    def _log(self, level: Level, text: str, repeats: str = '') -> None:
        self._logs.append(Log(level, text, repeats))

    def set_law(self, law: SpeedControllerParams) -> None:
        """New law parameters (validated); the observer state is kept."""
        self.controller.set_params(law)

    # -- inputs -------------------------------------------------------------------------------
    def refuse(self, reason: str) -> None:
        """Count an input the node could not even unpack (``missing_joint``, ...)."""
        self.guard.refused[reason] += 1

    def setpoint(self, stamp: int, value: float | None) -> list[Voltage]:
        """A wheel setpoint [rad/s] (None: the message had no value for this wheel)."""
        if value is None or not math.isfinite(value):
            self.refuse('setpoint_non_finite' if value is not None else 'setpoint_missing_joint')
            return []
        self.setpoints.add(stamp, value)
        held = self.waiting.stamp
        if held is not None and self.setpoints.due_in(held):
            return self._compute(*self.waiting.take())   # the sample it was awaited by
        return []

    def sample(self, stamp: int, speed: float, now: float) -> list[Voltage]:
        """An encoder sample: wheel speed [rad/s] at ``stamp``."""
        if stamp == self.last_feedback_ns and self.last_answer is not None:
            return [Voltage(stamp, self.last_answer)]    # a re-sent sample: answer it again
        if self.waiting.holds(stamp):
            return []               # re-sent while its setpoint is awaited: still waiting
        self.heard = True
        reason = self.guard.check(stamp, speed)
        if reason is not None:
            self._log(WARN, f'encoder sample refused ({reason}): speed {speed!r}, stamp '
                            f'{stamp}; last safe output kept', repeats='refused')
            if reason == DT_TOO_LONG:
                self.restart()
            elif reason in (NON_FINITE, IMPLAUSIBLE) and self.last_answer is not None:
                return [Voltage(stamp, self.last_answer)]   # the driver needs an answer
            return []
        self.last_feedback_wall = now
        if self.feedback_lost:
            self.feedback_lost = False
            self._log(INFO, 'encoder samples resumed: observer restarted')
        if self.settings.synchronous and not self.setpoints.due_in(stamp):
            self.waiting.hold(stamp, speed, now)
            return []
        return self._compute(stamp, speed)

    def assert_e_stop(self, asserted: bool) -> list[Voltage]:
        """The e-stop input; asserting it latches and sends 0 V at once."""
        if self.e_stop.set(asserted):
            self._log(ERROR, 'e-stop asserted: 0 V until reset')
            return [Voltage(self.last_feedback_ns or 0, None)]
        return []

    def peer_latched(self, wheel: str, latched: bool) -> None:
        """Another wheel's controller reported its e-stop latch."""
        self.peers.set(wheel, latched)

    def reset_e_stop(self, robot_wide: bool = False) -> tuple[bool, str]:
        """A reset request: ``(success, message)``; control resumes once released.
        ``robot_wide``: the robot's reset, which every motor controller receives at once;
        otherwise this wheel's alone, refused while another wheel's latch holds."""
        was_latched = self.e_stop.latched
        others = self.peers.latched_wheels()
        if was_latched and others and not robot_wide:
            reason = (f'the {" and ".join(others)} wheel\'s e-stop is latched too: resetting '
                      'one wheel would turn the robot on the spot; reset the robot with '
                      'e_stop_reset')
            self._log(WARN, f'e-stop reset refused: {reason}')
            return False, reason
        result = self.e_stop.reset()
        if was_latched and not self.e_stop.latched:
            self.restart()
            self._log(INFO, 'e-stop reset: control resumes')
        return result

    def watchdog(self, now: float, clock_ns: int) -> list[Voltage]:
        """Wall-clock checks (the node calls it every 10 ms): a sample waited too long for
        its setpoint; no encoder sample for ``feedback_timeout``."""
        out: list[Voltage] = []
        stall = self.stalled(now)
        if stall is not None and stall != self.stall:
            self._log(WARN, stall)
        self.stall = stall
        if self.waiting.expired(now, self.settings.sync_timeout):
            stamp, speed = self.waiting.take()
            self._log(WARN, f'setpoint for t = {stamp * 1e-9:.3f} s did not arrive; using the '
                            'newest')
            out += self._compute(stamp, speed)
        if not self.feedback_lost and self.last_answer is not None and \
                is_stale(int((now - self.last_feedback_wall) * 1e9),
                         self.settings.feedback_timeout):
            self.feedback_lost = True
            self._log(ERROR, f'no encoder sample for {self.settings.feedback_timeout} s: 0 V')
            self.restart()
            out.append(Voltage(clock_ns, None))
        return out

    # -- the law ------------------------------------------------------------------------------
    def deactivate(self, clock_ns: int) -> list[Voltage]:
        """The node is deactivated (lifecycle): exactly 0 V once, unsolicited, stamped with
        the newest sample's stamp (``clock_ns`` [ns] before any); a sample awaiting its
        setpoint is let go and the law restarts, so the next activation starts from rest as
        a mission does. The setpoints heard are kept."""
        stamp = clock_ns if self.last_feedback_ns is None else self.last_feedback_ns
        if self.waiting.stamp is not None:
            self.waiting.take()
        self.restart()
        return [Voltage(stamp, None)]

    def restart(self) -> None:
        """Forget the observer, filter and last stamp: the next sample starts afresh."""
        self.controller.reset()
        self.guard.restart()
        self.last_feedback_ns = None
        self.last_answer = None

    def _compute(self, stamp: int, speed: float) -> list[Voltage]:
        if self.e_stop.latched:
            return self._answer_safe(stamp)
        setpoint, _, stale = self.setpoints.for_sample(stamp, self.settings.setpoint_timeout)
        if stale:
            self.stale_setpoints += 1
            self.setpoint_stale = True
            self._log(WARN, 'setpoint stale: 0 V', repeats='stale')
            return self._answer_safe(stamp)
        self.setpoint_stale = False
        dt = 0.0 if self.last_feedback_ns is None else (stamp - self.last_feedback_ns) * 1e-9
        law = self.controller.step(setpoint, speed, 0.0, dt)
        if not all(math.isfinite(v) for v in law):
            self.guard.refused[NON_FINITE_OUTPUT] += 1
            self._log(ERROR, f'law produced {law.voltage!r} V: 0 V, observer restarted')
            self.restart()
            return self._answer_safe(stamp)
        self.last_feedback_ns = stamp
        self.last_answer = Answer(setpoint, speed, law)
        self.answered += 1
        if abs(law.command_voltage) > abs(law.voltage):           # the clamp bound
            self.saturated += 1
        return [Voltage(stamp, self.last_answer)]

    def _answer_safe(self, stamp: int) -> list[Voltage]:
        """Answer the sample at ``stamp`` with exactly 0 V; the law restarts afterwards."""
        self.controller.reset()
        self.last_feedback_ns = stamp
        self.last_answer = SAFE
        return [Voltage(stamp, SAFE)]

    # -- diagnostics --------------------------------------------------------------------------
    def stalled(self, now: float) -> str | None:
        """What the controller waits for, if it has had nothing to use for ``STALL_S``."""
        if now - self.started <= STALL_S:
            return None
        if not self.heard:
            return 'waiting for encoder samples on joint_states: none received (no driver?)'
        if not self.setpoints.received:
            return ('no wheel setpoint received on wheel_speed_setpoints: the wheel is held at '
                    'rest')
        return None

    def status(self, now: float) -> tuple[Level, str, dict[str, float | int | str]]:
        """``(level, message, values)``; level is OK, WARN or ERROR, the worst that holds."""
        level, message = OK, 'running'
        if self.guard.refused_total:
            level, message = WARN, 'inputs refused'
        stall = self.stalled(now)
        if stall is not None:
            level, message = WARN, stall
        if self.setpoint_stale:
            level, message = WARN, 'setpoint stale: 0 V'
        if self.feedback_lost:
            level, message = ERROR, 'no encoder samples: 0 V'
        if self.e_stop.latched:
            level, message = ERROR, 'e-stop latched: 0 V'
        law = (self.last_answer or SAFE).law
        values: dict[str, float | int | str] = {
            'input_age_s': now - self.last_feedback_wall,
            'saturation_fraction': self.saturated / max(self.answered, 1),
            'disturbance_estimate_rad_s3': law.disturbance_estimate, 'voltage_V': law.voltage,
            'stale_setpoints': self.stale_setpoints,
            'refused_total': self.guard.refused_total,
            'e_stop': 'latched' if self.e_stop.latched else 'clear'}
        for reason, count in self.guard.refused.items():
            values[f'refused_{reason}'] = count
        return level, message, values
