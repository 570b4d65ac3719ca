"""The campaign: the paper's loop of sample, plan, judge and update. No pytest in here."""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .oracle import examine
from .result import Result, ScenarioRecord
from .scenario import Example, Scenario, Workspace
from .seeds import scenario_seed
from .settings import Settings, make_settings
from .shrink import Minimal, Shrinker
from .strategies import make_strategy

Planner = Callable[[Scenario], Any]
"""Any callable: scenario -> list of (x, y) points, or None when it finds no path."""


@dataclass(frozen=True)
class PlannerAnswer:
    """What one planner call gave: a path (anything), or the traceback of what it raised."""

    path: Any
    traceback: str | None
    seconds: float


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during a campaign: still a KeyboardInterrupt, carrying the result found so far."""

    def __init__(self, result: Result) -> None:
        super().__init__(f"campaign interrupted after {len(result.history)} scenarios")
        self.result = result


def call_planner(planner: Planner, scenario: Scenario) -> PlannerAnswer:
    """Call the planner once. Every planner call of the engine goes through here.

    An exception (or ``sys.exit``) inside the planner becomes a traceback, never a crash; a
    generator answer is consumed here, so that its exceptions count as the planner's.
    """
    started = time.perf_counter()
    try:
        path = planner(scenario)
        if isinstance(path, Iterator):
            path = list(path)
    except (Exception, SystemExit) as exc:
        lines = traceback.format_exception(type(exc), exc, exc.__traceback__.tb_next if exc.__traceback__ else None)
        return PlannerAnswer(None, "".join(lines), time.perf_counter() - started)
    return PlannerAnswer(path, None, time.perf_counter() - started)


def run_scenario(
    planner: Planner,
    scenario: Scenario,
    budget: float,
    iteration: int,
    profile: np.ndarray | None,
    origin: str = "search",
) -> ScenarioRecord:
    """Plan one scenario and judge the answer."""
    answer = call_planner(planner, scenario)
    verdict, points = examine(answer.path, scenario, budget, traceback=answer.traceback)
    return ScenarioRecord(iteration, scenario.seed, scenario.matrix, profile, verdict, points, answer.seconds, origin)


def sample_matrix(rng: np.random.Generator, profile: np.ndarray, workspace: Workspace) -> np.ndarray:
    """C ~ Bernoulli(X), cell by cell; cells that cannot hold an obstacle stay free."""
    matrix: np.ndarray = (rng.random(profile.shape) < profile) & workspace.can_hold
    return matrix


class Campaign:
    """One campaign's state: replays first, then the search, then shrinking the failure found."""

    def __init__(self, planner: Planner, settings: Settings, examples: Sequence[Example] = ()) -> None:
        if not callable(planner):
            raise TypeError(f"planner must be a callable taking a Scenario, got {planner!r}")
        self.planner = planner
        self.settings = settings
        self.workspace = Workspace.from_settings(settings)
        self.examples = tuple(examples)
        self.matrices = [self.workspace.matrix(example.obstacles) for example in self.examples]
        self.strategy = make_strategy(settings)
        self.replays: list[ScenarioRecord] = []
        self.history: list[ScenarioRecord] = []
        self.shrinker: Shrinker | None = None
        self.minimal: Minimal | None = None
        self.started = time.perf_counter()

    def run(self) -> Result:
        try:
            if not self.replay():
                self.search()
            self.shrink()
        except KeyboardInterrupt as interrupt:
            raise CampaignInterrupted(self.result(interrupted=True)) from interrupt
        return self.result()

    def replay(self) -> bool:
        """Run the examples in order; True (and stop) at the first that fails."""
        for index, (example, matrix) in enumerate(zip(self.examples, self.matrices), start=1):
            scenario = self.workspace.scenario(matrix, example.seed)
            record = run_scenario(self.planner, scenario, self.settings.budget, index, None, example.origin)
            self.replays.append(record)
            if record.failed:
                return True
        return False

    def search(self) -> None:
        """The paper's loop: sample C from X, plan, judge, update X."""
        settings, workspace = self.settings, self.workspace
        rng = np.random.default_rng(settings.seed)
        for iteration in range(1, settings.iterations + 1):
            profile = self.strategy.profile.copy()
            profile.flags.writeable = False
            matrix = sample_matrix(rng, profile, workspace)
            scenario = workspace.scenario(matrix, scenario_seed(settings.seed, iteration))
            record = run_scenario(self.planner, scenario, settings.budget, iteration, profile)
            self.history.append(record)
            self.strategy.observe(scenario.matrix, record.quality)
            if record.failed and not settings.explore:
                break

    def shrink(self) -> None:
        failure = self.result().failure
        if failure is None or not self.settings.shrink:
            return

        def run(matrix: np.ndarray, seed: int) -> ScenarioRecord:
            scenario = self.workspace.scenario(matrix, seed)
            return run_scenario(self.planner, scenario, self.settings.budget, failure.iteration, None, "shrink")

        self.shrinker = Shrinker(
            self.workspace,
            failure,
            run,
            max_calls=self.settings.shrink_calls,
            max_seconds=self.settings.shrink_time,
        )
        self.minimal = self.shrinker.shrink()

    def result(self, interrupted: bool = False) -> Result:
        records = self.replays + self.history
        minimal = self.minimal
        if minimal is None and self.shrinker is not None:  # interrupted while shrinking: the best so far
            minimal = self.shrinker.result("interrupted")
        return Result(
            settings=self.settings,
            history=tuple(self.history),
            profile=self.strategy.profile.copy(),
            seconds=time.perf_counter() - self.started,
            planner_seconds=sum(record.planner_seconds for record in records)
            + (minimal.planner_seconds if minimal is not None else 0.0),
            interrupted=interrupted,
            replays=tuple(self.replays),
            minimal=minimal,
        )


def run_campaign(planner: Planner, settings: Settings, examples: Sequence[Example] = ()) -> Result:
    """Run the campaign ``settings`` describe against ``planner``, replaying ``examples`` first.

    Raises ValueError for an example cell outside the grid or one that cannot hold an obstacle.
    """
    return Campaign(planner, settings, examples).run()


def falsify(planner: Planner, budget: float, *, examples: Sequence[Example] = (), **settings: Any) -> Result:
    """Run a DRT campaign against ``planner`` and return what it found.

    ``budget`` is the longest acceptable path; ``settings`` takes the names of
    :class:`pytest_drt.Settings` (``iterations``, ``grid``, ``region``, ``start``, ``goal``,
    ``seed`` (default 0), ``strategy``, ``delta``, ``delta_prime``, ``initial``, ``explore``,
    ``shrink``, ``shrink_calls``, ``shrink_time``). ``examples`` are layouts replayed before the
    search, as :class:`pytest_drt.Example`. Raises :class:`pytest_drt.SettingsError` for a bad setting.
    """
    return run_campaign(planner, make_settings(budget=budget, **settings), examples)
