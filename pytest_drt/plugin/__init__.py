"""The pytest plugin: options, marker, fixture. It only turns pytest's configuration into engine
settings and engine results into pytest outcomes; the campaign itself is :func:`pytest_drt.falsify`.

Heavy imports (numpy, shapely, ompl) happen inside the fixture, never at plugin load.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

from ..settings import (
    STRATEGY_SETTINGS,
    Settings,
    SettingsError,
    check_value,
    make_settings,
    parse_ini,
    strategy_defaults,
)
from .fixture import DrtScenarios, SavedFailures
from .markers import EXAMPLE_MARKER, INI_PREFIX, MARKER, examples_for, marker_options, settings_for

if TYPE_CHECKING:
    from ..scenario import Example

FIXTURE = "drt_scenarios"
OPTION_SEED = "--drt-seed"
OPTION_ITERATIONS = "--drt-iterations"
OPTION_NO_DB = "--drt-no-db"
OPTION_REPORT = "--drt-report"
OPTION_REPORT_JSON = "--drt-report-json"
OPTION_COMPARE = "--drt-compare"
OPTION_ISOLATE = "--drt-isolate"
OPTION_TIMEOUT = "--drt-timeout"
OPTION_WORKERS = "--drt-workers"
OPTION_DASK = "--drt-dask"
INI_SEED = "drt_seed"
INI_DASK = "drt_dask"
SPOOL = "drt_spool"
"""workerinput key: the directory where pytest-xdist workers leave an interrupted test's campaigns."""
DEFAULT_REPORT = "drt-report.html"
DATABASE_DIRECTORY = "pytest-drt"
"""Name of the failure database's directory under pytest's cache (.pytest_cache/d/pytest-drt)."""
INI_SETTINGS = {
    "budget": "default path-length budget of drt tests (a marker's budget= wins)",
    "iterations": "default scenarios per campaign (200)",
    "grid": "default grid as ROWSxCOLS (9x9)",
    "region": "default region as WIDTH,HEIGHT or XMIN,YMIN,XMAX,YMAX (100,100)",
    "start": "default start as X,Y (mid-height of the left edge)",
    "goal": "default goal as X,Y (mid-height of the right edge)",
    "clearance": "keep every obstacle at least this far from the start and the goal (0: the paper's rule)",
    "strategy": "default search strategy: drt, random, cem or hypothesis (drt)",
    "delta": "default profile step towards an obstacle (0.1)",
    "delta_prime": "default profile step away from a free cell (0.05)",
    "initial": "default initial obstacle probability per cell (0.5)",
    "batch": "layouts a batch strategy proposes at once (random 1, cem 20)",
    "elite": "cem: the fraction of a batch, of lowest quality, the profile learns from (0.2)",
    "smoothing": "cem: how far the profile moves towards the elite's mean each batch (0.7)",
    "epsilon": "cem: every cell's probability stays in [epsilon, 1 - epsilon] (0.02)",
    "explore": "run every iteration instead of stopping at the first failure: true/false (false)",
    "fail_on": "verdict kinds that fail a test, e.g. 'collision, error, invalid, endpoints, bounds' (all)",
    "repeats": "trial seeds per scenario (1)",
    "aggregate": "how a scenario's trial lengths combine: max, mean, median or a quantile in (0, 1) (max)",
    "seed_globals": "seed Python's random and numpy's global generator from each trial seed: true/false (true)",
    "shrink": "shrink a failure to a 1-minimal obstacle layout: true/false (true)",
    "shrink_calls": "at most this many planner calls spent shrinking in one campaign (500)",
    "shrink_time": "safety stop: at most this many seconds spent shrinking one failure (300)",
    "shrink_seeds": "trial seeds each candidate layout is tried with while shrinking (1)",
    "confirm": "fresh seeds a minimal layout is replayed with to measure its failure rate; 0 for none (20)",
    "min_fail_rate": "fail only on layouts whose confirmed failure rate is at least this (0)",
    "isolate": "run planner calls in a worker process that survives crashes: true/false (false)",
    "timeout": "seconds a planner call may take before its verdict is timeout (inf: no limit)",
    "max_time": "seconds a whole campaign may take: search, shrinking and confirmation (inf: no limit)",
    "max_saved": "at most this many saved failures replayed per test, newest first (20)",
    "workers": "worker processes making a campaign's planner calls at once, or auto (1)",
    "chains": "independent campaigns from derived seeds, merged (1)",
}
MARKER_HELP = (
    "drt(budget=..., iterations=200, grid=(9, 9), region=(100, 100), start=..., goal=..., seed=..., "
    "strategy='drt', delta=0.1, delta_prime=0.05, initial=0.5, batch=None, elite=0.2, smoothing=0.7, "
    "epsilon=0.02, explore=False, fail_on=(every failing kind), "
    "repeats=1, aggregate='max', seed_globals=True, shrink=True, shrink_calls=500, shrink_time=300, "
    "shrink_seeds=1, confirm=20, min_fail_rate=0, isolate=False, workers=1, chains=1, timeout=inf, "
    "max_time=inf, max_saved=20): run a Dynamic Random Testing campaign through the drt_scenarios fixture "
    "(pytest-drt)"
)
EXAMPLE_MARKER_HELP = (
    "drt_example(obstacles=[(row, col), ...], seed=N): replay this obstacle layout with planner seed N "
    "before the drt search; stackable, replayed as written (pytest-drt)"
)


@dataclass(frozen=True)
class DrtConfig:
    """Built once in pytest_configure: the base seed, the CI override and the validated ini defaults."""

    base_seed: int
    iterations_override: int | None
    ini: dict[str, Any]
    ini_text: dict[str, str] = field(default_factory=dict)
    cache: Any = None
    """pytest's cache when the failure database is in use (no --drt-no-db, cacheprovider on)."""
    compare: str | None = None
    """``"random"`` with --drt-compare=random: a random-testing campaign runs beside each DRT one."""
    command_line: dict[str, Any] = field(default_factory=dict)
    """Setting defaults from the command line (``--drt-isolate``, ``--drt-timeout``, ``--drt-workers``):
    above ini, below markers."""
    dask: str | None = None
    """``--drt-dask`` (or ini ``drt_dask``): the Dask scheduler's address, or ``local``."""


CONFIG_KEY = pytest.StashKey[DrtConfig]()
SETTINGS_KEY = pytest.StashKey[Settings]()
EXAMPLES_KEY: pytest.StashKey[list[Example]] = pytest.StashKey()
CAMPAIGNS_KEY: pytest.StashKey[list[dict[str, Any]]] = pytest.StashKey()
DASK_KEY: pytest.StashKey[Any] = pytest.StashKey()


def _whole_number(option: str, low: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low:
            raise argparse.ArgumentTypeError(f"{option} must be a whole number >= {low}, got {text!r}")
        return value

    return parse


def _seconds(option: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = -1.0
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{option} must be a number of seconds > 0, got {text!r}")
        return value

    return parse


def _workers_option(text: str) -> int | str:
    if text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{OPTION_WORKERS} must be a whole number >= 1 or auto, got {text!r}")
    return value


def _base_seed(config: pytest.Config) -> int:
    given = config.getoption(OPTION_SEED)
    if given is not None:
        return int(given)
    text = config.getini(INI_SEED)
    if text is None or str(text).strip() == "":
        return 0
    try:
        value = int(str(text).strip())
    except ValueError:
        value = -1
    if value < 0:
        raise pytest.UsageError(
            f"ini option {INI_SEED} = {text!r} is not allowed: the base seed must be a whole number >= 0"
        )
    return value


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("drt", "pytest-drt: Dynamic Random Testing of path planners")
    group.addoption(
        OPTION_SEED,
        type=_whole_number(OPTION_SEED, 0),
        default=None,
        metavar="N",
        help=f"base seed of every drt campaign (default: ini {INI_SEED}, else 0); a test's campaign seed derives "
        "from it and the test's node id, unless its marker gives seed=",
    )
    group.addoption(
        OPTION_ITERATIONS,
        type=_whole_number(OPTION_ITERATIONS, 1),
        default=None,
        metavar="N",
        help="run every drt campaign for N scenarios, overriding markers and ini (e.g. a quick CI job)",
    )
    group.addoption(
        OPTION_NO_DB,
        action="store_true",
        default=False,
        help="neither replay nor save failures in the failure database (pytest's cache)",
    )
    group.addoption(
        OPTION_REPORT,
        nargs="?",
        const=DEFAULT_REPORT,
        default=None,
        metavar="PATH",
        help=f"write a self-contained HTML report of every drt campaign (default path {DEFAULT_REPORT})",
    )
    group.addoption(
        OPTION_REPORT_JSON,
        default=None,
        metavar="PATH",
        help="write the report's data as JSON (schema: pytest_drt/report/schema.json)",
    )
    group.addoption(
        OPTION_COMPARE,
        choices=("random",),
        default=None,
        help="run a pure random-testing campaign of the same size beside each DRT campaign, for the report",
    )
    group.addoption(
        OPTION_ISOLATE,
        action="store_true",
        default=None,
        help="run planner calls in a worker process that survives segfaults, aborts and hangs (a marker's "
        "isolate= wins)",
    )
    group.addoption(
        OPTION_TIMEOUT,
        type=_seconds(OPTION_TIMEOUT),
        default=None,
        metavar="SECONDS",
        help="a planner call past this many seconds is the verdict timeout (a marker's timeout= wins)",
    )
    group.addoption(
        OPTION_WORKERS,
        type=_workers_option,
        default=None,
        metavar="N",
        help="worker processes making a campaign's planner calls at once, or auto (the cores, shared with "
        "pytest-xdist's workers); a marker's workers= wins",
    )
    group.addoption(
        OPTION_DASK,
        default=None,
        metavar="ADDRESS",
        help="make the planner calls on the Dask cluster at ADDRESS (local: start a 2-worker LocalCluster)",
    )
    parser.addini(INI_SEED, help="drt: the base seed, when --drt-seed is not given (0)", default=None)
    parser.addini(INI_DASK, help="drt: the Dask scheduler's address for the planner calls, or local", default=None)
    for name, text in INI_SETTINGS.items():
        parser.addini(INI_PREFIX + name, help="drt: " + text, default=None)


def _read_ini(config: pytest.Config) -> tuple[dict[str, Any], dict[str, str]]:
    values: dict[str, Any] = {}
    texts: dict[str, str] = {}
    for name in INI_SETTINGS:
        text = config.getini(INI_PREFIX + name)
        if text is None or str(text).strip() == "":
            continue
        texts[name] = str(text)
        values[name] = parse_ini(name, str(text))
    try:
        for name in STRATEGY_SETTINGS & set(values):  # each alone: it serves the tests whose strategy reads it
            check_value(name, values[name])
        make_settings(**{"budget": 1.0, **strategy_defaults(values, values.get("strategy", Settings.strategy))})
    except SettingsError as error:
        raise pytest.UsageError(
            f"ini option {INI_PREFIX}{error.name} = {texts.get(error.name, '')!r} is not allowed: {error.explanation}"
        ) from None
    return values, texts


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", MARKER_HELP)
    config.addinivalue_line("markers", EXAMPLE_MARKER_HELP)
    ini, ini_text = _read_ini(config)
    use_database = not config.getoption(OPTION_NO_DB) and getattr(config, "cache", None) is not None
    command_line = {
        name: value
        for name, value in (
            ("isolate", config.getoption(OPTION_ISOLATE)),
            ("timeout", config.getoption(OPTION_TIMEOUT)),
            ("workers", config.getoption(OPTION_WORKERS)),
        )
        if value is not None
    }
    config.stash[CONFIG_KEY] = drt = DrtConfig(
        base_seed=_base_seed(config),
        iterations_override=config.getoption(OPTION_ITERATIONS),
        ini=ini,
        ini_text=ini_text,
        cache=config.cache if use_database else None,
        compare=config.getoption(OPTION_COMPARE),
        command_line=command_line,
        dask=config.getoption(OPTION_DASK) or (str(config.getini(INI_DASK) or "").strip() or None),
    )
    if not hasattr(config, "workerinput"):  # pytest-xdist workers only send their results
        config.pluginmanager.register(_reporter(config, drt), "drt-reporter")
    from .stopping import install_signals

    install_signals(config)


def _reporter(config: pytest.Config, drt: DrtConfig) -> Any:
    from .reporting import DrtReporter, check_matplotlib, check_writable

    html, json_path = config.getoption(OPTION_REPORT), config.getoption(OPTION_REPORT_JSON)
    paths = {}
    for option, value in ((OPTION_REPORT, html), (OPTION_REPORT_JSON, json_path)):
        if value is not None:
            path = Path(value).expanduser()
            path = path if path.is_absolute() else Path(config.invocation_params.dir) / path
            check_writable(option, value, path)
            paths[option] = path
    if html is not None:
        check_matplotlib(OPTION_REPORT)
    return DrtReporter(drt.base_seed, paths.get(OPTION_REPORT), paths.get(OPTION_REPORT_JSON))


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
    drt = config.stash[CONFIG_KEY]
    header = f"drt: base seed {drt.base_seed} ({OPTION_SEED}={drt.base_seed})"
    if drt.iterations_override is not None:
        header += f", every campaign {drt.iterations_override} scenarios ({OPTION_ITERATIONS})"
    return header


def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config, items: list[pytest.Item]) -> None:
    """Validate every drt test before anything runs; report all bad ones at once as a usage error."""
    drt = config.stash[CONFIG_KEY]
    problems: list[str] = []
    for item in items:
        marked = item.get_closest_marker(MARKER) is not None
        if not marked:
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
        raise pytest.UsageError("\n".join(problems))


def _rerun_hint(item: pytest.Item, drt: DrtConfig) -> str:
    command = f"pytest '{item.nodeid}'"
    if "seed" in marker_options(item):
        command += " (the marker fixes the campaign seed)"
    else:
        command += f" {OPTION_SEED}={drt.base_seed}"
    if drt.iterations_override is not None:
        command += f" {OPTION_ITERATIONS}={drt.iterations_override}"
    if drt.command_line.get("isolate"):
        command += f" {OPTION_ISOLATE}"
    if "timeout" in drt.command_line:
        command += f" {OPTION_TIMEOUT}={drt.command_line['timeout']:g}"
    if "workers" in drt.command_line:
        command += f" {OPTION_WORKERS}={drt.command_line['workers']}"
    return command


@pytest.fixture
def drt_scenarios(request: pytest.FixtureRequest) -> DrtScenarios:
    """This test's DRT campaign, set by its ``@pytest.mark.drt`` marker: ``drt_scenarios.check(planner)``."""
    item = request.node
    settings = item.stash.get(SETTINGS_KEY, None)
    if settings is None:
        pytest.fail(f"{item.nodeid}: the {FIXTURE} fixture needs a @pytest.mark.drt(budget=...) marker", pytrace=False)
    drt = request.config.stash[CONFIG_KEY]
    saved = None
    if drt.cache is not None:
        from ..database import FailureDatabase

        saved = SavedFailures(FailureDatabase(drt.cache.mkdir(DATABASE_DIRECTORY)), item.nodeid, settings)
    campaigns: list[dict[str, Any]] = []
    item.stash[CAMPAIGNS_KEY] = campaigns
    rerun = _rerun_hint(item, drt)
    examples = item.stash[EXAMPLES_KEY]
    from .progress import ProgressDisplay

    progress = ProgressDisplay(request.config, item.nodeid)
    dask = _dask_session(request.config) if drt.dask else None
    from .sinks import DatabaseSink, JUnitSink, ReportSink, Sink

    sinks: list[Sink] = [ReportSink(campaigns, rerun), JUnitSink(item.user_properties)]
    if saved is not None:
        sinks.insert(1, DatabaseSink(saved))
    return DrtScenarios(settings, rerun, examples, saved, sinks, drt.compare, progress, dask)


def _dask_session(config: pytest.Config) -> Any:
    """The session's Dask client, connected on the first drt test that needs it."""
    session = config.stash.get(DASK_KEY, None)
    if session is None:
        from ..executors import DaskSession

        drt = config.stash[CONFIG_KEY]
        try:
            session = DaskSession(str(drt.dask))
        except (ImportError, OSError) as error:
            raise pytest.UsageError(f"{OPTION_DASK}={drt.dask}: {error}") from None
        config.stash[DASK_KEY] = session
    return session
