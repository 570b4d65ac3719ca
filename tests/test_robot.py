"""Judging against what is possible: a disc robot (robot_radius), budgets relative to the layout's
shortest path (ratio, the verdict suboptimal), completeness (unsolvable: None where no path exists),
quality="ratio", and one touching tolerance."""

import math

import numpy as np
import pytest
from planners import below, straight

from pytest_drt import SettingsError, Workspace, falsify, make_settings
from pytest_drt.message import failure_message
from pytest_drt.oracle import judge
from pytest_drt.outcome import campaign_data
from pytest_drt.report.data import document, report_entry
from pytest_drt.report.html import render

SETTINGS = make_settings(budget=1000)
SPACE = Workspace.from_settings(SETTINGS)
R = SPACE.radius  # 5.0 on the defaults
B = 100 / 9


def scenario(cells, robot_radius=0.0, clearance=None, **settings):
    chosen = make_settings(
        budget=1000, robot_radius=robot_radius, **({} if clearance is None else {"clearance": clearance}), **settings
    )
    space = Workspace.from_settings(chosen)
    return space.scenario(space.matrix(cells), 1)


def test_robot_radius_is_a_setting_and_clearance_defaults_to_it():
    settings = make_settings(budget=130, robot_radius=1.0)
    assert (settings.robot_radius, settings.clearance) == (1.0, 1.0)
    assert make_settings(budget=130, robot_radius=1.0, clearance=0.5).clearance == 0.5
    assert Workspace.from_settings(settings).robot_radius == 1.0
    assert scenario([], robot_radius=1.0).robot_radius == 1.0
    with pytest.raises(SettingsError, match="robot_radius=-1 is not allowed: robot_radius must be a number >= 0"):
        make_settings(budget=130, robot_radius=-1)


def test_a_disc_robot_collides_where_a_point_passes():
    y = 50.0 + R + 0.5  # 0.5 above the circle of (4, 4): fine for a point, too close for radius 1
    path = [(0.0, 50.0), (0.0, y), (100.0, y), (100.0, 50.0)]
    point = judge(path, scenario([(4, 4)]), 1000)
    disc = judge(path, scenario([(4, 4)], robot_radius=1.0, clearance=0.0), 1000)
    assert point.kind == "ok"
    assert disc.kind == "collision" and disc.cell == (4, 4) and disc.depth == pytest.approx(0.5)
    assert disc.detail.endswith("(centre (50, 50), radius 5 + robot radius 1) by 0.5")


def test_a_disc_robot_is_checked_against_circles_beyond_its_cells():
    """With robot_radius > b the inflated circles reach into the next cells: a segment whose box
    overlaps only cell (3, 4) still hits the circle of (4, 4)."""
    below_circle = 50.0 - R - 0.8  # 0.8 under the circle of (4, 4), inside cell (3, 4)'s rows
    assert below_circle < 4 * B
    short = [(0.0, 50.0), (0.0, below_circle), (45.0, below_circle), (55.0, below_circle), (100.0, below_circle)]
    short.append((100.0, 50.0))
    long = np.vstack([short[:2], np.column_stack([np.linspace(0, 100, 200), np.full(200, below_circle)]), short[-1:]])
    for path in (short, long):  # the scalar and the vectorised check
        verdict = judge(path, scenario([(4, 4)], robot_radius=1.0, clearance=0.0), 1000)
        assert verdict.kind == "collision" and verdict.cell == (4, 4), len(path)


def test_touching_is_allowed_within_the_tolerance_and_entering_is_not():
    top = 50.0 + R
    for dip, kind in ((0.5e-9 * R, "ok"), (2e-9 * R, "collision")):
        path = [(0.0, 50.0), (0.0, top - dip), (100.0, top - dip), (100.0, 50.0)]
        assert judge(path, scenario([(4, 4)]), 1000).kind == kind


def test_every_edge_of_the_geometry_is_free():
    """A planner that runs along scenario.geometry's polygons never enters a circle (the issue's
    extremitypathfinder case: a 64-gon edge touching its circle read as a collision)."""
    full = scenario([(i, j) for i in range(9) for j in range(9) if SPACE.can_hold[i, j]])
    edges = 0
    for polygon in full.geometry.geoms:
        ring = list(polygon.exterior.coords)
        for (x1, y1), (x2, y2) in zip(ring, ring[1:]):
            inside = SPACE.bounds[0] <= min(x1, x2) and max(x1, x2) <= SPACE.bounds[2]
            inside = inside and SPACE.bounds[1] <= min(y1, y2) and max(y1, y2) <= SPACE.bounds[3]
            if inside:
                assert full.segment_is_free(x1, y1, x2, y2), ((x1, y1), (x2, y2))
                edges += 1
    assert edges > 4000
    one = scenario([(4, 4)])
    ring = list(one.geometry.geoms[0].exterior.coords)
    path = [(0.0, 50.0)] + sorted((p for p in ring if p[1] <= 50.0), key=lambda p: p[0]) + [(100.0, 50.0)]
    assert judge(path, one, 1000).kind == "ok"  # along the lower half of the polygon


def test_ratio_fails_a_path_longer_than_k_times_the_optimum():
    one = scenario([(4, 4)])
    best = one.shortest_path()
    assert best is not None and 100 < best.length < 101
    verdict = judge(below(one), one, math.inf, ratio=1.3)  # 200 > 1.3 x optimum
    bound = 1.3 * best.length
    assert verdict.kind == "suboptimal" and verdict.optimum == best.length
    assert verdict.detail == f"path length 200.0000 > 1.3 x optimum {best.length:.4f} = {bound:.4f}"
    assert judge(below(one), one, math.inf, ratio=2.5).kind == "ok"
    assert judge(best.points, one, math.inf, ratio=1.001).kind == "ok"  # its chords are a hair longer
    assert judge(below(one), one, 150, ratio=2.5).kind == "budget"  # budget first, then ratio


def test_ratio_without_budget_and_fail_on_suboptimal():
    settings = make_settings(ratio=1.5)
    assert settings.budget == math.inf and settings.ratio == 1.5 and "suboptimal" in settings.fail_on
    with pytest.raises(SettingsError, match="ratio=0.5 is not allowed: ratio must be a number >= 1 or None"):
        make_settings(ratio=0.5)
    with pytest.raises(SettingsError, match="or give ratio=k instead"):
        make_settings(iterations=3)
    result = falsify(below, ratio=1.5, iterations=5, confirm=0)  # 200 over an optimum of 100 to 105
    assert not result.passed and result.failure.kind == "suboptimal"
    assert result.failure.verdict.optimum is not None


def test_none_where_no_path_exists_is_unsolvable_and_not_a_failure():
    """A robot of radius 3 on a crowded map: the corridors (2b = 1.1 wide) are closed."""
    walled = scenario([(i, j) for i in range(9) for j in range(1, 8)], robot_radius=3.0)
    assert walled.shortest_path() is None
    verdict = judge(None, walled, 1000)
    assert verdict.kind == "unsolvable" and not verdict.failed
    assert verdict.detail == "no path exists for a robot of radius 3: the planner rightly found none"
    open_map = scenario([(4, 4)], robot_radius=3.0)
    missing = judge(None, open_map, 1000)
    assert missing.kind == "no_path" and missing.failed
    assert (
        missing.detail == f"the planner found no path, but one of length {open_map.shortest_path().length:.4f} exists"
    )


def test_a_campaign_counts_unsolvable_layouts_without_failing():
    def gives_up(scenario):
        return None

    result = falsify(gives_up, budget=1000, robot_radius=3.0, iterations=30, initial=0.9, seed=2, confirm=0)
    kinds = {record.kind for record in result.history}
    assert "unsolvable" in kinds  # crowded layouts: nothing to find
    assert ("no_path" in kinds) == (not result.passed)
    assert all(record.quality is None for record in result.history if record.kind == "unsolvable")


def test_quality_ratio_is_optimum_over_length():
    settings = {"budget": 1000, "iterations": 10, "explore": True, "seed": 4, "confirm": 0}
    by_ratio = falsify(below, quality="ratio", **settings)
    by_length = falsify(below, **settings)
    for record in by_ratio.history:
        optimum = record.verdict.optimum
        assert optimum is not None and record.quality == pytest.approx(optimum / record.length)
    assert all(record.quality == pytest.approx(1 / 200) for record in by_length.history)
    with pytest.raises(SettingsError, match="quality must be 'length' or 'ratio'"):
        make_settings(budget=1, quality="speed")


@pytest.mark.parametrize("search", [{"explore": True}, {"strategy": "random", "batch": 10}])
def test_with_quality_ratio_the_failure_shown_is_the_worst_ratio_not_the_first(search):
    # below's length is 200 on every layout: each fails ratio=1.05, the worst where the optimum is shortest
    result = falsify(
        below, budget=math.inf, ratio=1.05, quality="ratio", iterations=10, seed=3, shrink=False, confirm=0, **search
    )
    ratios = {record.iteration: record.length / record.verdict.optimum for record in result.history}
    assert len(set(ratios.values())) > 1 and max(ratios, key=ratios.get) != 1  # the earliest is not the worst
    assert result.failure is result.worst
    assert result.failure.iteration == max(ratios, key=ratios.get)
    if search.get("explore"):  # the message lists every failure with its ratio
        first = result.history[0]
        line = f"  iteration 1: suboptimal, length {first.length:.4f} ({ratios[1]:.3f} x optimum), "
        assert line in failure_message(result)


def test_of_collisions_alike_the_deepest_is_the_worst_and_is_shown():
    def grazing(scenario):  # along y = 50: through the centres of row 4, or grazing circles set lower
        (x0, y0), (x1, y1) = scenario.start, scenario.goal
        low = y0 - 4.0 * (1 - scenario.seed % 2)
        return [(x0, y0), (x0, low), (x1, low), (x1, y1)]

    result = falsify(grazing, budget=1000, iterations=12, explore=True, shrink=False, confirm=0, seed=5)
    collisions = [record for record in result.history if record.kind == "collision"]
    depths = {record.iteration: record.deepest_depth for record in collisions}
    assert len(set(depths.values())) > 1 and max(depths, key=depths.get) != min(depths)  # the earliest is not it
    assert result.worst is result.failure and result.failure.iteration == max(depths, key=depths.get)
    assert f"  iteration 1: collision by {depths[1]:.3g}, length " in failure_message(result)  # the list says how deep
    page = render(document([report_entry("t.py::t", "failed", 1.0, [campaign_data(result)])], 0, False))
    assert f"<td>collision by {depths[1]:.3g}</td>" in page  # and the report's table of every failure


def test_the_examples_planners_are_never_shorter_than_the_optimum():
    rng = np.random.default_rng(5)
    for _ in range(200):
        cells = [tuple(cell) for cell in np.argwhere((rng.random((9, 9)) < 0.5) & SPACE.can_hold)]
        layout = scenario(cells)
        best = layout.shortest_path()
        for planner in (below, straight):
            verdict = judge(planner(layout), layout, math.inf)
            if verdict.kind == "ok":
                assert verdict.length >= best.length - 1e-9
        assert judge(best.points, layout, math.inf).kind == "ok"


def example(path, name):
    """A function of an example module, loaded under a name of its own."""
    import importlib.util
    from pathlib import Path

    file = Path(__file__).resolve().parent.parent / "examples" / path
    spec = importlib.util.spec_from_file_location(f"example_{file.stem}", file)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, name)


def test_the_examples_planners_never_beat_the_optimum():
    """The shapely corner-graph planner and the grid A* adapter, on 100 layouts each: every path
    they find that the oracle passes is at least as long as the exact optimum."""
    planners = [
        example("test_shapely_planner.py", "corner_graph_planner"),
        example("adapters/test_grid_astar.py", "grid_planner"),
    ]
    rng = np.random.default_rng(11)
    for _ in range(100):
        cells = [tuple(cell) for cell in np.argwhere((rng.random((9, 9)) < 0.5) & SPACE.can_hold)]
        layout = scenario(cells)
        best = layout.shortest_path().length
        for planner in planners:
            verdict = judge(planner(layout), layout, math.inf)
            if verdict.kind == "ok":
                assert verdict.length >= best - 1e-9, (planner, cells)


def test_unsolvable_layouts_are_counted_in_the_data_the_summary_and_the_page():
    from pytest_drt.outcome import campaign_data
    from pytest_drt.report.data import document, report_entry
    from pytest_drt.report.html import render
    from pytest_drt.report.summary import summary_lines

    result = falsify(lambda s: None, budget=1000, robot_radius=3.0, iterations=12, initial=0.95, seed=3, confirm=0)
    count = sum(record.kind == "unsolvable" for record in result.history)
    assert count > 0
    data = campaign_data(result)
    assert data["unsolvable"] == count
    page_data = document([report_entry("t.py::t", "passed" if result.passed else "failed", 1.0, [data])], 0, False)
    assert f"{count} unsolvable" in "\n".join(summary_lines(page_data, 200))
    assert f"{count} layouts, for a robot of radius 3" in render(page_data)


def test_the_optimums_own_points_meet_ratio_1_where_arcs_make_most_of_the_path():
    """Big circles (a 2 x 2 grid: radius 22.5) and a disc robot: the drawn arcs' polygons add up
    to 2.54e-5 of the path, which RATIO_TOLERANCE covers (it did not at 1e-5)."""
    from pytest_drt.optimal import ARC_STEP
    from pytest_drt.oracle import RATIO_TOLERANCE

    assert RATIO_TOLERANCE > math.tan(ARC_STEP / 2) / (ARC_STEP / 2) - 1 + 1e-8  # the polygons' excess, and margin
    rng = np.random.default_rng(4)
    worst = 0.0
    for _ in range(60):
        grid = (int(rng.integers(2, 5)), int(rng.integers(2, 5)))
        start, goal = (0.0, float(rng.uniform(0, 100))), (100.0, float(rng.uniform(0, 100)))
        space = Workspace.from_settings(
            make_settings(budget=1e9, grid=grid, robot_radius=float(rng.uniform(0, 2)), start=start, goal=goal)
        )
        scenario = space.scenario(rng.random(grid) < 0.5, 1)
        best = scenario.shortest_path()
        if best is None:
            continue
        assert judge(best.points, scenario, math.inf, ratio=1.0).kind == "ok", (grid, start, goal, scenario.cells)
        drawn = sum(math.dist(a, b) for a, b in zip(best.points, best.points[1:]))
        worst = max(worst, drawn / best.length - 1)
    assert 1e-5 < worst < RATIO_TOLERANCE  # such layouts were among them


def test_the_optimums_own_points_meet_ratio_1_and_a_ratio_message_names_the_bound():
    from pytest_drt import failure_message

    result = falsify(lambda s: s.shortest_path().points, ratio=1.0, iterations=20, confirm=0, seed=3)
    assert result.passed and all(record.kind == "ok" for record in result.history)
    failed = falsify(below, ratio=1.2, iterations=3, confirm=0)
    message = failure_message(failed)
    assert "budget inf" not in message
    best = failed.failure.verdict.optimum
    line = f"path length 200.0000 > 1.2 x optimum {best:.4f} = {1.2 * best:.4f} ({200 / best:.3f} x optimum)"
    assert f"\n{line}\n" in message  # the length line says it; no second "why" line repeats it
    assert "minimal verdict: suboptimal, path length 200.0000 > 1.2 x optimum" in message


def test_the_report_shows_a_failures_optimum_and_ratio():
    result = falsify(below, ratio=1.2, iterations=2, confirm=0, shrink=False)
    data = campaign_data(result)
    failure = data["failure"]
    assert failure["optimum"] == result.failure.verdict.optimum and failure["ratio"] == 200 / failure["optimum"]
    assert failure["optimum_path"][0] == [0.0, 50.0] and failure["optimum_path"][-1] == [100.0, 50.0]
    page = render(document([report_entry("t.py::t", "failed", 1.0, [data])], 0, False))
    assert f"{failure['optimum']:.4f} for a robot of radius 0; this path is {failure['ratio']:.3f} x it" in page
