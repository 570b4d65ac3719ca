"""How far from the exact optimum planners' paths are: length / shortest path, per layout.

    python benchmarks/ratios.py [layouts] [--density D] [--rrtstar-layouts N] [--drt CAMPAIGNS]

Backs the ratios chosen in examples/test_ratio_budgets.py. On random layouts (9 x 9 defaults, each
cell an obstacle with probability ``density``, 0.5 unless told, drawn from a seeded numpy
Generator, cells that cannot hold one left free), for the grid A* of
examples/adapters/test_grid_astar.py (and, as a regression it should catch, the same A* without
its diagonal moves), OMPL's RRT* at four time limits (an anytime planner: the short ones stand for
0.1 s on a busy machine, as the limit is wall-clock time) and OMPL's RRT for contrast:
the distribution of length / ``scenario.shortest_path().length`` (min, median, p95, p99, max),
how many layouts gave no path, and the seconds per solve. Any path shorter than the optimum, or
one the oracle rejects, is printed with its layout: that would be a bug in the optimum or in the
adapter.

With ``--drt CAMPAIGNS`` it also runs, per planner of the examples, that many DRT campaigns shaped
like the example tests (``quality="ratio"``, RRT* with ``no_path`` accepted, every scenario kept):
the layouts DRT steers towards are not those of a uniform density, so this is the distribution the
example tests actually see; and two thirds as many of RRT* at 0.25 s with ``no_path`` failing (how
often a longer time limit still gives up, when the search chases it).

The layouts come from a numpy Generator seeded 900_000 (layout k has the planner seed 900_000 + k)
and the campaigns have the seeds 910_000 on: not the seeds the example tests run with (derived
from ``--drt-seed`` and the node id by a hash) nor benchmarks/paper.py's 0-1029, so the thresholds
are not fitted to the layouts the tests then meet.
"""

import argparse
import importlib.util
import math
import time
from pathlib import Path

import numpy as np

from pytest_drt import Workspace, falsify, make_settings, ompl
from pytest_drt.kinds import FAILING_KINDS
from pytest_drt.oracle import judge

ROOT = Path(__file__).resolve().parent.parent
LAYOUT_SEED = 900_000
CAMPAIGN_SEED = 910_000
QUANTILES = (("min", 0.0), ("median", 0.5), ("p95", 0.95), ("p99", 0.99), ("max", 1.0))


def grid_astar(four_connected=False):
    """The planner of examples/adapters/test_grid_astar.py, loaded as tests/test_adapting.py does;
    ``four_connected``: a copy of its own with the diagonal moves taken out (a regression)."""
    path = ROOT / "examples" / "adapters" / "test_grid_astar.py"
    name = "adapter_test_grid_astar" + ("_4" if four_connected else "")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if four_connected:
        module.STEPS = [(dr, dc, step) for dr, dc, step in module.STEPS if not (dr and dc)]
    return module.grid_planner


def layouts(workspace, count, density, seed=LAYOUT_SEED):
    rng = np.random.default_rng(seed)
    return [
        workspace.scenario((rng.random(workspace.grid) < density) & workspace.can_hold, seed + k) for k in range(count)
    ]


def cells(scenario):
    return [tuple(int(v) for v in cell) for cell in scenario.cells]


def measure(planner, scenarios):
    """Ratios length / optimum, the layouts without a path, the seconds per solve, and oddities."""
    ratios, no_path, odd, seconds = [], 0, [], 0.0
    for scenario in scenarios:
        best = scenario.shortest_path()
        began = time.perf_counter()
        path = planner(scenario)
        seconds += time.perf_counter() - began
        verdict = judge(path, scenario, math.inf, optimum=True)
        if verdict.kind in ("no_path", "unsolvable"):
            no_path += 1
            if verdict.kind == "no_path" or best is not None:
                continue
        if verdict.kind != "ok" or best is None:
            odd.append(f"seed {scenario.seed}: verdict {verdict.kind} ({verdict.detail}); cells {cells(scenario)}")
            continue
        ratio = verdict.length / best.length
        if ratio < 1 - 1e-9:
            shorter = f"length {verdict.length:.6f} < optimum {best.length:.6f}"
            odd.append(f"seed {scenario.seed}: {shorter}; cells {cells(scenario)}")
        ratios.append(ratio)
    return ratios, no_path, odd, seconds / max(1, len(scenarios))


def row(name, ratios, no_path, count, seconds):
    values = np.array(ratios) if ratios else np.array([math.nan])
    figures = " | ".join(f"{np.quantile(values, q):.4f}" for _, q in QUANTILES)
    return f"| {name} | {count} | {figures} | {no_path} | {seconds * 1e3:.1f} |"


def header():
    names = " | ".join(name for name, _ in QUANTILES)
    print(f"| planner | layouts | {names} | no path | ms per solve |")
    print("|---|---:|" + "---:|" * len(QUANTILES) + "---:|---:|")


def drt_campaigns(name, planner, campaigns, iterations, **settings):
    """Every scenario's length / optimum over ``campaigns`` DRT campaigns with quality='ratio'
    (and ``settings``), run to the end (no ratio, so nothing stops them)."""
    ratios, no_path, seconds, count = [], 0, 0.0, 0
    for k in range(campaigns):
        began = time.perf_counter()
        result = falsify(
            planner,
            budget=math.inf,
            quality="ratio",
            iterations=iterations,
            explore=True,
            shrink=False,
            confirm=0,
            seed=CAMPAIGN_SEED + k,
            **settings,
        )
        seconds += time.perf_counter() - began
        for record in result.history:
            count += 1
            optimum = record.verdict.optimum  # quality="ratio": the verdict carries the optimum
            if record.length is None or not optimum:
                no_path += 1
                continue
            ratios.append(record.length / optimum)
    return row(f"{name}, {campaigns} DRT campaigns x {iterations}", ratios, no_path, count, seconds / max(1, count))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("layouts", nargs="?", type=int, default=200, help="layouts for A* and RRT (200)")
    parser.add_argument("--density", type=float, default=0.5, help="obstacle probability per cell (0.5)")
    parser.add_argument("--rrtstar-layouts", type=int, default=100, help="layouts for each RRT* (100)")
    parser.add_argument("--drt", type=int, default=0, help="DRT campaigns per example planner (0: none)")
    arguments = parser.parse_args()

    workspace = Workspace.from_settings(make_settings(budget=1e9))
    scenarios = layouts(workspace, arguments.layouts, arguments.density)
    began = time.perf_counter()
    for scenario in scenarios:
        scenario.shortest_path()
    optimum_ms = (time.perf_counter() - began) / len(scenarios) * 1e3
    mean_cells = np.mean([len(s.cells) for s in scenarios])
    print(
        f"9 x 9 defaults, density {arguments.density:g} ({mean_cells:.1f} obstacles a layout),"
        f" layout seeds from {LAYOUT_SEED}; the optimum takes {optimum_ms:.2f} ms a layout\n"
    )
    planners = [
        ("grid A* (resolution 0.5, 8-connected)", grid_astar(), arguments.layouts),
        ("grid A*, 4-connected (a regression)", grid_astar(four_connected=True), arguments.layouts),
        ("OMPL RRT* time_limit=0.025", ompl.planner("RRTstar", time_limit=0.025), arguments.rrtstar_layouts),
        ("OMPL RRT* time_limit=0.05", ompl.planner("RRTstar", time_limit=0.05), arguments.rrtstar_layouts),
        ("OMPL RRT* time_limit=0.1", ompl.planner("RRTstar", time_limit=0.1), arguments.rrtstar_layouts),
        ("OMPL RRT* time_limit=0.25", ompl.planner("RRTstar", time_limit=0.25), arguments.rrtstar_layouts),
        ("OMPL RRT (first solution)", ompl.planner("RRT"), arguments.layouts),
    ]
    header()
    oddities = []
    for name, planner, count in planners:
        ratios, no_path, odd, seconds = measure(planner, scenarios[:count])
        print(row(name, ratios, no_path, count, seconds), flush=True)
        oddities += [f"{name}: {line}" for line in odd]
    if arguments.drt:
        print()
        header()
        print(drt_campaigns("grid A*", grid_astar(), arguments.drt, 50), flush=True)
        rrtstar = ompl.planner("RRTstar", time_limit=0.1)
        kinds = [kind for kind in FAILING_KINDS if kind != "crash"]  # crash needs isolate=True
        accepting = [kind for kind in kinds if kind != "no_path"]  # as the RRT* example
        print(drt_campaigns("OMPL RRT* time_limit=0.1", rrtstar, arguments.drt, 30, fail_on=accepting), flush=True)
        slower = ompl.planner("RRTstar", time_limit=0.25)  # no_path fails: the search chases it
        name = "OMPL RRT* time_limit=0.25, no_path failing"
        print(drt_campaigns(name, slower, max(1, arguments.drt * 2 // 3), 25, fail_on=kinds), flush=True)
    print(
        "\nshorter than the optimum, or rejected by the oracle:" if oddities else "\nno path shorter than the optimum"
    )
    for line in oddities:
        print(line)


if __name__ == "__main__":
    main()
