"""The campaign's entry points: :func:`falsify` (a planner and settings in, a result out),
:func:`run_campaign` (settings and a runner), :func:`compare_with_random` and :func:`make_runner`.
The loop is :class:`pytest_drt.search.Campaign`, the reproduction pipeline
:mod:`pytest_drt.reproduction`, chains :mod:`pytest_drt.chains`. No pytest in here.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import replace
from typing import Any

from .chains import merge_chains, run_chains
from .progress import CampaignInterrupted, Progress, ProgressListener, StopListener
from .result import Result, stopped_warning
from .runner import InProcessRunner, Planner, Runner
from .scenario import Example
from .search import Campaign, keeps_profile
from .seeds import comparison_seed
from .settings import DrtVacuousWarning, Settings, make_settings, vacuous_reasons, worker_count

__all__ = [
    "Campaign",
    "CampaignInterrupted",
    "Progress",
    "ProgressListener",
    "StopListener",
    "compare_with_random",
    "falsify",
    "keeps_profile",
    "make_runner",
    "merge_chains",
    "run_campaign",
]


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


def run_campaign(
    runner: Runner,
    settings: Settings,
    examples: Sequence[Example] = (),
    progress: ProgressListener | None = None,
    *,
    warn: bool = True,
    on_stopped: StopListener | None = None,
) -> Result:
    """Run the campaign ``settings`` describe through ``runner``, replaying ``examples`` first;
    ``progress`` hears where it is after every scenario and shrinking step; ``on_stopped`` hears
    what it had found when something stops it early (Ctrl-C, SIGTERM, pytest-timeout), before the
    exception goes on (a Ctrl-C as :class:`CampaignInterrupted`, which carries it too). Warns with
    :class:`pytest_drt.DrtVacuousWarning` when the settings cannot find anything.

    Raises ValueError for an example cell outside the grid or one that cannot hold an obstacle, and
    TypeError for a runner without the members of :class:`pytest_drt.Runner`.
    """
    if not isinstance(runner, Runner):
        members = {"run": "run(calls)", "parallelism": "parallelism", "__enter__": "__enter__", "__exit__": "__exit__"}
        lacks = " and ".join(shown for name, shown in members.items() if not hasattr(runner, name))
        raise TypeError(
            f"runner must have run(calls), parallelism, __enter__ and __exit__ (pytest_drt.Runner); {runner!r} lacks "
            f"{lacks or 'one of them'}"
        )
    if warn:
        warn_if_vacuous(settings, stacklevel=3)
    if settings.chains > 1:
        return run_chains(runner, settings, examples, progress, on_stopped)
    return Campaign(runner, settings, examples, progress, on_stopped=on_stopped).run()


def vacuous_warnings(settings: Settings) -> list[DrtVacuousWarning]:
    """The :class:`pytest_drt.DrtVacuousWarning` of each reason these settings test nothing useful."""
    nothing = [f"this campaign tests nothing useful: {reason}" for reason in vacuous_reasons(settings)]
    return [DrtVacuousWarning(f"pytest-drt: {text}") for text in [*nothing, *open_line_reasons(settings)]]


def open_line_reasons(settings: Settings) -> list[str]:
    """Why no layout can block the straight line from start to goal (it runs along cell borders,
    b from every circle, say), when a path that long meets the budget; empty otherwise."""
    import numpy as np

    from .scenario import Workspace

    if settings.start == settings.goal or settings.budget < math.dist(settings.start, settings.goal):
        return []  # vacuous_reasons says so already
    workspace = Workspace.from_settings(settings)
    full = workspace.scenario(np.ones(workspace.grid, dtype=bool), 1)
    if not full.segment_is_free(*settings.start, *settings.goal, clearance=settings.robot_radius):
        return []
    return [
        f"no layout can block the straight line from start {settings.start} to goal {settings.goal}: it stays "
        "clear of every circle even with every cell occupied (it runs between them, along cell borders for one), "
        "so a planner that tries it first never fails; move the start or the goal, or change the grid or the region"
    ]


def warn_if_vacuous(settings: Settings, stacklevel: int = 2) -> None:
    """Issue :func:`vacuous_warnings`, at the line ``stacklevel`` frames up (2: the caller's)."""
    for warning in vacuous_warnings(settings):
        warnings.warn(warning, stacklevel=stacklevel)


def compare_with_random(runner: Runner, result: Result) -> Result:
    """Pure random testing beside ``result``'s campaign: as many scenarios (one campaign of them,
    whatever its ``chains``), its own seed (:func:`pytest_drt.seeds.comparison_seed`), every
    iteration run, nothing shrunk or confirmed."""
    settings = replace(
        result.settings,
        strategy="random",
        seed=comparison_seed(result.settings.seed),
        iterations=max(len(result.history), 1),
        chains=1,  # the history holds every chain's scenarios already
        explore=True,
        shrink=False,
        confirm=0,
        min_fail_rate=0.0,
    )
    return run_campaign(runner, settings, warn=False)


def falsify(
    planner: Planner,
    budget: float | None = None,
    *,
    examples: Sequence[Example] = (),
    runner: Runner | None = None,
    executor: Executor | None = None,
    on_stopped: StopListener | None = None,
    **settings: Any,
) -> Result:
    """Run a DRT campaign against ``planner`` and return what it found.

    ``budget`` is the longest acceptable path (required unless ``ratio`` is given); ``settings`` takes the names of
    :class:`pytest_drt.Settings` (``iterations``, ``grid``, ``region``, ``start``, ``goal``,
    ``seed`` (default 0), ``strategy``, ``explore``, ``fail_on``, ``repeats``, ``confirm``,
    ``workers``, ... : docs/reference/settings.md). ``examples`` are layouts replayed before the
    search, as :class:`pytest_drt.Example`. The planner calls go to ``runner`` when given, else
    to ``executor`` (any ``concurrent.futures.Executor``: a ``ProcessPoolExecutor``, a Dask
    client's ``get_executor()``), else to what ``settings`` ask for (:func:`make_runner`).
    ``on_stopped`` hears what the campaign had found if something stops it early (see
    :func:`run_campaign`). Raises :class:`pytest_drt.SettingsError` for a bad setting.
    """
    chosen = make_settings(**settings) if budget is None else make_settings(budget=budget, **settings)
    if runner is None:
        runner = make_runner(planner, chosen, executor)
    warn_if_vacuous(chosen, stacklevel=3)  # at the line that called falsify
    result = run_campaign(runner, chosen, examples, warn=False, on_stopped=on_stopped)
    if (cut_short := stopped_warning(result)) is not None:
        warnings.warn(cut_short, stacklevel=2)
    return result
