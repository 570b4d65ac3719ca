"""Adapting planners: the occupancy grid for grid planners, and the adapters in examples/adapters/."""

import importlib.util
import math
import random
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pytest_drt import Workspace, falsify, make_settings
from pytest_drt.oracle import judge

ADAPTERS = Path(__file__).resolve().parent.parent / "examples" / "adapters"


def adapter(name):
    """An example module of examples/adapters/, loaded under a name of its own."""
    spec = importlib.util.spec_from_file_location(f"adapter_{name}", ADAPTERS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def workspace(clearance=0.0, **options):
    plain = Workspace.from_settings(make_settings(budget=1000, **options))
    return Workspace(plain.bounds, plain.grid, plain.start, plain.goal, clearance)


def full(space, seed=1):
    return space.scenario(np.ones(space.grid, dtype=bool), seed)


def closest_gaps(scenario, box, reach):
    """For each obstacle, the distance from its centre to the closest point of ``box``, minus ``reach``."""
    x0, y0, x1, y1 = box
    return [math.hypot(min(max(c.x, x0), x1) - c.x, min(max(c.y, y0), y1) - c.y) - reach for c in scenario.obstacles]


def brute_force_blocked(scenario, occupancy, reach):
    """Every fine cell against every centre, with the same arithmetic as the windowed computation."""
    ny, nx = occupancy.shape
    x0, _, x1, _ = np.array([occupancy.extent(0, j) for j in range(nx)]).T
    _, y0, _, y1 = np.array([occupancy.extent(i, 0) for i in range(ny)]).T
    blocked = np.zeros((ny, nx), dtype=bool)
    for c in scenario.obstacles:
        gx = np.maximum(np.maximum(x0 - c.x, c.x - x1), 0.0)
        gy = np.maximum(np.maximum(y0 - c.y, c.y - y1), 0.0)
        blocked |= (gy * gy)[:, None] + (gx * gx)[None, :] <= reach * reach
    return blocked


def point_in(box, u, v):
    """The point at fractions (u, v) of ``box``, exactly on its edge for 0 and 1."""
    x0, y0, x1, y1 = box
    x = x0 if u == 0 else x1 if u == 1 else min(max(x0 + u * (x1 - x0), x0), x1)
    y = y0 if v == 0 else y1 if v == 1 else min(max(y0 + v * (y1 - y0), y0), y1)
    return x, y


fractions = st.one_of(st.sampled_from([0.0, 1.0, 0.5]), st.floats(0, 1))
regions = st.one_of(
    st.just((100.0, 100.0)),
    st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(5, 120), st.floats(5, 120)).map(
        lambda r: (r[0], r[1], r[0] + r[2], r[1] + r[3])
    ),
)


@st.composite
def layouts(draw):
    """A scenario (any region, grid, ends, density, clearance) with a resolution and an inflate."""
    region = draw(regions)
    xmin, ymin, xmax, ymax = (0.0, 0.0, *region) if len(region) == 2 else region
    grid = (draw(st.integers(1, 12)), draw(st.integers(1, 12)))
    inside = st.tuples(st.floats(xmin, xmax), st.floats(ymin, ymax))
    space = workspace(
        draw(st.one_of(st.just(0.0), st.floats(0, 10))), region=region, grid=grid, start=draw(inside), goal=draw(inside)
    )
    density = draw(st.floats(0, 1))
    matrix = np.random.default_rng(draw(st.integers(0, 2**32 - 1))).random(grid) < density
    extent = max(xmax - xmin, ymax - ymin)
    resolution = extent * draw(st.one_of(st.sampled_from([0.01, 0.05, 0.1]), st.floats(0.004, 0.6)))
    inflate = draw(st.one_of(st.just(0.0), st.floats(0, 0.2 * extent)))
    return space.scenario(matrix, 1), resolution, inflate


@settings(max_examples=300, deadline=None)
@given(case=layouts(), data=st.data())
def test_a_free_fine_cell_holds_only_free_points(case, data):
    scenario, resolution, inflate = case
    occupancy = scenario.occupancy(resolution, inflate)
    reach = scenario.radius + inflate
    tolerance = 1e-9 * max(scenario.workspace.width, scenario.workspace.height)
    free = np.argwhere(occupancy.free)
    if len(free) == 0:
        return
    for _ in range(5):
        row, col = (int(v) for v in free[data.draw(st.integers(0, len(free) - 1))])
        box = occupancy.extent(row, col)
        # every obstacle's centre lies further than r + inflate from the whole closed cell
        assert all(gap > -tolerance for gap in closest_gaps(scenario, box, reach))
        points = [point_in(box, u, v) for u in (0, 1) for v in (0, 1)]  # the corners
        points += [point_in(box, data.draw(fractions), data.draw(fractions)) for _ in range(8)]
        for x, y in points:
            assert scenario.is_free(x, y), (row, col, box, (x, y))


@settings(max_examples=150, deadline=None)
@given(case=layouts(), data=st.data())
def test_a_blocked_fine_cell_comes_within_reach_of_a_centre(case, data):
    """Conservative but no more than that: a blocked cell touches the inflated circle of a centre."""
    scenario, resolution, inflate = case
    occupancy = scenario.occupancy(resolution, inflate)
    blocked = np.argwhere(occupancy.blocked)
    tolerance = 1e-9 * max(scenario.workspace.width, scenario.workspace.height)
    if not scenario.obstacles:
        assert len(blocked) == 0
    for _ in range(min(5, len(blocked))):
        row, col = (int(v) for v in blocked[data.draw(st.integers(0, len(blocked) - 1))])
        gaps = closest_gaps(scenario, occupancy.extent(row, col), scenario.radius + inflate)
        assert min(gaps) <= tolerance


@settings(max_examples=100, deadline=None)
@given(case=layouts())
def test_the_windowed_grid_equals_every_cell_against_every_centre(case):
    scenario, resolution, inflate = case
    occupancy = scenario.occupancy(resolution, inflate)
    if occupancy.shape[0] * occupancy.shape[1] > 40_000:
        occupancy = scenario.occupancy(resolution * 4, inflate)
    assert np.array_equal(occupancy.blocked, brute_force_blocked(scenario, occupancy, scenario.radius + inflate))


@settings(max_examples=100, deadline=None)
@given(case=layouts())
def test_the_grid_from_each_circle_s_cells_worked_out_once_equals_the_one_worked_out_per_scenario(case):
    from pytest_drt import scenario as scenario_module

    scenario, resolution, inflate = case
    once = scenario.occupancy(resolution, inflate)
    stamps = scenario_module._stamps(scenario.workspace, once.shape[1], once.shape[0], float(inflate))
    x_edges, y_edges = once._x_edges, once._y_edges
    each = scenario_module._blocked(
        x_edges, y_edges, scenario.workspace.centres[scenario.matrix], scenario.radius, inflate
    )
    assert np.array_equal(once.blocked, each)
    if stamps is not None:  # and per circle: the cells its stamp names are those it blocks alone
        indices, offsets = stamps
        k = int(np.flatnonzero(scenario.workspace.can_hold)[0]) if scenario.workspace.can_hold.any() else 0
        alone = scenario_module._blocked(
            x_edges, y_edges, scenario.workspace.centres.reshape(-1, 2)[k : k + 1], scenario.radius, inflate
        )
        assert sorted(indices[offsets[k] : offsets[k + 1]].tolist()) == np.flatnonzero(alone).tolist()


def test_the_default_grid_takes_its_circles_cells_worked_out_once_and_a_finer_one_does_not(monkeypatch):
    from pytest_drt import scenario as scenario_module

    scenario = workspace().scenario(np.random.default_rng(8).random((9, 9)) < 0.5, 1)
    assert scenario_module._stamps(scenario.workspace, 200, 200, 0.0) is not None  # resolution 0.5
    assert scenario_module._stamps(scenario.workspace, 2000, 2000, 0.0) is None  # 0.05: 81 windows of 224 x 224
    quick = scenario.occupancy(0.5, 0.25)
    monkeypatch.setattr(scenario_module, "STAMP_CELLS", 0)
    scenario_module._stamps.cache_clear()
    assert np.array_equal(scenario.occupancy(0.5, 0.25).blocked, quick.blocked)
    scenario_module._stamps.cache_clear()


@settings(max_examples=200, deadline=None)
@given(case=layouts(), data=st.data())
def test_a_move_between_free_neighbours_stays_free(case, data):
    scenario, resolution, inflate = case
    occupancy = scenario.occupancy(resolution, inflate)
    ny, nx = occupancy.shape
    free = np.argwhere(occupancy.free)
    if len(free) == 0:
        return
    for _ in range(5):
        row, col = (int(v) for v in free[data.draw(st.integers(0, len(free) - 1))])
        dr, dc = data.draw(st.sampled_from([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]))
        other = (row + dr, col + dc)
        if not (0 <= other[0] < ny and 0 <= other[1] < nx and occupancy.free[other]):
            continue
        a, b = occupancy.centre(row, col), occupancy.centre(*other)
        assert scenario.segment_is_free(*a, *b, clearance=inflate * (1 - 1e-9))


@settings(max_examples=200, deadline=None)
@given(
    density=st.floats(0, 1),
    seed=st.integers(0, 2**32 - 1),
    resolution=st.one_of(st.sampled_from([0.5, 0.25, 0.1, 0.3]), st.floats(0.1, 0.555)),
)
def test_start_and_goal_cells_are_free_on_the_default_geometry_below_b(density, seed, resolution):
    space = workspace()
    assert resolution < space.margin
    scenario = space.scenario(np.random.default_rng(seed).random(space.grid) < density, 1)
    occupancy = scenario.occupancy(resolution)
    assert occupancy.free[occupancy.start] and occupancy.free[occupancy.goal]


@settings(max_examples=200, deadline=None)
@given(
    rows=st.integers(1, 12),
    cols=st.integers(1, 12),
    start=st.tuples(st.floats(0, 100), st.floats(0, 100)),
    goal=st.tuples(st.floats(0, 100), st.floats(0, 100)),
    clearance=st.floats(2, 20),
    fine=st.floats(0.05, 0.99),
    spare=st.floats(0, 0.99),
)
def test_with_clearance_the_end_cells_are_free_for_fine_enough_grids(rows, cols, start, goal, clearance, fine, spare):
    """Every circle keeps more than ``clearance`` from start and goal, so the cell holding either is
    free whenever its diagonal plus ``inflate`` stays below the clearance."""
    space = workspace(clearance, grid=(rows, cols), start=start, goal=goal)
    resolution = fine * clearance / math.sqrt(2)
    inflate = spare * (clearance - math.sqrt(2) * resolution)
    occupancy = full(space).occupancy(resolution, inflate)
    assert occupancy.free[occupancy.start] and occupancy.free[occupancy.goal]


@pytest.mark.parametrize(
    ("resolution", "inflate", "clearance", "free"),
    [(0.45, 0.1, 0.1, True), (0.5, 0.1, 0.1, False), (0.55, 0.0, 0.0, True), (0.57, 0.0, 0.0, False)]
    + [(0.5, 0.1, 0.6, True)],
)
def test_the_end_cells_are_free_below_b_as_planners_md_says(resolution, inflate, clearance, free):
    """On the defaults (b = 0.556, start and goal on the edges beside their cells' circles): the fine
    cells holding them are free when resolution + inflate < b, whatever a clearance below b; a
    clearance above b keeps their cells' obstacles out."""
    space = workspace(clearance)
    assert space.margin == pytest.approx(5 / 9)
    occupancy = full(space).occupancy(resolution, inflate)
    assert bool(occupancy.free[occupancy.start]) is free and bool(occupancy.free[occupancy.goal]) is free


def test_the_grid_layout_row_zero_at_the_lowest_y():
    space = workspace(grid=(2, 2))
    scenario = space.scenario(np.array([[True, False], [False, False]]), 1)  # lower-left cell only
    occupancy = scenario.occupancy(1.0)
    assert occupancy.shape == (100, 100) and occupancy.cell_size == (1.0, 1.0) and occupancy.origin == (0.0, 0.0)
    assert occupancy.blocked[25, 25] and not occupancy.blocked[75, 75] and not occupancy.blocked[25, 75]
    assert occupancy.start == (50, 0) and occupancy.goal == (50, 99)  # (0, 50) lies on the edge of row 50
    assert occupancy.cell(100, 100) == (99, 99) and occupancy.cell(-5, 200) == (99, 0)
    assert occupancy.cell(1.0, 0.999) == (0, 1)  # a shared edge belongs to the higher cell
    assert occupancy.extent(0, 1) == (1.0, 0.0, 2.0, 1.0) and occupancy.centre(0, 1) == (1.5, 0.5)
    with pytest.raises(ValueError):
        occupancy.blocked[0, 0] = False
    assert occupancy.free.tolist() == (~occupancy.blocked).tolist()
    assert repr(occupancy) == "Occupancy(100x100 cells of 1 x 1, inflate=0)"


def test_a_cell_that_touches_a_circle_is_blocked():
    scenario = full(workspace(grid=(1, 1)))  # one circle: centre (50, 50), r = 45
    occupancy = scenario.occupancy(5.0)
    touching = occupancy.cell(95, 50)
    assert touching == (10, 19) and occupancy.extent(*touching) == (95.0, 50.0, 100.0, 55.0)
    assert scenario.is_free(95, 50)  # at distance r exactly: free, but the cell counts as blocked
    assert occupancy.blocked[touching] and occupancy.blocked[9, 19] and occupancy.blocked[10, 0]
    assert occupancy.free[15, 19] and occupancy.free[0, 0]


def test_a_resolution_that_does_not_divide_the_region_gives_slightly_smaller_cells():
    scenario = full(workspace(region=(-10.0, 5.0, 90.0, 35.0)))
    occupancy = scenario.occupancy(0.3, inflate=0.25)
    assert occupancy.shape == (100, 334)  # ceil(30 / 0.3), ceil(100 / 0.3)
    dx, dy = occupancy.cell_size
    assert dx == pytest.approx(100 / 334) and dy == pytest.approx(0.3) and dx <= 0.3
    assert occupancy.origin == (-10.0, 5.0)
    assert occupancy.extent(99, 333)[2:] == (90.0, 35.0)  # the last cells end on the region's edge
    assert occupancy.inflate == 0.25
    ny, nx = occupancy.shape
    centres = [occupancy.centre(i, j) for i in (0, ny - 1) for j in (0, nx - 1)]
    assert all(-10 < x < 90 and 5 < y < 35 for x, y in centres)
    assert scenario.occupancy(0.1).shape == (300, 1000)  # 100 / 0.1 rounds to 1000.000...1: no extra cell


def test_inflate_grows_the_blocked_area():
    scenario = full(workspace())
    counts = [scenario.occupancy(0.5, inflate).blocked.sum() for inflate in (0.0, 0.25, 0.5, 1.0)]
    assert counts == sorted(counts) and counts[0] < counts[-1]
    assert scenario.occupancy(0.5, 0.6).blocked[scenario.occupancy(0.5).start]  # inflate > b - resolution


def test_path_runs_from_the_start_through_cell_centres_to_the_goal():
    scenario = workspace().scenario(np.zeros((9, 9), dtype=bool), 1)
    occupancy = scenario.occupancy(0.5)
    cells = [occupancy.start, (100, 1), (101, 2), occupancy.goal]
    assert occupancy.path(np.array(cells)) == [
        (0.0, 50.0),
        (0.25, 50.25),
        (0.75, 50.25),
        (1.25, 50.75),
        (99.75, 50.25),
        (100.0, 50.0),
    ]
    assert occupancy.path([]) == [(0.0, 50.0), (100.0, 50.0)]


def test_path_gives_each_cell_centre_s_floats_whatever_holds_the_cells():
    rng = np.random.default_rng(3)
    scenario = workspace().scenario(rng.random((9, 9)) < 0.4, 1)
    for resolution in (0.5, 0.37, 3.0):  # 0.37 divides nothing: cells slightly smaller
        occupancy = scenario.occupancy(resolution)
        ny, nx = occupancy.shape
        cells = np.column_stack([rng.integers(0, ny, 50), rng.integers(0, nx, 50)])
        expected = [scenario.start, *[occupancy.centre(int(r), int(c)) for r, c in cells], scenario.goal]
        listed = [tuple(cell) for cell in cells.tolist()]
        ends = [scenario.start, scenario.goal]
        forms = [cells, cells.astype(np.int32), cells + 0.5, listed, (cell for cell in listed)]  # + 0.5: int() of each
        for form, wanted in [*((form, expected) for form in forms), (np.empty((0, 2)), ends), ([], ends)]:
            path = occupancy.path(form)
            assert path == wanted and all(type(point) is tuple and type(point[0]) is float for point in path)
    with pytest.raises(ValueError, match=r"cells must be \(row, col\) pairs"):
        occupancy.path([(1, 2, 3)])
    with pytest.raises(ValueError, match=r"cells must be \(row, col\) pairs, got an array of shape \(4,\)"):
        occupancy.path(np.arange(4))


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ((0,), "resolution=0 is not allowed: resolution must be a finite number > 0"),
        ((-0.5,), "resolution=-0.5 is not allowed"),
        ((math.nan,), "resolution=nan is not allowed"),
        ((math.inf,), "resolution=inf is not allowed"),
        ((True,), "resolution=True is not allowed"),
        (("0.5",), "resolution='0.5' is not allowed"),
        ((0.001,), r"resolution=0.001 is not allowed: it gives 100000 x 100000 fine cells, more than 100,000,000"),
        ((0.5, -1), "inflate=-1 is not allowed: inflate must be a finite number >= 0"),
        ((0.5, math.nan), "inflate=nan is not allowed"),
        ((0.5, math.inf), "inflate=inf is not allowed"),
        ((0.5, None), "inflate=None is not allowed"),
    ],
)
def test_bad_occupancy_arguments_say_what_is_allowed(arguments, message):
    with pytest.raises(ValueError, match=message):
        full(workspace()).occupancy(*arguments)


def test_occupancy_of_a_full_map_at_the_benchmarks_resolutions():
    """What they cost is a benchmark's figure, not an assertion: python benchmarks/throughput.py."""
    scenario = full(workspace())  # 81 obstacles
    for resolution, side in ((0.5, 200), (0.1, 1000)):
        occupancy = scenario.occupancy(resolution)
        assert occupancy.shape == (side, side) and occupancy.free[occupancy.start] and occupancy.free[occupancy.goal]
        assert occupancy.blocked[occupancy.cell(*scenario.workspace.centres[4, 4])]  # an obstacle's centre is blocked


def test_the_grid_astar_adapter_never_gives_up_and_meets_115():
    grid = adapter("test_grid_astar")
    space = workspace()
    rng = np.random.default_rng(5)
    layouts = [np.ones(space.grid, dtype=bool)] + [rng.random(space.grid) < rng.random() for _ in range(40)]
    for matrix in layouts:
        scenario = space.scenario(matrix, 1)
        verdict = judge(grid.grid_planner(scenario), scenario, budget=115)
        assert verdict.kind == "ok" and verdict.length <= 112.21, verdict
    # the path the docstring promises: the edge column, the free row at y = 44, the other edge
    occupancy = full(space).occupancy(0.5)
    cells = [(row, 0) for row in range(100, 88, -1)] + [(88, col) for col in range(200)]
    cells += [(row, 199) for row in range(89, 101)]
    assert all(occupancy.free[cell] for cell in cells)
    assert judge(occupancy.path(cells), full(space), budget=math.inf).length == pytest.approx(112.2071, abs=1e-4)


def test_the_grid_astar_adapter_on_a_walled_map_gives_none():
    grid = adapter("test_grid_astar")
    free = np.ones((5, 5), dtype=bool)
    free[:, 2] = False
    assert grid.astar(free.tolist(), (0, 0), (4, 4)) is None
    assert grid.astar(free.tolist(), (0, 2), (4, 4)) is None
    free[2, 2] = True
    assert grid.astar(free.tolist(), (0, 0), (4, 4)) == [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4)]


def test_the_python_rrt_adapter_is_reproducible_with_seed_globals():
    rrt = adapter("test_python_rrt").rrt
    space = workspace()
    scenario = space.scenario(np.random.default_rng(3).random(space.grid) < 0.5, 7)
    paths = []
    for _ in range(2):
        random.seed(7)
        paths.append(rrt(scenario))
    random.seed(8)
    assert paths[0] == paths[1] != rrt(scenario)
    assert judge(paths[0], scenario, budget=250).kind == "ok"
    runs = [falsify(rrt, budget=250, iterations=8, seed=4, shrink=False) for _ in range(2)]
    assert [r.length for r in runs[0].history] == [r.length for r in runs[1].history]
    assert runs[0].passed
