"""A whole campaign's result, as plain data: its records, its reproductions and its verdict."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .records import Minimal, Reproduction, ScenarioRecord
from .settings import Settings


class DrtStoppedWarning(UserWarning):
    """A campaign that passed after ``max_time`` ended its search before ``iterations`` scenarios:
    it passed on fewer layouts than it was asked to try."""


@dataclass(frozen=True)
class Result:
    """A whole campaign: its settings, every scenario in order, the final profile and timings."""

    settings: Settings
    history: tuple[ScenarioRecord, ...]
    profile: np.ndarray | None
    """The final test profile X (None for a strategy without one: ``hypothesis``)."""
    seconds: float
    """Wall time of the campaign."""
    planner_seconds: float = field(default=0.0)
    """Time spent inside the planner: search, replays, shrinking and confirmation."""
    interrupted: bool = False
    """True when Ctrl-C stopped the campaign early (see ``CampaignInterrupted``)."""
    replays: tuple[ScenarioRecord, ...] = ()
    """Layouts replayed before the search (``drt_example`` markers, saved failures), in order."""
    reproductions: tuple[Reproduction, ...] = ()
    """Every failure shrunk and confirmed, in the order they were made: one per failing kind with
    ``explore``; otherwise the failure that stopped the campaign, after any that ``min_fail_rate``
    waived (the search goes on after a waived one)."""
    stopped: str | None = None
    """``"max_time"`` when the campaign's time limit ended it early: it holds what it found by then."""
    planner_randomness: str | None = None
    """What the planner says its seed does not fix (its ``drt_randomness`` attribute, e.g. the
    OMPL adapter's for PRM's roadmap thread): the first cause a not-reproduced warning names."""

    def __repr__(self) -> str:
        """One line: strategy, seed, outcome, counts and time (every record would be thousands of
        characters; :meth:`to_dict` and :func:`pytest_drt.failure_message` say the rest)."""
        from .wording import plural, where_brief

        failure = self.failure
        at = None if failure is None else where_brief({"origin": failure.origin, "iteration": failure.iteration})
        outcome = "passed" if failure is None else f"failed: {failure.kind} at {at}"
        notes = [plural(len(self.history), "scenario")]
        notes += [f"{len(self.replays)} replayed"] * bool(self.replays)
        notes += [f"{len(self.reproductions)} reproduced"] * bool(self.reproductions)
        notes += ["interrupted"] * self.interrupted + [f"stopped at {self.stopped}"] * bool(self.stopped)
        return f"<Result {self.settings.strategy} seed={self.seed}: {outcome}; {', '.join(notes)}; {self.seconds:.2f}s>"

    @property
    def seed(self) -> int:
        """The campaign seed."""
        return self.settings.seed

    @property
    def failures(self) -> tuple[ScenarioRecord, ...]:
        """Failing replays and failing search scenarios (kinds in ``fail_on``), in the order they ran."""
        return tuple(record for record in self.replays + self.history if record.failed)

    @property
    def accepted(self) -> tuple[ScenarioRecord, ...]:
        """Scenarios with a failing verdict that ``fail_on`` leaves out, in the order they ran."""
        return tuple(record for record in self.replays + self.history if record.accepted)

    @property
    def waived(self) -> tuple[Reproduction, ...]:
        """Reproductions whose confirmed failure rate is below ``min_fail_rate``."""
        return tuple(reproduction for reproduction in self.reproductions if reproduction.waived)

    @property
    def reported(self) -> tuple[Reproduction, ...]:
        """Reproductions that fail the test."""
        return tuple(reproduction for reproduction in self.reproductions if not reproduction.waived)

    @property
    def waived_ids(self) -> frozenset[int]:
        """``id`` of each failure that ``min_fail_rate`` waived (with ``explore``, each failure of
        its chain whose layout was waived for its kind: a layout is screened once)."""
        waived = self.waived
        if self.settings.explore:
            layouts = {(r.failure.chain, r.kind, r.failure.matrix.tobytes()) for r in waived}
            failures = self.failures
            return frozenset(id(f) for f in failures if (f.chain, f.kind, f.matrix.tobytes()) in layouts)
        return frozenset(id(reproduction.failure) for reproduction in waived)

    @property
    def passed(self) -> bool:
        """No failure, or only failures that ``min_fail_rate`` waived."""
        waived = self.waived_ids
        return all(id(record) in waived for record in self.failures)

    @property
    def first_failure(self) -> ScenarioRecord | None:
        return next(iter(self.failures), None)

    @property
    def reproduction(self) -> Reproduction | None:
        """The reproduction this result reports: the first that is not waived."""
        return next(iter(self.reported), None)

    @property
    def failure(self) -> ScenarioRecord | None:
        """The failure this result reports: the reported reproduction's; while a failure is still
        being shrunk or confirmed (an interrupted campaign), the first failure not waived."""
        if self.reproduction is not None:
            return self.reproduction.failure
        waived = self.waived_ids
        return next((record for record in self.failures if id(record) not in waived), None)

    @property
    def minimal(self) -> Minimal | None:
        """The reported failure shrunk, unless shrinking was off."""
        return None if self.reproduction is None else self.reproduction.minimal

    @property
    def worst(self) -> ScenarioRecord | None:
        """The scenario of lowest quality (longest path; a failure other than ``budget`` counts as
        quality 0, an accepted one without a length as no quality); among equals the deepest
        collision, then the earliest (:attr:`~pytest_drt.records.ScenarioRecord.badness`)."""
        if not self.history:
            return None
        return min(self.history, key=lambda record: record.badness)

    @property
    def failure_counts(self) -> dict[str, int]:
        """Failures by verdict kind."""
        return dict(Counter(record.kind for record in self.failures))

    @property
    def accepted_counts(self) -> dict[str, int]:
        """Accepted verdicts by kind."""
        return dict(Counter(record.kind for record in self.accepted))

    def to_dict(self, history: bool = True) -> dict[str, Any]:
        """The result as JSON-ready plain data: the report's campaign format (``report/schema.json``,
        ``$defs/campaign``), one format for both, with every scenario in full under ``history``
        unless ``history=False`` (the report leaves it out to stay small)."""
        from .outcome import campaign_data, scenario_data

        data = campaign_data(self)
        if history:
            data["history"] = [scenario_data(record) for record in self.history]
        return data


def stopped_warning(result: Result) -> DrtStoppedWarning | None:
    """The :class:`DrtStoppedWarning` of a passing campaign that ``max_time`` cut short, else None."""
    settings = result.settings
    ran = len(result.history)
    if result.stopped != "max_time" or not result.passed or ran >= settings.iterations:
        return None
    return DrtStoppedWarning(
        f"pytest-drt: max_time={settings.max_time:g}s ended the campaign after {ran} of its {settings.iterations} "
        "scenarios, and it passed on those: raise max_time, or set iterations to what fits in it"
    )
