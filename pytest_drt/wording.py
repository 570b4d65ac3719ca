"""How pytest-drt words its facts, once, for every output: the failure message, the terminal
summary, the HTML report. Each phrase takes plain values or the plain data of
:mod:`pytest_drt.outcome` (a scenario, a reproduction, a confirmation as dicts).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from .kinds import KIND

if TYPE_CHECKING:
    from .scenario import Workspace

ORIGINS = {"drt_example": "drt_example", "database": "saved failure"}
"""How a replayed layout's origin is named."""

LEGEND = "(top row = highest y; # obstacle, . free, S start, G goal)"

BOUNDS = {
    "shrink_calls": "shrinking stopped at shrink_calls={calls}",
    "shrink_time": "shrinking stopped at shrink_time={time:g}s",
    "max_time": "shrinking stopped at the campaign's max_time={max_time:g}s",
    "interrupted": "shrinking was interrupted",
}
"""Why shrinking stopped before 1-minimality, by its bound."""

MACHINE_SPEED = (
    "this layout depends on the machine's speed (shrink_time is a safety stop): to make it reproducible, "
    "raise shrink_time (math.inf for no limit) and bound shrinking by shrink_calls"
)


def plural(number: int, noun: str) -> str:
    """``1 scenario``, ``2 scenarios``."""
    return f"{number} {noun}" + ("" if number == 1 else "s")


def percent(fraction: float) -> str:
    return f"{fraction * 100:.0f} %"


def number(value: float | None) -> str:
    """A setting's number as written in messages; None (JSON's infinity) reads ``inf``."""
    return "inf" if value is None else f"{value:g}"


def literal(value: float) -> str:
    """A number as Python reads it back to the bit: ``130`` for a whole float, else its repr."""
    return str(int(value)) if float(value).is_integer() and abs(value) < 2**53 else repr(value)


def ratio_number(value: float, bound: float | None) -> str:
    """A path's length / optimum to 3 decimals, or as many more (up to 6) as tell it from the
    ``ratio`` bound it is judged by: ``1.0403`` against 1.04, not ``1.040``."""
    decimals = 3
    while bound is not None and value != bound and decimals < 6 and f"{value:.{decimals}f}" == f"{bound:.{decimals}f}":
        decimals += 1
    return f"{value:.{decimals}f}"


def rate_text(failures: int, runs: int, noun: str) -> str:
    """``7 of 20 fresh seeds (35 %, 95 % CI 15-59 %)``: a count, its rate and the Clopper-Pearson interval."""
    from .stats import clopper_pearson  # scipy: only when a rate is worded

    low, high = clopper_pearson(failures, runs)
    return f"{failures} of {runs} {noun} ({percent(failures / runs)}, 95 % CI {low * 100:.0f}-{percent(high)})"


def regression_line(cells: Iterable[Iterable[int]], seed: int) -> str:
    """The marker that replays a layout with its planner seed before every search."""
    obstacles = ", ".join(f"({i}, {j})" for i, j in cells)
    return f"@pytest.mark.drt_example(obstacles=[{obstacles}], seed={seed})"


SAVED_RERUN = "it replays this saved failure from the failure database; elsewhere the regression line does"
"""What the rerun command of a failure replayed from the failure database needs said: the seed
alone does not find that layout again."""


def says_where_it_failed(minimal: Mapping[str, Any], found: Mapping[str, Any]) -> bool:
    """True when the minimal layout's verdict says where or how it failed (its kind
    :attr:`~pytest_drt.kinds.VerdictKind.locates`) in other words than the layout as found's
    (another cell or segment of a collision, another exception): worth its own line."""
    kind = KIND.get(minimal["kind"])
    return kind is not None and kind.locates and minimal["detail"] != found["detail"]


def longest_length(campaign: Mapping[str, Any]) -> float | None:
    """The longest path a campaign judged: its search's and the layouts it replayed before it
    (``drt_example`` markers, saved failures); None when none had a length."""
    lengths = [length for length in campaign["lengths"] if length is not None]
    lengths += [replay["length"] for replay in campaign["replays"] if replay["length"] is not None]
    return max(lengths) if lengths else None


def rerun_note(scenario: Mapping[str, Any]) -> str:
    """:data:`SAVED_RERUN` for a failure replayed from the failure database, else nothing."""
    return SAVED_RERUN if scenario["origin"] == "database" else ""


def already_above(reproduction: Mapping[str, Any]) -> bool:
    """True when a failure is a ``drt_example`` replayed and its regression line replays that very
    layout with that seed: the line stands above the test already."""
    failure = reproduction["failure"]
    same_cells = sorted(map(tuple, reproduction["obstacles"])) == sorted(map(tuple, failure["obstacles"]))
    return failure["origin"] == "drt_example" and same_cells and reproduction["seed"] == failure["seed"]


def regression_label(reproduction: Mapping[str, Any]) -> str:
    """What a failure's regression line is for: to paste above the test, or already there."""
    if already_above(reproduction):
        return "already above the test: the drt_example that failed"
    return "paste above the test" + ("; shrinking is off" if reproduction["minimal"] is None else "")


def kind_counts(counts: Mapping[str, int], noun: str = "failure") -> str:
    """``3 budget failures, 1 collision failure``, in name order: counts that cannot be read as a
    budget or a setting."""
    return ", ".join(f"{count} {kind} {noun}" + ("" if count == 1 else "s") for kind, count in sorted(counts.items()))


def origin_name(origin: str) -> str:
    return ORIGINS.get(origin, origin)


def collisions_text(scenario: Mapping[str, Any], counted: int) -> str | None:
    """How many of a collision's segments collide (``counted``: the most that were counted) and the
    deepest; for one segment through several circles, the deepest circle (the verdict's words name
    the first in row-major order); None for one segment into one circle."""
    collision = scenario.get("collision")
    if collision is None or collision["deepest"] is None:
        return None
    count = collision["colliding"] or 0
    deepest = collision["deepest"]
    i, j = deepest["cell"]
    if count == 1 and deepest["cell"] != collision["cell"]:  # one segment through several circles
        return (
            f"segment {deepest['segment']} enters more than one circle; the deepest, of cell ({i}, {j}), by"
            f" {deepest['depth']:.3g}"
        )
    if count < 2:
        return None
    many = count >= counted
    return (
        f"{f'{count} or more' if many else count} of the path's {scenario['path_points'] - 1} segments"
        f" enter a circle; the deepest{f' of the first {counted}' if many else ''}, segment {deepest['segment']},"
        f" enters the obstacle of cell ({i}, {j}) by {deepest['depth']:.3g}"
    )


def workspace_of(settings: Mapping[str, Any]) -> Workspace:
    """The workspace of a campaign's settings as plain data (its region, grid, start and goal)."""
    from .scenario import Workspace

    return Workspace(tuple(settings["region"]), tuple(settings["grid"]), settings["start"], settings["goal"])


def end_cell_note(obstacles: Sequence[Sequence[int]], settings: Mapping[str, Any], sampled: bool = False) -> str | None:
    """For a layout with an obstacle in the start's or the goal's own cell: a note on the trap it
    may be; else None. A no_path or error on every seed: a grid planner's blocked end cell
    (planners.md, "A grid planner"). With ``sampled`` (it failed on some seeds only): the narrow
    gap a sampling planner must find, and the ``clearance`` that keeps the cell free."""
    workspace = workspace_of(settings)
    held = {tuple(cell) for cell in obstacles}
    for name, point in (("start", workspace.start), ("goal", workspace.goal)):
        cell = workspace.cell_of(*point)
        if cell in held:
            robot = settings.get("robot_radius") or 0.0
            room = math.dist(point, workspace.centre(*cell)) - workspace.radius - robot
            reach = f" (its circle grown by the robot's radius {robot:g})" if robot else ""
            if sampled:
                clearance = math.ceil((room + robot) * 10 + 1e-9) / 10  # past the cell's centre: it stays free
                return (
                    f"the {name}'s own cell {cell} holds an obstacle, {room:.3g} from the {name}{reach}: a narrow"
                    f" gap, which a sampling planner may miss on some seeds; to test past it, clearance={clearance:g}"
                    " keeps obstacles out of the cells by the start and the goal (docs: planners.md, Start and"
                    " goal on the region's edge)"
                )
            return (
                f"an obstacle lies in the {name}'s own cell {cell}, {room:.3g} from the {name}{reach}: if the"
                f" planner plans on a grid, the fine cell holding the {name} is blocked when resolution + inflate"
                f" >= b = {workspace.margin:.3g}; on a finer grid it is free and the cause lies elsewhere (docs:"
                " planners.md, A grid planner)"
            )
    return None


def where(scenario: Mapping[str, Any], settings: Mapping[str, Any]) -> str:
    """Where a scenario came from, in full: ``iteration 3 of 200 (strategy drt)``, ``drt_example #1
    (replayed before the search)``."""
    if scenario["origin"] == "search":
        chains = settings["chains"]
        chain = f" of chain {scenario['chain']} of {chains}" if chains > 1 else ""
        return f"iteration {scenario['iteration']} of {settings['iterations']}{chain} (strategy {settings['strategy']})"
    return f"{origin_name(scenario['origin'])} #{scenario['iteration']} (replayed before the search)"


def where_brief(scenario: Mapping[str, Any]) -> str:
    """Where a scenario came from, briefly: ``iteration 3``, ``saved failure #2``."""
    origin = scenario["origin"]
    if origin in ("search", "shrink"):
        return f"iteration {scenario['iteration']}"
    return f"{origin_name(origin)} #{scenario['iteration']}"


def rerun_fallback(settings: Mapping[str, Any], seed: int) -> str:
    """How to repeat a campaign that :func:`pytest_drt.falsify` ran (no command is known): its
    bounds as given (``budget``, ``ratio``, both, or ``budget=math.inf`` for neither), to the bit."""
    bounds = [f"{name}={literal(settings[name])}" for name in ("budget", "ratio") if settings.get(name) is not None]
    shown = ", ".join(bounds or ["budget=math.inf"])
    return f"falsify(planner, {shown}, seed={seed}, ...) with the same settings"


def shrinking_brief(reproduction: Mapping[str, Any]) -> list[str]:
    """How a failure was shrunk, in a few words: ``42 -> 3 obstacles, 1-minimal, 57 planner calls``."""
    minimal = reproduction["minimal"]
    found = len(reproduction["failure"]["obstacles"])
    if minimal is None:
        return [f"{plural(found, 'obstacle')}, not shrunk" + (": waived as found" if reproduction["screening"] else "")]
    if minimal["inherited"]:
        return [f"{plural(found, 'obstacle')}, saved 1-minimal: not shrunk again"]
    how = "1-minimal" if minimal["one_minimal"] else f"stopped early ({minimal['bound']})"
    shrunk = f"{found} -> {plural(len(minimal['obstacles']), 'obstacle')}"
    parts = [f"{shrunk}, {how}, {plural(minimal['calls'], 'planner call')}"]
    if minimal["note"]:
        parts.append(minimal["note"])
    return parts


def confirmation_brief(reproduction: Mapping[str, Any]) -> list[str]:
    """A failure's screened and confirmed rates, flaky and waived labels, in a few words."""
    parts = []
    screened = reproduction["screening"] is not None
    confirmed = "minimal, " if screened and reproduction["minimal"] is not None else ""  # two rates: which is which
    for prefix, confirmation in (("as found, ", reproduction["screening"]), (confirmed, reproduction["confirmation"])):
        if confirmation is None:
            continue
        parts.append(f"{prefix}fails in " + rate_text(confirmation["failures"], confirmation["runs"], "fresh seeds"))
        if confirmation["flaky"]:
            parts.append(FLAKY)
        if confirmation["deterministic"]:
            parts.append(deterministic_text(confirmation))
        if not confirmation["reproduced"]:
            parts.append(f"did not fail again with its own seed (gave {confirmation['own']}): not reproducible")
        elif confirmation["own_path_moved"]:
            parts.append("failed again with its own seed on another path: the seed does not fix the planner")
    if reproduction["waived"]:
        parts.append("waived: below min_fail_rate")
    return parts


FLAKY = "flaky, it failed with its own seed only"
FLAKY_HINT = (
    "note: the planner failed here by the luck of one seed; to fail the test only on layouts that fail on a "
    "share of seeds, set min_fail_rate (e.g. min_fail_rate=0.2; see the docs' Sampling planners page)"
)


def deterministic_text(confirmation: Mapping[str, Any]) -> str:
    """Why a confirmation stopped after its first batch: every seed gave the same path, so the
    planner does not depend on its seed; or, for a verdict without a path, the same verdict, which
    does not show that much (a sampling planner may fail a layout on every seed)."""
    fresh = confirmation["runs"]
    own = confirmation["own"] is not None
    kind = confirmation["kind"]
    which = f" ({'its own and ' if own else ''}{fresh} fresh)"
    if kind in KIND and not KIND[kind].has_length:
        return (
            f"the same verdict, {kind}, on {fresh + own} seeds{which}: confirmation stops there (with no path"
            " to compare, the planner may still depend on its seed)"
        )
    return f"the same path on {fresh + own} seeds: the planner does not depend on its seed{which}"


def not_reproduced(
    confirmation: Mapping[str, Any], seed_globals: bool = True, planner_randomness: str | None = None
) -> str:
    """The warning for a layout that did not fail again with the seed it failed with, or failed
    again on another path. The causes it names: what the planner says its seed does not fix
    (``planner_randomness``) first, then with ``seed_globals`` off the global generators, then the
    usual suspects."""
    if confirmation["own"] == confirmation["kind"]:
        gave, lost = f"{confirmation['kind']} again, on another path", "may replay another path"
    else:
        gave, lost = f"{confirmation['own']}, not {confirmation['kind']}", "may not reproduce the failure"
    causes = "an unseeded generator such as np.random.default_rng(), the clock, threads"
    if not seed_globals:
        causes = "with seed_globals=False, random and np.random are not seeded before a call; or " + causes
    if planner_randomness:
        causes = f"{planner_randomness}; or " + causes
    return (
        f"warning: planned again with the seed it failed with, {confirmation['own_seed']}, the layout gave {gave}: the"
        f" planner draws from randomness its trial seed does not fix ({causes}), so the regression line {lost} and"
        " the minimal layout may not be minimal for it"
    )


def waived_line(reproduction: Mapping[str, Any], min_fail_rate: float) -> str:
    """A waived layout: its kind, size, rate and the line that replays it."""
    decisive = reproduction["screening"] or reproduction["confirmation"]
    how = " as found" if reproduction["screening"] is not None else ""
    return (
        f"waived: {reproduction['kind']}, {plural(len(reproduction['obstacles']), 'obstacle')}{how}, fails in "
        f"{rate_text(decisive['failures'], decisive['runs'], 'fresh seeds')}, below min_fail_rate "
        f"{percent(min_fail_rate)}: {reproduction['regression']}"
    )
