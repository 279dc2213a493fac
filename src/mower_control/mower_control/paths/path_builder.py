"""Building segment tables (``references``) from lines, corners and turns.

A ``SegmentBuilder`` appends rows ``[s_start, length, x0, y0, yaw0, curvature,
curvature_rate]`` one piece after another, each starting where the last one ended (position
and heading continuous), with a speed cap per row. The shapes here are those of the lawn
planner (``lawn.py``) and of external plans (``plans.py``):

- a corner: the turn between two straight lines by an angle, as a clothoid, an arc and a
  clothoid (curvature continuous) or an arc alone; it starts and ends on the two lines at the
  same distance from their intersection (``corner_cutback``);
- a polyline with every inner vertex rounded by such a corner;
- the half turn between two anti-parallel stripes (the detour's), and the wider omega turn for
  stripes closer than twice the turn radius.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.optimize import brentq

from mower_control.errors import PathError
from mower_control.geometry import wrap_to_pi
from mower_control.paths.references import pose_along, turn_arc_radius

# A piece: (length [m], curvature at its start [1/m], curvature rate [1/m^2]).
Piece = tuple[float, float, float]


def end_pose(pieces: Sequence[Piece], x: float = 0.0, y: float = 0.0,
             yaw: float = 0.0) -> tuple[float, float, float]:
    """Pose at the end of ``pieces`` driven from ``(x, y, yaw)``."""
    for length, k0, rate in pieces:
        x, y, yaw = pose_along(x, y, yaw, k0, rate, length)
    return x, y, yaw


def corner_pieces(angle: float, radius: float, transition: float) -> list[Piece]:
    """A turn by ``angle`` [rad] (left positive) with arcs of ``radius`` [m].

    With ``transition`` > 0 the curvature rises linearly from 0 to 1/radius over that length,
    stays, and falls back (clothoid, arc, clothoid); a corner too small for two full
    transitions keeps their length and peaks at a lower curvature (two clothoids).
    """
    if angle == 0.0:
        return []
    sign = 1.0 if angle > 0.0 else -1.0
    turn = abs(angle)
    if transition <= 0.0:
        return [(turn * radius, sign / radius, 0.0)]
    if turn <= transition / radius:
        peak = turn / transition
        return [(transition, 0.0, sign * peak / transition),
                (transition, sign * peak, -sign * peak / transition)]
    kappa = sign / radius
    return [(transition, 0.0, kappa / transition), (turn * radius - transition, kappa, 0.0),
            (transition, kappa, -kappa / transition)]


def corner_cutback(pieces: Sequence[Piece]) -> float:
    """Distance [m] from a symmetric corner's start (and end) to the lines' intersection."""
    x, y, yaw = end_pose(pieces)
    s = math.sin(yaw)
    if abs(s) < 1e-12:
        raise PathError('a corner of 180 degrees has no vertex')
    return x - y * math.cos(yaw) / s


class SegmentBuilder:
    """Accumulates the segment table of a path from a start pose."""

    def __init__(self, x: float, y: float, yaw: float) -> None:
        self.x, self.y, self.yaw = x, y, yaw
        self.s = 0.0
        self.rows: list[list[float]] = []
        self.caps: list[float] = []
        self.kinds: list[str] = []

    def mark(self) -> tuple:
        """A point to go back to (``rollback``) if what is appended next does not work."""
        return len(self.rows), self.x, self.y, self.yaw, self.s

    def rollback(self, mark: tuple) -> None:
        n, self.x, self.y, self.yaw, self.s = mark
        del self.rows[n:], self.caps[n:], self.kinds[n:]

    def piece(self, length: float, k0: float, rate: float, cap: float, kind: str) -> None:
        """Append one piece (a line, an arc or a clothoid) with speed cap ``cap`` [m/s]."""
        if length <= 1e-12:
            return
        self.rows.append([self.s, length, self.x, self.y, self.yaw, k0, rate])
        self.caps.append(cap)
        self.kinds.append(kind)
        self.x, self.y, self.yaw = pose_along(self.x, self.y, self.yaw, k0, rate, length)
        self.s += length

    def pieces(self, pieces: Sequence[Piece], cap: float, kind: str) -> None:
        for length, k0, rate in pieces:
            self.piece(length, k0, rate, cap, kind)

    def line(self, length: float, cap: float, kind: str) -> None:
        self.piece(length, 0.0, 0.0, cap, kind)

    def set_pose(self, x: float, y: float, yaw: float) -> None:
        """Snap the pose to where a shape ends exactly (its pieces differ by rounding only)."""
        if math.hypot(x - self.x, y - self.y) > 1e-6 or abs(wrap_to_pi(yaw - self.yaw)) > 1e-6:
            raise PathError(f'internal: a shape ended at ({self.x:.6f}, {self.y:.6f}, '
                            f'{self.yaw:.6f}), not at ({x:.6f}, {y:.6f}, {yaw:.6f})')
        self.x, self.y, self.yaw = x, y, yaw

    def polyline(self, points: Sequence[tuple[float, float]], radius: float | Sequence[float],
                 transition: float, line_cap: float, turn_cap: float, kind: str) -> None:
        """Drive from the current position (``points[0]``, heading along the first edge)
        through ``points``, each inner vertex rounded by a corner of ``radius`` (one for all,
        or one per inner vertex).

        Raises ``PathError`` when two corners do not fit on the edge between them.
        """
        pts = [(float(px), float(py)) for px, py in points]
        edges = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts[:-1], pts[1:])]
        lengths = [math.hypot(ex, ey) for ex, ey in edges]
        if min(lengths, default=1.0) <= 1e-9:
            raise PathError('internal: a polyline with a repeated point')
        headings = [math.atan2(ey, ex) for ex, ey in edges]
        if abs(wrap_to_pi(headings[0] - self.yaw)) > 1e-6 or \
                math.hypot(pts[0][0] - self.x, pts[0][1] - self.y) > 1e-6:
            raise PathError('internal: a polyline must start at the pose, along its heading')
        headings[0] = self.yaw
        radii = [radius] * (len(pts) - 2) if isinstance(radius, (int, float)) else \
            list(radius)
        corners = [corner_pieces(wrap_to_pi(h1 - h0), r, transition)
                   for h0, h1, r in zip(headings[:-1], headings[1:], radii)]
        cuts = [corner_cutback(c) if c else 0.0 for c in corners]
        before = [0.0] + cuts
        after = cuts + [0.0]
        for i, length in enumerate(lengths):
            straight = length - before[i] - after[i]
            if straight < -1e-9:
                raise PathError(f'two rounded corners do not fit on the '
                                f'{length:.3f} m edge from ({pts[i][0]:.2f}, '
                                f'{pts[i][1]:.2f}) to ({pts[i + 1][0]:.2f}, '
                                f'{pts[i + 1][1]:.2f})')
            self.line(max(0.0, straight), line_cap, kind)
            if i < len(corners):
                self.pieces(corners[i], turn_cap, kind)
                # The corner ends on the next edge, cuts[i] past its vertex.
                hx, hy = math.cos(headings[i + 1]), math.sin(headings[i + 1])
                self.set_pose(pts[i + 1][0] + cuts[i] * hx, pts[i + 1][1] + cuts[i] * hy,
                              headings[i + 1])
        self.set_pose(pts[-1][0], pts[-1][1], headings[-1])

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """The segment table and the speed caps."""
        if not self.rows:
            raise PathError('the path is empty')
        return np.array(self.rows), np.array(self.caps)


# -- turns between stripes -----------------------------------------------------------------------
def half_turn_radius(spacing: float, transition: float) -> float:
    """Tightest radius [m] of the half turn onto the stripe ``spacing`` [m] away
    (``references.half_turn_pieces``)."""
    return turn_arc_radius(0.5 * spacing, transition)


class OmegaTooNarrow(PathError):
    """No omega turn: without any swing it already comes short of the next stripe (the
    stripes are nearly ``2 radius`` apart; a half turn fits there)."""


def _omega_half(away: float, radius: float, transition: float) -> list[Piece]:
    """First half of an omega turn to the left: away from the next stripe by an arc of
    ``away`` [m], then back round to the apex (heading +90 degrees)."""
    k = 1.0 / radius
    if transition <= 0.0:
        back = away * k + 0.5 * math.pi          # heading turned back to reach +90 degrees
        return [(away, -k, 0.0), (back * radius, k, 0.0)]
    # clothoid 0 -> -k, arc -k, clothoid -k -> +k (net heading 0), arc +k to the apex.
    back = 0.5 * math.pi + 0.5 * k * transition + away * k
    return [(transition, 0.0, -k / transition), (away, -k, 0.0),
            (2.0 * transition, -k, k / transition), (back * radius, k, 0.0)]


def omega_turn_pieces(spacing: float, radius: float, transition: float,
                      sense: float) -> list[Piece]:
    """The turn onto a stripe ``spacing`` [m] away when ``spacing < 2 radius``.

    A half circle would need a radius of ``spacing / 2``. The omega (keyhole) turn keeps
    ``radius``: it swings away from the next stripe, round by more than a half turn and back in,
    symmetric about its apex, so it ends abeam of where it started, heading reversed. Without
    transitions the swing is an arc of angle ``alpha`` with ``cos(alpha) = (spacing + 2 radius)
    / (4 radius)`` (at ``spacing = 2 radius`` it is the half circle); with them the swing's
    length is solved so that the apex lies ``spacing / 2`` across.
    """
    def apex_offset(away: float) -> float:
        return end_pose(_omega_half(away, radius, transition))[1] - 0.5 * spacing

    if transition <= 0.0:
        alpha = math.acos(min(1.0, (spacing + 2.0 * radius) / (4.0 * radius)))
        away = alpha * radius
    else:
        if apex_offset(0.0) < 0.0:
            raise OmegaTooNarrow(f'an omega turn of radius {radius} m with transitions of '
                                 f'{transition} m is narrower than {spacing} m')
        high = math.pi * radius
        if apex_offset(high) > 0.0:
            raise PathError(f'internal: no omega turn of radius {radius} m for {spacing} m')
        away = float(brentq(apex_offset, 0.0, high, xtol=1e-13))
    half = _omega_half(away, radius, transition)
    # The second half: the first one driven backwards and mirrored, so each piece's
    # curvature profile runs in reverse with the same sign.
    mirrored = [(length, k0 + rate * length, -rate) for length, k0, rate in reversed(half)]
    pieces = half + mirrored
    return [(length, sense * k0, sense * rate) for length, k0, rate in pieces]


def piece_points(pieces: Sequence[Piece], per_piece: int = 16) -> np.ndarray:
    """Points [m] along ``pieces`` driven from the origin heading +x: the start, and
    ``per_piece`` evenly along each piece."""
    x = y = yaw = 0.0
    points = [(0.0, 0.0)]
    for length, k0, rate in pieces:
        for f in np.linspace(0.0, 1.0, per_piece + 1)[1:]:
            points.append(pose_along(x, y, yaw, k0, rate, f * length)[:2])
        x, y, yaw = pose_along(x, y, yaw, k0, rate, length)
    return np.array(points)


def turn_bulge(pieces: Sequence[Piece]) -> float:
    """How far [m] a turn reaches ahead of its start, along the start heading."""
    return float(np.max(piece_points(pieces)[:, 0]))
