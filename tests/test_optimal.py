"""The exact shortest path of a disc robot (pytest_drt.optimal), against a closed form, independent
bounds (paths along the cell borders, regular polygons inscribed in and circumscribed about the
inflated circles, a fine conservative grid), the oracle and the free space's connectivity."""

import math

import numpy as np
import pytest
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from pytest_drt import SettingsError, Workspace
from pytest_drt.optimal import ShortestPath, shortest_path
from pytest_drt.oracle import judge

REGION = (0.0, 0.0, 100.0, 100.0)
SPACE = Workspace(REGION, (9, 9), (0.0, 50.0), (100.0, 50.0))
R0 = SPACE.radius  # 5.0 on the default 9 x 9 grid; b = 100 / 180


def random_scenarios(count, seed, space=SPACE, density=(0.2, 0.7)):
    rng = np.random.default_rng(seed)
    return [space.scenario(rng.random(space.grid) < rng.uniform(*density), 1) for _ in range(count)]


def polyline_length(points):
    return float(np.hypot(*np.diff(np.asarray(points, dtype=float), axis=0).T).sum())


def clearance(points, scenario):
    """The least distance from the polyline to an obstacle's centre (inf without obstacles)."""
    centres = np.array([(c.x, c.y) for c in scenario.obstacles]).reshape(-1, 2)
    if not len(centres):
        return math.inf
    points = np.asarray(points, dtype=float)
    a, step = points[:-1, None, :], np.diff(points, axis=0)[:, None, :]
    offset = centres[None, :, :] - a
    length2 = (step**2).sum(axis=-1)
    t = np.clip(np.where(length2 > 0, (offset * step).sum(axis=-1) / np.where(length2 > 0, length2, 1), 0), 0, 1)
    return float(np.sqrt(((offset - t[..., None] * step) ** 2).sum(axis=-1)).min())


def in_region(points, scenario):
    xmin, ymin, xmax, ymax = scenario.bounds
    points = np.asarray(points)
    return bool(
        ((points[:, 0] >= xmin) & (points[:, 0] <= xmax) & (points[:, 1] >= ymin) & (points[:, 1] <= ymax)).all()
    )


def check_path(found, scenario, robot_radius):
    """The polyline runs from start to goal, in the region, out of every inflated circle, and its
    length is within [length, length x (1 + 1e-3)]."""
    points = found.points
    assert points[0] == scenario.start and points[-1] == scenario.goal
    assert in_region(points, scenario)
    if robot_radius == 0:
        assert judge(points, scenario, math.inf).kind == "ok"
    # the drawn points lie DRAW_MARGIN x R outside the circles: not even rounding brings them in
    assert clearance(points, scenario) >= scenario.radius + robot_radius
    drawn = polyline_length(points)
    assert found.length <= drawn <= found.length * (1 + 1e-3)


# bounds computed without the visibility graph


def border_path_length(scenario):
    """The shortest path along the cell borders and the diagonals of empty cells (free for a robot of
    radius at most b: circles keep b inside their cells), judged by the oracle: (length, points);
    None unless start and goal lie on column borders."""
    rows, cols = scenario.grid
    bx, by = scenario.workspace.cell_size
    xmin, ymin = scenario.bounds[:2]
    corner = np.arange((rows + 1) * (cols + 1)).reshape(rows + 1, cols + 1)
    xy = np.stack(np.meshgrid(xmin + np.arange(cols + 1) * bx, ymin + np.arange(rows + 1) * by), axis=-1).reshape(-1, 2)
    edges = [(corner[:, :-1].ravel(), corner[:, 1:].ravel()), (corner[:-1, :].ravel(), corner[1:, :].ravel())]
    empty = ~scenario.matrix
    edges += [(corner[:-1, :-1][empty], corner[1:, 1:][empty]), (corner[:-1, 1:][empty], corner[1:, :-1][empty])]
    # the ends, on a border, join the two corners of their border segment
    ends = []
    for x, y in (scenario.start, scenario.goal):
        node = len(xy) + len(ends)
        ends.append((x, y))
        on_column = abs((x - xmin) / bx - round((x - xmin) / bx)) < 1e-12
        j, i = round((x - xmin) / bx), math.floor((y - ymin) / by)
        if not on_column:
            return None
        pair = [corner[min(i, rows - 1), j], corner[min(i, rows - 1) + 1, j]]
        edges.append((np.array([node, node]), np.array(pair)))
    xy = np.concatenate([xy, np.array(ends)])
    u = np.concatenate([e[0] for e in edges])
    v = np.concatenate([e[1] for e in edges])
    weight = np.hypot(*(xy[u] - xy[v]).T)
    graph = csr_matrix((weight, (u, v)), shape=(len(xy), len(xy)))
    distance, before = dijkstra(graph, directed=False, indices=len(xy) - 2, return_predecessors=True)
    if not np.isfinite(distance[-1]):
        return None
    route = [len(xy) - 1]
    while route[-1] != len(xy) - 2:
        route.append(before[route[-1]])
    points = xy[route[::-1]].tolist()
    assert judge(points, scenario, math.inf).kind == "ok"  # it avoids the circles
    return float(distance[-1]), points


def polygon_path_length(scenario, reach, sides, outside):
    """The shortest start-goal path among regular polygons of ``sides`` sides around every centre:
    inscribed in the circle of radius ``reach`` (its length is a lower bound) or circumscribed about
    it (an upper bound: its vertices outside the region are left out); None without a path.
    Returns (length, points)."""
    centres = np.array([(c.x, c.y) for c in scenario.obstacles]).reshape(-1, 2)
    apothem = reach * math.cos(math.pi / sides) if not outside else reach * (1 + 1e-7)
    corner = apothem / math.cos(math.pi / sides)
    angles = 2 * math.pi * np.arange(sides) / sides
    vertices = (centres[:, None, :] + corner * np.stack([np.cos(angles), np.sin(angles)], axis=-1)).reshape(-1, 2)
    if outside:
        xmin, ymin, xmax, ymax = scenario.bounds
        inside = (
            (vertices[:, 0] >= xmin) & (vertices[:, 0] <= xmax) & (vertices[:, 1] >= ymin) & (vertices[:, 1] <= ymax)
        )
        vertices = vertices[inside]
    points = np.concatenate([np.array([scenario.start, scenario.goal]), vertices])
    i, j = np.triu_indices(len(points), 1)
    free = np.ones(len(i), dtype=bool)
    a, step = points[i], points[j] - points[i]
    normals = np.stack([np.cos(angles + math.pi / sides), np.sin(angles + math.pi / sides)], axis=-1)  # (sides, 2)
    eps = 1e-9  # touching a polygon is not entering it (the upper bound's are 1e-7 x R beyond the circles)
    length2 = (step**2).sum(axis=1)
    for centre in centres:
        offset = centre - a
        t = np.clip((offset * step).sum(axis=1) / np.maximum(length2, 1e-300), 0, 1)
        gap = np.hypot(*(offset - t[:, None] * step).T)
        free &= gap >= apothem - eps  # entering the polygon's inscribed disc is entering it
        band = np.flatnonzero(free & (gap < corner))
        if not len(band):
            continue
        # Cyrus-Beck: the part of the segment strictly inside every edge's half-plane
        num = apothem - eps - (a[band] - centre) @ normals.T  # (band, sides)
        den = step[band] @ normals.T
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = num / den
        low = np.max(np.where(den < 0, ratio, 0.0), axis=1, initial=0.0)
        high = np.min(np.where(den > 0, ratio, 1.0), axis=1, initial=1.0)
        parallel_out = ((den == 0) & (num <= 0)).any(axis=1)
        free[band[(low < high) & ~parallel_out]] = False
    u, v = i[free], j[free]
    weight = np.sqrt(length2[free])
    graph = csr_matrix((np.maximum(weight, 1e-300), (u, v)), shape=(len(points), len(points)))
    distance, before = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(distance[1]):
        return None
    route = [1]
    while route[-1] != 0:
        route.append(before[route[-1]])
    return float(distance[1]), points[route[::-1]].tolist()


MOVES = [(0, 1), (1, -1), (1, 0), (1, 1), (1, -2), (1, 2), (2, -1), (2, 1)]
"""Half the 16 moves of the grid (the other half are these backwards)."""


def grid_path(scenario, robot_radius, resolution):
    """The shortest 16-connected path over the free cells of the conservative occupancy grid (every
    point of a free cell lies further than R from every centre; a move between centres stays in
    free cells): a feasible path, so never shorter than the exact one. (length, points) or None."""
    grid = scenario.occupancy(resolution, inflate=robot_radius)
    free = grid.free
    ny, nx = free.shape
    dx, dy = grid.cell_size
    index = np.arange(ny * nx).reshape(ny, nx)
    us, vs, ws = [], [], []
    for di, dj in MOVES:
        # the cells a move crosses: both ends, and for a knight's move the two it passes between
        cells = [(0, 0), (di, dj)]
        if abs(di) + abs(dj) == 3:
            si, sj = int(np.sign(di)), int(np.sign(dj))
            cells += [(si, 0), (si, dj)] if abs(di) == 2 else [(0, sj), (di, sj)]
        lo_i, hi_i = -min(c[0] for c in cells), ny - max(c[0] for c in cells)
        lo_j, hi_j = -min(c[1] for c in cells), nx - max(c[1] for c in cells)
        ok = np.ones((hi_i - lo_i, hi_j - lo_j), dtype=bool)
        for ci, cj in cells:
            ok &= free[lo_i + ci : hi_i + ci, lo_j + cj : hi_j + cj]
        source = index[lo_i:hi_i, lo_j:hi_j][ok]
        us.append(source)
        vs.append(source + di * nx + dj)
        ws.append(np.full(len(source), math.hypot(di * dy, dj * dx)))
    graph = csr_matrix((np.concatenate(ws), (np.concatenate(us), np.concatenate(vs))), shape=(ny * nx, ny * nx))
    start, goal = grid.start, grid.goal
    if not (free[start] and free[goal]):
        return None
    s, g = index[start], index[goal]
    distance, before = dijkstra(graph, directed=False, indices=s, return_predecessors=True)
    if not np.isfinite(distance[g]):
        return None
    route = [g]
    while route[-1] != s:
        route.append(before[route[-1]])
    points = grid.path([divmod(int(k), nx) for k in route[::-1]])
    return polyline_length(points), points


# closed forms


@pytest.mark.parametrize("robot_radius", [0.0, 1.0])
def test_one_circle_on_the_line_has_the_closed_form_length(robot_radius):
    # start (0, 50), goal (100, 50), one circle at (50, 50): the path runs along a tangent from the
    # start (length sqrt(d^2 - R^2), d = 50), touching at angle pi - acos(R/d) from the centre, over
    # the arc to the tangent point of the goal at angle acos(R/d) (span pi - 2 acos(R/d)), and down
    # the goal's tangent
    scenario = SPACE.scenario(SPACE.matrix([(4, 4)]), 1)
    reach, d = R0 + robot_radius, 50.0
    expected = 2 * math.sqrt(d * d - reach * reach) + reach * (math.pi - 2 * math.acos(reach / d))
    found = shortest_path(scenario, robot_radius)
    assert found.length == pytest.approx(expected, rel=1e-12)
    check_path(found, scenario, robot_radius)
    assert max(abs(y - 50) for _, y in found.points) == pytest.approx(reach, rel=1e-6)  # over the top or bottom


def test_passing_a_circle_on_its_right_wraps_its_angle_zero():
    # from (50, 0) up to (50, 100) past the circle at (50, 50), whose left neighbour (4, 3) closes the
    # left side but for a gap 2b wide, longer: the path runs around the right, through angle 0
    space = Workspace(REGION, (9, 9), (50.0, 0.0), (50.0, 100.0))
    scenario = space.scenario(space.matrix([(4, 4), (4, 3)]), 1)
    found = shortest_path(scenario)
    d = 50.0
    assert found.length == pytest.approx(2 * math.sqrt(d * d - R0 * R0) + R0 * (math.pi - 2 * math.acos(R0 / d)))
    assert max(x for x, _ in found.points) == pytest.approx(50 + R0, rel=1e-6)
    check_path(found, scenario, 0.0)


def test_the_empty_map_is_the_straight_line():
    scenario = SPACE.scenario(np.zeros((9, 9), dtype=bool), 1)
    for robot_radius in (0.0, 2.0):
        found = shortest_path(scenario, robot_radius)
        assert found == ShortestPath(100.0, ((0.0, 50.0), (100.0, 50.0)))


def test_a_free_straight_line_among_obstacles_is_the_answer():
    scenario = SPACE.scenario(SPACE.matrix([(0, 0), (8, 8), (3, 4), (5, 4)]), 1)
    assert shortest_path(scenario).points == ((0.0, 50.0), (100.0, 50.0))
    assert shortest_path(scenario, 6.0).points == ((0.0, 50.0), (100.0, 50.0))  # 38.9 + 11 < 50
    # grown by 6.5, the circles of (3, 4) and (5, 4) overlap across the line: around them
    found = shortest_path(scenario, 6.5)
    assert found is not None and found.length > 100.0
    check_path(found, scenario, 6.5)


def test_two_circles_in_a_column_are_passed_around_below():
    # circles at (4, 4) and (5, 4), centres (50, 50) and (50, 61.1): going above the first means
    # squeezing between the two, longer than the closed form of one circle, which going below gives
    scenario = SPACE.scenario(SPACE.matrix([(4, 4), (5, 4)]), 1)
    found = shortest_path(scenario)
    d = 50.0
    expected = 2 * math.sqrt(d * d - R0 * R0) + R0 * (math.pi - 2 * math.acos(R0 / d))
    assert found.length == pytest.approx(expected, rel=1e-12)
    check_path(found, scenario, 0.0)
    assert min(y for _, y in found.points) == pytest.approx(50 - R0, rel=1e-6)  # below, not between


def test_a_wall_with_gaps_is_crossed_through_a_gap():
    # column 4 full but row 4: the circles above and below leave a corridor along y = 50 of width
    # 2 x (11.1 - r) > 0; the straight line passes through it untouched
    cells = [(i, 4) for i in range(9) if i != 4]
    scenario = SPACE.scenario(SPACE.matrix(cells), 1)
    assert shortest_path(scenario).length == 100.0
    # with every cell of the column, the path squeezes through one of the gaps 2b wide between its
    # circles (or along an edge of the region, b from the end circles)
    scenario = SPACE.scenario(SPACE.matrix([(i, 4) for i in range(9)]), 1)
    found = shortest_path(scenario)
    check_path(found, scenario, 0.0)
    grid = grid_path(scenario, 0.0, 0.5)
    assert found.length <= grid[0]


# the ends


def test_an_end_inside_an_inflated_circle_has_no_path_and_one_outside_the_region_is_refused():
    scenario = SPACE.scenario(SPACE.matrix([(4, 0)]), 1)  # centre (5.56, 50): 5.56 from the start
    assert shortest_path(scenario, 0.0) is not None
    assert shortest_path(scenario, 0.5) is not None  # R = 5.5 < 5.56
    assert shortest_path(scenario, 1.0) is None
    with pytest.raises(SettingsError, match=r"start=\(-1.0, 50.0\) is not allowed"):  # no workspace to plan in
        Workspace(REGION, (9, 9), (-1.0, 50.0), (100.0, 50.0))


def test_an_end_on_an_inflated_circle_leaves_along_it():
    # the start lies exactly R = 100/18 from the centre of (4, 0) when robot_radius = b
    scenario = SPACE.scenario(SPACE.matrix([(4, 0)]), 1)
    b = SPACE.margin
    found = shortest_path(scenario, b)
    assert found is not None
    assert found.length > 100.0
    reach = R0 + b
    assert clearance(found.points, scenario) >= reach - 1e-9 * reach


# walls: overlapping inflated circles and the region's edges


GOAL_RING = [(3, 8), (3, 7), (4, 7), (5, 7), (5, 8)]
"""Around the goal (100, 50), leaving (4, 8) empty: neighbours 11.1 apart, (3, 8) and (5, 8) 5.6
from the right edge."""


def test_a_ring_of_overlapping_circles_walls_the_goal_off():
    scenario = SPACE.scenario(SPACE.matrix(GOAL_RING), 1)
    assert min(math.dist(scenario.goal, (c.x, c.y)) for c in scenario.obstacles) > R0 + 1.5  # the goal is free
    assert shortest_path(scenario, 1.5) is None  # neighbours overlap (13 > 11.1), the end ones cross the edge
    found = shortest_path(scenario, 0.5)  # 11 < 11.1: a gap of 0.1 between neighbours
    assert found is not None
    check_path(found, scenario, 0.5)
    for missing in GOAL_RING:  # any gap opens the ring
        opened = SPACE.scenario(SPACE.matrix([cell for cell in GOAL_RING if cell != missing]), 1)
        found = shortest_path(opened, 1.5)
        assert found is not None
        check_path(found, opened, 1.5)


def test_a_ring_of_circles_walls_the_start_off():
    ring = [(3, 0), (3, 1), (4, 1), (5, 1), (5, 0)]
    scenario = SPACE.scenario(SPACE.matrix(ring), 1)
    assert shortest_path(scenario, 1.0) is None
    assert shortest_path(scenario, 0.0) is not None


def test_a_column_of_circles_crossing_the_edges_is_a_wall():
    scenario = SPACE.scenario(SPACE.matrix([(i, 4) for i in range(9)]), 1)
    assert shortest_path(scenario, 1.5) is None  # top and bottom circles cross the region's edges
    # one circle short at the top: the gap between its neighbour and the top edge is 11.1 - 6.5 wide
    scenario = SPACE.scenario(SPACE.matrix([(i, 4) for i in range(8)]), 1)
    found = shortest_path(scenario, 1.5)
    check_path(found, scenario, 1.5)
    assert max(y for _, y in found.points) > 83.3  # over the column's top circle
    # one short at the bottom: under the column
    scenario = SPACE.scenario(SPACE.matrix([(i, 4) for i in range(1, 9)]), 1)
    found = shortest_path(scenario, 1.5)
    check_path(found, scenario, 1.5)
    assert min(y for _, y in found.points) < 16.7


def test_arcs_stop_where_inflated_circles_overlap():
    # two overlapping circles across the line: the path wraps their union, never the lens inside
    scenario = SPACE.scenario(SPACE.matrix([(4, 4), (4, 5)]), 1)
    found = shortest_path(scenario, 1.5)
    check_path(found, scenario, 1.5)
    reach, gap = R0 + 1.5, SPACE.cell_size[0]
    # over both (or under): the start's tangent to the left circle (centre 50 from the start), its arc
    # up to the top, the outer bitangent (length gap), the right circle's arc down to the goal's
    # tangent (centre 100 - 50 - gap from the goal)
    expected = gap
    for d in (50.0, 50.0 - gap):
        expected += math.sqrt(d * d - reach * reach) + reach * (math.pi / 2 - math.acos(reach / d))
    assert found.length == pytest.approx(expected, rel=1e-12)


# many layouts


def test_paths_pass_the_oracle_and_keep_clear():
    counts = {0.0: 0, 0.5: 0, 1.5: 0}
    for robot_radius, seed in ((0.0, 1), (0.5, 2), (1.5, 3)):
        for scenario in random_scenarios(80, seed):
            found = shortest_path(scenario, robot_radius)
            if found is None:
                assert robot_radius > SPACE.margin  # a point robot (or one thinner than b) always gets through
                continue
            counts[robot_radius] += 1
            check_path(found, scenario, robot_radius)
    assert min(counts.values()) >= 20


def test_lengths_lie_between_independent_bounds():
    # lower: the straight line; upper: a path along the cell borders (free for robots up to b)
    checked = 0
    for robot_radius, seed in ((0.0, 11), (0.5, 12)):
        for scenario in random_scenarios(150, seed):
            found = shortest_path(scenario, robot_radius)
            upper, points = border_path_length(scenario)
            assert clearance(points, scenario) >= R0 + robot_radius
            assert math.dist(scenario.start, scenario.goal) <= found.length <= upper + 1e-9
            checked += 1
    assert checked == 300


@pytest.mark.parametrize("robot_radius", [0.0, 1.0])
def test_lengths_lie_between_inscribed_and_circumscribed_polygons(robot_radius):
    # the free space among polygons inscribed in the inflated circles holds the true free space, and
    # the polygons circumscribed about them leave a part of it: lower <= length <= upper
    sides = 8
    for scenario in random_scenarios(12, 21 + int(robot_radius), density=(0.3, 0.6)):
        found = shortest_path(scenario, robot_radius)
        reach = R0 + robot_radius
        lower = polygon_path_length(scenario, reach, sides, outside=False)
        upper = polygon_path_length(scenario, reach, sides, outside=True)
        if found is None:
            assert upper is None
            continue
        assert lower is not None and lower[0] <= found.length + 1e-9
        if upper is not None:
            assert clearance(upper[1], scenario) >= reach  # a feasible path
            assert found.length <= upper[0] + 1e-9
            assert upper[0] <= 1.03 * found.length  # and close


@pytest.mark.parametrize("robot_radius", [0.0, 1.0])
def test_a_fine_grid_is_never_shorter(robot_radius):
    # every path of the conservative grid is feasible, so none is shorter than the exact length
    for scenario in random_scenarios(5, 31 + int(robot_radius), density=(0.3, 0.6)):
        found = shortest_path(scenario, robot_radius)
        grid = grid_path(scenario, robot_radius, 0.5)
        if grid is None:
            continue
        length, points = grid
        assert clearance(points, scenario) > R0 + robot_radius
        assert found is not None and found.length <= length + 1e-9
        assert length <= 1.05 * found.length  # and the grid is fine enough to come close


@pytest.mark.parametrize("robot_radius", [1.0, 1.5])
def test_no_path_exactly_when_the_free_space_is_cut(robot_radius):
    # the free cells of a fine conservative occupancy grid, 8-connected: at radius 1 and 1.5 on 9 x 9
    # every gap between circles, or between a circle and an edge, is at least 2.7 wide or closed by
    # an overlap at least 0.4 deep, so the grid at 0.25 sees the same connectivity
    seen = {True: 0, False: 0}
    for scenario in random_scenarios(60, 41 + int(robot_radius * 2), density=(0.4, 0.65)):
        grid = scenario.occupancy(0.25, inflate=robot_radius)
        labels, _ = ndimage.label(grid.free, structure=np.ones((3, 3)))
        connected = labels[grid.start] != 0 and labels[grid.start] == labels[grid.goal]
        found = shortest_path(scenario, robot_radius)
        assert (found is not None) == connected
        seen[connected] += 1
    assert min(seen.values()) >= 10


# the interface


def test_same_layout_same_object_and_the_same_numbers():
    scenario = random_scenarios(1, 51)[0]
    first = shortest_path(scenario, 0.5)
    assert shortest_path(scenario, 0.5) is first
    twin = SPACE.scenario(scenario.matrix.copy(), 7)  # rebuilt, another seed
    assert shortest_path(twin, 0.5) is first
    from pytest_drt.optimal import _solve

    _solve.cache_clear()
    again = shortest_path(twin, 0.5)
    assert again is not first and again == first
    assert shortest_path(scenario, 0.0) != first


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, True, "1"])
def test_a_bad_robot_radius_is_refused(bad):
    with pytest.raises(ValueError, match="robot_radius"):
        shortest_path(SPACE.scenario(np.zeros((9, 9), dtype=bool), 1), bad)


def test_other_grids_and_regions():
    # non-square cells and a 20 x 20 grid, against the grid bound and the oracle
    for space, count in (
        (Workspace((0.0, 0.0, 100.0, 50.0), (5, 8), (0.0, 25.0), (100.0, 25.0)), 10),
        (Workspace(REGION, (20, 20), (0.0, 47.5), (100.0, 52.5)), 4),
    ):
        for scenario in random_scenarios(count, 61, space=space, density=(0.3, 0.6)):
            found = shortest_path(scenario)
            check_path(found, scenario, 0.0)
            grid = grid_path(scenario, 0.0, 0.5)
            if grid is not None:
                assert found.length <= grid[0] + 1e-9
