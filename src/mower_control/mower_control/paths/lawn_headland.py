"""The headland rings of a lawn plan (``mower_control.paths.lawn``; docs/lawns.md): rings
along the free space's boundary, the lawn's edge and every keep-out zone, one spacing further
in each, and where each can be entered."""

from __future__ import annotations

import functools
import math
from typing import Callable, NamedTuple

import numpy as np
from scipy.optimize import brentq
from shapely.geometry import LinearRing, Polygon
from shapely.geometry.polygon import orient

from mower_control.geometry import wrap_to_pi
from mower_control.paths import path_builder as pb
from mower_control.paths.lawn_geometry import MITRE, boundary_rings, corner_offset, reflex_turns
from mower_control.paths.path_params import LawnParams

# How far [m] a headland ring may be simplified so that its corners can be rounded, in turn.
RING_FIT_M = (0.005, 0.01, 0.02, 0.04, 0.08)
# The radii, in turn_radius, by which an inset whose rings do not fit is opened.
RING_OPENING = (1.0, 2.0, 3.0)
# The moves of RING_FIT_M tried first: within the overlap of the default cut.
FIT_SMALL = 3
# The least piece [m^2] an opened ring leaves out that the plan reports.
CUT_OFF_M2 = 0.01
# Kept inside the free space [m] beyond the least margin its rings' corners need (``ring_margin``).
RING_TOLERANCE = 1e-4


def reflex_corner_radius(reflex_radius: float, radius: float, transition: float) -> float:
    """The arc radius [m] of a ring's reflex corner, round the corner of a zone or of the lawn
    ``reflex_radius`` [m] from the ring's edges: centred on that corner where it can be (the
    clothoids put the arc's circle the shift ``L^2 / (24 r)`` farther from the edges than its
    radius ``r``), never below ``radius`` (``turn_radius``)."""
    shift = transition ** 2 / (24.0 * reflex_radius)
    return max(radius, reflex_radius - shift)


def ring_margin(free: Polygon, p: LawnParams, radius: float) -> float:
    """How far [m] the outermost rings keep inside the free space's edge, so that their
    rounded corners stay in it: the least margin that keeps every reflex corner's closest
    point ``inflation`` or more from the corner of the zone or lawn it turns round.

    A convex corner (clothoids and an arc between two edges) stays between its edges' lines:
    its heading turns one way through less than a half turn. A reflex corner turns round the
    corner ``Z`` of a zone (or of the lawn: the inner corner of an L), whose edges lie
    ``r0 = inflation + margin`` from the ring's. Its middle, on the bisector, is its closest
    point to ``Z``: ``r0 / cos(turn / 2)`` (the ring's vertex) less how far the rounding passes
    inside the vertex (``corner_offset``). With an arc centred on ``Z`` that is the arc's radius,
    ``r0 - L^2 / (24 r0)``: the clothoids stay outside the arc's circle (their curvature rises
    monotonically, so their osculating circles are nested: the Tait-Kneser theorem). A corner
    of a few degrees (a round bed's polygon) is two clothoids and no arc, and passes closer.

    More than needed leaves an unmown strip of the margin's width all along the edge: a fixed
    ``L^2 / (12 turn_radius)`` (3.3 mm) left 0.12 m^2 of the example lawn's 54.7 m^2 unmown."""
    length = p.transition_length

    def deficit(turn: float, margin: float) -> float:
        r0 = p.inflation + margin
        arc = reflex_corner_radius(r0, radius, length)
        closest = r0 / math.cos(0.5 * turn) - corner_offset(-turn, arc, length)
        return p.inflation - closest

    margin = 0.0
    for turn in np.unique(np.round(-reflex_turns(free), 9)):
        if turn >= math.pi - 1e-6 or deficit(turn, margin) <= 0.0:
            continue
        high = 2.0 * max(margin, 1e-3)
        while deficit(turn, high) > 0.0 and high < 1.0:
            high *= 2.0
        margin = float(brentq(lambda m: deficit(turn, m), margin, high, xtol=1e-7))
    # The series of the shift and the corners' sampling are good to microns.
    return margin + RING_TOLERANCE if margin > 0.0 else 0.0


class Entry(NamedTuple):
    """Where a piece of the plan (a cell, a ring) can be entered, and its builder."""

    x: float
    y: float
    yaw: float
    build: Callable[['pb.SegmentBuilder'], None]


class Headland:
    """The rings of ``free`` (the mitred free space) for the lawn ``p``: ``ring_count`` of
    them, corners rounded by ``radius`` [m]; an entry needs ``2 lead`` [m] of straight."""

    def __init__(self, free: Polygon, p: LawnParams, ring_count: int, radius: float,
                 lead: float) -> None:
        self.free, self.p, self.ring_count = free, p, ring_count
        self.radius, self.lead, self.spacing = radius, lead, p.spacing
        # A point of each piece of grass an opened ring leaves outside it (``_inset_entries``).
        self.cut_off: list[tuple[float, float]] = []
        self.margin = 0.0             # the outermost rings' inset [m] (``entries``)

    def entries(self) -> tuple[list[list[Entry]], list[tuple[float, float]]]:
        """The entries of every headland ring, and a point of each ring that could not be
        planned (where two insets meet, in a notch narrower than a ring needs)."""
        p = self.p
        margin = ring_margin(self.free, p, self.radius)
        self.margin = margin
        entries: list[list[Entry]] = []
        unplanned: list[tuple[float, float]] = []
        for j in range(self.ring_count):
            inset = j * self.spacing + margin
            poly = self.free.buffer(-inset, **MITRE) if inset > 0.0 else self.free
            for part in getattr(poly, 'geoms', [poly]):
                if not part.is_empty:
                    found, failed = self._inset_entries(orient(part), inset)
                    entries += found
                    unplanned += failed
            if j > 0:
                entries += self._pinched_rings(inset - 0.5 * self.spacing, poly)
        return entries, unplanned

    def _pinched_rings(self, inset: float, deeper: Polygon) -> list[list[Entry]]:
        """The rings round zones at ``inset`` [m] whose ring one spacing deeper (``deeper``)
        is gone: where a zone comes within a few rings of the edge or of another zone, the
        two sides' insets meet in the corridor between them before their rings do, and the
        grass along the corridor's middle would be left between the last rings of either
        side. A ring round the zone half a spacing deeper than the last one laid mows it.

        A zone's ring is gone one spacing deeper when no hole of ``deeper`` holds the zone,
        or the hole that does holds another zone too (two zones' insets merged)."""
        poly = self.free.buffer(-inset, **MITRE)
        holes = [(orient(part), ring) for part in getattr(poly, 'geoms', [poly])
                 if not part.is_empty for ring in boundary_rings(orient(part))[1:]]
        deep_holes = [Polygon(ring) for part in getattr(deeper, 'geoms', [deeper])
                      if not part.is_empty for ring in boundary_rings(orient(part))[1:]]
        owner = []
        for _, ring in holes:
            inside = Polygon(ring).representative_point()
            owner.append(next((i for i, h in enumerate(deep_holes) if h.contains(inside)), None))
        rings = []
        for (part, ring), home in zip(holes, owner):
            if home is not None and owner.count(home) == 1:
                continue
            found = self.ring_entries(ring, self.p.inflation + inset, hole=True) or \
                self._fitted_ring_entries(part, ring, True)
            if found:
                rings.append(found)
        return rings

    def _inset_entries(self, part: Polygon, inset: float
                       ) -> tuple[list[list[Entry]], list[tuple[float, float]]]:
        """The rings of one part of an inset: as they are, else opened (shrunk, then grown
        back: shapely's buffers) by each radius of ``RING_OPENING`` in turn. Where a zone
        comes near the edge, the inset's rings meet in a cusp no rounded corner fits; the
        opened inset has none narrower than its radius. Each is tried with the small moves of
        ``RING_FIT_M`` first (a ring moved in by more than the stripes' overlap leaves a
        band of grass between it and the ring outside it), then with all of them."""
        best: tuple[list[list[Entry]], Polygon, list[tuple[float, float]]] | None = None
        shapes = [part] + [None] * len(RING_OPENING)
        for tols in (RING_FIT_M[:FIT_SMALL], RING_FIT_M):
            for i, scale in enumerate((0.0,) + RING_OPENING):
                if shapes[i] is None:
                    radius = scale * self.radius
                    shapes[i] = part.buffer(-radius, **MITRE).buffer(radius, **MITRE)
                shape = shapes[i]
                found: list[list[Entry]] = []
                failed: list[tuple[float, float]] = []
                for piece in getattr(shape, 'geoms', [shape]):
                    if not piece.is_empty:
                        more = self._part_entries(orient(piece), inset, tols)
                        found, failed = found + more[0], failed + more[1]
                if found and not failed:
                    return found, self._cut_off(part, shape, failed)
                if found and (best is None or len(failed) < len(best[2])):
                    best = found, shape, failed
        if best is None:
            return self._part_entries(part, inset, RING_FIT_M)
        return best[0], self._cut_off(part, best[1], best[2])

    def _cut_off(self, part: Polygon, shape: Polygon, failed: list[tuple[float, float]]
                 ) -> list[tuple[float, float]]:
        """Note a point of each piece of ``part`` that the (opened) ``shape`` leaves out, of
        ``CUT_OFF_M2`` or more (a notch, a tab the rings no longer follow), and pass
        ``failed`` on."""
        if shape is not part:
            rest = part.difference(shape)
            for piece in getattr(rest, 'geoms', [rest]):
                if piece.area >= CUT_OFF_M2:
                    point = piece.representative_point()
                    self.cut_off.append((round(point.x, 3), round(point.y, 3)))
        return failed

    def _part_entries(self, part: Polygon, inset: float, tols: tuple[float, ...]
                      ) -> tuple[list[list[Entry]], list[tuple[float, float]]]:
        """The entries of each ring of one part of an inset, and a point of each that fails."""
        found_rings: list[list[Entry]] = []
        failed: list[tuple[float, float]] = []
        for k, ring in enumerate(boundary_rings(part)):
            found = self.ring_entries(ring, self.p.inflation + inset, hole=k > 0)
            if not found:
                found = self._fitted_ring_entries(part, ring, k > 0, tols)
            if found:
                found_rings.append(found)
            else:
                point = LinearRing(ring).representative_point()
                failed.append((round(point.x, 3), round(point.y, 3)))
        return found_rings, failed

    def _fitted_ring_entries(self, part: Polygon, ring: np.ndarray, hole: bool,
                             tols: tuple[float, ...] = RING_FIT_M) -> list[Entry]:
        """A ring whose edges are too short for their rounded corners (a round bed drawn
        with many vertices), simplified until they are long enough: the ring is moved into
        its region by ``tol`` and simplified by as much (shapely's Douglas-Peucker), so it
        stays in the free space and within ``2 tol`` of the ring, for the smallest ``tol`` of
        ``tols`` that fits."""
        inside = part.buffer(1e-9)
        for tol in tols:
            shape = Polygon(ring).buffer(tol if hole else -tol, **MITRE)
            if not isinstance(shape, Polygon) or shape.is_empty:
                return []
            fitted = orient(shape.simplify(tol), sign=-1.0 if hole else 1.0)
            if not isinstance(fitted, Polygon) or fitted.is_empty or \
                    not inside.covers(fitted.exterior):
                return []
            # Its corners are the simplification's, not a zone's: rounded by turn_radius,
            # which cuts a reflex corner of a few degrees by far less than ``tol``.
            found = self.ring_entries(np.asarray(fitted.exterior.coords)[:-1], self.radius,
                                      hole)
            if found:
                return found
        return []

    def ring_entries(self, ring: np.ndarray, reflex_radius: float,
                     hole: bool = False) -> list[Entry]:
        """Where a headland ring can be entered: mid-edge, either way round.

        An entry needs a straight of ``2 lead`` for the transfers' straight lead in and out.
        Round a keep-out zone (``hole``) a ring with no straight that long (a round bed) is
        entered mid-edge all the same: the transfers' leads then run on along the edge's
        line beyond its corners, on the grass side of the ring, in the free space.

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
                radius = reflex_corner_radius(reflex_radius, self.radius,
                                              self.p.transition_length)
            corner = pb.corner_pieces(turn, radius, self.p.transition_length)
            cuts.append(pb.corner_cutback(corner) if corner else 0.0)
            radii.append(radius)
        lengths = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
        if any(lengths[i] < cuts[i] + cuts[(i + 1) % n] for i in range(n)):
            return []        # too thin for its rounded corners (where two insets meet)
        rooms = [lengths[i] - cuts[i] - cuts[(i + 1) % n] for i in range(n)]
        least = 2.0 * self.lead if not hole or max(rooms) >= 2.0 * self.lead else 1e-9
        entries = []
        for i in range(n):
            a, b = ring[i], ring[(i + 1) % n]
            length = float(lengths[i])
            if rooms[i] < least:
                continue
            for forward in (True, False):
                f = 0.5 * (cuts[i] + length - cuts[(i + 1) % n]) / length
                point = a + f * (b - a)
                index = [(i + 1 + k) % n for k in range(n)] if forward else \
                    [(i - k) % n for k in range(n)]
                order = [point] + [ring[k] for k in index] + [point]
                yaw = math.atan2(*(order[1] - point)[::-1])
                entries.append(Entry(float(point[0]), float(point[1]), yaw, functools.partial(
                    self._build_ring, order, [radii[k] for k in index])))
        return entries

    def _build_ring(self, points: list[np.ndarray], radii: list[float],
                    builder: pb.SegmentBuilder) -> None:
        p = self.p
        builder.polyline([tuple(q) for q in points], radii, p.transition_length,
                         p.line_speed, p.turn_speed, 'headland')
