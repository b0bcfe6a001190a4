"""Planar geometry (simbench.geometry) and LaneMap point queries."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from simbench.geometry import (
    _separating_axis_overlap,
    box_corners,
    boxes_overlap,
    polyline_arclength,
    project_on_polyline,
    resample_polyline,
    segment_intersects_box,
    to_local,
    to_world,
    wrap_angle,
)
from simbench.world import LaneMap, LaneType


def box(x: float, y: float, heading: float = 0.0, length: float = 4.0, width: float = 2.0) -> np.ndarray:
    return box_corners(x, y, heading, length, width)


# -- boxes ---------------------------------------------------------------------------------------------


def test_box_corners_order_and_shape() -> None:
    corners = box(1.0, 2.0, 0.0, 4.0, 2.0)
    np.testing.assert_allclose(corners, [[3, 3], [3, 1], [-1, 1], [-1, 3]])  # FL, FR, RR, RL
    stacked = box_corners(np.zeros(5), np.zeros(5), np.linspace(0, 1, 5), 4.0, 2.0)
    assert stacked.shape == (5, 4, 2)
    rotated = box(0.0, 0.0, np.pi / 2, 4.0, 2.0)
    np.testing.assert_allclose(rotated[0], [-1.0, 2.0], atol=1e-12)  # front-left points up-left


@pytest.mark.parametrize(
    ("a", "b", "expected"),
    [
        (box(0, 0), box(3, 0.5), True),  # overlapping
        (box(0, 0), box(0, 0), True),  # identical
        (box(0, 0), box(0.5, 0.2, length=1.0, width=0.5), True),  # contained
        (box(0, 0), box(5, 0), False),  # separated along x
        (box(0, 0), box(0, 2.5), False),  # separated along y
        (box(0, 0), box(4, 0), False),  # touching edge to edge (zero-area contact)
        (box(0, 0), box(4, 2), False),  # touching corner to corner
        (box(0, 0), box(3.999, 0), True),  # just overlapping
    ],
)
def test_boxes_overlap_cases(a: np.ndarray, b: np.ndarray, expected: bool) -> None:
    assert bool(boxes_overlap(a, b)) is expected
    assert bool(boxes_overlap(b, a)) is expected


@pytest.mark.parametrize("rotation", [0.3, 1.0, 2.0, -2.5])
def test_touching_boxes_stay_touching_after_a_rigid_transform(rotation: float) -> None:
    # Side by side, edges at y = 1 (found by the property test: rounding made the rotated pair collide).
    cos, sin = np.cos(rotation), np.sin(rotation)
    for ego_y, other_y in ((2.0, 0.0), (3.0, 1.0)):
        centres = np.array([[0.0, ego_y], [0.0, other_y]]) @ np.array([[cos, sin], [-sin, cos]]) + 300.0
        a, b = (box(x, y, rotation) for x, y in centres)
        assert not bool(boxes_overlap(a, b)) and not bool(boxes_overlap(b, a))


def test_boxes_overlap_rotated_45_degrees() -> None:
    square = box(0, 0, 0.0, 2.0, 2.0)  # [-1, 1]^2
    # A 2x2 square turned 45 deg has its corners sqrt(2) from its centre.
    diamond_gap = box(2.0 + np.sqrt(2) + 0.05, 0.0, np.pi / 4, 2.0, 2.0)
    diamond_hit = box(2.0 + np.sqrt(2) - 1.0 - 0.05, 0.0, np.pi / 4, 2.0, 2.0)  # its left corner at x < 1
    assert not boxes_overlap(square, diamond_gap)
    assert boxes_overlap(square, diamond_hit)
    # Axis-aligned bounding boxes overlap here, but the diamond's edge passes outside the square's corner:
    # only the diamond's own edge normals separate them.
    corner_miss = box(1.0 + 1.0 + 0.1, 1.0 + 1.0 + 0.1, np.pi / 4, 2.0, 2.0)
    assert not boxes_overlap(square, corner_miss)
    assert not boxes_overlap(corner_miss, square)


def test_boxes_overlap_broadcasts() -> None:
    ego = box(0, 0)
    others = box_corners(np.array([0.0, 3.0, 10.0]), 0.0, 0.0, 4.0, 2.0)  # [3, 4, 2]
    assert boxes_overlap(ego[None], others).tolist() == [True, True, False]
    grid = boxes_overlap(others[:, None], others[None])  # [3, 3]
    assert grid.shape == (3, 3)
    np.testing.assert_array_equal(grid, grid.T)
    assert grid.diagonal().all()


def test_segment_intersects_box() -> None:
    target = box(0, 0, 0.0, 2.0, 2.0)  # [-1, 1]^2
    cases = [
        ((-3, 0), (3, 0), True),  # crosses
        ((0, 0), (0.5, 0.5), True),  # inside
        ((-3, 2), (3, 2), False),  # above
        ((2, -3), (2, 3), False),  # to the right
        ((1, -3), (1, 3), True),  # along an edge (touching counts)
        ((1.5, 0.0), (0.0, 1.5), True),  # clips the corner
        ((2.5, 0.0), (0.0, 2.5), False),  # diagonal just outside the corner (AABB would say hit)
    ]
    for start, end, expected in cases:
        assert bool(segment_intersects_box(np.array(start, float), np.array(end, float), target)) is expected, (
            start,
            end,
        )
    starts = np.array([[-3.0, 0.0], [-3.0, 2.0]])
    ends = np.array([[3.0, 0.0], [3.0, 2.0]])
    assert segment_intersects_box(starts, ends, np.stack([target, target])).tolist() == [True, False]


# -- frames and angles ---------------------------------------------------------------------------------


def test_wrap_angle_range() -> None:
    angles = np.linspace(-10, 10, 101)
    wrapped = wrap_angle(angles)
    assert (wrapped >= -np.pi).all() and (wrapped < np.pi).all()
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), atol=1e-12)


def test_to_local_axes() -> None:
    origin, heading = np.array([10.0, 5.0]), np.pi / 2  # facing +y
    local = to_local(np.array([[10.0, 8.0], [7.0, 5.0], [13.0, 5.0]]), origin, heading)
    np.testing.assert_allclose(local, [[3.0, 0.0], [0.0, 3.0], [0.0, -3.0]], atol=1e-12)  # ahead, left, right


@settings(database=None)
@given(
    st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=1, max_size=10),
    st.floats(-1e3, 1e3),
    st.floats(-1e3, 1e3),
    st.floats(-10, 10),
)
def test_to_local_to_world_inverse(points, ox, oy, heading) -> None:
    points = np.array(points)
    origin = np.array([ox, oy])
    local = to_local(points, origin, heading)
    np.testing.assert_allclose(to_world(local, origin, heading), points, atol=1e-8)
    np.testing.assert_allclose(to_local(to_world(points, origin, heading), origin, heading), points, atol=1e-8)
    # Distances are preserved.
    np.testing.assert_allclose(np.linalg.norm(local, axis=-1), np.linalg.norm(points - origin, axis=-1), atol=1e-8)


# -- polylines -----------------------------------------------------------------------------------------


def test_project_on_polyline_station_and_sign() -> None:
    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])  # east, then north (a left turn)
    station, lateral = project_on_polyline(np.array([[5.0, 1.0], [5.0, -2.0], [11.0, 5.0], [9.0, 5.0]]), line)
    np.testing.assert_allclose(station, [5.0, 5.0, 15.0, 15.0])
    np.testing.assert_allclose(lateral, [1.0, -2.0, -1.0, 1.0])  # left of the direction of travel is positive
    station, lateral = project_on_polyline(np.array([-3.0, 0.0]), line)  # before the start: clamped
    assert station[0] == 0.0 and lateral[0] == pytest.approx(0.0)


def test_polyline_arclength() -> None:
    np.testing.assert_allclose(polyline_arclength(np.array([[0, 0], [3, 4], [3, 10]], float)), [0, 5, 11])


@pytest.mark.parametrize("spacing", [0.5, 2.0, 3.0])
def test_resample_polyline_spacing(spacing: float) -> None:
    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.5]])
    dense = resample_polyline(line, spacing)
    steps = polyline_arclength(dense)
    gaps = np.diff(steps)
    np.testing.assert_allclose(dense[0], line[0])
    np.testing.assert_allclose(dense[-1], line[-1])  # the last point is kept
    # Arc length measured along the original line: every point sits `spacing` further on.
    stations, lateral = project_on_polyline(dense, line)
    np.testing.assert_allclose(np.diff(stations)[:-1], spacing, atol=1e-9)
    assert 0 < np.diff(stations)[-1] <= spacing + 1e-9
    np.testing.assert_allclose(lateral, 0.0, atol=1e-9)
    assert (gaps <= spacing + 1e-9).all()


def test_resample_polyline_degenerate() -> None:
    point = np.array([[1.0, 2.0], [1.0, 2.0]])
    np.testing.assert_allclose(resample_polyline(point, 2.0), [[1.0, 2.0]])


# -- LaneMap -------------------------------------------------------------------------------------------


def straight_lanes() -> LaneMap:
    xs = np.linspace(-50.0, 300.0, 8)
    return LaneMap(
        ids=("a", "b"),
        centerlines=(np.stack([xs, np.zeros_like(xs)], -1), np.stack([xs, np.full_like(xs, 4.0)], -1)),
        widths=np.array([4.0, 4.0]),
        types=np.array([LaneType.ROAD, LaneType.ROAD]),
        speed_limits=np.array([30.0, 30.0]),
        successors=((), ()),
    )


def test_lane_membership_parallel_lanes() -> None:
    lanes = straight_lanes()
    points = np.array([[10, 0], [10, 1.9], [10, 3], [10, 2.0], [10, 6.5], [10, -2.5], [-60, 0], [310, 4]], float)
    member = lanes.lane_membership(points)
    assert member.shape == (len(points), 2)
    assert member.tolist() == [
        [True, False],
        [True, False],
        [False, True],
        [True, True],  # on the shared boundary: both
        [False, False],
        [False, False],
        [False, False],  # before the lanes start
        [False, False],  # past their end
    ]
    np.testing.assert_array_equal(lanes.on_drivable_area(points), member.any(axis=1))
    assert lanes.connected(0) == {0}
    assert lanes.predecessors == ((), ())


def test_lane_links() -> None:
    line = np.array([[0.0, 0.0], [10.0, 0.0]])
    lanes = LaneMap(
        ids=("in", "out", "other"),
        centerlines=(line, line + [10.0, 0.0], line + [0.0, 8.0]),
        widths=np.full(3, 4.0),
        types=np.zeros(3, int),
        speed_limits=np.full(3, 20.0),
        successors=((1,), (), ()),
    )
    assert lanes.predecessors == ((), (0,), ())
    assert lanes.connected(0) == {0, 1} and lanes.connected(1) == {0, 1} and lanes.connected(2) == {2}
    assert len(lanes) == 3


def quarter_circle_lane(radius: float = 20.0, width: float = 4.0, spacing: float = 2.0) -> tuple[LaneMap, float]:
    """A left-turning quarter circle around the origin, a point every `spacing` m of arc."""
    n = int(np.ceil(radius * np.pi / 2 / spacing))
    angles = np.linspace(-np.pi / 2, 0.0, n + 1)  # from (0, -R) counter-clockwise to (R, 0)
    line = radius * np.stack([np.cos(angles), np.sin(angles)], -1)
    lanes = LaneMap(
        ids=("bend",),
        centerlines=(line,),
        widths=np.array([width]),
        types=np.array([LaneType.ROAD]),
        speed_limits=np.array([15.0]),
        successors=((),),
    )
    return lanes, radius


def test_curved_lane_has_no_gap_outside_the_bend() -> None:
    width = 4.0
    lanes, radius = quarter_circle_lane(width=width)
    angles = np.linspace(-np.pi / 2 + 0.01, -0.01, 2000)  # dense along the whole bend, vertices included
    directions = np.stack([np.cos(angles), np.sin(angles)], -1)
    outside = (radius + 0.45 * width) * directions  # the outside of a left bend is away from the centre
    inside = (radius - 0.45 * width) * directions
    assert lanes.on_drivable_area(outside).all()
    assert lanes.on_drivable_area(inside).all()
    assert lanes.on_drivable_area(radius * directions).all()
    assert not lanes.on_drivable_area((radius + 0.6 * width) * directions).any()
    assert not lanes.on_drivable_area((radius - 0.6 * width) * directions).any()


def test_curved_lane_vertex_discs_fill_the_wedge() -> None:
    """At a vertex of the bend, the outer offset point lies in the wedge between the two segment rectangles."""
    width = 4.0
    lanes, radius = quarter_circle_lane(width=width, spacing=8.0)  # coarse: wide wedges
    vertex = lanes.centerlines[0][2]
    outward = vertex / np.linalg.norm(vertex)
    point = vertex + 0.45 * width * outward
    assert lanes.on_drivable_area(point[None])[0]


def _membership_on_every_pair(lanes: LaneMap, points: np.ndarray) -> np.ndarray:
    """LaneMap.lane_membership's definition run on every (point, segment) and (point, vertex) pair."""
    with np.errstate(invalid="ignore"):  # inf - inf for the point at infinity
        rel = points[:, None, :] - lanes.seg_start[None]
        along = np.einsum("nsd,sd->ns", rel, lanes.seg_dir)
        across = rel[..., 0] * lanes.seg_dir[:, 1] - rel[..., 1] * lanes.seg_dir[:, 0]
        half_width = 0.5 * lanes.widths[lanes.seg_lane]
        in_segment = (along >= 0) & (along <= lanes.seg_len) & (np.abs(across) <= half_width)
        vert_dist = np.linalg.norm(points[:, None, :] - lanes.vertices[None], axis=-1)
    member = np.zeros((len(points), len(lanes)), dtype=bool)
    rows, segs = np.nonzero(in_segment)
    member[rows, lanes.seg_lane[segs]] = True
    rows, verts = np.nonzero(vert_dist <= 0.5 * lanes.widths[lanes.vertex_lane])
    member[rows, lanes.vertex_lane[verts]] = True
    return member


@pytest.mark.parametrize("scenario", ["highway", "merge", "roundabout", "intersection"])
def test_lane_membership_tests_only_nearby_pieces_and_gives_every_pairs_answers(scenario: str) -> None:
    """The broad phase changes no answer: points scattered around the lanes, on their edges (half a width
    across, where rounding decides) and on their vertex discs' rims, plus points off the map and NaN."""
    from simbench.backends.highway import HighwayBackend
    from simbench.scenario import load_scenario

    lanes = HighwayBackend(load_scenario(scenario)).reset(2).lanes
    rng = np.random.default_rng(3)
    seg = rng.integers(len(lanes.seg_lane), size=3000)
    normal = lanes.seg_dir[seg] @ np.array([[0.0, 1.0], [-1.0, 0.0]])
    station = rng.uniform(-0.5, 1.5, size=(3000, 1)) * lanes.seg_len[seg, None]
    half = 0.5 * lanes.widths[lanes.seg_lane[seg], None] * rng.choice([-1.0, 1.0], size=(3000, 1))
    edges = lanes.seg_start[seg] + station * lanes.seg_dir[seg] + half * normal
    vert = rng.integers(len(lanes.vertices), size=1000)
    angle = rng.uniform(-np.pi, np.pi, 1000)
    rims = lanes.vertices[vert] + 0.5 * lanes.widths[lanes.vertex_lane[vert], None] * np.stack(
        [np.cos(angle), np.sin(angle)], -1
    )
    scattered = lanes.seg_start[seg] + rng.normal(size=(3000, 2)) * rng.choice([0.5, 3.0, 30.0], size=(3000, 1))
    points = np.concatenate([edges, rims, scattered, [[1e6, -1e6], [np.nan, 0.0], [0.0, np.inf]]])
    expected = _membership_on_every_pair(lanes, points)
    assert 0.05 < expected.any(axis=1).mean() < 0.95  # both answers occur
    np.testing.assert_array_equal(lanes.lane_membership(points), expected)
    np.testing.assert_array_equal(lanes.lane_membership(points[:0]), expected[:0])


# -- properties ----------------------------------------------------------------------------------------

coord = st.floats(-20.0, 20.0)
size = st.floats(0.2, 8.0)
angle = st.floats(-np.pi, np.pi)
boxes = st.tuples(coord, coord, angle, size, size)


def _robust_overlap(a: tuple, b: tuple, margin: float = 1e-6) -> bool | None:
    """The overlap of a and b if it does not change when both boxes grow or shrink by `margin`."""
    results = set()
    for delta in (-margin, margin):
        grown_a = box_corners(a[0], a[1], a[2], a[3] + delta, a[4] + delta)
        grown_b = box_corners(b[0], b[1], b[2], b[3] + delta, b[4] + delta)
        results.add(bool(boxes_overlap(grown_a, grown_b)))
    return results.pop() if len(results) == 1 else None


@settings(max_examples=300, deadline=None, database=None)
@given(boxes, boxes)
def test_overlap_is_symmetric(a, b) -> None:
    corners_a, corners_b = box_corners(*a), box_corners(*b)
    assert bool(boxes_overlap(corners_a, corners_b)) == bool(boxes_overlap(corners_b, corners_a))


@settings(max_examples=300, deadline=None, database=None)
@given(boxes, boxes, coord, coord, angle)
def test_overlap_invariant_under_rigid_transform(a, b, tx, ty, rotation) -> None:
    expected = _robust_overlap(a, b)
    assume(expected is not None)
    assert bool(boxes_overlap(box_corners(*a), box_corners(*b))) == expected

    def moved(params: tuple) -> np.ndarray:
        x, y, heading, length, width = params
        centre = to_world(np.array([x, y]), np.array([tx, ty]), rotation)
        return box_corners(centre[0], centre[1], heading + rotation, length, width)

    assert bool(boxes_overlap(moved(a), moved(b))) == expected


@settings(max_examples=200, deadline=None, database=None)
@given(boxes, coord, coord)
def test_overlap_matches_point_containment_for_tiny_boxes(a, px, py) -> None:
    """A tiny box overlaps a box exactly when its centre is inside it (checked in the box's own frame)."""
    x, y, heading, length, width = a
    local = to_local(np.array([px, py]), np.array([x, y]), heading)
    slack = 1e-3
    inside = abs(local[0]) < length / 2 - slack and abs(local[1]) < width / 2 - slack
    outside = abs(local[0]) > length / 2 + slack or abs(local[1]) > width / 2 + slack
    assume(inside or outside)
    tiny = box_corners(px, py, 0.3, 1e-4, 1e-4)
    assert bool(boxes_overlap(box_corners(*a), tiny)) == inside


def test_exact_fast_paths_give_numpys_bits() -> None:
    """PolylineProjector and the float helpers (the closed loop's fast paths) reproduce the numpy functions
    they stand for bit for bit: random polylines, repeated points, integer ties, points on and off them."""
    from simbench.geometry import (
        PolylineProjector,
        clip_float,
        interp_float,
        interpolate_polyline,
        maximum_float,
        minimum_float,
        project_on_polyline,
    )

    rng = np.random.default_rng(0)
    for trial in range(400):
        n = int(rng.integers(2, 40)) if trial % 3 else int(rng.integers(100, 300))
        line = np.cumsum(rng.normal(size=(n, 2)) * rng.uniform(0.1, 5.0), axis=0)
        if trial % 5 == 0:
            line[rng.integers(1, n)] = line[0]  # a repeated point: a zero-length segment
        if trial % 7 == 0:
            line = np.round(line)
        projector = PolylineProjector(line)
        points = line[rng.integers(n, size=6)] + rng.normal(size=(6, 2)) * rng.choice([0.0, 0.5, 20.0])
        if trial % 4 == 0:
            points = np.round(points)
        station, lateral = project_on_polyline(points, line)
        fast_station, fast_lateral = projector.project(points)
        assert fast_station.tobytes() == station.tobytes() and fast_lateral.tobytes() == lateral.tobytes()
        for k, (x, y) in enumerate(points.tolist()):
            assert np.array(projector.project_point(x, y)).tobytes() == np.array([station[k], lateral[k]]).tobytes()
            assert np.array(projector.project_near(x, y)).tobytes() == np.array([station[k], lateral[k]]).tobytes()
        stations = np.concatenate([station, rng.uniform(-5.0, projector.arclength[-1] + 5.0, 4), projector.arclength])
        positions, headings = interpolate_polyline(line, stations)
        fast_positions, fast_headings = projector.interpolate(stations)
        assert fast_positions.tobytes() == positions.tobytes() and fast_headings.tobytes() == headings.tobytes()
        for k, s in enumerate(stations.tolist()):
            assert np.array(projector.point_at(s)).tobytes() == positions[k].tobytes()
            assert np.float64(projector.heading_at(s)).tobytes() == headings[k].tobytes()
    for _ in range(3000):
        m = int(rng.integers(2, 30))
        xp = np.sort(np.round(rng.uniform(0.0, 10.0, m), int(rng.integers(0, 3))))  # ties and repeats
        fp = rng.normal(size=m) * 10.0
        if rng.uniform() < 0.2:
            fp[rng.integers(m)] = np.inf
        x = float(rng.choice([rng.uniform(-1.0, 11.0), xp[rng.integers(m)], xp[0], xp[-1], np.nan]))
        assert np.float64(interp_float(x, xp.tolist(), fp.tolist())).tobytes() == np.interp(x, xp, fp).tobytes()
    values = [0.0, -0.0, 0.5, 1.0, -1.0, np.inf, -np.inf, np.nan]
    for a in values:
        for b in values:
            assert np.float64(maximum_float(a, b)).tobytes() == np.maximum(a, b).tobytes()
            assert np.float64(minimum_float(a, b)).tobytes() == np.minimum(a, b).tobytes()
            for c in values[:-1]:
                if b == b:
                    assert np.float64(clip_float(a, b, c)).tobytes() == np.float64(np.clip(a, b, c)).tobytes()


def test_the_broad_phase_keeps_every_answer_of_the_exact_test() -> None:
    """boxes_overlap skips pairs whose circumscribed circles are apart; random boxes, near and far, and boxes
    that only touch (end to end, side by side) get the separating-axis test's answers, pair for pair."""
    rng = np.random.default_rng(0)
    for n in (3, 200, 1000):  # below and above BROAD_PHASE_MIN_PAIRS
        a = box_corners(*rng.uniform([-20, -20, -4, 0.5, 0.5], [20, 20, 4, 6, 3], (n, 5)).T)
        b = box_corners(*rng.uniform([-20, -20, -4, 0.5, 0.5], [20, 20, 4, 6, 3], (n, 5)).T)
        np.testing.assert_array_equal(boxes_overlap(a, b), _separating_axis_overlap(a, b))
        x, heading, length = rng.uniform(-20, 20, n), rng.uniform(-4, 4, n), rng.uniform(1, 5, n)
        along = np.stack([np.cos(heading), np.sin(heading)], -1)
        ahead = box_corners(x + length * along[:, 0], length * along[:, 1], heading, length, 2.0)
        beside = box_corners(x - 2.0 * along[:, 1], 2.0 * along[:, 0], heading, length, 2.0)
        touching = boxes_overlap(box_corners(x, 0.0, heading, length, 2.0), np.stack([ahead, beside]))
        assert not touching.any()
    grid = box_corners(np.arange(100.0)[:, None] * 3.0, 0.0, 0.0, 5.0, 2.0)  # [100, 1, 4, 2] against [100, 4, 2]
    pairs = np.broadcast_arrays(grid, grid[:, 0])
    np.testing.assert_array_equal(boxes_overlap(grid, grid[:, 0]), _separating_axis_overlap(*pairs))
