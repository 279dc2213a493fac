"""Figures counted apart from the product's code, for the tests to check it against."""

import numpy as np
import shapely


def grid_unmown(mowable, xy, cutting_width, step=0.02):
    """The points of a ``step`` grid in ``mowable`` farther than half the cutting width from
    the path ``xy`` sampled every 1 cm, and how many points the grid has in ``mowable``."""
    from scipy.spatial import cKDTree
    x0, y0, x1, y1 = mowable.bounds
    gx, gy = np.meshgrid(np.arange(x0, x1, step) + step / 2, np.arange(y0, y1, step) + step / 2)
    gx, gy = gx.ravel(), gy.ravel()
    keep = shapely.contains_xy(mowable, gx, gy)
    dense = [xy[:1]]
    for a, b in zip(xy[:-1], xy[1:]):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / 0.01)))
        dense.append(a + np.outer(np.arange(1, n + 1) / n, b - a))
    points = np.column_stack([gx[keep], gy[keep]])
    gap, _ = cKDTree(np.vstack(dense)).query(points)
    return points[gap > 0.5 * cutting_width], len(points)


def grid_covered_fraction(mowable, xy, cutting_width, step=0.02):
    """The covered fraction counted independently of the swept polygons: the share of the
    points of a ``step`` grid in ``mowable`` within half the cutting width of the path."""
    unmown, count = grid_unmown(mowable, xy, cutting_width, step)
    return 1.0 - len(unmown) / count
