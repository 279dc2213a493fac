"""Mission time: the clock, less the time the robot stood e-stopped (no rclpy here).

The trajectory publisher samples its path at mission time. While the robot is stopped (a motor
controller's e-stop latch, ``supervision.blocks.RobotStop``) mission time stands still, so the
reference holds where the robot was stopped instead of running away from it. On the reset the
mission resumes at the point of the path nearest the robot (``resume_time``): the robot coasted a
little past the held reference after its motors went to 0 V, and a reference behind it would point
the desired heading of (30) backwards and turn the robot round. It resumes at the path's speed
there, as the mission starts (the detour starts at its stripe speed from rest), so a reset asks for
no more than a start: the wheel setpoints' rate bound (``setpoint_rate_limit``) and the voltage
clamp act as they do at the start.

Never stopped, mission time is the clock's time itself, to the nanosecond (a lockstep run
samples exactly the offline simulator's times).
"""

from __future__ import annotations

import math

import numpy as np

from mower_control.paths.references import ReferencePath, reference_at


class MissionClock:
    """Mission time [ns] from the clock time [ns], standing while the robot is stopped."""

    def __init__(self) -> None:
        self.lost_ns = 0                    # clock time not counted (the stops)
        self.stopped_at: int | None = None  # mission time while stopped [ns]
        self.stops = 0

    def stop(self, clock_ns: int) -> None:
        """The robot stopped at clock time ``clock_ns``: mission time stands from now."""
        if self.stopped_at is None:
            self.stopped_at = self.at(clock_ns)
            self.stops += 1

    def resume(self, clock_ns: int, mission_ns: int | None = None) -> None:
        """The robot's stop was reset at ``clock_ns``; the mission goes on from
        ``mission_ns`` (default: where it stopped)."""
        if self.stopped_at is None:
            return
        start = self.stopped_at if mission_ns is None else mission_ns
        self.lost_ns = clock_ns - start
        self.stopped_at = None

    @property
    def stopped(self) -> bool:
        return self.stopped_at is not None

    def at(self, clock_ns: int) -> int:
        """Mission time [ns] at clock time ``clock_ns``."""
        if self.stopped_at is not None:
            return self.stopped_at
        return clock_ns - self.lost_ns


def resume_time(path: ReferencePath, stopped_at: float, x: float, y: float, window: float,
                step: float = 0.01) -> float:
    """The mission time [s] in ``[stopped_at, stopped_at + window]`` whose reference point is
    nearest the robot at ``(x, y)`` [m], sampled every ``step`` [s] (the first of equals:
    a robot that has not moved resumes where it stopped)."""
    end = min(stopped_at + window, path.duration) if math.isfinite(path.duration) else \
        stopped_at + window
    times = stopped_at + step * np.arange(int(max(end - stopped_at, 0.0) / step) + 1)
    best, best_d = stopped_at, math.inf
    for t in times:
        r = reference_at(path.segments, path.phases, float(t))
        d = math.hypot(r.x - x, r.y - y)
        if d < best_d:
            best, best_d = float(t), d
    return best
