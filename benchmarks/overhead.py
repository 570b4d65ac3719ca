"""The engine's own cost: everything but the planner.

    python benchmarks/overhead.py

1. Per scenario, with a straight-line planner (its own time is a few microseconds), shrinking
   and confirmation off, every scenario run, ``seed_globals`` on: 9 x 9, 20 x 20, 100 x 100,
   200 x 200 (the best of three campaigns of 2,000 scenarios; 500 on 200 x 200).
2. Peak memory (tracemalloc) of a 2,000-scenario campaign on 200 x 200.
3. The OMPL adapter against OMPL's own RRT with a Python state checker at OMPL's default
   resolution and no motion validator of ours: CPU time per solve on the same 9 x 9 maps.
4. Issue 16's targets, in CPU time: a 9 x 9 campaign whose planner returns a collision-free path
   of 4 points (down to the lower edge, along it, up to the goal) against the numpy floor of one
   scenario (draw C from X, the path's length, eq. (1)), target at most 3.5 x; and the same path
   split into 250 points, as a list of tuples and as an array, target at most 2 x the 4-point
   scenario. Beside them, ``bare_loop``: the leanest loop that keeps the engine's per-scenario
   guarantees, with no engine around it; and the 4-point campaign with ``seed_globals=False``
   (what seeding Python's and numpy's global generators costs). Each is the best of 5 rounds, the rows measured in turn
   in each round (a busy spell of the host then slows every row alike), with how far a row moved
   between rounds.
5. The engine's share of a real grid planner's campaign (when libtcod is installed,
   ``pip install tcod``): libtcod's A* on ``scenario.occupancy(0.5)``, its cells through
   ``Occupancy.path`` (about 210 points), 300 scenarios, best of 3.
"""

import statistics
import time
import tracemalloc

import numpy as np

from pytest_drt import falsify


def straight(scenario):
    return [scenario.start, scenario.goal]


def per_scenario() -> None:
    print("1. engine time per scenario (straight line, seed_globals on, no shrinking, no confirmation)")
    for grid, count in (((9, 9), 2000), ((20, 20), 2000), ((100, 100), 2000), ((200, 200), 500)):
        best = []
        for _ in range(3):
            started = time.perf_counter()
            result = falsify(straight, budget=1e9, iterations=count, explore=True, shrink=False, confirm=0, grid=grid)
            best.append((time.perf_counter() - started - result.planner_seconds) / len(result.history))
        print(f"   {grid[0]:>3} x {grid[1]:<3}: {min(best) * 1e6:7.1f} us per scenario")


def memory() -> None:
    tracemalloc.start()
    falsify(straight, budget=1e9, iterations=2000, explore=True, shrink=False, confirm=0, grid=(200, 200))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"2. peak memory of a 2,000-scenario campaign on 200 x 200: {peak / 2**20:.0f} MB")


def adapter() -> None:
    try:
        from ompl import base, geometric, util

        from pytest_drt import ompl
    except ImportError:
        return
    from pytest_drt import Workspace, make_settings
    from pytest_drt.strategies import make_strategy

    settings = make_settings(budget=1e9, seed=3)
    workspace = Workspace.from_settings(settings)
    strategy = make_strategy(settings)
    scenarios = [workspace.scenario(strategy.propose()[0], seed) for seed in range(1, 101)]
    ours = ompl.planner("RRT")

    def plain(scenario):  # OMPL's RRT as its tutorials write it: a state checker, OMPL's motion validation
        util.RNG.setSeed(scenario.seed)
        space = base.RealVectorStateSpace(2)
        bounds = base.RealVectorBounds(2)
        bounds.setLow(0.0)
        bounds.setHigh(100.0)
        space.setBounds(bounds)
        setup = geometric.SimpleSetup(space)
        setup.setStateValidityChecker(lambda state: scenario.is_free(state[0], state[1]))
        setup.getSpaceInformation().setStateValidityCheckingResolution(0.005)
        start, goal = space.allocState(), space.allocState()
        start[0], start[1] = scenario.start
        goal[0], goal[1] = scenario.goal
        setup.setStartAndGoalStates(start, goal)
        setup.setPlanner(geometric.RRT(setup.getSpaceInformation()))
        setup.solve(1.0)

    times = {}
    for name, planner in (("pytest-drt's adapter", ours), ("OMPL RRT, resolution 0.005", plain)):
        started = time.process_time()
        for scenario in scenarios:
            planner(scenario)
        times[name] = (time.process_time() - started) / len(scenarios)
    for name, seconds in times.items():
        print(f"3. {name:<28}: {seconds * 1e3:6.2f} ms CPU per solve")
    ratio = statistics.mean([times["pytest-drt's adapter"] / times["OMPL RRT, resolution 0.005"]])
    print(f"   ratio (adapter / plain): {ratio:.2f}")


def edge_path(count: int) -> list[tuple[float, float]]:
    """``count`` points from (0, 50) down to (0, 0), along the lower edge to (100, 0), up to
    (100, 50): collision-free on every layout (circles keep b from the region's border)."""
    corners = np.array([(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 50.0)])
    if count == len(corners):
        return [(float(x), float(y)) for x, y in corners]
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(corners, axis=0).T))])
    spots = np.linspace(0.0, along[-1], count)
    return [
        (float(x), float(y))
        for x, y in zip(np.interp(spots, along, corners[:, 0]), np.interp(spots, along, corners[:, 1]))
    ]


def floor(count: int = 20000) -> float:
    """CPU seconds per scenario of the paper's loop in bare numpy, written lean (ufuncs and
    methods, none of ``np.diff``'s or ``np.clip``'s Python wrappers, which cost more than the
    arithmetic on 81 cells): draw C, the path's length, eq. (1)."""
    rng = np.random.default_rng(0)
    profile = np.full((9, 9), 0.5)
    path = np.array(edge_path(4))
    previous = None
    started = time.process_time()
    for _ in range(count):
        matrix = rng.random(profile.shape) < profile
        steps = path[1:] - path[:-1]
        quality = 1.0 / float(np.hypot(steps[:, 0], steps[:, 1]).sum())
        if previous is not None:
            sign = (previous > quality) - (previous < quality)
            profile = profile + np.where(matrix, sign * 0.1, -sign * 0.05)
            np.minimum(np.maximum(profile, 0.0, out=profile), 1.0, out=profile)
        previous = quality
    return (time.process_time() - started) / count


def bare_loop(count: int = 4000) -> float:
    """CPU seconds per scenario of the leanest loop that keeps the engine's per-scenario guarantees,
    written flat for the 4-point path on 9 x 9, with no engine around it: draw C from X (cells that
    cannot hold an obstacle free), the scenario seed derived by hash (``seeds.scenario_seed``),
    Python's and numpy's global generators seeded (``seed_globals``), the planner called with
    ``sys.stdout`` and ``sys.stderr`` swapped for a buffer and timed, the path judged exactly
    (endpoints, bounds, every segment against the circles of the cells its box covers, its
    ``math.fsum`` length against the budget), a record kept with the path as an array, eq. (1),
    and a deadline check. What a target below it asks is that some of these go."""
    import hashlib
    import io
    import math
    import random
    import sys

    rows = cols = 9
    size = 100.0 / cols
    reach2 = (size / 2 - size / 20) ** 2
    centres = [size * (k + 0.5) for k in range(cols)]
    path = edge_path(4)
    start, goal, budget, tolerance = path[0], path[-1], 1e9, 1e-9
    rng = np.random.default_rng(0)
    profile = np.full((rows, cols), 0.5)
    can_hold = np.ones((rows, cols), dtype=bool)  # the default ends keep clear of every circle
    prefix = hashlib.blake2b(b"str:scenario\x1fint:1\x1f", digest_size=8)
    buffer, history, previous = io.StringIO(), [], None
    deadline = time.perf_counter() + 3600
    started = time.process_time()
    for iteration in range(1, count + 1):
        matrix = (rng.random((rows, cols)) < profile) & can_hold
        matrix.flags.writeable = False
        hasher = prefix.copy()
        hasher.update(b"int:%d" % iteration)
        seed = int.from_bytes(hasher.digest(), "big") % (2**31 - 1) + 1
        random.seed(seed)
        np.random.seed(seed)
        cells = matrix.tobytes()
        streams = sys.stdout, sys.stderr
        sys.stdout = sys.stderr = buffer
        called = time.perf_counter()
        answer = path  # the planner
        seconds = time.perf_counter() - called
        sys.stdout, sys.stderr = streams
        kind = "ok"
        if math.dist(answer[0], start) > tolerance or math.dist(answer[-1], goal) > tolerance:
            kind = "endpoints"
        elif not all(-tolerance <= x <= 100 + tolerance and -tolerance <= y <= 100 + tolerance for x, y in answer):
            kind = "bounds"
        for (x1, y1), (x2, y2) in zip(answer, answer[1:]):
            dx, dy = x2 - x1, y2 - y1
            low_i, high_i = sorted((min(int(y1 / size), rows - 1), min(int(y2 / size), rows - 1)))
            low_j, high_j = sorted((min(int(x1 / size), cols - 1), min(int(x2 / size), cols - 1)))
            for i in range(low_i, high_i + 1):
                for j in range(low_j, high_j + 1):
                    if cells[i * cols + j]:
                        ax, ay = centres[j] - x1, centres[i] - y1
                        t = min(max((ax * dx + ay * dy) / (dx * dx + dy * dy), 0.0), 1.0)
                        gx, gy = ax - t * dx, ay - t * dy
                        if gx * gx + gy * gy < reach2:
                            kind = "collision"
        length = math.fsum(map(math.dist, answer, answer[1:]))
        if kind == "ok" and length > budget:
            kind = "budget"
        quality = 1.0 / length
        history.append((iteration, seed, matrix, np.array(answer), length, quality, kind, seconds))
        if previous is not None:
            sign = (previous > quality) - (previous < quality)
            profile = profile + np.where(matrix, sign * 0.1, -sign * 0.05)
            np.minimum(np.maximum(profile, 0.0, out=profile), 1.0, out=profile)
        previous = quality
        if time.perf_counter() > deadline:
            break
    assert {record[6] for record in history} == {"ok"}
    return (time.process_time() - started) / count


def engine_cpu(path, count: int = 2000, repeat: int = 3, *, seed_globals: bool = True) -> float:
    """CPU seconds per scenario of a campaign, the planner's own time taken out (best of ``repeat``)."""
    best = []
    for _ in range(repeat):
        started = time.process_time()
        result = falsify(
            lambda scenario: path,
            budget=1e9,
            iterations=count,
            explore=True,
            shrink=False,
            confirm=0,
            seed_globals=seed_globals,
        )
        assert {record.kind for record in result.history} == {"ok"}
        best.append((time.process_time() - started - result.planner_seconds) / len(result.history))
    return min(best)


TARGET_ROUNDS = 5


def targets() -> None:
    print("4. issue 16's targets (CPU time per scenario, 9 x 9)")
    paths = {"4": edge_path(4), "list": edge_path(250), "array": np.array(edge_path(250))}
    rounds: dict[str, list[float]] = {"floor": [], "bare": [], "unseeded": [], **{name: [] for name in paths}}
    for _ in range(TARGET_ROUNDS):  # in turn: a slow spell of the host slows every row alike
        rounds["floor"].append(floor(4000))
        rounds["bare"].append(bare_loop(4000))
        rounds["unseeded"].append(engine_cpu(paths["4"], 1000, repeat=1, seed_globals=False))
        for name, path in paths.items():
            rounds[name].append(engine_cpu(path, 1000, repeat=1))
    bare, lean, unseeded, four, long_list, long_array = (
        min(rounds[k]) for k in ("floor", "bare", "unseeded", "4", "list", "array")
    )
    rows = [
        ("numpy floor (draw C, length, eq. (1))", bare, ""),
        ("the bare loop, 4 points (bare_loop)", lean, f"= {lean / bare:.2f} x the floor: the guarantees, no engine"),
        ("4-point path", four, f"= {four / bare:.2f} x the floor (target <= 3.5)"),
        ("4-point path, seed_globals=False", unseeded, f"= {unseeded / bare:.2f} x the floor: what seeding costs"),
        (
            "250-point path, list of tuples",
            long_list,
            f"= {long_list / four:.2f} x 4 points (target <= 2), {long_list / bare:.1f} x the floor",
        ),
        (
            "250-point path, numpy array",
            long_array,
            f"= {long_array / four:.2f} x 4 points (target <= 2), {long_array / bare:.1f} x the floor",
        ),
    ]
    for name, seconds, verdict in rows:
        print(f"   {name + ':':<40}{seconds * 1e6:6.1f} us  {verdict}")
    # a cheaper scenario lowers both rows' base: the two targets hold together only when a 250-point
    # scenario costs at most 2 x 3.5 = 7 floors, whatever the 4-point one costs
    print("   (both targets together: a 250-point scenario at most 7 x the floor)")
    moved = max(max(times) / min(times) for times in rounds.values()) - 1
    print(
        f"   (best of {TARGET_ROUNDS} rounds; a row moved by up to {moved:.0%} between them: past about 10 %, the "
        "host was busy and the ratios say less)"
    )


def tcod_astar(scenario):
    """libtcod's A* as a user adapts it: its 8-connected grid search on the free fine cells."""
    import tcod

    grid = scenario.occupancy(0.5)
    cells = tcod.path.AStar(grid.free.astype(np.int8), diagonal=1.41).get_path(*grid.start, *grid.goal)
    if not cells and grid.start != grid.goal:
        return None
    return grid.path([grid.start, *cells])


def grid_planner_share() -> None:
    try:
        import tcod  # noqa: F401
    except ImportError:
        print("5. the engine's share with libtcod's A*: skipped (pip install tcod)")
        return
    best = None
    for _ in range(3):
        started = time.process_time()
        result = falsify(tcod_astar, budget=1e9, iterations=300, explore=True, shrink=False, confirm=0, seed=1)
        cpu = (time.process_time() - started) / len(result.history)
        planner = result.planner_seconds / len(result.history)
        if best is None or cpu - planner < best[0] - best[1]:
            best = cpu, planner
    cpu, planner = best
    print(
        f"5. libtcod's A* on occupancy(0.5): {cpu * 1e3:.2f} ms CPU per scenario, the planner's call "
        f"{planner * 1e3:.2f} ms, the engine {(cpu - planner) * 1e6:.0f} us ({(cpu - planner) / cpu:.0%})"
    )


def main() -> None:
    per_scenario()
    memory()
    adapter()
    targets()
    grid_planner_share()


if __name__ == "__main__":
    main()
