"""The geometry of a lawn (the ``lawn`` path kind): its polygons, the free space of the
robot's centre, what a cut can reach, and the stripes and cells the planner mows
(``mower_control.paths.lawn``; docs/lawns.md).

Shapely does the clipping, buffering and containment. A stripe is one straight run of the
mower; the stripes of one line at the stripe angle are its pieces inside the region.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import unary_union
from shapely.validation import explain_validity

from mower_control.errors import PathError
from mower_control.paths import path_builder as pb
from mower_control.paths.path_params import LawnParams

MITRE = {'join_style': 'mitre', 'mitre_limit': 10.0}
# How far [rad] from the stripes' direction an edge runs along them (``stripe_phase``).
PARALLEL_RAD = 1e-3


# -- geometry of the lawn ---------------------------------------------------------------------
def parse_vertices(text: str, what: str) -> list[tuple[float, float]]:
    """``"x y, x y, ..."`` -> vertices; ``PathError`` naming ``what`` if malformed."""
    points = []
    for i, item in enumerate(text.replace('\n', ' ').split(',')):
        parts = item.split()
        if not parts:
            continue
        try:
            x, y = (float(v) for v in parts)
        except ValueError:
            raise PathError(f'{what}: vertex {i + 1} {item.strip()!r} is not "x y" (metres)'
                            ) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise PathError(f'{what}: vertex {i + 1} ({x}, {y}) is not finite')
        points.append((x, y))
    if len(points) >= 2 and points[0] == points[-1]:
        points.pop()
    if len(points) < 3:
        raise PathError(f'{what}: a polygon needs at least three vertices, got {len(points)}')
    return points


def _polygon(points: list[tuple[float, float]], what: str) -> Polygon:
    poly = Polygon(points)
    if not poly.is_valid:
        raise PathError(f'{what} is not a simple polygon: {explain_validity(poly)} (a '
                        'self-intersecting boundary: list the vertices in order around it)')
    if poly.area <= 0.0:
        raise PathError(f'{what} has no area')
    return orient(poly)


def lawn_geometry(p: LawnParams) -> tuple[Polygon, list[Polygon]]:
    """The lawn's boundary and keep-out zones, validated."""
    if not p.boundary.strip():
        raise PathError('lawn.boundary is empty: give the lawn\'s vertices "x y, x y, ..."')
    lawn = _polygon(parse_vertices(p.boundary, 'lawn.boundary'), 'lawn.boundary')
    zones = []
    for i, text in enumerate(t for t in p.keep_outs.split(';') if t.strip()):
        what = f'lawn.keep_outs zone {i + 1}'
        zone = _polygon(parse_vertices(text, what), what)
        if zone.covers(lawn):
            raise PathError(f'{what} covers the whole lawn: nothing is left to mow (a keep-out '
                            'zone must lie inside lawn.boundary)')
        if not lawn.contains(zone):
            where = 'lies outside the lawn' if not lawn.intersects(zone) else \
                'crosses the lawn boundary'
            raise PathError(f'{what} {where}: a keep-out zone must lie inside lawn.boundary')
        zones.append(zone)
    return lawn, zones


def free_space(lawn: Polygon, zones: Sequence[Polygon], inflation: float,
               exact: bool = False) -> Polygon:
    """Where the robot's centre may go: a single polygon, or ``PathError``.

    ``exact``: every point at least ``inflation`` from the edge and the zones (round corners
    about the zones' corners); else with mitred corners, all edges straight, which the
    planner lays its passes and headland rings along (inside the exact one).
    """
    join = {'quad_segs': 16} if exact else MITRE
    free = lawn.buffer(-inflation, **join)
    if zones:
        free = free.difference(unary_union([z.buffer(inflation, **join) for z in zones]))
    if free.is_empty:
        raise PathError(f'the lawn is too narrow for one stripe: nowhere is it wider than the '
                        f'robot plus its clearance (2 x {inflation:.3f} m)')
    if isinstance(free, MultiPolygon):
        parts = sorted(free.geoms, key=lambda g: -g.area)
        raise PathError(f'the keep-out zones (grown by {inflation:.3f} m) cut the lawn into '
                        f'{len(parts)} parts the robot cannot drive between (the smallest '
                        f'near ({parts[-1].centroid.x:.2f}, {parts[-1].centroid.y:.2f}))')
    return orient(free)


def mowable_area(lawn: Polygon, zones: Sequence[Polygon], free: Polygon,
                 cutting_width: float) -> Polygon:
    """What a cut of ``cutting_width`` can reach with its centre in the free space."""
    grass = lawn.difference(unary_union(zones)) if zones else lawn
    return free.buffer(0.5 * cutting_width).intersection(grass)


def boundary_rings(poly: Polygon) -> list[np.ndarray]:
    """The boundary rings of an oriented polygon (region on the left), without the repeat."""
    return [np.asarray(r.coords)[:-1] for r in [poly.exterior, *poly.interiors]]


def corner_offset(angle: float, radius: float, transition: float) -> float:
    """How far a rounded corner passes from its vertex [m] (on the inside of the turn)."""
    pieces = pb.corner_pieces(angle, radius, transition)
    cut = pb.corner_cutback(pieces)
    total = sum(q[0] for q in pieces)
    x = y = yaw = 0.0
    left = 0.5 * total
    for length, k0, rate in pieces:
        step = min(length, left)
        x, y, yaw = pb.pose_along(x, y, yaw, k0, rate, step)
        left -= step
        if left <= 0.0:
            break
    return math.hypot(x - cut, y)


def reflex_turns(poly: Polygon) -> np.ndarray:
    """The turns [rad] (negative: to the right) at the reflex corners of an oriented
    polygon's rings, its region on their left."""
    found = []
    for ring in boundary_rings(poly):
        edges = np.roll(ring, -1, axis=0) - ring
        headings = np.arctan2(edges[:, 1], edges[:, 0])
        turns = (np.roll(headings, -1) - headings + math.pi) % (2 * math.pi) - math.pi
        found.append(turns[turns < -1e-6])         # right turns: reflex corners
    return np.concatenate(found) if found else np.zeros(0)


def corner_clearance(poly: Polygon, radius: float, transition: float) -> float:
    """Inset [m] that keeps rounded corners of a path along ``poly``'s edges inside it: at a
    reflex corner the rounding swings outwards."""
    return max((corner_offset(float(turn), radius, transition) for turn in reflex_turns(poly)),
               default=0.0)


# -- stripes and cells -------------------------------------------------------------------------
class Stripe(NamedTuple):
    """One stripe: the piece of a stripe line inside the region, in the frame rotated so the
    stripes run along +x."""

    y: float
    x0: float
    x1: float


def stripe_region(free: Polygon, nav: Polygon, room: np.ndarray) -> Polygon:
    """Where the stripes lie, all in the stripe frame (rotated so that they run along +x):
    the points of ``nav`` (the free space the transfers' graph keeps to) about which the
    convex polygon ``room`` (vertices [m], symmetric about the origin: what a stripe's end
    needs round it, ``end_room``) lies in ``free``.

    That erosion is ``free`` less each of its edges swept by ``room``: the convex hull of
    ``room`` about both the edge's ends."""
    swept = []
    for ring in boundary_rings(orient(free)):
        ends = np.stack([ring, np.roll(ring, -1, axis=0)], axis=1)          # (edges, 2, 2)
        corners = (ends[:, :, None, :] + room[None, None]).reshape(len(ring), -1, 2)
        swept.append(shapely.convex_hull(shapely.multipoints(corners)))
    region = free.difference(shapely.union_all(np.concatenate(swept)))
    return region.intersection(nav)


def end_room(turn: Sequence[pb.Piece], lead: float, clear: float, headland: float,
             aside: float, spare: float) -> np.ndarray:
    """What a stripe's end needs round it, in the stripe frame: the vertices of a convex
    polygon, ``spare`` [m] all round, symmetric about the end.

    It holds the ``turn`` to either side, either way along the stripe; straight ahead by
    ``lead`` and ``clear`` round that (a transfer's lead-out, whose corners keep ``clear``
    from the edges); ``aside`` [m] to either side; and the disc of the ``headland`` radius
    [m] (less ``spare``) where it is no wider across than those: an edge the stripes end at
    keeps the headland from their ends, one they run along only what their sides need."""
    swing = pb.piece_points(turn)
    circle = np.asarray(shapely.Point(0.0, 0.0).buffer(clear, quad_segs=16).exterior.coords)
    needs = np.concatenate([swing, swing * (-1.0, 1.0), swing * (1.0, -1.0), -swing,
                            circle + (lead, 0.0), circle - (lead, 0.0),
                            [(0.0, aside), (0.0, -aside)]])
    wide = float(np.max(np.abs(needs[:, 1])))
    disc = shapely.Point(0.0, 0.0).buffer(headland - spare, quad_segs=16)
    clipped = disc.intersection(shapely.box(-headland, -wide, headland, wide))
    hull = shapely.MultiPoint(np.concatenate([needs, np.asarray(clipped.exterior.coords)]))
    return np.asarray(hull.convex_hull.buffer(spare, quad_segs=16).exterior.coords)[:-1]


def stripe_phase(rotated_free: Polygon, rotated_region: Polygon, spacing: float,
                 nearest: float, wanted: float) -> float:
    """The offset [m] of the stripe lines ``y = phase + k spacing`` (in the stripe frame)
    that leaves the least gap beside the free space's edges parallel to the stripes.

    Beside such an edge the first line inside the region lies between ``nearest`` (the
    region's edge) and ``nearest + spacing`` from it; it overlaps the innermost headland ring
    as the rings overlap each other when it is no farther than ``wanted`` (the ring one
    spacing further in). Each edge's shortfall counts by its length; of the phases that put
    a line at some edge's ``nearest`` or ``wanted``, the least total, the lines centred in
    the region (as without a phase) first among equals. A lawn with no edge along the
    stripes keeps them centred."""
    _, y0, _, y1 = rotated_region.bounds
    count = int(math.floor((y1 - y0) / spacing + 1e-9)) + 1
    default = y0 + max(0.0, 0.5 * ((y1 - y0) - (count - 1) * spacing))
    edges = []                                     # (y, +1 region above / -1 below, length)
    for ring in boundary_rings(orient(rotated_free)):
        d = np.roll(ring, -1, axis=0) - ring
        length = np.hypot(d[:, 0], d[:, 1])
        parallel = np.abs(d[:, 1]) <= PARALLEL_RAD * length
        y = ring[:, 1] + 0.5 * d[:, 1]
        edges += [(float(yy), 1.0 if dx > 0 else -1.0, float(n))
                  for yy, dx, n in zip(y[parallel], d[parallel, 0], length[parallel])]
    if not edges:
        return default
    y, face, length = (np.array(v) for v in zip(*edges))

    def shortfall(phase: float) -> float:
        # A line on the region's edge to rounding is inside it (as ``stripes`` takes it).
        first = nearest + np.mod(face * (phase - y) - nearest + 1e-9, spacing) - 1e-9
        return float(np.sum(length * np.maximum(0.0, first - wanted - 1e-9)))

    candidates = [default, *(y + face * nearest), *(y + face * wanted)]
    costs = [shortfall(c) for c in candidates]
    return float(candidates[int(np.argmin(costs))])


def stripes(rotated: Polygon, spacing: float, phase: float) -> list[list[Stripe]]:
    """The stripes inside ``rotated`` (a region in the stripe frame, ``stripe_region``) on the
    lines ``y = phase + k spacing``: one list per line."""
    x0, y0, x1, y1 = rotated.bounds
    first = math.ceil((y0 - phase) / spacing - 1e-9)
    ys = phase + spacing * np.arange(first, math.floor((y1 - phase) / spacing + 1e-9) + 1)
    lines = shapely.linestrings([[(x0 - 1.0, y), (x1 + 1.0, y)] for y in ys])
    # A pass exactly on the region's edge (a rectangle's first stripe) must not vanish in
    # rounding: clip to the region grown by a nanometre.
    pieces = shapely.intersection(lines, rotated.buffer(1e-9, **MITRE))
    out = []
    for y, geom in zip(ys, pieces):
        parts = [g for g in getattr(geom, 'geoms', [geom]) if not g.is_empty and g.length > 0]
        spans = sorted((min(c[0] for c in g.coords), max(c[0] for c in g.coords))
                       for g in parts if g.geom_type == 'LineString')
        out.append([Stripe(float(y), a, b) for a, b in spans if b - a > 1e-6])
    return out


def cells(lines: list[list[Stripe]], min_length: float, max_step: float
          ) -> list[list[Stripe]]:
    """Boustrophedon cells: runs of stripes on consecutive ``lines`` that overlap one to one
    and whose ends differ by at most ``max_step`` [m]."""
    done: list[list[Stripe]] = []
    open_cells: list[list[Stripe]] = []
    for row in lines:
        extended: list[list[Stripe]] = []
        for piece in row:
            prev = [c for c in open_cells if _overlap(c[-1], piece) > 0.0]
            if len(prev) == 1:
                cell = prev[0]
                same_row = [q for q in row if _overlap(cell[-1], q) > 0.0]
                # Where a stripe ends far from its neighbour's end, joining them would leave
                # the difference unmown: a new cell starts there instead.
                ragged = max(abs(cell[-1].x0 - piece.x0), abs(cell[-1].x1 - piece.x1))
                usable = ragged <= max_step and _overlap(cell[-1], piece) >= min_length and (
                    len(cell) < 2 or _overlap3(cell[-2], cell[-1], piece) >= min_length)
                if len(same_row) == 1 and usable and not any(c is cell for c in extended):
                    cell.append(piece)
                    extended.append(cell)
                    continue
            extended.append([piece])
        done.extend(c for c in open_cells if not any(c is e for e in extended))
        open_cells = extended
    return done + open_cells


def _overlap(a: Stripe, b: Stripe) -> float:
    return min(a.x1, b.x1) - max(a.x0, b.x0)


def _overlap3(a: Stripe, b: Stripe, c: Stripe) -> float:
    return min(a.x1, b.x1, c.x1) - max(a.x0, b.x0, c.x0)
