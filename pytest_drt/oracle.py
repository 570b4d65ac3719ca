"""The path oracle: one verdict per planner answer, checked in a documented order.

``error`` (the planner raised), ``no_path`` (None or empty), ``invalid`` (not a finite k x 2 array
of numbers, k >= 2), ``endpoints`` (first or last point further than the tolerance from start or
goal), ``bounds`` (a point outside the region), ``collision`` (a segment passes strictly closer
than r to an obstacle's centre: exact segment-to-point distance), ``budget`` (length > budget),
otherwise ``ok``. The first that applies is the verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np

from .kinds import SCORED_KINDS, VERDICT_KINDS
from .scenario import Scenario

__all__ = ["SCORED_KINDS", "VERDICT_KINDS", "Verdict", "examine", "judge", "path_length"]


@dataclass(frozen=True)
class Verdict:
    """What the oracle says of one planner answer."""

    kind: str
    length: float | None = None
    """Polyline length, whenever the answer was a well-formed path."""
    detail: str = ""
    """One line saying why, for messages."""
    traceback: str | None = None
    """The planner's traceback for ``error``."""

    @property
    def failed(self) -> bool:
        return self.kind != "ok"

    @property
    def quality(self) -> float:
        """Q = 1/length for ``ok`` and ``budget``; 0 for every other verdict."""
        if self.kind not in SCORED_KINDS or self.length is None:
            return 0.0
        return math.inf if self.length == 0 else 1.0 / self.length

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "length": self.length, "detail": self.detail, "traceback": self.traceback}


def as_points(path: Any) -> tuple[np.ndarray | None, str]:
    """The planner's answer as a float array (k, 2), or None and the reason it is not one."""
    if not isinstance(path, np.ndarray):
        try:
            path = list(path)
        except Exception as exc:  # not iterable, or iterating it failed
            return None, f"expected a sequence of (x, y) points, got {type(path).__name__} ({exc})"
    try:
        points = np.asarray(path)
        if points.dtype == object:
            if not all(isinstance(v, Real) and not isinstance(v, bool) for v in points.ravel()):
                return None, "points must hold numbers"
        elif points.dtype.kind not in "iuf":
            return None, f"points must hold numbers, got dtype {points.dtype}"
        if points.ndim != 2 or points.shape[1] != 2:
            return None, f"expected k x 2 coordinates, got shape {points.shape}"
        if points.shape[0] < 2:
            return None, f"a path needs at least 2 points, got {points.shape[0]}"
        points = points.astype(float)
    except Exception as exc:  # ragged nesting, overflowing numbers, odd objects
        return None, f"not an array of points ({type(exc).__name__}: {exc})"
    if not np.isfinite(points).all():
        row = int(np.nonzero(~np.isfinite(points).all(axis=1))[0][0])
        return None, f"point {row} is not finite: {points[row].tolist()}"
    return points, ""


def is_empty(path: Any) -> bool:
    """True for None and for answers of length 0 (an empty list or array: no path found)."""
    if path is None:
        return True
    try:
        return len(path) == 0
    except Exception:  # no length: judged as a path
        return False


def path_length(points: np.ndarray) -> float:
    """Length of the polyline through ``points`` (k, 2)."""
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def first_collision(points: np.ndarray, scenario: Scenario) -> tuple[int, tuple[int, int]] | None:
    """(segment index, obstacle cell) of the first segment passing strictly closer than r to a centre."""
    centres = scenario.workspace.centres[scenario.matrix]  # (n, 2), cells in row-major order
    if not len(centres):
        return None
    starts = points[:-1, None, :]
    steps = (points[1:] - points[:-1])[:, None, :]
    length2 = (steps**2).sum(axis=-1)
    offsets = centres[None, :, :] - starts
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(length2 > 0, (offsets * steps).sum(axis=-1) / length2, 0.0)
    t = np.clip(t, 0.0, 1.0)
    gaps = offsets - t[..., None] * steps
    hits = (gaps**2).sum(axis=-1) < scenario.radius**2
    if not hits.any():
        return None
    segment, obstacle = np.argwhere(hits)[0]
    i, j = np.argwhere(scenario.matrix)[obstacle]
    return int(segment), (int(i), int(j))


def judge(path: Any, scenario: Scenario, budget: float, *, traceback: str | None = None) -> Verdict:
    """The verdict on ``path`` (the planner's answer) for ``scenario`` under ``budget``.

    Pass ``traceback`` when the planner raised instead of answering.
    """
    return examine(path, scenario, budget, traceback=traceback)[0]


def examine(
    path: Any, scenario: Scenario, budget: float, *, traceback: str | None = None
) -> tuple[Verdict, np.ndarray | None]:
    """Like :func:`judge`, also returning the path as a float array (k, 2) when it is well formed."""
    if traceback is not None:
        last = traceback.strip().splitlines()[-1] if traceback.strip() else "exception"
        return Verdict("error", detail=f"the planner raised {last}", traceback=traceback), None
    if is_empty(path):
        return Verdict("no_path", detail="the planner found no path"), None
    points, reason = as_points(path)
    if points is None:
        return Verdict("invalid", detail=reason), None
    return _judge_points(points, scenario, budget), points


def _judge_points(points: np.ndarray, scenario: Scenario, budget: float) -> Verdict:
    length = path_length(points)
    tolerance = scenario.workspace.tolerance
    for end, name, index in ((scenario.start, "start", 0), (scenario.goal, "goal", -1)):
        miss = math.dist(points[index], end)
        if miss > tolerance:
            where = "first" if index == 0 else "last"
            return Verdict(
                "endpoints",
                length,
                f"the {where} point {_fmt(points[index])} is {miss:.6g} from the {name} {_fmt(end)}",
            )
    xmin, ymin, xmax, ymax = scenario.bounds
    outside = (
        (points[:, 0] < xmin - tolerance)
        | (points[:, 0] > xmax + tolerance)
        | (points[:, 1] < ymin - tolerance)
        | (points[:, 1] > ymax + tolerance)
    )
    if outside.any():
        row = int(np.argmax(outside))
        return Verdict("bounds", length, f"point {row} {_fmt(points[row])} lies outside the region {scenario.bounds}")
    hit = first_collision(points, scenario)
    if hit is not None:
        segment, cell = hit
        centre = scenario.workspace.centre(*cell)
        return Verdict(
            "collision",
            length,
            f"segment {segment} {_fmt(points[segment])} -> {_fmt(points[segment + 1])} enters the obstacle"
            f" of cell {cell} (centre {_fmt(centre)}, radius {scenario.radius:.4g})",
        )
    if length > budget:
        return Verdict("budget", length, f"path length {length:.4f} > budget {budget:g}")
    return Verdict("ok", length, f"path length {length:.4f} <= budget {budget:g}")


def _fmt(point: Any) -> str:
    return f"({float(point[0]):.4g}, {float(point[1]):.4g})"
