"""The report's data: campaigns as plain JSON-ready dicts, and the session document around them.

This is what travels from pytest-xdist workers to the controller (as a JSON string on each test
report) and what ``--drt-report-json`` writes. The schema is ``schema.json`` next to this file;
``SCHEMA_VERSION`` changes whenever a field changes meaning or goes away.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from ..message import MACHINE_SPEED, regression_line
from ..records import Minimal, Reproduction, ScenarioRecord, rate_dict
from ..result import Result
from ..runner import TEXT_CHARACTERS, cap_text
from ..scenario import Workspace
from ..stats import vargha_delaney_a12

SCHEMA_ID = "pytest-drt report"
SCHEMA_VERSION = 3
"""Version 2 added trials and failure rates per scenario, the campaign's reproductions with their
confirmation, flaky and waived labels, accepted verdict counts, and their settings; version 3 adds
the verdict kinds ``crash`` and ``timeout``, ``path_points``, ``stopped`` and the isolation settings
(the schema's description lists it all)."""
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
_NAMED_POINTS = {
    "collision": (re.compile(r"segment (\d+) "), (0, 1)),
    "bounds": (re.compile(r"point (\d+) "), (0,)),
}
"""For a verdict kind, how its detail names a point index (the oracle's wording) and the offsets
from it of the points to keep: a collision's segment i runs from point i to point i + 1."""


def finite(value: float | None) -> float | None:
    """JSON has no infinity: an infinite number (a budget of math.inf, say) becomes null."""
    return None if value is None or not math.isfinite(value) else value


def drawn_path(path: np.ndarray, kind: str, detail: str, limit: int = PATH_POINTS) -> np.ndarray:
    """``path`` (k, 2) itself when it has at most ``limit`` points; else at most ``limit`` (at
    least 4) of its points, in order: the first and the last, those the verdict's detail names
    (see ``_NAMED_POINTS``) and evenly spaced ones. ``path`` itself is never changed."""
    count = len(path)
    if count <= limit:
        return path
    kept = {0, count - 1}
    named = _NAMED_POINTS.get(kind)
    if named is not None:
        pattern, offsets = named
        found = pattern.match(detail)
        if found is not None:
            index = int(found.group(1))
            kept.update(index + offset for offset in offsets if 0 <= index + offset < count)
    # distinct (their step is more than 1) and holding the first and the last: at most limit in all
    spaced = np.linspace(0, count - 1, max(limit - len(kept) + 2, 2)).round().astype(int)
    indices: np.ndarray = np.union1d(np.fromiter(kept, dtype=int), spaced)
    thinned: np.ndarray = path[indices]
    return thinned


def scenario_data(record: ScenarioRecord) -> dict[str, Any]:
    """One scenario in full, for drawing it: obstacle cells and the planner's path. The verdict's
    detail is capped (:data:`TEXT_CAP`) and a long path thinned out (:data:`PATH_POINTS`);
    ``path_points`` is the path's own number of points (null without a path)."""
    path = record.path
    detail = record.verdict.detail
    return {
        "iteration": record.iteration,
        "origin": record.origin,
        "seed": record.seed,
        "kind": record.kind,
        "length": record.length,
        "detail": cap_text(detail),
        "obstacles": [list(cell) for cell in record.cells],
        "path": None if path is None else drawn_path(path, record.kind, detail).tolist(),
        "path_points": None if path is None else len(path),
        "failed": record.failed,
        "trials": [
            {"seed": trial.seed, "status": trial.status, "kind": trial.kind, "length": trial.length}
            for trial in record.trials
        ],
        "rate": rate_dict(record.failing_trials, len(record.trials)) if record.verdict.failed else None,
    }


def minimal_data(minimal: Minimal) -> dict[str, Any]:
    return {
        **scenario_data(minimal.record),
        "original_obstacles": minimal.original_obstacles,
        "calls": minimal.calls,
        "bound": minimal.bound,
        "one_minimal": minimal.one_minimal,
        "inherited": minimal.inherited,
        "note": MACHINE_SPEED if minimal.bound == "shrink_time" else None,
    }


def reproduction_data(reproduction: Reproduction) -> dict[str, Any]:
    """A failure, its minimal layout, its confirmation and the line that replays it."""
    layout = reproduction.layout
    confirmation = reproduction.confirmation
    return {
        "kind": reproduction.kind,
        "failure": scenario_data(reproduction.failure),
        "minimal": None if reproduction.minimal is None else minimal_data(reproduction.minimal),
        "screening": None if reproduction.screening is None else reproduction.screening.to_dict(),
        "confirmation": None if confirmation is None else confirmation.to_dict(),
        "obstacles": [list(cell) for cell in layout.cells],
        "seed": layout.seed,
        "regression": regression_line(layout.cells, layout.seed),
        "waived": reproduction.waived,
    }


def longest(records: tuple[ScenarioRecord, ...]) -> ScenarioRecord | None:
    """The scenario with the longest path (the paper's worst case); the earliest among equals."""
    measured = [record for record in records if record.length is not None]
    return max(measured, key=lambda record: (record.length, -record.iteration)) if measured else None


def profile_snapshots(result: Result) -> list[dict[str, Any]]:
    """X at a few points of the campaign (the kept profile at or before each fraction of its
    scenarios) and at its end; none for a strategy without a profile."""
    if result.profile is None:
        return []
    kept = [record for record in result.history if record.profile is not None]
    picked: dict[int, Any] = {}
    for fraction in PROFILE_SNAPSHOTS:
        if kept:
            at = result.history[min(int(fraction * len(result.history)), len(result.history) - 1)].iteration
            record = max((record for record in kept if record.iteration <= at), key=lambda r: r.iteration)
            if record.profile is not None:
                picked[record.iteration] = record.profile.tolist()
    snapshots = [{"iteration": iteration, "profile": profile} for iteration, profile in sorted(picked.items())]
    snapshots.append({"iteration": None, "profile": result.profile.tolist()})
    return snapshots


def campaign_data(result: Result, role: str = "main") -> dict[str, Any]:
    """A campaign as the report needs it, labelled by its strategy's name. ``role`` is ``"main"``
    (the test's own campaign) or ``"comparison"`` (the ``--drt-compare=random`` campaign beside it)."""
    settings = result.settings
    workspace = Workspace.from_settings(settings)
    failure = result.failure
    minimal = result.minimal
    worst = longest(result.history)
    return {
        "label": settings.strategy,
        "role": role,
        "strategy": settings.strategy,
        "seed": result.seed,
        "settings": {key: finite(v) if isinstance(v, float) else v for key, v in settings.to_dict().items()},
        "geometry": {
            "region": list(settings.region),
            "grid": list(settings.grid),
            "radius": workspace.radius,
            "start": list(settings.start),
            "goal": list(settings.goal),
        },
        "passed": result.passed,
        "interrupted": result.interrupted,
        "stopped": result.stopped,
        "scenarios": len(result.history),
        "failure_counts": result.failure_counts,
        "accepted_counts": result.accepted_counts,
        "seconds": result.seconds,
        "planner_seconds": result.planner_seconds,
        "plugin_seconds": max(result.seconds - result.planner_seconds, 0.0),
        "lengths": [record.length for record in result.history],
        "kinds": [record.kind for record in result.history],
        "obstacle_counts": [record.obstacle_count for record in result.history],
        "replays": [scenario_data(record) for record in result.replays],
        "worst": None if worst is None else scenario_data(worst),
        "failure": None if failure is None else scenario_data(failure),
        "first_failure": None if result.first_failure is None else scenario_data(result.first_failure),
        "minimal": None if minimal is None else minimal_data(minimal),
        "reproductions": [reproduction_data(reproduction) for reproduction in result.reproductions],
        "profiles": profile_snapshots(result),
    }


def lengths_of(campaign: dict[str, Any]) -> list[float]:
    return [length for length in campaign["lengths"] if length is not None]


def worst_length(campaign: dict[str, Any]) -> float | None:
    lengths = lengths_of(campaign)
    return max(lengths) if lengths else None


def comparison(campaigns: list[dict[str, Any]]) -> dict[str, Any] | None:
    """A12 of DRT's path lengths over random testing's, when both ran (``--drt-compare=random``);
    also of the worst lengths when several campaign pairs ran."""
    drt = [c for c in campaigns if c["role"] == "main"]
    random = [c for c in campaigns if c["role"] == "comparison"]
    drt_lengths = [length for c in drt for length in lengths_of(c)]
    random_lengths = [length for c in random for length in lengths_of(c)]
    if not drt_lengths or not random_lengths:
        return None
    drt_worst = [w for w in map(worst_length, drt) if w is not None]
    random_worst = [w for w in map(worst_length, random) if w is not None]
    several = len(drt_worst) > 1 and len(random_worst) > 1
    return {
        "a12_lengths": vargha_delaney_a12(drt_lengths, random_lengths),
        "a12_worst": vargha_delaney_a12(drt_worst, random_worst) if several else None,
        "campaigns": [len(drt), len(random)],
    }


def report_entry(nodeid: str, outcome: str, duration: float, campaigns: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "nodeid": nodeid,
        "outcome": outcome,
        "duration": duration,
        "campaigns": campaigns,
        "comparison": comparison(campaigns),
    }


def document(tests: list[dict[str, Any]], base_seed: int, interrupted: bool) -> dict[str, Any]:
    """The whole report: every drt test, in node id order, and the session-wide comparison."""
    ordered = sorted(tests, key=lambda test: test["nodeid"])
    from .. import __version__

    return {
        "schema": SCHEMA_ID,
        "version": SCHEMA_VERSION,
        "pytest_drt": __version__,
        "base_seed": base_seed,
        "interrupted": interrupted,
        "tests": ordered,
        "comparison": comparison([campaign for test in ordered for campaign in test["campaigns"]]),
    }
