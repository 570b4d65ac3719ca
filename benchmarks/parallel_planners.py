"""A CPU-bound planner for benchmarks/parallel.py, in a module of its own so worker processes import it."""

import time


def busy_pair(scenario):
    """About 20 ms of CPU, then the lower edge; no path when (4, 4) and (4, 5) both hold obstacles."""
    until = time.process_time() + 0.02
    while time.process_time() < until:
        pass
    if scenario.matrix[4, 4] and scenario.matrix[4, 5]:
        return None
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    return [(x0, y0), (x0, 0.0), (x1, 0.0), (x1, y1)]
