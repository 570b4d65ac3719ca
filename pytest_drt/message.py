"""Plain-text failure messages and maps, readable in a CI log. Deterministic: no timings."""

from __future__ import annotations

import numpy as np

from .result import Result, ScenarioRecord
from .scenario import Workspace

FAILURE_LINES = 20
"""At most this many failures are listed one per line in explore mode."""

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


LEGEND = "(top row = highest y; # obstacle, . free, S start, G goal)"

ORIGINS = {"drt_example": "drt_example", "database": "saved failure"}


def where(record: ScenarioRecord, result: Result) -> str:
    """Where the scenario came from, for the verdict line."""
    if record.origin == "search":
        settings = result.settings
        return f"iteration {record.iteration} of {settings.iterations} (strategy {settings.strategy})"
    name = ORIGINS.get(record.origin, record.origin)
    return f"{name} #{record.iteration} (replayed before the search)"


def regression_line(cells: tuple[tuple[int, int], ...], seed: int) -> str:
    """The marker that replays a layout with its planner seed before every search."""
    obstacles = ", ".join(f"({i}, {j})" for i, j in cells)
    return f"@pytest.mark.drt_example(obstacles=[{obstacles}], seed={seed})"


def describe(record: ScenarioRecord, result: Result, rerun: str) -> str:
    """One failing scenario in full: verdict, length vs budget, seeds, rerun hint, map."""
    settings = result.settings
    workspace = Workspace.from_settings(settings)
    rows, cols = settings.grid
    length = length_line(record, settings.budget)
    lines = [
        f"verdict: {record.kind} at {where(record, result)}",
        length,
        *([f"why: {record.verdict.detail}"] if record.verdict.detail != length else []),
        f"seeds: campaign {result.seed}, scenario (planner) {record.seed}",
        f"rerun: {rerun}",
        f"found: {rows} x {cols} cells, {record.obstacle_count} obstacles {LEGEND}:",
        ascii_map(record.matrix, workspace),
    ]
    if record.verdict.traceback:
        tail = record.verdict.traceback.rstrip().splitlines()[-TRACEBACK_LINES:]
        lines += ["planner traceback:", *("  " + line for line in tail)]
    return "\n".join(lines)


BOUNDS = {
    "shrink_calls": "shrinking stopped at shrink_calls={calls}",
    "shrink_time": "shrinking stopped at shrink_time={time:g}s",
    "interrupted": "shrinking was interrupted",
}


def describe_minimal(result: Result) -> str:
    """The minimal reproduction: counts, how it was reached, its verdict, its map, its regression line."""
    minimal = result.minimal
    failure = result.failure
    assert failure is not None
    if minimal is None:
        return "regression (paste above the test; shrinking is off): " + regression_line(failure.cells, failure.seed)
    settings = result.settings
    record = minimal.record
    counts = f"{minimal.original_obstacles} -> {record.obstacle_count} obstacles"
    calls = _count(minimal.calls, "planner call")
    if minimal.one_minimal:
        how = f"1-minimal: removing any one obstacle makes it pass; {calls} spent shrinking"
    else:
        stop = BOUNDS[minimal.bound or "interrupted"].format(calls=settings.shrink_calls, time=settings.shrink_time)
        how = f"{stop} after {calls}: the smallest failing layout so far, maybe not 1-minimal"
    workspace = Workspace.from_settings(settings)
    rows, cols = settings.grid
    return "\n".join(
        [
            f"minimal: {counts} ({how})",
            f"minimal verdict: {record.kind}, {length_line(record, settings.budget)}",
            f"minimal: {rows} x {cols} cells, {record.obstacle_count} obstacles {LEGEND}:",
            ascii_map(record.matrix, workspace),
            "regression (paste above the test): " + regression_line(record.cells, record.seed),
        ]
    )


def headline(result: Result) -> str:
    failure = result.failure
    assert failure is not None
    if failure.origin != "search":
        name = ORIGINS.get(failure.origin, failure.origin)
        return f"A {name} layout still breaks the planner; the search did not run."
    failures = result.failures
    if len(failures) == 1:
        return f"DRT campaign falsified the planner after {_count(len(result.history), 'scenario')}."
    counts = ", ".join(f"{kind}: {count}" for kind, count in sorted(result.failure_counts.items()))
    return (
        f"DRT campaign found {len(failures)} failing scenarios in {len(result.history)} ({counts});"
        f" the worst, iteration {failure.iteration}, is shown."
    )


def failure_message(result: Result, rerun: str | None = None) -> str:
    """Why the campaign failed. ``rerun`` says how to repeat it (the caller knows how it was run)."""
    failure = result.failure
    if failure is None:
        return summary(result)
    if rerun is None:
        rerun = f"falsify(planner, budget={result.settings.budget:g}, seed={result.seed}, ...) with the same settings"
    parts = [headline(result), describe(failure, result, rerun), describe_minimal(result)]
    failures = result.failures
    if len(failures) > 1:
        listed = [
            f"  #{record.iteration}: {record.kind}, "
            + (f"length {record.length:.4f}" if record.length is not None else "no length")
            + f", {record.obstacle_count} obstacles"
            for record in failures[:FAILURE_LINES]
        ]
        if len(failures) > FAILURE_LINES:
            listed.append(f"  ... and {len(failures) - FAILURE_LINES} more")
        parts.append("failures:\n" + "\n".join(listed))
    return "\n".join(parts)


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}" + ("" if number == 1 else "s")


def summary(result: Result) -> str:
    """One line on a campaign."""
    worst = result.worst
    budget = result.settings.budget
    if worst is None:
        return "DRT campaign ran no scenario."
    worst_text = f"worst length {worst.length:.4f}" if worst.length is not None else f"worst verdict {worst.kind}"
    outcome = "no failure" if result.passed else f"{len(result.failures)} failing"
    return f"DRT campaign: {_count(len(result.history), 'scenario')}, {worst_text} (budget {budget:g}), {outcome}."
