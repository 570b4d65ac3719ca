"""Minimal reproductions: shrink a failing obstacle layout to a 1-minimal one.

Delta debugging (Zeller's ddmin) over the obstacle cells, then one-by-one passes until removing
any single remaining obstacle makes the scenario stop failing. "Still failing" means the same
verdict kind with the same planner seed as the original failure. Each candidate is one planner
call; verdicts are cached by layout, and ``max_calls`` / ``max_seconds`` bound the work.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .result import ScenarioRecord
from .scenario import Cell, Workspace

Layout = tuple[Cell, ...]


@dataclass(frozen=True)
class Minimal:
    """The shrunk reproduction of a failure."""

    record: ScenarioRecord
    """The minimal layout's scenario and verdict."""
    original_obstacles: int
    calls: int
    """Planner calls spent shrinking (cache hits not counted)."""
    seconds: float
    planner_seconds: float
    """Time spent inside the planner while shrinking."""
    bound: str | None
    """``"shrink_calls"``, ``"shrink_time"`` or ``"interrupted"`` when shrinking stopped early, else None."""

    @property
    def one_minimal(self) -> bool:
        """True when shrinking finished: removing any single obstacle makes the scenario pass."""
        return self.bound is None

    @property
    def cells(self) -> Layout:
        return self.record.cells

    def to_dict(self) -> dict[str, Any]:
        return {
            "record": self.record.to_dict(),
            "obstacles": [list(cell) for cell in self.cells],
            "original_obstacles": self.original_obstacles,
            "calls": self.calls,
            "seconds": self.seconds,
            "planner_seconds": self.planner_seconds,
            "bound": self.bound,
            "one_minimal": self.one_minimal,
        }


class ShrinkBound(Exception):
    """A bound on shrinking was hit; ``name`` says which."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.name = name


Judge = Callable[[np.ndarray, int], ScenarioRecord]
"""Runs the planner on (matrix, seed) and returns the judged record: the planner seam."""


class Shrinker:
    """Shrinks one failure. ``best`` always holds the smallest failing record found so far,
    so an interrupted shrink still has something to show."""

    def __init__(
        self, workspace: Workspace, failure: ScenarioRecord, run: Judge, *, max_calls: int, max_seconds: float
    ) -> None:
        self.workspace = workspace
        self.failure = failure
        self.run = run
        self.max_calls = max_calls
        self.max_seconds = max_seconds
        self.best = failure
        self.calls = 0
        self.planner_seconds = 0.0
        self._verdicts: dict[frozenset[Cell], bool] = {frozenset(failure.cells): True}
        self._started = time.perf_counter()

    def fails(self, layout: Layout) -> bool:
        """Whether ``layout`` still fails like the original (cached; one planner call when new)."""
        key = frozenset(layout)
        if key in self._verdicts:
            return self._verdicts[key]
        if self.calls >= self.max_calls:
            raise ShrinkBound("shrink_calls")
        if time.perf_counter() - self._started >= self.max_seconds:
            raise ShrinkBound("shrink_time")
        self.calls += 1
        record = self.run(self.workspace.matrix(layout), self.failure.seed)
        self.planner_seconds += record.planner_seconds
        still = record.kind == self.failure.kind
        self._verdicts[key] = still
        if still and record.obstacle_count < self.best.obstacle_count:
            self.best = record
        return still

    def shrink(self) -> Minimal:
        bound = None
        try:
            layout = self.failure.cells
            if layout and self.fails(()):
                layout = ()
            layout = ddmin(layout, self.fails)
            layout = one_by_one(layout, self.fails)
        except ShrinkBound as hit:
            bound = hit.name
        return self.result(bound)

    def result(self, bound: str | None) -> Minimal:
        return Minimal(
            record=self.best,
            original_obstacles=self.failure.obstacle_count,
            calls=self.calls,
            seconds=time.perf_counter() - self._started,
            planner_seconds=self.planner_seconds,
            bound=bound,
        )


def ddmin(layout: Layout, fails: Callable[[Layout], bool]) -> Layout:
    """Zeller's ddmin: a failing subset of ``layout`` (which fails) that no chunk removal shrinks."""
    chunks = 2
    while len(layout) >= 2:
        parts = _split(layout, chunks)
        reduced = next((part for part in parts if fails(part)), None)
        if reduced is not None:
            layout, chunks = reduced, 2
            continue
        if chunks > 2:
            complements = (tuple(cell for cell in layout if cell not in part) for part in parts)
            reduced = next((rest for rest in complements if fails(rest)), None)
            if reduced is not None:
                layout, chunks = reduced, max(chunks - 1, 2)
                continue
        if chunks >= len(layout):
            break
        chunks = min(len(layout), 2 * chunks)
    return layout


def one_by_one(layout: Layout, fails: Callable[[Layout], bool]) -> Layout:
    """Remove single obstacles while the layout keeps failing, until none can go: 1-minimal."""
    changed = True
    while changed:  # a last pass without removals has tried every removal on the final layout
        changed = False
        for cell in tuple(layout):
            rest = tuple(other for other in layout if other != cell)
            if fails(rest):
                layout, changed = rest, True
    return layout


def _split(layout: Layout, chunks: int) -> list[Layout]:
    size, extra = divmod(len(layout), chunks)
    parts, start = [], 0
    for index in range(chunks):
        end = start + size + (1 if index < extra else 0)
        parts.append(layout[start:end])
        start = end
    return [part for part in parts if part]
