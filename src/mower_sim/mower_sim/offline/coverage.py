"""Coverage of a lawn by a tracked path (shapely; no ROS).

The area mowed is what the cutting bar sweeps: the tracked path of the robot's centre grown by
half the cutting width on either side, flat at its ends. Measured against the **mowable area**
(``lawn.mowable_area``: what a cut can reach with the robot's centre in the free space), so the
strip along the edge that the robot's body cannot reach is not counted as missed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

# The tracked path is thinned to points this far apart [m] before it is swept: finer changes
# the mowed area by less than 1e-4 of it, and a mission of hours stays a few thousand points.
SWEEP_SPACING = 0.02
# Missed patches smaller than this [m^2] are slivers along the seams, not reported one by one.
PATCH_AREA = 0.005


def thin(x: np.ndarray, y: np.ndarray, spacing: float = SWEEP_SPACING) -> np.ndarray:
    """Points of the path ``(x, y)`` at least ``spacing`` [m] apart (the last one kept)."""
    xy = np.column_stack([x, y])
    keep = [0]
    last = xy[0]
    for k in range(1, len(xy)):
        if np.hypot(*(xy[k] - last)) >= spacing:
            keep.append(k)
            last = xy[k]
    if keep[-1] != len(xy) - 1:
        keep.append(len(xy) - 1)
    return xy[keep]


def swept_area(xy: np.ndarray, cutting_width: float) -> Any:
    """The area swept by a cut of ``cutting_width`` [m] centred on the path ``xy``."""
    if len(xy) < 2:
        return Polygon()
    return LineString(xy).buffer(0.5 * cutting_width, cap_style='flat', quad_segs=4)


def area_figures(mowable: Any, mowed: Any, length: float, cutting_width: float,
                 patches: int = 5) -> tuple[dict[str, Any], Any, Any]:
    """The area figures of ``mowed`` over ``mowable`` and a path of ``length`` [m]; returns
    them with the mowed and the missed area."""
    missed = mowable.difference(mowed)
    covered = mowed.intersection(mowable).area
    summary = {
        'mowable_area_m2': float(mowable.area),
        'mowed_area_m2': float(covered),
        'covered_fraction': float(covered / mowable.area),
        'missed_area_m2': float(missed.area),
        # Area cut more than once: what the stripes sweep, counted with repeats, minus the area.
        'overlap_area_m2': float(max(0.0, length * cutting_width - mowed.area)),
        'tracked_path_length_m': length,
        'missed_patches': missed_patches(missed, patches),
    }
    return summary, mowed, missed


def missed_patches(missed: Any, count: int = 5) -> list[dict[str, Any]]:
    """The ``count`` largest missed patches, largest first: a point inside each [m] (shapely's
    ``representative_point``; a centroid may lie outside, e.g. in the middle of a ring of
    grass round a keep-out zone), its bounding box ``[x_min, y_min, x_max, y_max]`` [m] and its
    area [m^2]. Patches under ``PATCH_AREA`` are left out."""
    parts = [g for g in getattr(missed, 'geoms', [missed]) if g.area >= PATCH_AREA]
    parts.sort(key=lambda g: -g.area)
    out = []
    for g in parts[:count]:
        inside = g.representative_point()
        out.append({'x': round(float(inside.x), 3), 'y': round(float(inside.y), 3),
                    'bounds_m': [round(float(b), 3) for b in g.bounds],
                    'area_m2': round(float(g.area), 4)})
    return out


class CoverageMeter:
    """The coverage of a lawn by a run's tracked path, measured as the samples come.

    The samples are swept in blocks of ``BLOCK`` (each joined to the last point of the one
    before) whatever the chunks they come in, so a run scored whole and the same run streamed
    in chunks (the offline simulator's, the launcher monitor's) give the same figures, and a
    mission of hours holds one block and the mowed area, not its samples. ``plan``: the lawn's
    plan (``lawn.plan_lawn``); ``cutting_width``, ``robot_width`` [m].
    """

    BLOCK = 1000          # tracking samples per block (10 s at 100 Hz)

    def __init__(self, plan: Any, cutting_width: float, robot_width: float) -> None:
        from shapely.ops import unary_union
        self.plan = plan
        self.cutting_width = cutting_width
        self.robot_width = robot_width
        self.grass = plan.lawn.difference(unary_union(plan.keep_outs)) if plan.keep_outs \
            else plan.lawn
        self._free = plan.free.buffer(1e-9)          # its edge counts as inside
        # The mowed area in pieces, (level, area of 2**level blocks), levels decreasing.
        self._pieces: list[tuple[int, Any]] = []
        self.last: np.ndarray | None = None
        self.length = 0.0
        self.clearance = np.inf
        self.outside = 0
        self.count = 0
        self.t_end = 0.0
        self._held: list[np.ndarray] = []     # (t, x, y) rows not yet in a block
        self._held_rows = 0

    def update(self, t: np.ndarray, x: np.ndarray, y: np.ndarray) -> None:
        """Take tracking samples: times [s] and the tracked centre [m]."""
        if len(t) == 0:
            return
        self._held.append(np.column_stack([t, x, y]))
        self._held_rows += len(t)
        if self._held_rows >= self.BLOCK:
            rows = np.concatenate(self._held)
            full = len(rows) // self.BLOCK * self.BLOCK
            for at in range(0, full, self.BLOCK):
                self._block(rows[at:at + self.BLOCK])
            self._held = [rows[full:]] if full < len(rows) else []
            self._held_rows = len(rows) - full

    def _block(self, rows: np.ndarray) -> None:
        t, x, y = rows[:, 0], rows[:, 1], rows[:, 2]
        xy = rows[:, 1:]
        if self.last is not None:
            xy = np.vstack([self.last, xy])
        pts = thin(xy[:, 0], xy[:, 1])
        if len(pts) > 1:
            self.length += float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
            self._add(swept_area(pts, self.cutting_width))
        self.last = pts[-1:]
        plan = self.plan
        self.clearance = min(self.clearance, body_clearance(
            plan.lawn, plan.keep_outs, x, y, self.robot_width, points=2 * self.BLOCK))
        self.outside += int(np.count_nonzero(~shapely.contains_xy(self._free, x, y)))
        self.count += len(x)
        self.t_end = float(t[-1])

    def _add(self, strip: Any) -> None:
        """Union a block's strip into the mowed area as a binary counter carries: two
        pieces of ``2**k`` blocks become one of ``2**(k+1)``. Each block is unioned about
        log2(blocks) times, with pieces no larger than what it takes to hold it. One growing
        polygon cost a union of its whole outline per block: 16 s per 2000 s of a hectare's
        mission after 18 h of it, against 1.4 s at its start (40 min of CPU for its 95 h)."""
        from shapely.ops import unary_union
        level = 0
        while self._pieces and self._pieces[-1][0] == level:
            strip = unary_union([self._pieces.pop()[1], strip])
            level += 1
        self._pieces.append((level, strip))

    @property
    def mowed(self) -> Any:
        """The area swept so far (a shapely geometry; empty before the first block)."""
        from shapely.ops import unary_union
        if not self._pieces:
            return Polygon()
        return unary_union([piece for _, piece in self._pieces])

    def result(self, patches: int = 5) -> tuple[dict[str, Any], Any, Any]:
        """The figures so far (JSON-ready), the mowed and the missed area."""
        if self._held_rows:
            self._block(np.concatenate(self._held))
            self._held, self._held_rows = [], 0
        mowed = self.mowed.intersection(self.grass)
        figures, mowed, missed = area_figures(self.plan.mowable, mowed, self.length,
                                              self.cutting_width, patches)
        plan = self.plan
        # The mission time: until the reference came to rest at the path's end, if the run
        # got there (one kinematic period of slack: the last sample falls within it).
        complete = self.count > 0 and self.t_end >= plan.path.duration - 0.02
        figures.update({
            'body_clearance_min_m': float(self.clearance) if self.count else None,
            'centre_in_free_space_fraction': 1.0 - self.outside / max(1, self.count),
            'mission_complete': bool(complete),
            'mission_time_s': float(plan.path.duration) if complete else self.t_end,
            'planned_path_length_m': float(plan.path.length),
            'stripe_angle_rad': float(plan.stripe_angle),
            # auto_stripe_angle: each candidate and its built plan's mission time (None: no
            # plan at that angle); the shortest was chosen.
            'stripe_angle_candidates': [
                {'angle_rad': round(a, 6), 'mission_time_s': None if math.isnan(m) else m}
                for a, m in plan.stripe_candidates],
            'turn_shape': plan.turn_shape,
            'cells': plan.cell_count,
            'headland_rings': plan.headland_rings,
            # Never dropped silently: a point of each ring the planner could not lay.
            'unplanned_headland_rings': [list(p) for p in plan.unplanned_rings],
            # A point of each piece a ring was opened round (it does not follow it).
            'opened_headland_rings': [list(p) for p in plan.opened_rings]})
        return figures, mowed, missed


def body_clearance(lawn: Polygon, zones: list[Polygon], x: np.ndarray, y: np.ndarray,
                   robot_width: float, points: int = 20000) -> float:
    """Smallest distance [m] of the robot's body (half its width about the centre ``(x, y)``)
    to the lawn's edge or a keep-out zone; negative where the centre is outside the lawn or in
    a zone. Evaluated on at most ``points`` evenly chosen samples."""
    from shapely.ops import unary_union
    step = max(1, len(x) // points)
    xs, ys = np.asarray(x)[::step], np.asarray(y)[::step]
    walls = unary_union([lawn.exterior, *[z.exterior for z in zones]])
    gaps = shapely.distance(walls, shapely.points(xs, ys))
    inside = shapely.contains_xy(lawn, xs, ys)
    for zone in zones:
        inside &= ~shapely.contains_xy(zone, xs, ys)
    return float(np.min(np.where(inside, gaps, -gaps))) - 0.5 * robot_width
