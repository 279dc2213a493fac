"""Transfers of a lawn plan: the shortest way between two points through the free space,
and the check that each piece of a plan stays in it (``mower_control.paths.lawn``; docs/lawns.md).

A transfer's corners are those of the free space shrunk by the clearance its rounded corners
need (``nav``), joined in a visibility graph; scipy's Dijkstra finds the shortest route, and
corners too close together for their rounding are merged.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.polygon import orient

from mower_control.errors import PathError
from mower_control.geometry import wrap_to_pi
from mower_control.paths import path_builder as pb
from mower_control.paths.lawn_geometry import boundary_rings
from mower_control.paths.references import sample_segments


class Router:
    """Routes through the free space ``exact_free`` whose corners are those of ``nav``, for a
    path whose corners are rounded by ``radius`` [m] with clothoids of ``transition`` [m]."""

    def __init__(self, nav: Polygon, exact_free: Polygon, radius: float,
                 transition: float) -> None:
        self.radius = radius
        self.transition = transition
        self.exact_free = exact_free
        nodes = np.concatenate(boundary_rings(orient(nav))) if not nav.is_empty else \
            np.zeros((0, 2))
        self.nodes = nodes
        self.prepared_nav = nav
        shapely.prepare(self.prepared_nav)
        self.prepared_free = Polygon(self.exact_free.exterior, self.exact_free.interiors)
        shapely.prepare(self.prepared_free)
        n = len(nodes)
        self.graph = np.full((n, n), np.inf)
        if n:
            i, j = np.triu_indices(n, 1)
            lines = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
            ok = shapely.covers(self.prepared_nav, lines)
            dist = np.hypot(*(nodes[i] - nodes[j]).T)
            self.graph[i[ok], j[ok]] = dist[ok]
            self.graph[j[ok], i[ok]] = dist[ok]

    def route(self, a: tuple[float, float], b: tuple[float, float]) -> list[tuple[float, float]]:
        """Shortest polyline from ``a`` to ``b``: its ends see the free space, its corners
        are the shrunk free space's (so their rounding keeps clear)."""
        free = self.prepared_free
        if shapely.covers(free, LineString([a, b])):
            return [a, b]
        if not (free.covers(Point(a)) and free.covers(Point(b))):
            raise PathError(f'a transfer from ({a[0]:.2f}, {a[1]:.2f}) to ({b[0]:.2f}, '
                            f'{b[1]:.2f}) starts or ends too close to the edge')
        nodes = self.nodes
        ends = np.array([a, b])
        seen = []
        for e in ends:
            lines = shapely.linestrings(np.stack([np.broadcast_to(e, nodes.shape), nodes],
                                                 axis=1))
            ok = shapely.covers(free, lines)
            seen.append(np.where(ok, np.hypot(*(nodes - e).T), np.inf))
        # Dijkstra (scipy) over the corners, with a and b as two more nodes.
        n = len(nodes)
        graph = np.zeros((n + 2, n + 2))
        graph[:n, :n] = np.where(np.isfinite(self.graph), self.graph, 0.0)
        for row, dist in ((n, seen[0]), (n + 1, seen[1])):
            ok = np.isfinite(dist)
            graph[row, :n][ok] = dist[ok]
            graph[:n, row][ok] = dist[ok]
        lengths, prev = dijkstra(csr_matrix(graph), directed=False, indices=n,
                                 return_predecessors=True)
        if not np.isfinite(lengths[n + 1]):
            raise PathError(f'no transfer from ({a[0]:.2f}, {a[1]:.2f}) to ({b[0]:.2f}, '
                            f'{b[1]:.2f}) stays inside the free space')
        route = [b]
        k = int(prev[n + 1])
        while k != n:
            route.append((float(nodes[k][0]), float(nodes[k][1])))
            k = int(prev[k])
        route.append(a)
        return route[::-1]

    def cut(self, a: Sequence[float], b: Sequence[float], c: Sequence[float]) -> float:
        turn = wrap_to_pi(math.atan2(c[1] - b[1], c[0] - b[0]) -
                          math.atan2(b[1] - a[1], b[0] - a[0]))
        if abs(turn) > math.pi - 1e-3:
            return math.inf
        corner = pb.corner_pieces(turn, self.radius, self.transition)
        return pb.corner_cutback(corner) if corner else 0.0

    def fit_corners(self, pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
        """Merge route corners that are too close together for their rounded corners: the
        two ends of a short edge become the crossing of their neighbouring edges (where that
        stays in the free space), else the one that turns less is dropped. A transfer's
        leads keep the headings it leaves and enters by: a merge that would turn its first
        edge or its last is not made."""
        nav = self.prepared_nav
        first, last = _heading(pts[0], pts[1]), _heading(pts[-2], pts[-1])
        for _ in range(4 * len(pts)):
            cuts = [0.0] + [self.cut(*pts[k - 1:k + 2]) for k in range(1, len(pts) - 1)] + [0.0]
            bad = [k for k in range(1, len(pts) - 2)
                   if math.dist(pts[k], pts[k + 1]) < cuts[k] + cuts[k + 1]]
            if not bad:
                return pts
            k = bad[0]
            a, b, c, d = (np.asarray(q) for q in pts[k - 1:k + 3])
            u, v = b - a, d - c
            den = u[0] * v[1] - u[1] * v[0]
            candidates = []
            if abs(den) > 1e-12:
                t = ((c - a)[0] * v[1] - (c - a)[1] * v[0]) / den
                x = a + t * u
                if t > 0.0:
                    candidates.append(pts[:k] + [(float(x[0]), float(x[1]))] + pts[k + 2:])
            drop = k if cuts[k] <= cuts[k + 1] else k + 1
            candidates.append(pts[:drop] + pts[drop + 1:])
            other = k + 1 if drop == k else k
            candidates.append(pts[:other] + pts[other + 1:])
            for cand in candidates:
                if abs(wrap_to_pi(_heading(cand[0], cand[1]) - first)) > 1e-6 or \
                        abs(wrap_to_pi(_heading(cand[-2], cand[-1]) - last)) > 1e-6:
                    continue
                lines = shapely.linestrings([[cand[j], cand[j + 1]]
                                             for j in range(len(cand) - 1)])
                if shapely.covers(nav, lines[1:-1]).all() if len(lines) > 2 else True:
                    pts = cand
                    break
            else:
                return pts
        return pts


def _heading(a: Sequence[float], b: Sequence[float]) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


def inside_region(exact_free: Polygon) -> Polygon:
    """The region a plan is checked against: the free space, its edge included (prepared)."""
    region = exact_free.buffer(1e-6)
    shapely.prepare(region)
    return region


def check_inside(seg: np.ndarray, region: Polygon) -> None:
    """Every straight segment of the segment table ``seg``, and points every 5 cm of every
    curve, in ``region`` (``inside_region``); else ``PathError`` saying where."""
    if not len(seg):
        return
    line = (seg[:, 5] == 0.0) & (seg[:, 6] == 0.0)
    starts = seg[line][:, 2:4]
    ends = starts + seg[line][:, 1:2] * np.column_stack([np.cos(seg[line][:, 4]),
                                                         np.sin(seg[line][:, 4])])
    ok = shapely.covers(region, shapely.linestrings(np.stack([starts, ends], axis=1)))
    if not ok.all():
        x, y = starts[np.flatnonzero(~ok)[0]]
        raise PathError(f'the plan leaves the free space on the straight from ({x:.3f}, '
                        f'{y:.3f})')
    if not (~line).any():
        return
    xy = sample_segments(seg[~line], 0.05)
    inside = shapely.contains_xy(region, xy[:, 0], xy[:, 1])
    if not inside.all():
        x, y = xy[np.flatnonzero(~inside)[0]]
        raise PathError(f'the plan leaves the free space at ({x:.3f}, {y:.3f}): the '
                        'rounded corners or turns do not fit there (a smaller '
                        'turn_radius or a wider gap helps)')
