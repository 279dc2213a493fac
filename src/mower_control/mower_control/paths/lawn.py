"""Coverage planning over a lawn polygon with keep-out zones (the ``lawn`` path kind).

The geometry is shapely's (clipping, buffering, containment); the path is the same segment and
speed table as the detour's (``references``), built from the shapes of ``path_builder``.
The plan (docs/lawns.md):

1. **Free space** of the robot's centre: the lawn shrunk by half the robot's width plus a
   clearance, minus every keep-out zone grown by the same (mitred corners, so every edge is
   straight).
2. **Stripes** ``spacing = cutting_width - overlap`` apart at the stripe angle, clipped
   to where the room a stripe's end needs (its turn, a transfer's lead-out, the headland
   ahead) lies in the free space; beside an edge they run along, the first continues the
   headland rings (``lawn_geometry.stripe_region``, ``stripe_phase``).
   The stripe angle is given, or ``auto``: of the axes and the free space's longest edge
   directions, the one whose built plan is the shortest mission.
3. **Cells** (boustrophedon decomposition): consecutive stripes whose pieces overlap one to one
   form a cell; a keep-out zone or a notch of the boundary that splits the stripes starts new
   cells. A cell is mown back and forth, its stripes joined by half turns (spacing >= 2
   turn_radius) or, closer, by omega turns of ``turn_radius`` (``path_builder``).
4. **Headland** (``lawn_headland``): rings around the free space's boundary (the lawn's edge
   and every keep-out zone), inset by the spacing one after the other, their corners rounded
   by ``turn_radius``; as many as close the gap between the boundary and the ends of the
   stripes.
5. **Transfers** between cells and headland rings, from the nearest of each piece's entries:
   the shortest path through the free space (a visibility graph of its corners, shrunk so the
   rounded corners keep clear), its corners rounded like the headland's.

Every piece of the result is checked to lie in the free space as it is laid.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from shapely.affinity import rotate
from shapely.geometry import MultiPolygon, Polygon

from mower_control.errors import PathError
from mower_control.geometry import wrap_to_pi
from mower_control.paths import path_builder as pb
from mower_control.paths.lawn_geometry import (MITRE, Stripe, cells, corner_clearance,
                                               free_space, lawn_geometry, mowable_area,
                                               end_room, stripe_phase, stripe_region,
                                               stripes)
from mower_control.paths.lawn_headland import Entry, Headland
from mower_control.paths.lawn_routing import Router, check_inside, inside_region
from mower_control.paths.path_params import LawnParams
from mower_control.paths.references import ReferencePath, half_turn_pieces, speed_profile

__all__ = ['LawnPlan', 'plan_lawn']


# -- the plan ---------------------------------------------------------------------------------
class LawnPlan(NamedTuple):
    """A planned lawn: the path and what the coverage report needs."""

    path: ReferencePath
    lawn: Polygon
    keep_outs: list[Polygon]
    free: Polygon
    mowable: Polygon
    stripe_angle: float            # [rad]
    turn_shape: str                # 'half' or 'omega'
    cell_count: int
    headland_rings: int
    kinds: tuple[str, ...]         # per segment: 'stripe', 'turn', 'headland', 'transfer'
    # With auto_stripe_angle: each candidate angle [rad] and its plan's mission time [s]
    # (nan: no plan at that angle).
    stripe_candidates: tuple[tuple[float, float], ...] = ()
    # A point [m] of each headland ring that could not be planned (where two insets meet).
    unplanned_rings: tuple[tuple[float, float], ...] = ()
    # A point [m] of each piece of grass a headland ring was opened round (a tab, a notch or a
    # corridor narrower than its rounded corners), which its ring does not follow.
    opened_rings: tuple[tuple[float, float], ...] = ()


class _Tries:
    """The options of one step of ``_Planner._lay`` and the next one to try: each entry,
    nearest first, with the wide manoeuvres, then each again with the others."""

    def __init__(self, here: tuple[float, float], ordered: list[tuple[int, Entry]]) -> None:
        self.here = here                  # where the step starts
        self.ordered = ordered            # (piece index, entry), nearest first
        self.count = len(MANOEUVRES) * len(ordered)
        self.next = 0

    def take(self) -> tuple[int, int, Entry]:
        """The next option: (manoeuvres, piece index, entry)."""
        manoeuvres, k = divmod(self.next, len(self.ordered))
        self.next += 1
        return (manoeuvres, *self.ordered[k])


class _Laid(NamedTuple):
    """A piece laid: the step's options, the builder's mark before it, where it was."""

    tries: _Tries
    mark: tuple
    position: int                         # its index in the pieces left
    piece: list[Entry]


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
        # A transfer leaves a stripe's end straight ahead by ``lead`` before its first corner
        # (at most SHARP), and enters the next one so: the headland has room for both.
        self.lead = pb.corner_cutback(pb.corner_pieces(SHARP, self.radius,
                                                       self.transition)) + 5e-3
        auto_headland = max(self.bulge, self.lead + self.clear) + 0.01
        self.headland = p.headland_width if p.headland_width > 0.0 else auto_headland
        if self.headland < self.bulge:
            raise PathError(f'lawn.headland_width = {self.headland} m is less than the '
                            f'{self.bulge:.3f} m a {self.turn_shape} turn reaches beyond a '
                            'stripe\'s end')
        region = self.free.buffer(-self.headland, **MITRE)
        if region.is_empty:
            raise PathError(f'the lawn is too narrow for one stripe: after the headland of '
                            f'{self.headland:.3f} m the turns need, no room is left')
        self.region = region
        half_cut = 0.5 * p.cutting_width
        if p.headland_rings >= 0:
            self.ring_count = p.headland_rings
        else:
            gap = self.headland - self.clear - half_cut
            self.ring_count = max(1, int(math.ceil(gap / self.spacing - 1e-9)) + 1)
        self.nav = self.free.buffer(-self.clear, **MITRE)
        if isinstance(self.nav, MultiPolygon):
            # The free space is one piece, but narrows somewhere to less than a rounded
            # corner needs on either side: no transfer can pass there.
            parts = sorted(self.nav.geoms, key=lambda g: -g.area)
            point = parts[-1].representative_point()
            raise PathError(f'the lawn narrows to less than 2 x {self.clear:.3f} m of free '
                            'space (what a rounded corner needs) between '
                            f'{len(parts)} parts: the robot cannot drive to the smallest, '
                            f'near ({point.x:.2f}, {point.y:.2f})')

    def _choose_turn(self) -> None:
        p, s = self.p, self.spacing
        self._turns: dict[tuple[str, float], list[pb.Piece]] = {}
        if s >= 2.0 * self.radius - 1e-12:
            self.turn_shape = 'half'
        elif p.turn_shape == 'half_circle':
            raise PathError(f'lawn.cutting_width = {p.cutting_width} m (minus overlap '
                            f'{p.overlap} m) spaces the stripes {s:.3f} m apart, below the '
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
    def candidate_angles(self) -> list[float]:
        """The stripe angles an automatic choice builds [rad, 0 ... pi): the axes, then the
        directions of the free space's ``EDGE_DIRECTIONS`` longest edges (edges of one
        direction counted together), as coverage planners try them."""
        ring = np.asarray(self.free.exterior.coords)
        edges = np.diff(ring, axis=0)
        directions: list[list[float]] = []            # [angle, total length]
        for angle, length in zip(np.arctan2(edges[:, 1], edges[:, 0]) % math.pi,
                                 np.hypot(edges[:, 0], edges[:, 1])):
            for d in directions:
                if abs(wrap_to_pi(2 * (angle - d[0]))) <= 2e-3:
                    d[1] += float(length)
                    break
            else:
                directions.append([float(angle), float(length)])
        directions.sort(key=lambda d: -d[1])
        unique: list[float] = []
        for a in [0.0, 0.5 * math.pi] + [d[0] for d in directions[:EDGE_DIRECTIONS]]:
            if all(abs(wrap_to_pi(2 * (a - b))) > 2e-3 for b in unique):
                unique.append(a)
        return unique

    # -- building -----------------------------------------------------------------------------
    def plan(self) -> LawnPlan:
        """The plan at ``stripe_angle``, or with ``auto_stripe_angle`` the one of the shortest
        mission among the plans built at each candidate angle (the headland rings and the
        transfers' graph, the same at every angle, are made once)."""
        p = self.p
        headland = Headland(self.free, p, self.ring_count, self.radius, self.lead)
        rings, self.unplanned = headland.entries()
        # Beside an edge the stripes run along, the first stripe continues the rings: one
        # spacing in from the innermost (``wanted``), and none so near the edge that the
        # rings mow all it would.
        self.wanted = headland.margin + self.ring_count * self.spacing
        self.room = end_room(self.turn_pieces(1.0), self.lead, self.clear, self.headland,
                             self.wanted - self.spacing + 1e-6, 0.01)
        self.opened = headland.cut_off
        self.router = Router(self.nav, self.exact_free, self.radius, self.transition)
        self.inside = inside_region(self.exact_free)
        self.manoeuvres = 0           # the transfers' manoeuvres (MANOEUVRES, _transfer)
        if not p.auto_stripe_angle:
            return self._plan_at(p.stripe_angle, rings)
        best: LawnPlan | None = None
        table: list[tuple[float, float]] = []
        refused: PathError | None = None
        for angle in self.candidate_angles():
            try:
                plan = self._plan_at(angle, rings)
            except PathError as err:
                table.append((angle, math.nan))         # no plan at this angle
                refused = err
                continue
            table.append((angle, plan.path.duration))
            if best is None or plan.path.duration < best.path.duration:
                best = plan
        if best is None:
            assert refused is not None
            raise refused
        return best._replace(stripe_candidates=tuple(table))

    def _plan_at(self, angle: float, rings: list[list[Entry]]) -> LawnPlan:
        p = self.p
        self.angle = angle
        cos_a, sin_a = math.cos(angle), math.sin(angle)
        self.to_world = lambda x, y: (x * cos_a - y * sin_a, x * sin_a + y * cos_a)

        def frame(poly: Polygon) -> Polygon:      # into the stripe frame
            return rotate(poly, -angle, origin=(0.0, 0.0), use_radians=True)
        rotated = frame(self.free)
        if p.headland_width > 0.0:    # a headland_width given holds on every side
            region, beside = frame(self.region), self.headland
        else:
            region = stripe_region(rotated, frame(self.nav), self.room)
            beside = float(np.max(self.room[:, 1]))
        phase = stripe_phase(rotated, region, self.spacing, beside, self.wanted)
        cell_list = cells(stripes(region, self.spacing, phase),
                          min_length=max(0.05, 2.0 * p.transition_length),
                          max_step=self.spacing)
        if not cell_list:
            raise PathError('the lawn is too narrow for one stripe: no stripe fits between the '
                            f'headlands ({self.headland:.3f} m from the free space\'s edge)')
        pieces: list[list[Entry]] = [self._cell_entries(c) for c in cell_list]
        pieces += rings
        builder = pb.SegmentBuilder(p.start_x, p.start_y, p.start_yaw)
        self._last: PathError | None = None
        self._backtracks = 0
        self._dead_end: tuple[float, float] | None = None
        if not self._lay(builder, pieces):
            here = self._dead_end or (builder.x, builder.y)
            raise PathError(f'no way found from ({here[0]:.2f}, {here[1]:.2f}) to the '
                            f'rest of the lawn: {self._last}')
        segments, caps = builder.table()
        kappa = np.maximum(np.abs(segments[:, 5]),
                           np.abs(segments[:, 5] + segments[:, 6] * segments[:, 1]))
        caps = np.minimum(caps, p.max_ground_speed / (1.0 + self.half_track * kappa))
        phases = speed_profile(segments[:, 1], caps, p.max_acceleration, start_speed=0.0)
        path = ReferencePath(segments, phases)
        return LawnPlan(path, self.lawn, self.zones, self.exact_free,
                        mowable_area(self.lawn, self.zones, self.exact_free, p.cutting_width),
                        angle, self.turn_shape, len(cell_list), self.ring_count,
                        tuple(builder.kinds), unplanned_rings=tuple(self.unplanned),
                        opened_rings=tuple(self.opened))

    def _lay(self, builder: pb.SegmentBuilder, pieces: list[list[Entry]]) -> bool:
        """Lay every piece, the nearest entry next (a depth-first search): where no piece
        can be reached from a piece's end (a stripe's end in a corner of the free space, on a
        diagonal), that piece is taken up again and the next option tried, at most
        ``BACKTRACKS`` times in a plan. The first plan found is the greedy one's wherever
        the greedy order reaches the end. The search keeps its own stack: an orchard of a few
        hundred trees has a thousand pieces, deeper than Python's recursion limit."""
        laid: list[_Laid] = []           # the pieces laid so far, each with its options
        step = self._tries(builder, pieces)
        while True:
            if step is None:
                return True               # every piece laid
            tries = step
            placed = False
            while tries.next < tries.count:
                manoeuvres, i, entry = tries.take()
                mark = builder.mark()
                self.manoeuvres = manoeuvres
                try:
                    self._transfer(builder, entry)
                    entry.build(builder)
                    # Each piece in the free space as it is laid, so that one that is not
                    # gives way to the next option instead of failing the plan.
                    check_inside(np.array(builder.rows[mark[0]:]), self.inside)
                except PathError as err:
                    builder.rollback(mark)
                    self._last = err
                    continue
                laid.append(_Laid(tries, mark, i, pieces.pop(i)))
                step = self._tries(builder, pieces)
                placed = True
                break
            if placed:
                continue
            if self._dead_end is None:
                self._dead_end = tries.here   # where the first dead end was met
            while laid:                   # a dead end: take the last piece up again
                last = laid.pop()
                builder.rollback(last.mark)
                pieces.insert(last.position, last.piece)
                self._backtracks += 1
                if self._backtracks <= BACKTRACKS:
                    step = last.tries     # its next option
                    break
            else:
                return False

    @staticmethod
    def _tries(builder: pb.SegmentBuilder, pieces: list[list[Entry]]) -> '_Tries | None':
        """The options from the builder's end, in the order they are tried: the wide
        manoeuvres onto the transfers first, for every entry, nearest first; the others only
        where none of them found a way (a stripe's end in a corner of the free space). None
        when no piece is left."""
        if not pieces:
            return None
        x, y = builder.x, builder.y
        near = sorted([(math.hypot(e.x - x, e.y - y), i, k)        # (distance, piece, entry)
                       for i, entries in enumerate(pieces) for k, e in enumerate(entries)])
        return _Tries((x, y), [(i, pieces[i][k]) for _, i, k in near])

    def _cell_entries(self, cell: list[Stripe]) -> list[Entry]:
        entries = []
        for order in (cell, cell[::-1]):
            for direction in (1.0, -1.0):
                first = order[0]
                x = first.x0 if direction > 0 else first.x1
                wx, wy = self.to_world(x, first.y)
                yaw = self.angle + (0.0 if direction > 0 else math.pi)
                entries.append(Entry(wx, wy, yaw, functools.partial(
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
                raise PathError('internal: a stripe of negative length')
            builder.line(max(0.0, length), p.line_speed, 'stripe')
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

    def _transfer(self, builder: pb.SegmentBuilder, entry: Entry) -> None:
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
        # The manoeuvres of ``self.manoeuvres``: short ones for a stripe's end in a corner of
        # the free space, where a wide one leaves it on either side.
        sides = [(side, f * lead) for steps in MANOEUVRES[self.manoeuvres]
                 for side in (1.0, -1.0) for f in steps]
        if abs(wrap_to_pi(across - builder.yaw)) > SHARP:
            heads = [[here, out, _beside(out, builder.yaw, into, step, side)]
                     for side, step in sides]
        if abs(wrap_to_pi(entry.yaw - across)) > SHARP:
            tails = [[_beside(into, entry.yaw, out, step, side), into, (entry.x, entry.y)]
                     for side, step in sides]
        last: PathError | None = None
        mark = builder.mark()
        for head in heads:
            for tail in tails:
                try:
                    route = self.router.route(head[-1], tail[0])
                    points = head + route[1:-1] + tail
                    points = self.router.fit_corners([
                        q for k, q in enumerate(points)
                        if k == 0 or math.dist(q, points[k - 1]) > 1e-9])
                    builder.polyline(points, self.radius, self.transition, self.p.line_speed,
                                     self.p.turn_speed, 'transfer')
                except PathError as err:
                    builder.rollback(mark)
                    last = err
                    continue
                return
        assert last is not None
        raise last


SHARP = math.radians(95.0)   # a transfer turns at most this much at one corner of its ends
# The distances [leads] a transfer's turn of more than SHARP puts its two corners apart, tried
# in turn: wide, then wide and short, then short only.
MANOEUVRES = (((3.0, 2.2),), ((3.0, 2.2), (1.6, 1.2)), ((1.6, 1.2),))
# How many laid pieces a plan may take up again when the order comes to a dead end.
BACKTRACKS = 40
# Edge directions of the free space an automatic stripe angle tries, besides the axes.
EDGE_DIRECTIONS = 4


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
