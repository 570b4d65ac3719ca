"""Scenarios per second, and where the time goes (planner vs engine), for a few planners.

    python benchmarks/throughput.py [iterations]

Prints one row per planner. Engine time is everything but the planner: sampling, building the
scenario, the oracle, the profile update. Then what a grid planner's ``scenario.occupancy``
costs on a full 9 x 9 map (81 obstacles) at resolutions 0.5 and 0.1 (the median of 5 runs).
"""

import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))

from test_shapely_planner import corner_graph_planner  # noqa: E402

from pytest_drt import falsify  # noqa: E402


def straight(scenario):
    return [scenario.start, scenario.goal]


def planners():
    yield "straight line (engine only)", straight
    yield "corner graph (shapely)", corner_graph_planner
    try:
        from pytest_drt import ompl
    except ImportError:
        return
    yield "OMPL RRT", ompl.planner("RRT")
    yield "OMPL RRTConnect", ompl.planner("RRTConnect")
    yield "OMPL RRTConnect simplified", ompl.planner("RRTConnect", simplify=True, range=5.0)
    yield "OMPL PRM", ompl.planner("PRM")


def main() -> None:
    iterations = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    print(f"{'planner':<30} {'scenarios/s':>12} {'planner ms':>11} {'engine ms':>10}")
    for name, planner in planners():
        started = time.perf_counter()
        result = falsify(planner, budget=math.inf, iterations=iterations, explore=True)
        wall = time.perf_counter() - started
        count = len(result.history)
        planner_ms = 1000 * result.planner_seconds / count
        engine_ms = 1000 * (wall - result.planner_seconds) / count
        print(f"{name:<30} {count / wall:12.0f} {planner_ms:11.3f} {engine_ms:10.3f}")
    occupancy()


def occupancy() -> None:
    """The occupancy grid of a full 9 x 9 map on the default region (docs/planners.md: 0.3-0.6 ms at
    resolution 0.5, 2-4 ms at 0.1)."""
    import numpy as np

    from pytest_drt import Workspace, make_settings

    workspace = Workspace.from_settings(make_settings(budget=1000))
    scenario = workspace.scenario(np.ones(workspace.grid, dtype=bool), 1)
    for resolution in (0.5, 0.1):
        runs = []
        for _ in range(5):
            begin = time.perf_counter()
            grid = scenario.occupancy(resolution)
            runs.append(time.perf_counter() - begin)
        rows, cols = grid.shape
        milliseconds = statistics.median(runs) * 1e3
        print(f"occupancy({resolution}) of a full 9 x 9 map, {rows} x {cols} cells: {milliseconds:.2f} ms")


if __name__ == "__main__":
    main()
