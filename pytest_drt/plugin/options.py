"""The plugin's command-line and ini options, read once into a :class:`DrtConfig`.

The settings' ini twins (``drt_<name>``) and command-line twins (``--drt-timeout``, ...) come from
the settings registry (:data:`pytest_drt.settings.SETTINGS`): their help, their parsing and their
validation are the setting's own. The options that are not settings (seeds, the database, the
reports, Dask) are written here.
"""

from __future__ import annotations

import argparse
import os
import shlex
import stat
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from ..settings import (
    FALSE_WORDS,
    INI_PREFIX,
    INI_SETTINGS,
    SETTINGS,
    STRATEGY_SETTINGS,
    Flag,
    Setting,
    Settings,
    SettingsError,
    make_settings,
    strategy_defaults,
)

GROUP = ("drt", "pytest-drt: Dynamic Random Testing of path planners")
OPTION_SEED = "--drt-seed"
OPTION_ITERATIONS = "--drt-iterations"
OPTION_NO_DB = "--drt-no-db"
OPTION_DATABASE = "--drt-database"
OPTION_DATABASE_READONLY = "--drt-database-readonly"
OPTION_REPORT = "--drt-report"
OPTION_REPORT_JSON = "--drt-report-json"
OPTION_COMPARE = "--drt-compare"
OPTION_DASK = "--drt-dask"
INI_SEED = "drt_seed"
INI_DASK = "drt_dask"
INI_DATABASE = "drt_database"
INI_DATABASE_READONLY = "drt_database_readonly"
DEFAULT_REPORT = "drt-report.html"
TWINS: dict[str, str] = {entry.option: name for name, entry in SETTINGS.items() if entry.option}
"""The settings' command-line twins: option -> setting name."""


@dataclass(frozen=True)
class DrtConfig:
    """Built once in pytest_configure: the base seed, the CI override and the validated ini defaults."""

    base_seed: int
    iterations_override: int | None
    ini: dict[str, Any]
    ini_text: dict[str, str] = field(default_factory=dict)
    cache: Any = None
    """pytest's cache when the failure database is in use there (no --drt-no-db, no --drt-database or
    ini drt_database, cacheprovider on)."""
    database: Path | None = None
    """The failure database's directory from --drt-database or ini drt_database (None: pytest's cache)."""
    database_given: str | None = None
    """--drt-database as typed (relative to the directory pytest was run from, as a rerun command is):
    what a rerun line repeats; ini ``drt_database`` applies to a rerun by itself."""
    database_readonly: bool = False
    """--drt-database-readonly (or ini drt_database_readonly): saved failures are replayed, none saved."""
    compare: str | None = None
    """``"random"`` with --drt-compare=random: a random-testing campaign runs beside each DRT one."""
    command_line: dict[str, Any] = field(default_factory=dict)
    """Setting defaults from the settings' command-line twins (``--drt-isolate``, ``--drt-timeout``,
    ``--drt-workers``): above ini, below markers."""
    dask: str | None = None
    """``--drt-dask`` (or ini ``drt_dask``): the Dask scheduler's address, or ``local``."""
    seed_from_ini: bool = False
    """The base seed came from ini ``drt_seed`` (the header says so, not ``--drt-seed``)."""
    readonly_given: bool = False
    """``--drt-database-readonly`` was on the command line: a rerun line repeats it."""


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


def _twin(option: str, entry: Setting) -> Callable[[str], Any]:
    """How a setting's command-line twin reads its text: the setting's own parsing and check."""

    def parse(text: str) -> Any:
        try:
            return entry.check(entry.parse(text))
        except SettingsError as error:
            raise argparse.ArgumentTypeError(f"{option}={text} is not allowed: {error.explanation}") from None

    return parse


def twin_help(entry: Setting) -> str:
    """``--help`` of a setting's command-line twin."""
    if isinstance(entry.rule, Flag):
        return f"{entry.help}, in every drt campaign ({entry.name}=True; a marker's {entry.name}= wins)"
    return f"the default {entry.name} of every drt campaign: {entry.allowed}; a marker's {entry.name}= wins"


def ini_help(entry: Setting) -> str:
    return f"drt: {entry.allowed}; default {entry.shown_default}"


def add_options(parser: pytest.Parser) -> None:
    group = parser.getgroup(*GROUP)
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
        help=f"neither replay nor save failures in the failure database (pytest's cache, or {OPTION_DATABASE})",
    )
    group.addoption(
        OPTION_DATABASE,
        default=None,
        metavar="DIR",
        help=f"keep the failure database in DIR, e.g. a folder a team shares or CI restores (default: ini "
        f"{INI_DATABASE}, else pytest's cache)",
    )
    group.addoption(
        OPTION_DATABASE_READONLY,
        action="store_true",
        default=False,
        help="replay the saved failures but never write the failure database: new failures are reported, "
        "not saved (e.g. pull-request jobs)",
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
        help=(
            "run a pure random-testing campaign of the same size beside each campaign (but random testing's own), "
            "for the A12 in the summary and the report"
        ),
    )
    for option, name in TWINS.items():
        entry = SETTINGS[name]
        if isinstance(entry.rule, Flag):
            group.addoption(option, action="store_true", default=None, help=twin_help(entry))
        else:
            group.addoption(
                option, type=_twin(option, entry), default=None, metavar=entry.rule.metavar(), help=twin_help(entry)
            )
    group.addoption(
        OPTION_DASK,
        default=None,
        metavar="ADDRESS",
        help="make the planner calls on the Dask cluster at ADDRESS (local: start a 2-worker LocalCluster)",
    )
    parser.addini(INI_SEED, help="drt: the base seed, when --drt-seed is not given (0)", default=None)
    parser.addini(INI_DASK, help="drt: the Dask scheduler's address for the planner calls, or local", default=None)
    parser.addini(INI_DATABASE, help="drt: the failure database's directory, relative to the rootdir", default=None)
    parser.addini(INI_DATABASE_READONLY, help="drt: replay but never save failures: true/false (false)", default=None)
    for name in INI_SETTINGS:
        parser.addini(INI_PREFIX + name, help=ini_help(SETTINGS[name]), default=None)


def read_config(config: pytest.Config) -> DrtConfig:
    """Everything the options and the ini file say, validated (a UsageError names what is wrong)."""
    ini, ini_text = _read_ini(config)
    database, database_readonly = _database(config)
    in_cache = database is None and not config.getoption(OPTION_NO_DB) and getattr(config, "cache", None) is not None
    command_line = {name: value for option, name in TWINS.items() if (value := config.getoption(option)) is not None}
    return DrtConfig(
        base_seed=_base_seed(config),
        iterations_override=config.getoption(OPTION_ITERATIONS),
        ini=ini,
        ini_text=ini_text,
        cache=config.cache if in_cache else None,
        database=database,
        database_given=config.getoption(OPTION_DATABASE) if database is not None else None,
        database_readonly=database_readonly and (in_cache or database is not None),
        compare=config.getoption(OPTION_COMPARE),
        command_line=command_line,
        dask=config.getoption(OPTION_DASK) or (str(config.getini(INI_DASK) or "").strip() or None),
        seed_from_ini=config.getoption(OPTION_SEED) is None and str(config.getini(INI_SEED) or "").strip() != "",
        readonly_given=bool(config.getoption(OPTION_DATABASE_READONLY)),
    )


def _read_ini(config: pytest.Config) -> tuple[dict[str, Any], dict[str, str]]:
    values: dict[str, Any] = {}
    texts: dict[str, str] = {}
    for name in INI_SETTINGS:
        text = config.getini(INI_PREFIX + name)
        if text is None or str(text).strip() == "":
            continue
        texts[name] = str(text)
        values[name] = SETTINGS[name].parse(str(text))
    try:
        for name in STRATEGY_SETTINGS & set(values):  # each alone: it serves the tests whose strategy reads it
            SETTINGS[name].check(values[name])
        make_settings(**{"budget": 1.0, **strategy_defaults(values, values.get("strategy", Settings.strategy))})
    except SettingsError as error:
        raise pytest.UsageError(
            f"ini option {INI_PREFIX}{error.name} = {texts.get(error.name, '')!r} is not allowed: {error.explanation}"
        ) from None
    return values, texts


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


def _database(config: pytest.Config) -> tuple[Path | None, bool]:
    """The failure database's directory (None: under pytest's cache) and whether it is read-only.

    ``--drt-database`` is relative to the invocation directory, ini ``drt_database`` to the rootdir
    (as pytest's ``cache_dir``). A usage error, at session start, for ``--drt-no-db`` beside
    ``--drt-database`` or ``--drt-database-readonly``, for a read-only flag in ini that is not
    true/false, and for a directory given that exists and is not one.
    """
    from ..files import file_type

    flag = str(config.getini(INI_DATABASE_READONLY) or "").strip()
    yes = Flag().parse(flag) is True
    if not yes and flag.lower() not in ("", *FALSE_WORDS):
        raise pytest.UsageError(
            f"ini option {INI_DATABASE_READONLY} = {flag!r} is not allowed: it must be true or false"
        )
    given, readonly_given = config.getoption(OPTION_DATABASE), config.getoption(OPTION_DATABASE_READONLY)
    readonly = readonly_given or yes
    if config.getoption(OPTION_NO_DB):
        clash = [
            option
            for option, used in ((OPTION_DATABASE, given is not None), (OPTION_DATABASE_READONLY, readonly_given))
            if used
        ]
        if clash:  # the ini's database settings are the project's: --drt-no-db simply wins over them
            raise pytest.UsageError(
                f"{OPTION_NO_DB} cannot be used with {' and '.join(clash)}: {OPTION_NO_DB} neither replays nor "
                "saves failures; give one or the other"
            )
        return None, False
    text = str(config.getini(INI_DATABASE) or "").strip()
    if given is not None:
        where, path = f"{OPTION_DATABASE}={given}", Path(given).expanduser()
        path = path if path.is_absolute() else Path(config.invocation_params.dir) / path
    elif text:
        where = f"ini option {INI_DATABASE} = {text!r} is not allowed"
        path = Path(os.path.expandvars(os.path.expanduser(text)))
        path = path if path.is_absolute() else config.rootpath / path
    else:
        return None, readonly
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:  # created on the first save
        return path, readonly
    except OSError as error:
        raise pytest.UsageError(f"{where}: {path} cannot be used ({error.strerror or error})") from None
    if not stat.S_ISDIR(mode):
        what = "a regular file" if stat.S_ISREG(mode) else file_type(mode)
        raise pytest.UsageError(
            f"{where}: {path} is {what}, not a directory: give a directory for the saved failures "
            "(it is created if missing)"
        )
    return path, readonly


def report_paths(config: pytest.Config) -> dict[str, Path]:
    """The reports asked for (``--drt-report``, ``--drt-report-json``), made absolute and checked
    writable now (a UsageError otherwise)."""
    from .reporting import check_matplotlib, check_writable

    paths = {}
    for option in (OPTION_REPORT, OPTION_REPORT_JSON):
        value = config.getoption(option)
        if value is not None:
            path = Path(value).expanduser()
            path = path if path.is_absolute() else Path(config.invocation_params.dir) / path
            check_writable(option, value, path)
            paths[option] = path
    if OPTION_REPORT in paths:
        check_matplotlib(OPTION_REPORT)
    return paths


def header(drt: DrtConfig) -> str:
    """The line pytest's header shows: the base seed, the override, the database, the Dask cluster."""
    source = f"ini {INI_SEED} = {drt.base_seed}" if drt.seed_from_ini else f"{OPTION_SEED}={drt.base_seed}"
    text = f"drt: base seed {drt.base_seed} ({source})"
    if drt.iterations_override is not None:
        text += f", every campaign {drt.iterations_override} scenarios ({OPTION_ITERATIONS})"
    if drt.database is not None:
        text += f", failure database {drt.database}"
    elif drt.database_readonly:
        text += ", failure database in pytest's cache"
    if drt.database_readonly:
        text += " (read-only: failures are replayed, not saved)"
    if drt.dask:
        text += f", planner calls on Dask ({OPTION_DASK}={drt.dask})"
    return text


def cwd_relative(config: pytest.Config, nodeid: str) -> str:
    """``nodeid`` (relative to the rootdir) as pytest's own summary lines print it, relative to the
    directory pytest was run from, so that the command runs from there."""
    here = config.invocation_params.dir
    path, colons, rest = nodeid.partition("::")
    if Path(here) == config.rootpath or not path:
        return nodeid
    return Path(os.path.relpath(config.rootpath / path, here)).as_posix() + colons + rest


def rerun_hint(nodeid: str, seed_in_marker: bool, drt: DrtConfig) -> str:
    """The command that repeats a test's campaign: its node id, the base seed (unless its marker
    fixes the campaign seed), the iterations override, the settings' command-line twins given and
    the failure database's folder as given on the command line (its saved failures are replayed
    first; a folder from the ini file is the rerun's too, and a path typed relative stays relative,
    so that a line copied from a CI log names the checkout's folder, not the runner's)."""
    command = f"pytest '{nodeid}'"
    if seed_in_marker:
        command += " (the marker fixes the campaign seed)"
    else:
        command += f" {OPTION_SEED}={drt.base_seed}"
    if drt.iterations_override is not None:
        command += f" {OPTION_ITERATIONS}={drt.iterations_override}"
    for option, name in TWINS.items():
        if name in drt.command_line:
            command += f" {option}" + _as_text(drt.command_line[name], SETTINGS[name])
    if drt.database_given is not None:
        command += f" {OPTION_DATABASE}={shlex.quote(drt.database_given)}"
    if drt.readonly_given:  # a rerun must not save what the read-only run did not
        command += f" {OPTION_DATABASE_READONLY}"
    return command


def _as_text(value: Any, entry: Setting) -> str:
    if isinstance(entry.rule, Flag):
        return ""
    return f"={value:g}" if isinstance(value, float) else f"={value}"
