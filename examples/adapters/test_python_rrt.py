"""Adapting a sampling planner that draws from Python's ``random``: a tiny RRT.

What you adapt: replace ``rrt`` with your planner. It may call ``random.random()`` (or
``np.random``) freely: with ``seed_globals=True`` (the default) pytest-drt seeds both with the trial
seed before every call, so a path depends only on the layout and ``scenario.seed``, and a failure
replays by hand with ``random.seed(seed)`` (the test below does it). A planner with a generator of
its own should seed it from ``scenario.seed``. ``scenario.is_free`` and ``scenario.segment_is_free``
are the exact tests the oracle judges with.

The RRT grows from the start towards random points (the goal one time in ten) in steps of at
most 5 and stops when the goal can be reached in a straight line; a greedy shortcut pass then
joins each point to the furthest later point it sees. Without the shortcut its paths wander
(OMPL's RRT breaks a budget of 200 within a few scenarios, ../test_ompl_rrt.py); with it the
longest path over 72 DRT campaigns of 50 to 200 scenarios was 223, so a budget of 250 leaves room.
"""

import math
import random

import numpy as np
import pytest

from pytest_drt import Workspace

STEP = 5.0
GOAL_BIAS = 0.1
SAMPLES = 3000


def rrt(scenario):
    """Grow a tree from the start until the goal is in sight; None after SAMPLES draws."""
    (xmin, ymin, xmax, ymax), free, goal = scenario.bounds, scenario.segment_is_free, scenario.goal
    nodes, parent = [scenario.start], {}
    for _ in range(SAMPLES):
        if free(*nodes[-1], *goal):
            break
        if random.random() < GOAL_BIAS:
            target = goal
        else:
            target = (xmin + (xmax - xmin) * random.random(), ymin + (ymax - ymin) * random.random())
        near = min(nodes, key=lambda node: math.dist(node, target))
        gap = math.dist(near, target)
        if gap == 0:
            continue
        t = min(1.0, STEP / gap)
        new = (near[0] + t * (target[0] - near[0]), near[1] + t * (target[1] - near[1]))
        if free(*near, *new):
            parent[new] = near
            nodes.append(new)
    else:
        return None
    path = [goal, nodes[-1]]
    while path[-1] in parent:
        path.append(parent[path[-1]])
    return shortcut(path[::-1], free)


def shortcut(path, free):
    """Join each point to the furthest later point it sees in a straight line."""
    short, k = [path[0]], 0
    while k < len(path) - 1:
        k = next(j for j in range(len(path) - 1, k, -1) if free(*path[k], *path[j]))
        short.append(path[k])
    return short


@pytest.mark.drt(budget=250, iterations=50)
def test_python_rrt_meets_its_budget(drt_scenarios):
    result = drt_scenarios.check(rrt)
    # seed_globals seeded `random` with the trial seed: the longest path replays by hand
    worst = max(result.history, key=lambda record: record.length)
    trial = worst.trials[0]
    random.seed(trial.seed)
    again = rrt(Workspace.from_settings(result.settings).scenario(worst.matrix, trial.seed))
    assert np.array_equal(np.array(again), trial.path)
