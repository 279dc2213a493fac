"""Time-parameterised references: the paper's circle (43) and the detour mowing path.

A path is a table of segments (straight lines and circular arcs, joined with continuous
position and heading) plus a speed profile made of phases of constant acceleration, so the
reference is continuous in pose, heading and speed, and its speed changes with bounded
acceleration. ``reference_at`` evaluates both tables at a time ``t`` in closed form.

Segment rows: ``[s_start, length, x0, y0, yaw0, curvature]`` (m, m, m, m, rad, 1/m).
Phase rows: ``[t_start, s_start, speed, acceleration]`` (s, m, m/s, m/s^2); the last phase
has speed and acceleration 0 (the mission is complete and the reference holds still).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mower_control._jit import kernel
from mower_control import robot
from mower_control.errors import PathError
from mower_control.parameters import check_fields, group, spec


@dataclass(frozen=True)
class CircleParams:
    """The circle of eq. (43): ``x = cx + r sin(w t)``, ``y = cy + r cos(w t)`` (clockwise).

    The paper's text says the centre is (0, 0); (43) puts it at (1, 1)
    (docs/paper_notes.md M10).
    """

    center_x: float = spec(1.0, unit='m', low=-1e4, high=1e4, description='Centre x.')
    center_y: float = spec(1.0, unit='m', low=-1e4, high=1e4, description='Centre y.')
    radius: float = spec(1.0, unit='m', low=1e-3, high=1e4, description='Radius r.')
    angular_rate: float = spec(0.1, unit='rad/s', low=1e-6, high=100.0,
                               description='w: angle swept per second (speed = w r).')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class DetourParams:
    """Boustrophedon ("detour") path over a rectangular lawn (Section IV-C, Fig. 15).

    Lanes of ``lawn_length`` run along ``lane_heading``, the first from the start point; each
    next lane lies ``2 * turn_radius`` further across the lawn (to the left or right of the
    first lane) and is reached by a half circle of ``turn_radius``. As many lanes are laid as
    fit between ``edge_margin`` from both long edges of a lawn ``lawn_width`` wide whose
    first edge lies ``edge_margin`` behind the first lane.
    """

    lawn_length: float = spec(10.0, unit='m', low=1e-3, high=1e4,
                              description='Length of each lane (lawn extent along the lanes).')
    lawn_width: float = spec(6.0, unit='m', low=1e-3, high=1e4,
                             description='Lawn extent across the lanes.')
    edge_margin: float = spec(1.0, unit='m', low=0.0, high=1e4,
                              description='Distance of the outer lanes from the long edges.')
    start_x: float = spec(0.0, unit='m', low=-1e4, high=1e4, description='Start of lane 1, x.')
    start_y: float = spec(1.0, unit='m', low=-1e4, high=1e4, description='Start of lane 1, y.')
    lane_heading: float = spec(0.0, unit='rad', low=-2 * math.pi, high=2 * math.pi,
                               description='Direction of the first lane (stripe angle).')
    turn_side: str = spec('left', unit='-', choices=('left', 'right'),
                          description='Side of the first lane on which the next lanes lie.')
    turn_radius: float = spec(0.5, unit='m', low=1e-3, high=1e3,
                              description='Radius of the half-circle turns (lane spacing is '
                                          'twice this); at least half the track width.')
    line_speed: float = spec(0.1, unit='m/s', low=1e-6, high=10.0,
                             description='Speed along the lanes.')
    turn_speed: float = spec(0.01, unit='m/s', low=1e-6, high=10.0,
                             description='Speed along the turns (the paper: "app. 0.01").')
    max_acceleration: float = spec(0.05, unit='m/s^2', low=0.0, high=100.0,
                                   description='Bound of the reference acceleration; 0 = '
                                               'speed steps as in the paper.')

    def __post_init__(self) -> None:
        check_fields(self)
        if self.lawn_width < 2.0 * self.edge_margin:
            raise PathError(f'detour.lawn_width = {self.lawn_width} m is too small for one lane'
                            f': it must be at least 2 * edge_margin = {2 * self.edge_margin} m')

    @property
    def lane_count(self) -> int:
        """Number of lanes that fit across the lawn."""
        return int(math.floor((self.lawn_width - 2.0 * self.edge_margin)
                              / (2.0 * self.turn_radius) + 1e-9)) + 1


@dataclass(frozen=True)
class TrajectoryParams:
    """Which reference to follow, and its shape."""

    path: str = spec('detour', unit='-', choices=('circle', 'detour'),
                     description='The reference: the circle (43) or the detour lawn path.')
    circle: CircleParams = group(CircleParams, description='Circle of eq. (43).')
    detour: DetourParams = group(DetourParams, description='Detour mowing path.')
    track_width: float = robot.track_width()      # checks the turns

    def __post_init__(self) -> None:
        check_fields(self)
        if self.path == 'detour' and self.detour.turn_radius < 0.5 * self.track_width:
            raise PathError(f'detour.turn_radius = {self.detour.turn_radius} m is below half '
                            f'the track width ({0.5 * self.track_width} m): the inner wheel '
                            'would have to turn backwards')


class ReferenceSample(NamedTuple):
    """The reference at one time: what ``reference_at`` returns."""

    x: float               # [m]
    y: float               # [m]
    yaw: float             # path heading [rad]
    speed: float           # along the path [m/s]
    yaw_rate: float        # speed * curvature [rad/s]
    acceleration: float    # along the path [m/s^2]


class Path(NamedTuple):
    """A built reference: segment and phase tables (see the module docstring)."""

    segments: np.ndarray
    phases: np.ndarray

    @property
    def duration(self) -> float:
        """Time at which the reference comes to rest at the end [s] (inf for the circle)."""
        return float(self.phases[-1, 0])

    @property
    def event_times(self) -> np.ndarray:
        """Times [s] where the reference's curvature or acceleration changes (finite ones)."""
        starts = self.segments[:, 0]
        times = [float(p[0]) for p in self.phases if np.isfinite(p[0])]
        # Segment junctions fall inside phases: find when the reference passes each.
        for s_junction in starts[1:]:
            i = int(np.searchsorted(self.phases[:, 1], s_junction, side='right')) - 1
            t0, s0, v0, a = self.phases[i]
            ds = s_junction - s0
            if a == 0.0:
                dt = ds / v0 if v0 > 0 else 0.0
            else:
                dt = (-v0 + np.sqrt(max(0.0, v0 * v0 + 2.0 * a * ds))) / a
            times.append(float(t0 + dt))
        return np.unique(np.round(np.array(times), 9))

    @property
    def length(self) -> float:
        """Path length [m]."""
        return float(self.segments[-1, 0] + self.segments[-1, 1])


def build_path(params: TrajectoryParams) -> Path:
    """Build the reference selected by ``params``."""
    if params.path == 'circle':
        return circle_path(params.circle)
    return detour_path(params.detour)


def circle_path(c: CircleParams) -> Path:
    """The circle (43) as one endless clockwise arc at constant speed."""
    segments = np.array([[0.0, math.inf, c.center_x, c.center_y + c.radius, 0.0,
                          -1.0 / c.radius]])
    phases = np.array([[0.0, 0.0, c.angular_rate * c.radius, 0.0],
                       [math.inf, math.inf, 0.0, 0.0]])
    return Path(segments, phases)


def detour_path(d: DetourParams) -> Path:
    """Lanes joined by half circles, with an acceleration-limited speed profile."""
    side = 1.0 if d.turn_side == 'left' else -1.0
    rows = []
    caps = []
    x, y, yaw, s = d.start_x, d.start_y, d.lane_heading, 0.0
    for lane in range(d.lane_count):
        rows.append([s, d.lawn_length, x, y, yaw, 0.0])
        caps.append(d.line_speed)
        x += d.lawn_length * math.cos(yaw)
        y += d.lawn_length * math.sin(yaw)
        s += d.lawn_length
        if lane == d.lane_count - 1:
            break
        curvature = side * (1.0 if lane % 2 == 0 else -1.0) / d.turn_radius
        rows.append([s, math.pi * d.turn_radius, x, y, yaw, curvature])
        caps.append(d.turn_speed)
        # After a half circle the position has moved two radii across and the heading reversed.
        x -= 2.0 * d.turn_radius * math.sin(yaw) * math.copysign(1.0, curvature)
        y += 2.0 * d.turn_radius * math.cos(yaw) * math.copysign(1.0, curvature)
        yaw += math.pi * math.copysign(1.0, curvature)
        s += math.pi * d.turn_radius
    segments = np.array(rows)
    phases = speed_profile(segments[:, 1], np.array(caps), d.max_acceleration,
                           start_speed=d.line_speed)
    return Path(segments, phases)


def speed_profile(lengths: np.ndarray, caps: np.ndarray, max_acceleration: float,
                  start_speed: float) -> np.ndarray:
    """Phases of constant acceleration through segments with speed caps, ending at rest.

    Each segment is entered and left at the highest speed that the neighbouring caps and
    ``max_acceleration`` allow (a backward and a forward pass), and within a segment the
    speed rises, cruises at the cap and falls (a trapezoid or a triangle). With
    ``max_acceleration = 0`` the speed steps from cap to cap and stops at the end.
    """
    n = len(lengths)
    phases = []
    t = 0.0
    s = 0.0
    if max_acceleration <= 0.0:
        for length, cap in zip(lengths, caps):
            phases.append([t, s, cap, 0.0])
            t += length / cap
            s += length
        phases.append([t, s, 0.0, 0.0])
        return np.array(phases)
    acc = max_acceleration
    edge = np.empty(n + 1)               # speed at the start of segment i / end of the path
    edge[0] = min(start_speed, caps[0])
    edge[1:n] = np.minimum(caps[:-1], caps[1:])
    edge[n] = 0.0
    for i in range(n - 1, -1, -1):       # backward: able to slow down in time
        edge[i] = min(edge[i], math.sqrt(edge[i + 1] ** 2 + 2.0 * acc * lengths[i]))
    for i in range(n):                   # forward: able to speed up in time
        edge[i + 1] = min(edge[i + 1], math.sqrt(edge[i] ** 2 + 2.0 * acc * lengths[i]))
    for i in range(n):
        w0, w1, length = edge[i], edge[i + 1], lengths[i]
        peak = min(caps[i], math.sqrt((2.0 * acc * length + w0 * w0 + w1 * w1) / 2.0))
        d_up = (peak * peak - w0 * w0) / (2.0 * acc)
        d_down = (peak * peak - w1 * w1) / (2.0 * acc)
        d_cruise = max(0.0, length - d_up - d_down)
        for speed, a, duration, dist in ((w0, acc, (peak - w0) / acc, d_up),
                                         (peak, 0.0, d_cruise / peak, d_cruise),
                                         (peak, -acc, (peak - w1) / acc, d_down)):
            if duration > 1e-12:
                phases.append([t, s, speed, a])
                t += duration
                s += dist
        s = float(np.sum(lengths[:i + 1]))  # no drift from rounding across segments
    phases.append([t, s, 0.0, 0.0])
    return np.array(phases)


@kernel
def reference_at(segments: np.ndarray, phases: np.ndarray, t: float) -> ReferenceSample:
    """Reference at time ``t`` [s].

    Returns
    -------
    ReferenceSample
    """
    i = int(np.searchsorted(phases[:, 0], t, side='right')) - 1
    if i < 0:
        i = 0
    tau = t - phases[i, 0]
    speed = phases[i, 2]
    acc = phases[i, 3]
    s = phases[i, 1]
    if tau > 0.0 and (speed != 0.0 or acc != 0.0):
        s = s + speed * tau + 0.5 * acc * tau * tau
        speed = speed + acc * tau
    j = int(np.searchsorted(segments[:, 0], s, side='right')) - 1
    if j < 0:
        j = 0
    ds = min(s - segments[j, 0], segments[j, 1])
    x0, y0, yaw0, kappa = segments[j, 2], segments[j, 3], segments[j, 4], segments[j, 5]
    if kappa == 0.0:
        return ReferenceSample(x0 + ds * math.cos(yaw0), y0 + ds * math.sin(yaw0), yaw0, speed,
                               0.0, acc)
    yaw = yaw0 + kappa * ds
    x = x0 + (math.sin(yaw) - math.sin(yaw0)) / kappa
    y = y0 - (math.cos(yaw) - math.cos(yaw0)) / kappa
    return ReferenceSample(x, y, yaw, speed, speed * kappa, acc)


def reference_ahead(x: float, y: float, yaw: float, speed: float, yaw_rate: float,
                    dt: float) -> tuple[float, float, float]:
    """The reference pose ``dt`` [s] after a sample of it, held by its own feed-forward twist.

    Used where the reference is not sampled at the pose's time (realtime: the sample of the
    pose's tick may still be on its way, and on a robot the two clocks never line up): the
    pose moves on along the reference heading at ``speed`` [m/s] while the heading turns at
    ``yaw_rate`` [rad/s]. The error of this first-order hold is speed * yaw_rate * dt^2 / 2,
    1e-5 m for 0.1 m/s, 0.2 rad/s and 30 ms. ``dt`` = 0 returns the sample itself.
    """
    if dt == 0.0:
        return x, y, yaw
    return (x + speed * math.cos(yaw) * dt, y + speed * math.sin(yaw) * dt,
            yaw + yaw_rate * dt)
