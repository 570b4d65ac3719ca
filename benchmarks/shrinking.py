"""Planner calls spent shrinking failures to 1-minimal layouts.

    python benchmarks/shrinking.py [campaigns]

Two-cell failures on 9 x 9 and 20 x 20 grids at density 0.5 (cells next to each other, and far
apart), then real failures of OMPL's RRT under a budget of 200.
"""

import statistics
import sys

from pytest_drt import falsify


def below(scenario):
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    return [(x0, y0), (x0, scenario.bounds[1]), (x1, scenario.bounds[1]), (x1, y1)]


def fails_with(cells):
    def planner(scenario):
        return None if all(scenario.matrix[cell] for cell in cells) else below(scenario)

    return planner


def report(label, results):
    calls = [result.minimal.calls for result in results]
    before = [result.minimal.original_obstacles for result in results]
    after = [result.minimal.record.obstacle_count for result in results]
    print(
        f"{label:<44} obstacles {statistics.mean(before):5.1f} -> {statistics.mean(after):4.1f}"
        f"   planner calls mean {statistics.mean(calls):5.1f}, max {max(calls):3d}"
    )


def main() -> None:
    campaigns = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    for grid, far in (((9, 9), ((2, 1), (6, 7))), ((20, 20), ((3, 2), (16, 17)))):
        for name, cells in (("adjacent", ((4, 4), (4, 5))), ("far apart", far)):
            results = [falsify(fails_with(cells), 1000, grid=grid, iterations=1000, seed=s) for s in range(campaigns)]
            report(f"{grid[0]} x {grid[1]}, two cells {name} {cells}", [r for r in results if r.minimal])
    try:
        from pytest_drt import ompl
    except ImportError:
        return
    rrt = ompl.planner("RRT")
    results = [falsify(rrt, 200, seed=seed) for seed in range(campaigns)]
    report("OMPL RRT, budget 200 (9 x 9)", [r for r in results if r.minimal])


if __name__ == "__main__":
    main()
