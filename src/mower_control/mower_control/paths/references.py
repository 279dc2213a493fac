"""Time-parameterised references: the paper's circle (43) and the detour mowing path, and
the primitives every path is built of (segments, sampling, speed profile, evaluation).

Which reference a run follows, and the dispatcher that builds it, are ``trajectory``'s: this
module imports no planner, so the lawn planner and the plan fitter build on it.

A path is a table of segments (straight lines, circular arcs and clothoids, joined with
continuous position and heading) plus a speed profile made of phases of constant acceleration,
so the reference is continuous in pose, heading and speed, and its speed changes with bounded
acceleration. ``reference_at`` evaluates both tables at a time ``t``: lines and arcs in closed
form, clothoids (curvature linear in arc length) by Gauss-Legendre quadrature.

Segment rows: ``[s_start, length, x0, y0, yaw0, curvature, curvature_rate]``
(m, m, m, m, rad, 1/m, 1/m^2): the curvature at ``ds`` into the segment is
``curvature + curvature_rate * ds``.
Phase rows: ``[t_start, s_start, speed, acceleration]`` (s, m, m/s, m/s^2); the last phase
has speed and acceleration 0 (the mission is complete and the reference holds still).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np
from scipy.optimize import brentq
from scipy.special import fresnel

from mower_control._jit import kernel
from mower_control.errors import PathError
from mower_control.parameters import check_fields, spec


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

    Stripes of ``lawn_length`` run along ``stripe_angle``, the first from the start point; each
    next stripe lies ``2 * turn_radius`` further across the lawn (to the left or right of the
    first stripe) and is reached by a half circle of ``turn_radius``. As many stripes are laid as
    fit between ``edge_margin`` from both long edges of a lawn ``lawn_width`` wide whose
    first edge lies ``edge_margin`` behind the first stripe.
    """

    lawn_length: float = spec(10.0, unit='m', low=1e-3, high=1e4,
                              description='Length of each stripe (lawn extent along the stripes).')
    lawn_width: float = spec(6.0, unit='m', low=1e-3, high=1e4,
                             description='Lawn extent across the stripes.')
    edge_margin: float = spec(1.0, unit='m', low=0.0, high=1e4,
                              description='Distance of the outer stripes from the long edges.')
    start_x: float = spec(0.0, unit='m', low=-1e4, high=1e4, description='Start of stripe 1, x.')
    start_y: float = spec(1.0, unit='m', low=-1e4, high=1e4, description='Start of stripe 1, y.')
    stripe_angle: float = spec(0.0, unit='rad', low=-2 * math.pi, high=2 * math.pi,
                               description='Direction of the first stripe (stripe angle).')
    turn_side: str = spec('left', unit='-', choices=('left', 'right'),
                          description='Side of the first stripe on which the next stripes lie.')
    turn_radius: float = spec(0.5, unit='m', low=1e-3, high=1e3,
                              description='Radius of the half-circle turns (stripe spacing is '
                                          'twice this); at least half the track width.')
    line_speed: float = spec(0.1, unit='m/s', low=1e-6, high=10.0,
                             description='Speed along the stripes.')
    turn_speed: float = spec(0.01, unit='m/s', low=1e-6, high=10.0,
                             description='Speed along the turns (the paper: "app. 0.01").')
    max_acceleration: float = spec(0.05, unit='m/s^2', low=0.0, high=100.0,
                                   description='Bound of the reference acceleration; 0 = '
                                               'speed steps as in the paper.')
    transition_length: float = spec(0.0, unit='m', low=0.0, high=1e3,
                                    description='Length of each clothoid between a stripe and '
                                                'a turn (curvature linear in arc length); 0 = '
                                                'the curvature steps at the junctions, as '
                                                'printed.')
    # Old names still read for one release (mower_control.parameters.from_mapping).
    RENAMED: ClassVar[dict[str, str]] = {'lane_heading': 'stripe_angle'}

    def __post_init__(self) -> None:
        check_fields(self)
        if self.transition_length >= math.pi * self.turn_radius:
            raise PathError(f'detour.transition_length = {self.transition_length} m: two '
                            'transitions must fit in the half turn, so it must be below '
                            f'pi * turn_radius = {math.pi * self.turn_radius:.4g} m')
        if self.lawn_width < 2.0 * self.edge_margin:
            raise PathError(f'detour.lawn_width = {self.lawn_width} m is too small for one stripe'
                            f': it must be at least 2 * edge_margin = {2 * self.edge_margin} m')

    @property
    def stripe_count(self) -> int:
        """Number of stripes that fit across the lawn."""
        return int(math.floor((self.lawn_width - 2.0 * self.edge_margin)
                              / (2.0 * self.turn_radius) + 1e-9)) + 1


class ReferenceSample(NamedTuple):
    """The reference at one time: what ``reference_at`` returns."""

    x: float               # [m]
    y: float               # [m]
    yaw: float             # path heading [rad]
    speed: float           # along the path [m/s]
    yaw_rate: float        # speed * curvature [rad/s]
    acceleration: float    # along the path [m/s^2]


class ReferencePath(NamedTuple):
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

    def distance_at(self, t: float) -> float:
        """Arc length [m] the reference has covered at time ``t`` [s] (the whole length
        once it is at rest at the end)."""
        i = max(int(np.searchsorted(self.phases[:, 0], t, side='right')) - 1, 0)
        if not np.isfinite(t) or i == len(self.phases) - 1:
            return self.length                 # at rest at the end
        t0, s0, speed, acc = self.phases[i]
        tau = t - t0
        if not np.isfinite(tau) or tau <= 0.0:
            return float(min(s0, self.length))
        return float(min(s0 + speed * tau + 0.5 * acc * tau * tau, self.length))


def circle_path(c: CircleParams) -> ReferencePath:
    """The circle (43) as one endless clockwise arc at constant speed."""
    segments = np.array([[0.0, math.inf, c.center_x, c.center_y + c.radius, 0.0,
                          -1.0 / c.radius, 0.0]])
    phases = np.array([[0.0, 0.0, c.angular_rate * c.radius, 0.0],
                       [math.inf, math.inf, 0.0, 0.0]])
    return ReferencePath(segments, phases)


def turn_arc_radius(turn_radius: float, transition_length: float) -> float:
    """Radius [m] of the arc of a half turn with clothoids of ``transition_length`` [m].

    A half turn (heading reversed, ``2 turn_radius`` across) made of a clothoid from the stripe's
    zero curvature to ``1/R``, an arc of radius ``R`` and a clothoid back to zero is symmetric
    about its apex, so it ends abeam of where it started, as the half circle does. Its width is
    ``2 (y_c(L) + R cos(L / 2R))``, with ``y_c(L)`` the lateral offset of the clothoid
    (Fresnel's integral); ``R`` solves that width = ``2 turn_radius``. It is a little below
    ``turn_radius``: about ``turn_radius - L^2 / (24 turn_radius)``.
    """
    if transition_length == 0.0:
        return turn_radius
    length = transition_length

    def width_error(radius: float) -> float:
        scale = math.sqrt(math.pi * radius * length)   # A sqrt(pi), A^2 = R L
        y_clothoid = scale * float(fresnel(length / scale)[0])
        return y_clothoid + radius * math.cos(length / (2.0 * radius)) - turn_radius

    low = length / math.pi   # the two clothoids alone turn by pi
    if width_error(low) >= 0.0:
        return low
    return float(brentq(width_error, low, turn_radius, xtol=1e-15, rtol=1e-15))


def half_turn_pieces(turn_radius: float, transition: float, sense: float
                     ) -> list[tuple[float, float, float]]:
    """The half turn onto the stripe ``2 turn_radius`` [m] to the left (``sense`` = 1) or right
    (-1), as ``(length [m], curvature [1/m], its rate [1/m^2])`` pieces: a half circle of
    ``turn_radius``, or, with ``transition`` [m], a clothoid, an arc of ``turn_arc_radius`` and
    a clothoid of the same width (the curvature then never steps). The one builder of a half
    turn: the detour's and the lawn planner's (``path_builder``)."""
    radius = turn_arc_radius(turn_radius, transition)
    kappa = sense / radius
    if transition > 0.0:
        return [(transition, 0.0, kappa / transition),
                (math.pi * radius - transition, kappa, 0.0),
                (transition, kappa, -kappa / transition)]
    return [(math.pi * radius, kappa, 0.0)]


def detour_path(d: DetourParams) -> ReferencePath:
    """Stripes joined by half turns, with an acceleration-limited speed profile.

    A half turn is a half circle of ``turn_radius``, or, with ``transition_length``, a
    clothoid, an arc of ``turn_arc_radius`` and a clothoid (the curvature then never steps).
    """
    side = 1.0 if d.turn_side == 'left' else -1.0
    rows = []
    caps = []
    x, y, yaw, s = d.start_x, d.start_y, d.stripe_angle, 0.0
    for stripe in range(d.stripe_count):
        rows.append([s, d.lawn_length, x, y, yaw, 0.0, 0.0])
        caps.append(d.line_speed)
        x += d.lawn_length * math.cos(yaw)
        y += d.lawn_length * math.sin(yaw)
        s += d.lawn_length
        if stripe == d.stripe_count - 1:
            break
        sense = side * (1.0 if stripe % 2 == 0 else -1.0)
        px, py, pyaw = x, y, yaw
        for length, k0, k_rate in half_turn_pieces(d.turn_radius, d.transition_length, sense):
            rows.append([s, length, px, py, pyaw, k0, k_rate])
            caps.append(d.turn_speed)
            px, py, pyaw = pose_along(px, py, pyaw, k0, k_rate, length)
            s += length
        # After a half turn the position has moved two radii across and the heading reversed
        # (set exactly: the pieces' end differs from it by rounding only).
        x -= 2.0 * d.turn_radius * math.sin(yaw) * sense
        y += 2.0 * d.turn_radius * math.cos(yaw) * sense
        yaw += math.pi * sense
    segments = np.array(rows)
    phases = speed_profile(segments[:, 1], np.array(caps), d.max_acceleration,
                           start_speed=d.line_speed)
    return ReferencePath(segments, phases)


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
    kappa, kappa_rate = segments[j, 5], segments[j, 6]
    x, y, yaw = pose_along(segments[j, 2], segments[j, 3], segments[j, 4], kappa, kappa_rate,
                           ds)
    return ReferenceSample(x, y, yaw, speed, speed * (kappa + kappa_rate * ds), acc)


# Gauss-Legendre nodes and weights on [0, 1] for the clothoid integrals: 10 nodes integrate
# cos and sin of a heading that turns by up to pi/2 over the piece to about 1e-15.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)
GL_NODES = 0.5 * (_GL_X + 1.0)
GL_WEIGHTS = 0.5 * _GL_W


@kernel
def pose_along(x0: float, y0: float, yaw0: float, kappa: float, kappa_rate: float,
               ds: float) -> tuple[float, float, float]:
    """Pose ``ds`` [m] along a segment that starts at ``(x0, y0, yaw0)`` with curvature
    ``kappa`` [1/m] changing at ``kappa_rate`` [1/m^2]: a line, an arc or a clothoid."""
    if kappa_rate == 0.0:
        if kappa == 0.0:
            return x0 + ds * math.cos(yaw0), y0 + ds * math.sin(yaw0), yaw0
        yaw = yaw0 + kappa * ds
        return (x0 + (math.sin(yaw) - math.sin(yaw0)) / kappa,
                y0 - (math.cos(yaw) - math.cos(yaw0)) / kappa, yaw)
    # Clothoid: yaw(sigma) = yaw0 + kappa sigma + kappa_rate sigma^2 / 2; integrate the
    # direction over [0, ds] (pieces longer than a half turn are split in halves).
    pieces = 1
    while abs(kappa) * ds / pieces + abs(kappa_rate) * ds * ds / pieces > 0.5 * math.pi:
        pieces *= 2
    h = ds / pieces
    x, y = x0, y0
    for p in range(pieces):
        a = p * h
        for i in range(GL_NODES.shape[0]):
            sigma = a + h * GL_NODES[i]
            heading = yaw0 + kappa * sigma + 0.5 * kappa_rate * sigma * sigma
            x += h * GL_WEIGHTS[i] * math.cos(heading)
            y += h * GL_WEIGHTS[i] * math.sin(heading)
    return x, y, yaw0 + kappa * ds + 0.5 * kappa_rate * ds * ds


def sample_segments(segments: np.ndarray, spacing: float) -> np.ndarray:
    """Points ``(x, y)`` along a segment table at most ``spacing`` [m] apart (both ends of
    every segment included), vectorised: for checks and drawings, not for control. Every
    segment is integrated by the trapezoidal rule on a grid eight times finer (exact for
    lines; about 1e-7 m for arcs and clothoids of the turns)."""
    seg = segments[np.isfinite(segments[:, 1])]
    if len(seg) == 0:
        return np.zeros((0, 2))
    n = int(min(4096, max(1, np.ceil(seg[:, 1].max() / spacing))))
    fine = np.linspace(0.0, 1.0, 8 * n + 1)[None, :] * seg[:, 1:2]         # (N, 8n+1) [m]
    heading = seg[:, 4:5] + seg[:, 5:6] * fine + 0.5 * seg[:, 6:7] * fine * fine
    h = seg[:, 1:2] / (8 * n)
    zero = np.zeros((len(seg), 1))
    cx = np.concatenate([zero, np.cumsum(0.5 * h * (np.cos(heading[:, 1:]) +
                                                    np.cos(heading[:, :-1])), axis=1)], axis=1)
    cy = np.concatenate([zero, np.cumsum(0.5 * h * (np.sin(heading[:, 1:]) +
                                                    np.sin(heading[:, :-1])), axis=1)], axis=1)
    x = seg[:, 2:3] + cx[:, ::8]
    y = seg[:, 3:4] + cy[:, ::8]
    return np.column_stack([x.ravel(), y.ravel()])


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
