"""The ``drt_scenarios`` fixture and the object it gives a test: one campaign, run by its one
``check()``, its result handed to the sinks (report, failure database, JUnit, other plugins' hooks)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import pytest

from ..settings import Settings
from .keys import CAMPAIGNS_KEY, CONFIG_KEY, DASK_KEY, EXAMPLES_KEY, SETTINGS_KEY
from .markers import marker_options
from .options import OPTION_DASK, cwd_relative, rerun_hint
from .progress import ProgressDisplay
from .saved import SavedFailures, failure_store
from .sinks import DatabaseSink, HookSink, JUnitSink, ReportSink, Sink

if TYPE_CHECKING:
    from ..executors import DaskSession
    from ..result import Result
    from ..scenario import Example

FIXTURE = "drt_scenarios"


class DrtScenarios:
    """The ``drt_scenarios`` fixture: runs this test's campaign against a planner."""

    def __init__(
        self,
        settings: Settings,
        rerun: str,
        examples: list[Example],
        saved: SavedFailures | None,
        sinks: list[Sink],
        compare: str | None,
        progress: ProgressDisplay,
        item: pytest.Item,
        dask: DaskSession | None = None,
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
        """True once :meth:`check` was called (a test that never calls it fails, one that calls it
        twice too)."""
        self._item = item
        """The test: warnings name its line."""

    def check(self, planner: Callable[[Any], Any]) -> Result:
        """Run the campaign against ``planner``; fail the test if it finds a failing scenario.

        ``planner`` is any callable taking a :class:`pytest_drt.Scenario` and returning a list of
        (x, y) points from start to goal, or None when it finds no path. The ``drt_example``
        layouts run first, then the failures saved by earlier runs, then the search. Returns the
        :class:`pytest_drt.Result` when no scenario failed.
        """
        __tracebackhide__ = True
        if self.checked:  # a second campaign would share the test's seed, saved failures and summary row
            pytest.fail(
                f"{self._item.nodeid}: drt_scenarios.check() was already called in this test: a test runs one "
                "campaign (its seed, its saved failures and its summary row are the test's); check several "
                "planners with @pytest.mark.parametrize('planner', [...]) and one check(planner) each",
                pytrace=False,
            )
        self.checked = True
        from ..campaign import compare_with_random, make_runner, run_campaign, vacuous_warnings
        from ..message import failure_text
        from ..result import stopped_warning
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
            unpicklable = str(error)
        else:
            unpicklable = ""
        if unpicklable:  # failed outside the except: the report shows the message once, not chained
            pytest.fail(f"usage error: {unpicklable}", pytrace=False)
        for warning in vacuous_warnings(self.settings):  # at the test's own line, as pytest's warnings are
            self._warn(warning)
        try:
            result = run_campaign(
                runner, self.settings, replays, self._progress, warn=False, on_stopped=self._keep_stopped
            )
        finally:
            self._progress.finish()
        data = self._keep(result)
        if self._compare == "random" and result.history and result.settings.strategy != "random":  # not itself
            self._keep(compare_with_random(runner, result), "comparison")
        if not result.passed:
            pytest.fail(failure_text(data), pytrace=False)
        if (cut_short := stopped_warning(result)) is not None:
            self._warn(cut_short)
        return result

    def _warn(self, warning: Warning) -> None:
        """Warn at the test's line; under ``-W error::...`` the warning fails the test with its own
        words (raised from pytest's ``Node.warn``, its traceback would show pytest's source)."""
        __tracebackhide__ = True
        try:
            self._item.warn(warning)
        except type(warning) as raised:
            pytest.fail(f"{type(raised).__name__}: {raised}", pytrace=False)

    def _keep_stopped(self, partial: Result) -> None:
        """Ctrl-C, SIGTERM, pytest-timeout: what the campaign found before it stopped is not lost."""
        from .stopping import signals_held

        with signals_held():
            self._keep(partial)

    def _keep(self, result: Result, role: str = "main") -> dict[str, Any]:
        """Turn a finished (or stopped) campaign into plain data, once, and hand both to the sinks:
        report, JUnit, database, other plugins' hooks."""
        from ..outcome import campaign_data

        self.results.append(result)
        data = campaign_data(result, role, rerun=self.rerun)
        for sink in self.sinks:
            sink.receive(result, data, role)
        return data


@pytest.fixture
def drt_scenarios(request: pytest.FixtureRequest) -> DrtScenarios:
    """This test's DRT campaign, set by its ``@pytest.mark.drt`` marker: ``drt_scenarios.check(planner)``."""
    item = request.node
    settings = item.stash.get(SETTINGS_KEY, None)
    if settings is None:
        pytest.fail(f"{item.nodeid}: the {FIXTURE} fixture needs a @pytest.mark.drt(budget=...) marker", pytrace=False)
    drt = request.config.stash[CONFIG_KEY]
    store = failure_store(drt)
    saved = None if store is None else SavedFailures(store, item.nodeid, settings)
    campaigns: list[dict[str, Any]] = []
    item.stash[CAMPAIGNS_KEY] = campaigns
    rerun = rerun_hint(cwd_relative(request.config, item.nodeid), "seed" in marker_options(item), drt)
    sinks: list[Sink] = [ReportSink(campaigns), JUnitSink(item.user_properties)]
    if saved is not None:
        sinks.append(DatabaseSink(saved))
    sinks.append(HookSink(item))
    progress = ProgressDisplay(request.config, item.nodeid)
    dask = dask_session(request.config) if drt.dask else None
    return DrtScenarios(settings, rerun, item.stash[EXAMPLES_KEY], saved, sinks, drt.compare, progress, item, dask)


def dask_session(config: pytest.Config) -> DaskSession:
    """The session's Dask client, connected on the first drt test that needs it (closed at
    unconfigure). A scheduler it cannot reach ends the session as a usage error (exit code 4), once:
    every drt test after would wait for the connection's timeout again (30 s each)."""
    session = config.stash.get(DASK_KEY, None)
    if session is None:
        from ..executors import DaskSession

        drt = config.stash[CONFIG_KEY]
        try:
            session = DaskSession(str(drt.dask))
        except (ImportError, OSError) as error:
            pytest.exit(f"{OPTION_DASK}={drt.dask}: {error}", returncode=pytest.ExitCode.USAGE_ERROR)
        config.stash[DASK_KEY] = session
    return session
