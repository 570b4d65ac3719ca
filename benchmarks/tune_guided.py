"""The sweep that chose ``guided``'s parameters, on seeds disjoint from ``paper.py``'s (5000-5099):
OMPL RRT and RRTConnect, 100 campaigns x 200 calls per strategy, median planner calls until a
campaign first passes random testing's pooled 99th-percentile length, its ratio to random's, and
the worst-length A12 over random. Then, because ``paper.py`` judges on sets of 30 seeds: over
1,000 random 30-seed subsets (random's 99th percentile taken from the subset, as ``paper.py``
does), the share that meets issue 16's targets (ratio at most 0.5, A12 at least 0.8).

    python benchmarks/tune_guided.py [OCCUPY:CLEAR:RERUN ...]

A configuration is ``GuidedSearch.OCCUPY`` (a mutation occupies 1 to this many cells of the path),
``GuidedSearch.CLEAR`` (it clears 0 to this many far obstacles) and the ``rerun`` setting; the
default sweep is the issue's 2:1 and its neighbours. About 3 minutes (RRT) and 1 minute
(RRTConnect) per configuration, and as long again once for random testing.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from paper import PLANNERS, first_exceeding, run_campaigns, worst

from pytest_drt.stats import vargha_delaney_a12
from pytest_drt.strategies import GuidedSearch

SEEDS = tuple(range(5000, 5100))
SCENARIOS = 200
SUBSETS, SUBSET = 1000, 30
SWEEP = ("2:1:0.2", "3:2:0.2", "4:2:0.2", "5:2:0.2", "4:1:0.2", "4:3:0.2", "4:2:0.1", "4:2:0.35")
"""The issue's mutation (1-2 cells occupied, 0-1 cleared) and its neighbours."""


def subset_shares(base: np.ndarray, lengths: np.ndarray) -> tuple[float, float]:
    """Over random 30-campaign subsets: the share with calls ratio <= 0.5 and with A12 >= 0.8."""
    rng = np.random.default_rng(0)
    ratios, a12s = [], []
    for _ in range(SUBSETS):
        pick = rng.choice(len(base), SUBSET, replace=False)
        ours, theirs = lengths[pick], base[pick]
        p99 = np.percentile(theirs[np.isfinite(theirs)], 99)
        ratios.append(np.median(first_exceeding(ours, p99)) / np.median(first_exceeding(theirs, p99)))
        a12s.append(vargha_delaney_a12(worst(ours).tolist(), worst(theirs).tolist()))
    return float(np.mean(np.array(ratios) <= 0.5)), float(np.mean(np.array(a12s) >= 0.8))


def configuration(spec: str) -> tuple[int, int, float]:
    """``OCCUPY:CLEAR:RERUN`` as numbers; anything else stops the script, saying what is allowed."""
    try:
        occupy, clear, rerun = spec.split(":")
        parsed = int(occupy), int(clear), float(rerun)
    except ValueError:
        parsed = (0, -1, -1.0)
    if parsed[0] < 1 or parsed[1] < 0 or not 0 <= parsed[2] <= 1:
        allowed = "OCCUPY an integer >= 1, CLEAR an integer >= 0, RERUN in [0, 1]"
        raise SystemExit(f"tune_guided.py: {spec!r} is not OCCUPY:CLEAR:RERUN ({allowed})")
    return parsed


def main() -> None:
    configurations = [configuration(spec) for spec in (sys.argv[1:] or SWEEP)]
    print(f"seeds {SEEDS[0]}-{SEEDS[-1]}, {len(SEEDS)} campaigns x {SCENARIOS} calls")
    print(
        "| planner | occupy | clear | rerun | median calls to random's p99 | ratio to random | worst A12 "
        "| 30-seed sets: ratio <= 0.5 | A12 >= 0.8 |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name in ("OMPL RRT", "OMPL RRTConnect"):
        planner = PLANNERS[name]()
        base = run_campaigns(planner, "random", SEEDS, SCENARIOS)
        p99 = np.percentile(base[np.isfinite(base)], 99)
        base_calls = float(np.median(first_exceeding(base, p99)))
        print(f"| {name} | random | | | {base_calls:g} | 1.00 | - | - | - |", flush=True)
        for occupy, clear, rerun in configurations:
            started = time.perf_counter()
            GuidedSearch.OCCUPY, GuidedSearch.CLEAR = occupy, clear
            lengths = run_campaigns(planner, "guided", SEEDS, SCENARIOS, rerun=rerun)
            median = float(np.median(first_exceeding(lengths, p99)))
            a12 = vargha_delaney_a12(worst(lengths).tolist(), worst(base).tolist())
            ratio_share, a12_share = subset_shares(base, lengths)
            print(
                f"| {name} | {occupy} | {clear} | {rerun:g} | {median:g} | {median / base_calls:.2f} | {a12:.2f} "
                f"| {ratio_share:.2f} | {a12_share:.2f} | ({time.perf_counter() - started:.0f} s)",
                flush=True,
            )


if __name__ == "__main__":
    main()
