import functools
import math
import tracemalloc
from collections import namedtuple
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from pytest_drt import Verdict, Workspace, geometry, judge, make_settings, oracle
from pytest_drt.oracle import VERDICT_KINDS, as_points, examine, first_collision, path_length

Point = namedtuple("Point", "x y")

SPACE = Workspace.from_settings(make_settings(budget=1000, grid=(3, 3)))
R = SPACE.radius  # 100/3/2 - 100/3/20 = 15.0
EMPTY = SPACE.scenario(np.zeros((3, 3), dtype=bool), 1)
MIDDLE = SPACE.scenario(np.array([[0, 0, 0], [0, 1, 0], [0, 0, 0]], dtype=bool), 1)
STRAIGHT = [(0.0, 50.0), (100.0, 50.0)]
BELOW = [(0.0, 50.0), (0.0, 10.0), (100.0, 10.0), (100.0, 50.0)]


def verdict(path, scenario=EMPTY, budget=130.0):
    return judge(path, scenario, budget)


def test_radius_of_the_fixture_grid():
    assert R == pytest.approx(15.0)


def test_ok_and_budget_carry_length_and_quality():
    ok = verdict(STRAIGHT)
    assert (ok.kind, ok.length, ok.quality) == ("ok", 100.0, 0.01)
    assert not ok.failed
    over = verdict(BELOW, budget=150)
    assert over.kind == "budget" and over.length == pytest.approx(180.0)
    assert over.quality == pytest.approx(1 / 180) and over.failed
    assert "180.0000 > budget 150" in over.detail


def test_length_equal_to_budget_is_ok():
    assert verdict(STRAIGHT, budget=100.0).kind == "ok"


def test_error_keeps_the_traceback_and_scores_zero():
    result = judge(None, EMPTY, 130, traceback="Traceback ...\nZeroDivisionError: division by zero\n")
    assert result.kind == "error" and result.quality == 0.0
    assert "ZeroDivisionError" in result.detail and "Traceback" in result.traceback


class GridNode:
    """A grid library's node, returned by mistake instead of its (x, y)."""

    def __init__(self, x, y):
        self.x, self.y = x, y

    def __repr__(self):
        return f"GridNode(x={self.x}, y={self.y})"


class Unprintable:
    def __repr__(self):
        raise RuntimeError("no repr")


@pytest.mark.parametrize("path", [None, [], (), np.zeros((0, 2))])
def test_no_path(path):
    assert verdict(path).kind == "no_path"
    assert verdict(path).quality == 0.0


@pytest.mark.parametrize(
    "path, reason",
    [
        ([(0, 50)], "at least 2 points"),
        ([(0, 50, 1), (100, 50, 1)], "k x 2"),
        ([(0, 50), (100,)], "not an array of points"),
        ([(0, 50), (math.nan, 50), (100, 50)], "point 1 is not finite"),
        ([(0, 50), (math.inf, 50)], "not finite"),
        ([("0", "50"), ("100", "50")], "numbers"),
        ([(True, False), (True, True)], "numbers"),
        (42, "expected a sequence"),
        ("not a path", "numbers"),
        ([(0, 50), (object(), 50)], "points must hold numbers: point 1 holds <object object at"),
        ([(0, 50), (100, None)], "points must hold numbers: point 1 holds None (NoneType)"),
        ([GridNode(0, 50), GridNode(100, 50)], "pairs of numbers: point 0 is GridNode(x=0, y=50) (GridNode)"),
        ([GridNode(0, "5" * 99), GridNode(1, 2)], "point 0 is GridNode(x=0, y=" + "5" * 41 + "... (GridNode)"),
        ([(0, 50), (100, Unprintable())], "point 1 holds ? (Unprintable)"),
    ],
)
def test_invalid(path, reason):
    result = verdict(path)
    assert result.kind == "invalid" and result.quality == 0.0
    assert reason in result.detail
    assert result.length is None


def test_numpy_and_integer_points_are_fine():
    assert verdict(np.array(STRAIGHT)).kind == "ok"
    assert verdict([[0, 50], [100, 50]]).kind == "ok"
    assert verdict(iter(STRAIGHT)).kind == "ok"


def test_endpoints_within_tolerance():
    tolerance = 1e-6 * 100
    assert verdict([(0.0, 50.0 + 0.9 * tolerance), (100.0, 50.0)]).kind == "ok"
    far = verdict([(0.0, 50.0 + 2 * tolerance), (100.0, 50.0)])
    assert far.kind == "endpoints" and "first point" in far.detail
    assert verdict([(0.0, 50.0), (99.0, 50.0)]).kind == "endpoints"
    assert verdict(list(reversed(STRAIGHT))).kind == "endpoints"


def test_an_endpoints_verdict_on_whole_numbers_asks_whether_they_are_grid_cells():
    from pytest_drt.oracle import CELLS_HINT

    cells = verdict([(100, 0), (100, 1), (101, 2), (101, 2), (100, 3)])  # a grid's (row, col) cells as they are
    assert cells.kind == "endpoints" and cells.detail.endswith(f"({CELLS_HINT})")
    assert CELLS_HINT not in verdict([(0.0, 50.0), (99.5, 50.0)]).detail  # a fractional point: no question
    assert CELLS_HINT not in verdict([(0, 50), (100, 50)]).detail  # whole numbers that are a path: ok
    reversed_path = verdict([(100, 50), (50, 0), (0, 50)])  # whole numbers, but no grid's steps
    assert reversed_path.kind == "endpoints" and CELLS_HINT not in reversed_path.detail
    assert CELLS_HINT not in verdict([(0, 100), (100, 50)]).detail  # two points: a transposed pair, say


def test_a_transposed_array_is_asked_about():
    path = np.array([(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 50.0)])
    flipped = verdict(path.T)
    assert flipped.kind == "invalid"
    assert (
        flipped.detail
        == "expected k x 2 coordinates, got shape (2, 4) (transposed? a row of x and a row of y: return its .T)"
    )
    assert "transposed" not in verdict(np.zeros((4, 3))).detail


def test_bounds():
    result = verdict([(0.0, 50.0), (50.0, 100.5), (100.0, 50.0)])
    assert result.kind == "bounds" and "point 1" in result.detail
    assert verdict([(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 50.0)], budget=200).kind == "ok"


@pytest.mark.parametrize("points", [4, 200], ids=["short", "long"])
@pytest.mark.parametrize("form", ["list", "array"])
def test_a_path_far_outside_is_a_bounds_verdict_without_a_length(points, form):
    """Coordinates near float's limits: the length overflows (fsum raises, numpy warns, and the
    suite turns warnings into errors); the verdict stands, with no length."""
    far = [(0.0, 50.0)] + [(0.0, 1e308), (0.0, -1e308)] * (points // 2 - 1) + [(100.0, 50.0)]
    path = far if form == "list" else np.array(far)
    result = verdict(path, MIDDLE)
    assert result.kind == "bounds" and result.length is None and result.quality == 0.0
    assert result.detail.startswith("point 1 (0, 1e+308) lies outside the region")
    first = [(1e308, 0.0), (-1e308, 0.0)] + far[1:]  # the first point is no start either: endpoints
    ends = verdict(first if form == "list" else np.array(first), MIDDLE)
    assert ends.kind == "endpoints" and ends.length is None


COORDINATES = st.one_of(
    st.floats(-120.0, 220.0),  # in the region, or near it
    st.floats(allow_nan=True, allow_infinity=True),  # anything a float holds, 1e308 included
    st.integers(-(2**70), 2**70),
    st.sampled_from([0, 50, 100, 0.0, 50.0, 100.0]),
)


@settings(max_examples=300, deadline=None)
@given(
    middle=st.lists(st.tuples(COORDINATES, COORDINATES), max_size=12),
    ends=st.booleans(),
    repeat=st.sampled_from([1, 8]),  # 8: past SMALL_PATH, numpy's route
    form=st.sampled_from(["list", "array", "lists"]),
    layout=st.sampled_from(["empty", "middle"]),
)
def test_any_answer_of_numbers_gets_a_verdict_without_a_warning(middle, ends, repeat, form, layout):
    """Whatever numbers a planner returns, the oracle gives a verdict (the suite turns any numpy
    warning into an error), and its length is finite or None."""
    points = list(middle) * repeat
    if ends:
        points = [(0.0, 50.0), *points, (100.0, 50.0)]
    answer = points if form == "list" else [list(p) for p in points] if form == "lists" else None
    if form == "array":
        try:
            answer = np.array(points, dtype=float) if points else np.empty((0, 2))
        except OverflowError:  # an int past float's range: numpy refuses the array itself
            answer = points
    result = verdict(answer, EMPTY if layout == "empty" else MIDDLE, budget=1e6)
    assert result.kind in VERDICT_KINDS
    assert result.length is None or (math.isfinite(result.length) and result.length >= 0)
    assert math.isfinite(result.quality) or result.length == 0


def test_collision_is_exact_not_sampled():
    # the chord's ends are far outside the circle; only its middle dips 1e-6 inside
    y = 50.0 + R - 1e-6
    dipping = [(0.0, 50.0), (0.0, y), (100.0, y), (100.0, 50.0)]
    result = verdict(dipping, MIDDLE, budget=1000)
    assert result.kind == "collision"
    assert "cell (1, 1)" in result.detail and "segment 1" in result.detail
    grazing = [(0.0, 50.0), (0.0, 50.0 + R + 1e-9), (100.0, 50.0 + R + 1e-9), (100.0, 50.0)]
    assert verdict(grazing, MIDDLE, budget=1000).kind == "ok"


def test_collision_of_a_zero_length_segment_inside_a_circle():
    path = [(0.0, 50.0), (50.0, 50.0), (50.0, 50.0), (100.0, 50.0)]
    assert verdict(path, MIDDLE, budget=1000).kind == "collision"


def test_verdicts_are_checked_in_the_documented_order():
    # the oracle's kinds close the list (how the call ended may come before: error, and others)
    assert VERDICT_KINDS[-10:] == (
        "error",
        "unsolvable",
        "no_path",
        "invalid",
        "endpoints",
        "bounds",
        "collision",
        "budget",
        "suboptimal",
        "ok",
    )
    # out of bounds *and* colliding *and* over budget: bounds comes first
    path = [(0.0, 50.0), (50.0, 50.0), (50.0, 200.0), (100.0, 50.0)]
    assert verdict(path, MIDDLE, budget=10).kind == "bounds"
    # colliding and over budget: collision
    assert verdict(STRAIGHT, MIDDLE, budget=10).kind == "collision"
    # wrong end and colliding: endpoints
    assert verdict([(0.0, 50.0), (90.0, 50.0)], MIDDLE, budget=10).kind == "endpoints"


def test_path_length():
    assert path_length(np.array([(0.0, 0.0), (3.0, 4.0), (3.0, 5.0)])) == 6.0


def test_quality_of_a_zero_length_path():
    assert Verdict("ok", 0.0).quality == math.inf
    assert Verdict("collision", 10.0).quality == 0.0


class ArrayOnly:
    """Converts to an array, but has neither __iter__ nor __len__ (nor __getitem__)."""

    def __init__(self, value):
        self.value = value

    def __array__(self, dtype=None, copy=None):
        if isinstance(self.value, Exception):
            raise self.value
        return np.asarray(self.value, dtype=dtype)


def test_an_object_that_only_converts_to_an_array_is_a_path():
    result = verdict(ArrayOnly(STRAIGHT))
    assert (result.kind, result.length) == ("ok", 100.0)
    points, reason = as_points(ArrayOnly(STRAIGHT))
    assert reason == "" and points.tolist() == [list(p) for p in STRAIGHT]
    assert verdict(ArrayOnly(BELOW), MIDDLE, budget=1000).kind == "ok"
    assert verdict(ArrayOnly(STRAIGHT), MIDDLE, budget=1000).kind == "collision"
    assert examine(ArrayOnly(np.array(STRAIGHT, dtype=np.int32)), EMPTY, 130.0)[1].dtype == float


@pytest.mark.parametrize(
    "value, kind, reason",
    [
        (np.zeros((0, 2)), "no_path", "no path"),
        ([(0.0, 50.0)], "invalid", "at least 2 points"),
        ([(0.0, 50.0, 1.0), (100.0, 50.0, 1.0)], "invalid", "k x 2"),
        ([(0.0, 50.0), (math.nan, 50.0)], "invalid", "not finite"),
        (np.array([("0", "50"), ("100", "50")]), "invalid", "numbers"),
        (3.0, "invalid", "k x 2"),
        (ValueError("no array today"), "invalid", "not an array of points (ValueError: no array today)"),
    ],
    ids=["empty", "one point", "three columns", "nan", "strings", "scalar", "raises"],
)
def test_an_array_only_object_gets_the_verdict_of_its_array(value, kind, reason):
    result = verdict(ArrayOnly(value))
    assert result.kind == kind and reason in result.detail


def test_iterables_with_an_array_method_are_still_read_point_by_point():
    class Listed(list):
        def __array__(self, dtype=None, copy=None):
            raise AssertionError("not called: the object is iterable")

    assert verdict(Listed(STRAIGHT)).kind == "ok"


def reference_first_collision(points, scenario):
    """The oracle's collision check before bounded memory: every segment against every obstacle at once."""
    hits = reference_hits(points, scenario)
    if hits is None or not hits.any():
        return None
    segment, obstacle = np.argwhere(hits)[0]
    i, j = np.argwhere(scenario.matrix)[obstacle]
    return int(segment), (int(i), int(j))


def reference_collisions(points, scenario):
    """What :func:`every_collision` gets from the reference, in one pass: every colliding segment
    with its first obstacle (the reference judges each segment on its own, so asking it again on
    the rest of the path gives the same segments)."""
    hits = reference_hits(points, scenario)
    if hits is None:
        return []
    cells = np.argwhere(scenario.matrix)
    return [(int(s), tuple(map(int, cells[np.argmax(hits[s])]))) for s in np.flatnonzero(hits.any(axis=1))]


def reference_hits(points, scenario):
    """(segments, obstacles) bools: the segment comes strictly closer than the reach to the centre
    (None without obstacles)."""
    centres = scenario.workspace.centres[scenario.matrix]  # (n, 2), cells in row-major order
    if not len(centres):
        return None
    starts = points[:-1, None, :]
    steps = (points[1:] - points[:-1])[:, None, :]
    length2 = (steps**2).sum(axis=-1)
    offsets = centres[None, :, :] - starts
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(length2 > 0, (offsets * steps).sum(axis=-1) / length2, 0.0)
    t = np.clip(t, 0.0, 1.0)
    gaps = offsets - t[..., None] * steps
    reach = scenario.radius * (1 - 1e-9) + scenario.robot_radius  # the documented touching tolerance
    return (gaps**2).sum(axis=-1) < reach * reach


LAYOUTS = {
    "9x9": {},
    "20x20": {"grid": (20, 20)},
    "exact 9x9": {"region": (0, 0, 90, 90), "grid": (9, 9)},  # B = 10, r = 4.5: tangents are exact
    "wide cells": {"region": (100, 50), "grid": (5, 4)},  # 25 x 10
    "tall cells": {"region": (-30, 10, 50, 70), "grid": (3, 8)},  # 10 x 20
    "non-square grid": {"region": (0, 0, 160, 90), "grid": (9, 16)},
    "one row": {"grid": (1, 7)},
    "one column": {"grid": (6, 1)},
    "one cell": {"grid": (1, 1)},
}


def random_scenario(rng, options):
    space = Workspace.from_settings(make_settings(budget=1000, **options))
    density = rng.choice([0.2, 0.5, 0.8, 1.0])
    return space.scenario(rng.random(space.grid) < density, int(rng.integers(100)))


def random_paths(rng, scenario):
    """Paths of every shape the fast check treats apart: short and long segments, tangents, borders."""
    space = scenario.workspace
    xmin, ymin, xmax, ymax = space.bounds
    bx, by = space.cell_size
    r = space.radius
    rows, cols = space.grid
    lows, highs = np.array([xmin, ymin]), np.array([xmax, ymax])
    size = highs - lows
    # a random walk, steps of ~0.05, 0.3 or 0.8 cell: mostly short segments, some spanning 3 cells or more
    steps = rng.normal(size=(300, 2)) * rng.choice([0.05, 0.3, 0.8]) * np.array([bx, by])
    walk = np.clip(space.start + np.cumsum(steps, axis=0), lows, highs)
    yield "walk", walk
    # long segments anywhere, a little outside the region too
    yield "uniform", lows - 0.05 * size + rng.random((60, 2)) * 1.1 * size
    # a walk on the lattice of cell corners: along borders, diagonals through centres, repeats
    moves = rng.integers(-1, 2, size=(200, 2))
    moves[rng.random(200) < 0.05] *= rng.integers(2, 5)
    lattice = np.clip(np.cumsum(moves, axis=0) + [rows // 2, cols // 2], 0, [rows, cols])  # corner (row, col)
    yield "lattice", np.column_stack([xmin + lattice[:, 1] * bx, ymin + lattice[:, 0] * by])
    # along a border line, split into many points (never a collision: borders are B/2 > r from centres)
    line = np.linspace(xmin, xmax, 500)
    row = int(rng.integers(rows + 1))
    yield "border", np.column_stack([line, np.full(500, ymin + row * by)])
    # tangent to circles (distance exactly r where the numbers allow), and one ulp inside or outside
    centres = space.centres.reshape(-1, 2)[rng.integers(rows * cols, size=40)]
    sides = rng.choice([-1.0, 1.0], size=(40, 1))
    reach = rng.choice([0.0, 0.3, 1.0, 3.0], size=(40, 1)) * min(bx, by)
    horizontal = rng.random((40, 1)) < 0.5
    ulp = rng.choice([-1, 0, 0, 0, 1], size=(40, 1))
    level = centres + sides * r * np.where(horizontal, [[0.0, 1.0]], [[1.0, 0.0]])
    level = np.nextafter(level, level + ulp)  # ulp 0 leaves it
    along = np.where(horizontal, [[1.0, 0.0]], [[0.0, 1.0]]) * reach
    tangents = np.stack([level - along, level + along], axis=1).reshape(-1, 2)
    yield "tangents", tangents
    # zero-length segments: repeated points, some at centres or inside circles
    points = np.concatenate([walk[:40], centres[:10], centres[:10] + 0.9 * r * rng.random((10, 2))])
    points = np.repeat(points[rng.permutation(len(points))], rng.integers(1, 4, size=len(points)), axis=0)
    yield "repeats", points
    # all of them, shuffled by blocks: collisions of short and long segments in any order
    blocks = [walk[:50], tangents[:20], points[:30], lattice[:40], lows + rng.random((10, 2)) * size]
    yield "mixed", np.concatenate([blocks[k] for k in rng.permutation(len(blocks))])


def every_collision(check, points, scenario):
    """(segment, cell) of every segment the check finds colliding, by asking again after each."""
    found, first = [], 0
    while len(points) - first >= 2:
        hit = check(points[first:], scenario)
        if hit is None:
            break
        found.append((first + hit[0], hit[1]))
        first += hit[0] + 1
    return found


def reference_collisions_summary(points, scenario, limit):
    """:func:`oracle.collisions` from the reference's every pair: the first ``limit`` colliding
    segments and the deepest of them, its deepest circle."""
    hits = reference_hits(points, scenario)
    if hits is None:
        return 0, None
    colliding = np.flatnonzero(hits.any(axis=1))[:limit]
    if not len(colliding):
        return 0, None
    centres = scenario.workspace.centres[scenario.matrix]
    reach = scenario.radius + scenario.robot_radius
    best = None
    for segment in colliding:
        (x1, y1), (x2, y2) = points[segment], points[segment + 1]
        gaps = [geometry.segment_gap2(x1, y1, x2, y2, cx, cy) for cx, cy in centres]
        nearest = int(np.argmin(gaps))
        entered = reach - math.sqrt(gaps[nearest])
        if best is None or entered > best[2]:
            best = int(segment), tuple(int(v) for v in np.argwhere(scenario.matrix)[nearest]), entered
    return len(colliding), best


@pytest.mark.parametrize("layout", ["9x9", "20x20", "non-square grid"])
def test_collisions_counts_the_colliding_segments_and_finds_the_deepest(layout):
    rng = np.random.default_rng(11)
    found, at_once = set(), 0
    for _ in range(4):
        scenario = random_scenario(rng, LAYOUTS[layout])
        space = scenario.workspace
        lows, highs = np.array(space.bounds[:2]), np.array(space.bounds[2:])
        steps = rng.normal(size=(300, 2)) * 0.1 * np.array(space.cell_size)
        walk = np.clip(space.start + np.cumsum(steps, axis=0), lows, highs)  # a grid planner's: one pass
        reach = scenario.radius + scenario.robot_radius
        at_once += oracle._own_cells_collisions(walk, scenario, oracle.COLLISIONS_COUNTED, reach) is not None
        for name, points in [*random_paths(rng, scenario), ("fine walk", walk)]:
            for limit in (3, oracle.COLLISIONS_COUNTED):
                count, deepest = oracle.collisions(points, scenario, limit)
                expected_count, expected = reference_collisions_summary(points, scenario, limit)
                assert count == expected_count, name
                if expected is None:
                    assert deepest is None, name
                else:
                    assert deepest[:2] == expected[:2] and deepest[2] == pytest.approx(expected[2], abs=1e-9), name
                found.add(count > 1 and deepest[0] != oracle.first_collision(points, scenario)[0])
    assert True in found  # paths where the deepest segment is not the first colliding one
    assert at_once == 4  # the fine walks took the one-pass count


@pytest.mark.parametrize("chunks", ["default", "blocks", "tiny"])
@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_first_collision_matches_the_reference(layout, chunks, monkeypatch):
    if chunks != "default":  # the cell blocks even for short paths (default: all pairs at once)
        monkeypatch.setattr(oracle, "DIRECT_PAIRS", 0)
    if chunks == "tiny":  # many chunks, and long segments a few at a time
        monkeypatch.setattr(oracle, "SEGMENT_CHUNK", 7)
        monkeypatch.setattr(oracle, "PAIR_CHUNK", 5)
    rng = np.random.default_rng(sorted(LAYOUTS).index(layout))
    kinds = set()
    for _ in range(4):
        scenario = random_scenario(rng, LAYOUTS[layout])
        for name, points in random_paths(rng, scenario):
            expected = reference_collisions(points, scenario)
            assert every_collision(first_collision, points, scenario) == expected, name
            assert first_collision(points, scenario) == reference_first_collision(points, scenario), name
            small = oracle._small_first_collision(points.tolist(), scenario) if scenario.matrix.any() else None
            assert (small and small[:2]) == reference_first_collision(points, scenario), name  # the short paths' check
            kinds.add((name, bool(expected)))
    # the paths did collide, and did not (borders never do)
    assert {"walk", "uniform", "mixed", "tangents"} <= {name for name, hit in kinds if hit}
    assert ("border", False) in kinds


def test_exactly_tangent_segments_do_not_collide():
    space = Workspace.from_settings(make_settings(budget=1000, region=(0, 0, 90, 90), grid=(9, 9)))
    scenario = space.scenario(space.matrix([(4, 4)]), 1)  # centre (45, 45), r = 4.5 exactly
    assert space.radius == 4.5
    top = 45.0 + 4.5
    for path in ([(30.0, top), (60.0, top)], [(40.5, 30.0), (40.5, 60.0)], [(45.0, top), (45.0, top)]):
        assert first_collision(np.array(path), scenario) is None
    touching = top - 4.5 * 0.5e-9  # within the touching tolerance: still touching
    assert first_collision(np.array([(30.0, touching), (60.0, touching)]), scenario) is None
    inside = top - 4.5 * 2e-9
    assert first_collision(np.array([(30.0, inside), (60.0, inside)]), scenario) == (0, (4, 4))
    assert first_collision(np.array([(45.0, inside), (45.0, inside)]), scenario) == (0, (4, 4))


def lower_edge_path(scenario, count):
    """``count`` points: start, down to y = ymin, along the lower edge split evenly, up to the goal."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    xmin, ymin, xmax, _ = scenario.bounds
    edge = np.column_stack([np.linspace(xmin, xmax, count - 2), np.full(count - 2, ymin)])
    return np.vstack([[x0, y0], edge, [x1, y1]])


def judged_with_peak(path, scenario, budget=1000.0):
    """The verdict on ``path`` and the tracemalloc peak (bytes) while judging it."""
    tracemalloc.start()
    try:
        result = judge(path, scenario, budget)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return result, peak


MILLION = 10**6


@pytest.mark.parametrize("grid", [(9, 9), (20, 20)], ids=["9x9", "20x20"])
def test_a_million_point_path_is_judged_in_bounded_memory(grid):
    space = Workspace.from_settings(make_settings(budget=1000, grid=grid))
    rows, cols = grid
    matrix = np.random.default_rng(5).random(grid) < 0.5
    matrix[0, cols - 1] = True
    scenario = space.scenario(matrix, 1)
    free = lower_edge_path(scenario, MILLION)
    result, peak = judged_with_peak(free, scenario)
    assert result.kind == "ok" and result.length == pytest.approx(200.0, rel=1e-9)
    assert peak < 200 * 2**20
    # the same, but the lower edge leads into the centre of cell (0, cols - 1) before the goal
    late = np.vstack([free[:-1], [space.centre(0, cols - 1)], free[-1:]])
    result, peak = judged_with_peak(late, scenario)
    segment = MILLION - 2
    assert result.kind == "collision" and f"segment {segment} " in result.detail
    assert f"cell (0, {cols - 1})" in result.detail
    assert first_collision(late, scenario) == (segment, (0, cols - 1))
    assert peak < 200 * 2**20


def test_a_million_point_path_with_long_segments_is_judged_in_bounded_memory():
    space = Workspace.from_settings(make_settings(budget=10**9, grid=(20, 20)))
    scenario = space.scenario(np.random.default_rng(6).random((20, 20)) < 0.5, 1)
    # up and down the column borders, right then back left: long segments, none colliding
    xs = np.repeat(np.arange(21) * 5.0, 2)
    ys = np.tile([0.0, 100.0, 100.0, 0.0], 11)[: len(xs)]
    there = np.column_stack([xs, ys])
    laps = np.tile(np.vstack([there, there[::-1]]), (MILLION // (2 * len(there)), 1))
    path = np.vstack([[0.0, 50.0], laps, [(100.0, 0.0), (100.0, 50.0)]])
    result, peak = judged_with_peak(path, scenario, budget=10**9)
    assert result.kind == "ok" and result.length == pytest.approx(len(laps) // 84 * 4400 + 200, rel=1e-9)
    assert peak < 200 * 2**20


# how deep a collision went


def test_a_collision_through_the_centre_has_depth_r():
    result = verdict(STRAIGHT, MIDDLE, budget=1000)
    assert result.kind == "collision" and (result.segment, result.cell) == (0, (1, 1))
    assert result.depth == R
    assert result.detail == (
        "segment 0 (0, 50) -> (100, 50) enters the obstacle of cell (1, 1) (centre (50, 50), radius 15) by 15"
    )


def test_a_grazing_collision_has_a_small_depth():
    y = 50.0 + R - 1e-6
    dipping = [(0.0, 50.0), (0.0, y), (100.0, y), (100.0, 50.0)]
    result = verdict(dipping, MIDDLE, budget=1000)
    assert result.kind == "collision" and result.segment == 1
    assert result.depth == pytest.approx(1e-6, rel=1e-6)
    assert result.detail == (
        "segment 1 (0, 65) -> (100, 65) enters the obstacle of cell (1, 1) (centre (50, 50), radius 15) by 1e-06"
    )


@pytest.mark.parametrize("path", [STRAIGHT, BELOW, [(0.0, 50.0), (50.0, 100.5), (100.0, 50.0)], None])
def test_only_a_collision_has_a_depth(path):
    result = verdict(path, EMPTY, budget=1000)
    assert result.kind != "collision" and result.depth is None


def test_long_and_short_paths_give_the_same_depth(monkeypatch):
    """The numpy route finds the segment, the scalar distance gives its depth: the bits of the short route."""
    rng = np.random.default_rng(11)
    seen = 0
    for _ in range(30):
        scenario = random_scenario(rng, LAYOUTS["9x9"])
        for _, points in random_paths(rng, scenario):
            path = np.vstack([[scenario.start], points[:60], [scenario.goal]])
            short = judge(path, scenario, 1e9)
            monkeypatch.setattr(oracle, "SMALL_PATH", 0)
            long = judge(path, scenario, 1e9)
            monkeypatch.undo()
            fields = ("kind", "segment", "cell", "point", "depth")
            assert [getattr(long, name) for name in fields] == [getattr(short, name) for name in fields]
            if short.kind == "collision":
                seen += 1
                assert long.detail == short.detail and 0.0 <= short.depth <= scenario.radius
                a, b = path[short.segment : short.segment + 2].tolist()
                centre = shapely.Point(scenario.workspace.centre(*short.cell))
                gap = (shapely.LineString([a, b]) if a != b else shapely.Point(a)).distance(centre)
                assert short.depth == pytest.approx(scenario.radius - gap, abs=1e-9)
    assert seen > 20


@pytest.mark.parametrize("region", [(100, 100), (-30, 10, 50, 70)])
def test_a_long_path_in_the_region_is_judged_as_the_general_route_judges_it(region, monkeypatch):
    """A grid planner's answer, a long float array or list of tuples in the region, skips the bounds
    scan, the finiteness check and numpy's error state; its verdict is the general route's (every
    check in turn), field by field, in the region and out of it."""
    space = Workspace.from_settings(make_settings(budget=150, region=region, grid=(9, 9)))
    rng = np.random.default_rng(5)
    lows, highs = np.array(space.bounds[:2]), np.array(space.bounds[2:])
    fields = ("kind", "length", "detail", "segment", "cell", "point", "depth")
    kinds = set()
    for _ in range(12):
        scenario = space.scenario(rng.random(space.grid) < 0.3, 1)
        route = connected(np.array([space.start, *(lows + rng.random((4, 2)) * (highs - lows)), space.goal]), 1.0)
        stray = route.copy()
        stray[len(stray) // 2] = highs + [space.tolerance * 2, 0.0]  # just outside: bounds
        edge = route.copy()
        edge[len(edge) // 2] = highs + space.tolerance / 2  # within the tolerance: in
        for points in (route, stray, edge):
            expected = oracle._judge_points(as_points(points)[0], scenario, 150)
            for form in (points, [tuple(point) for point in points.tolist()]):
                assert [getattr(examine(form, scenario, 150)[0], name) for name in fields] == [
                    getattr(expected, name) for name in fields
                ]
            kinds.add(expected.kind)
    assert {"bounds", "collision"} <= kinds
    broken = route.copy()
    broken[3, 1] = np.nan
    assert examine(broken, scenario, 150)[0].kind == examine(broken.tolist(), scenario, 150)[0].kind == "invalid"
    assert oracle._in_region(route, space) and not oracle._in_region(broken, space)
    expected = oracle._judge_points(route, scenario, 150)
    for name in ("_first_outside", "finite_points"):
        monkeypatch.setattr(oracle, name, None)  # not called for a path in the region
    for form in (route, route.tolist()):
        assert examine(form, scenario, 150)[0].detail == expected.detail


def connected(points, step):
    """``points`` with points added on the way between each and the next: segments under ``step``."""
    parts = [points[:1]]
    for a, b in zip(points[:-1], points[1:]):
        count = int(np.hypot(*(b - a)) // step) + 1
        parts.append(a + (b - a) * (np.arange(1, count + 1) / count)[:, None])
    return np.concatenate(parts)


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
@pytest.mark.parametrize("robot", [0.0, 0.2])
def test_the_own_cells_check_of_short_segments_matches_the_reference(layout, robot):
    """Paths in the region whose segments are all shorter than the chord bound: each segment is
    checked against its ends' cells only, and finds what every obstacle does."""
    rng = np.random.default_rng(11)
    seen = set()
    for _ in range(4):
        scenario = random_scenario(rng, {**LAYOUTS[layout], "robot_radius": robot})
        space = scenario.workspace
        if not scenario.matrix.any():
            continue
        limit = oracle._own_cells_reach(space) ** 0.5
        assert 0.4 * min(space.cell_size) < limit < min(space.cell_size)  # about half a cell
        lows, highs = np.array(space.bounds[:2]), np.array(space.bounds[2:])
        steps = rng.normal(size=(400, 2)) * rng.choice([0.05, 0.2]) * min(space.cell_size)
        steps *= np.minimum(1.0, 0.9 * limit / np.hypot(steps[:, 0], steps[:, 1]))[:, None]
        walk = np.clip(space.start + np.cumsum(steps, axis=0), lows, highs)  # on the borders too
        # segments just under the bound cutting corners and grazing circles: diagonals through
        # cell corners, tangents one ulp either side, the upper border, repeated points
        centres = space.centres[scenario.matrix]
        picked = centres[rng.integers(len(centres), size=30)]
        sides = rng.choice([-1.0, 1.0], size=(30, 2))
        reach = space.radius + robot
        tangent = picked + sides * [reach, 0.0]
        tangent = np.nextafter(tangent, tangent + rng.choice([-1, 0, 1], size=(30, 1)))
        ends = np.stack([tangent - [0.0, 0.4 * limit], tangent + [0.0, 0.4 * limit]], axis=1)
        corners = picked + sides * np.array(space.cell_size) / 2
        cuts = np.stack([corners - sides * [0.7 * limit, 0.0], corners - sides * [0.0, 0.7 * limit]], axis=1)
        pieces = connected(np.concatenate([ends, cuts]).reshape(-1, 2), 0.9 * limit)
        edge = np.column_stack([np.linspace(lows[0], highs[0], 300), np.full(300, highs[1])])
        for name, points in (
            ("walk", walk),
            ("repeats", np.repeat(walk, 2, axis=0)),
            ("pieces", np.clip(pieces, lows, highs)),
            ("edge", edge),
        ):
            steps = points[1:] - points[:-1]
            assert np.hypot(steps[:, 0], steps[:, 1]).max() < limit, name
            quick = oracle._own_cells_first_collision(points, scenario)
            assert quick is not False, name
            assert quick == reference_first_collision(points, scenario), name
            if name == "walk":  # and the first collision of every suffix
                own = functools.partial(oracle.first_collision, within=True)
                assert every_collision(own, points[:150], scenario) == reference_collisions(points[:150], scenario), (
                    name
                )
            seen.add((name, quick is None))
        long = np.array([space.start, space.goal])
        assert oracle._own_cells_first_collision(np.repeat(long, 2, axis=0), scenario) is False
    assert {("pieces", False), ("edge", True)} <= seen  # collisions and clear paths


def test_the_own_cells_check_is_not_taken_by_a_robot_whose_reach_leaves_its_cell():
    space = Workspace.from_settings(make_settings(budget=1000, robot_radius=0.9))  # b = 0.56
    assert oracle._own_cells_reach(space) == 0.0
    scenario = space.scenario(np.ones(space.grid, dtype=bool), 1)
    points = np.column_stack([np.linspace(0, 100, 400), np.full(400, 50.0)])
    assert oracle._own_cells_first_collision(points, scenario) is False
    assert oracle.first_collision(points, scenario, within=True) == reference_first_collision(points, scenario)


@pytest.mark.parametrize("layout", ["9x9", "20x20", "exact 9x9", "non-square grid", "one row", "one column"])
@pytest.mark.parametrize("robot", [0.0, 0.2])
def test_the_two_by_two_check_of_long_paths_matches_the_reference(layout, robot):
    """Paths whose every segment stays within 2 x 2 cells (a grid planner's) take the quick check."""
    rng = np.random.default_rng(7)
    seen, edges = set(), set()
    for _ in range(6):
        scenario = random_scenario(rng, {**LAYOUTS[layout], "robot_radius": robot})
        space = scenario.workspace
        steps = rng.normal(size=(400, 2)) * 0.1 * np.array(space.cell_size)
        lows, highs = np.array(space.bounds[:2]), np.array(space.bounds[2:])
        walk = np.clip(space.start + np.cumsum(steps, axis=0), lows, highs)
        corner = np.clip(highs - np.cumsum(np.abs(steps), axis=0) * 0.5, lows, highs)  # the last row and column
        obstacles = space.centres[scenario.matrix]
        repeated = np.repeat(walk[::2], 2, axis=0)  # every point twice: zero-length segments
        for points in (walk, walk[::3], repeated, corner):
            if not len(obstacles):
                continue
            quick = oracle._quad_first_collision(points, scenario)
            if quick is False:
                continue
            assert quick == reference_first_collision(points, scenario)
            if quick is not None:
                edges.add(quick[1][0] == space.grid[0] - 1 or quick[1][1] == space.grid[1] - 1)
            if points is walk or points is repeated:  # the first collision of every suffix (the slow part)
                assert every_collision(first_collision, points, scenario) == reference_collisions(points, scenario)
            seen.add(quick is None)
        border = np.column_stack([np.linspace(lows[0], highs[0], 300), np.full(300, lows[1] + space.cell_size[1])])
        if len(obstacles) and robot < space.margin:  # a border line is b from every circle
            assert oracle._quad_first_collision(border, scenario) is None
            seen.add(True)
    assert seen == {True, False}  # collisions and clear paths came through the quick check
    assert True in edges  # and collisions in the last row or column, whose blocks reach past the grid


@pytest.mark.parametrize(
    "path",
    [
        [(0, 50), (100, 50)],
        [[0.0, 50.0], (50, 50.0), [100, 50]],
        ((0.0, 50.0), (100.0, 50.0)),
        [(0.0, 50.0), (100.0, 10**20)],
        [(0.0, 50.0), (100.0, 10**400)],
        [(0.0, 50.0), (100.0, math.inf)],
        [(0.0, 50.0), (100.0, math.nan)],
        [(0.0, 50.0), (True, 50.0)],
        [(0.0, 50.0), (np.float32(100.0), 50.0)],
        [(0.0, 50.0), (100.0, 50.0, 1.0)],
        [(0.0, 50.0), ("100", 50.0)],
        [(0.0, 50.0), None],
        [(0.0, 50.0), (Fraction(100), 50.0)],
        [(0.0, 50.0), (Decimal(100), 50.0)],
        [(0.0, 50.0), (100.0, 50.0j)],
        [(0.0, 50.0), (True, False)],
        [(True, False), (True, False)],
        [(0, 50), (100, 2**70)],
        [(0.0, 50.0), ([100.0], 50.0)],
        [([0.0], [50.0]), ([100.0], [50.0])],
        [(0.0, 50.0), {100.0, 50.0}],
        [(0.0, 50.0), np.array([100.0, 50.0])],
        [(0.0, 50.0), (np.array(100.0), 50.0)],
        [(0.0, 50.0), (100.0, np.int64(50))],
        [(0.0, 50.0), "ab"],
        [(0.0, 50.0), Point(100.0, 50.0)],
    ],
)
@pytest.mark.parametrize("length", ["short", "long"])
def test_plain_paths_read_as_numpy_reads_them(path, length):
    """The quick readings of a list of Python points (in Python floats for a short path, as its two
    axes for a long one) give what numpy's reading of the nested list gives: the
    same verdict, the same array, the same reason to reject it."""
    scenario = Workspace.from_settings(make_settings(budget=1000)).scenario(np.zeros((9, 9), dtype=bool), 1)
    if length == "long":
        bend = [(0.0, 50.0 - k) for k in range(1, 200)]  # down, then back: a long path through the same points
        path = type(path)([path[0], *bend, *path[1:]])
    quick = examine(path, scenario, 1000)
    read, reason = oracle._numpy_points(path)
    if read is not None:
        read, reason = oracle.finite_points(read)
    slow = (
        (Verdict("invalid", detail=reason), None)
        if read is None
        else (oracle._judge_points(read, scenario, 1000), read)
    )
    assert quick[0] == slow[0]
    assert (quick[1] is None) == (slow[1] is None)
    if quick[1] is not None:
        assert quick[1].dtype == slow[1].dtype and (quick[1] == slow[1]).all()


def point_forms(path):
    """``path`` (k, 2) as the plain Python forms a planner returns."""
    rows = path.tolist()
    return {
        "tuples": [tuple(point) for point in rows],
        "lists": rows,
        "ints": [(int(x), int(y)) for x, y in rows],
        "mixed": [(int(x), y) if k % 2 else [x, int(y)] for k, (x, y) in enumerate(rows)],
        "a tuple of tuples": tuple(tuple(point) for point in rows),
    }


def test_a_long_list_of_points_is_read_as_its_two_axes():
    """A long list of tuples or lists of two numbers takes the quick reading (its two axes), whose
    array is numpy's reading of the nested list; points of another type (a named tuple) take
    numpy's own."""
    path = np.array(lower_edge_path(SPACE.scenario(np.zeros((3, 3), dtype=bool), 1), 250))
    expected = np.asarray(path.tolist()).astype(float)
    for name, form in point_forms(path).items():
        read = oracle._flat_points(form)
        assert read is not None, name
        reference = np.asarray(form).astype(float)
        assert read.dtype == np.float64 and read.shape == (250, 2) and (read == reference).all(), name
        assert (as_points(form)[0] == reference).all(), name
    named = [Point(*point) for point in path.tolist()]
    assert oracle._flat_points(named) is None
    assert (as_points(named)[0] == expected).all()


def test_a_short_path_reads_the_same_from_tuples_lists_ints_and_arrays():
    """Short answers are read in Python floats (tuples of two floats as they come): every form of the
    same points gets the verdict of its float array, and the length is the correctly rounded sum
    of the segments' hypot."""
    rng = np.random.default_rng(5)
    kinds = set()
    for round in range(20):
        scenario = random_scenario(rng, LAYOUTS["9x9"])
        ends = [scenario.start], [scenario.goal]
        paths = [np.vstack([ends[0], points[:20], ends[1]]) for _, points in random_paths(rng, scenario)]
        for path in [*paths, *(np.array(lower_edge_path(scenario, count)) for count in (4, 9, 40))]:
            path = np.rint(path)  # whole numbers: ints too
            budget = 250 if round % 2 else 150
            expected = judge(path, scenario, budget)
            for name, form in point_forms(path).items():
                assert oracle._plain_points(form) is not None, name  # the Python route, not numpy's
                assert judge(form, scenario, budget) == expected, name
            steps = path.tolist()
            segments = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(steps, steps[1:])]
            assert expected.length == math.fsum(segments)
            kinds.add(expected.kind)
    assert {"ok", "budget", "collision"} <= kinds


def test_one_segment_through_several_circles_names_the_deepest_beside_the_first():
    """The verdict named the first circle (by 2.25) while the failures list gave the deepest's depth
    (4.7), whose circle no line named (user trial 19)."""
    from pytest_drt import Example, failure_message, falsify

    def rising(scenario):  # down the edge, then one segment up to the goal through (4, 4) and (4, 8)
        return [scenario.start, (0.0, 44.5), scenario.goal]

    example = Example(((4, 4), (4, 8)), 1, "drt_example")
    result = falsify(rising, budget=1000, examples=[example], shrink=False, confirm=0, iterations=1)
    verdict = result.failure.verdict
    assert verdict.kind == "collision" and verdict.cell == (4, 4) and verdict.deepest[1] == (4, 8)
    message = failure_message(result)
    assert "enters the obstacle of cell (4, 4)" in message
    assert (
        f"collisions: segment 1 enters more than one circle; the deepest, of cell (4, 8), by {verdict.deepest[2]:.3g}"
        in message
    )
