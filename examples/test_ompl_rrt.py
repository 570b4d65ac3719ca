"""OMPL's RRT against the paper's voyage requirement: DRT falsifies it.

RRT stops at its first solution and does not smooth it, so its paths wander: a budget of 200
(twice the straight line) breaks within a few scenarios of DRT. This test FAILS on purpose; read its
message: the verdict, the length against the budget, the seeds, how to rerun, and the map.
"""

import pytest

from pytest_drt import ompl

RRT = ompl.planner("RRT")


@pytest.mark.drt(budget=200)
def test_rrt_meets_the_voyage_budget(drt_scenarios):
    drt_scenarios.check(RRT)
