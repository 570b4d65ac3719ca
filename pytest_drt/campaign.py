"""The campaign: the paper's loop of sample, plan, judge and update, then reproductions of what
failed (shrunk and confirmed). No pytest in here; every planner call goes through the runner.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .kinds import FAILING_KINDS
from .records import Confirmation, Minimal, Reproduction, ScenarioRecord
from .result import Result
from .runner import Call, InProcessRunner, Planner, Runner
from .scenario import Example, Workspace
from .seeds import comparison_seed, confirmation_seed, scenario_seed, trial_seed
from .settings import Settings, make_settings
from .shrink import Shrinker, plan_layout
from .strategies import make_strategy
from .verdicts import Judge

__all__ = ["Campaign", "CampaignInterrupted", "compare_with_random", "falsify", "make_runner", "run_campaign"]


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during a campaign: still a KeyboardInterrupt, carrying the result found so far."""

    def __init__(self, result: Result) -> None:
        super().__init__(f"campaign interrupted after {len(result.history)} scenarios")
        self.result = result


def make_runner(planner: Planner, settings: Settings) -> Runner:
    """The runner ``settings`` ask for, around ``planner``."""
    return InProcessRunner(planner, seed_globals=settings.seed_globals)


def sample_matrix(rng: np.random.Generator, profile: np.ndarray, workspace: Workspace) -> np.ndarray:
    """C ~ Bernoulli(X), cell by cell; cells that cannot hold an obstacle stay free."""
    matrix: np.ndarray = (rng.random(profile.shape) < profile) & workspace.can_hold
    return matrix


class Campaign:
    """One campaign's state: replays first, then the search, then reproductions of its failures."""

    def __init__(self, runner: Runner, settings: Settings, examples: Sequence[Example] = ()) -> None:
        self.runner = runner
        self.settings = settings
        self.workspace = Workspace.from_settings(settings)
        self.judge = Judge(settings)
        self.examples = tuple(examples)
        self.matrices = [self.workspace.matrix(example.obstacles) for example in self.examples]
        self.strategy = make_strategy(settings)
        self.replays: list[ScenarioRecord] = []
        self.history: list[ScenarioRecord] = []
        self.reproductions: list[Reproduction] = []
        self.shrink_spent = 0
        """Planner calls spent shrinking so far: ``shrink_calls`` bounds the campaign's total."""
        self._pending: tuple[ScenarioRecord, Shrinker | None, Minimal | None] | None = None
        self.started = time.perf_counter()

    def run(self) -> Result:
        try:
            with self.runner:
                if not self.replay():
                    self.search()
        except KeyboardInterrupt as interrupt:
            raise CampaignInterrupted(self.result(interrupted=True)) from interrupt
        return self.result()

    def plan(
        self, matrix: np.ndarray, seed: int, iteration: int, profile: np.ndarray | None, origin: str
    ) -> ScenarioRecord:
        """Plan one layout with ``repeats`` trial seeds derived from ``seed`` and judge it."""
        scenario = self.workspace.scenario(matrix, seed)
        calls = [Call(scenario, trial_seed(seed, index)) for index in range(self.settings.repeats)]
        return self.judge.scenario(scenario, self.runner.run(calls), iteration, profile, origin)

    def replay(self) -> bool:
        """Run the examples in order, planned the way shrinking plans a layout (its seed, and with
        ``shrink_seeds`` > 1 the seeds derived from it); True (and stop) at the first that fails and
        is not waived."""
        settings = self.settings
        for index, (example, matrix) in enumerate(zip(self.examples, self.matrices), start=1):
            scenario = self.workspace.scenario(matrix, example.seed)
            record, _ = plan_layout(
                self.runner,
                self.judge,
                scenario,
                index,
                example.origin,
                settings.shrink_seeds,
                None,
                settings.shrink_needed,
            )
            self.replays.append(record)
            if record.failed and not self.reproduce(record, example).waived:
                return True
        return False

    def search(self) -> None:
        """The paper's loop: sample C from X, plan, judge, update X. Without ``explore`` it stops at
        the first failure that is not waived; with it, the worst failure of each kind is reproduced."""
        settings, workspace = self.settings, self.workspace
        rng = np.random.default_rng(settings.seed)
        for iteration in range(1, settings.iterations + 1):
            profile = self.strategy.profile.copy()
            profile.flags.writeable = False
            matrix = sample_matrix(rng, profile, workspace)
            record = self.plan(matrix, scenario_seed(settings.seed, iteration), iteration, profile, "search")
            self.history.append(record)
            self.strategy.observe(record.matrix, record.quality)
            if record.failed and not settings.explore and not self.reproduce(record).waived:
                return
        if settings.explore:
            self.reproduce_each_kind()

    def reproduce_each_kind(self) -> None:
        """Reproduce the worst failure of each failing kind, in the oracle's order. Each kind may
        spend an equal share of what is left of ``shrink_calls``."""
        worst: dict[str, ScenarioRecord] = {}
        for record in self.history:
            if record.failed:
                best = worst.get(record.kind)
                if best is None or _quality(record) < _quality(best):
                    worst[record.kind] = record
        kinds = [kind for kind in FAILING_KINDS if kind in worst]
        for done, kind in enumerate(kinds):
            share = (self.settings.shrink_calls - self.shrink_spent) // (len(kinds) - done)
            self.reproduce(worst[kind], max_calls=share)

    def reproduce(
        self, failure: ScenarioRecord, example: Example | None = None, *, max_calls: int | None = None
    ) -> Reproduction:
        """Shrink ``failure`` (unless it was saved 1-minimal and failed the same way again), confirm
        the layout, and keep the reproduction. With ``min_fail_rate`` > 0, the layout as found is
        confirmed first, and waived without shrinking when its rate is below ``min_fail_rate``."""
        settings = self.settings
        minimal: Minimal | None = None
        predicate = (failure.kind, settings.shrink_seeds, settings.shrink_needed)
        inherited = example is not None and example.minimal_for == predicate
        self._pending = (failure, None, None)
        screening = None
        if settings.min_fail_rate > 0 and settings.shrink and not inherited:
            screening = self.confirm(failure, failure.kind, recheck=False)
            if screening.rate < settings.min_fail_rate:
                return self._keep(Reproduction(failure, None, None, settings.min_fail_rate, screening))
        if inherited:
            minimal = Minimal(failure, failure.obstacle_count, 0, 0.0, 0.0, None, inherited=True)
        elif settings.shrink:
            shrinker = Shrinker(
                self.workspace,
                failure,
                self.runner,
                self.judge,
                seeds=settings.shrink_seeds,
                needed=settings.shrink_needed,
                max_calls=settings.shrink_calls - self.shrink_spent if max_calls is None else max_calls,
                max_seconds=settings.shrink_time,
            )
            self._pending = (failure, shrinker, None)
            minimal = shrinker.shrink()
            self.shrink_spent += minimal.calls
        self._pending = (failure, None, minimal)
        layout = minimal.record if minimal is not None else failure
        confirmation = self.confirm(layout, failure.kind, recheck=not inherited) if settings.confirm else None
        return self._keep(Reproduction(failure, minimal, confirmation, settings.min_fail_rate, screening))

    def _keep(self, reproduction: Reproduction) -> Reproduction:
        self.reproductions.append(reproduction)
        self._pending = None
        return reproduction

    def confirm(self, layout: ScenarioRecord, kind: str, *, recheck: bool) -> Confirmation:
        """Replay ``layout`` with ``confirm`` fresh seeds; with ``recheck``, with its lead trial's seed
        once more (a planner that is deterministic for a seed gives the same verdict)."""
        seeds = tuple(confirmation_seed(layout.seed, index) for index in range(1, self.settings.confirm + 1))
        scenario = self.workspace.scenario(layout.matrix, layout.seed)
        own = [layout.lead_seed] if recheck else []
        trials = self.runner.run([Call(scenario, seed) for seed in own + list(seeds)])
        kinds = tuple(self.judge.trial(trial, scenario).kind for trial in trials)
        return Confirmation(
            kind,
            seeds,
            kinds[len(own) :],
            kinds[0] if recheck else None,
            sum(trial.seconds for trial in trials),
            layout.lead_seed if recheck else None,
        )

    def result(self, interrupted: bool = False) -> Result:
        reproductions = list(self.reproductions)
        if self._pending is not None:  # interrupted while shrinking or confirming: the best so far
            failure, shrinker, minimal = self._pending
            if minimal is None and shrinker is not None:
                minimal = shrinker.result("interrupted")
            reproductions.append(Reproduction(failure, minimal, None, self.settings.min_fail_rate))
        records = self.replays + self.history
        planner_seconds = sum(record.planner_seconds for record in records) + sum(
            (r.minimal.planner_seconds if r.minimal is not None else 0.0)
            + sum(c.seconds for c in (r.screening, r.confirmation) if c is not None)
            for r in reproductions
        )
        return Result(
            settings=self.settings,
            history=tuple(self.history),
            profile=self.strategy.profile.copy(),
            seconds=time.perf_counter() - self.started,
            planner_seconds=planner_seconds,
            interrupted=interrupted,
            replays=tuple(self.replays),
            reproductions=tuple(reproductions),
        )


def _quality(record: ScenarioRecord) -> tuple[float, int]:
    quality = record.quality
    return (0.0 if quality is None else quality, record.iteration)


def run_campaign(runner: Runner, settings: Settings, examples: Sequence[Example] = ()) -> Result:
    """Run the campaign ``settings`` describe through ``runner``, replaying ``examples`` first.

    Raises ValueError for an example cell outside the grid or one that cannot hold an obstacle.
    """
    return Campaign(runner, settings, examples).run()


def compare_with_random(runner: Runner, result: Result) -> Result:
    """Pure random testing beside ``result``'s campaign: as many scenarios, its own seed
    (:func:`pytest_drt.seeds.comparison_seed`), every iteration run, nothing shrunk or confirmed."""
    settings = replace(
        result.settings,
        strategy="random",
        seed=comparison_seed(result.settings.seed),
        iterations=max(len(result.history), 1),
        explore=True,
        shrink=False,
        confirm=0,
        min_fail_rate=0.0,
    )
    return run_campaign(runner, settings)


def falsify(
    planner: Planner,
    budget: float,
    *,
    examples: Sequence[Example] = (),
    runner: Runner | None = None,
    **settings: Any,
) -> Result:
    """Run a DRT campaign against ``planner`` and return what it found.

    ``budget`` is the longest acceptable path; ``settings`` takes the names of
    :class:`pytest_drt.Settings` (``iterations``, ``grid``, ``region``, ``start``, ``goal``,
    ``seed`` (default 0), ``strategy``, ``delta``, ``delta_prime``, ``initial``, ``explore``,
    ``fail_on``, ``repeats``, ``aggregate``, ``seed_globals``, ``shrink``, ``shrink_calls``,
    ``shrink_time``, ``shrink_seeds``, ``confirm``, ``min_fail_rate``). ``examples`` are layouts
    replayed before the search, as :class:`pytest_drt.Example`. ``runner`` makes the planner calls
    (default: :class:`pytest_drt.InProcessRunner` around ``planner``). Raises
    :class:`pytest_drt.SettingsError` for a bad setting.
    """
    chosen = make_settings(budget=budget, **settings)
    return run_campaign(make_runner(planner, chosen) if runner is None else runner, chosen, examples)
