"""The strategy registry: every search strategy by name, with the settings it reads.

Pure Python (no numpy): the settings check and the plugin read it at collection time. A factory is
``factory(settings, rng)`` (``rng`` a ``numpy.random.Generator`` seeded from the campaign seed)
and returns an object with ``propose()`` (a list of bool obstacle matrices; an empty list ends the
search) and ``observe(outcomes)`` (the batch's :class:`pytest_drt.ScenarioRecord` objects, in
order); see :mod:`pytest_drt.strategies`. Built-in factories are named as ``"module:attribute"``
and imported on first use; third-party ones come from :func:`register_strategy` or the entry point
group ``pytest_drt.strategies``, loaded the first time the registry is read.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

ENTRY_POINT_GROUP = "pytest_drt.strategies"
"""The entry point group whose entries register strategies: ``name = "package.module:factory"``."""

StrategyFactory = Callable[[Any, Any], Any]
"""``factory(settings, rng) -> strategy`` (see the module docstring)."""

_NAME = re.compile(r"[a-z][a-z0-9_]*\Z")


@dataclass(frozen=True)
class StrategyEntry:
    """One strategy: its name, how to build it, the strategy parameters it reads and its words."""

    name: str
    factory: StrategyFactory | str
    """The factory, or ``"module:attribute"`` naming it (imported on first use)."""
    parameters: tuple[str, ...] = ()
    """The strategy parameters (settings such as ``initial``, ``batch``) it reads; giving another
    one with this strategy is an error."""
    title: str = ""
    """How messages name its campaigns: ``"DRT"`` gives "DRT campaign"."""
    summary: str = ""
    """What it does, in a sentence, for the docs."""
    requires: tuple[str, ...] = ()
    """Modules it imports that pytest-drt does not install (``hypothesis``): checked with the
    settings, so that a missing one is an error naming the setting, not a traceback mid-campaign."""
    install: str = ""
    """How to install what :attr:`requires` names."""

    def missing(self) -> str | None:
        """Why it cannot run here (a module of :attr:`requires` not installed), as words; None when it can."""
        from importlib.util import find_spec

        absent = [module for module in self.requires if find_spec(module) is None]
        if not absent:
            return None
        return f"strategy {self.name!r} needs {', '.join(absent)}, which is not installed: {self.install}"

    def load(self) -> StrategyFactory:
        """The factory itself (importing its module when it is named by a string)."""
        if callable(self.factory):
            return self.factory
        module, _, attributes = self.factory.partition(":")
        loaded: Any = importlib.import_module(module)
        for attribute in attributes.split("."):
            loaded = getattr(loaded, attribute)
        factory: StrategyFactory = loaded
        return factory

    @property
    def label(self) -> str:
        """How messages and the report name it: its title (``"DRT"``, ``"Guided"``), else its name."""
        return self.title or self.name

    @property
    def campaign_name(self) -> str:
        """``"DRT campaign"``, ``"Cross-entropy campaign"``, ...; the name itself without a title."""
        return f"{self.label} campaign"


BUILT_IN = (
    StrategyEntry(
        "drt",
        "pytest_drt.strategies:DynamicRandomTesting.from_settings",
        ("initial", "delta", "delta_prime"),
        "DRT",
        "the paper's Dynamic Random Testing: one layout at a time, eq. (1) after each (default)",
    ),
    StrategyEntry(
        "random",
        "pytest_drt.strategies:RandomTesting.from_settings",
        ("initial", "batch"),
        "Random-testing",
        "the paper's baseline: X stays at `initial`",
    ),
    StrategyEntry(
        "cem",
        "pytest_drt.strategies:CrossEntropy.from_settings",
        ("initial", "batch", "elite", "smoothing", "epsilon"),
        "Cross-entropy",
        "the cross-entropy method over the Bernoulli profile (Rubinstein and Kroese, *The Cross-Entropy Method*, "
        "2004; VerifAI's cross-entropy sampler is the nearest peer): draw `batch` layouts from X, keep the `elite` "
        "fraction of lowest quality (failures, quality 0, first; accepted verdicts without a length left out), "
        "X <- `smoothing` x mean(elite C) + (1 - `smoothing`) x X, kept in [`epsilon`, 1 - `epsilon`]",
    ),
    StrategyEntry(
        "guided",
        "pytest_drt.strategies:GuidedSearch.from_settings",
        ("initial", "batch", "rerun"),
        "Guided",
        "a local search that reads the path: it keeps every layout planned, takes the one of best shrunk "
        "score ((sum of its -Q + the mean) / (runs + 1)) and either plans it again with a fresh seed "
        "(probability `rerun`) or puts obstacles on 1-4 free cells of its best run's path and clears 0-2 obstacles "
        "2 or more cells from that path; it starts from 2 layouts drawn at `initial`, and draws a fresh one after 3 "
        "mutations in a row that found nothing (a deterministic planner's local optimum, or only verdicts `fail_on` "
        "leaves out)",
    ),
    StrategyEntry(
        "hypothesis",
        "pytest_drt.hypothesis:TargetedSearch.from_settings",
        (),
        "Hypothesis",
        "Hypothesis' targeted property-based testing (`hypothesis.target` on the path length), no example "
        "database, derandomised from the campaign seed: a further baseline, judged by the same oracle (needs "
        '`pip install "pytest-drt[hypothesis]"`)',
        requires=("hypothesis",),
        install='pip install "pytest-drt[hypothesis]"',
    ),
)

_REGISTRY: dict[str, StrategyEntry] = {entry.name: entry for entry in BUILT_IN}
_entry_points_loaded = False


def register_strategy(
    name: str,
    factory: StrategyFactory | str,
    *,
    parameters: tuple[str, ...] | list[str] = (),
    title: str = "",
    summary: str = "",
    replace: bool = False,
) -> StrategyEntry:
    """Make ``factory`` the strategy ``name``: usable as ``@pytest.mark.drt(strategy=name)`` and
    ``falsify(..., strategy=name)``. ``parameters`` names the strategy parameters it reads (from
    ``initial``, ``delta``, ``delta_prime``, ``batch``, ``elite``, ``smoothing``, ``epsilon``, ``rerun``).
    Registering a name again replaces it (a conftest imported twice); a built-in strategy's name is
    a ValueError unless ``replace``."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"strategy name {name!r} is not allowed: a lower-case identifier (letters, digits, '_') is")
    if not (callable(factory) or (isinstance(factory, str) and ":" in factory)):
        raise TypeError(f"the factory of strategy {name!r} must be callable or 'module:attribute', got {factory!r}")
    _load_entry_points()
    if any(entry.name == name for entry in BUILT_IN) and not replace:
        raise ValueError(f"strategy {name!r} is built in (register_strategy(..., replace=True) replaces it)")
    entry = StrategyEntry(name, factory, tuple(parameters), title, summary)
    _REGISTRY[name] = entry
    return entry


def unregister_strategy(name: str) -> None:
    """Remove a registered strategy (the built-in ones stay)."""
    if any(entry.name == name for entry in BUILT_IN):
        raise ValueError(f"strategy {name!r} is built in and cannot be removed")
    _REGISTRY.pop(name, None)


def strategy_label(name: str) -> str:
    """:attr:`StrategyEntry.label` of the strategy ``name``; the name itself when none is registered."""
    entry = strategies().get(name)
    return entry.label if entry is not None else name


def strategies() -> dict[str, StrategyEntry]:
    """Every registered strategy by name: the built-in ones first, in their order."""
    _load_entry_points()
    return dict(_REGISTRY)


def strategy_names() -> tuple[str, ...]:
    return tuple(strategies())


def strategy(name: str) -> StrategyEntry:
    """The entry of strategy ``name`` (KeyError when it is not registered)."""
    return strategies()[name]


def _load_entry_points() -> None:
    """Register the strategies of the ``pytest_drt.strategies`` entry point group, once. An entry
    point's object is a factory, optionally with ``parameters``, ``title`` and ``summary``
    attributes, or a :class:`StrategyEntry`."""
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    from importlib.metadata import entry_points

    for point in entry_points(group=ENTRY_POINT_GROUP):
        if point.name in _REGISTRY:
            continue
        loaded = point.load()
        if isinstance(loaded, StrategyEntry):
            _REGISTRY[point.name] = StrategyEntry(point.name, *_fields(loaded))
        else:
            _REGISTRY[point.name] = StrategyEntry(
                point.name,
                loaded,
                tuple(getattr(loaded, "parameters", ())),
                str(getattr(loaded, "title", "")),
                str(getattr(loaded, "summary", "")),
            )


def _fields(entry: StrategyEntry) -> tuple[Any, ...]:
    return entry.factory, entry.parameters, entry.title, entry.summary, entry.requires, entry.install
