"""The paper's experiment: DRT against pure random testing on OMPL's RRT.

Uses the engine directly (``falsify``), as a benchmark or a notebook would. Both strategies run
the same number of scenarios from the same seeds; the planner seeds differ only through the maps.
"""

import math
import statistics

from pytest_drt import falsify, ompl
from pytest_drt.stats import vargha_delaney_a12

RRT = ompl.planner("RRT")
SEEDS = range(10)


def campaigns(strategy, **settings):
    return [falsify(RRT, strategy=strategy, seed=seed, **settings) for seed in SEEDS]


def test_drt_drives_rrt_to_longer_paths_than_random_testing():
    """The paper's Fig. 2(b): under DRT the paths grow longer as the campaign goes on."""
    runs = {name: campaigns(name, budget=math.inf, iterations=150, explore=True) for name in ("drt", "random")}
    means = {name: [statistics.mean(r.length for r in run.history) for run in found] for name, found in runs.items()}
    worsts = {name: [max(r.length for r in run.history) for run in found] for name, found in runs.items()}
    print()
    for name in runs:
        print(f"{name:>6}: mean length {statistics.mean(means[name]):6.1f}, worst {statistics.mean(worsts[name]):6.1f}")
    print(
        f"A12 (DRT over random) of mean lengths {vargha_delaney_a12(means['drt'], means['random']):.2f},"
        f" of worst lengths {vargha_delaney_a12(worsts['drt'], worsts['random']):.2f}"
    )
    assert vargha_delaney_a12(means["drt"], means["random"]) >= 0.8


def test_drt_breaks_a_loose_budget_sooner_than_random_testing():
    """Test efficiency: scenarios needed to find a path longer than 220 (2.2 x the straight line)."""
    needed = {
        name: [
            len(run.history) if not run.passed else math.inf
            for run in campaigns(name, budget=220, iterations=300, shrink=False)
        ]
        for name in ("drt", "random")
    }
    print()
    for name, counts in needed.items():
        print(f"{name:>6}: scenarios to the first failure {counts}, median {statistics.median(counts)}")
    assert statistics.median(needed["drt"]) < statistics.median(needed["random"])
