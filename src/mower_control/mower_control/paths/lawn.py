"""Coverage planning over a lawn polygon with keep-out zones (the ``lawn`` path kind).

The geometry is shapely's (clipping, buffering, containment); the path is the same segment and
speed table as the detour's (``references``), built from the shapes of ``path_builder``.
The plan (docs/lawns.md):

1. **Free space** of the robot's centre: the lawn shrunk by half the robot's width plus a
   clearance, minus every keep-out zone grown by the same (mitred corners, so every edge is
   straight).
2. **Passes** (stripes) ``spacing = cutting_width - overlap`` apart at the stripe angle, clipped
   to the free space shrunk by the headland, so a turn at a pass's end stays in the free space.
   The stripe angle is given, or ``auto``: of the lawn's edge directions and the axes, the one
   with the shortest estimated mission (fewest turns for the same length, as coverage planners
   choose it).
3. **Cells** (boustrophedon decomposition): consecutive passes whose pieces overlap one to one
   form a cell; a keep-out zone or a notch of the boundary that splits the passes starts new
   cells. A cell is mown back and forth, its passes joined by half turns (spacing >= 2
   turn_radius) or, closer, by omega turns of ``turn_radius`` (``path_builder``).
4. **Headland**: passes around the free space's boundary (the lawn's edge and every keep-out
   zone), inset by the spacing one after the other, their corners rounded by ``turn_radius``;
   as many as close the gap between the boundary and the ends of the stripes.
5. **Transfers** between cells and headland rings, from the nearest of each piece's entries:
   the shortest path through the free space (a visibility graph of its corners, shrunk so the
   rounded corners keep clear), its corners rounded like the headland's.

Every point of the result is checked to lie in the free space.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, NamedTuple, Sequence

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.affinity import rotate
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import unary_union
from shapely.validation import explain_validity

from mower_control.paths import path_builder as pb
from mower_control.errors import PathError
from mower_control.geometry import wrap_to_pi
from mower_control.paths.path_params import LawnParams
from mower_control.paths.references import (Path, half_turn_pieces, sample_segments,
                                            speed_profile)

MITRE = {'join_style': 'mitre', 'mitre_limit': 10.0}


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
        raise PathError(f'the lawn is too narrow for one pass: nowhere is it wider than the '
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


def _rings(poly: Polygon) -> list[np.ndarray]:
    """The boundary rings of an oriented polygon (region on the left), without the repeat."""
    return [np.asarray(r.coords)[:-1] for r in [poly.exterior, *poly.interiors]]


def _corner_offset(angle: float, radius: float, transition: float) -> float:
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


def corner_clearance(poly: Polygon, radius: float, transition: float) -> float:
    """Inset [m] that keeps rounded corners of a path along ``poly``'s edges inside it: at a
    reflex corner the rounding swings outwards."""
    worst = 0.0
    for ring in _rings(poly):
        edges = np.roll(ring, -1, axis=0) - ring
        headings = np.arctan2(edges[:, 1], edges[:, 0])
        turns = (np.roll(headings, -1) - headings + math.pi) % (2 * math.pi) - math.pi
        for turn in turns[turns < -1e-6]:          # right turns: reflex corners
            worst = max(worst, _corner_offset(float(turn), radius, transition))
    return worst


# -- passes and cells -------------------------------------------------------------------------
class Stripe(NamedTuple):
    """One piece of a pass, in the frame rotated so passes run along +x."""

    y: float
    x0: float
    x1: float


def stripes(region: Polygon, angle: float, spacing: float) -> list[list[Stripe]]:
    """The passes at ``angle`` clipped to ``region``: one list of pieces per pass line."""
    rotated = rotate(region, -angle, origin=(0.0, 0.0), use_radians=True)
    x0, y0, x1, y1 = rotated.bounds
    count = int(math.floor((y1 - y0) / spacing + 1e-9)) + 1
    offset = max(0.0, 0.5 * ((y1 - y0) - (count - 1) * spacing))
    ys = y0 + offset + spacing * np.arange(count)
    lines = shapely.linestrings([[(x0 - 1.0, y), (x1 + 1.0, y)] for y in ys])
    # A pass exactly on the region's edge (a rectangle's first pass) must not vanish in
    # rounding: clip to the region grown by a nanometre.
    pieces = shapely.intersection(lines, rotated.buffer(1e-9, **MITRE))
    out = []
    for y, geom in zip(ys, pieces):
        parts = [g for g in getattr(geom, 'geoms', [geom]) if not g.is_empty and g.length > 0]
        spans = sorted((min(c[0] for c in g.coords), max(c[0] for c in g.coords))
                       for g in parts if g.geom_type == 'LineString')
        out.append([Stripe(float(y), a, b) for a, b in spans if b - a > 1e-6])
    return out


def cells(passes: list[list[Stripe]], min_length: float, max_step: float
          ) -> list[list[Stripe]]:
    """Boustrophedon cells: runs of consecutive passes whose pieces overlap one to one and
    whose ends differ by at most ``max_step`` [m]."""
    done: list[list[Stripe]] = []
    open_cells: list[list[Stripe]] = []
    for row in passes:
        extended: list[list[Stripe]] = []
        for piece in row:
            prev = [c for c in open_cells if _overlap(c[-1], piece) > 0.0]
            if len(prev) == 1:
                cell = prev[0]
                same_row = [q for q in row if _overlap(cell[-1], q) > 0.0]
                # Where a pass ends far from its neighbour's end, joining them would leave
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


# -- the plan ---------------------------------------------------------------------------------
class LawnPlan(NamedTuple):
    """A planned lawn: the path and what the coverage report needs."""

    path: Path
    lawn: Polygon
    keep_outs: list[Polygon]
    free: Polygon
    mowable: Polygon
    stripe_angle: float            # [rad]
    turn_shape: str                # 'half' or 'omega'
    cell_count: int
    headland_passes: int
    kinds: tuple[str, ...]         # per segment: 'pass', 'turn', 'headland', 'transfer'


class _Entry(NamedTuple):
    x: float
    y: float
    yaw: float
    build: Callable[['pb.SegmentBuilder'], None]


class _Planner:
    def __init__(self, p: LawnParams, half_track: float) -> None:
        self.p = p
        self.half_track = half_track
        self.lawn, self.zones = lawn_geometry(p)
        self.free = free_space(self.lawn, self.zones, p.inflation)
        self.exact_free = free_space(self.lawn, self.zones, p.inflation, exact=True)
        self.spacing = p.spacing
        self.radius = p.turn_radius
        self.transition = p.transition_length
        self._choose_turn()
        self.clear = corner_clearance(self.free, self.radius, self.transition) + 1e-3
        # A transfer leaves a pass's end straight ahead by ``lead`` before its first corner
        # (at most SHARP), and enters the next one so: the headland has room for both.
        self.lead = pb.corner_cutback(pb.corner_pieces(SHARP, self.radius,
                                                       self.transition)) + 5e-3
        auto_headland = max(self.bulge, self.lead + self.clear) + 0.01
        self.headland = p.headland_width if p.headland_width > 0.0 else auto_headland
        if self.headland < self.bulge:
            raise PathError(f'lawn.headland_width = {self.headland} m is less than the '
                            f'{self.bulge:.3f} m a {self.turn_shape} turn reaches beyond a '
                            'pass\'s end')
        region = self.free.buffer(-self.headland, **MITRE)
        if region.is_empty:
            raise PathError(f'the lawn is too narrow for one pass: after the headland of '
                            f'{self.headland:.3f} m the turns need, no room is left')
        self.region = region
        half_cut = 0.5 * p.cutting_width
        if p.headland_passes >= 0:
            self.passes = p.headland_passes
        else:
            gap = self.headland - self.clear - half_cut
            self.passes = max(1, int(math.ceil(gap / self.spacing - 1e-9)) + 1)
        self.nav = self.free.buffer(-self.clear, **MITRE)

    def _choose_turn(self) -> None:
        p, s = self.p, self.spacing
        self._turns: dict[tuple[str, float], list[pb.Piece]] = {}
        if s >= 2.0 * self.radius - 1e-12:
            self.turn_shape = 'half'
        elif p.turn_shape == 'half_circle':
            raise PathError(f'lawn.cutting_width = {p.cutting_width} m (minus overlap '
                            f'{p.overlap} m) spaces the passes {s:.3f} m apart, below the '
                            f'2 x turn_radius = {2 * self.radius:.3f} m a half turn needs: '
                            'widen the cut, or use turn_shape: auto (omega turns)')
        else:
            self.turn_shape = 'omega'
            try:
                pb.omega_turn_pieces(s, self.radius, self.transition, 1.0)
            except pb.OmegaTooNarrow:
                self.turn_shape = 'half'
        if self.turn_shape == 'half':
            tightest = pb.half_turn_radius(s, self.transition)
            if tightest < self.half_track:
                raise PathError(f'lawn.cutting_width = {p.cutting_width} m gives half turns of '
                                f'radius {tightest:.3f} m, below half the track width '
                                f'({self.half_track} m): the inner wheel would turn backwards')
        self.bulge = pb.turn_bulge(self.turn_pieces(1.0))

    def turn_pieces(self, sense: float) -> list[pb.Piece]:
        """The turn to the next pass on the left (``sense`` = 1) or the right (-1)."""
        key = (self.turn_shape, sense)
        if key not in self._turns:
            if self.turn_shape == 'half':
                pieces = half_turn_pieces(0.5 * self.spacing, self.transition, sense)
            else:
                pieces = pb.omega_turn_pieces(self.spacing, self.radius, self.transition, sense)
            self._turns[key] = pieces
        return self._turns[key]

    # -- stripes ------------------------------------------------------------------------------
    def stripe_angle(self) -> float:
        p = self.p
        if not p.auto_stripe_angle:
            return p.stripe_angle
        ring = np.asarray(self.free.exterior.coords)
        edges = np.diff(ring, axis=0)
        candidates = [0.0, 0.5 * math.pi] + [float(a) % math.pi for a in
                                             np.arctan2(edges[:, 1], edges[:, 0])]
        unique: list[float] = []
        for a in candidates:
            if all(abs(wrap_to_pi(2 * (a - b))) > 2e-3 for b in unique):
                unique.append(a)
        turn_length = sum(q[0] for q in self.turn_pieces(1.0))

        def mission_time(angle: float) -> float:
            pieces = [q for row in stripes(self.region, angle, self.spacing) for q in row]
            length = sum(q.x1 - q.x0 for q in pieces)
            return length / p.line_speed + len(pieces) * turn_length / p.turn_speed
        return min(unique, key=mission_time)

    # -- building -----------------------------------------------------------------------------
    def plan(self) -> LawnPlan:
        p = self.p
        angle = self.stripe_angle()
        self.angle = angle
        cos_a, sin_a = math.cos(angle), math.sin(angle)
        self.to_world = lambda x, y: (x * cos_a - y * sin_a, x * sin_a + y * cos_a)
        cell_list = cells(stripes(self.region, angle, self.spacing),
                          min_length=max(0.05, 2.0 * p.transition_length),
                          max_step=self.spacing)
        if not cell_list:
            raise PathError('the lawn is too narrow for one pass: no pass fits between the '
                            f'headlands ({self.headland:.3f} m from the free space\'s edge)')
        pieces: list[list[_Entry]] = [self._cell_entries(c) for c in cell_list]
        rings: list[tuple[np.ndarray, float]] = []
        # A clothoid-rounded corner runs inside its arc's circle by up to L^2 / (24 r) (the
        # clothoid's shift): the rings keep twice that from the free space's edge.
        shift = p.transition_length ** 2 / (12.0 * max(self.radius, p.inflation))
        for j in range(self.passes):
            inset = j * self.spacing + shift
            poly = self.free.buffer(-inset, **MITRE) if inset > 0.0 else self.free
            for part in getattr(poly, 'geoms', [poly]):
                if not part.is_empty:
                    rings.extend((r, p.inflation + inset) for r in _rings(orient(part)))
        ring_entries = [self._ring_entries(r, rho) for r, rho in rings]
        pieces += [e for e in ring_entries if e]
        self._visibility()
        builder = pb.SegmentBuilder(p.start_x, p.start_y, p.start_yaw)
        while pieces:
            here = (builder.x, builder.y)
            options = sorted(((math.hypot(e.x - here[0], e.y - here[1]), i, k, e)
                              for i, entries in enumerate(pieces)
                              for k, e in enumerate(entries)), key=lambda o: o[:3])
            for _, i, _, entry in options:
                mark = builder.mark()
                try:
                    self._transfer(builder, entry)
                    entry.build(builder)
                except PathError as err:
                    builder.rollback(mark)
                    last = err
                    continue
                pieces.pop(i)
                break
            else:
                raise PathError(f'no way found from ({here[0]:.2f}, {here[1]:.2f}) to the '
                                f'rest of the lawn: {last}')
        segments, caps = builder.table()
        kappa = np.maximum(np.abs(segments[:, 5]),
                           np.abs(segments[:, 5] + segments[:, 6] * segments[:, 1]))
        caps = np.minimum(caps, p.max_ground_speed / (1.0 + self.half_track * kappa))
        phases = speed_profile(segments[:, 1], caps, p.max_acceleration, start_speed=0.0)
        path = Path(segments, phases)
        self._check_inside(path)
        return LawnPlan(path, self.lawn, self.zones, self.exact_free,
                        mowable_area(self.lawn, self.zones, self.exact_free, p.cutting_width),
                        angle, self.turn_shape, len(cell_list), self.passes,
                        tuple(builder.kinds))

    def _cell_entries(self, cell: list[Stripe]) -> list[_Entry]:
        entries = []
        for order in (cell, cell[::-1]):
            for direction in (1.0, -1.0):
                first = order[0]
                x = first.x0 if direction > 0 else first.x1
                wx, wy = self.to_world(x, first.y)
                yaw = self.angle + (0.0 if direction > 0 else math.pi)
                entries.append(_Entry(wx, wy, yaw, functools.partial(
                    self._build_cell, order, direction)))
        return entries

    def _build_cell(self, order: list[Stripe], direction: float,
                    builder: pb.SegmentBuilder) -> None:
        p = self.p
        d = direction
        start = order[0].x0 if d > 0 else order[0].x1
        for i, stripe in enumerate(order):
            if i + 1 < len(order):
                nxt = order[i + 1]
                end = min(stripe.x1, nxt.x1) if d > 0 else max(stripe.x0, nxt.x0)
            else:
                end = stripe.x1 if d > 0 else stripe.x0
            length = (end - start) * d
            if length < -1e-9:
                raise PathError('internal: a pass of negative length')
            builder.line(max(0.0, length), p.line_speed, 'pass')
            wx, wy = self.to_world(end, stripe.y)
            builder.set_pose(wx, wy, builder.yaw)
            if i + 1 == len(order):
                break
            sense = 1.0 if (nxt.y > stripe.y) == (d > 0) else -1.0
            yaw = builder.yaw
            builder.pieces(self.turn_pieces(sense), p.turn_speed, 'turn')
            wx, wy = self.to_world(end, nxt.y)
            builder.set_pose(wx, wy, yaw + math.pi * sense)
            d = -d
            start = end

    def _ring_entries(self, ring: np.ndarray, reflex_radius: float) -> list[_Entry]:
        """Where a headland ring can be entered: mid-edge, either way round.

        The ring's region lies on its left. A convex corner is rounded by ``turn_radius``
        inside it; a reflex one (round a keep-out zone's corner, the inner corner of an L)
        by an arc centred on the corner of the zone or the lawn itself: ``reflex_radius``
        (the inflation plus the ring's inset) less the clothoids' shift."""
        n = len(ring)
        cuts, radii = [], []
        for i in range(n):
            a, b, c = ring[i - 1], ring[i], ring[(i + 1) % n]
            turn = wrap_to_pi(math.atan2(c[1] - b[1], c[0] - b[0]) -
                              math.atan2(b[1] - a[1], b[0] - a[0]))
            radius = self.radius
            if turn < 0.0:
                # Clothoids put the arc's circle the shift p = L^2 / (24 r) farther from the
                # edges than its radius: an arc of reflex_radius - p is centred on the corner.
                shift = self.transition ** 2 / (24.0 * reflex_radius)
                radius = max(self.radius, reflex_radius - shift)
            corner = pb.corner_pieces(turn, radius, self.transition)
            cuts.append(pb.corner_cutback(corner) if corner else 0.0)
            radii.append(radius)
        lengths = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
        if any(lengths[i] < cuts[i] + cuts[(i + 1) % n] for i in range(n)):
            return []        # too thin for its rounded corners (where two insets meet)
        entries = []
        for i in range(n):
            a, b = ring[i], ring[(i + 1) % n]
            length = float(np.hypot(*(b - a)))
            room = length - cuts[i] - cuts[(i + 1) % n]
            if room < 2.0 * self.lead:
                continue
            for forward in (True, False):
                f = 0.5 * (cuts[i] + length - cuts[(i + 1) % n]) / length
                point = a + f * (b - a)
                index = [(i + 1 + k) % n for k in range(n)] if forward else \
                    [(i - k) % n for k in range(n)]
                order = [point] + [ring[k] for k in index] + [point]
                yaw = math.atan2(*(order[1] - point)[::-1])
                entries.append(_Entry(float(point[0]), float(point[1]), yaw, functools.partial(
                    self._build_ring, order, [radii[k] for k in index])))
        return entries

    def _build_ring(self, points: list[np.ndarray], radii: list[float],
                    builder: pb.SegmentBuilder) -> None:
        p = self.p
        builder.polyline([tuple(q) for q in points], radii, self.transition,
                         p.line_speed, p.turn_speed, 'headland')

    # -- transfers ----------------------------------------------------------------------------
    def _visibility(self) -> None:
        nodes = np.concatenate(_rings(orient(self.nav))) if not self.nav.is_empty else \
            np.zeros((0, 2))
        self.nodes = nodes
        self.prepared_nav = self.nav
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

    def _route(self, a: tuple[float, float], b: tuple[float, float]) -> list[tuple[float, float]]:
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

    def _transfer(self, builder: pb.SegmentBuilder, entry: _Entry) -> None:
        """From the builder's pose to ``entry``: straight ahead by ``lead``, the route, and
        straight into the entry by ``lead``; a turn of more than 95 degrees at either end is
        made as two, a few leads apart (on the side of the target, else the other)."""
        here = (builder.x, builder.y)
        gap = math.hypot(entry.x - here[0], entry.y - here[1])
        if gap < 1e-6 and abs(wrap_to_pi(entry.yaw - builder.yaw)) < 1e-6:
            return
        lead = self.lead
        out = (here[0] + lead * math.cos(builder.yaw), here[1] + lead * math.sin(builder.yaw))
        into = (entry.x - lead * math.cos(entry.yaw), entry.y - lead * math.sin(entry.yaw))
        across = math.atan2(into[1] - out[1], into[0] - out[0])
        heads: list[list[tuple[float, float]]] = [[here, out]]
        tails: list[list[tuple[float, float]]] = [[into, (entry.x, entry.y)]]
        steps = [f * lead for f in (3.0, 2.2)]
        if abs(wrap_to_pi(across - builder.yaw)) > SHARP:
            heads = [[here, out, _beside(out, builder.yaw, into, step, side)]
                     for side in (1.0, -1.0) for step in steps]
        if abs(wrap_to_pi(entry.yaw - across)) > SHARP:
            tails = [[_beside(into, entry.yaw, out, step, side), into, (entry.x, entry.y)]
                     for side in (1.0, -1.0) for step in steps]
        last: PathError | None = None
        mark = builder.mark()
        for head in heads:
            for tail in tails:
                try:
                    route = self._route(head[-1], tail[0])
                    points = head + route[1:-1] + tail
                    points = self._fit_corners([q for k, q in enumerate(points) if k == 0 or
                                                math.dist(q, points[k - 1]) > 1e-9])
                    builder.polyline(points, self.radius, self.transition, self.p.line_speed,
                                     self.p.turn_speed, 'transfer')
                except PathError as err:
                    builder.rollback(mark)
                    last = err
                    continue
                return
        assert last is not None
        raise last

    def _cut(self, a: Sequence[float], b: Sequence[float], c: Sequence[float]) -> float:
        turn = wrap_to_pi(math.atan2(c[1] - b[1], c[0] - b[0]) -
                          math.atan2(b[1] - a[1], b[0] - a[0]))
        if abs(turn) > math.pi - 1e-3:
            return math.inf
        corner = pb.corner_pieces(turn, self.radius, self.transition)
        return pb.corner_cutback(corner) if corner else 0.0

    def _fit_corners(self, pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
        """Merge route corners that are too close together for their rounded corners: the
        two ends of a short edge become the crossing of their neighbouring edges (where that
        stays in the free space), else the one that turns less is dropped."""
        nav = self.prepared_nav
        for _ in range(4 * len(pts)):
            cuts = [0.0] + [self._cut(*pts[k - 1:k + 2]) for k in range(1, len(pts) - 1)] + [0.0]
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
                lines = shapely.linestrings([[cand[j], cand[j + 1]]
                                             for j in range(len(cand) - 1)])
                if shapely.covers(nav, lines[1:-1]).all() if len(lines) > 2 else True:
                    pts = cand
                    break
            else:
                return pts
        return pts

    def _check_inside(self, path: Path) -> None:
        """Every straight segment, and points every 5 cm of every curve, in the free space."""
        seg = path.segments
        region = self.exact_free.buffer(1e-6)
        shapely.prepare(region)
        line = (seg[:, 5] == 0.0) & (seg[:, 6] == 0.0)
        starts = seg[line][:, 2:4]
        ends = starts + seg[line][:, 1:2] * np.column_stack([np.cos(seg[line][:, 4]),
                                                             np.sin(seg[line][:, 4])])
        ok = shapely.covers(region, shapely.linestrings(np.stack([starts, ends], axis=1)))
        if not ok.all():
            x, y = starts[np.flatnonzero(~ok)[0]]
            raise PathError(f'the plan leaves the free space on the straight from ({x:.3f}, '
                            f'{y:.3f})')
        xy = sample_segments(seg[~line], 0.05)
        inside = shapely.contains_xy(region, xy[:, 0], xy[:, 1])
        if not inside.all():
            x, y = xy[np.flatnonzero(~inside)[0]]
            raise PathError(f'the plan leaves the free space at ({x:.3f}, {y:.3f}): the '
                            'rounded corners or turns do not fit there (a smaller '
                            'turn_radius or a wider gap helps)')


SHARP = math.radians(95.0)   # a transfer turns at most this much at one corner of its ends


def _beside(point: tuple[float, float], yaw: float, toward: tuple[float, float],
            step: float, side: float = 1.0) -> tuple[float, float]:
    """The point ``step`` [m] from ``point`` square to ``yaw``, on the side of ``toward``
    (``side`` = 1) or the other (-1)."""
    nx, ny = -math.sin(yaw), math.cos(yaw)
    if ((toward[0] - point[0]) * nx + (toward[1] - point[1]) * ny) * side < 0.0:
        nx, ny = -nx, -ny
    return point[0] + step * nx, point[1] + step * ny


@functools.lru_cache(maxsize=8)
def plan_lawn(p: LawnParams, half_track: float) -> LawnPlan:
    """Plan the lawn of ``p`` for a robot whose wheels are ``half_track`` [m] off its centre."""
    return _Planner(p, half_track).plan()
