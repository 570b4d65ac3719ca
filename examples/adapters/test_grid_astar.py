"""Adapting a grid planner: A* over ``scenario.occupancy``.

What you adapt: replace ``astar`` with your planner. It gets a bool grid (``grid.free``, row 0 at
the lowest y), a start cell and a goal cell, and returns a list of (row, col) from the one to the
other, or None. ``grid.path(cells)`` turns that into the points pytest-drt judges: the start, the
centre of each cell, the goal. ``inflate=`` takes your robot's radius.

Every point of a free cell lies further than r from every circle's centre, and a move to one of
the 8 neighbours stays inside the two cells, so the path never collides. At resolution 0.5 on the
default geometry the margins along the grid lines (2b = 1.1 wide) each hold a free row or column
of fine cells: the column at the left edge, the row at y = 44-44.5 and the column at the right
edge always lead from start to goal (length 112.2), so A* never gives up and a budget of 115 is
met by construction. DRT checks the rest.
"""

import heapq
import math

import pytest

RESOLUTION = 0.5
STEPS = [(dr, dc, math.hypot(dr, dc)) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


def astar(free, start, goal):
    """The shortest 8-connected path of free cells from ``start`` to ``goal``, or None."""
    rows, cols = len(free), len(free[0])
    if not (free[start[0]][start[1]] and free[goal[0]][goal[1]]):
        return None

    def estimate(cell):  # octile distance: never more than what is left to go
        dr, dc = abs(cell[0] - goal[0]), abs(cell[1] - goal[1])
        return max(dr, dc) + (math.sqrt(2) - 1) * min(dr, dc)

    cost, parent, done = {start: 0.0}, {start: None}, set()
    queue = [(estimate(start), start)]
    while queue:
        _, cell = heapq.heappop(queue)
        if cell == goal:
            path = []
            while cell is not None:
                path.append(cell)
                cell = parent[cell]
            return path[::-1]
        if cell in done:
            continue
        done.add(cell)
        for dr, dc, step in STEPS:
            row, col = cell[0] + dr, cell[1] + dc
            if 0 <= row < rows and 0 <= col < cols and free[row][col]:
                new = cost[cell] + step
                if new < cost.get((row, col), math.inf):
                    cost[(row, col)], parent[(row, col)] = new, cell
                    heapq.heappush(queue, (new + estimate((row, col)), (row, col)))
    return None


def grid_planner(scenario):
    grid = scenario.occupancy(RESOLUTION)  # inflate=robot_radius for a robot that is not a point
    cells = astar(grid.free.tolist(), grid.start, grid.goal)  # nested lists: fast to index in Python
    return None if cells is None else grid.path(cells)


@pytest.mark.drt(budget=115, iterations=50)
def test_grid_astar_meets_a_tight_budget(drt_scenarios):
    drt_scenarios.check(grid_planner)
