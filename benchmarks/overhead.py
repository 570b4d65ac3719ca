"""The engine's own cost: everything but the planner.

    python benchmarks/overhead.py

1. Per scenario, with a straight-line planner (its own time is a few microseconds), shrinking
   and confirmation off, every scenario run, ``seed_globals`` on: 9 x 9, 20 x 20, 100 x 100,
   200 x 200 (the best of three campaigns of 2,000 scenarios; 500 on 200 x 200).
2. Peak memory (tracemalloc) of a 2,000-scenario campaign on 200 x 200.
3. The OMPL adapter against OMPL's own RRT with a Python state checker at OMPL's default
   resolution and no motion validator of ours: CPU time per solve on the same 9 x 9 maps.
"""

import statistics
import time
import tracemalloc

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


def main() -> None:
    per_scenario()
    memory()
    adapter()


if __name__ == "__main__":
    main()
