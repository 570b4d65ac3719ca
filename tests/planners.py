"""The small planners the tests share, in one module.

The tests import it (``from planners import below``), and so do the test files that pytester
writes: the ``shared_planners`` fixture (tests/conftest.py) copies this module and
faulty_planners.py beside them, for in-process runs, subprocess runs and worker processes alike.
"""


def below(scenario):
    """Along the region's lowest edge: never collides; length 200 on the default region."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    ymin = scenario.bounds[1]
    return [(x0, y0), (x0, ymin), (x1, ymin), (x1, y1)]


def straight(scenario):
    """From the start to the goal in one segment: length 100 on the default region, and a
    collision whenever an obstacle lies in row 4 (the row of y = 50 on the default 9 x 9 grid)."""
    return [scenario.start, scenario.goal]


def counted_detour(scenario):
    """Along the lower edge, with a back-and-forth of length 2 for every obstacle: longer with more."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    path = [(x0, y0), (x0, 0.0), (x1, 0.0)]
    for _ in range(int(scenario.matrix.sum())):
        path += [(x1 - 1.0, 0.0), (x1, 0.0)]
    return path + [(x1, y1)]


def pair_planner(scenario):
    """No path exactly when cells (4, 4) and (4, 5) both hold obstacles (unless the environment
    variable FIXED is set: the planner "fixed"), else :func:`below`."""
    import os

    if scenario.matrix[4, 4] and scenario.matrix[4, 5] and not os.environ.get("FIXED"):
        return None
    return below(scenario)
