"""The paper's experiment (Zhang and Huang, Fig. 2(b)) as a benchmark: DRT against random testing,
the cross-entropy method, the path-guided search, a genetic algorithm (``genetic.py``, a baseline
kept here) and Hypothesis' targeted search, on OMPL's RRT, RRTConnect and simplified RRTConnect.

    python benchmarks/paper.py [--quick]

Full run: per planner and strategy, 30 campaigns of 200 scenarios on each of two seed sets (seeds
0-29 and 1000-1029), 9 x 9 default geometry, every scenario run (``explore=True``,
``budget=math.inf``, ``shrink=False``, ``confirm=0``). ``--quick``: 6 campaigns of 100 scenarios,
RRT only.

Per planner, strategy and seed set it prints (and writes to ``benchmarks/results/paper.md``):

1. the mean path length per quarter of the campaign (per campaign the mean of its scenarios with
   a path, then the mean over campaigns);
2. the worst (longest) length per campaign: median and 10th-90th percentile; Vargha-Delaney A12
   against random testing with a 95 % bootstrap interval (campaigns resampled, 2000 resamples,
   seeded) and the two-sided Mann-Whitney U p-value; the same for the last quarter's mean;
3. the planner calls (scenario index) at which a campaign first finds a path longer than random
   testing's pooled 95th and 99th percentile length (all random campaigns' scenarios of that seed
   set): the median over campaigns with a 95 % bootstrap interval, a campaign that never does
   counting as later than all, its ratio to random testing's median, how many never do, and the
   share of all the strategy's calls above random's 99th percentile;
4. a summary over both seed sets: per planner and strategy, the ratio of median calls to random's
   99th percentile and the worst-length A12, against the targets of issue 16 (at most 0.5 and at
   least 0.8).

``benchmarks/results/paper.png`` draws Fig. 2(b)-style curves: per strategy the mean over
campaigns of the running worst length against the scenario index (RRT, first seed set).
``--quick`` writes ``paper-quick.md`` and ``paper-quick.png`` instead.
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import genetic
import numpy as np
from matplotlib.figure import Figure
from scipy.stats import mannwhitneyu

from pytest_drt import falsify, ompl
from pytest_drt.stats import vargha_delaney_a12
from pytest_drt.strategies import GuidedSearch

genetic.register()
RESULTS = Path(__file__).resolve().parent / "results"
STRATEGIES = ("drt", "random", "cem", "guided", "ga", "hypothesis")
BASELINE = "random"
RESAMPLES = 2000
BOOTSTRAP_SEED = 20240601
COLOURS = {
    "drt": "#1f5fbf",
    "random": "#222222",
    "cem": "#2e8b57",
    "guided": "#d35400",
    "ga": "#8e44ad",
    "hypothesis": "#c0392b",
}
STYLES = {"drt": "-", "random": "--", "cem": "-.", "guided": "-", "ga": "-.", "hypothesis": ":"}


@dataclass(frozen=True)
class Config:
    campaigns: int
    scenarios: int
    seed_sets: tuple[tuple[int, ...], ...]
    planners: tuple[str, ...]
    quick: bool

    @property
    def stem(self) -> str:
        return "paper-quick" if self.quick else "paper"


PLANNERS = {
    "OMPL RRT": lambda: ompl.planner("RRT"),
    "OMPL RRTConnect": lambda: ompl.planner("RRTConnect"),
    "OMPL RRTConnect simplified": lambda: ompl.planner("RRTConnect", simplify=True, range=5.0),
}


def configure(quick: bool) -> Config:
    campaigns, scenarios = (6, 100) if quick else (30, 200)
    seed_sets = (tuple(range(campaigns)), tuple(range(1000, 1000 + campaigns)))
    planners = ("OMPL RRT",) if quick else tuple(PLANNERS)
    return Config(campaigns, scenarios, seed_sets, planners, quick)


def seed_label(seeds: tuple[int, ...]) -> str:
    return f"{seeds[0]}-{seeds[-1]}"


# ---------------------------------------------------------------------------------------------
# running the campaigns


def hypothesis_available() -> str | None:
    """None when ``strategy="hypothesis"`` runs, else why not."""
    try:
        falsify(lambda s: [s.start, s.goal], budget=math.inf, iterations=3, explore=True, strategy="hypothesis")
    except (ImportError, AttributeError) as error:
        return f"{type(error).__name__}: {error}"
    return None


def run_campaigns(planner, strategy: str, seeds: tuple[int, ...], scenarios: int, **settings) -> np.ndarray:
    """Path lengths, one row per campaign (NaN: no path, or a scenario the campaign did not run)."""
    lengths = np.full((len(seeds), scenarios), np.nan)
    for row, seed in enumerate(seeds):
        result = falsify(
            planner,
            budget=math.inf,
            iterations=scenarios,
            explore=True,
            seed=seed,
            strategy=strategy,
            shrink=False,
            confirm=0,
            **settings,
        )
        for record in result.history:
            if record.length is not None:
                lengths[row, record.iteration - 1] = record.length
    return lengths


# ---------------------------------------------------------------------------------------------
# statistics


def row_means(block: np.ndarray) -> np.ndarray:
    """Per row the mean of its finite values (NaN for a row without one)."""
    counts = np.isfinite(block).sum(axis=1)
    sums = np.where(np.isfinite(block), block, 0.0).sum(axis=1)
    return np.divide(sums, counts, out=np.full(len(block), np.nan), where=counts > 0)


def quarter_means(lengths: np.ndarray) -> list[np.ndarray]:
    """Per quarter of the campaign, each campaign's mean length."""
    return [row_means(lengths[:, part]) for part in np.array_split(np.arange(lengths.shape[1]), 4)]


def worst(lengths: np.ndarray) -> np.ndarray:
    """Each campaign's longest path (NaN when none had a path)."""
    return np.array([np.nanmax(row) if np.isfinite(row).any() else np.nan for row in lengths])


def a12_vectorised(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """A12 of each row of ``first`` over the same row of ``second`` (resamples x campaigns)."""
    greater = (first[:, :, None] > second[:, None, :]).mean(axis=(1, 2))
    ties = (first[:, :, None] == second[:, None, :]).mean(axis=(1, 2))
    return greater + 0.5 * ties


@dataclass(frozen=True)
class Comparison:
    a12: float
    low: float
    high: float
    p: float


def compare(values: np.ndarray, baseline: np.ndarray, rng: np.random.Generator) -> Comparison | None:
    """A12 of ``values`` over ``baseline``, its 95 % bootstrap interval (each side's campaigns
    resampled with replacement) and the two-sided Mann-Whitney U p-value."""
    first, second = values[np.isfinite(values)], baseline[np.isfinite(baseline)]
    if len(first) == 0 or len(second) == 0:
        return None
    a12 = vargha_delaney_a12(first.tolist(), second.tolist())
    draws_first = first[rng.integers(0, len(first), size=(RESAMPLES, len(first)))]
    draws_second = second[rng.integers(0, len(second), size=(RESAMPLES, len(second)))]
    low, high = np.percentile(a12_vectorised(draws_first, draws_second), [2.5, 97.5])
    p = float(mannwhitneyu(first, second, alternative="two-sided").pvalue)
    return Comparison(a12, float(low), float(high), p)


def first_exceeding(lengths: np.ndarray, threshold: float) -> np.ndarray:
    """Per campaign the 1-based scenario index of its first path longer than ``threshold``
    (inf: never)."""
    above = np.where(np.isfinite(lengths), lengths, -np.inf) > threshold
    return np.where(above.any(axis=1), above.argmax(axis=1) + 1.0, np.inf)


def running_worst(lengths: np.ndarray) -> np.ndarray:
    """The mean over campaigns of the longest path so far, per scenario index."""
    running = np.fmax.accumulate(lengths, axis=1)
    counts = np.isfinite(running).sum(axis=0)
    sums = np.where(np.isfinite(running), running, 0.0).sum(axis=0)
    return np.divide(sums, counts, out=np.full(lengths.shape[1], np.nan), where=counts > 0)


# ---------------------------------------------------------------------------------------------
# tables


def number(value: float, digits: int = 1) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def p_value(p: float) -> str:
    return "<0.0001" if p < 1e-4 else f"{p:.4f}"


def comparison_cells(comparison: Comparison | None, strategy: str) -> list[str]:
    if strategy == BASELINE:
        return ["(baseline)", "-"]
    if comparison is None:
        return ["-", "-"]
    return [f"{comparison.a12:.2f} [{comparison.low:.2f}, {comparison.high:.2f}]", p_value(comparison.p)]


def markdown(header: list[str], rows: list[list[str]], right_from: int = 2) -> str:
    align = ["---" if index < right_from else "---:" for index in range(len(header))]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(align) + " |"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def median_calls(calls: np.ndarray, scenarios: int, rng: np.random.Generator) -> str:
    """The median of ``calls`` (inf: never) and its 95 % bootstrap interval (campaigns resampled)."""
    median = float(np.median(calls))
    draws = np.median(calls[rng.integers(0, len(calls), size=(RESAMPLES, len(calls)))], axis=1)
    low, high = np.percentile(draws, [2.5, 97.5], method="lower"), np.percentile(draws, [2.5, 97.5], method="higher")
    bounds = [f">{scenarios}" if math.isinf(value) else f"{value:g}" for value in (low[0], high[1])]
    return (f">{scenarios}" if math.isinf(median) else f"{median:g}") + f" [{bounds[0]}, {bounds[1]}]"


def planner_tables(
    name: str,
    data: dict[str, dict[str, np.ndarray]],
    config: Config,
    rng: np.random.Generator,
    summary: dict[str, list[tuple[str, float]]],
    a12s: dict[str, list[Comparison | None]],
) -> str:
    """The markdown tables of one planner; ``data[seed set label][strategy]`` is a lengths array.
    ``summary`` and ``a12s`` gather, per strategy, the ratio of calls to random's p99 and the
    worst-length comparison of each seed set, then of the seed sets together (:func:`both_seed_sets`)."""
    strategies = [s for s in STRATEGIES if all(s in by_strategy for by_strategy in data.values())]
    quarters, worsts, last, exceed = [], [], [], []
    every_calls: dict[str, list[np.ndarray]] = {}
    every_worst: dict[str, list[np.ndarray]] = {}
    for label, by_strategy in data.items():
        base = by_strategy[BASELINE]
        pooled = base[np.isfinite(base)]
        p95, p99 = np.percentile(pooled, [95, 99])
        base_worst, base_last = worst(base), quarter_means(base)[-1]
        for strategy in strategies:
            lengths = by_strategy[strategy]
            means = quarter_means(lengths)
            no_path = int((~np.isfinite(lengths)).sum())
            quarters.append(
                [
                    label,
                    strategy,
                    *(number(float(np.nanmean(q))) for q in means),
                    number(float(np.nanmean(lengths))),
                    str(no_path),
                ]
            )
            w = worst(lengths)
            every_worst.setdefault(strategy, []).append(w)
            low, median, high = np.nanpercentile(w, [10, 50, 90])
            comparison = compare(w, base_worst, rng) if strategy != BASELINE else None
            a12s.setdefault(strategy, []).append(comparison)
            worsts.append(
                [label, strategy, number(median), f"{number(low)}-{number(high)}", number(float(np.nanmax(w)))]
                + comparison_cells(comparison, strategy)
            )
            last.append(
                [label, strategy, number(float(np.nanmean(means[-1])))]
                + comparison_cells(compare(means[-1], base_last, rng) if strategy != BASELINE else None, strategy)
            )
            row = [label, strategy]
            for threshold in (p95, p99):
                calls = first_exceeding(lengths, threshold)
                base_calls = float(np.median(first_exceeding(base, threshold)))
                ratio = float(np.median(calls)) / base_calls
                row += [number(threshold), median_calls(calls, config.scenarios, rng), f"{ratio:.2f}"]
                if threshold == p99:
                    every_calls.setdefault(strategy, []).append(calls)
                    row.append(str(int(np.isinf(calls).sum())))
                    summary.setdefault(strategy, []).append((label, ratio))
            above = np.where(np.isfinite(lengths), lengths, -np.inf) > p99
            row.append(f"{above.mean():.1%}")
            exceed.append(row)
    both_seed_sets(every_calls, every_worst, summary, a12s)
    quarter_header = [f"Q{q} ({q_range})" for q, q_range in enumerate(quarter_ranges(config.scenarios), start=1)]
    parts = [
        f"## {name}",
        "",
        "Mean path length per quarter of the campaign (per campaign the mean over its scenarios with a path, "
        "then the mean over campaigns); `no path`: scenarios without a path, all campaigns together.",
        "",
        markdown(["seeds", "strategy", *quarter_header, "all", "no path"], quarters),
        "",
        "Worst (longest) length per campaign; A12 of the strategy's worst lengths over random testing's "
        f"(> 0.5: longer), 95 % bootstrap interval ({RESAMPLES} resamples of the campaigns), "
        "two-sided Mann-Whitney U p-value.",
        "",
        markdown(["seeds", "strategy", "median worst", "p10-p90", "max", "A12 vs random [95 % CI]", "p (MWU)"], worsts),
        "",
        "Last quarter's mean length per campaign: mean over campaigns, A12 over random testing, p-value.",
        "",
        markdown(["seeds", "strategy", "mean", "A12 vs random [95 % CI]", "p (MWU)"], last),
        "",
        "Planner calls until a campaign first finds a path longer than random testing's pooled 95th (99th) "
        "percentile length of that seed set: median over campaigns with its 95 % bootstrap interval (one that "
        f"never does counts as later than all; `>{config.scenarios}` when more than half never do), its ratio to "
        f"random testing's median, how many of the {config.campaigns} never pass P99, and the share of all the "
        "strategy's calls whose path is longer than P99. Random's own row is in-sample.",
        "",
        markdown(
            ["seeds", "strategy", "P95", "median calls", "ratio", "P99", "median calls", "ratio", "never", "above P99"],
            exceed,
        ),
    ]
    return "\n".join(parts)


def both_seed_sets(
    calls: dict[str, list[np.ndarray]],
    worsts: dict[str, list[np.ndarray]],
    summary: dict[str, list[tuple[str, float]]],
    a12s: dict[str, list[Comparison | None]],
) -> None:
    """The seed sets together (issue 16's "full benchmark"): per strategy, the ratio of the median
    calls to random's p99 over every campaign (each against its own seed set's p99) and the A12 of
    every campaign's worst length over every random campaign's, appended to ``summary`` and
    ``a12s``. Its bootstrap has a generator of its own, so the per-set intervals stay as they were."""
    rng = np.random.default_rng(BOOTSTRAP_SEED + 1)
    base_calls = float(np.median(np.concatenate(calls[BASELINE])))
    base_worst = np.concatenate(worsts[BASELINE])
    for strategy in calls:
        summary[strategy].append(("all", float(np.median(np.concatenate(calls[strategy]))) / base_calls))
        if strategy != BASELINE:
            a12s[strategy].append(compare(np.concatenate(worsts[strategy]), base_worst, rng))


def summary_lines(
    name: str, summary: dict[str, list[tuple[str, float]]], a12s: dict[str, list[Comparison | None]]
) -> list[list[str]]:
    """The summary's rows of one planner: per strategy but random, the ratios and the A12s."""
    rows = []
    for strategy, ratios in summary.items():
        if strategy == BASELINE:
            continue
        cells = [f"{ratio:.2f}" for _, ratio in ratios]
        cells += ["-" if c is None else f"{c.a12:.2f} [{c.low:.2f}, {c.high:.2f}]" for c in a12s.get(strategy, [])]
        rows.append([name, strategy, *cells])
    return rows


def quarter_ranges(scenarios: int) -> list[str]:
    return [f"{part[0] + 1}-{part[-1] + 1}" for part in np.array_split(np.arange(scenarios), 4)]


# ---------------------------------------------------------------------------------------------
# figure


def figure(data: dict[str, np.ndarray], title: str, path: Path) -> None:
    """Fig. 2(b)-style: mean over campaigns of the running worst length, one line per strategy."""
    fig = Figure(figsize=(7.5, 4.2))
    axes = fig.add_subplot()
    for strategy, lengths in data.items():
        curve = running_worst(lengths)
        xs = np.arange(1, len(curve) + 1)
        axes.plot(
            xs,
            curve,
            STYLES.get(strategy, "-"),
            color=COLOURS.get(strategy),
            linewidth=1.8,
            label=f"{strategy} ({len(lengths)} campaigns)",
        )
    axes.set_xlabel("scenario (planner calls)")
    axes.set_ylabel("longest path so far (mean over campaigns)")
    axes.set_title(title, fontsize=10)
    axes.legend(loc="lower right", fontsize=8)
    axes.grid(alpha=0.3)
    fig.savefig(path, format="png", dpi=120, bbox_inches="tight")


# ---------------------------------------------------------------------------------------------


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="6 campaigns of 100 scenarios, RRT only")
    options = parser.parse_args()
    config = configure(options.quick)
    started = time.perf_counter()

    missing = hypothesis_available()
    strategies = [s for s in STRATEGIES if not (s == "hypothesis" and missing)]
    command = "python " + " ".join(shlex.quote(arg) for arg in ["benchmarks/paper.py", *sys.argv[1:]])
    head = [
        "# The paper's experiment: DRT against random testing, CEM, guided, a GA and Hypothesis",
        "",
        f"Command: `{command}`",
        "",
        f"- planners: {', '.join(config.planners)} (OMPL, time_limit 1 s; simplified: simplify=True, range=5)",
        f"- strategies: {', '.join(strategies)} (default settings: drt delta 0.1, delta' 0.05, initial 0.5; "
        "cem batch 20, elite 0.2, smoothing 0.7, epsilon 0.02; guided rerun 0.2, occupying "
        f"1-{GuidedSearch.OCCUPY} path cells and clearing 0-{GuidedSearch.CLEAR} far obstacles per mutation; "
        "ga: population 12, "
        "tournament 2, uniform crossover 0.9, bit-flip 2/81, elitism 2)",
        f"- {config.campaigns} campaigns x {config.scenarios} scenarios per planner, strategy and seed set; "
        f"seed sets {', '.join(seed_label(seeds) for seeds in config.seed_sets)}",
        "- 9 x 9 grid, region 100 x 100, start (0, 50), goal (100, 50); explore=True, budget=inf, "
        "shrink=False, confirm=0 (every scenario run, nothing stops or shrinks)",
        f"- bootstrap: {RESAMPLES} resamples, numpy seed {BOOTSTRAP_SEED}",
    ]
    if missing:
        head.append(f"- strategy hypothesis left out: it failed with {missing}")
    print("\n".join(head), flush=True)
    print(flush=True)

    rng = np.random.default_rng(BOOTSTRAP_SEED)
    sections, timings, summary_rows = [], [], []
    plotted: dict[str, np.ndarray] = {}
    for name in config.planners:
        planner = PLANNERS[name]()
        data: dict[str, dict[str, np.ndarray]] = {}
        for seeds in config.seed_sets:
            label = seed_label(seeds)
            data[label] = {}
            for strategy in strategies:
                clock = time.perf_counter()
                data[label][strategy] = run_campaigns(planner, strategy, seeds, config.scenarios)
                seconds = time.perf_counter() - clock
                timings.append([name, label, strategy, f"{seconds:.1f}"])
                print(f"ran {name}, seeds {label}, {strategy}: {seconds:.1f} s", flush=True)
        if name == config.planners[0]:
            plotted = data[seed_label(config.seed_sets[0])]
        summary: dict[str, list[tuple[str, float]]] = {}
        a12s: dict[str, list[Comparison | None]] = {}
        section = planner_tables(name, data, config, rng, summary, a12s)
        sections.append(section)
        summary_rows += summary_lines(name, summary, a12s)
        print()
        print(section, flush=True)
        print()

    RESULTS.mkdir(exist_ok=True)
    png = RESULTS / f"{config.stem}.png"
    figure(
        plotted,
        f"{config.planners[0]}, seeds {seed_label(config.seed_sets[0])}: "
        f"running worst length, mean of {config.campaigns} campaigns",
        png,
    )
    total = time.perf_counter() - started
    timing = "\n".join(
        [
            "## Wall time",
            "",
            markdown(["planner", "seeds", "strategy", "seconds"], timings, right_from=3),
            "",
            f"Whole run: {total:.1f} s ({total / 60:.1f} min).",
        ]
    )
    print(timing)
    overview = "\n".join(
        [
            "## Summary",
            "",
            "Per planner and strategy, per seed set and over both (`both`: all their campaigns together, each "
            "against its own set's P99): median planner calls to random testing's P99 as a ratio "
            "of random's (issue 16's target for guided: at most 0.5), and the A12 of the worst lengths over "
            "random's (target: at least 0.8).",
            "",
            markdown(
                ["planner", "strategy", *[f"calls ratio {seed_label(s)}" for s in config.seed_sets], "calls ratio both"]
                + [f"A12 {seed_label(s)}" for s in config.seed_sets]
                + ["A12 both"],
                summary_rows,
            ),
        ]
    )
    print(overview)
    sections.insert(0, overview)
    md = RESULTS / f"{config.stem}.md"
    figure_line = f"Figure: [{png.name}]({png.name}), the mean running worst length per strategy."
    md.write_text("\n\n".join(["\n".join(head), *sections, figure_line, timing]) + "\n", encoding="utf-8")
    print(f"\nwrote {md.relative_to(RESULTS.parent.parent)} and {png.relative_to(RESULTS.parent.parent)}")
    print(f"whole run: {total:.1f} s")


if __name__ == "__main__":
    main()
