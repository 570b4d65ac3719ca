import math
import pickle
from types import SimpleNamespace

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from pytest_drt import Circle, SettingsError, Workspace, make_settings
from pytest_drt.settings import SETTING_NAMES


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
        f"clearance={value!r} is not allowed: clearance must be a number >= 0: keep every obstacle "
        "at least this far from the start and the goal"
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


def test_from_settings_reads_clearance_when_the_settings_have_it():
    base = make_settings(budget=1000)
    fields = {"region": base.region, "grid": base.grid, "start": base.start, "goal": base.goal}
    assert Workspace.from_settings(SimpleNamespace(**fields)).clearance == 0.0
    assert Workspace.from_settings(SimpleNamespace(**fields, clearance=1.5)).clearance == 1.5
    with pytest.raises(SettingsError, match="clearance=-2 is not allowed"):
        Workspace.from_settings(SimpleNamespace(**fields, clearance=-2))


@pytest.mark.skipif("clearance" not in SETTING_NAMES, reason="the clearance setting is not in Settings yet")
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
