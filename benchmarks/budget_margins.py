"""Longest path a planner gives over many DRT campaigns: how much room a budget leaves.

    python benchmarks/budget_margins.py [campaigns] [iterations]

Backs the budget chosen in examples/test_ompl_simplified.py.
"""

import math
import sys

from pytest_drt import falsify, ompl


def main() -> None:
    campaigns = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    iterations = int(sys.argv[2]) if len(sys.argv) > 2 else 200
    planner = ompl.planner("RRTConnect", simplify=True, range=5.0)
    worst = []
    for seed in range(campaigns):
        result = falsify(planner, budget=math.inf, iterations=iterations, explore=True, seed=seed)
        worst.append(max(record.length for record in result.history))
    worst.sort()
    print(f"{planner!r}: {campaigns} campaigns x {iterations} scenarios")
    print(f"longest path per campaign: median {worst[len(worst) // 2]:.1f}, max {worst[-1]:.1f}")


if __name__ == "__main__":
    main()
