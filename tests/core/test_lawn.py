"""The lawn planner, its turn shapes and the fitting of external plans: closed forms and
invariants (no ROS)."""

import math

import numpy as np
import pytest
import shapely

from mower_control.paths import path_builder as pb
from mower_control.errors import PathError
from mower_control.paths.lawn import plan_lawn
from mower_control.paths.path_params import LawnParams, PlanParams
from mower_control.paths.plans import fit_plan
from mower_control.paths.references import DetourParams, detour_path, reference_at, sample_segments
from mower_control.paths.trajectory import TrajectoryParams
from oracles import grid_covered_fraction

HALF_TRACK = 0.15
L_SHAPE = dict(boundary='0 0, 10 0, 10 4, 5 4, 5 8, 0 8',
               keep_outs='2 2, 3 2, 3 3, 2 3; 6.5 1.5, 7.5 1.5, 7.5 2.5, 6.5 2.5',
               start_x=0.5, start_y=0.5)


def test_a_rectangle_as_a_polygon_gives_the_detours_stripes_and_turns():
    # The detour's 10 m x 6 m lawn with stripes 1 m apart from (0, 1): as a polygon that
    # holds its turns (1 m beyond each end), the robot's 0.25 m inflation and a 0.75 m
    # headland put the stripes on y = 1 ... 5 from x = 0 to 10.
    detour = DetourParams(transition_length=0.2)
    lawn = LawnParams(boundary='-1 0, 11 0, 11 6, -1 6', cutting_width=1.0, overlap=0.0,
                      robot_width=0.4, clearance=0.05, headland_width=0.75, headland_rings=0,
                      turn_radius=0.5, transition_length=0.2, auto_stripe_angle=False,
                      stripe_angle=0.0, start_x=0.0, start_y=1.0, start_yaw=0.0)
    plan = plan_lawn(lawn, HALF_TRACK)
    expected = detour_path(detour).segments
    assert plan.turn_shape == 'half' and plan.cell_count == 1
    assert plan.path.segments.shape == expected.shape
    np.testing.assert_allclose(plan.path.segments, expected, atol=1e-8)
    stripes = plan.path.segments[np.array(plan.kinds) == 'stripe']
    np.testing.assert_allclose(stripes[:, 3], [1, 2, 3, 4, 5], atol=1e-9)
    np.testing.assert_allclose(stripes[:, 1], 10.0, atol=1e-8)


@pytest.mark.parametrize('spacing, transition', [(0.1, 0.0), (0.3, 0.0), (0.3, 0.1),
                                                 (0.45, 0.0)])
def test_an_omega_turn_ends_abeam_on_the_next_pass_with_its_radius(spacing, transition):
    radius = 0.25
    pieces = pb.omega_turn_pieces(spacing, radius, transition, 1.0)
    x, y, yaw = pb.end_pose(pieces)
    assert (x, y) == pytest.approx((0.0, spacing), abs=1e-9)
    assert yaw == pytest.approx(math.pi, abs=1e-9)
    # No arc tighter than the radius; curvature continuous from piece to piece.
    curvatures = [abs(k) for _, k0, rate in pieces for k in (k0, k0 + rate * _)]
    assert max(curvatures) == pytest.approx(1.0 / radius)
    if transition:
        ends = [(k0, k0 + rate * length) for length, k0, rate in pieces]
        assert ends[0][0] == 0.0 and abs(ends[-1][1]) < 1e-12
        for (_, k_end), (k_next, _) in zip(ends[:-1], ends[1:]):
            assert k_next == pytest.approx(k_end, abs=1e-12)
    else:
        # The closed form: the swing is an arc of alpha, cos(alpha) = (s + 2r) / (4r).
        alpha = math.acos((spacing + 2 * radius) / (4 * radius))
        assert pieces[0][0] == pytest.approx(alpha * radius)


def test_at_twice_the_radius_the_omega_turn_is_the_half_circle():
    pieces = pb.omega_turn_pieces(0.5, 0.25, 0.0, 1.0)
    assert sum(q[0] for q in pieces) == pytest.approx(math.pi * 0.25)


def test_a_corner_starts_and_ends_on_its_lines_at_the_cutback():
    for angle in (0.3, math.pi / 2, -2.0):
        pieces = pb.corner_pieces(angle, 0.25, 0.1)
        cut = pb.corner_cutback(pieces)
        x, y, yaw = pb.end_pose(pieces)
        # The end lies on the second line, ``cut`` from the vertex (cut, 0).
        assert (x, y) == pytest.approx((cut + cut * math.cos(angle), cut * math.sin(angle)))
        assert yaw == pytest.approx(angle)


def test_the_l_shaped_plan_stays_in_the_free_space_and_covers_the_lawn():
    plan = plan_lawn(LawnParams(**L_SHAPE), HALF_TRACK)
    xy = sample_segments(plan.path.segments, 0.01)
    inside = shapely.contains_xy(plan.free.buffer(1e-6), xy[:, 0], xy[:, 1])
    assert inside.all()
    # The free space keeps half the robot's width plus the clearance from every wall.
    walls = shapely.union_all([plan.lawn.exterior] + [z.exterior for z in plan.keep_outs])
    assert shapely.distance(walls, shapely.points(xy)).min() >= 0.25 - 1e-6
    assert l_shape_meter(plan, xy[:, :2])['covered_fraction'] >= 0.98
    assert plan.turn_shape == 'omega' and plan.cell_count >= 3
    # The reference is continuous and its speed within the caps, ending at rest.
    assert reference_at(plan.path.segments, plan.path.phases, plan.path.duration).speed == 0.0
    assert plan.path.phases[:, 2].max() <= 0.1 + 1e-12


def test_the_stripe_angle_auto_chooses_the_long_side_of_a_long_lawn():
    long_lawn = LawnParams(boundary='0 0, 3 0, 3 20, 0 20', start_x=0.5, start_y=0.5)
    plan = plan_lawn(long_lawn, HALF_TRACK)
    assert plan.stripe_angle == pytest.approx(math.pi / 2)


@pytest.mark.parametrize('change, message', [
    (dict(boundary='0 0, 4 4, 4 0, 0 4'), 'self-intersecting boundary'),
    (dict(keep_outs='20 20, 21 20, 21 21'), 'lies outside the lawn'),
    (dict(keep_outs='9 1, 11 1, 11 2'), 'crosses the lawn boundary'),
    (dict(boundary='0 0, 10 0, 10 0.4, 0 0.4', keep_outs=''), 'too narrow for one stripe'),
    (dict(turn_shape='half_circle'), 'cutting_width'),
    (dict(boundary='0 0, 1 0, x 1'), 'vertex 3'),
])
def test_bad_lawns_are_refused_naming_the_problem(change, message):
    with pytest.raises(PathError, match=message):
        params = LawnParams(**{**L_SHAPE, **change})
        TrajectoryParams(path='lawn', lawn=params)
        plan_lawn(params, HALF_TRACK)


def test_a_turn_radius_below_half_the_track_is_refused():
    with pytest.raises(PathError, match='lawn.turn_radius'):
        TrajectoryParams(path='lawn', lawn=LawnParams(**L_SHAPE, turn_radius=0.1))


# -- external plans ---------------------------------------------------------------------
def circle_points(radius, count, turns=1.0):
    a = np.linspace(0.0, 2 * math.pi * turns, count)
    return np.column_stack([radius * np.sin(a), radius - radius * np.cos(a)])


def test_a_sampled_circle_comes_back_as_the_circle_its_chords_touch():
    # Each vertex is rounded by the arc tangent to both chords at their midpoints: for a
    # circle of radius r sampled every d theta that is the concentric circle of radius
    # r cos(d theta / 2), one arc after the other with no straight between.
    count = 200
    step = 2 * math.pi / (count - 1)
    points = circle_points(1.0, count)
    path = fit_plan(points, PlanParams(), HALF_TRACK, (0.0, 0.0))
    arcs = path.segments[path.segments[:, 5] != 0.0]
    assert len(arcs) == count - 2
    np.testing.assert_allclose(1.0 / arcs[:, 5], math.cos(step / 2), rtol=1e-9)
    lines = path.segments[path.segments[:, 5] == 0.0]
    assert lines[:, 1].max() <= 0.5 * 2 * math.sin(step / 2) + 1e-9   # half chords at the ends
    # No point of the path is farther from the poses' polygon than its sagitta.
    xy = sample_segments(path.segments, 0.005)
    radius = np.hypot(xy[:, 0], xy[:, 1] - 1.0)
    assert radius.min() >= math.cos(step / 2) - 1e-9 and radius.max() <= 1.0 + 1e-9


def test_a_plan_is_followed_from_its_point_nearest_the_robot():
    line = np.column_stack([np.linspace(0, 5, 51), np.zeros(51)])
    path = fit_plan(line, PlanParams(), HALF_TRACK, (2.0, 0.1), start_speed=0.05)
    assert (path.segments[0, 2], path.segments[0, 3]) == pytest.approx((2.0, 0.0), abs=0.011)
    assert path.length == pytest.approx(3.0, abs=0.011)
    assert path.phases[0, 2] == pytest.approx(0.05)


@pytest.mark.parametrize('points, message', [
    (np.array([[0.0, 0.0], [0.5, 0.0], [0.5, np.nan]]), 'pose 2 is not finite'),
    (np.array([[0.0, 0.0], [0.5, 0.0], [3.0, 0.0]]), 'poses 1 and 2 are 2.500 m apart'),
    (np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1]]), 'tighter than plan.min_turn_radius'),
    (np.array([[5.0, 5.0], [6.0, 5.0]]), 'from the robot'),
    (np.array([[0.0, 0.0]]), 'at least two poses'),
])
def test_bad_plans_are_refused_with_the_reason(points, message):
    with pytest.raises(PathError, match=message):
        fit_plan(points, PlanParams(), HALF_TRACK, (0.0, 0.0))


def l_shape_meter(plan, xy, chunks=None):
    from mower_sim.offline.coverage import CoverageMeter
    meter = CoverageMeter(plan, 0.35, 0.5)
    t = 0.01 * np.arange(len(xy))
    cuts = [0, len(xy)] if chunks is None else chunks
    for a, b in zip(cuts[:-1], cuts[1:]):
        meter.update(t[a:b], xy[a:b, 0], xy[a:b, 1])
    return meter.result()[0]


def test_the_covered_fraction_is_that_of_a_grid_counted_apart():
    # The L-shaped plan's first half of path: the swept-polygon figure against grid
    # points within half the cutting width of the path (round ends, where the cut's are flat:
    # a few cm^2 per stripe end, under 0.3 % of the lawn).
    plan = plan_lawn(LawnParams(**L_SHAPE), HALF_TRACK)
    xy = sample_segments(plan.path.segments, 0.01)[:, :2]
    part = xy[:int(0.5 * len(xy))]
    figures = l_shape_meter(plan, part)
    grid = grid_covered_fraction(plan.mowable, part, 0.35)
    assert 0.3 < grid < 0.9
    assert figures['covered_fraction'] == pytest.approx(grid, abs=4e-3)   # 0.7568, 0.7584


def test_the_coverage_of_a_run_cut_into_any_chunks_is_that_of_the_whole_run():
    plan = plan_lawn(LawnParams(**L_SHAPE), HALF_TRACK)
    xy = sample_segments(plan.path.segments, 0.01)[:, :2][::3]
    whole = l_shape_meter(plan, xy)
    cuts = np.unique(np.r_[0, np.random.default_rng(4).integers(1, len(xy), 40), len(xy)])
    assert l_shape_meter(plan, xy, list(cuts)) == whole
    assert whole['missed_patches'] and whole['stripe_angle_rad'] == plan.stripe_angle


def test_the_meter_unions_its_blocks_in_pieces_of_doubling_size_to_the_same_area():
    # The mowed area is kept as pieces of 2^k blocks (a binary counter), so no union grows
    # with the mission (mower-sim bench-lawn: coverage_meter.late_over_early); the area is
    # that of one union of every block's strip.
    from shapely.ops import unary_union
    from mower_sim.offline.coverage import CoverageMeter, swept_area, thin
    plan = plan_lawn(LawnParams(**L_SHAPE), HALF_TRACK)
    xy = sample_segments(plan.path.segments, 0.01)[:, :2][:45000]
    meter = CoverageMeter(plan, 0.35, 0.5)
    meter.update(0.01 * np.arange(len(xy)), xy[:, 0], xy[:, 1])
    blocks = len(xy) // meter.BLOCK                               # 45, held rows aside
    levels = [level for level, _ in meter._pieces]
    assert levels == sorted(levels, reverse=True) and len(levels) == bin(blocks).count('1')
    strips = [swept_area(thin(*xy[max(0, k * meter.BLOCK - 1):(k + 1) * meter.BLOCK].T), 0.35)
              for k in range(blocks)]
    assert meter.mowed.area == pytest.approx(unary_union(strips).area, rel=1e-9)


def test_a_missed_ring_round_a_keep_out_zone_is_located_on_the_ring():
    from shapely.geometry import box
    from mower_sim.offline.coverage import missed_patches
    zone = box(4.0, 4.0, 6.0, 6.0)
    ring = zone.buffer(0.3, join_style='mitre').difference(zone)
    patch, = missed_patches(ring)
    point = shapely.points(patch['x'], patch['y'])
    assert ring.buffer(1e-3).contains(point) and not zone.contains(point)
    assert patch['bounds_m'] == pytest.approx([3.7, 3.7, 6.3, 6.3], abs=1e-3)
    assert patch['area_m2'] == pytest.approx(ring.area, abs=1e-4)


def polygon_text(cx, cy, rx, n, ry=None):
    """``n`` vertices on the ellipse of half-axes ``rx``, ``ry`` [m] about ``(cx, cy)``."""
    ry = rx if ry is None else ry
    return ', '.join(f'{cx + rx * math.cos(2 * math.pi * i / n):.4f} '
                     f'{cy + ry * math.sin(2 * math.pi * i / n):.4f}' for i in range(n))


def test_the_rings_keep_no_more_from_the_edge_than_their_corners_need():
    # Square zones: every reflex corner is an arc centred on the zone's corner, whose
    # clothoids put it L^2 / (24 r0) nearer the corner than its edges; the margin is that
    # shift at the inflation (closed form), and the first ring runs that far from the walls.
    # A fixed 3.3 mm (L^2 / 12 r) left an unmown strip of it all along the edge.
    from mower_control.paths.lawn_geometry import free_space
    from mower_control.paths.lawn_headland import RING_TOLERANCE, ring_margin
    lawn = LawnParams(**L_SHAPE)
    plan = plan_lawn(lawn, HALF_TRACK)
    free = free_space(plan.lawn, plan.keep_outs, lawn.inflation)
    margin = ring_margin(free, lawn, lawn.turn_radius)
    assert margin == pytest.approx(
        lawn.transition_length ** 2 / (24.0 * lawn.inflation) + RING_TOLERANCE, abs=2e-6)
    xy = sample_segments(plan.path.segments[np.array(plan.kinds) == 'headland'], 0.01)
    walls = shapely.union_all([plan.lawn.exterior] + [z.exterior for z in plan.keep_outs])
    distance = shapely.distance(walls, shapely.points(xy))
    assert distance.min() >= lawn.inflation - 1e-6
    first_ring = distance[distance < lawn.inflation + 0.01]
    assert np.median(first_ring) == pytest.approx(lawn.inflation + margin, abs=1e-5)
    # A bed drawn as a 24-gon turns by 15 degrees at each corner: two clothoids, no arc,
    # which pass nearer their vertex than an arc would: a larger margin keeps them clear.
    bed = LawnParams(boundary='0 0, 10 0, 10 8, 0 8', keep_outs=polygon_text(5, 4, 1.5, 24),
                     start_x=0.5, start_y=0.5)
    bed_plan = plan_lawn(bed, HALF_TRACK)
    bed_free = free_space(bed_plan.lawn, bed_plan.keep_outs, bed.inflation)
    assert ring_margin(bed_free, bed, bed.turn_radius) > margin


def test_the_stripes_lie_where_the_room_their_ends_need_fits_in_the_free_space():
    # The region of the stripes at 0.3 rad on an L is its erosion by the room a stripe's end
    # needs: a point is in it exactly when that polygon about it lies in the free space (and
    # the point in the transfers' graph). The room holds its turn both ways and sides, the
    # transfer's lead-out with its clearance, and the headland (0.81 m) where it is no wider
    # across than those (0.48 m): the region keeps 0.81 m from the edges the stripes end at,
    # 0.48 m from those they run along.
    from shapely.affinity import rotate, translate
    from mower_control.paths.lawn_geometry import end_room, stripe_region
    turn = pb.omega_turn_pieces(0.3, 0.25, 0.1, 1.0)
    room = end_room(turn, 0.33, 0.468, 0.807, 0.0, 0.01)
    shape = shapely.Polygon(room)
    assert shape.is_valid and shape.convex_hull.equals_exact(shape, 1e-9)
    assert np.max(room[:, 0]) == pytest.approx(0.807, abs=1e-3)
    assert np.max(room[:, 1]) == pytest.approx(0.478, abs=1e-3)
    assert shapely.Polygon(-room).symmetric_difference(shape).area < 1e-6     # symmetric
    free = shapely.Polygon([(0, 0), (10, 0), (10, 4), (5, 4), (5, 8), (0, 8)])
    nav = free.buffer(-0.468, join_style='mitre')
    angle = 0.3
    frame = rotate(free, -angle, origin=(0.0, 0.0), use_radians=True)
    graph = rotate(nav, -angle, origin=(0.0, 0.0), use_radians=True)
    region = stripe_region(frame, graph, room)
    rng = np.random.default_rng(3)
    points = rng.uniform(frame.bounds[:2], frame.bounds[2:], (1500, 2))
    fits = np.array([frame.covers(translate(shape, *q)) for q in points]) & \
        shapely.covers(graph, shapely.points(points))
    inside = shapely.contains_xy(region, points[:, 0], points[:, 1])
    on_edge = shapely.distance(region.boundary, shapely.points(points)) < 1e-9
    assert np.array_equal(inside | on_edge, fits | on_edge) and fits.sum() > 200
    # A rectangle at 0 rad: 0.81 m in from its ends, 0.48 m from its sides.
    rect = stripe_region(shapely.box(0, 0, 10, 6), shapely.box(0, 0, 10, 6), room)
    assert rect.bounds == pytest.approx((0.807, 0.478, 9.193, 5.522), abs=1e-3)


@pytest.mark.parametrize('height', [5.0, 5.15, 4.93])
def test_the_stripe_lines_leave_the_least_gap_beside_the_edges_they_run_along(height):
    # The lines y = phase + k 0.3 beside the two long edges of a 10 m x ``height`` free space
    # and a bed: each edge's first line counts its length times how far it is beyond 0.6 m
    # (inside 0.5 m it is outside the region). The phase chosen is as good as the best of a
    # scan of every phase to 0.1 mm; with a height of 5.0 m no edge falls short.
    from mower_control.paths.lawn_geometry import stripe_phase
    free = shapely.box(0, 0, 10, height).difference(shapely.box(4, 2.03, 6, 3.0))
    region = free.buffer(-0.5, join_style='mitre')
    spacing, nearest, wanted = 0.3, 0.5, 0.6

    def shortfall(phase):
        total = 0.0
        for y, face, length in [(0.0, 1, 10), (height, -1, 10), (2.03, -1, 2), (3.0, 1, 2)]:
            lines = phase + spacing * np.arange(-100, 100)
            t = face * (lines - y)
            first = t[t >= nearest - 1e-9].min()
            total += length * max(0.0, first - wanted)
        return total

    phase = stripe_phase(free, region, spacing, nearest, wanted)
    best = min(shortfall(q) for q in np.arange(0.0, spacing, 1e-4))
    assert shortfall(phase) <= best + 1e-6
    if height == 5.0:
        assert shortfall(phase) < 1e-6


@pytest.mark.parametrize('angle', [0.0, math.pi / 2])
def test_the_stripes_beside_an_edge_they_run_along_meet_its_rings(angle):
    # A 12 m x 6 m lawn and a bed, every edge along the stripes or across them: no grass is
    # left unmown away from the corners (a lawn's convex corner is rounded by turn_radius, a
    # bed's leaves teardrops inside its rings' corners). When the stripes kept the headland
    # their turns need ahead on every side, a band up to 0.46 m wide was left along each edge
    # the stripes run along, between the innermost ring and the first stripe.
    from oracles import grid_unmown
    lawn = LawnParams(boundary='0 0, 12 0, 12 6, 0 6', keep_outs='5 2.2, 7 2.2, 7 3.7, 5 3.7',
                      auto_stripe_angle=False, stripe_angle=angle, start_x=0.5, start_y=0.5)
    plan = plan_lawn(lawn, HALF_TRACK)
    xy = sample_segments(plan.path.segments, 0.01)
    unmown, count = grid_unmown(plan.mowable, xy, lawn.cutting_width)
    corners = shapely.MultiPoint([(0, 0), (12, 0), (12, 6), (0, 6),
                                  (5, 2.2), (7, 2.2), (7, 3.7), (5, 3.7)])
    away = shapely.distance(corners, shapely.points(unmown)) > 1.0
    assert count > 100_000 and not away.any(), unmown[away][:5]


@pytest.mark.parametrize('vertices', [8, 16, 24, 48, 64, 96])
def test_a_round_bed_of_any_vertex_count_gets_its_headland_rings(vertices):
    # A bed of 1.5 m radius in a 10 m x 8 m lawn: its ring runs all round it, close by
    # (the first within 3 cm of the zone grown by the inflation, never closer), whatever the
    # vertex count (with 16 or more the ring was dropped: no edge had room for an entry).
    lawn = LawnParams(boundary='0 0, 10 0, 10 8, 0 8', keep_outs=polygon_text(5, 4, 1.5, vertices),
                      cutting_width=0.35, overlap=0.05, start_x=0.5, start_y=0.5)
    plan = plan_lawn(lawn, HALF_TRACK)
    xy = sample_segments(plan.path.segments[np.array(plan.kinds) == 'headland'], 0.05)
    bed = plan.keep_outs[0]
    distance = shapely.distance(bed, shapely.points(xy))
    near = distance < lawn.inflation + 0.03
    assert near.any(), f'no headland ring within 3 cm of the bed ({distance.min():.3f} m)'
    angles = np.sort(np.arctan2(xy[near, 1] - 4.0, xy[near, 0] - 5.0))
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * math.pi]))
    assert gaps.max() < math.radians(10.0), 'the ring does not go all round the bed'
    assert distance.min() >= lawn.inflation - 1e-6


def test_a_bed_near_the_edge_keeps_its_rings_and_the_corridor_is_mown():
    # A round bed 1 m from the lawn's west edge: one spacing in, its ring and the edge's meet
    # in the corridor between them, in a cusp no rounded corner fits. That inset is opened
    # (no corner tighter than its radius), so the ring is laid (it was reported unplanned),
    # and what it no longer follows is reported, by a point at either end of the corridor.
    # The corridor's middle, between the last rings either side, gets a ring round the bed
    # half a spacing deeper. The plan (its path swept by the cut, counted on a grid) mows
    # 99.5 % of the reachable area (91.8 % before) and 91 % of the corridor's (80 %); what is
    # left is a crescent along the corridor's middle (docs/lawns.md, Limits).
    lawn = LawnParams(boundary='0 0, 14 0, 14 10, 0 10', keep_outs=polygon_text(2.5, 5, 1.5, 64),
                      cutting_width=0.35, overlap=0.05, start_x=0.5, start_y=0.5)
    plan = plan_lawn(lawn, HALF_TRACK)
    assert plan.unplanned_rings == ()
    assert plan.opened_rings and all(x < 1.5 and 2.5 < y < 7.5 for x, y in plan.opened_rings)
    corridor = plan.mowable.intersection(shapely.box(0.0, 4.0, 1.0, 6.0))
    xy = sample_segments(plan.path.segments, 0.05)
    assert grid_covered_fraction(corridor, xy, lawn.cutting_width, step=0.01) >= 0.9
    assert grid_covered_fraction(plan.mowable, xy, lawn.cutting_width, step=0.03) >= 0.99
    assert plan_lawn(LawnParams(**L_SHAPE), HALF_TRACK).opened_rings == ()


def test_a_ring_that_cannot_be_laid_is_reported_where_it_is():
    # A sliver of free space (3 m x 0.3 m, a triangle): no corner of it can be rounded by the
    # turn radius, and opened by it nothing is left. Not dropped silently: a point of it.
    from shapely.geometry import Polygon
    from mower_control.paths.lawn_headland import Headland
    headland = Headland(Polygon([(0, 0), (3, 0), (0, 0.3)]), LawnParams(**L_SHAPE), 1, 0.25, 0.1)
    entries, unplanned = headland.entries()
    assert entries == [] and len(unplanned) == 1
    x, y = unplanned[0]
    assert 0.0 <= x <= 3.0 and 0.0 <= y <= 0.3


def test_a_tab_too_narrow_for_a_ring_is_reported_where_the_ring_leaves_it():
    # A 0.8 m wide, 1 m long tab on the lawn's north edge, a 1 m square at its end: the rings
    # cannot turn into it (0.3 m of free space across), so they pass its mouth, and the plan
    # names the tab.
    boundary = ('0 0, 14 0, 14 10, 7.7 10, 7.7 11, 7.8 11, 7.8 12, 6.8 12, 6.8 11, 6.9 11, '
                '6.9 10, 0 10')
    plan = plan_lawn(LawnParams(boundary=boundary, keep_outs='', cutting_width=0.35,
                                overlap=0.05, start_x=5, start_y=0.5), HALF_TRACK)
    assert plan.unplanned_rings == ()
    assert plan.opened_rings and all(6.8 < x < 7.8 and 10.0 < y < 12.0
                                     for x, y in plan.opened_rings)


def test_the_automatic_stripe_angle_is_that_of_the_shortest_built_plan():
    # An 8 m x 10 m lawn round a 3 m square bed, cut 0.55 m wide: an estimate of the mission
    # (the stripes' time plus one turn per stripe) ranks 0 rad first (986 s against 1075 s),
    # but the plan built at pi/2 is 15 % shorter (2532 s against 2981 s): the automatic angle
    # builds each candidate and keeps the shortest, and reports them all.
    kw = dict(boundary='0 0, 8 0, 8 10, 0 10', keep_outs='3.5 2.5, 6.5 2.5, 6.5 5.5, 3.5 5.5',
              cutting_width=0.55, overlap=0.05, start_x=0.5, start_y=0.5)
    auto = plan_lawn(LawnParams(**kw), HALF_TRACK)
    angles = [a for a, _ in auto.stripe_candidates]
    assert angles == pytest.approx([0.0, math.pi / 2])
    built = [plan_lawn(LawnParams(**kw, auto_stripe_angle=False, stripe_angle=a),
                       HALF_TRACK).path.duration for a in angles]
    assert [m for _, m in auto.stripe_candidates] == built
    assert auto.path.duration == min(built)
    assert auto.stripe_angle == pytest.approx(math.pi / 2)
    assert built[0] > 1.02 * built[1]


@pytest.mark.parametrize('step', range(12))
def test_the_l_shaped_lawn_plans_at_every_stripe_angle(step):
    # Every angle in steps of pi/12. The diagonals failed: the nearest piece next came to a
    # stripe's end from which no transfer fitted, near the zone at (2, 2), until the planner
    # took such a piece up again (lawn._Planner._lay); 4 pi/12 and 10 pi/12 failed too: a
    # stripe's end in a corner of the free space had no room for the wide manoeuvre onto its
    # transfer, and a piece that left the free space failed the whole plan.
    angle = step * math.pi / 12
    plan = plan_lawn(LawnParams(**L_SHAPE, auto_stripe_angle=False, stripe_angle=angle),
                     HALF_TRACK)
    assert plan.stripe_angle == angle
    stripes_ = plan.path.segments[np.array(plan.kinds) == 'stripe']
    assert np.allclose(np.mod(stripes_[:, 4] - angle + 1e-9, math.pi), 1e-9, atol=1e-6)
    # The plan itself (its path swept by the cut, counted on a grid) mows the reachable
    # area but for the lawn's rounded corners and the seams round the zones: 98.9 ... 99.2 %
    # measured at these angles.
    xy = sample_segments(plan.path.segments, 0.05)
    covered = grid_covered_fraction(plan.mowable, xy, LawnParams(**L_SHAPE).cutting_width,
                                    step=0.05)
    assert covered >= 0.985, covered
    assert plan.unplanned_rings == ()


def test_an_orchard_plans_with_a_stack_of_its_own():
    # Fifteen trees in rows: 34 cells and the rings round the trees and the edge. The
    # planner's depth-first search keeps its own stack, so a lawn of many pieces (a hectare
    # orchard: hundreds of trees) needs no Python recursion per piece; here it plans 40
    # frames above the test, which a recursive search (one frame per piece laid) could not,
    # and the plan is the same as without.
    import inspect
    import sys
    trees = '; '.join(polygon_text(3 + 4 * i, 3 + 4 * j, 0.4, 8)
                      for i in range(5) for j in range(3))
    lawn = LawnParams(boundary='0 0, 22 0, 22 14, 0 14', keep_outs=trees, cutting_width=0.35,
                      overlap=0.05, start_x=0.5, start_y=0.5)
    plan_lawn.cache_clear()
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(len(inspect.stack()) + 40)
    try:
        tight = plan_lawn(lawn, HALF_TRACK)
    finally:
        sys.setrecursionlimit(limit)
    plan_lawn.cache_clear()
    assert tight.cell_count > 30
    assert np.array_equal(tight.path.segments, plan_lawn(lawn, HALF_TRACK).path.segments)


def test_merging_a_transfers_corners_keeps_the_headings_it_leaves_and_enters_by():
    # A transfer's last two corners are too close for their rounding. Their edges' crossing
    # lies beyond the entry: made a corner, it would enter backwards (the merge once did so,
    # and on the L lawn at pi/4 a merge that turned the lead-out left no plan). The corner
    # before the lead-in is dropped instead; the lead-out and lead-in keep their headings.
    from mower_control.paths.lawn_routing import Router
    free = shapely.box(-5, -5, 5, 5)
    router = Router(free.buffer(-0.5, join_style='mitre'), free, 0.25, 0.1)
    yaw = math.radians(-100.0)
    into = (3.0, 0.6)
    entry = (into[0] + 0.33 * math.cos(yaw), into[1] + 0.33 * math.sin(yaw))
    merged = router.fit_corners([(0.0, 0.0), (0.33, 0.0), (3.0, 0.2), into, entry])

    def heading(a, b):
        return math.atan2(b[1] - a[1], b[0] - a[0])
    assert merged[:2] == [(0.0, 0.0), (0.33, 0.0)] and merged[-1] == entry
    assert heading(merged[-2], merged[-1]) == pytest.approx(yaw)
    assert len(merged) == 4
