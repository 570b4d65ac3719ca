"""The campaign: the paper's loop of sample, plan, judge and update. No pytest in here."""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from .oracle import examine
from .result import Result, ScenarioRecord
from .scenario import Scenario, Workspace
from .seeds import scenario_seed
from .settings import Settings, make_settings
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
    planner: Planner, scenario: Scenario, budget: float, iteration: int, profile: np.ndarray
) -> ScenarioRecord:
    """Plan one scenario and judge the answer."""
    answer = call_planner(planner, scenario)
    verdict, points = examine(answer.path, scenario, budget, traceback=answer.traceback)
    return ScenarioRecord(iteration, scenario.seed, scenario.matrix, profile, verdict, points, answer.seconds)


def sample_matrix(rng: np.random.Generator, profile: np.ndarray, workspace: Workspace) -> np.ndarray:
    """C ~ Bernoulli(X), cell by cell; cells that cannot hold an obstacle stay free."""
    matrix: np.ndarray = (rng.random(profile.shape) < profile) & workspace.can_hold
    return matrix


def run_campaign(planner: Planner, settings: Settings) -> Result:
    """Run the campaign ``settings`` describe against ``planner``."""
    if not callable(planner):
        raise TypeError(f"planner must be a callable taking a Scenario, got {planner!r}")
    started = time.perf_counter()
    workspace = Workspace.from_settings(settings)
    strategy = make_strategy(settings)
    rng = np.random.default_rng(settings.seed)
    history: list[ScenarioRecord] = []

    def result(interrupted: bool = False) -> Result:
        return Result(
            settings=settings,
            history=tuple(history),
            profile=strategy.profile.copy(),
            seconds=time.perf_counter() - started,
            planner_seconds=sum(record.planner_seconds for record in history),
            interrupted=interrupted,
        )

    try:
        for iteration in range(1, settings.iterations + 1):
            profile = strategy.profile.copy()
            profile.flags.writeable = False
            matrix = sample_matrix(rng, profile, workspace)
            scenario = workspace.scenario(matrix, scenario_seed(settings.seed, iteration))
            record = run_scenario(planner, scenario, settings.budget, iteration, profile)
            history.append(record)
            strategy.observe(scenario.matrix, record.quality)
            if record.failed and not settings.explore:
                break
    except KeyboardInterrupt as interrupt:
        raise CampaignInterrupted(result(interrupted=True)) from interrupt
    return result()


def falsify(planner: Planner, budget: float, **settings: Any) -> Result:
    """Run a DRT campaign against ``planner`` and return what it found.

    ``budget`` is the longest acceptable path; ``settings`` takes the names of
    :class:`pytest_drt.Settings` (``iterations``, ``grid``, ``region``, ``start``, ``goal``,
    ``seed`` (default 0), ``strategy``, ``delta``, ``delta_prime``, ``initial``, ``explore``).
    Raises :class:`pytest_drt.SettingsError` for a bad setting.
    """
    return run_campaign(planner, make_settings(budget=budget, **settings))
