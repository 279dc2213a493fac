"""Coverage of a lawn by a tracked path (shapely; no ROS).

The area mowed is what the cutting bar sweeps: the tracked path of the robot's centre grown by
half the cutting width on either side, flat at its ends. Measured against the **mowable area**
(``lawn.mowable_area``: what a cut can reach with the robot's centre in the free space), so the
strip along the edge that the robot's body cannot reach is not counted as missed.
"""

from __future__ import annotations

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


def coverage_summary(mowable: Any, grass: Any, x: np.ndarray, y: np.ndarray,
                     cutting_width: float, patches: int = 5) -> tuple[dict[str, Any], Any, Any]:
    """Coverage figures of the tracked path ``(x, y)`` [m] over ``mowable``.

    Returns the JSON-ready figures, the mowed area and the missed area (shapely geometries,
    for the figure).
    """
    xy = thin(np.asarray(x), np.asarray(y))
    mowed = swept_area(xy, cutting_width).intersection(grass)
    missed = mowable.difference(mowed)
    length = float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0
    parts = [g for g in getattr(missed, 'geoms', [missed]) if g.area >= PATCH_AREA]
    parts.sort(key=lambda g: -g.area)
    summary = {
        'mowable_area_m2': float(mowable.area),
        'mowed_area_m2': float(mowed.intersection(mowable).area),
        'covered_fraction': float(mowed.intersection(mowable).area / mowable.area),
        'missed_area_m2': float(missed.area),
        # Area cut more than once: what the passes sweep, counted with repeats, minus the area.
        'overlap_area_m2': float(max(0.0, length * cutting_width - mowed.area)),
        'tracked_path_length_m': length,
        'missed_patches': [{'x': round(float(g.centroid.x), 3), 'y': round(float(g.centroid.y), 3),
                            'area_m2': round(float(g.area), 4)} for g in parts[:patches]],
    }
    return summary, mowed, missed


def inside_fraction(region: Any, x: np.ndarray, y: np.ndarray) -> float:
    """Fraction of the points ``(x, y)`` that lie in ``region`` (its edge included)."""
    if len(x) == 0:
        return 1.0
    grown = region.buffer(1e-9)          # the edge counts as inside
    return float(np.mean(shapely.contains_xy(grown, np.asarray(x), np.asarray(y))))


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
