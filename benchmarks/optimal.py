"""CPU time of the exact shortest path (pytest_drt.optimal) per layout, against a numpy floor.

    python benchmarks/optimal.py [layouts]

1. The floor: one DRT iteration's numpy work (draw a bool matrix from a uniform profile, compute a
   4-point path's length, move the profile by eq. (1)), per iteration.
2. 9 x 9 and 20 x 20 at density 0.5, robot radius 0 and 1: CPU time (``time.process_time``) per
   layout over ``layouts`` layouts (200 unless told; 20 x 20 runs a fifth of them), the cache
   bypassed, and its ratio to the floor. On 20 x 20 the default ends (0, 50) and (100, 50) lie on a
   cell border, so a point robot's straight line is always free: the table also runs ends at
   y = 47.5, through the row of cell centres.
3. Where it stops scaling: radius 0 on grids from 5 x 5 to 40 x 40, ends through the cell
   centres, the time per layout and per pair of circles, and the first grid over 5,000 x the floor.
"""

import statistics
import sys
import time

import numpy as np

from pytest_drt import Workspace
from pytest_drt.optimal import _Solver

DENSITY = 0.5
REGION = (0.0, 0.0, 100.0, 100.0)
BUDGET_RATIO = 5000


def floor_per_iteration(grid=(9, 9), iterations=20000):
    """CPU seconds of one DRT iteration's numpy work."""
    rng = np.random.default_rng(0)
    profile = np.full(grid, 0.5)
    points = np.array([[0.0, 50.0], [0.0, 0.0], [100.0, 0.0], [100.0, 50.0]])
    previous = 0.0
    began = time.process_time()
    for _ in range(iterations):
        matrix = rng.random(grid) < profile
        quality = 1.0 / float(np.hypot(*np.diff(points, axis=0).T).sum())
        sign = np.sign(previous - quality)
        profile[matrix] += sign * 0.1
        profile[~matrix] -= sign * 0.05
        np.clip(profile, 0.0, 1.0, out=profile)
        previous = quality
    return (time.process_time() - began) / iterations


def layouts(space, count, seed=2024):
    rng = np.random.default_rng(seed)
    return [space.scenario(rng.random(space.grid) < DENSITY, 1) for _ in range(count)]


def per_layout(scenarios, robot_radius, repeats=3):
    """CPU seconds per layout (the best of ``repeats`` passes; no cache), and how many have a path."""
    best, found = float("inf"), 0
    for _ in range(repeats):
        began = time.process_time()
        answers = [_Solver(s.workspace, s.cells, robot_radius).solve() for s in scenarios]
        best = min(best, time.process_time() - began)
        found = sum(answer is not None for answer in answers)
    return best / len(scenarios), found


def main(count):
    floor = floor_per_iteration()
    print(f"numpy floor: {floor * 1e6:.1f} us per iteration (9 x 9 profile)\n")
    print("| grid | ends y | robot radius | circles (mean) | with a path | ms per layout | x floor |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for grid, ends, share in (((9, 9), 50.0, 1), ((20, 20), 50.0, 5), ((20, 20), 47.5, 5)):
        space = Workspace(REGION, grid, (0.0, ends), (100.0, ends))
        scenarios = layouts(space, max(5, count // share))
        circles = statistics.mean(len(s.cells) for s in scenarios)
        for robot_radius in (0.0, 1.0):
            seconds, found = per_layout(scenarios, robot_radius)
            print(
                f"| {grid[0]} x {grid[1]} | {ends:g} | {robot_radius:g} | {circles:.0f} | {found}/{len(scenarios)} |"
                f" {seconds * 1e3:.2f} | {seconds / floor:,.0f} |"
            )
    print("\nscaling, robot radius 0, ends through the cell centres:")
    print("| grid | circles | ms per layout | us per pair of circles | x floor |")
    print("|---|---:|---:|---:|---:|")
    over = None
    for side in (5, 9, 14, 20, 30, 40):
        y = 100.0 / side * (side // 2 + 0.5)
        space = Workspace(REGION, (side, side), (0.0, y), (100.0, y))
        scenarios = layouts(space, max(3, count // (side * side // 25)))
        circles = statistics.mean(len(s.cells) for s in scenarios)
        seconds, _ = per_layout(scenarios, 0.0, repeats=1 if side >= 30 else 3)
        pairs = circles * (circles - 1) / 2
        print(
            f"| {side} x {side} | {circles:.0f} | {seconds * 1e3:.2f} | {seconds / pairs * 1e6:.2f} |"
            f" {seconds / floor:,.0f} |"
        )
        if over is None and seconds / floor > BUDGET_RATIO:
            over = side
    if over is None:
        print(f"\nevery grid up to 40 x 40 stays within {BUDGET_RATIO:,} x the floor")
    else:
        print(
            f"\nthe first grid over {BUDGET_RATIO:,} x the floor: {over} x {over}. The candidate bitangents grow"
            " as the square of the circles (4 per pair): beyond that the time per layout grows as n^2 and"
            " the graph's memory with it."
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
