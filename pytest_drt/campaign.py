"""The campaign: the paper's loop of sample, plan, judge and update, then reproductions of what
failed (shrunk and confirmed). No pytest in here; every planner call goes through the runner.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .kinds import FAILING_KINDS
from .records import Confirmation, Minimal, Reproduction, ScenarioRecord
from .result import Result
from .runner import Call, InProcessRunner, Planner, Runner, Trial, parallelism_of
from .scenario import Example, Workspace
from .seeds import chain_seed, comparison_seed, confirmation_seed, scenario_seed, trial_seed
from .settings import DrtVacuousWarning, Settings, make_settings, vacuous_reasons, worker_count
from .shrink import Shrinker, plan_layout
from .strategies import make_strategy
from .verdicts import Judge

__all__ = [
    "Campaign",
    "CampaignInterrupted",
    "Progress",
    "ProgressListener",
    "compare_with_random",
    "falsify",
    "make_runner",
    "run_campaign",
]


CONFIRM_BATCH = 8
"""Confirmation seeds handed to the runner at once (``max_time`` is checked between batches)."""


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during a campaign: still a KeyboardInterrupt, carrying the result found so far as
    ``drt_result`` (also :attr:`result`), where any other exception that stops a campaign carries it."""

    __module__ = "builtins"  # pytest's banner then reads "CampaignInterrupted: ...", not a module path

    def __init__(self, result: Result) -> None:
        scenarios = len(result.history)
        super().__init__(
            f"the drt campaign was stopped after {scenarios} scenario{'' if scenarios == 1 else 's'}; "
            "what it had found is kept (report, failure database)"
        )
        self.drt_result = result
        """The result found so far (see :func:`partial_result`)."""

    @property
    def result(self) -> Result:
        """The result found so far: :attr:`drt_result`."""
        return self.drt_result


def partial_result(stopped: BaseException) -> Result | None:
    """The result found so far that ``stopped``, an exception that ended a campaign early (Ctrl-C,
    SIGTERM, a test harness such as pytest-timeout), carries as ``drt_result``; None when it has none."""
    partial = getattr(stopped, "drt_result", None)
    return partial if isinstance(partial, Result) else None


def _attach(stopped: BaseException, result: Result) -> None:
    """Let ``stopped`` carry ``result`` as its ``drt_result`` (when it takes attributes)."""
    with contextlib.suppress(AttributeError):
        stopped.drt_result = result  # type: ignore[attr-defined]


def make_runner(
    planner: Planner, settings: Settings, executor: Executor | None = None, parallelism: int | None = None
) -> Runner:
    """The runner ``settings`` ask for, around ``planner``: tasks of ``executor`` when one is given
    (``parallelism`` of them at once: default ``workers``); a pool of worker processes with
    ``workers`` > 1; one worker process with ``isolate``; else this process. Raises
    :class:`pytest_drt.worker.PlannerNotPicklable` for a planner that cannot leave this process."""
    workers = worker_count(settings.workers)
    if executor is not None:
        from .executors import ExecutorRunner

        return ExecutorRunner(
            planner,
            executor,
            seed_globals=settings.seed_globals,
            timeout=settings.timeout,
            parallelism=parallelism or max(workers, 2),
        )
    if settings.isolate or workers > 1:
        from .worker import WorkerRunner

        return WorkerRunner(planner, seed_globals=settings.seed_globals, timeout=settings.timeout, workers=workers)
    return InProcessRunner(planner, seed_globals=settings.seed_globals, timeout=settings.timeout)


@dataclass(frozen=True)
class Progress:
    """Where a running campaign is, for a progress display (the plugin's, or your own)."""

    phase: str
    """``"replay"``, ``"search"``, ``"shrink"`` or ``"confirm"``."""
    scenarios: int
    """Search scenarios judged so far."""
    iterations: int
    failures: int
    """Failing scenarios so far (replays included)."""
    longest: float | None
    """The longest path so far."""
    elapsed: float
    remaining: float | None
    """Seconds left of ``max_time``; None without a limit."""
    calls: int = 0
    """Planner calls spent shrinking so far."""


ProgressListener = Callable[[Progress], None]


PROFILES_KEPT = 32
"""At most about this many scenario records of a campaign keep a copy of the profile X they were
drawn from (evenly spaced, the first included): the report draws a few, and a copy per scenario
would cost 320 kB each on a 200 x 200 grid."""


def keeps_profile(iteration: int, iterations: int) -> bool:
    """Whether the record of ``iteration`` (1-based) of a campaign of ``iterations`` keeps its profile."""
    stride = max(1, math.ceil(iterations / PROFILES_KEPT))
    return (iteration - 1) % stride == 0


class Campaign:
    """One campaign's state: replays first, then the search, then reproductions of its failures."""

    def __init__(
        self,
        runner: Runner,
        settings: Settings,
        examples: Sequence[Example] = (),
        progress: ProgressListener | None = None,
        chain: int = 0,
        stop: threading.Event | None = None,
    ) -> None:
        self.runner = runner
        self.progress = progress
        self.stop = stop
        """Set from another thread to stop the campaign as Ctrl-C would (chains side by side)."""
        self.settings = settings
        self.workspace = Workspace.from_settings(settings)
        self.judge = Judge(settings, chain)
        self.examples = tuple(examples)
        self.matrices = [self.workspace.matrix(example.obstacles) for example in self.examples]
        self.strategy = make_strategy(settings, self.workspace)
        self.replays: list[ScenarioRecord] = []
        self.history: list[ScenarioRecord] = []
        self.reproductions: list[Reproduction] = []
        self.shrink_spent = 0
        """Planner calls spent shrinking so far: ``shrink_calls`` bounds the campaign's total."""
        self._pending: tuple[ScenarioRecord, Shrinker | None, Minimal | None] | None = None
        self.started = time.perf_counter()
        self.deadline = self.started + settings.max_time
        self.stopped: str | None = None
        """``"max_time"`` once the campaign's time limit ended it early."""
        self.longest: float | None = None
        self.search_failures = 0
        """Failing search scenarios so far (counted as they come, for the progress line)."""

    def out_of_time(self) -> bool:
        """True (and the campaign marked stopped) once ``max_time`` is spent; KeyboardInterrupt
        once another thread asked this campaign to stop."""
        if self.stop is not None and self.stop.is_set():
            raise KeyboardInterrupt("stopped with the other chains")
        if self.stopped is None and time.perf_counter() >= self.deadline:
            self.stopped = "max_time"
        return self.stopped is not None

    def report(self, phase: str) -> None:
        """Tell the progress listener where the campaign is (and stop when asked to)."""
        if self.stop is not None and self.stop.is_set():
            raise KeyboardInterrupt("stopped with the other chains")
        if self.progress is None:
            return
        now = time.perf_counter()
        remaining = None if math.isinf(self.settings.max_time) else max(self.deadline - now, 0.0)
        failures = sum(record.failed for record in self.replays) + self.search_failures
        self.progress(
            Progress(
                phase,
                len(self.history),
                self.settings.iterations,
                failures,
                self.longest,
                now - self.started,
                remaining,
                self.shrink_spent + (self._pending[1].calls if self._pending and self._pending[1] else 0),
            )
        )

    def run(self) -> Result:
        try:
            with self.runner:
                try:
                    if not self.replay():
                        self.search()
                finally:
                    close = getattr(self.strategy, "close", None)  # a strategy with a thread of its own
                    if close is not None:
                        close()
        except KeyboardInterrupt as interrupt:
            raise CampaignInterrupted(self.result(interrupted=True)) from interrupt
        except BaseException as stopped:  # a test harness stopping the test (pytest-timeout, say)
            _attach(stopped, self.result(interrupted=True))
            raise
        return self.result()

    def replay(self) -> bool:
        """Run the examples in order, planned the way shrinking plans a layout (its seed, and with
        ``shrink_seeds`` > 1 the seeds derived from it); True (and stop) at the first that fails and
        is not waived."""
        settings = self.settings
        for index, (example, matrix) in enumerate(zip(self.examples, self.matrices), start=1):
            if self.out_of_time():
                return True
            self.report("replay")
            scenario = self.workspace.scenario(matrix, example.seed)
            record = plan_layout(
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
        """The search: the strategy proposes a batch of layouts (DRT: one, the paper's loop), each is
        planned and judged, the strategy learns from their qualities. Without ``explore`` it stops at
        the first failure that is not waived; with it, the worst failure of each kind is reproduced."""
        settings = self.settings
        iteration = 0
        while iteration < settings.iterations and not self.out_of_time():
            profile = self.strategy.profile
            matrices = self.strategy.propose()[: settings.iterations - iteration]
            if not matrices:
                break
            kept = None
            if profile is not None and keeps_profile(iteration + 1, settings.iterations):
                kept = profile.copy()
                kept.flags.writeable = False
            first = iteration + 1
            seeds = [scenario_seed(settings.seed, first + index) for index in range(len(matrices))]
            records = self.plan_batch(matrices, seeds, first, kept)
            iteration += len(records)
            self.history += records
            for record in records:
                if record.length is not None and (self.longest is None or record.length > self.longest):
                    self.longest = record.length
                self.search_failures += record.failed
            self.report("search")
            self.strategy.observe([record.matrix for record in records], [record.quality for record in records])
            if not settings.explore:
                for record in records:
                    if record.failed and not self.reproduce(record).waived:
                        return
        if settings.explore:
            self.reproduce_each_kind()

    def plan_batch(
        self, matrices: Sequence[np.ndarray], seeds: Sequence[int], first: int, profile: np.ndarray | None
    ) -> list[ScenarioRecord]:
        """Plan a batch of layouts, ``repeats`` trials each, as one batch of runner calls."""
        repeats = self.settings.repeats
        scenarios = [self.workspace.scenario(matrix, seed) for matrix, seed in zip(matrices, seeds)]
        calls = [
            Call(scenario, trial_seed(seed, index))
            for scenario, seed in zip(scenarios, seeds)
            for index in range(repeats)
        ]
        trials = self.runner.run(calls)
        return [
            self.judge.scenario(
                scenario, trials[k * repeats : (k + 1) * repeats], first + k, profile if k == 0 else None, "search"
            )
            for k, scenario in enumerate(scenarios)
        ]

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
            self.reproduce(worst[kind], max_calls=share)  # out of time: not shrunk, not confirmed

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
        if settings.min_fail_rate > 0 and settings.shrink and not inherited and not self.out_of_time():
            self.report("confirm")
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
                deadline=self.deadline,
                tick=lambda: self.report("shrink"),
            )
            self._pending = (failure, shrinker, None)
            minimal = shrinker.shrink()
            self.shrink_spent += minimal.calls
        self._pending = (failure, None, minimal)
        if minimal is not None and minimal.bound == "max_time":
            self.stopped = "max_time"
        layout = minimal.record if minimal is not None else failure
        confirmation = None
        if settings.confirm and not self.out_of_time():
            self.report("confirm")
            confirmation = self.confirm(layout, failure.kind, recheck=not inherited)
        return self._keep(Reproduction(failure, minimal, confirmation, settings.min_fail_rate, screening))

    def _keep(self, reproduction: Reproduction) -> Reproduction:
        self.reproductions.append(reproduction)
        self._pending = None
        return reproduction

    def confirm(self, layout: ScenarioRecord, kind: str, *, recheck: bool) -> Confirmation:
        """Replay ``layout`` with ``confirm`` fresh seeds; with ``recheck``, with its lead trial's seed
        once more (a planner that is deterministic for a seed gives the same verdict). The seeds go
        to the runner in batches of :data:`CONFIRM_BATCH`; once ``max_time`` is spent, the
        confirmation holds the seeds run so far."""
        seeds = [confirmation_seed(layout.seed, index) for index in range(1, self.settings.confirm + 1)]
        scenario = self.workspace.scenario(layout.matrix, layout.seed)
        own = [layout.lead_seed] if recheck else []
        calls = [Call(scenario, seed) for seed in own + seeds]
        trials = []
        width = max(CONFIRM_BATCH, parallelism_of(self.runner))
        for start in range(0, len(calls), width):
            if start and self.out_of_time():
                break
            trials += self.runner.run(calls[start : start + width])
        kinds = tuple(self.judge.trial(trial, scenario).kind for trial in trials)
        return Confirmation(
            kind,
            tuple(seeds[: len(kinds) - len(own)]),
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
            profile=None if self.strategy.profile is None else self.strategy.profile.copy(),
            seconds=time.perf_counter() - self.started,
            planner_seconds=planner_seconds,
            interrupted=interrupted,
            replays=tuple(self.replays),
            reproductions=tuple(reproductions),
            stopped=self.stopped,
        )


def _quality(record: ScenarioRecord) -> tuple[float, int]:
    """How bad a failing search scenario is, lowest first: its quality (a failing record is never
    accepted, so its quality is its verdict's, never None), then its iteration."""
    return record.verdict.quality, record.iteration


def run_campaign(
    runner: Runner,
    settings: Settings,
    examples: Sequence[Example] = (),
    progress: ProgressListener | None = None,
    *,
    warn: bool = True,
) -> Result:
    """Run the campaign ``settings`` describe through ``runner``, replaying ``examples`` first;
    ``progress`` hears where it is after every scenario and shrinking step. Warns with
    :class:`pytest_drt.DrtVacuousWarning` when the settings cannot find anything.

    Raises ValueError for an example cell outside the grid or one that cannot hold an obstacle.
    """
    if warn:
        for reason in vacuous_reasons(settings):
            warnings.warn(DrtVacuousWarning(f"pytest-drt: this campaign tests nothing useful: {reason}"), stacklevel=2)
    if settings.chains > 1:
        return run_chains(runner, settings, examples, progress)
    return Campaign(runner, settings, examples, progress).run()


class _Shared:
    """A runner entered once for several campaigns: theirs enter and leave it without effect."""

    def __init__(self, runner: Runner) -> None:
        self.runner = runner
        self.parallelism = parallelism_of(runner)

    def run(self, calls: Sequence[Call]) -> list[Trial]:
        return self.runner.run(calls)

    def __enter__(self) -> _Shared:
        return self

    def __exit__(self, *exc: object) -> None:
        return None


def run_chains(
    runner: Runner, settings: Settings, examples: Sequence[Example] = (), progress: ProgressListener | None = None
) -> Result:
    """``chains`` independent campaigns, chain k from :func:`pytest_drt.seeds.chain_seed`, merged
    into one result (see :func:`merge_chains`). Chain 0 replays the examples first; when one of them
    fails, the other chains do not run. With a runner that makes several calls at once, the chains
    run side by side (their calls share it); otherwise one after the other. The result is the same
    either way."""
    seeds = [chain_seed(settings.seed, index) for index in range(settings.chains)]
    each = [replace(settings, seed=seed, chains=1) for seed in seeds]
    started = time.perf_counter()
    results: list[Result] = []
    with runner:
        shared = _Shared(runner)
        try:
            first = Campaign(shared, each[0], examples, progress, 0).run()
            results.append(first)
            if first.history or not first.replays:  # a failing replay: the search, and the chains, did not run
                if shared.parallelism > 1:
                    results += _side_by_side(shared, each[1:])
                else:
                    results += [Campaign(shared, each[k], (), progress, k).run() for k in range(1, len(each))]
        except BaseException as stopped:  # Ctrl-C, or a harness stopping the test: keep the finished chains
            if isinstance(stopped, _ChainsInterrupted):
                found = [*results, *stopped.chains]
            else:
                partial = partial_result(stopped)
                if partial is None:
                    raise
                found = [*results, partial]
            merged = merge_chains(settings, found, started, interrupted=True)
            if isinstance(stopped, CampaignInterrupted):
                raise CampaignInterrupted(merged) from stopped
            _attach(stopped, merged)
            raise
    return merge_chains(settings, results, started)


class _ChainsInterrupted(CampaignInterrupted):
    """Chains running side by side were stopped: what each had found, in chain order."""

    def __init__(self, chains: list[Result]) -> None:
        super().__init__(chains[0])
        self.chains = chains


def _side_by_side(shared: _Shared, each: Sequence[Settings]) -> list[Result]:
    """Chains 1.. as threads that share the runner; Ctrl-C (in this thread) stops them all."""
    stop = threading.Event()
    campaigns = [Campaign(shared, settings, (), None, index, stop) for index, settings in enumerate(each, start=1)]
    with ThreadPoolExecutor(len(campaigns), thread_name_prefix="pytest-drt-chain") as pool:
        futures = [pool.submit(campaign.run) for campaign in campaigns]
        try:
            return [future.result() for future in futures]
        except BaseException:
            stop.set()
            found = []
            for future in futures:
                try:
                    found.append(future.result())
                except CampaignInterrupted as stopped:
                    found.append(stopped.drt_result)
            raise _ChainsInterrupted(found) from None


def merge_chains(settings: Settings, results: Sequence[Result], started: float, interrupted: bool = False) -> Result:
    """The chains' results as one, in chain order: their scenarios and reproductions one chain after
    the other (each record knows its ``chain``), chain 0's replays and final profile. The failure
    it reports is the first one, in chain order, that is not waived."""
    return Result(
        settings=settings,
        history=tuple(record for result in results for record in result.history),
        profile=results[0].profile if results else None,
        seconds=time.perf_counter() - started,
        planner_seconds=sum(result.planner_seconds for result in results),
        interrupted=interrupted or any(result.interrupted for result in results),
        replays=results[0].replays if results else (),
        reproductions=tuple(reproduction for result in results for reproduction in result.reproductions),
        stopped=next((result.stopped for result in results if result.stopped), None),
    )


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
    return run_campaign(runner, settings, warn=False)


def falsify(
    planner: Planner,
    budget: float,
    *,
    examples: Sequence[Example] = (),
    runner: Runner | None = None,
    executor: Executor | None = None,
    **settings: Any,
) -> Result:
    """Run a DRT campaign against ``planner`` and return what it found.

    ``budget`` is the longest acceptable path; ``settings`` takes the names of
    :class:`pytest_drt.Settings` (``iterations``, ``grid``, ``region``, ``start``, ``goal``,
    ``seed`` (default 0), ``strategy``, ``explore``, ``fail_on``, ``repeats``, ``confirm``,
    ``workers``, ... : the README's settings table). ``examples`` are layouts replayed before the
    search, as :class:`pytest_drt.Example`. The planner calls go to ``runner`` when given, else
    to ``executor`` (any ``concurrent.futures.Executor``: a ``ProcessPoolExecutor``, a Dask
    client's ``get_executor()``), else to what ``settings`` ask for (:func:`make_runner`). Raises
    :class:`pytest_drt.SettingsError` for a bad setting.
    """
    chosen = make_settings(budget=budget, **settings)
    if runner is None:
        runner = make_runner(planner, chosen, executor)
    return run_campaign(runner, chosen, examples)
