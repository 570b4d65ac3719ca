"""What process isolation costs.

    python benchmarks/isolation.py [campaigns]

1. Per planner call: a straight-line planner over 1,000 scenarios, in this process and in a
   worker process (``isolate=True``); the difference is the round trip (pickling, the socket,
   the output file).
2. Starting a worker: the first call of a campaign, which imports numpy, pytest-drt and the
   planner's module in a fresh interpreter (and again after every crash or timeout).
3. The OMPL RRT example (``examples/test_ompl_rrt.py``: budget 200, shrinking and confirmation):
   the campaign's wall time in this process and isolated, over a few campaign seeds.
"""

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from isolation_planners import RRT, straight  # noqa: E402

from pytest_drt import falsify  # noqa: E402
from pytest_drt.runner import Call  # noqa: E402
from pytest_drt.scenario import Workspace  # noqa: E402
from pytest_drt.settings import make_settings  # noqa: E402
from pytest_drt.worker import WorkerRunner  # noqa: E402


def per_call() -> None:
    for isolate in (False, True):
        best = []
        for _ in range(3):
            started = time.perf_counter()
            result = falsify(straight, budget=1e9, iterations=1000, explore=True, isolate=isolate, grid=(9, 9))
            best.append((time.perf_counter() - started) / len(result.history))
        print(f"1. isolate={isolate!s:<5}: {min(best) * 1e6:7.0f} us per scenario (straight line, 9 x 9)")


def start() -> None:
    workspace = Workspace.from_settings(make_settings(budget=1.0))
    scenario = workspace.scenario(workspace.can_hold & False, 1)
    times = []
    for _ in range(5):
        with WorkerRunner(RRT) as runner:
            started = time.perf_counter()
            runner.run([Call(scenario, 1)])
            times.append(time.perf_counter() - started)
    print(f"2. first call of an isolated OMPL RRT (worker start): median {statistics.median(times):.2f} s")


def rrt(campaigns: int) -> None:
    for isolate in (False, True):
        times, calls = [], []
        for seed in range(campaigns):
            started = time.perf_counter()
            result = falsify(RRT, budget=200, seed=seed, isolate=isolate)
            times.append(time.perf_counter() - started)
            calls.append(len(result.history) + (result.minimal.calls if result.minimal else 0) + 21)
        print(
            f"3. OMPL RRT example, isolate={isolate!s:<5}: median {statistics.median(times):.2f} s a campaign "
            f"(mean {statistics.mean(times):.2f} s, about {statistics.mean(calls):.0f} planner calls)"
        )


def main() -> None:
    campaigns = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    per_call()
    start()
    rrt(campaigns)


if __name__ == "__main__":
    main()
