"""Plain-text failure messages and maps, readable in a CI log. Deterministic: no timings."""

from __future__ import annotations

import numpy as np

from .records import Confirmation, Reproduction, ScenarioRecord
from .result import Result
from .runner import cut_line
from .scenario import Workspace
from .seeds import chain_seed
from .stats import clopper_pearson

FAILURE_LINES = 20
"""At most this many failures are listed one per line."""

WAIVED_LINES = 5
"""At most this many waived layouts are listed one per line."""

TRACEBACK_LINES = 30


def ascii_map(matrix: np.ndarray, workspace: Workspace) -> str:
    """The obstacle matrix, top row (highest y) first: ``#`` obstacle, ``.`` free, ``S``/``G`` start and goal.

    S and G mark the cells holding the start and the goal where those cells are free; an obstacle
    always shows as ``#``.
    """
    rows, cols = workspace.grid
    marks = np.where(matrix, "#", ".").astype("<U1")
    for point, mark in ((workspace.start, "S"), (workspace.goal, "G")):
        i, j = workspace.cell_of(*point)
        if not matrix[i, j]:
            marks[i, j] = mark
    return "\n".join(" ".join(marks[i]) for i in range(rows - 1, -1, -1))


def length_line(record: ScenarioRecord, budget: float) -> str:
    if record.length is None:
        return f"no path length (budget {budget:g})"
    relation = ">" if record.length > budget else "<="
    return f"path length {record.length:.4f} {relation} budget {budget:g}"


def rate_text(failures: int, runs: int, noun: str) -> str:
    """``7 of 20 fresh seeds (35 %, 95 % CI 15-59 %)``: a count, its rate and the Clopper-Pearson interval."""
    low, high = clopper_pearson(failures, runs)
    return f"{failures} of {runs} {noun} ({percent(failures / runs)}, 95 % CI {low * 100:.0f}-{percent(high)})"


def percent(fraction: float) -> str:
    return f"{fraction * 100:.0f} %"


LEGEND = "(top row = highest y; # obstacle, . free, S start, G goal)"

ORIGINS = {"drt_example": "drt_example", "database": "saved failure"}


def where(record: ScenarioRecord, result: Result) -> str:
    """Where the scenario came from, for the verdict line."""
    if record.origin == "search":
        settings = result.settings
        chain = f" of chain {record.chain} of {settings.chains}" if settings.chains > 1 else ""
        return f"iteration {record.iteration} of {settings.iterations}{chain} (strategy {settings.strategy})"
    name = ORIGINS.get(record.origin, record.origin)
    return f"{name} #{record.iteration} (replayed before the search)"


def regression_line(cells: tuple[tuple[int, int], ...], seed: int) -> str:
    """The marker that replays a layout with its planner seed before every search."""
    obstacles = ", ".join(f"({i}, {j})" for i, j in cells)
    return f"@pytest.mark.drt_example(obstacles=[{obstacles}], seed={seed})"


def seeds_line(record: ScenarioRecord, result: Result) -> str:
    campaign = f"campaign {result.seed}"
    if result.settings.chains > 1:
        campaign += f", chain {record.chain} {chain_seed(result.seed, record.chain)}"
    if len(record.trials) == 1:
        return f"seeds: {campaign}, scenario (planner) {record.seed}"
    return f"seeds: {campaign}, scenario {record.scenario_seed}, failing trial (planner) {record.seed}"


def describe(record: ScenarioRecord, result: Result, rerun: str) -> str:
    """One failing scenario in full: verdict, length vs budget, trials, seeds, rerun hint, map."""
    settings = result.settings
    workspace = Workspace.from_settings(settings)
    rows, cols = settings.grid
    length = length_line(record, settings.budget)
    lines = [
        f"verdict: {record.kind} at {where(record, result)}",
        length,
        *([f"why: {record.verdict.detail}"] if record.verdict.detail != length else []),
    ]
    if len(record.trials) > 1:
        lines.append(f"trials: {record.kind} in {rate_text(record.failing_trials, len(record.trials), 'trial seeds')}")
    lines += [
        seeds_line(record, result),
        f"rerun: {rerun}",
        f"found: {rows} x {cols} cells, {_count(record.obstacle_count, 'obstacle')} {LEGEND}:",
        ascii_map(record.matrix, workspace),
    ]
    if record.verdict.traceback:
        tail = record.verdict.traceback.rstrip().splitlines()[-TRACEBACK_LINES:]
        lines += ["planner traceback:", *("  " + line for line in tail)]
    output = record.trials[record.lead].output
    if output:
        lines += [f"planner output (the last lines of trial seed {record.lead_seed}):"]
        lines += ["  " + line for line in output.splitlines()]
    return "\n".join(cut(line) for line in lines)


def cut(line: str) -> str:
    """A line cut to :data:`LINE_LIMIT` characters."""
    return cut_line(line, LINE_LIMIT)


BOUNDS = {
    "shrink_calls": "shrinking stopped at shrink_calls={calls}",
    "shrink_time": "shrinking stopped at shrink_time={time:g}s",
    "max_time": "shrinking stopped at the campaign's max_time={max_time:g}s",
    "interrupted": "shrinking was interrupted",
}

LINE_LIMIT = 1_000
"""Characters of one message line (a planner's exception can be megabytes long)."""

MACHINE_SPEED = (
    "this layout depends on the machine's speed (shrink_time is a safety stop): to make it reproducible, "
    "raise shrink_time (math.inf for no limit) and bound shrinking by shrink_calls"
)


def describe_minimal(reproduction: Reproduction, result: Result) -> list[str]:
    """How the minimal layout was reached, its verdict and its map."""
    minimal = reproduction.minimal
    if minimal is None:
        return []
    settings = result.settings
    record = minimal.record
    if minimal.inherited:
        counts = _count(record.obstacle_count, "obstacle")
        how = "saved 1-minimal and failing the same way again with its seed: not shrunk again"
        return [f"minimal: {counts} ({how})"]
    counts = f"{minimal.original_obstacles} -> {_count(record.obstacle_count, 'obstacle')}"
    calls = _count(minimal.calls, "planner call")
    seeds = f", each candidate tried with {settings.shrink_seeds} seeds" if settings.shrink_seeds > 1 else ""
    if minimal.one_minimal and record.obstacle_count == 0:
        how = f"it fails on the empty map: no obstacle is needed; {calls} spent shrinking{seeds}"
    elif minimal.one_minimal:
        how = f"1-minimal: removing any one obstacle makes it pass; {calls} spent shrinking{seeds}"
    else:
        stop = BOUNDS[minimal.bound or "interrupted"].format(
            calls=settings.shrink_calls, time=settings.shrink_time, max_time=settings.max_time
        )
        how = f"{stop} after {calls}: the smallest failing layout so far, maybe not 1-minimal"
    workspace = Workspace.from_settings(settings)
    rows, cols = settings.grid
    lines = [f"minimal: {counts} ({how})"]
    if minimal.bound == "shrink_time":
        lines.append(f"note: {MACHINE_SPEED}")
    lines.append(f"minimal verdict: {record.kind}, {length_line(record, settings.budget)}" + shrink_trials(record))
    if record.cells != reproduction.failure.cells:  # the map as found is printed above already
        lines += [
            f"minimal: {rows} x {cols} cells, {_count(record.obstacle_count, 'obstacle')} {LEGEND}:",
            ascii_map(record.matrix, workspace),
        ]
    else:
        lines.append("minimal: the layout as found (its map is above)")
    return lines


def shrink_trials(record: ScenarioRecord) -> str:
    """How many of the shrink seeds a minimal layout failed with, when there were several."""
    if len(record.trials) < 2:
        return ""
    return f"; {record.kind} with {rate_text(record.failing_trials, len(record.trials), 'shrink seeds')}"


def confirmation_lines(confirmation: Confirmation) -> list[str]:
    """The confirmed failure rate, the flaky label and the own-seed check."""
    line = f"confirmation: fails in {rate_text(confirmation.failures, confirmation.runs, 'fresh seeds')}"
    if confirmation.flaky:
        line += ": flaky, it failed with its own seed only"
    lines = [line]
    if not confirmation.reproduced:
        lines.append(
            f"warning: planned again with the seed it failed with, {confirmation.own_seed}, the layout gave "
            f"{confirmation.own}, not {confirmation.kind}: the planner draws from randomness its trial seed does "
            "not fix (an unseeded generator such as np.random.default_rng(), the clock, threads), so the "
            "regression line may not reproduce the failure"
        )
    return lines


def waived_line(reproduction: Reproduction, result: Result) -> str:
    decisive = reproduction.decisive
    assert decisive is not None
    layout = reproduction.layout
    how = " as found" if reproduction.screening is not None else ""
    return (
        f"waived: {reproduction.kind}, {_count(layout.obstacle_count, 'obstacle')}{how}, fails in "
        f"{rate_text(decisive.failures, decisive.runs, 'fresh seeds')}, below min_fail_rate "
        f"{percent(result.settings.min_fail_rate)}: {regression_line(layout.cells, layout.seed)}"
    )


def describe_reproduction(reproduction: Reproduction, result: Result, rerun: str) -> str:
    """A reported failure: the scenario as found, its minimal layout, its confirmation and its regression line."""
    layout = reproduction.layout
    lines = [describe(reproduction.failure, result, rerun)]
    threshold = f"min_fail_rate {percent(result.settings.min_fail_rate)}"
    screening = reproduction.screening
    if screening is not None:
        rate = rate_text(screening.failures, screening.runs, "fresh seeds")
        lines.append(f"screening: as found, fails in {rate}: at least {threshold}, so it was shrunk")
    lines += describe_minimal(reproduction, result)
    confirmation = reproduction.confirmation
    if confirmation is not None:
        lines += confirmation_lines(confirmation)
    if reproduction.lost_rate:
        lines.append(
            f"note: the minimal layout fails less often than {threshold}, so the regression line replays the "
            "layout as found; with shrink_seeds > 1, shrinking keeps only layouts that fail on enough seeds"
        )
    if reproduction.minimal is None:
        lines.append(
            "regression (paste above the test; shrinking is off): " + regression_line(layout.cells, layout.seed)
        )
    else:
        lines.append("regression (paste above the test): " + regression_line(layout.cells, layout.seed))
    return "\n".join(lines)


CAMPAIGN_NAMES = {"drt": "DRT", "random": "Random-testing", "cem": "Cross-entropy", "hypothesis": "Hypothesis"}


def campaign_name(result: Result) -> str:
    """``DRT campaign``, ``Cross-entropy campaign``, ...: after the campaign's strategy."""
    strategy = result.settings.strategy
    return f"{CAMPAIGN_NAMES.get(strategy, strategy)} campaign"


def headline(result: Result) -> str:
    failure = result.failure
    assert failure is not None
    if failure.origin != "search":
        name = ORIGINS.get(failure.origin, failure.origin)
        return f"A {name} layout still breaks the planner; the search did not run."
    failures = result.failures
    waived = result.waived
    if len(failures) == 1 or (not result.settings.explore and len(failures) == len(waived) + 1):
        earlier = f" ({_count(len(waived), 'earlier failure')} waived by min_fail_rate)" if waived else ""
        return (
            f"{campaign_name(result)} falsified the planner after {_count(len(result.history), 'scenario')}{earlier}."
        )
    counts = ", ".join(f"{kind}: {count}" for kind, count in sorted(result.failure_counts.items()))
    shown = (
        "the worst of each kind is shown"
        if len(result.reported) > 1
        else f"the worst {failure.kind} failure (iteration {failure.iteration}) is shown"
    )
    found = f"found {len(failures)} failing scenarios in {len(result.history)} ({counts})"
    return f"{campaign_name(result)} {found}; {shown}."


def failure_message(result: Result, rerun: str | None = None) -> str:
    """Why the campaign failed. ``rerun`` says how to repeat it (the caller knows how it was run)."""
    failure = result.failure
    if failure is None:
        return summary(result)
    if rerun is None:
        rerun = f"falsify(planner, budget={result.settings.budget:g}, seed={result.seed}, ...) with the same settings"
    parts = [headline(result)]
    reported = result.reported or (Reproduction(failure, None, None),)
    for index, reproduction in enumerate(reported):
        if len(reported) > 1:
            parts.append(f"--- {index + 1} of {len(reported)}: {reproduction.kind} ---")
        parts.append(describe_reproduction(reproduction, result, rerun))
    waived = result.waived
    parts += [waived_line(reproduction, result) for reproduction in waived[:WAIVED_LINES]]
    if len(waived) > WAIVED_LINES:
        parts.append(f"waived: ... and {len(waived) - WAIVED_LINES} more layouts (in the report)")
    failures = result.failures
    if len(failures) > 1:
        waived_ids = {id(reproduction.failure) for reproduction in waived}
        listed = [
            f"  #{record.iteration}: {record.kind}, "
            + (f"length {record.length:.4f}" if record.length is not None else "no length")
            + f", {_count(record.obstacle_count, 'obstacle')}"
            + (" (waived)" if id(record) in waived_ids else "")
            for record in failures[:FAILURE_LINES]
        ]
        if len(failures) > FAILURE_LINES:
            listed.append(f"  ... and {len(failures) - FAILURE_LINES} more")
        parts.append("failures:\n" + "\n".join(listed))
    if result.accepted:
        parts.append(accepted_line(result))
    if result.stopped:
        parts.append(stopped_line(result))
    return "\n".join(parts)


def stopped_line(result: Result) -> str:
    settings = result.settings
    return (
        f"note: the campaign stopped at max_time={settings.max_time:g}s after {_count(len(result.history), 'scenario')}"
        f" of {settings.iterations}; this is what it found by then"
    )


def accepted_line(result: Result) -> str:
    counts = ", ".join(f"{kind}: {count}" for kind, count in sorted(result.accepted_counts.items()))
    return f"accepted (not in fail_on): {counts}"


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}" + ("" if number == 1 else "s")


def summary(result: Result) -> str:
    """One line on a campaign."""
    worst = result.worst
    budget = result.settings.budget
    if worst is None:
        return f"{campaign_name(result)} ran no scenario."
    worst_text = f"worst length {worst.length:.4f}" if worst.length is not None else f"worst verdict {worst.kind}"
    outcome = "no failure" if result.passed else f"{len(result.failures)} failing"
    if result.waived:
        outcome += f", {_count(len(result.waived), 'waived layout')}"
    stopped = f" (stopped at max_time={result.settings.max_time:g}s)" if result.stopped else ""
    scenarios = _count(len(result.history), "scenario")
    return f"{campaign_name(result)}: {scenarios}{stopped}, {worst_text} (budget {budget:g}), {outcome}."
