"""Sampling planners: what seeding the global generators costs, and what confirmation and
shrink_seeds say about OMPL's RRT.

    python benchmarks/sampling.py [campaigns]

1. Engine time per scenario of a straight-line planner with ``seed_globals`` on and off, and
   the cost of ``random.seed`` + ``np.random.seed`` alone.
2. A planner drawing only from ``random.random()``: the minimal layouts of three identical
   campaigns, with ``seed_globals`` on and off.
3. OMPL's RRT under a budget of 200: per campaign, the minimal layout's size and its confirmed
   failure rate over 20 fresh seeds, shrinking with the failing seed alone (``shrink_seeds=1``)
   against five seeds of which three must fail (``shrink_seeds=5, min_fail_rate=0.5``).
"""

import random
import statistics
import sys
import time
import timeit

import numpy as np

from pytest_drt import falsify


def straight(scenario):
    return [scenario.start, scenario.goal]


def below(scenario):
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    return [(x0, y0), (x0, 0.0), (x1, 0.0), (x1, y1)]


def wanders(scenario):
    if scenario.matrix[4, 4] and random.random() < 0.4:
        return [(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (100.0, 50.0)]
    return below(scenario)


def engine_cost() -> None:
    print("1. seeding the global generators")
    per_call = (
        min(
            timeit.repeat(
                "random.seed(123456789); np.random.seed(123456789)",
                number=20000,
                repeat=5,
                globals={"random": random, "np": np},
            )
        )
        / 20000
    )
    print(f"   random.seed + np.random.seed: {per_call * 1e6:.1f} us a call")
    for flag in (False, True):
        best = []
        for _ in range(3):
            started = time.perf_counter()
            result = falsify(straight, budget=1e9, iterations=2000, explore=True, seed_globals=flag, grid=(9, 9))
            best.append((time.perf_counter() - started - result.planner_seconds) / len(result.history))
        print(f"   seed_globals={flag!s:<5}: engine {min(best) * 1e6:6.1f} us per scenario (straight line, 9 x 9)")


def determinism() -> None:
    print("2. a planner drawing from random.random(): minimal layouts of three identical campaigns")
    for flag in (True, False):
        layouts = [falsify(wanders, budget=250, seed=4, seed_globals=flag).reproduction.layout for _ in range(3)]
        shown = [f"{layout.cells} seed {layout.seed}" for layout in layouts]
        print(f"   seed_globals={flag!s:<5}: {len(set(shown))} distinct: {shown[0]}")


class Counted:
    def __init__(self, planner):
        self.planner = planner
        self.calls = 0

    def __call__(self, scenario):
        self.calls += 1
        return self.planner(scenario)


def rrt(campaigns: int) -> None:
    try:
        from pytest_drt import ompl
    except ImportError:
        return
    print(f"3. OMPL RRT, budget 200, {campaigns} campaigns, confirm=20: the reported (not waived) layouts")
    print(
        f"   {'shrinking':<36} {'failing':>7} {'waived':>6} {'obstacles':>9} {'rate mean':>9} {'flaky':>5}"
        f" {'calls/campaign':>14}"
    )
    for label, options in (
        ("shrink_seeds=1 (the failing seed)", {}),
        ("shrink_seeds=5 (1 of 5 must fail)", {"shrink_seeds": 5}),
        ("shrink_seeds=5, min_fail_rate=0.5", {"shrink_seeds": 5, "min_fail_rate": 0.5}),
    ):
        planner = Counted(ompl.planner("RRT"))
        results = [falsify(planner, budget=200, seed=seed, **options) for seed in range(campaigns)]
        reported = [result.reproduction for result in results if result.reproduction is not None]
        waived = sum(len(result.waived) for result in results)
        rates = [r.layout_confirmation.rate for r in reported]
        sizes = [r.layout.obstacle_count for r in reported]
        flaky = sum(r.layout_confirmation.flaky for r in reported)
        mean = (lambda values: f"{statistics.mean(values):.2f}") if reported else (lambda values: "-")
        print(
            f"   {label:<36} {len(reported):7d} {waived:6d} {mean(sizes):>9} {mean(rates):>9} {flaky:5d}"
            f" {planner.calls / campaigns:14.0f}"
        )


def main() -> None:
    campaigns = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    engine_cost()
    determinism()
    rrt(campaigns)


if __name__ == "__main__":
    main()
