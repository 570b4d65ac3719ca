import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from pytest_drt import Circle, Workspace, make_settings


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


@settings(max_examples=300, deadline=None)
@given(
    rows=st.integers(1, 12),
    cols=st.integers(1, 12),
    density=st.floats(0, 1),
    seed=st.integers(0, 2**32 - 1),
    x=st.floats(-5, 105, allow_nan=False),
    y=st.floats(-5, 105, allow_nan=False),
)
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


def test_cell_of_clamps_edges():
    space = workspace()
    assert space.cell_of(0, 50) == (4, 0)
    assert space.cell_of(100, 100) == (8, 8)
    assert space.cell_of(-1, -1) == (0, 0)
