import math
import pickle

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from pytest_drt import Circle, SettingsError, Workspace, geometry, make_settings


def workspace(**options):
    return Workspace.from_settings(make_settings(budget=1000, **options))


def full_scenario(space, seed=1):
    return space.scenario(np.ones(space.grid, dtype=bool), seed)


def test_paper_geometry_on_the_default_grid():
    space = workspace()
    bx, by = space.cell_size
    assert bx == pytest.approx(100 / 9) and by == pytest.approx(100 / 9)
    assert space.margin == pytest.approx(100 / 9 / 20)
    assert space.radius == pytest.approx(100 / 9 / 2 - 100 / 9 / 20)
    assert space.centre(0, 0) == pytest.approx((bx / 2, by / 2))
    assert space.centre(4, 8) == pytest.approx((8.5 * bx, 4.5 * by))
    assert space.centres[2, 3] == pytest.approx(space.centre(2, 3))


def test_non_square_cells_use_the_smaller_side():
    space = workspace(region=(100, 50), grid=(5, 4))
    assert space.cell_size == (25.0, 10.0)
    assert space.radius == pytest.approx(10 / 2 - 10 / 20)
    assert space.centre(1, 2) == pytest.approx((62.5, 15.0))


def test_cells_covering_start_or_goal_never_hold_an_obstacle():
    space = workspace(grid=(3, 3))
    # start (0, 50) and goal (100, 50) lie outside every circle of a 3 x 3 grid
    assert space.can_hold.all()
    centred = workspace(grid=(3, 3), start=(50, 50), goal=(16.0, 83.0))
    assert not centred.can_hold[1, 1] and not centred.can_hold[2, 0]
    assert centred.can_hold.sum() == 7
    scenario = full_scenario(centred)
    assert not scenario.matrix[1, 1] and not scenario.matrix[2, 0]
    assert scenario.is_free(50, 50) and scenario.is_free(16.0, 83.0)


def test_scenario_exposes_the_contract():
    space = workspace(grid=(2, 3))
    matrix = np.array([[True, False, True], [False, True, False]])
    scenario = space.scenario(matrix, seed=7)
    assert scenario.grid == (2, 3) and scenario.bounds == (0.0, 0.0, 100.0, 100.0)
    assert scenario.start == (0.0, 50.0) and scenario.goal == (100.0, 50.0)
    assert scenario.seed == 7
    assert scenario.matrix.dtype == bool and scenario.matrix.tolist() == matrix.tolist()
    assert scenario.cells == ((0, 0), (0, 2), (1, 1))
    r = space.radius
    assert scenario.obstacles[0] == Circle(space.centre(0, 0)[0], space.centre(0, 0)[1], r)
    x, y, radius = scenario.obstacles[2]
    assert (x, y, radius) == pytest.approx((50.0, 75.0, r))
    with pytest.raises(ValueError):
        scenario.matrix[0, 1] = True
    with pytest.raises(ValueError, match="shape"):
        space.scenario(np.zeros((3, 3), dtype=bool), 1)


def test_the_matrix_is_a_copy():
    space = workspace(grid=(2, 2))
    matrix = np.zeros((2, 2), dtype=bool)
    scenario = space.scenario(matrix, 1)
    matrix[0, 0] = True
    assert not scenario.matrix.any()


POINT_CASES = {
    "rows": st.integers(1, 12),
    "cols": st.integers(1, 12),
    "density": st.floats(0, 1),
    "seed": st.integers(0, 2**32 - 1),
    "x": st.floats(-5, 105, allow_nan=False),
    "y": st.floats(-5, 105, allow_nan=False),
}
"""A grid, a layout drawn at a density, and a point in and around the region."""


@settings(max_examples=300, deadline=None)
@given(**POINT_CASES)
def test_is_free_agrees_with_brute_force(rows, cols, density, seed, x, y):
    space = workspace(grid=(rows, cols))
    matrix = np.random.default_rng(seed).random((rows, cols)) < density
    scenario = space.scenario(matrix, 1)
    inside = 0 <= x <= 100 and 0 <= y <= 100
    hit = any(math.hypot(x - c.x, y - c.y) < c.r for c in scenario.obstacles)
    free = scenario.is_free(x, y)
    assert isinstance(free, bool)
    assert free == (inside and not hit)


@settings(max_examples=300, deadline=None)
@given(**POINT_CASES, clearance=st.one_of(st.floats(0, 8), st.sampled_from([0.1, 0.5, 1.0, 3.0])))
def test_is_free_with_a_clearance_agrees_with_brute_force(rows, cols, density, seed, x, y, clearance):
    """Below b the grown circles stay in their cells (the O(1) test); above, neighbours count."""
    space = workspace(grid=(rows, cols))
    scenario = space.scenario(np.random.default_rng(seed).random((rows, cols)) < density, 1)
    inside = 0 <= x <= 100 and 0 <= y <= 100
    hit = any(math.hypot(x - c.x, y - c.y) < c.r + clearance for c in scenario.obstacles)
    free = scenario.is_free(x, y, clearance=clearance)
    assert isinstance(free, bool) and free == (inside and not hit)
    assert free == scenario.segment_is_free(x, y, x, y, clearance=clearance)


@pytest.mark.parametrize("clearance", [-1.0, math.inf, math.nan, None, "0.5", True])
def test_a_bad_clearance_says_what_is_allowed(clearance):
    scenario = workspace().scenario(np.ones((9, 9), dtype=bool), 1)
    for check in (lambda: scenario.is_free(50, 50, clearance), lambda: scenario.segment_is_free(0, 0, 1, 1, clearance)):
        with pytest.raises(ValueError, match="clearance must be a finite number >= 0"):
            check()


@settings(max_examples=300, deadline=None)
@given(
    grid=st.integers(2, 10),
    seed=st.integers(0, 2**32 - 1),
    ends=st.lists(st.floats(0, 100, allow_nan=False), min_size=4, max_size=4),
)
def test_segment_is_free_agrees_with_shapely_distance(grid, seed, ends):
    space = workspace(grid=(grid, grid))
    scenario = space.scenario(np.random.default_rng(seed).random((grid, grid)) < 0.5, 1)
    x1, y1, x2, y2 = ends
    segment = shapely.LineString([(x1, y1), (x2, y2)]) if (x1, y1) != (x2, y2) else shapely.Point(x1, y1)
    gaps = [segment.distance(shapely.Point(c.x, c.y)) - c.r for c in scenario.obstacles]
    if any(abs(gap) < 1e-9 for gap in gaps):
        return  # tangent within rounding: either answer is right
    assert scenario.segment_is_free(x1, y1, x2, y2) == all(gap > 0 for gap in gaps)


def test_segment_between_free_samples_can_still_clip_a_circle():
    space = workspace(grid=(1, 1))
    scenario = full_scenario(space)
    # both ends are free, the chord between them passes 0.5 inside the circle
    r = space.radius
    y = 50 + r - 0.5
    assert scenario.is_free(0, y) and scenario.is_free(100, y)
    assert not scenario.segment_is_free(0, y, 100, y)
    assert scenario.segment_is_free(0, 50 + r + 1e-6, 100, 50 + r + 1e-6)
    assert not scenario.segment_is_free(0, 50 + r + 0.5, 100, 50 + r + 0.5, clearance=1.0)
    assert not scenario.segment_is_free(-1, 0, 10, 0)


def test_geometry_circumscribes_every_circle():
    space = workspace(grid=(4, 4))
    scenario = full_scenario(space)
    geometry = scenario.geometry
    assert len(geometry.geoms) == 16
    for circle in scenario.obstacles:
        exact = shapely.Point(circle.x, circle.y).buffer(circle.r, quad_segs=256)
        assert geometry.buffer(1e-9).contains(exact)
    assert geometry.area == pytest.approx(16 * math.pi * space.radius**2, rel=0.01)
    assert space.scenario(np.zeros((4, 4), dtype=bool), 1).geometry.is_empty


@pytest.mark.parametrize("sides", [4, 8, 12])
@pytest.mark.parametrize("clearance", [0.0, 0.7])
def test_polygons_of_few_sides_lie_around_the_grown_circles(sides, clearance):
    space = workspace(grid=(4, 4))
    scenario = full_scenario(space)
    polygons = scenario.polygons(sides, clearance=clearance)
    assert len(polygons.geoms) == 16
    reach = space.radius + clearance
    for circle, polygon in zip(scenario.obstacles, polygons.geoms):
        assert len(polygon.exterior.coords) == sides + 1  # closed ring: the first vertex again
        centre = shapely.Point(circle.x, circle.y)
        assert polygon.exterior.distance(centre) == pytest.approx(reach * (1 + 1e-7), rel=1e-9)  # edges just outside
        assert polygon.contains(centre.buffer(reach, quad_segs=256))
        xmin, ymin, xmax, ymax = polygon.bounds  # an edge faces each neighbour: no corner sticks out at them
        extents = (circle.x - xmin, circle.y - ymin, xmax - circle.x, ymax - circle.y)
        assert extents == pytest.approx([reach * (1 + 1e-7)] * 4, rel=1e-9)
    # a path along a polygon's edges never enters its circle, grown by the clearance (alone: a
    # corner may reach into the next cell's circle)
    alone = space.scenario(space.matrix([(1, 1)]), 1)
    ring = list(alone.polygons(sides, clearance=clearance).geoms[0].exterior.coords)
    assert all(alone.segment_is_free(*a, *b, clearance=clearance) for a, b in zip(ring, ring[1:]))
    assert scenario.polygons(64).equals(scenario.geometry)
    assert space.scenario(np.zeros((4, 4), dtype=bool), 1).polygons().is_empty


@pytest.mark.parametrize("sides", [4, 8, 12, 64])
def test_a_polygon_s_mirrored_corners_share_their_coordinates_to_the_bit(sides):
    # cos and sin of mirrored angles differ in the last bit: pyvisgraph then drew a chord through
    # an octagon whose top corners' y differed so (user trial 13: 35 of 40 layouts collided)
    scenario = full_scenario(workspace(grid=(3, 3)))
    for polygon in scenario.polygons(sides, clearance=0.3).geoms:
        corners = np.array(polygon.exterior.coords)[:-1]
        x, y = corners[:, 0], corners[:, 1]
        across_vertical = np.arange(sides // 2 - 1, -sides // 2 - 1, -1) % sides  # the corner at pi - t
        assert (y == y[across_vertical]).all() and (x == x[::-1]).all()  # and the one at -t
        assert len({*x}) == len({*y}) == sides // 2  # every coordinate shared by exactly two corners


def test_a_disc_robots_polygons_leave_its_start_outside():
    space = workspace(robot_radius=0.2)  # the start lies b = 0.556 from the circle of cell (4, 0)
    scenario = space.scenario(space.matrix([(4, 0), (4, 1)]), 1)
    polygons = scenario.polygons(8, clearance=scenario.robot_radius)
    assert not polygons.contains(shapely.Point(scenario.start)) and polygons.is_valid  # corners point between cells


@pytest.mark.parametrize("sides", [0, 6, 10, 8.0, True, "8"])
def test_polygons_refuse_a_side_count_that_is_not_a_multiple_of_4(sides):
    scenario = full_scenario(workspace(grid=(4, 4)))
    with pytest.raises(ValueError, match=r"sides=.* is not allowed: sides must be a whole multiple of 4, at least 4"):
        scenario.polygons(sides)
    with pytest.raises(ValueError, match="clearance must be a finite number >= 0"):
        scenario.polygons(8, clearance=-1.0)


def test_cell_of_clamps_edges():
    space = workspace()
    assert space.cell_of(0, 50) == (4, 0)
    assert space.cell_of(100, 100) == (8, 8)
    assert space.cell_of(-1, -1) == (0, 0)


def old_can_hold(space):
    """The paper's rule as it was before ``clearance``: free only the cells whose circle covers an end."""
    allowed = np.ones(space.grid, dtype=bool)
    for x, y in (space.start, space.goal):
        allowed &= np.hypot(space.centres[..., 0] - x, space.centres[..., 1] - y) > space.radius
    return allowed


def circle_gaps(scenario, point):
    """How far each obstacle's circle lies from ``point``."""
    return [math.dist(point, (c.x, c.y)) - c.r for c in scenario.obstacles]


ends = st.tuples(st.floats(0, 100, allow_nan=False), st.floats(0, 100, allow_nan=False))


@settings(max_examples=200, deadline=None)
@given(rows=st.integers(1, 15), cols=st.integers(1, 15), start=ends, goal=ends)
def test_clearance_zero_is_the_papers_rule(rows, cols, start, goal):
    space = workspace(grid=(rows, cols), start=start, goal=goal)
    assert space.clearance == 0.0
    assert np.array_equal(space.can_hold, old_can_hold(space))
    assert space == Workspace(space.bounds, space.grid, space.start, space.goal, 0)


@settings(max_examples=200, deadline=None)
@given(
    rows=st.integers(1, 15),
    cols=st.integers(1, 15),
    start=ends,
    goal=ends,
    clearance=st.one_of(st.just(0.0), st.floats(0, 30, allow_nan=False)),
)
def test_clearance_keeps_every_obstacle_that_far_from_start_and_goal(rows, cols, start, goal, clearance):
    plain = workspace(grid=(rows, cols), start=start, goal=goal)
    space = Workspace(plain.bounds, plain.grid, plain.start, plain.goal, clearance)
    reach = space.radius + clearance
    for point in (space.start, space.goal):
        distance = np.hypot(space.centres[..., 0] - point[0], space.centres[..., 1] - point[1])
        assert not space.can_hold[distance <= reach].any()  # every centre within r + clearance stays free
    assert not (space.can_hold & ~plain.can_hold).any()  # clearance only frees cells
    scenario = full_scenario(space)
    assert scenario.matrix.tolist() == space.can_hold.tolist()
    for point in (space.start, space.goal):
        assert all(gap > clearance for gap in circle_gaps(scenario, point))
    # the cells it keeps free are exactly those within r + clearance of an end
    near = np.zeros(space.grid, dtype=bool)
    for point in (space.start, space.goal):
        near |= np.hypot(space.centres[..., 0] - point[0], space.centres[..., 1] - point[1]) <= reach
    assert np.array_equal(space.can_hold, ~near)


def test_clearance_frees_the_cells_beside_the_default_start_and_goal():
    space = workspace()
    b = space.margin
    assert b == pytest.approx(0.5556, abs=1e-4)
    # the paper's rule leaves only b between the ends and the circles of cells (4, 0) and (4, 8)
    assert space.can_hold[4, 0] and space.can_hold[4, 8]
    assert min(circle_gaps(full_scenario(space), space.start)) == pytest.approx(b)
    for clearance in (0.5, b * 0.999):
        assert Workspace(space.bounds, space.grid, space.start, space.goal, clearance).can_hold.all()
    wider = Workspace(space.bounds, space.grid, space.start, space.goal, 1.0)
    assert wider.can_hold.sum() == 81 - 2 and not wider.can_hold[4, 0] and not wider.can_hold[4, 8]
    assert min(circle_gaps(full_scenario(wider), wider.start)) > 1.0
    # a robot of radius 1 can now leave the start: a disc of radius 1 around it is clear
    assert full_scenario(wider).segment_is_free(*wider.start, *wider.start, clearance=1.0)
    assert not full_scenario(space).segment_is_free(*space.start, *space.start, clearance=1.0)
    with pytest.raises(
        ValueError, match=r"cell \(4, 0\) never holds an obstacle: its circle would come within clearance=1"
    ):
        wider.matrix([(4, 0)])


@pytest.mark.parametrize("value", [-1, -1e-9, math.nan, math.inf, -math.inf, "1", None, True, (1,)])
def test_a_bad_clearance_names_the_setting(value):
    space = workspace()
    with pytest.raises(SettingsError) as caught:
        Workspace(space.bounds, space.grid, space.start, space.goal, value)
    assert caught.value.name == "clearance"
    assert str(caught.value) == (
        f"clearance={value!r} is not allowed: clearance must be a number >= 0 (keep every obstacle "
        "at least this far from the start and the goal; 0: the paper's rule)"
    )


def test_clearance_is_part_of_equality_hashing_and_pickling():
    space = workspace()
    wide = Workspace(space.bounds, space.grid, space.start, space.goal, 2)
    assert wide.clearance == 2.0 and isinstance(wide.clearance, float)
    assert wide != space and len({space, wide, Workspace(space.bounds, space.grid, space.start, space.goal)}) == 2
    assert wide == Workspace(space.bounds, space.grid, space.start, space.goal, 2.0)
    assert hash(wide) == hash(Workspace(space.bounds, space.grid, space.start, space.goal, 2.0))
    wide.can_hold  # noqa: B018 - fills the cache, which must not travel
    copy = pickle.loads(pickle.dumps(wide))
    assert copy == wide and copy.clearance == 2.0 and "can_hold" not in copy.__dict__
    assert np.array_equal(copy.can_hold, wide.can_hold)
    scenario = pickle.loads(pickle.dumps(full_scenario(wide)))
    assert scenario.workspace.clearance == 2.0 and scenario.matrix.tolist() == wide.can_hold.tolist()
    assert "clearance=2.0" in repr(wide)


def test_the_clearance_setting_reaches_the_workspace():
    assert make_settings(budget=1000).clearance == 0.0
    assert Workspace.from_settings(make_settings(budget=1000, clearance=1.0)).clearance == 1.0
    assert not Workspace.from_settings(make_settings(budget=1000, clearance=1.0)).can_hold[4, 0]
    for value in (-1, math.nan, math.inf, "1", True):
        with pytest.raises(SettingsError) as setting:
            make_settings(budget=1000, clearance=value)
        with pytest.raises(SettingsError) as direct:
            Workspace((0.0, 0.0, 100.0, 100.0), (9, 9), (0.0, 50.0), (100.0, 50.0), value)
        assert str(setting.value) == str(direct.value)


# the geometry kernel: cells


@pytest.mark.parametrize("size, count", [(10.0, 9), (0.5, 4), (12.5, 8), (100 / 9, 9), (0.1, 10), (25.0, 1)])
def test_cell_index_clamps_at_the_grid_edges(size, count):
    low = -3.0
    high = low + count * size
    cases = {
        low: 0,
        math.nextafter(low, -math.inf): 0,
        low - 1e9: 0,
        high: count - 1,
        math.nextafter(high, math.inf): count - 1,
        high + 1e9: count - 1,
        math.nextafter(high, -math.inf): count - 1,
    }
    for value, expected in cases.items():
        assert geometry.cell_index(value, low, size, count) == expected, value
    vectorised = geometry.cell_indices(np.array(list(cases)), low, size, count)
    assert vectorised.dtype == np.intp and vectorised.tolist() == list(cases.values())


@pytest.mark.parametrize("size", [10.0, 0.5, 12.5, 0.25, 4.0])
def test_a_value_on_a_cell_border_belongs_to_the_higher_cell(size):
    count = 8
    borders = np.arange(1, count) * size  # exact: the sizes are sums of few powers of two
    below = np.nextafter(borders, -np.inf)
    assert [geometry.cell_index(v, 0.0, size, count) for v in borders.tolist()] == list(range(1, count))
    assert [geometry.cell_index(v, 0.0, size, count) for v in below.tolist()] == list(range(count - 1))
    assert geometry.cell_indices(borders, 0.0, size, count).tolist() == list(range(1, count))
    assert geometry.cell_indices(below, 0.0, size, count).tolist() == list(range(count - 1))


@pytest.mark.parametrize("size", [100 / 9, 0.1, 100 / 7, 100 / 3, 1 / 3])
def test_scalar_and_vectorised_cell_indices_differ_only_within_a_rounding_of_a_border(size):
    count = 40
    rng = np.random.default_rng(int(size * 1000))
    anywhere = rng.random(2000) * count * size
    scalar = [geometry.cell_index(v, 0.0, size, count) for v in anywhere.tolist()]
    assert geometry.cell_indices(anywhere, 0.0, size, count).tolist() == scalar
    # next to the borders k * size, up to 3 ulps either side: the rounded quotient may reach k first
    borders = np.arange(1, count) * size
    near = np.concatenate([borders, *(np.nextafter(borders, borders + side * np.inf) for side in (-1, 1))])
    for _ in range(2):
        near = np.concatenate([near, np.nextafter(near, np.inf), np.nextafter(near, -np.inf)])
    vectorised = geometry.cell_indices(near, 0.0, size, count)
    scalar = np.array([geometry.cell_index(v, 0.0, size, count) for v in near.tolist()])
    assert set((vectorised - scalar).tolist()) <= {0, 1}
    differ = near[vectorised != scalar]
    assert len(differ) and np.all(np.abs(differ - np.round(differ / size) * size) <= 8 * np.spacing(differ))


def test_cell_of_is_the_cell_index_of_each_coordinate():
    space = workspace(region=(-30, 10, 50, 70), grid=(3, 8))  # cells 10 x 20
    assert space.cell_of(-30, 10) == (0, 0) and space.cell_of(50, 70) == (2, 7)
    assert space.cell_of(-20, 30) == (1, 1)  # a corner shared by four cells: the highest
    assert space.cell_of(math.nextafter(-20, -math.inf), math.nextafter(30, -math.inf)) == (0, 0)
    assert space.cell_of(1e9, -1e9) == (0, 7)


# the geometry kernel: points and segments


EXACT = workspace(region=(0, 0, 90, 90), grid=(9, 9))  # B = 10, r = 4.5: distances to centres are exact


def test_a_point_touching_a_circle_is_free_one_inside_beyond_the_tolerance_is_not():
    scenario = EXACT.scenario(EXACT.matrix([(4, 4)]), 1)  # centre (45, 45)
    assert EXACT.radius == 4.5
    for x, y in [(49.5, 45.0), (45.0, 40.5), (40.5, 45.0)]:
        assert scenario.is_free(x, y)
        touching = (x + (45.0 - x) * 0.5e-9, y + (45.0 - y) * 0.5e-9)  # 0.5e-9 r inside: touching
        assert scenario.is_free(*touching)
        inside = (x + (45.0 - x) * 2e-9, y + (45.0 - y) * 2e-9)  # 2e-9 r inside: entering
        assert not scenario.is_free(*inside)
        assert not geometry.point_is_free(*inside, scenario.layout, geometry.reach2(4.5))
    assert scenario.is_free(45.0, 45.0 + 4.5) and not scenario.is_free(45.0, 45.0)
    assert not scenario.is_free(90.0 + 1e-9, 45.0) and scenario.is_free(90.0, 45.0)


def random_segments(rng, count, scale=100.0):
    """(x1, y1, x2, y2) rows: long, short, tiny and zero-length segments, some through the centres' lattice."""
    starts = rng.random((count, 2)) * scale
    lengths = rng.choice([scale, scale / 10, 1e-3, 1e-12, 0.0], size=(count, 1))
    ends = starts + rng.normal(size=(count, 2)) * lengths
    return np.concatenate([starts, ends], axis=1)


def test_scalar_and_vectorised_segment_distances_agree_with_each_other_and_with_shapely():
    rng = np.random.default_rng(14)
    segments = random_segments(rng, 3000)
    centres = rng.random((3000, 2)) * 100
    centres[::5] = segments[::5, :2] + (segments[::5, 2:] - segments[::5, :2]) * rng.random((600, 1))  # on them
    x, y = segments[:, 0], segments[:, 1]
    sx, sy = segments[:, 2] - x, segments[:, 3] - y
    vectorised = geometry.segment_gaps2(x, y, sx, sy, centres[:, 0], centres[:, 1])
    for (x1, y1, x2, y2), (cx, cy), gap2 in zip(segments.tolist(), centres.tolist(), vectorised.tolist()):
        scalar = geometry.segment_gap2(x1, y1, x2, y2, cx, cy)
        assert scalar == gap2  # the same operations: the same bits
        line = shapely.LineString([(x1, y1), (x2, y2)]) if (x1, y1) != (x2, y2) else shapely.Point(x1, y1)
        assert math.sqrt(scalar) == pytest.approx(line.distance(shapely.Point(cx, cy)), rel=1e-9, abs=1e-9)
        # entering is coming strictly closer: the distance itself is touching
        assert not geometry.segment_enters(x1, y1, x2, y2, cx, cy, scalar)
        assert geometry.segment_enters(x1, y1, x2, y2, cx, cy, math.nextafter(scalar, math.inf))
    reach2 = rng.random(3000) * 100
    entered = geometry.segments_enter(x, y, sx, sy, centres[:, 0], centres[:, 1], reach2)
    assert entered.tolist() == [
        geometry.segment_enters(*segment, cx, cy, limit)
        for segment, (cx, cy), limit in zip(segments.tolist(), centres.tolist(), reach2.tolist())
    ]


def test_the_vectorised_segment_distances_broadcast():
    gaps = geometry.segment_gaps2(
        np.array([[0.0], [0.0]]), np.array([[0.0], [1.0]]), 10.0, 0.0, np.array([5.0, -3.0, 14.0]), 4.0
    )
    assert gaps.shape == (2, 3)
    assert gaps.tolist() == [[16.0, 25.0, 32.0], [9.0, 18.0, 25.0]]


@pytest.mark.parametrize("grid", [(12, 12), (5, 13), (1, 1)])
def test_first_entered_is_the_first_circle_entered_in_row_major_order(grid):
    """Of every circle, the first in row-major order that the segment enters, and its squared
    distance: the cells its box leaves out are cells it does not enter."""
    rng = np.random.default_rng(grid[0] * 100 + grid[1])
    space = workspace(grid=grid)
    for _ in range(20):
        scenario = space.scenario(rng.random(space.grid) < 0.6, 1)
        layout = scenario.layout
        held = [(int(i), int(j)) for i, j in np.argwhere(scenario.matrix)]  # row-major
        for x1, y1, x2, y2 in random_segments(rng, 50).tolist():
            limit = float(rng.choice([space.radius**2, geometry.reach2(space.radius, 3.0), 100.0, 1e4]))
            gaps = [geometry.segment_gap2(x1, y1, x2, y2, *space.centres[i, j].tolist()) for i, j in held]
            expected = next(((i, j, gap) for (i, j), gap in zip(held, gaps) if gap < limit), None)
            assert geometry.first_entered(x1, y1, x2, y2, layout, limit) == expected


@pytest.mark.parametrize("region", [(100, 100), (-5e6, 4.9e6, -5e6 + 90, 4.9e6 + 90), (1e9, 0, 1e9 + 9, 9)])
def test_the_box_passes_over_no_circle_at_the_edge_of_the_reach(region):
    """first_entered leaves out a centre outside the segment's box grown by the reach: for
    segments that end at, or run along, the reach within a few roundings, it finds what the
    distance alone finds, in a region at the origin or far from it (map coordinates)."""
    space = workspace(grid=(9, 9), region=region)
    entered = passed = 0
    for i, j in [(1, 1), (4, 4), (7, 2), (0, 8)]:
        matrix = np.zeros(space.grid, dtype=bool)
        matrix[i, j] = True
        layout = space.scenario(matrix, 1).layout
        cx, cy = space.centres[i, j].tolist()
        for limit in (geometry.reach2(space.radius), geometry.reach2(space.radius, 0.3), 2.0):
            reach = math.sqrt(limit)
            for relative in (-1e-12, -4e-16, -2e-16, 0.0, 2e-16, 4e-16, 1e-12):
                d = reach * (1 + relative)
                long, short = 5.0 * space.radius / 5, 3.0 * space.radius / 5
                segments = [
                    (cx - d - long, cy, cx - d, cy),  # ends at the reach, left of the centre
                    (cx + d, cy, cx + d + long, cy),  # starts at it, right
                    (cx, cy + d, cx, cy + d + long),  # above
                    (cx - short, cy - d, cx + short, cy - d),  # along the reach, below
                    (cx + d, cy - short, cx + d, cy + short),  # along it, right
                    (cx - d, cy - d, cx - d, cy - d),  # a point at the box's corner
                ]
                for x1, y1, x2, y2 in segments:
                    gap2 = geometry.segment_gap2(x1, y1, x2, y2, cx, cy)
                    found = geometry.first_entered(x1, y1, x2, y2, layout, limit)
                    assert found == ((i, j, gap2) if gap2 < limit else None)
                    entered += found is not None
                    passed += found is None
    assert entered and passed  # both sides of the reach were met


@pytest.mark.parametrize("grid", [(1, 1), (3, 5), (9, 9), (20, 20)])
def test_segment_is_free_looks_at_every_circle_it_could_reach(grid):
    """The box of cells it scans loses nothing: the same answer as every obstacle, each exactly."""
    rng = np.random.default_rng(grid[0] * 100 + grid[1])
    space = workspace(grid=grid)
    scenario = space.scenario(rng.random(grid) < 0.5, 1)
    r = space.radius
    segments = random_segments(rng, 1500)
    segments[:500] = segments[:500].clip(0, 100)
    for x1, y1, x2, y2 in segments.tolist():
        for clearance in (0.0, 1e-7, float(rng.random() * r)):
            limit = geometry.reach2(r, clearance)
            inside = all(0 <= v <= 100 for v in (x1, y1, x2, y2))
            clear = all(geometry.segment_gap2(x1, y1, x2, y2, c.x, c.y) >= limit for c in scenario.obstacles)
            assert scenario.segment_is_free(x1, y1, x2, y2, clearance) == (inside and clear)
            assert geometry.segment_is_free(x1, y1, x2, y2, scenario.layout, limit) == (inside and clear)


def test_one_touching_tolerance_for_every_check():
    """Touching within 1e-9 r is not entering, for the oracle, the planner-side checks and the OMPL
    adapter alike (one function reads the tolerance); the occupancy grid stays exact (conservative)."""
    assert geometry.TOUCHING == 1e-9
    for r in (15.0, 100 / 9 / 2 - 100 / 9 / 20, 0.05120689655172414, 4.536):
        inner = r - 1e-9 * r
        assert geometry.reach2(r) == inner * inner
        assert geometry.reach2(r, 0.25) == (inner + 0.25) * (inner + 0.25)
        assert geometry.oracle_reach2(r) == geometry.reach2(r)  # one number: no last-bit disagreement
        assert geometry.oracle_reach2(r, 1.5) == geometry.reach2(r, 1.5)
        assert geometry.blocking_reach2(r, 0.25) == (r + 0.25) * (r + 0.25)


def test_every_kind_of_matrix_gives_the_same_read_only_layout_without_the_cells_that_cannot_hold():
    space = workspace(grid=(5, 5), start=(10, 50), goal=(90, 50))
    full = np.ones((5, 5), dtype=bool)
    expected = full & space.can_hold
    assert not space.can_hold.all()  # the start's and the goal's cells
    for matrix in (full, full.astype(int), full.tolist(), np.asfortranarray(full), full.astype(float)):
        scenario = space.scenario(matrix, 1)
        assert scenario.matrix.dtype == bool and not scenario.matrix.flags.writeable
        assert np.array_equal(scenario.matrix, expected) and scenario.matrix is not matrix


@pytest.mark.parametrize(
    "fields, said",
    [
        ({"grid": (6, 0)}, "grid=(6, 0) is not allowed: grid must be (rows, cols): two whole numbers >= 1"),
        (
            {"start": (500, 30)},
            "start=(500, 30) is not allowed: start must be a point (x, y) inside the region [0, 200]",
        ),
        ({"bounds": (0, 0, -5, 100)}, "region=(0, 0, -5, 100) is not allowed: region must be"),
    ],
)
def test_a_workspace_built_by_hand_is_checked_as_its_settings_are(fields, said):
    """Hypothesis prints failures as Workspace(...) code; a grid of (6, 0) raised ZeroDivisionError
    and a start outside the region passed (user trial 19)."""
    from pytest_drt import SettingsError

    given = {"bounds": (0, 0, 200, 100), "grid": (6, 12), "start": (20, 30), "goal": (180, 70), **fields}
    with pytest.raises(SettingsError) as refused:
        Workspace(**given)
    assert str(refused.value).startswith(said)
