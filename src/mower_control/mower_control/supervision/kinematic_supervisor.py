"""The kinematic controller with every decision around its law, without ROS.

``KinematicSupervisor`` is what the ``kinematic_controller`` node does, minus the messages: the
node unpacks a pose or a reference sample, calls the matching method with the stamp (integer
ns) and the wall-clock time (``time.monotonic()``), publishes the ``Command`` answers and logs
``take_logs()``. The rules (docs/faults.md):

- a pose is tracked against the reference sample of its own stamp, else the newest earlier
  one carried forward by its feed-forward twist (``ReferenceBuffer``, ``reference_ahead``); in
  ``synchronous`` mode (lockstep) a pose waits for its own sample, at most ``sync_timeout``;
- a reference older than the pose by more than ``reference_timeout`` (stamps), no pose for
  ``odom_timeout`` (wall clock), or a non-finite output of the law give zero wheel setpoints;
- a position error beyond ``max_tracking_error`` aborts the mission: zero setpoints from then
  on (latched), and the reason once for the ``mission_aborted`` topic;
- a pose that is not finite, not plausible or stamped backwards is refused and counted; a
  re-sent pose is answered again;
- while a motor controller's e-stop latch holds (``robot_stop``, from their
  ``e_stop_latched`` reports) the robot is stopped: zero setpoints, the law not stepped and
  no abort judged (the reference holds too); on the release the law restarts from the pose,
  as at the start of the mission;
- nothing it can use for ``STALL_S`` (wall clock) is said at WARN, naming what it waits for:
  no pose, no reference, or references none of which is at or before the pose's stamp; when
  the two are stamped by different clocks (one node on ``/clock``, the other on the system
  clock: ``use_sim_time`` differs) it is an ERROR "clock mismatch" naming both stamps;
- a pose whose position standard deviation (its covariance) exceeds ``max_pose_std`` gives
  zero setpoints and restarts the law, until a pose is back under it: the pose estimator has
  dead-reckoned too long (a GNSS outage).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from mower_control.supervision.guards import NON_FINITE_OUTPUT, FeedbackGuard, is_stale
from mower_control.laws.kinematic_controller import KinematicController, KinematicParams
from mower_control.supervision.node_settings import KinematicNodeSettings
from mower_control.paths.references import reference_ahead
from mower_control.supervision.blocks import (ERROR, INFO, OK, STALL_S, WARN, Deferred, Log,
                                              Reference, ReferenceBuffer, RobotStop,
                                              tracking_abort)
from mower_msgs_py.levels import Level

__all__ = ['ERROR', 'OK', 'WARN', 'Command', 'KinematicSupervisor', 'Log', 'STALL_S']

# Poses and references this far apart [s] come from different clocks: simulated time starts
# at 0, the system clock counts from 1970.
CLOCK_MISMATCH_S = 1e6


class Command(NamedTuple):
    """The wheel setpoints for the pose at ``stamp`` [ns], and what observers see of them."""

    stamp: int
    left: float                  # wheel-speed setpoints [rad/s]
    right: float
    linear_speed: float          # body twist they make [m/s, rad/s] (cmd_vel)
    angular_speed: float
    tracking: tuple[float, ...] | None   # the tracking_error channels; None for zero setpoints


def zero(stamp: int) -> Command:
    return Command(stamp, 0.0, 0.0, 0.0, 0.0, None)


class KinematicSupervisor:
    """The kinematic controller and its fail-safe rules (see the module doc)."""

    def __init__(self, law: KinematicParams, settings: KinematicNodeSettings,
                 started: float) -> None:
        self.settings = settings
        self.controller = KinematicController(law)
        self.guard = FeedbackGuard(settings.max_position, 0)
        self.references = ReferenceBuffer()
        self.waiting: Deferred[tuple[float, float, float]] = Deferred()   # a pose (x, y, yaw)
        self.last_odom_ns: int | None = None
        self.last_odom_wall = started
        self.last_command: Command | None = None
        self.odom_lost = False
        self.aborted: str | None = None
        self._abort_to_report: str | None = None
        self.stale_references = 0
        self.reference_stale = False
        self.last_error = (0.0, 0.0, 0.0)
        self.uncertain: float | None = None      # the position std while above the bound
        self.position_std = 0.0
        self.robot_stop = RobotStop()
        self.last_used_wall = started            # the last pose answered (any answer)
        self.newest_pose_ns: int | None = None
        self.newest_reference_ns: int | None = None
        self.stall: str | None = None        # the cause of a stall, once said
        self._logs: list[Log] = []

    def take_logs(self) -> list[Log]:
        logs, self._logs = self._logs, []
        return logs

    def take_abort(self) -> str | None:
        """The reason of an abort not yet reported (once), else None."""
        reason, self._abort_to_report = self._abort_to_report, None
        return reason

    def set_law(self, law: KinematicParams) -> None:
        self.controller.set_params(law)

    # -- inputs -------------------------------------------------------------------------------
    def e_stop_latched(self, wheel: str, latched: bool) -> None:
        """A motor controller reported its e-stop latch."""
        if not self.robot_stop.set(wheel, latched):
            return
        if self.robot_stop.stopped:
            self._logs.append(Log(WARN, 'robot e-stopped (' + ', '.join(
                self.robot_stop.latched_wheels()) + ' latched): zero setpoints, mission '
                'paused'))
        else:
            self.controller.reset()           # resume from the pose, as at the start
            self.last_odom_ns = None
            self._logs.append(Log(INFO, 'e-stop reset: tracking resumes from the pose'))

    def deactivate(self, clock_ns: int) -> list[Command]:
        """The node is deactivated (lifecycle): zero setpoints once, stamped with the newest
        pose's stamp (``clock_ns`` [ns] before any); a pose awaiting its reference is let go
        and the law restarts, so the next activation resumes from the pose, as at the start.
        The references heard are kept."""
        stamp = clock_ns if self.newest_pose_ns is None else self.newest_pose_ns
        if self.waiting.stamp is not None:
            self.waiting.take()
        self.controller.reset()
        self.last_odom_ns = None
        self.last_command = None
        return [zero(stamp)]

    def reference(self, stamp: int, reference: Reference,
                  checked: tuple[float, ...] = ()) -> list[Command]:
        """A reference sample (x, y, yaw, speed, yaw rate); may release the pose awaiting it.
        ``checked``: further values that must be finite (the quaternion it came as)."""
        if not all(math.isfinite(c) for c in (*reference, *checked)):
            self.guard.refused['reference_non_finite'] += 1
            return []
        self.references.add(stamp, reference)
        self.newest_reference_ns = stamp
        if self.waiting.holds(stamp):
            _, pose = self.waiting.take()
            return self._compute(stamp, *pose)
        return []

    def pose(self, stamp: int, x: float, y: float, yaw: float, now: float,
             checked: tuple[float, ...] = (), position_std: float = 0.0) -> list[Command]:
        """A measured pose [m, m, rad]; ``checked``: further values that must be finite and
        plausible (the quaternion it came as); ``position_std`` [m]: its uncertainty (the
        covariance's worst direction, 0 for a pose without one)."""
        if stamp == self.last_odom_ns and self.last_command is not None:
            return [self.last_command]      # a re-sent pose: answer it again
        if self.waiting.holds(stamp):
            return []               # re-sent while its reference is awaited: still waiting
        reason = self.guard.check(stamp, x, y, *checked)
        if reason is not None:
            self._logs.append(Log(WARN, f'pose refused ({reason}): ({x!r}, {y!r}), stamp '
                                        f'{stamp}', repeats='refused'))
            return []
        self.last_odom_wall = now
        self.odom_lost = False
        self.newest_pose_ns = stamp
        self.position_std = position_std
        if self.settings.synchronous and stamp not in self.references:
            self.waiting.hold(stamp, (x, y, yaw), now)
            return []
        return self._compute(stamp, x, y, yaw)

    def _too_uncertain(self, stamp: int) -> bool:
        """The pose's uncertainty against ``max_pose_std``: log the change either way."""
        bound = self.settings.max_pose_std
        std = self.position_std
        if bound > 0.0 and not std <= bound:           # a NaN covariance is no certainty
            if self.uncertain is None:
                self._logs.append(Log(ERROR, f'pose uncertain ({std:.3f} m > max_pose_std '
                                             f'{bound} m): zero setpoints'))
            self.uncertain = std
            return True
        if self.uncertain is not None:
            self._logs.append(Log(INFO, f'pose certain again ({std:.3f} m): tracking resumes'))
            self.uncertain = None
        return False

    def stalled(self, now: float) -> tuple[Level, str] | None:
        """``(level, what it waits for)`` if no pose was answered for ``STALL_S``."""
        if now - self.last_used_wall <= STALL_S or self.odom_lost:
            return None                      # working, or said already ("no pose")
        pose, ref = self.newest_pose_ns, self.newest_reference_ns
        if pose is None:
            return WARN, f'waiting for poses on odom: none in {now - self.last_used_wall:.0f} s'
        if ref is None:
            return WARN, 'waiting for the reference on reference: none received'
        if abs(ref - pose) * 1e-9 > CLOCK_MISMATCH_S:
            return ERROR, (f'clock mismatch: poses stamped t = {pose * 1e-9:.2f} s, references '
                           f't = {ref * 1e-9:.2f} s: one node runs on /clock and the other on '
                           'the system clock; give every node the same use_sim_time')
        return WARN, (f'no reference at or before the poses (pose t = {pose * 1e-9:.3f} s, '
                      f'newest reference t = {ref * 1e-9:.3f} s): nothing tracked')

    def watchdog(self, now: float, clock_ns: int) -> list[Command]:
        """Wall-clock checks: a pose waited too long for its reference; no pose for
        ``odom_timeout``; nothing usable for ``STALL_S`` (said once)."""
        out: list[Command] = []
        stall = self.stalled(now)
        cause = None if stall is None else stall[1].split(':')[0]   # its figures change
        if stall is not None and cause != self.stall:
            self._logs.append(Log(stall[0], stall[1]))
        elif cause is None and self.stall is not None:
            self._logs.append(Log(INFO, 'tracking: inputs usable again'))
        self.stall = cause
        if self.waiting.expired(now, self.settings.sync_timeout):
            stamp, pose = self.waiting.take()
            self._logs.append(Log(WARN, f'reference for t = {stamp * 1e-9:.3f} s did not '
                                        'arrive; using the newest'))
            out += self._compute(stamp, *pose)
        if not self.odom_lost and self.last_odom_ns is not None and \
                is_stale(int((now - self.last_odom_wall) * 1e9), self.settings.odom_timeout):
            self.odom_lost = True
            self._logs.append(Log(ERROR, f'no pose for {self.settings.odom_timeout} s: zero '
                                         'setpoints'))
            out.append(self._answer(zero(clock_ns)))
            self.controller.reset()
            self.last_odom_ns = None
        return out

    # -- the law ------------------------------------------------------------------------------
    def _answer(self, command: Command) -> Command:
        self.last_command = command
        self.last_used_wall = self.last_odom_wall
        return command

    def _compute(self, stamp: int, x: float, y: float, yaw: float) -> list[Command]:
        found = self.references.for_pose(stamp)
        if found is None:
            return []                        # no reference yet: nothing to track
        ref_ns, ref = found
        if self.aborted or self.robot_stop.stopped:
            return [self._answer(zero(stamp))]
        if self._too_uncertain(stamp):
            self.controller.reset()
            self.last_odom_ns = None
            return [self._answer(zero(stamp))]
        if is_stale(stamp - ref_ns, self.settings.reference_timeout):
            self.stale_references += 1
            self.reference_stale = True
            self._logs.append(Log(WARN, 'reference stale: zero setpoints', repeats='stale'))
            return [self._answer(zero(stamp))]
        self.reference_stale = False
        dt = 0.0 if self.last_odom_ns is None else (stamp - self.last_odom_ns) * 1e-9
        self.last_odom_ns = stamp
        # The reference at the pose's time: the matching sample (lockstep), else the newest
        # earlier one carried forward by its feed-forward twist.
        x_ref, y_ref, yaw_ref = reference_ahead(*ref, (stamp - ref_ns) * 1e-9)
        out = self.controller.step(x, y, yaw, x_ref, y_ref, yaw_ref, ref[3], dt)
        self.last_error = (out.x_error, out.y_error, out.heading_error)
        reason = tracking_abort(out.x_error, out.y_error, self.settings.max_tracking_error)
        if reason is not None:
            self.aborted = self._abort_to_report = f'{reason} at t = {stamp * 1e-9:.2f} s'
            self._logs.append(Log(ERROR, f'mission aborted: {self.aborted}'))
            return [self._answer(zero(stamp))]
        if not all(math.isfinite(c) for c in out):
            self.guard.refused[NON_FINITE_OUTPUT] += 1
            self.controller.reset()
            return [self._answer(zero(stamp))]
        v, omega = out.linear_speed, out.angular_speed
        return [self._answer(Command(
            stamp, out.left_setpoint, out.right_setpoint, v, omega,
            (out.x_error, out.y_error, out.heading_error, out.desired_heading,
             out.desired_heading_rate, v, omega, out.limit_scale, x, y)))]

    # -- diagnostics --------------------------------------------------------------------------
    def status(self, now: float) -> tuple[Level, str, dict[str, float | int | str]]:
        """``(level, message, values)``; level is OK, WARN or ERROR, the worst that holds."""
        level, message = OK, 'tracking'
        if self.guard.refused_total:
            level, message = WARN, 'inputs refused'
        if self.reference_stale:
            level, message = WARN, 'reference stale: zero setpoints'
        if self.uncertain is not None:
            level, message = ERROR, (f'pose uncertain ({self.uncertain:.3f} m > '
                                     f'{self.settings.max_pose_std} m): zero setpoints')
        if self.odom_lost:
            level, message = ERROR, 'no pose: zero setpoints'
        stall = self.stalled(now)
        if stall is not None:
            level, message = stall
        if self.robot_stop.stopped:
            level, message = WARN, 'robot e-stopped: zero setpoints, mission paused'
        if self.aborted:
            level, message = ERROR, f'mission aborted: {self.aborted}'
        values: dict[str, float | int | str] = {
            'input_age_s': now - self.last_odom_wall,
            'x_error_m': self.last_error[0], 'y_error_m': self.last_error[1],
            'heading_error_rad': self.last_error[2],
            'stale_references': self.stale_references, 'pose_std_m': self.position_std,
            'e_stop': 'paused' if self.robot_stop.stopped else 'clear',
            'refused_total': self.guard.refused_total}
        for reason, count in self.guard.refused.items():
            values[f'refused_{reason}'] = count
        return level, message, values
