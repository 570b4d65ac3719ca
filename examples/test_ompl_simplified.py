"""An OMPL planner that meets its budget: RRTConnect with short steps and OMPL's path simplifier.

Simplification shortens a path but keeps it on the same side of every obstacle, so a path that
took a long way round stays long: over 40 campaigns of 200 scenarios the longest seen was about
167 (benchmarks/budget_margins.py). A budget of 190 leaves room; DRT looks for layouts that break it.
"""

import pytest

from pytest_drt import ompl

SMOOTH = ompl.planner("RRTConnect", simplify=True, range=5.0)


@pytest.mark.drt(budget=190)
def test_simplified_rrtconnect_meets_its_budget(drt_scenarios):
    drt_scenarios.check(SMOOTH)
