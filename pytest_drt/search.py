"""One campaign: replays first, then the paper's loop of sample, plan, judge and update, with the
failures handed to the reproduction pipeline, and the result assembled at the end (or when it is
stopped). No pytest in here; every planner call goes through the runner.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence

import numpy as np

from .progress import CampaignInterrupted, Progress, ProgressListener, StopControl, StopListener
from .records import ScenarioRecord
from .reproduction import Reproducer
from .result import Result
from .runner import Call, Runner
from .scenario import Example, Workspace
from .seeds import scenario_seed, trial_seed
from .settings import Settings
from .shrink import plan_layout
from .strategies import make_strategy
from .verdicts import Judge

PROFILES_KEPT = 32
"""At most about this many scenario records of a campaign keep a copy of the profile X they were
drawn from (evenly spaced, the first included): the report draws a few, and a copy per scenario
would cost 320 kB each on a 200 x 200 grid."""


def keeps_profile(iteration: int, iterations: int) -> bool:
    """Whether the record of ``iteration`` (1-based) of a campaign of ``iterations`` keeps its profile."""
    stride = max(1, math.ceil(iterations / PROFILES_KEPT))
    return (iteration - 1) % stride == 0


class Campaign:
    """One campaign's state: replays first, then the search, its failures reproduced as they come
    (or, with ``explore``, the worst of each kind at the end)."""

    def __init__(
        self,
        runner: Runner,
        settings: Settings,
        examples: Sequence[Example] = (),
        progress: ProgressListener | None = None,
        chain: int = 0,
        stop: threading.Event | None = None,
        on_stopped: StopListener | None = None,
    ) -> None:
        self.runner = runner
        self.progress = progress
        self.on_stopped = on_stopped
        self.settings = settings
        self.control = StopControl(settings.max_time, stop)
        self.workspace = Workspace.from_settings(settings)
        self.judge = Judge(settings, chain)
        self.examples = tuple(examples)
        self.matrices = [self.workspace.matrix(example.obstacles) for example in self.examples]
        self.strategy = make_strategy(settings)
        self.reproducer = Reproducer(runner, self.judge, self.workspace, settings, self.control, self.report)
        self.replays: list[ScenarioRecord] = []
        self.history: list[ScenarioRecord] = []
        self.longest: float | None = None
        self.search_failures = 0
        """Failing search scenarios so far (counted as they come, for the progress line)."""

    def report(self, phase: str) -> None:
        """Tell the progress listener where the campaign is (and stop when asked to)."""
        self.control.check()
        if self.progress is None:
            return
        failures = sum(record.failed for record in self.replays) + self.search_failures
        self.progress(
            Progress(
                phase,
                len(self.history),
                self.settings.iterations,
                failures,
                self.longest,
                self.control.elapsed,
                self.control.remaining,
                self.reproducer.calls_spent,
            )
        )

    def run(self) -> Result:
        """The campaign's result. Stopped early, it hands what it found to ``on_stopped`` first,
        and a Ctrl-C becomes :class:`CampaignInterrupted` carrying it."""
        try:
            with self.runner:
                try:
                    if not self.replay():
                        self.search()
                finally:
                    self.strategy.close()
        except BaseException as stopped:  # Ctrl-C, SIGTERM, a test harness stopping the test (pytest-timeout)
            partial = self.result(interrupted=True)
            if self.on_stopped is not None:
                self.on_stopped(partial)
            if isinstance(stopped, KeyboardInterrupt) and not isinstance(stopped, CampaignInterrupted):
                raise CampaignInterrupted(partial) from stopped
            raise
        return self.result()

    def replay(self) -> bool:
        """Run the examples in order, planned the way shrinking plans a layout (its seed, and with
        ``shrink_seeds`` > 1 the seeds derived from it), each failing one reproduced; True (and stop)
        at the first that fails and is not waived. With ``explore`` every example runs and the
        search follows (False), unless time runs out."""
        settings = self.settings
        for index, (example, matrix) in enumerate(zip(self.examples, self.matrices), start=1):
            if self.control.out_of_time():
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
            record.saved_kind = example.saved_kind  # a saved failure's kind when saved (None for others)
            self.replays.append(record)
            if record.failed and not self.reproducer.reproduce(record, example).waived and not settings.explore:
                return True
        return False

    def search(self) -> None:
        """The search: the strategy proposes a batch of layouts (DRT: one, the paper's loop), each is
        planned and judged, the strategy learns from their outcomes. Without ``explore`` it stops at
        the first batch with a failure that is not waived (the worst of each failing kind in the
        batch is reproduced);
        with it, the worst failure of each kind is reproduced."""
        settings = self.settings
        iteration = 0
        while iteration < settings.iterations and not self.control.out_of_time():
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
            self.strategy.observe(records)
            if not settings.explore and self.reproducer.reproduce_batch(records):
                return
        if settings.explore:
            self.reproducer.reproduce_each_kind(self.history)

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

    def result(self, interrupted: bool = False) -> Result:
        """What the campaign found: interrupted while shrinking or confirming, the smallest failing
        layout so far stands for the failure under way."""
        reproductions = self.reproducer.so_far()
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
            seconds=time.perf_counter() - self.control.started,
            planner_seconds=planner_seconds,
            interrupted=interrupted,
            replays=tuple(self.replays),
            reproductions=tuple(reproductions),
            stopped=self.control.stopped,
            planner_randomness=planner_randomness(self.runner),
        )


def planner_randomness(runner: Runner) -> str | None:
    """The runner's planner's ``drt_randomness``: a phrase naming what its seed does not fix, for
    planners that know it (:class:`pytest_drt.ompl.OmplPlanner` for PRM and the anytime planners);
    None for any other (a runner of one's own need not hold a planner)."""
    note = getattr(getattr(runner, "planner", None), "drt_randomness", None)
    return note if isinstance(note, str) and note else None
