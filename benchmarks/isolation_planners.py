"""Planners for benchmarks/isolation.py, in a module of their own so a worker process can import them."""

from pytest_drt import ompl

RRT = ompl.planner("RRT")


def straight(scenario):
    return [scenario.start, scenario.goal]
