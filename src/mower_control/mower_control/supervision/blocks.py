"""What the controller nodes decide besides their laws (no rclpy; stamps in integer ns).

A node unpacks a message, asks these classes what to do, steps its law and packs the result:

- ``SetpointSchedule`` (motor controller): which wheel setpoint an encoder sample uses, whether
  it is stale, and in lockstep whether the one it needs is in yet.
- ``EStopLatch`` (motor controller): an asserted e-stop latches until it is released *and*
  reset.
- ``RobotStop`` (all three controllers and the trajectory publisher): the latches the motor
  controllers report; the robot is stopped, and the mission paused, while any one is latched.
- ``ReferenceBuffer`` (kinematic controller): which reference sample a pose is tracked against.
- ``Deferred`` (both): one input held back in lockstep until what it needs arrives, or until a
  wall-clock timeout.
- ``tracking_abort`` (kinematic controller): the mission-abort rule.

``motor_supervisor.MotorSupervisor`` and ``kinematic_supervisor.KinematicSupervisor`` combine
them with the laws into all that the two controller nodes decide.

Input checks (finite, plausible, in order) are in ``guards.py``; the plant's lockstep barrier
is ``mower_sim/plant/lockstep.py``.
"""

from __future__ import annotations

import math
from typing import Generic, NamedTuple, TypeVar

from mower_control.supervision.guards import is_stale
from mower_msgs_py.levels import Level

T = TypeVar('T')

# Levels of a supervisor's status and of its log lines (a line at OK is logged as info).
OK, WARN, ERROR = Level.OK, Level.WARN, Level.ERROR
INFO = Level.OK
# Wall time [s] without a usable input after which a controller says what it waits for.
STALL_S = 2.0


class Log(NamedTuple):
    """A line a supervisor wants logged (the node logs them after publishing)."""

    level: Level           # INFO (= OK), WARN or ERROR
    text: str
    repeats: str = ''      # may repeat every step: the node logs one of this kind a second


class SetpointChoice(NamedTuple):
    """The setpoint an encoder sample is answered with."""

    value: float           # [rad/s]; 0 before the first setpoint (hold the wheel at rest)
    stamp: int | None      # its stamp [ns]; None before the first setpoint
    stale: bool            # older than the timeout: answer 0 V instead


class SetpointSchedule:
    """The newest wheel setpoints of one motor controller, and which one a sample uses.

    A setpoint computed from the pose of kinematic tick k acts from the next motor step on: a
    sample uses the newest setpoint stamped strictly before it, as the offline simulator does.

    Parameters
    ----------
    motor_period_ns, kinematic_period_ns : int
        Periods of the encoder samples and of the kinematic ticks [ns].
    """

    KEEP = 4    # setpoints held: more than the kinematic ticks a sample can lag in lockstep

    def __init__(self, motor_period_ns: int, kinematic_period_ns: int) -> None:
        self.motor_period_ns = motor_period_ns
        self.kinematic_period_ns = kinematic_period_ns
        self._held: list[tuple[int, float]] = []      # (stamp, rad/s), oldest first

    @property
    def received(self) -> bool:
        """True once any setpoint arrived."""
        return bool(self._held)

    def add(self, stamp: int, value: float) -> None:
        self._held.append((stamp, value))
        del self._held[:-self.KEEP]

    def due_in(self, stamp: int) -> bool:
        """Lockstep: True unless the sample at ``stamp`` needs a setpoint not received yet
        (the one of the kinematic tick one motor period back)."""
        due = stamp - self.motor_period_ns
        if due < 0 or due % self.kinematic_period_ns != 0:
            return True
        return any(s == due for s, _ in self._held)

    def for_sample(self, stamp: int, timeout_s: float) -> SetpointChoice:
        """The setpoint of the sample at ``stamp``; stale if older than ``timeout_s``
        (0 = never stale)."""
        value, at = 0.0, None
        for s, v in self._held:
            if s < stamp:
                value, at = v, s
        stale = at is not None and is_stale(stamp - at, timeout_s)
        return SetpointChoice(value, at, stale)


class EStopLatch:
    """An e-stop that latches: asserting it stops the wheel until it is released and reset."""

    def __init__(self) -> None:
        self.asserted = False
        self.latched = False

    def set(self, asserted: bool) -> bool:
        """The e-stop input changed; True if this latched it (it was not latched before)."""
        self.asserted = asserted
        if asserted and not self.latched:
            self.latched = True
            return True
        return False

    def reset(self) -> tuple[bool, str]:
        """A reset request: ``(success, message)``. Refused while still asserted; releases the
        latch otherwise (``latched`` is then False)."""
        if self.asserted:
            return False, 'e_stop is still asserted: release it (publish false) first'
        if not self.latched:
            return True, 'no e-stop latched'
        self.latched = False
        return True, 'e-stop reset'


class RobotStop:
    """The e-stop latches of the robot's motor controllers, as each reports it on
    ``<wheel>_wheel/e_stop_latched``. The robot is stopped while any one is latched: the
    trajectory publisher holds the reference, the kinematic controller sends zero setpoints,
    and a motor controller refuses to reset its own latch alone. A wheel never heard from
    counts as not latched (a controller not started yet stops nothing)."""

    def __init__(self) -> None:
        self._latched: dict[str, bool] = {}

    def set(self, wheel: str, latched: bool) -> bool:
        """A wheel reported its latch; True if this changed whether the robot is stopped."""
        before = self.stopped
        self._latched[wheel] = latched
        return self.stopped != before

    @property
    def stopped(self) -> bool:
        return any(self._latched.values())

    def latched_wheels(self) -> list[str]:
        return sorted(w for w, latched in self._latched.items() if latched)


# A reference sample: x [m], y [m], yaw [rad], speed [m/s], yaw rate [rad/s].
Reference = tuple[float, float, float, float, float]


class ReferenceBuffer:
    """The newest reference samples by stamp, and which one a pose is tracked against."""

    KEEP = 64   # 0.64 s at 100 Hz: a pose is never that much older than the reference

    def __init__(self) -> None:
        self._by_stamp: dict[int, Reference] = {}

    def __contains__(self, stamp: int) -> bool:
        return stamp in self._by_stamp

    def __len__(self) -> int:
        return len(self._by_stamp)

    def add(self, stamp: int, reference: Reference) -> None:
        self._by_stamp[stamp] = reference
        if len(self._by_stamp) > self.KEEP:
            del self._by_stamp[min(self._by_stamp)]

    def for_pose(self, stamp: int) -> tuple[int, Reference] | None:
        """The sample stamped ``stamp`` if held, else the newest earlier one; None if there is
        none (nothing to track yet)."""
        if stamp in self._by_stamp:
            return stamp, self._by_stamp[stamp]
        older = [s for s in self._by_stamp if s <= stamp]
        if not older:
            return None
        newest = max(older)
        return newest, self._by_stamp[newest]


class Deferred(Generic[T]):
    """At most one input held back (lockstep) until what it needs arrives.

    ``since`` is a wall-clock time [s] (``time.monotonic()``): a held input that waited longer
    than the node's ``sync_timeout`` is used with what there is.
    """

    def __init__(self) -> None:
        self._held: tuple[int, T, float] | None = None

    def hold(self, stamp: int, payload: T, since: float) -> None:
        self._held = (stamp, payload, since)

    @property
    def stamp(self) -> int | None:
        """Stamp of the held input, None if none is held."""
        return None if self._held is None else self._held[0]

    def holds(self, stamp: int) -> bool:
        """True if the input stamped ``stamp`` is the one held."""
        return self._held is not None and self._held[0] == stamp

    def expired(self, now: float, timeout_s: float) -> bool:
        return self._held is not None and now - self._held[2] > timeout_s

    def take(self) -> tuple[int, T]:
        """Release the held input: ``(stamp, payload)`` (one must be held)."""
        if self._held is None:
            raise LookupError('no input is held')
        stamp, payload, _ = self._held
        self._held = None
        return stamp, payload


def tracking_abort(x_error: float, y_error: float, limit: float) -> str | None:
    """The reason to abort the mission, or None: the position error [m] beyond ``limit`` [m]
    (0 = never abort)."""
    error = math.hypot(x_error, y_error)
    if limit > 0.0 and error > limit:
        return f'position error {error:.3f} m beyond max_tracking_error = {limit} m'
    return None
