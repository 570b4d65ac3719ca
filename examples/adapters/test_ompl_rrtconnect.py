"""Adapting an OMPL planner: one line.

What you adapt: the planner's name and its parameters. ``ompl.planner(name, time_limit=1.0,
simplify=False, **params)`` takes any of OMPL's geometric planners (RRT, RRTConnect, PRM, RRTstar,
BITstar, ...); each keyword goes to OMPL's setter (``range=5.0`` calls ``setRange(5.0)``). The
adapter seeds OMPL from ``scenario.seed``, checks states with ``scenario.is_free`` and motions
exactly with ``scenario.segment_is_free``, and returns None without an exact solution. Needs
``pip install "pytest-drt[ompl]"``.

RRTConnect with short steps and OMPL's simplifier: over 40 campaigns of 200 scenarios its longest
path was about 167 (benchmarks/budget_margins.py), so a budget of 190 leaves room.
"""

import pytest

from pytest_drt import ompl

planner = ompl.planner("RRTConnect", simplify=True, range=5.0)


@pytest.mark.drt(budget=190, iterations=50)
def test_ompl_rrtconnect_meets_its_budget(drt_scenarios):
    drt_scenarios.check(planner)
