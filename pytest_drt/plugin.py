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

from .seeds import derive_seed
from .settings import Settings, SettingsError, check_names, make_settings, parse_ini

if TYPE_CHECKING:
    from .database import FailureDatabase, SavedFailure
    from .result import Result
    from .scenario import Example

MARKER = "drt"
EXAMPLE_MARKER = "drt_example"
FIXTURE = "drt_scenarios"
OPTION_SEED = "--drt-seed"
OPTION_ITERATIONS = "--drt-iterations"
OPTION_NO_DB = "--drt-no-db"
OPTION_REPORT = "--drt-report"
OPTION_REPORT_JSON = "--drt-report-json"
OPTION_COMPARE = "--drt-compare"
DEFAULT_REPORT = "drt-report.html"
DATABASE_DIRECTORY = "pytest-drt"
"""Name of the failure database's directory under pytest's cache (.pytest_cache/d/pytest-drt)."""
INI_PREFIX = "drt_"
INI_SETTINGS = {
    "budget": "default path-length budget of drt tests (a marker's budget= wins)",
    "iterations": "default scenarios per campaign (200)",
    "grid": "default grid as ROWSxCOLS (9x9)",
    "region": "default region as WIDTH,HEIGHT or XMIN,YMIN,XMAX,YMAX (100,100)",
    "start": "default start as X,Y (mid-height of the left edge)",
    "goal": "default goal as X,Y (mid-height of the right edge)",
    "strategy": "default search strategy: drt or random (drt)",
    "delta": "default profile step towards an obstacle (0.1)",
    "delta_prime": "default profile step away from a free cell (0.05)",
    "initial": "default initial obstacle probability per cell (0.5)",
    "explore": "run every iteration instead of stopping at the first failure: true/false (false)",
    "shrink": "shrink a failure to a 1-minimal obstacle layout: true/false (true)",
    "shrink_calls": "at most this many planner calls spent shrinking one failure (500)",
    "shrink_time": "at most this many seconds spent shrinking one failure (60)",
}
MARKER_HELP = (
    "drt(budget=..., iterations=200, grid=(9, 9), region=(100, 100), start=..., goal=..., seed=..., "
    "strategy='drt', delta=0.1, delta_prime=0.05, initial=0.5, explore=False, shrink=True, shrink_calls=500, "
    "shrink_time=60): run a Dynamic Random Testing campaign through the drt_scenarios fixture (pytest-drt)"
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


CONFIG_KEY = pytest.StashKey[DrtConfig]()
SETTINGS_KEY = pytest.StashKey[Settings]()
EXAMPLES_KEY = pytest.StashKey["list[Example]"]()
CAMPAIGNS_KEY = pytest.StashKey["list[dict[str, Any]]"]()
RESULTS_KEY = pytest.StashKey["list[Result]"]()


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


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("drt", "pytest-drt: Dynamic Random Testing of path planners")
    group.addoption(
        OPTION_SEED,
        type=_whole_number(OPTION_SEED, 0),
        default=0,
        metavar="N",
        help="base seed of every drt campaign (default 0); a test's campaign seed derives from it and the "
        "test's node id, unless its marker gives seed=",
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
        make_settings(**{"budget": 1.0, **values})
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
    config.stash[CONFIG_KEY] = drt = DrtConfig(
        base_seed=config.getoption(OPTION_SEED),
        iterations_override=config.getoption(OPTION_ITERATIONS),
        ini=ini,
        ini_text=ini_text,
        cache=config.cache if use_database else None,
        compare=config.getoption(OPTION_COMPARE),
    )
    if not hasattr(config, "workerinput"):  # pytest-xdist workers only send their results
        config.pluginmanager.register(_reporter(config, drt), "drt-reporter")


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
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    """Carry the test's campaigns on its call report as plain JSON (pytest-xdist sends it along)."""
    report = yield
    campaigns = item.stash.get(CAMPAIGNS_KEY, None)
    if call.when == "call" and campaigns:
        import json

        from .reporting import REPORT_ATTRIBUTE

        setattr(report, REPORT_ATTRIBUTE, json.dumps(campaigns, allow_nan=False))
    return report


def pytest_unconfigure(config: pytest.Config) -> None:
    if "ompl" in sys.modules:  # a user's own OMPL planner may leave objects alive at exit
        from .ompl import hide_exit_report

        hide_exit_report()


def pytest_report_header(config: pytest.Config) -> str:
    drt = config.stash[CONFIG_KEY]
    header = f"drt: base seed {drt.base_seed} ({OPTION_SEED}={drt.base_seed})"
    if drt.iterations_override is not None:
        header += f", every campaign {drt.iterations_override} scenarios ({OPTION_ITERATIONS})"
    return header


def _marker_options(item: pytest.Item) -> dict[str, Any]:
    """Keywords of every drt marker on the item, the closest (the function's) winning."""
    options: dict[str, Any] = {}
    for marker in reversed(list(item.iter_markers(MARKER))):
        if marker.args:
            raise _usage(item, f"@pytest.mark.drt takes keywords only (e.g. budget=130), got {marker.args!r}")
        options.update(marker.kwargs)
    return options


def _usage(item: pytest.Item, text: str) -> pytest.UsageError:
    return pytest.UsageError(f"{item.nodeid}: {text}")


def settings_for(item: pytest.Item, drt: DrtConfig) -> Settings:
    """The engine settings of one drt test: marker beats ini beats defaults; --drt-iterations beats all."""
    marked = _marker_options(item)
    try:
        check_names(marked)
    except SettingsError as error:
        raise _usage(
            item, f"@pytest.mark.drt({error.name}={error.value!r}) is not a setting: {error.explanation}"
        ) from None
    options = {**drt.ini, **marked}
    if "budget" not in options:
        raise _usage(
            item,
            "@pytest.mark.drt needs budget=<the longest acceptable path length>, a number > 0 "
            f"(or set the ini option {INI_PREFIX}budget)",
        )
    if "seed" not in options:
        options["seed"] = derive_seed(drt.base_seed, item.nodeid)
    if drt.iterations_override is not None:
        options["iterations"] = drt.iterations_override
    try:
        return make_settings(**options)
    except SettingsError as error:
        if error.name in marked:
            where = f"@pytest.mark.drt({error.name}={error.value!r})"
        else:
            where = (
                f"ini option {INI_PREFIX}{error.name} = {drt.ini_text.get(error.name, '')!r} (with this test's marker)"
            )
        raise _usage(item, f"{where} is not allowed: {error.explanation}") from None


EXAMPLE_SHAPE = "obstacles=[(row, col), ...], a list of pairs of whole numbers, and optionally seed=N (N >= 0)"


def examples_for(item: pytest.Item, settings: Settings) -> list[Example]:
    """The item's drt_example layouts in the order they are written (module, class, then the
    function's decorators from the top)."""
    from .scenario import Example, Workspace
    from .seeds import derive_seed

    workspace = Workspace.from_settings(settings)
    examples = []
    for index, marker in enumerate(reversed(list(item.iter_markers(EXAMPLE_MARKER))), start=1):
        written = "@pytest.mark.drt_example(" + ", ".join(f"{k}={v!r}" for k, v in marker.kwargs.items()) + ")"
        if marker.args or set(marker.kwargs) - {"obstacles", "seed"} or "obstacles" not in marker.kwargs:
            raise _usage(item, f"{written} is not allowed: drt_example takes {EXAMPLE_SHAPE}")
        obstacles, seed = marker.kwargs["obstacles"], marker.kwargs.get("seed")
        pairs = isinstance(obstacles, (list, tuple)) and all(
            isinstance(cell, (list, tuple)) and len(cell) == 2 and all(_whole(v) for v in cell) for cell in obstacles
        )
        if not pairs or (seed is not None and not (_whole(seed) and seed >= 0)):
            raise _usage(item, f"{written} is not allowed: drt_example takes {EXAMPLE_SHAPE}")
        cells = tuple((int(i), int(j)) for i, j in obstacles)
        try:
            workspace.matrix(cells)
        except ValueError as error:
            raise _usage(item, f"{written} is not allowed: {error}") from None
        seed = derive_seed("example", settings.seed, index) if seed is None else seed
        examples.append(Example(cells, seed, "drt_example"))
    return examples


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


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
            item.stash[SETTINGS_KEY] = settings = settings_for(item, drt)
            item.stash[EXAMPLES_KEY] = examples_for(item, settings)
        except pytest.UsageError as error:
            problems.append(str(error))
    if problems:
        raise pytest.UsageError("\n".join(problems))


class DrtDatabaseWarning(pytest.PytestWarning):
    """A file of the failure database could not be used and was ignored."""


class SavedFailures:
    """This test's entries in the failure database: loaded when the fixture starts, updated after
    each campaign (so an interrupted session keeps what it found)."""

    def __init__(self, database: FailureDatabase, nodeid: str, settings: Settings) -> None:
        from .database import DatabaseProblem
        from .scenario import Workspace

        self.database = database
        self.nodeid = nodeid
        self.entries: list[SavedFailure] = []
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
        return [entry.example() for entry in self.entries]

    def record(self, result: Result) -> None:
        from .database import updated

        self.save(updated(self.entries, result))

    def save(self, entries: list[SavedFailure]) -> None:
        try:
            self.database.save(self.nodeid, entries)
        except OSError as error:
            _warn(f"could not save failures of {self.nodeid} in {self.database.path(self.nodeid)}: {error}")
            return
        self.entries = entries


def _warn(text: str) -> None:
    import warnings

    warnings.warn(DrtDatabaseWarning(f"pytest-drt failure database: {text}"), stacklevel=3)


class DrtScenarios:
    """The ``drt_scenarios`` fixture: runs this test's campaign against a planner."""

    def __init__(
        self,
        settings: Settings,
        rerun: str,
        results: list[Result],
        examples: list[Example],
        saved: SavedFailures | None,
        item: pytest.Item,
        compare: str | None = None,
    ) -> None:
        self.settings = settings
        """This test's validated campaign settings."""
        self.rerun = rerun
        """The command that repeats this test's campaign."""
        self.results = results
        """Results of the campaigns run so far in this test."""
        self.examples = examples
        """The ``drt_example`` layouts, replayed first."""
        self.saved = saved
        """This test's saved failures, replayed after the examples (None without the database)."""
        self._item = item
        self._compare = compare

    def check(self, planner: Callable[[Any], Any]) -> Result:
        """Run the campaign against ``planner``; fail the test if it finds a failing scenario.

        ``planner`` is any callable taking a :class:`pytest_drt.Scenario` and returning a list of
        (x, y) points from start to goal, or None when it finds no path. The ``drt_example``
        layouts run first, then the failures saved by earlier runs, then the search. Returns the
        :class:`pytest_drt.Result` when no scenario failed.
        """
        __tracebackhide__ = True
        from .campaign import CampaignInterrupted, run_campaign
        from .message import failure_message

        if not callable(planner):
            pytest.fail(
                f"{FIXTURE}.check() needs a planner callable (scenario -> path), got {planner!r}", pytrace=False
            )
        replays = self.examples + (self.saved.examples() if self.saved is not None else [])
        try:
            result = run_campaign(planner, self.settings, replays)
        except CampaignInterrupted as interrupted:
            self._keep(interrupted.result)  # nothing found is lost
            raise
        self._keep(result)
        if self._compare == "random" and result.history:
            self._run_beside(planner, result)
        if not result.passed:
            pytest.fail(failure_message(result, rerun=self.rerun), pytrace=False)
        return result

    def _keep(self, result: Result, label: str = "drt") -> None:
        from .report.data import campaign_data, longest

        self.results.append(result)
        self._item.stash.setdefault(CAMPAIGNS_KEY, []).append(campaign_data(result, label))
        if label != "drt":
            return
        if self.saved is not None:
            self.saved.record(result)
        worst = longest(result.history)
        failure = result.failure
        self._item.user_properties.extend(
            [
                ("drt_scenarios", len(result.history)),
                ("drt_worst_length", "" if worst is None else f"{worst.length:.6g}"),
                ("drt_budget", f"{result.settings.budget:g}"),
                ("drt_verdict", "ok" if failure is None else failure.kind),
            ]
        )

    def _run_beside(self, planner: Callable[[Any], Any], drt: Result) -> None:
        """Pure random testing, as many scenarios as the DRT campaign ran, its own seeds; report only."""
        from dataclasses import replace

        from .campaign import run_campaign
        from .seeds import derive_seed

        settings = replace(
            self.settings,
            strategy="random",
            seed=derive_seed("compare", self.settings.seed),
            iterations=len(drt.history),
            explore=True,
            shrink=False,
        )
        self._keep(run_campaign(planner, settings), "random")


def _rerun_hint(item: pytest.Item, drt: DrtConfig) -> str:
    command = f"pytest '{item.nodeid}'"
    if "seed" in _marker_options(item):
        command += " (the marker fixes the campaign seed)"
    else:
        command += f" {OPTION_SEED}={drt.base_seed}"
    if drt.iterations_override is not None:
        command += f" {OPTION_ITERATIONS}={drt.iterations_override}"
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
        from .database import FailureDatabase

        saved = SavedFailures(FailureDatabase(drt.cache.mkdir(DATABASE_DIRECTORY)), item.nodeid, settings)
    results: list[Result] = []
    item.stash[RESULTS_KEY] = results
    return DrtScenarios(settings, _rerun_hint(item, drt), results, item.stash[EXAMPLES_KEY], saved, item, drt.compare)
