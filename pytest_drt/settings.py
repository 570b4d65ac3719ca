"""Campaign settings: one frozen dataclass, its defaults, and every validation message.

Pure Python on purpose: the plugin validates marker keywords at collection time without
importing numpy.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, fields
from numbers import Integral, Real
from typing import Any

from .kinds import FAILING_KINDS

Point = tuple[float, float]
Bounds = tuple[float, float, float, float]

STRATEGY_NAMES = ("drt", "random", "cem", "hypothesis")
"""The search strategies (:data:`pytest_drt.strategies.STRATEGIES` builds them)."""

STRATEGY_PARAMETERS = {
    "drt": ("initial", "delta", "delta_prime"),
    "random": ("initial", "batch"),
    "cem": ("initial", "batch", "elite", "smoothing", "epsilon"),
    "hypothesis": (),
}
"""The settings each strategy reads, besides the common ones."""
AGGREGATES = ("max", "mean", "median")
"""Named ways to aggregate the path lengths of a scenario's trials; a number in (0, 1) is a quantile."""


class SettingsError(ValueError):
    """A setting with a value that is not allowed; the message names both and what is allowed."""

    def __init__(self, name: str, value: Any, allowed: str, *, unknown: bool = False) -> None:
        self.name = name
        self.value = value
        self.unknown = unknown
        self.explanation = allowed if unknown else f"{name} must be {allowed}"
        """What is allowed, as a sentence."""
        problem = "is not a setting" if unknown else "is not allowed"
        super().__init__(f"{name}={value!r} {problem}: {self.explanation}")


@dataclass(frozen=True)
class Settings:
    """Everything that defines a campaign. Build it with :func:`make_settings`, which validates."""

    budget: float
    iterations: int = 200
    grid: tuple[int, int] = (9, 9)
    region: Bounds = (0.0, 0.0, 100.0, 100.0)
    start: Point = (0.0, 50.0)
    goal: Point = (100.0, 50.0)
    clearance: float = 0.0
    seed: int = 0
    strategy: str = "drt"
    delta: float = 0.1
    delta_prime: float = 0.05
    initial: float = 0.5
    batch: int | None = None
    elite: float = 0.2
    smoothing: float = 0.7
    epsilon: float = 0.02
    explore: bool = False
    fail_on: tuple[str, ...] = FAILING_KINDS
    repeats: int = 1
    aggregate: str | float = "max"
    seed_globals: bool = True
    shrink: bool = True
    shrink_calls: int = 500
    shrink_time: float = 300.0
    shrink_seeds: int = 1
    confirm: int = 20
    min_fail_rate: float = 0.0
    isolate: bool = False
    workers: int | str = 1
    chains: int = 1
    timeout: float = math.inf
    max_time: float = math.inf
    max_saved: int = 20

    @property
    def shrink_needed(self) -> int:
        """Of the ``shrink_seeds`` seeds, how many a candidate layout must fail on to count as failing."""
        return max(1, math.ceil(self.min_fail_rate * self.shrink_seeds))

    def to_dict(self) -> dict[str, Any]:
        """The settings as JSON-ready plain data (tuples become lists)."""
        return {key: list(value) if isinstance(value, tuple) else value for key, value in asdict(self).items()}


SETTING_NAMES: tuple[str, ...] = tuple(field.name for field in fields(Settings))


def _is_number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def _is_whole(value: Any) -> bool:
    return isinstance(value, Integral) and not isinstance(value, bool)


def _budget(value: Any) -> float:
    if not _is_number(value) or math.isnan(value) or value <= 0:
        raise SettingsError("budget", value, "a number > 0, the longest acceptable path length (math.inf for none)")
    return float(value)


def _iterations(value: Any) -> int:
    if not _is_whole(value) or value < 1:
        raise SettingsError("iterations", value, "a whole number >= 1")
    return int(value)


def _grid(value: Any) -> tuple[int, int]:
    allowed = "(rows, cols): two whole numbers >= 1"
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise SettingsError("grid", value, allowed)
    if not all(_is_whole(n) and n >= 1 for n in value):
        raise SettingsError("grid", value, allowed)
    return int(value[0]), int(value[1])


def _region(value: Any) -> Bounds:
    allowed = "(width, height) from (0, 0) or (xmin, ymin, xmax, ymax): finite numbers with width and height > 0"
    if not isinstance(value, (tuple, list)) or len(value) not in (2, 4):
        raise SettingsError("region", value, allowed)
    if not all(_is_number(v) and math.isfinite(v) for v in value):
        raise SettingsError("region", value, allowed)
    xmin, ymin, xmax, ymax = (0.0, 0.0, *value) if len(value) == 2 else value
    if not (xmax > xmin and ymax > ymin):
        raise SettingsError("region", value, allowed)
    return float(xmin), float(ymin), float(xmax), float(ymax)


def _point(name: str, value: Any, region: Bounds) -> Point:
    xmin, ymin, xmax, ymax = region
    allowed = f"a point (x, y) inside the region [{xmin:g}, {xmax:g}] x [{ymin:g}, {ymax:g}]"
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise SettingsError(name, value, allowed)
    if not all(_is_number(v) and math.isfinite(v) for v in value):
        raise SettingsError(name, value, allowed)
    x, y = float(value[0]), float(value[1])
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        raise SettingsError(name, value, allowed)
    return x, y


def _seed(value: Any) -> int:
    if not _is_whole(value) or value < 0:
        raise SettingsError("seed", value, "a whole number >= 0")
    return int(value)


def _strategy(value: Any) -> str:
    if value not in STRATEGY_NAMES:
        raise SettingsError("strategy", value, "one of " + ", ".join(repr(name) for name in STRATEGY_NAMES))
    return str(value)


def _unit(name: str) -> Callable[[Any], float]:
    def check(value: Any) -> float:
        if not _is_number(value) or not 0 <= value <= 1:
            raise SettingsError(name, value, "a number in [0, 1]")
        return float(value)

    return check


FLAGS = ("explore", "shrink", "seed_globals", "isolate")


def _flag(name: str) -> Callable[[Any], bool]:
    def check(value: Any) -> bool:
        if not isinstance(value, bool):
            raise SettingsError(name, value, "True or False")
        return value

    return check


def _shrink_time(value: Any) -> float:
    if not _is_number(value) or math.isnan(value) or value <= 0:
        raise SettingsError("shrink_time", value, "a number of seconds > 0 (math.inf for no limit)")
    return float(value)


def _seconds(name: str, meaning: str) -> Callable[[Any], float]:
    def check(value: Any) -> float:
        if not _is_number(value) or math.isnan(value) or value <= 0:
            raise SettingsError(name, value, f"a number of seconds > 0 ({meaning}; math.inf for no limit)")
        return float(value)

    return check


CLEARANCE_ALLOWED = "a number >= 0: keep every obstacle at least this far from the start and the goal"
"""What ``clearance`` may be (finite)."""


def check_clearance(value: Any) -> float:
    """``value`` as a float when it is a finite number >= 0, else SettingsError naming ``clearance``
    (the setting's check, and :class:`pytest_drt.Workspace`'s)."""
    if not _is_number(value) or not math.isfinite(value) or value < 0:
        raise SettingsError("clearance", value, CLEARANCE_ALLOWED)
    return float(value)


def _workers(value: Any) -> int | str:
    if value == "auto":
        return "auto"
    if not _is_whole(value) or value < 1:
        raise SettingsError(
            "workers", value, "a whole number >= 1 or 'auto' (worker processes making planner calls at once)"
        )
    return int(value)


def worker_count(workers: int | str) -> int:
    """How many worker processes ``workers`` means here: ``"auto"`` is this machine's cores,
    shared among the pytest-xdist workers when there are some (PYTEST_XDIST_WORKER_COUNT)."""
    if workers != "auto":
        return int(workers)
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    sharing = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or 1)
    return max(1, cores // max(1, sharing))


def _fraction(name: str, meaning: str) -> Callable[[Any], float]:
    def check(value: Any) -> float:
        if not _is_number(value) or not 0 < value <= 1:
            raise SettingsError(name, value, f"a number in (0, 1] ({meaning})")
        return float(value)

    return check


def _bounded(name: str, low: float, high: float, meaning: str) -> Callable[[Any], float]:
    def check(value: Any) -> float:
        if not _is_number(value) or not low <= value < high:
            raise SettingsError(name, value, f"a number in [{low:g}, {high:g}) ({meaning})")
        return float(value)

    return check


def _count(name: str, low: int, meaning: str) -> Callable[[Any], int]:
    def check(value: Any) -> int:
        if not _is_whole(value) or value < low:
            raise SettingsError(name, value, f"a whole number >= {low} ({meaning})")
        return int(value)

    return check


def _aggregate(value: Any) -> str | float:
    if value in AGGREGATES:
        return str(value)
    if _is_number(value) and 0 < value < 1:
        return float(value)
    raise SettingsError(
        "aggregate", value, "'max', 'mean', 'median' or a quantile in (0, 1): how a scenario's trial lengths combine"
    )


def _fail_on(value: Any) -> tuple[str, ...]:
    allowed = (
        "a verdict kind or a non-empty list of them, from "
        + ", ".join(repr(kind) for kind in FAILING_KINDS)
        + " (e.g. fail_on=('collision', 'error'))"
    )
    kinds = (value,) if isinstance(value, str) else value
    if not isinstance(kinds, (tuple, list, set, frozenset)) or not kinds:
        raise SettingsError("fail_on", value, allowed)
    if not all(isinstance(kind, str) and kind in FAILING_KINDS for kind in kinds):
        raise SettingsError("fail_on", value, allowed)
    return tuple(kind for kind in FAILING_KINDS if kind in kinds)


_CHECKS: dict[str, Callable[[Any], Any]] = {
    "budget": _budget,
    "iterations": _iterations,
    "grid": _grid,
    "seed": _seed,
    "strategy": _strategy,
    "delta": _unit("delta"),
    "delta_prime": _unit("delta_prime"),
    "initial": _unit("initial"),
    "explore": _flag("explore"),
    "shrink": _flag("shrink"),
    "fail_on": _fail_on,
    "repeats": _count("repeats", 1, "trial seeds per scenario"),
    "aggregate": _aggregate,
    "seed_globals": _flag("seed_globals"),
    "shrink_calls": _count("shrink_calls", 0, "planner calls a campaign spends shrinking"),
    "shrink_time": _shrink_time,
    "shrink_seeds": _count("shrink_seeds", 1, "trial seeds each candidate layout is tried with while shrinking"),
    "confirm": _count("confirm", 0, "fresh seeds a minimal layout is replayed with; 0 turns confirmation off"),
    "min_fail_rate": _unit("min_fail_rate"),
    "isolate": _flag("isolate"),
    "clearance": check_clearance,
    "workers": _workers,
    "chains": _count("chains", 1, "independent campaigns from derived seeds, merged"),
    "batch": _count("batch", 1, "layouts a batch strategy proposes at once; default random 1, cem 20"),
    "elite": _fraction("elite", "the fraction of a cem batch, of lowest quality, that the profile learns from"),
    "smoothing": _fraction("smoothing", "how far cem moves the profile towards its elite's mean each batch"),
    "epsilon": _bounded("epsilon", 0.0, 0.5, "cem keeps every cell's probability in [epsilon, 1 - epsilon]"),
    "timeout": _seconds("timeout", "per planner call"),
    "max_time": _seconds("max_time", "per campaign: search, shrinking and confirmation"),
    "max_saved": _count("max_saved", 0, "saved failures replayed per test, newest first"),
}


def check_names(options: Mapping[str, Any]) -> None:
    """Raise SettingsError for the first key that is not a setting, suggesting the closest one."""
    for name, value in options.items():
        if name not in SETTING_NAMES:
            close = difflib.get_close_matches(name, SETTING_NAMES, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise SettingsError(name, value, hint + "the settings are " + ", ".join(SETTING_NAMES), unknown=True)


class DrtVacuousWarning(UserWarning):
    """A campaign that cannot find anything as set up (every map empty, start at the goal, ...)."""


def vacuous_reasons(settings: Settings) -> list[str]:
    """Why a campaign with these settings would test nothing, or fail on everything; empty when it is fine."""
    reasons = []
    if settings.initial == 0:
        reasons.append("initial=0: every map starts empty (and stays empty unless the paths change)")
    if settings.start == settings.goal:
        reasons.append(f"start == goal == {settings.start}: every path is a point")
    distance = math.dist(settings.start, settings.goal)
    if settings.budget < distance and "budget" in settings.fail_on:
        reasons.append(
            f"budget={settings.budget:g} is below the straight-line distance {distance:.4g} from start to goal: "
            "every path breaks it"
        )
    if settings.strategy == "drt" and settings.delta == 0 and settings.delta_prime == 0:
        reasons.append("delta = delta_prime = 0: the DRT profile never moves (this is random testing)")
    return reasons


def make_settings(**options: Any) -> Settings:
    """Validate ``options`` (any subset of the setting names) and fill in the defaults.

    ``region`` may be ``(width, height)`` from (0, 0) or ``(xmin, ymin, xmax, ymax)``; ``start`` and
    ``goal`` default to the mid-height points of the region's left and right edges.
    """
    check_names(options)
    if "budget" not in options:
        raise SettingsError("budget", None, "given: a number > 0, the longest acceptable path length")
    values: dict[str, Any] = {name: check(options[name]) for name, check in _CHECKS.items() if name in options}
    region = _region(options["region"]) if "region" in options else Settings.region
    xmin, ymin, xmax, ymax = region
    middle = (ymin + ymax) / 2
    values["region"] = region
    values["start"] = _point("start", options.get("start", (xmin, middle)), region)
    values["goal"] = _point("goal", options.get("goal", (xmax, middle)), region)
    _check_strategy_parameters(options, values.get("strategy", Settings.strategy))
    if values.get("min_fail_rate", 0.0) > 0 and values.get("confirm", Settings.confirm) == 0:
        raise SettingsError(
            "min_fail_rate",
            options["min_fail_rate"],
            "0 when confirm=0: the failure rate it is compared with is measured by confirmation (set confirm >= 1)",
        )
    return Settings(**values)


STRATEGY_SETTINGS = frozenset(name for names in STRATEGY_PARAMETERS.values() for name in names)
"""The settings that only some strategies read."""


def strategy_defaults(defaults: dict[str, Any], strategy: Any) -> dict[str, Any]:
    """Defaults shared by campaigns of every strategy (the ini file's) for one of ``strategy``:
    without the strategy parameters it does not read."""
    if strategy not in STRATEGY_PARAMETERS:
        return dict(defaults)  # make_settings names the bad strategy
    unread = STRATEGY_SETTINGS - set(STRATEGY_PARAMETERS[strategy])
    return {name: value for name, value in defaults.items() if name not in unread}


def check_value(name: str, value: Any) -> Any:
    """Setting ``name``'s ``value``, validated on its own (:class:`SettingsError` if not allowed)."""
    return _CHECKS[name](value)


def _check_strategy_parameters(options: dict[str, Any], strategy: str) -> None:
    """A strategy parameter the chosen strategy does not read is an error, not silently ignored."""
    for name in options:
        if name in STRATEGY_SETTINGS and name not in STRATEGY_PARAMETERS[strategy]:
            readers = " or ".join(repr(other) for other, names in STRATEGY_PARAMETERS.items() if name in names)
            reads = ", ".join(STRATEGY_PARAMETERS[strategy]) or "none of them"
            raise SettingsError(
                name, options[name], f"given only with strategy={readers} (strategy={strategy!r} reads {reads})"
            )


def parse_ini(name: str, text: str) -> Any:
    """Turn an ini string into the Python value of setting ``name`` (validation comes after).

    Pairs and quadruples are written ``9x9``, ``9,9`` or ``9 9``; flags take true/false; ``fail_on``
    is a list of kinds separated by commas or spaces.
    """
    text = text.strip()
    if name in ("grid", "region", "start", "goal"):
        parts = text.replace("x", " ").replace(",", " ").split()
        return tuple(_parse_number(part) for part in parts)
    if name == "fail_on":
        return tuple(text.replace(",", " ").split())
    if name in FLAGS:
        lowered = text.lower()
        if lowered in ("true", "yes", "1", "on"):
            return True
        if lowered in ("false", "no", "0", "off"):
            return False
        return text
    if name in ("strategy", "aggregate") and text in (*STRATEGY_NAMES, *AGGREGATES):
        return text
    if name == "workers" and text == "auto":
        return text
    return _parse_number(text)


def _parse_number(text: str) -> Any:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text
