"""Budgets relative to the best path: ``ratio=k`` fails a path longer than k x the layout's exact
shortest path (the verdict ``suboptimal``), so near-optimal planners can be held to their promise.

A fixed budget has to sit above the optimum of the hardest layout (at most 111.1 on the defaults),
so on an easy one (optimum 100, the straight line) a path 10 % too long still fits under a budget of
115: a grid A* or an RRT* that got worse goes unseen. A ratio holds the planner to each layout's own
optimum. With ``quality="ratio"`` the search hunts the layouts where the planner is furthest from
the optimum, rather than those where every path is long. The numbers below come from ``python
benchmarks/ratios.py --drt 10`` (random layouts of the 9 x 9 defaults at density 0.5, and DRT
campaigns shaped like these tests, none of them from the seeds these tests use).
"""

import importlib.util
from pathlib import Path

import pytest

from pytest_drt import ompl


def _adapter(name):  # in your project: from my_package.planning import grid_planner
    path = Path(__file__).resolve().parent / "adapters" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"example_adapter_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


grid_planner = _adapter("test_grid_astar").grid_planner  # 8-connected A* on occupancy(0.5)


# A* is optimal on its grid, not in the plane, and three things keep it above the exact optimum:
# - 8-connected moves: a straight stretch at angle t to the grid costs cos t + (sqrt 2 - 1) sin t
#   times its length, up to 1.0824 at 22.5 degrees;
# - the grid is conservative (a cell touching a circle is blocked), so paths round each circle
#   up to a cell's diagonal (0.7) further out than the tangent path;
# - the path runs from the start to the centre of its cell and through cell centres to the goal.
# Measured: length / optimum 1.026-1.042 (median 1.032) on 200 random layouts, and never above
# 1.0424 over 500 scenarios of 10 DRT campaigns, 800 of 4 CEM campaigns hunting for it, or random
# layouts of density 0.1 to 0.9: A* is deterministic, so this is a property of the layouts. 1.06
# leaves that room, and the same A* without its diagonal moves (a 4-connected regression:
# 1.060-1.107, median 1.081) breaks it on 78 % of random layouts: DRT finds one within two
# scenarios.
@pytest.mark.drt(ratio=1.06, quality="ratio", iterations=50)
def test_grid_astar_stays_within_6_percent_of_the_optimum(drt_scenarios):
    drt_scenarios.check(grid_planner)


# RRT* rewires its tree towards the optimum for as long as it runs (time_limit, wall-clock: an
# anytime planner always uses all of it). At 0.1 s a solve its paths were 1.0006-1.19 x the
# optimum (median 1.02, p99 1.07-1.14) over 300 scenarios of 10 DRT campaigns hunting for the worst
# ratio, in each of three runs of the benchmark; with less time they are longer (0.05 s, what
# 0.1 s gives on half a busy core: max 1.16-1.19 on 100 random layouts; 0.025 s: 1.20-1.29), with
# more, shorter (0.25 s: max 1.03-1.05). 1.4 holds on a loaded machine, while RRT, which keeps its
# first solution (median 1.51, p95 2.0), breaks it on two layouts in three: an RRT* that lost its
# rewiring fails this test within a scenario or two.
#
# Within 0.1 s RRT* does not always reach the goal through the 1.1-wide corridors of a crowded
# layout (no path on 3-6 of 100 random layouts, on 6-12 % of DRT's scenarios), so fail_on leaves
# out no_path: those are recorded as accepted (the summary and the report show them) and the test
# judges the paths RRT* returns. A longer time limit does not make no_path safe to keep: at 0.25 s
# DRT, chasing it, still met 1 in 150 scenarios in one run of the benchmark, 3 in 200 in another.
RRT_STAR = ompl.planner("RRTstar", time_limit=0.1)


@pytest.mark.drt(
    ratio=1.4,
    quality="ratio",
    iterations=30,
    fail_on=("timeout", "error", "invalid", "endpoints", "bounds", "collision", "suboptimal"),
)
def test_rrtstar_stays_within_40_percent_of_the_optimum(drt_scenarios):
    drt_scenarios.check(RRT_STAR)
