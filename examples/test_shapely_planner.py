"""A planner you can read: the shortest path over a visibility graph of cell corners.

The nodes are the start, the goal and every corner of the grid; two nodes are joined when shapely
finds the straight line between them clear of every circle. Each circle keeps a margin b inside
its own cell, so the grid lines are always clear: on the default geometry the path
start -> (0, 44.4) -> (100, 44.4) -> goal, of length 111.1, is always in the graph, and the
shortest path can only be shorter. A budget of 115 is met by construction; the DRT campaign checks
the rest (no collision, no garbage).
"""

import heapq
import math

import numpy as np
import pytest
import shapely


def corner_graph_planner(scenario):
    rows, cols = scenario.grid
    xmin, ymin, xmax, ymax = scenario.bounds
    corners = [(x, y) for y in np.linspace(ymin, ymax, rows + 1) for x in np.linspace(xmin, xmax, cols + 1)]
    nodes = np.array([scenario.start, scenario.goal, *corners])

    # every pair of nodes as a segment; a segment is blocked when it comes within r of a centre
    first, second = np.triu_indices(len(nodes), k=1)
    segments = shapely.linestrings(np.stack([nodes[first], nodes[second]], axis=1))
    blocked = np.zeros(len(segments), dtype=bool)
    if scenario.obstacles:
        centres = shapely.STRtree(shapely.points([(c.x, c.y) for c in scenario.obstacles]))
        hits, _ = centres.query(segments, predicate="dwithin", distance=scenario.radius * (1 + 1e-9))
        blocked[hits] = True

    neighbours = [[] for _ in nodes]
    lengths = np.hypot(*(nodes[second] - nodes[first]).T)
    for a, b, length in zip(first[~blocked], second[~blocked], lengths[~blocked]):
        neighbours[a].append((b, length))
        neighbours[b].append((a, length))

    # Dijkstra from node 0 (start) to node 1 (goal)
    best, previous, queue = {0: 0.0}, {}, [(0.0, 0)]
    while queue:
        cost, node = heapq.heappop(queue)
        if node == 1:
            path = [1]
            while path[-1] != 0:
                path.append(previous[path[-1]])
            return [tuple(nodes[k]) for k in reversed(path)]
        if cost > best[node]:
            continue
        for other, length in neighbours[node]:
            if cost + length < best.get(other, math.inf):
                best[other], previous[other] = cost + length, node
                heapq.heappush(queue, (cost + length, other))
    return None


@pytest.mark.drt(budget=115)
def test_corner_graph_meets_a_tight_budget(drt_scenarios):
    result = drt_scenarios.check(corner_graph_planner)
    assert max(record.length for record in result.history) <= 111.2
