"""External plans (the ``path`` kind): a list of poses from a planner made into a reference.

A planner (Fields2Cover, OpenMower's, Nav2) sends ``nav_msgs/Path``: positions every few
centimetres or metres. ``fit_plan`` checks it and turns it into the segment table of
``references``:

- every coordinate finite, and no two consecutive poses farther apart than
  ``max_pose_spacing`` (a jump is a planner's error, not a path);
- each inner vertex is rounded by the widest arc that fits on both of its edges (tangent at
  half of the shorter one): a circle of radius r sampled every d theta comes back as the
  circle of radius r cos(d theta / 2) that its chords touch, a straight line as itself; an
  arc tighter than ``min_turn_radius`` refuses the plan, naming the pose;
- the speed is limited by ``line_speed``, by the lateral acceleration in the arcs and by the
  fastest wheel speed, with the acceleration bound of the detour.

Only positions are used: the heading is the path's own tangent, which a differential drive
has to follow anyway. Curvature steps between the arcs are left as they come (the arcs of a
smooth plan differ little). Plan files (YAML or a bag) are read by ``mower_msgs_py.plan_files``.
"""

from __future__ import annotations

import math

import numpy as np

from mower_control.errors import PathError
from mower_control.geometry import wrap_to_pi
from mower_control.paths import path_builder as pb
from mower_control.paths.path_params import PlanParams
from mower_control.paths.references import (ReferencePath, pose_along, sample_segments,
                                            speed_profile)


def check_points(xy: np.ndarray, p: PlanParams) -> np.ndarray:
    """The plan's positions without repeats, or ``PathError`` saying what is wrong."""
    xy = np.asarray(xy, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 2:
        raise PathError(f'plan: needs at least two poses, got {len(xy)}')
    bad = np.flatnonzero(~np.isfinite(xy).all(axis=1))
    if len(bad):
        raise PathError(f'plan: pose {bad[0]} is not finite ({xy[bad[0], 0]}, '
                        f'{xy[bad[0], 1]})')
    steps = np.hypot(*np.diff(xy, axis=0).T)
    jump = np.flatnonzero(steps > p.max_pose_spacing)
    if len(jump):
        i = int(jump[0])
        raise PathError(f'plan: poses {i} and {i + 1} are {steps[i]:.3f} m apart, more than '
                        f'plan.max_pose_spacing = {p.max_pose_spacing} m (a jump)')
    keep = np.concatenate([[True], steps > 1e-6])
    xy = xy[keep]
    if len(xy) < 2:
        raise PathError('plan: all poses are at one point')
    return xy


def fit_segments(xy: np.ndarray, p: PlanParams) -> tuple[np.ndarray, np.ndarray]:
    """Segment rows and speed caps of the checked positions ``xy``."""
    edges = np.diff(xy, axis=0)
    lengths = np.hypot(*edges.T)
    headings = np.arctan2(edges[:, 1], edges[:, 0])
    turns = [wrap_to_pi(float(h1 - h0)) for h0, h1 in zip(headings[:-1], headings[1:])]
    builder = pb.SegmentBuilder(float(xy[0, 0]), float(xy[0, 1]), float(headings[0]))
    cut_before = 0.0
    for i, length in enumerate(lengths):
        cut_after = 0.0
        if i < len(turns) and abs(turns[i]) > 1e-9:
            turn = turns[i]
            if abs(turn) >= math.pi - 1e-6:
                raise PathError(f'plan: the path reverses at pose {i + 1} '
                                f'({xy[i + 1, 0]:.3f}, {xy[i + 1, 1]:.3f})')
            cut_after = 0.5 * min(length, lengths[i + 1])
            radius = cut_after / math.tan(0.5 * abs(turn))
            if radius < p.min_turn_radius - 1e-9:
                raise PathError(f'plan: the turn at pose {i + 1} ({xy[i + 1, 0]:.3f}, '
                                f'{xy[i + 1, 1]:.3f}) has a radius of {radius:.3f} m, tighter '
                                f'than plan.min_turn_radius = {p.min_turn_radius} m')
        builder.line(length - cut_before - cut_after, p.line_speed, 'line')
        if cut_after > 0.0:
            turn = turns[i]
            radius = cut_after / math.tan(0.5 * abs(turn))
            kappa = math.copysign(1.0 / radius, turn)
            speed = min(p.line_speed, math.sqrt(p.max_lateral_acceleration * radius))
            builder.piece(abs(turn) * radius, kappa, 0.0, speed, 'arc')
        cut_before = cut_after
    return builder.table()


def truncate(segments: np.ndarray, caps: np.ndarray, s0: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """The segment table from arc length ``s0`` [m] on, renumbered from 0."""
    j = max(0, int(np.searchsorted(segments[:, 0], s0, side='right')) - 1)
    rows = segments[j:].copy()
    ds = min(s0 - rows[0, 0], rows[0, 1])
    x, y, yaw = pose_along(rows[0, 2], rows[0, 3], rows[0, 4], rows[0, 5], rows[0, 6], ds)
    rows[0, 1:] = [rows[0, 1] - ds, x, y, yaw, rows[0, 5] + rows[0, 6] * ds, rows[0, 6]]
    keep = rows[:, 1] > 1e-9
    rows, kept_caps = rows[keep], caps[j:][keep]
    if len(rows) == 0:
        raise PathError('plan: the robot is already at its end')
    rows[:, 0] = np.concatenate([[0.0], np.cumsum(rows[:-1, 1])])
    return rows, kept_caps


def nearest_arc_length(segments: np.ndarray, x: float, y: float,
                       step: float = 0.01) -> tuple[float, float]:
    """Arc length [m] of the point of the path nearest ``(x, y)`` (among points at most
    ``step`` [m] apart), and its distance [m]."""
    pts = sample_segments(segments, step)
    per_segment = len(pts) // len(segments)       # sample_segments: the same count for each
    s = (segments[:, 0:1] + segments[:, 1:2] *
         np.linspace(0.0, 1.0, per_segment)[None, :]).ravel()
    d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
    k = int(np.argmin(d))
    return float(s[k]), float(d[k])


def fit_plan(xy: np.ndarray, p: PlanParams, half_track: float, robot: tuple[float, float],
             start_speed: float = 0.0) -> ReferencePath:
    """The reference of the plan ``xy`` from the point nearest the robot's position ``robot``
    on, starting at ``start_speed`` [m/s]; ``PathError`` with the reason if refused."""
    if p.min_turn_radius < half_track:
        raise PathError(f'plan.min_turn_radius = {p.min_turn_radius} m is below half the track '
                        f'width ({half_track} m)')
    segments, caps = fit_segments(check_points(xy, p), p)
    s0, distance = nearest_arc_length(segments, *robot)
    if distance > p.max_start_distance:
        raise PathError(f'plan: its nearest point is {distance:.3f} m from the robot at '
                        f'({robot[0]:.3f}, {robot[1]:.3f}), more than plan.max_start_distance '
                        f'= {p.max_start_distance} m')
    segments, caps = truncate(segments, caps, s0)
    kappa = np.abs(segments[:, 5])
    caps = np.minimum(caps, p.max_ground_speed / (1.0 + half_track * kappa))
    phases = speed_profile(segments[:, 1], caps, p.max_acceleration,
                           start_speed=min(start_speed, float(caps[0])))
    return ReferencePath(segments, phases)
