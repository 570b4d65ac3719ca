"""The sweep that chose ``guided``'s ``rerun``: on seeds disjoint from ``paper.py``'s (5000-5029),
OMPL RRT, RRTConnect and simplified RRTConnect, 30 campaigns x 200 calls, median planner calls until a campaign first
passes random testing's pooled 99th-percentile length (and the worst-length A12 over random).

    python benchmarks/tune_guided.py [rerun ...]
"""

from __future__ import annotations

import sys
import time

import numpy as np
from paper import PLANNERS, first_exceeding, run_campaigns, worst

from pytest_drt.stats import vargha_delaney_a12

SEEDS = tuple(range(5000, 5030))
SCENARIOS = 200


def main() -> None:
    reruns = [float(value) for value in sys.argv[1:]] or [0.2, 0.35, 0.45, 0.6]
    print(f"seeds {SEEDS[0]}-{SEEDS[-1]}, {len(SEEDS)} campaigns x {SCENARIOS} calls")
    print("| planner | rerun | median calls to random's p99 | ratio to random | never | worst A12 |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name in PLANNERS:
        planner = PLANNERS[name]()
        base = run_campaigns(planner, "random", SEEDS, SCENARIOS)
        p99 = np.percentile(base[np.isfinite(base)], 99)
        base_calls = float(np.median(first_exceeding(base, p99)))
        print(f"| {name} | random | {base_calls:g} | 1.00 | {int(np.isinf(first_exceeding(base, p99)).sum())} | - |")
        for rerun in reruns:
            started = time.perf_counter()
            lengths = run_campaigns(planner, "guided", SEEDS, SCENARIOS, rerun=rerun)
            calls = first_exceeding(lengths, p99)
            median = float(np.median(calls))
            a12 = vargha_delaney_a12(worst(lengths).tolist(), worst(base).tolist())
            print(
                f"| {name} | {rerun:g} | {median:g} | {median / base_calls:.2f} | {int(np.isinf(calls).sum())} "
                f"| {a12:.2f} | ({time.perf_counter() - started:.0f} s)",
                flush=True,
            )


if __name__ == "__main__":
    main()
