"""From trials to verdicts, under one campaign's ``budget``, ``fail_on`` and ``aggregate``.

Each trial is judged alone by the oracle. A scenario's verdict aggregates its trials:

1. the first trial whose verdict is a failure other than ``budget`` and in ``fail_on`` gives the
   scenario's verdict (a collision on one seed is a collision);
2. otherwise the ``aggregate`` (``max``, ``mean``, ``median`` or a quantile, numpy's linear one) of
   the lengths of the trials that gave a path judged ``ok`` or ``budget`` is judged against the
   budget;
3. when no trial gave such a path (every trial had an accepted verdict, say ``no_path`` left out of
   ``fail_on``), the first trial's verdict stands, accepted.

A verdict counts as a failure when its kind is in ``fail_on``; other failing kinds are accepted.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .kinds import RATED_KINDS, SCORED_KINDS
from .oracle import Verdict, examine, length_verdict
from .records import ScenarioRecord, TrialRecord
from .runner import Trial, Unpicklable
from .scenario import Scenario
from .settings import Settings


def aggregate_lengths(lengths: Sequence[float], aggregate: str | float) -> float:
    """Combine trial lengths: ``"max"``, ``"mean"``, ``"median"`` or a quantile in (0, 1)."""
    if aggregate == "max":
        return max(lengths)
    if aggregate == "mean":
        return statistics.fmean(lengths)
    if aggregate == "median":
        return float(statistics.median(lengths))
    return float(np.quantile(lengths, float(aggregate)))


def aggregate_name(aggregate: str | float, trials: int) -> str:
    if isinstance(aggregate, str):
        return f"the {aggregate} of {trials} trials' path lengths"
    return f"the {aggregate:g} quantile of {trials} trials' path lengths"


class Judge:
    """Judges trials and scenarios for one campaign."""

    def __init__(self, settings: Settings, chain: int = 0) -> None:
        self.budget = settings.budget
        self.ratio = settings.ratio
        self.fail_on = frozenset(settings.fail_on)
        self.aggregate = settings.aggregate
        self.by_ratio = settings.quality == "ratio"
        """Q = optimum/length: every scored verdict carries the layout's optimum."""
        self.chain = chain
        """The chain the records belong to (``chains``)."""

    def trial(self, trial: Trial, scenario: Scenario) -> TrialRecord:
        """The verdict on one trial: ``crash`` or ``timeout`` from how the call ended, else the oracle's."""
        if trial.status == "crashed":
            verdict, points = Verdict("crash", detail=trial.detail), None
        elif trial.status == "timeout":
            verdict, points = Verdict("timeout", detail=trial.detail), None
        elif isinstance(trial.answer, Unpicklable):
            verdict, points = Verdict("invalid", detail=f"the planner returned {trial.answer.text}"), None
        else:
            try:
                verdict, points = examine(
                    trial.answer,
                    scenario,
                    self.budget,
                    traceback=trial.traceback,
                    ratio=self.ratio,
                    optimum=self.by_ratio,
                )
            except MemoryError:
                raise MemoryError(
                    f"pytest-drt ran out of memory judging the answer to {scenario!r} (trial seed {trial.seed})"
                ) from None
        return TrialRecord(trial.seed, trial.status, trial.seconds, verdict, points, trial.output)

    def counts(self, verdict: Verdict) -> bool:
        """Whether a verdict counts as a failure."""
        return verdict.kind in self.fail_on

    def scenario(
        self,
        scenario: Scenario,
        trials: Sequence[Trial],
        iteration: int,
        profile: np.ndarray | None,
        origin: str = "search",
    ) -> ScenarioRecord:
        """The record of one scenario planned with ``trials``."""
        judged = tuple(self.trial(trial, scenario) for trial in trials)
        verdict, lead = self.aggregated(judged)
        return self._record(scenario, judged, verdict, self.counts(verdict), lead, iteration, origin, profile)

    def aggregated(self, trials: Sequence[TrialRecord]) -> tuple[Verdict, int]:
        """The scenario's verdict and the index of the trial that stands for it."""
        if len(trials) == 1:  # the usual scenario (repeats=1): what the rules below give it, at once
            return trials[0].verdict, 0
        for index, trial in enumerate(trials):
            if trial.kind not in SCORED_KINDS and trial.kind in self.fail_on:
                return trial.verdict, index
        scored = [(index, trial) for index, trial in enumerate(trials) if trial.kind in SCORED_KINDS]
        if not scored:
            return trials[0].verdict, 0
        if len(scored) == 1:
            return scored[0][1].verdict, scored[0][0]
        lengths = [float(trial.length or 0.0) for _, trial in scored]
        length = aggregate_lengths(lengths, self.aggregate)
        lead = min(scored, key=lambda pair: (abs(float(pair[1].length or 0.0) - length), pair[0]))[0]
        judged = length_verdict(length, self.budget, self.ratio, scored[0][1].verdict.optimum)
        detail = judged.detail.replace(
            f"path length {length:.4f}", f"{aggregate_name(self.aggregate, len(scored))}, {length:.4f}", 1
        )
        return replace(judged, detail=detail), lead

    def layout(
        self,
        scenario: Scenario,
        trials: Sequence[Trial],
        iteration: int,
        origin: str,
        *,
        base_seed: int,
        kind: str | None,
        needed: int,
        raised: str | None = None,
    ) -> ScenarioRecord:
        """A layout planned the way shrinking plans it (with the shrink seeds derived from
        ``base_seed``): it fails when at least ``needed`` trials give ``kind`` (with None: any kind in
        ``fail_on``, and one trial of a kind ``min_fail_rate`` does not judge is enough; with
        ``raised``, an error must come from there, its verdict's ``origin``); its verdict is then the
        first such trial's."""
        judged = tuple(self.trial(trial, scenario) for trial in trials)
        wanted = [
            index
            for index, trial in enumerate(judged)
            if (trial.kind == kind if kind is not None else trial.kind in self.fail_on)
            and (raised is None or trial.kind != "error" or trial.verdict.origin == raised)
        ]
        wrong = [index for index in wanted if judged[index].kind not in RATED_KINDS] if kind is None else []
        if len(wanted) >= needed or wrong:
            lead = wanted[0] if len(wanted) >= needed else wrong[0]
            verdict, failed = judged[lead].verdict, True
        else:
            verdict, lead = self.aggregated(judged)
            failed = False
        return self._record(scenario, judged, verdict, failed, lead, iteration, origin, None, base_seed)

    def _record(
        self,
        scenario: Scenario,
        judged: tuple[TrialRecord, ...],
        verdict: Verdict,
        failed: bool,
        lead: int,
        iteration: int,
        origin: str,
        profile: np.ndarray | None,
        base_seed: int | None = None,
    ) -> ScenarioRecord:
        """A scenario's record; a failing verdict that does not count (not in ``fail_on``) is accepted."""
        accepted = verdict.failed and not self.counts(verdict)
        return ScenarioRecord(
            iteration,
            scenario.matrix,
            profile,
            judged,
            verdict,
            failed,
            lead,
            origin,
            accepted,
            base_seed,
            self.chain,
            self.by_ratio,
        )
