"""A campaign as plain data: what :meth:`pytest_drt.Result.to_dict` gives, the report shows, the
JSON report writes and the failure message, the summary table and JUnit render (through
:mod:`pytest_drt.wording`). Built once per campaign, in the engine; its schema is
``report/schema.json`` (``$defs/campaign``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .kinds import KIND
from .oracle import Verdict
from .records import Confirmation, Reproduction, ScenarioRecord, rate_dict
from .runner import TEXT_CHARACTERS, cap_text
from .scenario import Workspace
from .wording import MACHINE_SPEED, end_cell_note, regression_line

if TYPE_CHECKING:
    from .result import Result

PROFILE_SNAPSHOTS = (0.0, 0.25, 0.5, 0.75)
"""Fractions of the campaign at which the profile is kept, besides the final one."""
TEXT_CAP = TEXT_CHARACTERS
"""At most this many characters (about 20 kB) of any text that comes from the planner or the
verdicts (a verdict's detail, which quotes the planner's exception) in the report data: a longer
text keeps its head and its tail around a marker saying how much was cut (:func:`cap_text`)."""
PATH_POINTS = 2_000
"""At most this many points of a path are kept in the report data, which is for drawing only: a
longer path keeps its first and last points, the points the verdict names (a collision's segment,
a point out of bounds) and evenly spaced points between (:func:`drawn_path`). The engine's records,
and every verdict, use the whole path."""
FAILURE_DETAIL = 1_000
"""At most this many characters of a verdict's detail in the list of every failure (``failures``),
which may hold thousands of entries; the drawn scenarios keep :data:`TEXT_CAP`."""


def finite(value: float | None) -> float | None:
    """JSON has no infinity: an infinite number (a budget of math.inf, say) becomes null."""
    return None if value is None or not math.isfinite(value) else value


def named_index(verdict: Verdict) -> int | None:
    """The point index a verdict names: a collision's segment, the first point out of bounds; else None."""
    return verdict.segment if verdict.segment is not None else verdict.point


def drawn_path(path: np.ndarray, kind: str, index: int | None = None, limit: int = PATH_POINTS) -> np.ndarray:
    """``path`` (k, 2) itself when it has at most ``limit`` points; else at most ``limit`` (at
    least 4) of its points, in order: the first and the last, those the verdict of ``kind`` names
    by ``index`` (:func:`named_index`, see ``VerdictKind.kept_points``) and evenly spaced ones. ``path``
    itself is never changed."""
    count = len(path)
    if count <= limit:
        return path
    kept = {0, count - 1}
    offsets = KIND[kind].kept_points
    if index is not None:
        kept.update(index + offset for offset in offsets if 0 <= index + offset < count)
    # distinct (their step is more than 1) and holding the first and the last: at most limit in all
    spaced = np.linspace(0, count - 1, max(limit - len(kept) + 2, 2)).round().astype(int)
    indices: np.ndarray = np.union1d(np.fromiter(kept, dtype=int), spaced)
    thinned: np.ndarray = path[indices]
    return thinned


def collision_data(record: ScenarioRecord) -> dict[str, Any] | None:
    """For a collision: the offending segment's index and its two points (of the whole path, as the
    oracle judged it) and the cell whose circle it enters; None for any other verdict."""
    path = record.path
    verdict = record.verdict
    segment, cell = verdict.segment, verdict.cell
    if record.kind != "collision" or path is None or segment is None or cell is None:
        return None
    if not 0 <= segment < len(path) - 1:
        return None
    deepest = verdict.deepest
    return {
        "segment": segment,
        "cell": list(cell),
        "points": path[segment : segment + 2].tolist(),
        "colliding": verdict.colliding,
        "deepest": None
        if deepest is None
        else {
            "segment": deepest[0],
            "cell": list(deepest[1]),
            "depth": deepest[2],
            "points": path[deepest[0] : deepest[0] + 2].tolist(),
        },
    }


def scenario_data(record: ScenarioRecord) -> dict[str, Any]:
    """One scenario in full, for drawing it: obstacle cells and the planner's path. The verdict's
    detail, the planner's traceback and output are capped (:data:`TEXT_CAP`) and a long path
    thinned out (:data:`PATH_POINTS`); ``path_points`` is the path's own number of points (null
    without a path)."""
    path = record.path
    verdict = record.verdict
    detail = verdict.detail
    output = record.trials[record.lead].output
    return {
        "iteration": record.iteration,
        "origin": record.origin,
        "saved_kind": record.saved_kind,
        "chain": record.chain,
        "seed": record.seed,
        "lead_seed": record.lead_seed,
        "scenario_seed": record.scenario_seed,
        "kind": record.kind,
        "length": record.length,
        "optimum": verdict.optimum,
        "ratio": record.ratio,
        "detail": cap_text(detail),
        "traceback": None if not verdict.traceback else cap_text(verdict.traceback),
        "output": cap_text(output) if output else None,
        "collision": collision_data(record),
        "obstacles": [list(cell) for cell in record.cells],
        "path": None if path is None else drawn_path(path, record.kind, named_index(verdict)).tolist(),
        "path_points": None if path is None else len(path),
        "failed": record.failed,
        "trials": [
            {"seed": trial.seed, "status": trial.status, "kind": trial.kind, "length": trial.length}
            for trial in record.trials
        ],
        "rate": rate_dict(record.failing_trials, len(record.trials)) if verdict.failed else None,
    }


def worst_ratio(records: Sequence[ScenarioRecord]) -> float | None:
    """The largest :attr:`~pytest_drt.records.ScenarioRecord.ratio` among ``records``; None when
    none has one (no ``ratio`` or ``quality="ratio"`` asked for the optimum)."""
    ratios = [ratio for record in records if (ratio := record.ratio) is not None]
    return max(ratios) if ratios else None


def failure_entry(record: ScenarioRecord, waived: bool) -> dict[str, Any]:
    """One failing scenario in the list of every failure: where, what, its layout and seed, why
    (cut to :data:`FAILURE_DETAIL`), its failing trials, whether ``min_fail_rate`` waived it, and its
    path (thinned for drawing, :data:`PATH_POINTS`, with its own number of points), so a failure
    that was not shrunk can be checked again from the report."""
    path = record.path
    return {
        "iteration": record.iteration,
        "origin": record.origin,
        "chain": record.chain,
        "kind": record.kind,
        "length": record.length,
        "ratio": record.ratio,
        "depth": record.deepest_depth,
        "obstacles": [list(cell) for cell in record.cells],
        "seed": record.seed,
        "detail": cap_text(record.verdict.detail, FAILURE_DETAIL),
        "rate": rate_dict(record.failing_trials, len(record.trials)),
        "waived": waived,
        "path": None if path is None else drawn_path(path, record.kind, named_index(record.verdict)).tolist(),
        "path_points": None if path is None else len(path),
    }


ScenarioData = Callable[[ScenarioRecord], dict[str, Any]]
"""How a record becomes its :func:`scenario_data` (within :func:`campaign_data`: once per record)."""


def minimal_data(
    reproduction: Reproduction, settings: Mapping[str, Any], scenario: ScenarioData = scenario_data
) -> dict[str, Any]:
    """A reproduction's minimal layout (it has one) as plain data; ``settings``: the campaign's,
    as plain data."""
    minimal = reproduction.minimal
    assert minimal is not None
    data = scenario(minimal.record)
    return {
        **data,
        "original_obstacles": minimal.original_obstacles,
        "calls": minimal.calls,
        "seconds": minimal.seconds,
        "bound": minimal.bound,
        "one_minimal": minimal.one_minimal,
        "inherited": minimal.inherited,
        "note": MACHINE_SPEED if minimal.bound == "shrink_time" else None,
        "end_cell_note": _end_cell_note(data, settings, reproduction.confirmation),
    }


def _end_cell_note(
    minimal: Mapping[str, Any], settings: Mapping[str, Any], confirmation: Confirmation | None
) -> str | None:
    """:func:`~pytest_drt.wording.end_cell_note` for a ``no_path`` or ``error`` minimal layout (a grid
    library may raise for a blocked start) that failed on every seed it was confirmed with: a
    blocked end cell fails every time. One that passed on some seed (a ``budget`` or ``suboptimal``
    one too) gets the sampling planner's note: the narrow gap by that end (user trial 16)."""
    every = confirmation is None or (
        confirmation.failures == confirmation.runs and confirmation.own in (None, confirmation.kind)
    )
    if every and minimal["kind"] in ("no_path", "error"):
        return end_cell_note(minimal["obstacles"], settings)
    if not every and minimal["kind"] in ("no_path", "error", "budget", "suboptimal"):
        return end_cell_note(minimal["obstacles"], settings, sampled=True)
    return None


def reproduction_data(
    reproduction: Reproduction, settings: Mapping[str, Any], scenario: ScenarioData = scenario_data
) -> dict[str, Any]:
    """A failure, its minimal layout, its confirmation and the line that replays it."""
    layout = reproduction.layout
    confirmation = reproduction.confirmation
    return {
        "kind": reproduction.kind,
        "failure": scenario(reproduction.failure),
        "minimal": None if reproduction.minimal is None else minimal_data(reproduction, settings, scenario),
        "screening": None if reproduction.screening is None else reproduction.screening.to_dict(),
        "confirmation": None if confirmation is None else confirmation.to_dict(),
        "obstacles": [list(cell) for cell in layout.cells],
        "seed": layout.seed,
        "regression": regression_line(layout.cells, layout.seed),
        "waived": reproduction.waived,
        "lost_rate": reproduction.lost_rate,
    }


OPTIMUM_CELLS = 1_600
"""The report draws a failure's shortest path on grids of at most this many cells (40 x 40), or
when its verdict computed it anyway (``ratio``, ``quality="ratio"``, a planner that found no path)."""


def with_optimum(data: dict[str, Any], record: ScenarioRecord, workspace: Workspace) -> None:
    """Give a failure's drawn scenario the layout's shortest path for the robot (``optimum_path``,
    thinned like the planner's, and ``optimum``): the report draws it on the failure's map. Computed
    here, for the failures a report shows, when the verdict did not need it."""
    if "optimum_path" in data:
        return
    rows, cols = workspace.grid
    if rows * cols > OPTIMUM_CELLS and data["optimum"] is None:  # too dear for a drawing
        data["optimum_path"] = None
        return
    best = workspace.scenario(record.matrix, record.seed).shortest_path()
    data["optimum_path"] = None if best is None else drawn_path(np.asarray(best.points), "ok").tolist()
    if best is not None and data["optimum"] is None:
        data["optimum"] = best.length
        data["ratio"] = None if not data["length"] else data["length"] / best.length


def longest(records: tuple[ScenarioRecord, ...]) -> ScenarioRecord | None:
    """The scenario with the longest path (the paper's worst case, measured by length only); the
    earliest among equals. The campaign's ``worst`` is :attr:`Result.worst`, of lowest quality."""
    measured = [record for record in records if record.length is not None]
    return max(measured, key=lambda record: (record.length, -record.iteration)) if measured else None


def profile_snapshots(result: Result) -> list[dict[str, Any]]:
    """X at a few points of the campaign (the kept profile at or before each fraction of its
    scenarios) and at its end; none for a strategy without a profile."""
    if result.profile is None:
        return []
    kept = [(record.iteration, record.profile) for record in result.history if record.profile is not None]
    picked: dict[int, Any] = {}
    for fraction in PROFILE_SNAPSHOTS:
        if kept:
            at = result.history[min(int(fraction * len(result.history)), len(result.history) - 1)].iteration
            iteration, profile = max((entry for entry in kept if entry[0] <= at), key=lambda entry: entry[0])
            picked[iteration] = profile.tolist()
    snapshots = [{"iteration": iteration, "profile": profile} for iteration, profile in sorted(picked.items())]
    snapshots.append({"iteration": None, "profile": result.profile.tolist()})
    return snapshots


def campaign_data(result: Result, role: str = "main", rerun: str | None = None) -> dict[str, Any]:
    """A campaign as the report needs it, labelled by its strategy's name. ``role`` is ``"main"``
    (the test's own campaign) or ``"comparison"`` (the ``--drt-compare=random`` campaign beside it).
    ``rerun`` is the command that repeats the campaign, when the caller knows it (the pytest
    fixture does; for :func:`pytest_drt.falsify` it stays None).

    ``worst`` is the scenario of lowest quality (:attr:`Result.worst`: a failure without a length
    score counts worst), ``longest`` the one with the longest path; ``failures`` lists every failing
    scenario, replays included, in the order they ran. A record shown in several places (the
    failure is often the first failure, the worst scenario and the longest path too) is serialised
    once, its dict shared."""
    drawn: dict[int, dict[str, Any]] = {}

    def scenario(record: ScenarioRecord) -> dict[str, Any]:
        data = drawn.get(id(record))
        if data is None:
            data = drawn[id(record)] = scenario_data(record)
        return data

    settings = result.settings
    workspace = Workspace.from_settings(settings)
    failure = result.failure
    reported = result.reproduction  # the failure's: its minimal is the result's
    long = longest(result.history)
    worst = result.worst
    first_failure = result.first_failure
    waived = result.waived_ids
    shown = [failure]  # the reported minimal is among the reproductions
    for reproduction in result.reproductions:
        shown += [reproduction.failure, reproduction.minimal.record if reproduction.minimal is not None else None]
    for record in shown:
        if record is not None:
            with_optimum(scenario(record), record, workspace)
    plain = {key: finite(v) if isinstance(v, float) else v for key, v in settings.to_dict().items()}
    reproductions = [reproduction_data(reproduction, plain, scenario) for reproduction in result.reproductions]
    minimal = next(  # the reported reproduction's, the same dict
        (
            data["minimal"]
            for reproduction, data in zip(result.reproductions, reproductions)
            if reproduction is reported
        ),
        None,
    )
    return {
        "label": settings.strategy,
        "role": role,
        "strategy": settings.strategy,
        "seed": result.seed,
        "rerun": rerun,
        "settings": plain,
        "geometry": {
            "region": list(settings.region),
            "grid": list(settings.grid),
            "radius": workspace.radius,
            "start": list(settings.start),
            "goal": list(settings.goal),
            "straight_line": math.dist(settings.start, settings.goal),
        },
        "passed": result.passed,
        "interrupted": result.interrupted,
        "planner_randomness": result.planner_randomness,
        "stopped": result.stopped,
        "scenarios": len(result.history),
        "failure_counts": result.failure_counts,
        "accepted_counts": result.accepted_counts,
        "unsolvable": sum(record.kind == "unsolvable" for record in result.replays + result.history),
        "seconds": result.seconds,
        "planner_seconds": result.planner_seconds,
        "plugin_seconds": max(result.seconds - result.planner_seconds, 0.0),
        "lengths": [record.length for record in result.history],
        "ratios": [record.ratio for record in result.history],
        "worst_ratio": worst_ratio(result.replays + result.history),
        "kinds": [record.kind for record in result.history],
        "obstacle_counts": [record.obstacle_count for record in result.history],
        "replays": [scenario(record) for record in result.replays],
        "longest": None if long is None else scenario(long),
        "worst": None if worst is None else scenario(worst),
        "failure": None if failure is None else scenario(failure),
        "first_failure": None if first_failure is None else scenario(first_failure),
        "minimal": minimal,
        "failures": [failure_entry(record, id(record) in waived) for record in result.failures],
        "reproductions": reproductions,
        "profiles": profile_snapshots(result),
    }
