"""Minimal reproductions: shrink a failing obstacle layout to a 1-minimal one.

Delta debugging (Zeller's ddmin) over the obstacle cells, then one-by-one passes until removing
any single remaining obstacle makes the layout stop failing. A candidate layout "still fails"
when, planned with each of the ``shrink_seeds`` seeds (the first is the failing trial's own seed),
it gives the original verdict kind on at least ``needed`` of them (for ``error``, raised from the
same place: :attr:`~pytest_drt.oracle.Verdict.origin`). Each seed is one planner call;
verdicts are cached by layout, and ``max_calls`` / ``max_seconds`` bound the work.

ddmin asks one question, "which of these candidates, first in their order, still fails?"
(:meth:`Shrinker.first_failing`), so that a runner can later answer it for a whole round at once
without changing the outcome.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

from .records import Minimal, ScenarioRecord
from .runner import Call, Runner
from .scenario import Cell, Scenario, Workspace
from .seeds import shrink_seed
from .verdicts import Judge

Layout = tuple[Cell, ...]
FirstFailing = Callable[[Sequence[Layout]], "int | None"]
"""Given candidate layouts in order, the index of the first that still fails, or None."""


def plan_layout(
    runner: Runner,
    judge: Judge,
    scenario: Scenario,
    iteration: int,
    origin: str,
    seeds: int,
    kind: str | None,
    needed: int,
) -> ScenarioRecord:
    """Plan a layout the way shrinking does: with the ``seeds`` shrink seeds derived from
    ``scenario.seed``; it fails when at least ``needed`` of them give ``kind`` (None: any kind in
    ``fail_on``). Replayed layouts are planned this way too, so a regression line replays what
    shrinking saw."""
    return plan_layouts(runner, judge, [scenario], iteration, origin, seeds, kind, needed)[0]


def plan_layouts(
    runner: Runner,
    judge: Judge,
    scenarios: Sequence[Scenario],
    iteration: int,
    origin: str,
    seeds: int,
    kind: str | None,
    needed: int,
    raised: str | None = None,
) -> list[ScenarioRecord]:
    """:func:`plan_layout` for several layouts, as one batch of runner calls (``raised``: for an
    ``error``, the :attr:`~pytest_drt.oracle.Verdict.origin` a trial must raise from to count)."""
    calls = [Call(scenario, shrink_seed(scenario.seed, index)) for scenario in scenarios for index in range(seeds)]
    trials = runner.run(calls)
    return [
        judge.layout(
            scenario,
            trials[k * seeds : (k + 1) * seeds],
            iteration,
            origin,
            base_seed=scenario.seed,
            kind=kind,
            needed=needed,
            raised=raised,
        )
        for k, scenario in enumerate(scenarios)
    ]


class ShrinkBound(Exception):
    """A bound on shrinking was hit; ``name`` says which."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.name = name


class Shrinker:
    """Shrinks one failure. ``best`` always holds the smallest failing record found so far,
    so an interrupted shrink still has something to show."""

    def __init__(
        self,
        workspace: Workspace,
        failure: ScenarioRecord,
        runner: Runner,
        judge: Judge,
        *,
        seeds: int = 1,
        needed: int = 1,
        max_calls: int,
        max_seconds: float,
        deadline: float = math.inf,
        tick: Callable[[], None] | None = None,
    ) -> None:
        self.workspace = workspace
        self.failure = failure
        self.runner = runner
        self.judge = judge
        self.seed_count = seeds
        """How many shrink seeds every candidate is planned with (:func:`plan_layouts`), the
        failure's replay seed first: a candidate costs that many calls."""
        self.needed = needed
        self.max_calls = max_calls
        self.max_seconds = max_seconds
        self.deadline = deadline
        """perf_counter() time at which the campaign's ``max_time`` ends shrinking."""
        self.tick = tick
        self.best = failure
        self.calls = 0
        self.planner_seconds = 0.0
        self._records: dict[frozenset[Cell], ScenarioRecord] = {frozenset(failure.cells): failure}
        """The layouts planned so far (the failure's included) and their records: ``failed`` is
        whether the layout still fails."""
        self._charged: set[frozenset[Cell]] = {frozenset(failure.cells)}
        """Layouts the serial order has asked about: only those count as calls spent."""
        self.parallelism = runner.parallelism
        self._started = time.perf_counter()

    def fails(self, layout: Layout) -> bool:
        """Whether ``layout`` still fails like the original: ``seed_count`` planner calls the first
        time it is asked (cached after; planned ahead by :meth:`first_failing` with a pool)."""
        key = frozenset(layout)
        if key in self._charged:
            return self._records[key].failed
        if self.calls + self.seed_count > self.max_calls:
            raise ShrinkBound("shrink_calls")
        now = time.perf_counter()
        if now >= self.deadline:
            raise ShrinkBound("max_time")
        if now - self._started >= self.max_seconds:
            raise ShrinkBound("shrink_time")
        if key not in self._records:
            self._plan([layout])
        record = self._records[key]
        self._charged.add(key)
        self.calls += len(record.trials)
        still = record.failed
        if still and record.obstacle_count < self.best.obstacle_count:
            self.best = record
        if self.tick is not None:
            self.tick()
        return still

    def _plan(self, layouts: Sequence[Layout]) -> None:
        scenarios = [self.workspace.scenario(self.workspace.matrix(layout), self.failure.seed) for layout in layouts]
        planned = plan_layouts(
            self.runner,
            self.judge,
            scenarios,
            self.failure.iteration,
            "shrink",
            self.seed_count,
            self.failure.kind,
            self.needed,
            self.failure.verdict.origin,  # an error from elsewhere is another failure (Hypothesis's rule)
        )
        for layout, record in zip(layouts, planned):
            self._records[frozenset(layout)] = record
            self.planner_seconds += record.planner_seconds

    def first_failing(self, candidates: Sequence[Layout]) -> int | None:
        """The index of the first candidate that still fails, in order. With a runner that makes
        several calls at once, the round's new candidates are planned together first (as many as
        ``shrink_calls`` leaves room for); the answer, the calls counted and the bounds are those
        of the serial order, so the minimal layout is the same."""
        if self.parallelism > 1:
            fresh = list(
                dict.fromkeys(frozenset(layout) for layout in candidates if frozenset(layout) not in self._records)
            )
            room = max(0, (self.max_calls - self.calls) // max(1, self.seed_count))
            ahead = [tuple(sorted(key)) for key in fresh[:room]]
            if len(ahead) > 1:
                self._plan(ahead)
        return next((index for index, layout in enumerate(candidates) if self.fails(layout)), None)

    def shrink(self) -> Minimal:
        bound = None
        try:
            layout = self.failure.cells
            if layout and self.fails(()):
                layout = ()
            layout = ddmin(layout, self.first_failing)
            layout = one_by_one(layout, self.first_failing)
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


def ddmin(layout: Layout, first_failing: FirstFailing) -> Layout:
    """Zeller's ddmin: a failing subset of ``layout`` (which fails) that no chunk removal shrinks."""
    chunks = 2
    while len(layout) >= 2:
        parts = _split(layout, chunks)
        found = first_failing(parts)
        if found is not None:
            layout, chunks = parts[found], 2
            continue
        if chunks > 2:
            complements = [tuple(cell for cell in layout if cell not in part) for part in parts]
            found = first_failing(complements)
            if found is not None:
                layout, chunks = complements[found], max(chunks - 1, 2)
                continue
        if chunks >= len(layout):
            break
        chunks = min(len(layout), 2 * chunks)
    return layout


def one_by_one(layout: Layout, first_failing: FirstFailing) -> Layout:
    """Remove single obstacles while the layout keeps failing, until none can go: 1-minimal.

    A pass tries the removals in the layout's order, going on after each one that still fails; a
    pass without removals has tried every removal on the final layout.
    """
    start, changed = 0, False
    while True:
        removals = [layout[:index] + layout[index + 1 :] for index in range(start, len(layout))]
        found = first_failing(removals) if removals else None
        if found is None:
            if not changed:
                return layout
            start, changed = 0, False
            continue
        layout, start, changed = removals[found], start + found, True


def predicate_of(fails: Callable[[Layout], bool]) -> FirstFailing:
    """A ``first_failing`` question answered one candidate at a time by ``fails``."""

    def first_failing(candidates: Sequence[Layout]) -> int | None:
        return next((index for index, layout in enumerate(candidates) if fails(layout)), None)

    return first_failing


def _split(layout: Layout, chunks: int) -> list[Layout]:
    size, extra = divmod(len(layout), chunks)
    parts, start = [], 0
    for index in range(chunks):
        end = start + size + (1 if index < extra else 0)
        parts.append(layout[start:end])
        start = end
    return [part for part in parts if part]
