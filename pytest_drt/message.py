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


def describe(record: ScenarioRecord, result: Result, rerun: str) -> str:
    """One failing scenario in full: verdict, length vs budget, seeds, rerun hint, map."""
    settings = result.settings
    workspace = Workspace.from_settings(settings)
    rows, cols = settings.grid
    length = length_line(record, settings.budget)
    where = f"iteration {record.iteration} of {settings.iterations} (strategy {settings.strategy})"
    lines = [
        f"verdict: {record.kind} at {where}",
        length,
        *([f"why: {record.verdict.detail}"] if record.verdict.detail != length else []),
        f"seeds: campaign {result.seed}, scenario (planner) {record.seed}",
        f"rerun: {rerun}",
        f"scenario: {rows} x {cols} cells, {record.obstacle_count} obstacles"
        " (top row = highest y; # obstacle, . free, S start, G goal):",
        ascii_map(record.matrix, workspace),
    ]
    if record.verdict.traceback:
        tail = record.verdict.traceback.rstrip().splitlines()[-TRACEBACK_LINES:]
        lines += ["planner traceback:", *("  " + line for line in tail)]
    return "\n".join(lines)


def failure_message(result: Result, rerun: str | None = None) -> str:
    """Why the campaign failed. ``rerun`` says how to repeat it (the caller knows how it was run)."""
    failures = result.failures
    if not failures:
        return summary(result)
    if rerun is None:
        rerun = f"falsify(planner, budget={result.settings.budget:g}, seed={result.seed}, ...) with the same settings"
    if len(failures) == 1:
        head = f"DRT campaign falsified the planner after {_count(len(result.history), 'scenario')}."
        shown = failures[0]
    else:
        counts = ", ".join(f"{kind}: {count}" for kind, count in sorted(result.failure_counts.items()))
        shown = min(failures, key=lambda record: (record.quality, record.iteration))
        head = (
            f"DRT campaign found {len(failures)} failing scenarios in {len(result.history)} ({counts});"
            f" the worst, iteration {shown.iteration}, is shown."
        )
    parts = [head, describe(shown, result, rerun)]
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
