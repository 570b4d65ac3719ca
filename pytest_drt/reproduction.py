"""The reproduction pipeline: a failing scenario screened (with ``min_fail_rate``), shrunk to a
1-minimal layout, and confirmed with fresh seeds. Every planner call goes through the runner.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .kinds import FAILING_KINDS
from .progress import StopControl
from .records import Confirmation, Minimal, Reproduction, ScenarioRecord, TrialRecord
from .runner import Call, Runner
from .scenario import Example, Workspace
from .seeds import confirmation_seed
from .settings import Settings
from .shrink import Shrinker
from .verdicts import Judge

CONFIRM_BATCH = 8
"""Confirmation seeds handed to the runner at once (``max_time`` is checked between batches)."""

PROBE = 4
"""Confirmation's first batch, with the own seed: it and the first 3 fresh ones. When all of them
give the same path and verdict, and the own seed failed the same way again, the planner does not
depend on its seed and confirmation stops there. A saved failure replayed and inherited (not
shrunk again) has just been planned with its own seed: that replay stands for the own seed, and
the batch is 3 fresh ones. Without the own seed (screening) every fresh seed runs: fresh seeds
that agree with each other say nothing about the seed that failed."""


class Reproducer:
    """Reproduces a campaign's failures, one after the other, within its ``shrink_calls``."""

    def __init__(
        self,
        runner: Runner,
        judge: Judge,
        workspace: Workspace,
        settings: Settings,
        control: StopControl,
        tick: Callable[[str], None],
    ) -> None:
        self.runner = runner
        self.judge = judge
        self.workspace = workspace
        self.settings = settings
        self.control = control
        self.tick = tick
        """Called with ``"shrink"`` or ``"confirm"`` as the pipeline goes (progress, and stopping)."""
        self.reproductions: list[Reproduction] = []
        self.shrink_spent = 0
        """Planner calls spent shrinking so far: ``shrink_calls`` bounds the campaign's total."""
        self._pending: tuple[ScenarioRecord, Shrinker | None, Minimal | None] | None = None
        """The failure being reproduced, its shrinker while it shrinks, its minimal layout after."""

    @property
    def calls_spent(self) -> int:
        """Planner calls spent shrinking, the failure being shrunk included."""
        shrinker = self._pending[1] if self._pending is not None else None
        return self.shrink_spent + (shrinker.calls if shrinker is not None else 0)

    def reproduce_batch(self, records: Sequence[ScenarioRecord]) -> bool:
        """Reproduce the worst failure of each failing kind of one batch, as :meth:`reproduce_each_kind`
        does a whole campaign's (a batch that holds a 1.8 x suboptimal path and a rare no_path
        reproduces both, as Hypothesis reports each distinct failure): True when one was not waived
        (the campaign stops there, without ``explore``)."""
        before = len(self.reproductions)
        self.reproduce_each_kind(records)
        return any(not reproduction.waived for reproduction in self.reproductions[before:])

    def reproduce_each_kind(self, history: Sequence[ScenarioRecord]) -> None:
        """Reproduce the worst failure of each failing kind, in the oracle's order; when
        ``min_fail_rate`` waives it, the next worst of that kind, until one is not waived (as a
        campaign without ``explore`` goes on searching). A layout already waived is not screened
        again, and one a reproduction kept already stands for (:meth:`_found_again`) is not shrunk
        again. Each kind may spend an equal share of what is left of ``shrink_calls``."""
        failing: dict[str, list[ScenarioRecord]] = {}
        for record in sorted((record for record in history if record.failed), key=_badness):
            failing.setdefault(record.kind, []).append(record)
        kinds = [kind for kind in FAILING_KINDS if kind in failing]
        for done, kind in enumerate(kinds):
            share = (self.settings.shrink_calls - self.shrink_spent) // (len(kinds) - done)
            waived: set[bytes] = set()
            for record in failing[kind]:
                if self._found_again(record):
                    break  # a replayed failure, reproduced already: shrinking it again would end there
                layout = record.matrix.tobytes()
                if layout in waived:
                    continue
                if not self.reproduce(record, max_calls=share).waived or self.control.out_of_time():
                    break  # reproduced (out of time: not shrunk, not confirmed)
                waived.add(layout)

    def reproduce(
        self, failure: ScenarioRecord, example: Example | None = None, *, max_calls: int | None = None
    ) -> Reproduction:
        """Shrink ``failure`` (unless it was saved 1-minimal and failed the same way again), confirm
        the layout, and keep the reproduction. With ``min_fail_rate`` > 0, the layout as found is
        confirmed first, and waived without shrinking when its rate is below ``min_fail_rate``."""
        settings = self.settings
        minimal: Minimal | None = None
        rate, needed = settings.fail_rate(failure.kind), settings.needed(failure.kind)  # a wrong answer: any rate
        predicate = (failure.kind, settings.shrink_seeds, needed)
        inherited = example is not None and example.minimal_for == predicate
        self._pending = (failure, None, None)
        screening = None
        if rate > 0 and settings.shrink and not inherited and not self.control.out_of_time():
            self.tick("confirm")
            screening = self.confirm(failure, failure.kind, recheck=False)
            if screening.rate < rate:
                return self._keep(Reproduction(failure, None, None, rate, screening))
        if inherited:
            minimal = Minimal(failure, failure.obstacle_count, 0, 0.0, 0.0, None, inherited=True)
        elif settings.shrink:
            shrinker = Shrinker(
                self.workspace,
                failure,
                self.runner,
                self.judge,
                seeds=settings.shrink_seeds,
                needed=needed,
                max_calls=settings.shrink_calls - self.shrink_spent if max_calls is None else max_calls,
                max_seconds=settings.shrink_time,
                deadline=self.control.deadline,
                tick=lambda: self.tick("shrink"),
            )
            self._pending = (failure, shrinker, None)
            minimal = shrinker.shrink()
            self.shrink_spent += minimal.calls
        self._pending = (failure, None, minimal)
        if minimal is not None and minimal.bound == "max_time":
            self.control.stopped = "max_time"
        layout = minimal.record if minimal is not None else failure
        confirmation = None
        if settings.confirm and not self.control.out_of_time():
            self.tick("confirm")
            planned = layout.trials[layout.lead] if inherited else None  # its replay, just now
            saved = example.saved_length if inherited and example is not None else None
            confirmation = self.confirm(layout, failure.kind, recheck=True, planned=planned, saved_length=saved)
        return self._keep(Reproduction(failure, minimal, confirmation, rate, screening))

    def _found_again(self, failure: ScenarioRecord) -> bool:
        """Whether a reproduction kept already stands for ``failure``: not waived, of the same kind
        and seed, its layout within ``failure``'s (an explore search's scenario that a replayed saved
        failure was shrunk from, met again: the same campaign seed draws it again)."""
        cells = set(failure.cells)
        return self._kept(failure.kind, failure.seed, lambda kept: cells.issuperset(kept))

    def _keep(self, reproduction: Reproduction) -> Reproduction:
        """Keep ``reproduction``, unless one kept already replays the same failure (the same kind,
        cells and seed: an explore search's worst shrunk to a replayed saved failure's layout)."""
        layout = reproduction.layout
        if reproduction.waived or not self._kept(reproduction.kind, layout.seed, lambda kept: kept == layout.cells):
            self.reproductions.append(reproduction)
        self._pending = None
        return reproduction

    def _kept(self, kind: str, seed: int, cells_match: Callable[[tuple[tuple[int, int], ...]], bool]) -> bool:
        """Whether a kept, unwaived reproduction of ``kind`` replays with ``seed`` a layout whose cells
        ``cells_match``."""
        return any(
            not kept.waived and kept.kind == kind and kept.layout.seed == seed and cells_match(kept.layout.cells)
            for kept in self.reproductions
        )

    def confirm(
        self,
        layout: ScenarioRecord,
        kind: str,
        *,
        recheck: bool,
        planned: TrialRecord | None = None,
        saved_length: float | None = None,
    ) -> Confirmation:
        """Replay ``layout`` with ``confirm`` fresh seeds; with ``recheck``, with its lead trial's seed
        once more (a planner that is deterministic for a seed gives the same verdict), or, given
        ``planned`` (that seed's trial, just planned: a saved failure's replay), with that answer
        instead of a new call (``saved_length``: the path length that seed gave when the failure was
        saved, to compare ``planned`` with). With ``recheck`` the first batch is the own seed and 3 fresh ones
        (:data:`PROBE`): when they all gave the same path and verdict and the own seed failed as
        ``kind`` again, the planner does not depend on its seed and confirmation stops there
        (``deterministic``). The other seeds go to the runner in batches of
        :data:`CONFIRM_BATCH`; once ``max_time`` is spent, the confirmation holds the seeds run so
        far."""
        seeds = [confirmation_seed(layout.seed, index) for index in range(1, self.settings.confirm + 1)]
        scenario = self.workspace.scenario(layout.matrix, layout.seed)
        known = [] if planned is None else [planned]  # the own seed's answer, not planned again
        own = [layout.lead_seed] if recheck and planned is None else []
        calls = [Call(scenario, seed) for seed in own + seeds]
        probe = PROBE - len(known) if recheck and self.settings.confirm >= PROBE - 1 else 0
        records = known + (
            [self.judge.trial(trial, scenario) for trial in self.runner.run(calls[:probe])] if probe else []
        )
        deterministic = len(records) == PROBE and records[0].kind == kind and _same_answers(records)
        if not deterministic:
            width = max(CONFIRM_BATCH, self.runner.parallelism)
            for start in range(probe, len(calls), width):
                if start:
                    self.tick("confirm")  # a long confirmation (a hanging planner) still shows progress
                    if self.control.out_of_time():
                        break
                records += [
                    self.judge.trial(trial, scenario) for trial in self.runner.run(calls[start : start + width])
                ]
        kinds = tuple(record.kind for record in records)
        head = 1 if recheck else 0  # the own seed's record leads
        again = records[0] if recheck and records else None  # the own seed's answer, this time
        if again is None or again.kind != kind:
            moved = False
        elif planned is None:  # planned anew: against the path it failed with
            moved = not _same_path(again.path, layout.path)
        else:  # a saved failure's replay: against the length it was saved with (no path is saved)
            moved = saved_length is not None and again.length != saved_length
        return Confirmation(
            kind,
            tuple(seeds[: len(kinds) - head]),
            kinds[head:],
            kinds[0] if recheck else None,
            sum(record.seconds for record in records[len(known) :]),
            layout.lead_seed if recheck else None,
            deterministic,
            own_path_moved=moved,
        )

    def so_far(self) -> list[Reproduction]:
        """The reproductions kept, and the one under way when the campaign was stopped, with the
        smallest failing layout its shrinking had found."""
        reproductions = list(self.reproductions)
        if self._pending is not None:
            failure, shrinker, minimal = self._pending
            if minimal is None and shrinker is not None:
                minimal = shrinker.result("interrupted")
            reproductions.append(Reproduction(failure, minimal, None, self.settings.fail_rate(failure.kind)))
        return reproductions


def _same_answers(records: Sequence[TrialRecord]) -> bool:
    """Whether the trials all gave the same verdict kind and the same path (no path in all of them
    counts as the same)."""
    first = records[0]
    return all(record.kind == first.kind and _same_path(record.path, first.path) for record in records[1:])


def _same_path(path: np.ndarray | None, other: np.ndarray | None) -> bool:
    """The same points to the bit, or no path in both."""
    return other is None if path is None else other is not None and bool(np.array_equal(path, other))


def _badness(record: ScenarioRecord) -> tuple[float, float, int]:
    """How bad a failing search scenario is, lowest first: :attr:`ScenarioRecord.badness`, what
    the campaign's worst is ranked by (a failing record is never accepted, so it has a quality)."""
    assert record.quality is not None
    return record.badness
