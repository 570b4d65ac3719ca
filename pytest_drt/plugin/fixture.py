"""The ``drt_scenarios`` fixture's object, and the glue between a test and its saved failures."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import pytest

from ..settings import Settings

if TYPE_CHECKING:
    from ..database import FailureDatabase, SavedFailure
    from ..result import Result
    from ..scenario import Example
    from .sinks import Sink


class DrtDatabaseWarning(pytest.PytestWarning):
    """A file of the failure database could not be used and was ignored."""


class SavedFailures:
    """This test's entries in the failure database: loaded when the fixture starts, updated after
    each campaign (so an interrupted session keeps what it found). At most ``max_saved`` of them
    are replayed, the newest first, and at most ``max_saved`` are kept."""

    def __init__(self, database: FailureDatabase, nodeid: str, settings: Settings) -> None:
        from ..database import DatabaseProblem
        from ..scenario import Workspace

        self.database = database
        self.nodeid = nodeid
        self.max_saved = settings.max_saved
        self.entries: list[SavedFailure] = []
        """Oldest first, as in the file."""
        try:
            loaded = database.load(nodeid)
        except DatabaseProblem as problem:
            _warn(f"ignored: {problem}")
            loaded = []
        workspace = Workspace.from_settings(settings)
        for entry in loaded:
            try:
                if entry.grid != settings.grid:
                    raise ValueError(f"saved for a {entry.grid} grid, the test now has {settings.grid}")
                workspace.matrix(entry.obstacles)
            except ValueError as error:
                _warn(f"dropped a saved failure of {nodeid} in {database.path(nodeid)}: {error}")
                continue
            self.entries.append(entry)
        if len(self.entries) != len(loaded):
            self.save(self.entries)

    def examples(self) -> list[Example]:
        """The saved failures to replay: the newest ``max_saved``, newest first."""
        from ..database import replayed

        return [entry.example() for entry in replayed(self.entries, self.max_saved)]

    def record(self, result: Result) -> None:
        from ..database import updated

        self.save(updated(self.entries, result))

    def save(self, entries: list[SavedFailure]) -> None:
        """Write ``entries`` (oldest first), the newest ``max_saved`` of them; warn if that fails."""
        from ..database import DatabaseProblem, newest

        entries = newest(entries, self.max_saved)
        try:
            self.database.save(self.nodeid, entries)
        except (OSError, DatabaseProblem) as error:
            _warn(f"could not save failures of {self.nodeid} in {self.database.path(self.nodeid)}: {error}")
            return
        self.entries = entries


def _warn(text: str) -> None:
    warnings.warn(DrtDatabaseWarning(f"pytest-drt failure database: {text}"), stacklevel=3)


class DrtScenarios:
    """The ``drt_scenarios`` fixture: runs this test's campaign against a planner."""

    def __init__(
        self,
        settings: Settings,
        rerun: str,
        examples: list[Example],
        saved: SavedFailures | None,
        sinks: list[Sink],
        compare: str | None = None,
        progress: Callable[[Any], None] | None = None,
        dask: Any = None,
    ) -> None:
        self.settings = settings
        """This test's validated campaign settings."""
        self.rerun = rerun
        """The command that repeats this test's campaign."""
        self.results: list[Result] = []
        """Results of the campaigns run so far in this test."""
        self.examples = examples
        """The ``drt_example`` layouts, replayed first."""
        self.saved = saved
        """This test's saved failures, replayed after the examples (None without the database)."""
        self.sinks = sinks
        """Where each finished campaign goes (:mod:`pytest_drt.plugin.sinks`)."""
        self._compare = compare
        self._progress = progress
        self._dask = dask
        self.checked = False
        """True once :meth:`check` was called (a test that never calls it fails)."""

    def check(self, planner: Callable[[Any], Any]) -> Result:
        """Run the campaign against ``planner``; fail the test if it finds a failing scenario.

        ``planner`` is any callable taking a :class:`pytest_drt.Scenario` and returning a list of
        (x, y) points from start to goal, or None when it finds no path. The ``drt_example``
        layouts run first, then the failures saved by earlier runs, then the search. Returns the
        :class:`pytest_drt.Result` when no scenario failed.
        """
        __tracebackhide__ = True
        self.checked = True
        from ..campaign import compare_with_random, make_runner, partial_result, run_campaign
        from ..message import failure_message
        from ..worker import PlannerNotPicklable

        if not callable(planner):
            pytest.fail(
                f"drt_scenarios.check() needs a planner callable (scenario -> path), got {planner!r}", pytrace=False
            )
        replays = self.examples + (self.saved.examples() if self.saved is not None else [])
        try:
            if self._dask is not None:
                runner = make_runner(planner, self.settings, self._dask.executor, self._dask.parallelism)
            else:
                runner = make_runner(planner, self.settings)
        except PlannerNotPicklable as error:
            pytest.fail(f"usage error: {error}", pytrace=False)
        try:
            result = run_campaign(runner, self.settings, replays, self._progress)
        except BaseException as stopped:  # Ctrl-C, SIGTERM, pytest-timeout: nothing found is lost
            partial = partial_result(stopped)  # what the campaign found before it stopped
            if partial is not None:
                from .stopping import signals_held

                with signals_held():
                    self._keep(partial)
            raise
        finally:
            finish = getattr(self._progress, "finish", None)
            if finish is not None:
                finish()
        self._keep(result)
        if self._compare == "random" and result.history:
            self._keep(compare_with_random(runner, result), "comparison")
        if not result.passed:
            pytest.fail(failure_message(result, rerun=self.rerun), pytrace=False)
        return result

    def _keep(self, result: Result, role: str = "main") -> None:
        """Hand a finished (or stopped) campaign to the sinks: report, database, JUnit."""
        self.results.append(result)
        for sink in self.sinks:
            sink.receive(result, role)
