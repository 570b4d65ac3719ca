"""From markers and ini defaults to engine settings and replayed layouts, with usage errors that
name the test, the keyword, the value and what is allowed."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pytest

from ..seeds import campaign_seed, example_seed
from ..settings import (
    INI_PREFIX,
    REQUIRED,
    SETTINGS,
    Setting,
    Settings,
    SettingsError,
    check_names,
    make_settings,
    strategy_defaults,
)

if TYPE_CHECKING:
    from ..scenario import Example

MARKER = "drt"
EXAMPLE_MARKER = "drt_example"
EXAMPLE_SHAPE = "obstacles=[(row, col), ...], a list of pairs of whole numbers, and optionally seed=N (N >= 0)"


def _keyword(entry: Setting) -> str:
    """``name=default`` as the marker's help writes it."""
    if entry.default is REQUIRED:
        return f"{entry.name}=<required>"
    if entry.default_text:
        return f"{entry.name}=..."
    if entry.name == "fail_on":
        return f"{entry.name}=(every failing kind)"
    value = entry.default
    return f"{entry.name}={value:g}" if isinstance(value, float) else f"{entry.name}={value!r}"


MARKER_HELP = (
    f"{MARKER}({', '.join(_keyword(entry) for entry in SETTINGS.values())}): run a Dynamic Random Testing "
    "campaign through the drt_scenarios fixture (pytest-drt)"
)
"""``pytest --markers``: every keyword of the drt marker, with its default."""
EXAMPLE_MARKER_HELP = (
    f"{EXAMPLE_MARKER}(obstacles=[(row, col), ...], seed=N): replay this obstacle layout with planner seed N "
    "before the drt search; stackable, replayed as written (pytest-drt)"
)


def usage(item: pytest.Item, text: str) -> pytest.UsageError:
    return pytest.UsageError(f"{item.nodeid}: {text}")


def marker_options(item: pytest.Item) -> dict[str, Any]:
    """Keywords of every drt marker on the item (module, class, function, and a parametrized case's
    ``pytest.param(..., marks=...)``), the closest winning. pytest lists a case's marks after its
    function's, so they are taken apart: the case's are the closest of all."""
    per_case = [mark for mark in getattr(getattr(item, "callspec", None), "marks", ()) if mark.name == MARKER]
    others = [mark for mark in item.iter_markers(MARKER) if not any(mark is case for case in per_case)]
    options: dict[str, Any] = {}
    for marker in [*reversed(others), *reversed(per_case)]:
        if marker.args:
            raise usage(item, f"@pytest.mark.drt takes keywords only (e.g. budget=130), got {marker.args!r}")
        options.update(marker.kwargs)
    return options


def settings_for(
    item: pytest.Item,
    ini: dict[str, Any],
    ini_text: dict[str, str],
    base_seed: int,
    iterations: int | None,
    command_line: dict[str, Any] | None = None,
) -> Settings:
    """The engine settings of one drt test: marker beats the command line's defaults
    (``--drt-isolate``, ``--drt-timeout``) beat ini beats defaults; ``iterations`` (the command
    line's override) beats all. Without a ``seed`` keyword the campaign seed derives from
    ``base_seed`` and the node id."""
    marked = marker_options(item)
    try:
        check_names(marked)
    except SettingsError as error:
        written = f"@pytest.mark.drt({error.name}={error.value!r})"
        raise usage(item, f"{written} is not a setting: {error.explanation}") from None
    defaults = {**ini, **(command_line or {})}
    strategy = marked.get("strategy", defaults.get("strategy", Settings.strategy))
    options = {**strategy_defaults(defaults, strategy), **marked}
    if "budget" not in options and options.get("ratio") is None:
        raise usage(
            item,
            "@pytest.mark.drt needs budget=<the longest acceptable path length>, a number > 0, or ratio=<k>, "
            f"a bound relative to the layout's shortest path (or set the ini option {INI_PREFIX}budget)",
        )
    if "seed" not in options:
        options["seed"] = campaign_seed(base_seed, item.nodeid)
    if iterations is not None:
        options["iterations"] = iterations
    try:
        return make_settings(**options)
    except SettingsError as error:
        if error.name in marked:
            where = f"@pytest.mark.drt({error.name}={error.value!r})"
        else:
            where = f"ini option {INI_PREFIX}{error.name} = {ini_text.get(error.name, '')!r} (with this test's marker)"
        raise usage(item, f"{where} is not allowed: {error.explanation}") from None


def examples_for(item: pytest.Item, settings: Settings) -> list[Example]:
    """The item's drt_example layouts in the order they are written (module, class, then the
    function's decorators from the top)."""
    from ..scenario import Example, Workspace

    workspace = Workspace.from_settings(settings)
    examples = []
    for index, marker in enumerate(reversed(list(item.iter_markers(EXAMPLE_MARKER))), start=1):
        given = [repr(arg) for arg in marker.args] + [f"{k}={v!r}" for k, v in marker.kwargs.items()]
        written = "@pytest.mark.drt_example(" + ", ".join(given) + ")"
        unknown = sorted(set(marker.kwargs) - {"obstacles", "seed"})
        if marker.args:
            raise usage(item, f"{written} is not allowed: drt_example takes keywords only, {EXAMPLE_SHAPE}")
        if unknown:
            names = ", ".join(unknown)
            raise usage(
                item, f"{written} is not allowed: {names} is not a keyword of drt_example, which takes {EXAMPLE_SHAPE}"
            )
        if "obstacles" not in marker.kwargs:
            raise usage(item, f"{written} is not allowed: drt_example takes {EXAMPLE_SHAPE}")
        obstacles, seed = marker.kwargs["obstacles"], marker.kwargs.get("seed")
        pairs = isinstance(obstacles, (list, tuple)) and all(
            isinstance(cell, (list, tuple)) and len(cell) == 2 and all(_whole(v) for v in cell) for cell in obstacles
        )
        if not pairs or (seed is not None and not (_whole(seed) and seed >= 0)):
            raise usage(item, f"{written} is not allowed: drt_example takes {EXAMPLE_SHAPE}")
        cells = tuple((int(i), int(j)) for i, j in obstacles)
        try:
            workspace.matrix(cells)
        except ValueError as error:
            raise usage(item, f"{written} is not allowed: {error}") from None
        seed = example_seed(settings.seed, index) if seed is None else seed
        examples.append(Example(cells, seed, "drt_example"))
    return examples


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)
