"""Campaign settings: the registry. Each setting is one field of :class:`Settings`, declared with
:func:`setting`: its rule (what is allowed, in words; how a value is checked; how ini and
command-line text is read; its JSON schema), its default, its help, whether it is a strategy
parameter, and its ini and command-line twins. Validation, the plugin's ini options, marker and
``--help`` texts, the report schema's settings and the docs' tables all come from it.

Pure Python on purpose: the plugin validates marker keywords at collection time without
importing numpy.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from numbers import Integral, Real
from typing import Any

from .kinds import FAILING_KINDS, RATED_KINDS
from .strategy_registry import strategies, strategy, strategy_names

Point = tuple[float, float]
Bounds = tuple[float, float, float, float]

INI_PREFIX = "drt_"
"""A setting ``name``'s ini twin is ``drt_<name>``."""
AGGREGATES = ("max", "mean", "median")
"""Named ways to aggregate the path lengths of a scenario's trials; a number in (0, 1) is a quantile."""
TRUE_WORDS = ("true", "yes", "1", "on")
FALSE_WORDS = ("false", "no", "0", "off")


class SettingsError(ValueError):
    """A setting with a value that is not allowed; the message names both and what is allowed."""

    def __init__(
        self,
        name: str,
        value: Any,
        allowed: str,
        *,
        unknown: bool = False,
        meant: str | None = None,
        missing: bool = False,
    ) -> None:
        self.name = name
        self.value = value
        self.unknown = unknown
        hint = f"did you mean {meant!r}? " if meant else ""  # first, where a reader looks: the list is long
        self.explanation = hint + (allowed if unknown else f"{name} must be {allowed}")
        """What is allowed, as a sentence."""
        problem = "is not a setting" if unknown else "is not allowed"
        said = f"{name} was not given" if missing else f"{name}={value!r} {problem}"  # not "budget=None": unwritten
        super().__init__(f"{said}: {self.explanation}")


def _is_number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def _is_whole(value: Any) -> bool:
    return isinstance(value, Integral) and not isinstance(value, bool)


def parse_number(text: str) -> Any:
    """``text`` as an int, else a float (``inf``, and ``math.inf`` as a marker writes it), else the
    text itself (the check then says what is allowed)."""
    if text.strip().removeprefix("+") == "math.inf":  # the docs' spelling, typed in an ini file
        return math.inf
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _numbers(text: str) -> tuple[Any, ...]:
    """``9x9``, ``9,9`` or ``9 9`` as a tuple of numbers; in parentheses or brackets too, as
    Python writes it (``(6, 12)``)."""
    text = text.strip()
    if text[:1] + text[-1:] in ("()", "[]"):
        text = text[1:-1]
    return tuple(parse_number(part) for part in text.replace("x", " ").replace(",", " ").split())


class Rule:
    """What values a setting takes. ``check`` returns the value normalised, or raises ValueError
    (the setting then says :attr:`words`); ``parse`` reads ini or command-line text."""

    def words(self) -> str:
        """What is allowed, as words that follow "must be"."""
        raise NotImplementedError

    def check(self, value: Any) -> Any:
        raise NotImplementedError

    def parse(self, text: str) -> Any:
        return parse_number(text)

    def schema(self) -> dict[str, Any]:
        """The JSON schema of the value as the report writes it (infinite numbers as null)."""
        raise NotImplementedError

    def metavar(self) -> str:
        return "N"

    def suggestion(self, value: Any) -> str | None:
        """A close allowed value for a mistyped one (a name), said as "did you mean"; None for none."""
        return None


def _closest(words: Iterable[Any], allowed: Sequence[str]) -> str | None:
    """The allowed name closest to the first of ``words`` that is a string but not allowed."""
    for word in words:
        if isinstance(word, str) and word not in allowed:
            close = difflib.get_close_matches(word, allowed, n=1)
            return close[0] if close else None
    return None


class Unavailable(ValueError):
    """A value the rule allows that cannot be used here (a strategy whose module is not
    installed): its message is said after what is allowed."""


@dataclass(frozen=True)
class Whole(Rule):
    """A whole number >= ``low`` (or None, with ``none``: a default chosen elsewhere)."""

    low: int
    none: bool = False

    def words(self) -> str:
        return f"a whole number >= {self.low}"

    def check(self, value: Any) -> Any:
        if value is None and self.none:
            return None
        if not _is_whole(value) or value < self.low:
            raise ValueError(value)
        return int(value)

    def schema(self) -> dict[str, Any]:
        return {"type": ["integer", "null"] if self.none else "integer", "minimum": self.low}


@dataclass(frozen=True)
class Number(Rule):
    """A number in the interval from ``low`` to ``high`` (open at an end where ``*_open``);
    ``unit`` names it (``"seconds"``); ``infinite`` says what ``math.inf`` means when it is allowed."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    infinite: str = ""
    none: bool = False
    """None is allowed too (the setting is off)."""

    def words(self) -> str:
        noun = f"a number of {self.unit}" if self.unit else "a number"
        if self.high is None:
            words = f"{noun} {'>' if self.low_open else '>='} {self.low:g}"
        else:
            left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
            words = f"{noun} in {left}{self.low:g}, {self.high:g}{right}"
        return words + (" or None" if self.none else "")

    def check(self, value: Any) -> float | None:
        if value is None and self.none:
            return None
        if not _is_number(value) or math.isnan(value):
            raise ValueError(value)
        if math.isinf(value) and not (self.infinite and value > 0):
            raise ValueError(value)
        low, high = self.low, self.high
        if low is not None and (value <= low if self.low_open else value < low):
            raise ValueError(value)
        if high is not None and (value >= high if self.high_open else value > high):
            raise ValueError(value)
        return float(value)

    def parse(self, text: str) -> Any:
        return None if self.none and text.lower() == "none" else parse_number(text)

    def schema(self) -> dict[str, Any]:
        if self.infinite:
            return {"$ref": "#/$defs/number_or_null"}
        schema: dict[str, Any] = {"type": ["number", "null"] if self.none else "number"}
        if self.low is not None:
            schema["exclusiveMinimum" if self.low_open else "minimum"] = self.low
        if self.high is not None:
            schema["exclusiveMaximum" if self.high_open else "maximum"] = self.high
        return schema

    def metavar(self) -> str:
        return "SECONDS" if self.unit == "seconds" else "X"


@dataclass(frozen=True)
class Flag(Rule):
    def words(self) -> str:
        return "True or False"

    def check(self, value: Any) -> bool:
        if not isinstance(value, bool):
            raise ValueError(value)
        return value

    def parse(self, text: str) -> Any:
        lowered = text.lower()
        if lowered in TRUE_WORDS:
            return True
        if lowered in FALSE_WORDS:
            return False
        return text

    def schema(self) -> dict[str, Any]:
        return {"type": "boolean"}


@dataclass(frozen=True)
class Grid(Rule):
    def words(self) -> str:
        return "(rows, cols): two whole numbers >= 1"

    def check(self, value: Any) -> tuple[int, int]:
        if not isinstance(value, (tuple, list)) or len(value) != 2 or not all(_is_whole(n) and n >= 1 for n in value):
            raise ValueError(value)
        return int(value[0]), int(value[1])

    def parse(self, text: str) -> Any:
        return _numbers(text)

    def schema(self) -> dict[str, Any]:
        return {"type": "array", "items": {"type": "integer", "minimum": 1}, "minItems": 2, "maxItems": 2}

    def metavar(self) -> str:
        return "ROWSxCOLS"


@dataclass(frozen=True)
class Region(Rule):
    def words(self) -> str:
        return "(width, height) from (0, 0) or (xmin, ymin, xmax, ymax): finite numbers with width and height > 0"

    def check(self, value: Any) -> Bounds:
        if not isinstance(value, (tuple, list)) or len(value) not in (2, 4):
            raise ValueError(value)
        if not all(_is_number(v) and math.isfinite(v) for v in value):
            raise ValueError(value)
        xmin, ymin, xmax, ymax = (0.0, 0.0, *value) if len(value) == 2 else value
        if not (xmax > xmin and ymax > ymin):
            raise ValueError(value)
        return float(xmin), float(ymin), float(xmax), float(ymax)

    def parse(self, text: str) -> Any:
        return _numbers(text)

    def schema(self) -> dict[str, Any]:
        return {"type": "array", "items": {"type": "number"}, "minItems": 4, "maxItems": 4}

    def metavar(self) -> str:
        return "W,H"


@dataclass(frozen=True)
class Location(Rule):
    """A point (x, y) of finite numbers; :func:`make_settings` checks it lies in the region."""

    def words(self) -> str:
        return "a point (x, y) inside the region"

    def check(self, value: Any) -> Point:
        if not isinstance(value, (tuple, list)) or len(value) != 2:
            raise ValueError(value)
        if not all(_is_number(v) and math.isfinite(v) for v in value):
            raise ValueError(value)
        return float(value[0]), float(value[1])

    def parse(self, text: str) -> Any:
        return _numbers(text)

    def schema(self) -> dict[str, Any]:
        return {"$ref": "#/$defs/point"}

    def metavar(self) -> str:
        return "X,Y"


@dataclass(frozen=True)
class StrategyName(Rule):
    """The name of a registered strategy (:mod:`pytest_drt.strategy_registry`)."""

    def words(self) -> str:
        return "one of " + ", ".join(repr(name) for name in strategy_names())

    def check(self, value: Any) -> str:
        if not isinstance(value, str) or value not in strategy_names():
            raise ValueError(value)
        missing = strategy(value).missing()
        if missing is not None:
            raise Unavailable(missing)
        return value

    def parse(self, text: str) -> Any:
        return text

    def schema(self) -> dict[str, Any]:
        return {"type": "string", "examples": list(strategy_names())}

    def metavar(self) -> str:
        return "NAME"

    def suggestion(self, value: Any) -> str | None:
        return _closest([value], strategy_names())


@dataclass(frozen=True)
class Kinds(Rule):
    """A failing verdict kind or a non-empty list of them, kept in the oracle's order."""

    def words(self) -> str:
        kinds = ", ".join(repr(kind) for kind in FAILING_KINDS)
        return f"a verdict kind or a non-empty list of them, from {kinds}"

    def check(self, value: Any) -> tuple[str, ...]:
        kinds = (value,) if isinstance(value, str) else value
        if not isinstance(kinds, (tuple, list, set, frozenset)) or not kinds:
            raise ValueError(value)
        if not all(isinstance(kind, str) and kind in FAILING_KINDS for kind in kinds):
            raise ValueError(value)
        return tuple(kind for kind in FAILING_KINDS if kind in kinds)

    def parse(self, text: str) -> Any:
        return tuple(text.replace(",", " ").split())

    def schema(self) -> dict[str, Any]:
        return {"type": "array", "items": {"$ref": "#/$defs/kind"}, "minItems": 1}

    def metavar(self) -> str:
        return "KINDS"

    def suggestion(self, value: Any) -> str | None:
        kinds = (value,) if isinstance(value, str) else value if isinstance(value, Iterable) else ()
        return _closest(kinds, FAILING_KINDS)


@dataclass(frozen=True)
class Aggregate(Rule):
    def words(self) -> str:
        return "'max', 'mean', 'median' or a quantile in (0, 1)"

    def check(self, value: Any) -> str | float:
        if value in AGGREGATES:
            return str(value)
        if _is_number(value) and 0 < value < 1:
            return float(value)
        raise ValueError(value)

    def parse(self, text: str) -> Any:
        return text if text in AGGREGATES else parse_number(text)

    def schema(self) -> dict[str, Any]:
        return {"oneOf": [{"enum": list(AGGREGATES)}, {"type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 1}]}

    def metavar(self) -> str:
        return "HOW"


@dataclass(frozen=True)
class Choice(Rule):
    """One of a few names."""

    names: tuple[str, ...]

    def words(self) -> str:
        return " or ".join(repr(name) for name in self.names)

    def check(self, value: Any) -> str:
        if value not in self.names:
            raise ValueError(value)
        return str(value)

    def parse(self, text: str) -> Any:
        return text

    def schema(self) -> dict[str, Any]:
        return {"enum": list(self.names)}

    def metavar(self) -> str:
        return "|".join(self.names)


@dataclass(frozen=True)
class Workers(Rule):
    def words(self) -> str:
        return "a whole number >= 1 or 'auto'"

    def check(self, value: Any) -> int | str:
        if value == "auto":
            return "auto"
        if not _is_whole(value) or value < 1:
            raise ValueError(value)
        return int(value)

    def parse(self, text: str) -> Any:
        return text if text == "auto" else parse_number(text)

    def schema(self) -> dict[str, Any]:
        return {"oneOf": [{"type": "integer", "minimum": 1}, {"const": "auto"}]}


REQUIRED: Any = object()
"""The default of a setting that has none (``budget``: :func:`make_settings` asks for it)."""


@dataclass(frozen=True)
class Setting:
    """One entry of the registry: everything the code, the plugin and the docs say of a setting."""

    rule: Rule
    default: Any
    help: str
    """What it means, a phrase; it follows what is allowed in messages, ``--help`` and the docs."""
    default_text: str = ""
    """The default in words, where its value does not say it (``start``: mid-height of the left edge)."""
    strategy_parameter: bool = False
    """Read only by the strategies that list it (:mod:`pytest_drt.strategy_registry`)."""
    ini: bool = True
    """Has the ini twin ``drt_<name>`` (``seed`` has not: ini ``drt_seed`` is the base seed)."""
    option: str = ""
    """Its command-line twin, a default above ini and below markers (``--drt-timeout``)."""
    name: str = ""
    """Filled in from the field's name."""

    @property
    def allowed(self) -> str:
        """What is allowed and what it means: ``a whole number >= 1 (trial seeds per scenario)``."""
        notes = [self.help] if self.help else []
        if isinstance(self.rule, Number) and self.rule.infinite:
            notes.append(f"math.inf for {self.rule.infinite}")
        return self.rule.words() + (f" ({'; '.join(notes)})" if notes else "")

    def check(self, value: Any) -> Any:
        """``value`` normalised, or :class:`SettingsError` naming this setting and what is allowed."""
        try:
            return self.rule.check(value)
        except Unavailable as error:
            raise SettingsError(self.name, value, f"{self.allowed}; {error}") from None
        except ValueError:
            try:
                close = self.rule.suggestion(value)
            except Exception:  # a value that cannot even be looked through: no suggestion
                close = None
            raise SettingsError(self.name, value, self.allowed, meant=close) from None

    def parse(self, text: str) -> Any:
        """An ini or command-line text as a value (checked after)."""
        return self.rule.parse(text.strip())

    @property
    def shown_default(self) -> str:
        """The default as the docs and ``--help`` write it."""
        if self.default_text:
            return self.default_text
        if self.default is REQUIRED:
            return "required"
        value = self.default
        if isinstance(value, float) and math.isinf(value):
            return "inf"
        if isinstance(value, tuple) and self.rule == Kinds():
            return "every failing kind"
        if isinstance(value, tuple):
            return "x".join(f"{v:g}" for v in value) if isinstance(self.rule, Grid) else repr(value)
        if isinstance(value, float):
            return f"{value:g}"
        return repr(value) if isinstance(value, str) else f"{value}"

    def schema(self) -> dict[str, Any]:
        notes = [self.help]
        if isinstance(self.rule, Number) and self.rule.infinite:
            notes.append(f"null (math.inf): {self.rule.infinite}")
        if isinstance(self.rule, Whole) and self.rule.none:
            notes.append(f"null: {self.default_text}")
        return {**self.rule.schema(), "description": "; ".join(notes)}


def setting(rule: Rule, default: Any, help: str, **more: Any) -> Any:
    """A field of :class:`Settings` that carries its registry entry."""
    entry = Setting(rule, default, help, **more)
    if default is REQUIRED:
        return field(metadata={"drt": entry})
    return field(default=default, metadata={"drt": entry})


UNIT = Number(0, 1)


@dataclass(frozen=True)
class Settings:
    """Everything that defines a campaign. Build it with :func:`make_settings`, which validates.
    Each field is a registry entry (:data:`SETTINGS`)."""

    budget: float = setting(
        Number(0, low_open=True, infinite="none"),
        REQUIRED,
        "the longest acceptable path length",
        default_text="required, unless ratio is given (then math.inf)",
    )
    ratio: float | None = setting(
        Number(1, none=True),
        None,
        "a path longer than ratio x the layout's shortest path for the robot fails, as suboptimal",
    )
    iterations: int = setting(Whole(1), 200, "scenarios per campaign")
    grid: tuple[int, int] = setting(Grid(), (9, 9), "rows x cols of equal cells, one possible obstacle each")
    region: Bounds = setting(
        Region(), (0.0, 0.0, 100.0, 100.0), "the planning region", default_text="(100, 100) from (0, 0)"
    )
    start: Point = setting(Location(), (0.0, 50.0), "where paths start", default_text="mid-height of the left edge")
    goal: Point = setting(Location(), (100.0, 50.0), "where paths end", default_text="mid-height of the right edge")
    robot_radius: float = setting(
        Number(0),
        0.0,
        "the robot is a disc of this radius: a path that comes closer than r + robot_radius to a centre collides",
        option="--drt-robot-radius",
    )
    clearance: float = setting(
        Number(0),
        0.0,
        "keep every obstacle at least this far from the start and the goal; 0: the paper's rule",
        default_text="robot_radius",
    )
    seed: int = setting(
        Whole(0),
        0,
        "the campaign seed",
        default_text="derived from the base seed and the node id (0 in falsify())",
        ini=False,
    )
    strategy: str = setting(StrategyName(), "drt", "the search strategy")
    quality: str = setting(
        Choice(("length", "ratio")),
        "length",
        "what a strategy learns from: length, Q = 1/length (the paper's); ratio, Q = optimum/length (how far "
        "from the best possible path)",
    )
    delta: float = setting(
        UNIT, 0.1, "DRT's profile step towards a cell that held an obstacle", strategy_parameter=True
    )
    delta_prime: float = setting(UNIT, 0.05, "DRT's profile step away from a free cell", strategy_parameter=True)
    initial: float = setting(UNIT, 0.5, "every cell's initial obstacle probability", strategy_parameter=True)
    batch: int | None = setting(
        Whole(1, none=True),
        None,
        "layouts a batch strategy proposes at once",
        default_text="the strategy's default (random 1, cem 20, guided 1)",
        strategy_parameter=True,
    )
    elite: float = setting(
        Number(0, 1, low_open=True),
        0.2,
        "the fraction of a cem batch, of lowest quality, that the profile learns from",
        strategy_parameter=True,
    )
    smoothing: float = setting(
        Number(0, 1, low_open=True),
        0.7,
        "how far cem moves the profile towards its elite's mean each batch",
        strategy_parameter=True,
    )
    epsilon: float = setting(
        Number(0, 0.5, high_open=True),
        0.02,
        "cem keeps every cell's probability in [epsilon, 1 - epsilon]",
        strategy_parameter=True,
    )
    rerun: float = setting(
        Number(0, 1),
        0.2,
        "the chance that guided plans its best layout again with a fresh seed instead of changing it",
        strategy_parameter=True,
    )
    explore: bool = setting(
        Flag(), False, "run every replayed layout and every iteration instead of stopping at the first failure"
    )
    fail_on: tuple[str, ...] = setting(
        Kinds(),
        FAILING_KINDS,
        "the verdict kinds that fail a test, e.g. fail_on=('timeout', 'error', 'collision'): keep timeout, or a "
        "planner that hangs passes",
    )
    repeats: int = setting(Whole(1), 1, "trial seeds per scenario")
    aggregate: str | float = setting(Aggregate(), "max", "how a scenario's trial lengths combine")
    seed_globals: bool = setting(Flag(), True, "seed Python's random and numpy's global generator from each trial seed")
    shrink: bool = setting(Flag(), True, "shrink a failure to a 1-minimal obstacle layout")
    shrink_calls: int = setting(Whole(0), 500, "planner calls a campaign spends shrinking")
    shrink_time: float = setting(
        Number(0, low_open=True, unit="seconds", infinite="no limit"),
        300.0,
        "safety stop: at most this long shrinking one failure",
    )
    shrink_seeds: int = setting(Whole(1), 1, "trial seeds each candidate layout is tried with while shrinking")
    confirm: int = setting(Whole(0), 20, "fresh seeds a minimal layout is replayed with; 0 turns confirmation off")
    min_fail_rate: float = setting(
        UNIT,
        0.0,
        "the confirmed failure rate a long path, no path or timeout must reach to fail; a collision or another "
        "wrong answer fails at any",
    )
    isolate: bool = setting(
        Flag(), False, "run planner calls in a worker process that survives crashes", option="--drt-isolate"
    )
    workers: int | str = setting(
        Workers(),
        1,
        "worker processes making planner calls at once; auto: the cores, shared with pytest-xdist's workers",
        option="--drt-workers",
    )
    chains: int = setting(Whole(1), 1, "independent campaigns from derived seeds, merged")
    timeout: float = setting(
        Number(0, low_open=True, unit="seconds", infinite="no limit"),
        math.inf,
        "per planner call: past it, the verdict is timeout",
        option="--drt-timeout",
    )
    max_time: float = setting(
        Number(0, low_open=True, unit="seconds", infinite="no limit"),
        math.inf,
        "per campaign: search, shrinking and confirmation",
        option="--drt-max-time",
    )
    max_saved: int = setting(Whole(0), 20, "saved failures replayed per test, newest first")

    @property
    def shrink_needed(self) -> int:
        """Of the ``shrink_seeds`` seeds, how many a candidate layout must fail on to count as failing
        with a kind ``min_fail_rate`` judges (:meth:`needed` for any kind)."""
        return self.needed("budget")  # any kind min_fail_rate judges

    def fail_rate(self, kind: str) -> float:
        """The confirmed rate at which a failure of ``kind`` fails the test: ``min_fail_rate`` for the
        kinds it judges (:data:`pytest_drt.kinds.RATED_KINDS`), 0 (any rate) for a wrong answer."""
        return self.min_fail_rate if kind in RATED_KINDS else 0.0

    def needed(self, kind: str) -> int:
        """:attr:`shrink_needed` for a failure of ``kind``, by its :meth:`fail_rate` (1 for a wrong answer)."""
        return max(1, math.ceil(self.fail_rate(kind) * self.shrink_seeds))

    def to_dict(self) -> dict[str, Any]:
        """The settings as JSON-ready plain data (tuples become lists)."""
        return {key: list(value) if isinstance(value, tuple) else value for key, value in asdict(self).items()}


def _registry() -> dict[str, Setting]:
    entries = {}
    for each in fields(Settings):
        entry: Setting = each.metadata["drt"]
        object.__setattr__(entry, "name", each.name)
        entries[each.name] = entry
    return entries


SETTINGS: dict[str, Setting] = _registry()
"""The registry: every setting by name, in the order of :class:`Settings`."""
SETTING_NAMES: tuple[str, ...] = tuple(SETTINGS)
STRATEGY_SETTINGS = frozenset(name for name, entry in SETTINGS.items() if entry.strategy_parameter)
"""The settings that only some strategies read."""
INI_SETTINGS: tuple[str, ...] = tuple(name for name, entry in SETTINGS.items() if entry.ini)
"""The settings that have an ini twin ``drt_<name>``."""


def settings_schema() -> dict[str, Any]:
    """The JSON schema of a campaign's ``settings`` in the report (``report/schema.json`` holds it)."""
    return {
        "type": "object",
        "required": list(SETTING_NAMES),
        "properties": {name: entry.schema() for name, entry in SETTINGS.items()},
    }


def check_names(options: Mapping[str, Any]) -> None:
    """Raise SettingsError for the first key that is not a setting, suggesting the closest one."""
    for name, value in options.items():
        if name not in SETTINGS:
            close = difflib.get_close_matches(name, SETTING_NAMES, n=1)
            meant = close[0] if close else None
            raise SettingsError(name, value, "the settings are " + ", ".join(SETTING_NAMES), unknown=True, meant=meant)


def check_point(name: str, given: Any, region: Bounds) -> Point:
    """``start`` or ``goal`` as (x, y) floats when it is a point of finite numbers in ``region``,
    else :class:`SettingsError` naming it and the region."""
    xmin, ymin, xmax, ymax = region
    inside = f"a point (x, y) inside the region [{xmin:g}, {xmax:g}] x [{ymin:g}, {ymax:g}]"
    try:
        x, y = SETTINGS[name].rule.check(given)
    except ValueError:
        raise SettingsError(name, given, inside) from None
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        raise SettingsError(name, given, inside)
    return x, y


def check_value(name: str, value: Any) -> Any:
    """Setting ``name``'s ``value``, validated on its own (:class:`SettingsError` if not allowed)."""
    return SETTINGS[name].check(value)


def parse_ini(name: str, text: str) -> Any:
    """Turn an ini string into the Python value of setting ``name`` (validation comes after):
    pairs are written ``9x9``, ``9,9``, ``9 9`` or ``(9, 9)``; flags take true/false (yes/no,
    on/off, 1/0); ``fail_on`` is a list of kinds separated by commas or spaces."""
    return SETTINGS[name].parse(text)


def check_clearance(value: Any) -> float:
    """``value`` as a float when it is a finite number >= 0, else SettingsError naming ``clearance``
    (the setting's check, and :class:`pytest_drt.Workspace`'s)."""
    checked: float = SETTINGS["clearance"].check(value)
    return checked


class DrtVacuousWarning(UserWarning):
    """A campaign that cannot find anything as set up (every map empty, start at the goal, ...), or
    whose layouts can never block the straight line from start to goal."""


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
    chosen = settings.fail_on != FAILING_KINDS  # fail_on as given, not the default
    if chosen and "crash" in settings.fail_on and not settings.isolate and settings.workers == 1:
        reasons.append(
            "fail_on names crash, which only a planner call in a worker process can give: set isolate=True "
            "(or --drt-isolate), or a planner that crashes takes the session down"
        )
    return reasons


def worker_count(workers: int | str) -> int:
    """How many worker processes ``workers`` means here: ``"auto"`` is this machine's cores,
    shared among the pytest-xdist workers when there are some (PYTEST_XDIST_WORKER_COUNT)."""
    if workers != "auto":
        return int(workers)
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    sharing = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or 1)
    return max(1, cores // max(1, sharing))


POINTS = ("start", "goal")
"""The settings checked against the region, with defaults that follow it."""


def make_settings(**options: Any) -> Settings:
    """Validate ``options`` (any subset of the setting names) and fill in the defaults.

    ``region`` may be ``(width, height)`` from (0, 0) or ``(xmin, ymin, xmax, ymax)``; ``start`` and
    ``goal`` default to the mid-height points of the region's left and right edges.
    """
    check_names(options)
    if "budget" in options and options["budget"] is None and options.get("ratio") is not None:
        options = {name: value for name, value in options.items() if name != "budget"}  # None beside ratio: none
    if "budget" not in options and options.get("ratio") is None:
        raise SettingsError(
            "budget",
            None,
            "a number > 0, the longest acceptable path length (or give ratio=k instead)",
            missing=True,
        )
    values = {
        name: entry.check(options[name]) for name, entry in SETTINGS.items() if name in options and name not in POINTS
    }
    xmin, ymin, xmax, ymax = values.setdefault("region", Settings.region)
    middle = (ymin + ymax) / 2
    for name, default in zip(POINTS, ((xmin, middle), (xmax, middle))):
        values[name] = check_point(name, options.get(name, default), values["region"])
    values.setdefault("budget", math.inf)  # ratio alone judges the paths
    if "clearance" not in values:
        values["clearance"] = values.get("robot_radius", Settings.robot_radius)
    _check_strategy_parameters(options, values.get("strategy", Settings.strategy))
    if values.get("min_fail_rate", 0.0) > 0 and values.get("confirm", Settings.confirm) == 0:
        raise SettingsError(
            "min_fail_rate",
            options["min_fail_rate"],
            "0 when confirm=0: the failure rate it is compared with is measured by confirmation (set confirm >= 1)",
        )
    return Settings(**values)


def strategy_parameters(strategy: str) -> tuple[str, ...]:
    """The strategy parameters ``strategy`` reads (none for a name that is not registered)."""
    entry = strategies().get(strategy)
    return () if entry is None else entry.parameters


def strategy_defaults(defaults: dict[str, Any], strategy: Any) -> dict[str, Any]:
    """Defaults shared by campaigns of every strategy (the ini file's) for one of ``strategy``:
    without the strategy parameters it does not read."""
    if strategy not in strategy_names():
        return dict(defaults)  # make_settings names the bad strategy
    unread = STRATEGY_SETTINGS - set(strategy_parameters(strategy))
    return {name: value for name, value in defaults.items() if name not in unread}


def either(words: list[str]) -> str:
    """``'a'``, ``'a' or 'b'``, ``'a', 'b' or 'c'``; ``none`` for no words."""
    if not words:
        return "none"
    return words[0] if len(words) == 1 else f"{', '.join(words[:-1])} or {words[-1]}"


def _check_strategy_parameters(options: dict[str, Any], strategy: str) -> None:
    """A strategy parameter the chosen strategy does not read is an error, not silently ignored."""
    reads = strategy_parameters(strategy)
    for name in options:
        if name in STRATEGY_SETTINGS and name not in reads:
            readers = either([repr(other) for other, entry in strategies().items() if name in entry.parameters])
            read = ", ".join(reads) or "none of them"
            raise SettingsError(
                name, options[name], f"given only with strategy={readers} (strategy={strategy!r} reads {read})"
            )
