"""Time and peak memory of the path oracle on long paths.

    python benchmarks/oracle.py [reference_pairs]

Judges paths of 10**4, 10**5 and 10**6 points on 9 x 9 and 20 x 20 grids at density 0.5: one that
is collision-free (down to the region's lower edge y = ymin, along it, split into many points, and
up to the goal), one that collides late (its last but one segment ends at an obstacle's centre)
and one of long free segments (up and down the column borders). Prints the wall time and the
tracemalloc peak of ``judge``, then the same for the previous oracle (one array of segments x
obstacles x 2, copied here as a reference) where segments x obstacles <= reference_pairs
(5 * 10**7 unless told: about 4 GB).
"""

import re
import sys
import time
import tracemalloc

import numpy as np

from pytest_drt import Workspace, judge, make_settings, oracle

SIZES = (10**4, 10**5, 10**6)
GRIDS = ((9, 9), (20, 20))
DENSITY = 0.5
BUDGET = 1e9  # every path here is within it: the collision check decides


def reference_first_collision(points, scenario):
    """The oracle's collision check before bounded memory: every segment against every obstacle at once."""
    centres = scenario.workspace.centres[scenario.matrix]
    if not len(centres):
        return None
    starts = points[:-1, None, :]
    steps = (points[1:] - points[:-1])[:, None, :]
    length2 = (steps**2).sum(axis=-1)
    offsets = centres[None, :, :] - starts
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(length2 > 0, (offsets * steps).sum(axis=-1) / length2, 0.0)
    t = np.clip(t, 0.0, 1.0)
    gaps = offsets - t[..., None] * steps
    hits = (gaps**2).sum(axis=-1) < scenario.radius**2
    if not hits.any():
        return None
    segment, obstacle = np.argwhere(hits)[0]
    i, j = np.argwhere(scenario.matrix)[obstacle]
    return int(segment), (int(i), int(j))


def scenario_for(grid):
    space = Workspace.from_settings(make_settings(budget=1000, grid=grid))
    matrix = np.random.default_rng(2024).random(grid) < DENSITY
    matrix[0, grid[1] - 1] = True  # the late collision's obstacle
    return space.scenario(matrix, 1)


def free_path(scenario, count):
    """``count`` points: start, down to y = ymin, along the lower edge, up to the goal."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    xmin, ymin, xmax, _ = scenario.bounds
    edge = np.column_stack([np.linspace(xmin, xmax, count - 2), np.full(count - 2, ymin)])
    return np.vstack([[x0, y0], edge, [x1, y1]])


def late_path(scenario, count):
    """Like :func:`free_path`, but the lower edge leads into the centre of cell (0, cols - 1) first."""
    path = free_path(scenario, count - 1)
    centre = scenario.workspace.centre(0, scenario.grid[1] - 1)
    return np.vstack([path[:-1], [centre], path[-1:]])


def zigzag_path(scenario, count):
    """About ``count`` points up and down the column borders, right and back left: long free segments."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    xmin, ymin, xmax, ymax = scenario.bounds
    xs = np.repeat(np.linspace(xmin, xmax, scenario.grid[1] + 1), 2)
    ys = np.resize([ymin, ymax, ymax, ymin], len(xs))
    there = np.column_stack([xs, ys])
    laps = np.tile(np.vstack([there, there[::-1]]), (max(1, (count - 4) // (2 * len(there))), 1))
    return np.vstack([[x0, y0], laps, [(xmax, ymin), (x1, y1)]])


def measure(path, scenario):
    """(verdict, seconds, peak MB) of judging ``path``: best wall time of a few runs, then a traced run."""
    repeats = 3 if len(path) <= 10**5 else 1
    seconds = float("inf")
    for _ in range(repeats):
        started = time.perf_counter()
        verdict = judge(path, scenario, BUDGET)
        seconds = min(seconds, time.perf_counter() - started)
    tracemalloc.start()
    try:
        judge(path, scenario, BUDGET)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return verdict, seconds, peak / 2**20


def reference(path, scenario, limit):
    """``measure`` with the previous collision check, or why it was not run."""
    if (len(path) - 1) * len(scenario.cells) > limit:
        return "skipped"
    current = oracle.first_collision
    oracle.first_collision = reference_first_collision
    try:
        _, seconds, peak = measure(path, scenario)
    except MemoryError:
        return "MemoryError"
    finally:
        oracle.first_collision = current
    return f"{seconds:9.3f} s {peak:9.1f} MB"


def main() -> None:
    limit = int(float(sys.argv[1])) if len(sys.argv) > 1 else 5 * 10**7
    print(f"{'grid':<6} {'path':<7} {'points':>8} {'verdict':<10} {'now':>23}   {'before (reference)':>23}")
    for grid in GRIDS:
        scenario = scenario_for(grid)
        for name, make in (("free", free_path), ("late", late_path), ("zigzag", zigzag_path)):
            for count in SIZES:
                path = make(scenario, count)
                verdict, seconds, peak = measure(path, scenario)
                hit = re.match(r"(segment \d+).*(cell \(\d+, \d+\))", verdict.detail)
                where = " ".join(hit.groups()) if hit else f"length {verdict.length:.4f}"
                before = reference(path, scenario, limit)
                print(
                    f"{f'{grid[0]}x{grid[1]}':<6} {name:<7} {len(path):>8} {verdict.kind:<10}"
                    f" {seconds:9.3f} s {peak:9.1f} MB   {before:>23}   {where}"
                )


if __name__ == "__main__":
    main()
