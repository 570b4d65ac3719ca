"""The pytest plugin's hooks. It only turns pytest's configuration into engine settings and
engine results into pytest outcomes and reports; the campaign itself is :func:`pytest_drt.falsify`.

The pieces: :mod:`.options` (command line, ini, the session's :class:`DrtConfig`), :mod:`.markers`
(markers to settings), :mod:`.fixture` (``drt_scenarios``), :mod:`.saved` (the failure database),
:mod:`.sinks` (where a campaign goes), :mod:`.reporting` (the summary and the reports),
:mod:`.stopping` (signals, the pytest-xdist spool), :mod:`.hookspecs` (hooks for other plugins).
Heavy imports (numpy, shapely, ompl) happen inside the fixture, never at plugin load.
"""

from __future__ import annotations

import sys
from typing import Any

import pytest

from .fixture import FIXTURE, DrtScenarios, drt_scenarios
from .keys import CAMPAIGNS_KEY, CONFIG_KEY, DASK_KEY, EXAMPLES_KEY, SETTINGS_KEY
from .markers import EXAMPLE_MARKER, EXAMPLE_MARKER_HELP, MARKER, MARKER_HELP, examples_for, settings_for
from .options import OPTION_REPORT, OPTION_REPORT_JSON, add_options, header, read_config, report_paths
from .stopping import SPOOL

__all__ = ["drt_scenarios"]


def pytest_addhooks(pluginmanager: pytest.PytestPluginManager) -> None:
    from . import hookspecs

    pluginmanager.add_hookspecs(hookspecs)


def pytest_addoption(parser: pytest.Parser) -> None:
    add_options(parser)


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", MARKER_HELP)
    config.addinivalue_line("markers", EXAMPLE_MARKER_HELP)
    config.stash[CONFIG_KEY] = drt = read_config(config)
    if not hasattr(config, "workerinput"):  # pytest-xdist workers only send their results
        from .reporting import DrtReporter

        paths = report_paths(config)
        reporter = DrtReporter(drt.base_seed, paths.get(OPTION_REPORT), paths.get(OPTION_REPORT_JSON))
        config.pluginmanager.register(reporter, "drt-reporter")
    from .stopping import install_signals

    install_signals(config)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Any:
    """A test that requests the fixture but never runs a campaign fails: it tested nothing."""
    outcome = yield
    scenarios = getattr(item, "funcargs", {}).get(FIXTURE)
    if isinstance(scenarios, DrtScenarios) and not scenarios.checked:
        pytest.fail(
            f"{item.nodeid} requests the {FIXTURE} fixture but never calls {FIXTURE}.check(planner): "
            "no campaign ran, so nothing was tested",
            pytrace=False,
        )
    return outcome


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    """Carry the test's campaigns on its call report as plain JSON (pytest-xdist sends it along)."""
    report = yield
    campaigns = item.stash.get(CAMPAIGNS_KEY, None)
    if call.when == "call" and campaigns:
        import json

        from .reporting import REPORT_ATTRIBUTE

        setattr(report, REPORT_ATTRIBUTE, json.dumps(campaigns, allow_nan=False))
        del item.stash[CAMPAIGNS_KEY]  # on the report now; what is left in stashes is unfinished
    return report


def _unfinished(session: pytest.Session) -> list[tuple[str, list[dict[str, Any]]]]:
    """The campaigns of tests that have no call report: the one Ctrl-C (or SIGTERM) stopped."""
    return [(item.nodeid, campaigns) for item in session.items if (campaigns := item.stash.get(CAMPAIGNS_KEY, None))]


@pytest.hookimpl(tryfirst=True)
def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """After Ctrl-C or SIGTERM, hand the stopped test's campaigns (kept by the fixture) to the reports;
    a pytest-xdist worker leaves them in the controller's spool directory."""
    unfinished = _unfinished(session)
    if not unfinished:
        return
    reporter = session.config.pluginmanager.get_plugin("drt-reporter")
    if reporter is not None:
        for nodeid, campaigns in unfinished:
            reporter.add_unfinished(nodeid, campaigns)
        return
    from .stopping import spool_unfinished

    spool_unfinished(session.config, unfinished)


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node: Any) -> None:
    """pytest-xdist: tell each worker where to leave a stopped test's campaigns."""
    reporter = node.config.pluginmanager.get_plugin("drt-reporter")
    if reporter is not None:
        node.workerinput[SPOOL] = str(reporter.spool())


def pytest_unconfigure(config: pytest.Config) -> None:
    from .stopping import restore_signals

    restore_signals(config)
    dask = config.stash.get(DASK_KEY, None)
    if dask is not None:
        dask.close()
        del config.stash[DASK_KEY]
    if "ompl" in sys.modules:  # a user's own OMPL planner may leave objects alive at exit
        from ..ompl import hide_exit_report

        hide_exit_report()


def pytest_report_header(config: pytest.Config) -> str:
    return header(config.stash[CONFIG_KEY])


def pytest_collection_finish(session: pytest.Session) -> None:
    """Validate every selected drt test before anything runs (after ``-k``, ``-m`` and ``--lf``
    chose them: a deselected test's marker does not stop the others); report all bad ones at once
    as a usage error, a line each."""
    drt = session.config.stash[CONFIG_KEY]
    problems: list[str] = []
    for item in session.items:
        if item.get_closest_marker(MARKER) is None:
            if FIXTURE in getattr(item, "fixturenames", ()):
                problems.append(f"{item.nodeid}: the {FIXTURE} fixture needs a @pytest.mark.drt(budget=...) marker")
            elif item.get_closest_marker(EXAMPLE_MARKER) is not None:
                problems.append(f"{item.nodeid}: @pytest.mark.drt_example needs a @pytest.mark.drt(budget=...) marker")
            continue
        try:
            settings = settings_for(
                item, drt.ini, drt.ini_text, drt.base_seed, drt.iterations_override, drt.command_line
            )
            item.stash[SETTINGS_KEY] = settings
            item.stash[EXAMPLES_KEY] = examples_for(item, settings)
        except pytest.UsageError as error:
            problems.append(str(error))
    if problems:
        raise pytest.UsageError(*problems)  # pytest prints each argument as an ERROR: line
