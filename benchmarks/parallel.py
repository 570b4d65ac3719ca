"""Campaigns that spread over this machine's cores: serial, a pool of worker processes, Dask.

    python benchmarks/parallel.py

A CPU-bound planner taking about 20 ms a call (a busy loop, then the path along the lower edge;
no path when cells (4, 4) and (4, 5) both hold obstacles). One campaign with ``repeats=4`` and
``confirm=20``, and the same failure shrunk, run:

- serially in this process,
- on ``workers=2`` (two worker processes),
- on a 2-worker Dask ``LocalCluster`` (its start, and a first small campaign that makes each
  worker import the planner, not counted).

Prints wall times, speed-ups over serial, and checks that the results are the same.
"""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from parallel_planners import busy_pair  # noqa: E402

from pytest_drt import failure_message, falsify  # noqa: E402

CAMPAIGN = dict(budget=1000, iterations=40, explore=True, repeats=4, confirm=20, seed=4)


def timed(**options):
    started = time.perf_counter()
    result = falsify(busy_pair, **CAMPAIGN, **options)
    return time.perf_counter() - started, result


def shrinking() -> None:
    """A saved 41-obstacle failure shrunk with 4 seeds a candidate: a round's candidates go together."""
    from pytest_drt import Example

    cells = tuple((i, j) for i in range(1, 8) for j in range(1, 8) if (i + j) % 2 == 0 or (i, j) == (4, 5))
    example = Example(cells, 7, "drt_example")
    for options in ({}, {"workers": 2}):
        started = time.perf_counter()
        result = falsify(busy_pair, budget=1000, iterations=1, examples=[example], shrink_seeds=4, confirm=0, **options)
        seconds = time.perf_counter() - started
        minimal = result.minimal
        print(
            f"shrinking {minimal.original_obstacles} -> {len(minimal.cells)} obstacles, {minimal.calls} calls"
            f" ({options or 'serial'}): {seconds:.1f} s"
        )


def main() -> None:
    print(f"campaign: {CAMPAIGN}, planner about 20 ms of CPU a call")
    serial_time, serial = timed()
    shrink = serial.minimal.planner_seconds
    print(f"serial:          {serial_time:6.1f} s  ({len(serial.history)} scenarios, shrinking {shrink:.1f} s)")
    pooled_time, pooled = timed(workers=2)
    print(f"workers=2:       {pooled_time:6.1f} s  speed-up {serial_time / pooled_time:.2f}")
    same = failure_message(pooled) == failure_message(serial)
    try:
        from pytest_drt.executors import DaskSession
    except ImportError:
        print("dask: not installed")
        return
    session = DaskSession("local")
    try:
        falsify(busy_pair, runner=session.runner(busy_pair), budget=1000, iterations=4, repeats=4)  # warm the workers
        started = time.perf_counter()
        dask = falsify(busy_pair, runner=session.runner(busy_pair), **CAMPAIGN)
        dask_time = time.perf_counter() - started
    finally:
        session.close()
    print(f"Dask, 2 workers: {dask_time:6.1f} s  speed-up {serial_time / dask_time:.2f}")
    same = same and failure_message(dask) == failure_message(serial)
    print(f"the same minimal reproduction and message everywhere: {same}")
    shrinking()


if __name__ == "__main__":
    main()
