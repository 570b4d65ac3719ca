"""Plain-text failure messages and maps, readable in a CI log, rendered from a campaign's plain
data (:mod:`pytest_drt.outcome`) through :mod:`pytest_drt.wording`. Deterministic: no timings."""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from .kinds import KIND, RATED_KINDS
from .oracle import COLLISIONS_COUNTED
from .outcome import OPTIMUM_CELLS
from .runner import cut_line
from .seeds import chain_seed
from .strategy_registry import strategy_label
from .wording import (
    BOUNDS,
    FLAKY,
    FLAKY_HINT,
    LEGEND,
    MACHINE_SPEED,
    collisions_text,
    deterministic_text,
    kind_counts,
    longest_length,
    not_reproduced,
    number,
    origin_name,
    percent,
    plural,
    rate_text,
    ratio_number,
    regression_label,
    regression_line,
    rerun_fallback,
    rerun_note,
    says_where_it_failed,
    waived_line,
    where,
    where_brief,
    workspace_of,
)

if TYPE_CHECKING:
    from .result import Result

Data = Mapping[str, Any]

FAILURE_LINES = 20
"""At most this many failures are listed one per line."""

WAIVED_LINES = 5
"""At most this many waived layouts are listed one per line."""

TRACEBACK_LINES = 30

LINE_LIMIT = 1_000
"""Characters of one message line (a planner's exception can be megabytes long)."""


def ascii_map(obstacles: Sequence[Sequence[int]], settings: Data) -> str:
    """The layout, top row (highest y) first: ``#`` obstacle, ``.`` free, ``S``/``G`` start and goal.

    S and G mark the cells holding the start and the goal where those cells are free; an obstacle
    always shows as ``#``."""
    workspace = workspace_of(settings)
    rows, cols = workspace.grid
    marks = [["."] * cols for _ in range(rows)]
    for i, j in obstacles:
        marks[i][j] = "#"
    for point, mark in ((workspace.start, "S"), (workspace.goal, "G")):
        i, j = workspace.cell_of(*point)
        if marks[i][j] != "#":
            marks[i][j] = mark
    return "\n".join(" ".join(marks[i]) for i in range(rows - 1, -1, -1))


def length_line(scenario: Data, settings: Data) -> str:
    """The path's length against what judges it: the budget (when there is one) and, with
    ``ratio``, ratio x the layout's optimum."""
    budget, ratio, length, optimum = settings["budget"], settings["ratio"], scenario["length"], scenario["optimum"]
    if length is None:
        said = "no path, so no length" + (f" (budget {number(budget)})" if budget is not None else "")
        if scenario["kind"] not in ("no_path", "unsolvable"):  # their words say whether a path exists
            said += path_exists(scenario, settings)
        return said
    if not KIND[scenario["kind"]].joins_ends:
        return f"path length {length:.4f}, not judged: the path does not run from the start to the goal"
    parts = []
    if budget is not None:
        parts.append(f"{'>' if length > budget else '<='} budget {number(budget)}")
    if ratio is not None and optimum is not None:
        bound = ratio * optimum
        parts.append(
            f"{'>' if length > bound else '<='} {ratio:g} x optimum {optimum:.4f} = {bound:.4f}"
            f" ({ratio_number(length / optimum, ratio)} x optimum)"
        )
    said = f"path length {length:.4f} " + " and ".join(parts) if parts else f"path length {length:.4f}"
    if scenario["kind"] == "collision" and robot_has_path(scenario, settings) is False:
        said += f"{path_exists(scenario, settings)}: the planner should have returned None"  # (user trial 19)
    if scenario["kind"] == "budget" and ratio is None and optimum is not None and budget is not None:
        said += f" ({shortest_note(length, budget, optimum)})"
    return said


def robot_has_path(scenario: Data, settings: Data) -> bool | None:
    """Whether the robot has a path in the scenario's layout, when its data knows (its optimum, or
    the shortest path the report drew for it: :func:`pytest_drt.outcome.with_optimum`); else None."""
    if scenario.get("optimum") is not None:
        return True
    rows, cols = settings["grid"]
    if "optimum_path" in scenario and scenario["optimum_path"] is None and rows * cols <= OPTIMUM_CELLS:
        return False
    return None


def path_exists(scenario: Data, settings: Data) -> str:
    """Whether the robot has a path in a layout where the planner gave none (an ``error``, a
    ``timeout``, a ``crash``), when the data knows: ``""`` when it does not."""
    has_path = robot_has_path(scenario, settings)
    if has_path:
        return f"; a path exists: the shortest for the robot here is {scenario['optimum']:.4f}"
    if has_path is False:
        radius = settings["robot_radius"]
        robot = f"a robot of radius {radius:g}" if radius else "the robot"
        return f"; no path exists here for {robot}"
    return ""


def shortest_note(length: float, budget: float, optimum: float) -> str:
    """A budget failure's length against the layout's shortest path: the planner's fault, or no
    path meets the budget on this layout."""
    shortest = f"the shortest path for the robot here is {optimum:.4f}"
    if optimum > budget:
        return f"{shortest}: no path meets the budget"
    return f"{shortest}, this one {ratio_number(length / optimum, None)} x it"


def seeds_line(scenario: Data, campaign: Data) -> str:
    text = f"campaign {campaign['seed']}"
    if campaign["settings"]["chains"] > 1:
        text += f", chain {scenario['chain']} {chain_seed(campaign['seed'], scenario['chain'])}"
    if len(scenario["trials"]) == 1:
        return f"seeds: {text}, scenario (planner) {scenario['seed']}"
    return f"seeds: {text}, scenario {scenario['scenario_seed']}, failing trial (planner) {scenario['lead_seed']}"


def cut(line: str) -> str:
    """A line cut to :data:`LINE_LIMIT` characters."""
    return cut_line(line, LINE_LIMIT)


def describe(scenario: Data, campaign: Data, rerun: str) -> str:
    """One failing scenario in full: verdict, length vs budget, trials, seeds, rerun hint, map."""
    settings = campaign["settings"]
    rows, cols = settings["grid"]
    length = length_line(scenario, settings)
    lines = [
        f"verdict: {scenario['kind']} at {where(scenario, settings)}",
        length,
        *([f"why: {scenario['detail']}"] if scenario["detail"] not in length else []),  # else it says it again
        *collisions_line(scenario),
    ]
    trials = scenario["trials"]
    if len(trials) > 1:
        failing = sum(trial["kind"] == scenario["kind"] for trial in trials)
        lines.append(f"trials: {scenario['kind']} in {rate_text(failing, len(trials), 'trial seeds')}")
    if note := rerun_note(scenario):
        rerun += f" ({note})"
    lines += [
        seeds_line(scenario, campaign),
        f"rerun: {rerun}",
        f"found: {rows} x {cols} cells, {plural(len(scenario['obstacles']), 'obstacle')} {LEGEND}:",
        ascii_map(scenario["obstacles"], settings),
    ]
    if scenario["traceback"]:
        tail = scenario["traceback"].rstrip().splitlines()[-TRACEBACK_LINES:]
        lines += ["planner traceback:", *("  " + line for line in tail)]
    if scenario["output"]:
        lines += [f"planner output (the last lines of trial seed {scenario['lead_seed']}):"]
        lines += ["  " + line for line in scenario["output"].splitlines()]
    return "\n".join(cut(line) for line in lines)


def collisions_line(scenario: Data, prefix: str = "") -> list[str]:
    """For a collision with more than one colliding segment: how many, and the deepest."""
    text = collisions_text(scenario, COLLISIONS_COUNTED)
    return [] if text is None else [f"{prefix}collisions: {text}"]


def describe_minimal(reproduction: Data, campaign: Data) -> list[str]:
    """How the minimal layout was reached, its verdict and its map."""
    minimal = reproduction["minimal"]
    if minimal is None:
        return []
    settings = campaign["settings"]
    obstacles = len(minimal["obstacles"])
    if minimal["inherited"]:
        how = "saved 1-minimal and failing the same way again with its seed: not shrunk again"
        note = [f"note: {minimal['end_cell_note']}"] if minimal["end_cell_note"] else []
        return [f"minimal: {plural(obstacles, 'obstacle')} ({how})", *note]
    counts = f"{minimal['original_obstacles']} -> {plural(obstacles, 'obstacle')}"
    calls = plural(minimal["calls"], "planner call")
    seeds = settings["shrink_seeds"]
    seeds_text = f", each candidate tried with {seeds} seeds" if seeds > 1 else ""
    if minimal["one_minimal"] and obstacles == 0:
        how = f"it fails on the empty map: no obstacle is needed; {calls} spent shrinking{seeds_text}"
    elif minimal["one_minimal"]:
        with_seeds = "with its seed" if seeds == 1 else f"on enough of the {seeds} shrink seeds"  # not on every seed
        how = f"1-minimal: removing any one obstacle makes it pass {with_seeds}; {calls} spent shrinking"
    else:
        stop = BOUNDS[minimal["bound"] or "interrupted"].format(
            calls=settings["shrink_calls"],
            time=_infinite(settings["shrink_time"]),
            max_time=_infinite(settings["max_time"]),
        )
        limit = settings["shrink_time"]
        overran = limit is not None and minimal["calls"] and minimal["seconds"] > limit * OVERRUN
        if minimal["bound"] == "shrink_time" and overran:
            stop += f" ({minimal['seconds']:.3g}s: a planner call under way when it passed ran to its end)"
        how = f"{stop} after {calls}: the smallest failing layout so far, maybe not 1-minimal"
    rows, cols = settings["grid"]
    lines = [f"minimal: {counts} ({how})"]
    if minimal["bound"] == "shrink_time":
        lines.append(f"note: {MACHINE_SPEED}")
    minimal_length = length_line(minimal, settings)
    if minimal["kind"] == "no_path" and minimal["optimum"] is not None:  # its own why: the path that exists
        minimal_length = minimal["detail"]
    lines.append(f"minimal verdict: {minimal['kind']}, {minimal_length}" + shrink_trials(minimal))
    if says_where_it_failed(minimal, reproduction["failure"]):
        lines.append(f"minimal why: {minimal['detail']}")
    elif KIND[minimal["kind"]].locates and minimal["detail"] == reproduction["failure"]["detail"]:
        lines.append("minimal why: the same as above")  # said once; a missing line read as lost
    lines += collisions_line(minimal, "minimal ")
    if minimal["end_cell_note"]:
        lines.append(f"note: {minimal['end_cell_note']}")
    if minimal["obstacles"] != reproduction["failure"]["obstacles"]:  # the map as found is printed above already
        lines += [
            f"minimal: {rows} x {cols} cells, {plural(obstacles, 'obstacle')} {LEGEND}:",
            ascii_map(minimal["obstacles"], settings),
        ]
    else:
        lines.append("minimal: the layout as found (its map is above)")
    return lines


def _infinite(value: float | None) -> float:
    return float("inf") if value is None else value


def shrink_trials(scenario: Data) -> str:
    """How many of the shrink seeds a minimal layout failed with, when there were several."""
    trials = scenario["trials"]
    if len(trials) < 2:
        return ""
    failing = sum(trial["kind"] == scenario["kind"] for trial in trials)
    shown = f"; {scenario['kind']} with {rate_text(failing, len(trials), 'shrink seeds')}"
    return shown + f", this path with seed {scenario['lead_seed']}"  # the planner seed to replay it by hand


def confirmation_lines(confirmation: Data, seed_globals: bool = True, randomness: str | None = None) -> list[str]:
    """The confirmed failure rate, the flaky label and the own-seed check."""
    line = f"confirmation: fails in {rate_text(confirmation['failures'], confirmation['runs'], 'fresh seeds')}"
    if confirmation["flaky"]:
        line += ": " + FLAKY
    if confirmation["deterministic"]:
        line += "; " + deterministic_text(confirmation)
    lines = [line]
    if not confirmation["reproduced"] or confirmation["own_path_moved"]:
        lines.append(not_reproduced(confirmation, seed_globals, randomness))
    return lines


def describe_reproduction(reproduction: Data, campaign: Data, rerun: str) -> str:
    """A reported failure: the scenario as found, its minimal layout, its confirmation and its regression line."""
    settings = campaign["settings"]
    lines = [describe(reproduction["failure"], campaign, rerun)]
    threshold = f"min_fail_rate {percent(settings['min_fail_rate'])}"
    screening = reproduction["screening"]
    if screening is not None:
        rate = rate_text(screening["failures"], screening["runs"], "fresh seeds")
        lines.append(f"screening: as found, fails in {rate}: at least {threshold}, so it was shrunk")
    lines += describe_minimal(reproduction, campaign)
    confirmation = reproduction["confirmation"]
    if confirmation is not None:
        lines += confirmation_lines(confirmation, settings["seed_globals"], campaign.get("planner_randomness"))
        rare = confirmation["flaky"] or confirmation["rate"] < settings["min_fail_rate"]
        if rare and reproduction["kind"] not in RATED_KINDS:
            lines.append(
                f"note: a wrong answer ({reproduction['kind']}) fails the test at any rate; min_fail_rate does not "
                "waive one: no seed of a correct planner gives it"
            )
        elif confirmation["flaky"] and not settings["min_fail_rate"]:
            lines.append(FLAKY_HINT)
    if reproduction["lost_rate"]:
        lines.append(
            f"note: the minimal layout fails less often than {threshold}, so the regression line replays the "
            "layout as found; with shrink_seeds > 1, shrinking keeps only layouts that fail on enough seeds"
        )
    lines.append(f"regression ({regression_label(reproduction)}): " + reproduction["regression"])
    return "\n".join(lines)


def campaign_name(strategy: str) -> str:
    """``DRT campaign``, ``Cross-entropy campaign``, ...: after the strategy's title."""
    return f"{strategy_label(strategy)} campaign"


OVERRUN = 1.1
"""Shrinking that took more than this times ``shrink_time`` says how long it took: the bound is
checked between planner calls, and a slow planner's last call runs on."""


def headline(campaign: Data) -> str:
    failure = campaign["failure"]
    if failure["origin"] != "search":
        saved, kind = failure["saved_kind"], failure["kind"]
        another = f" (saved as {saved}, it fails now as {kind})" if saved is not None and saved != kind else ""
        name = origin_name(failure["origin"])
        replayed = f"{'An' if name[:1] in 'aeiou' else 'A'} {name} layout still breaks the planner{another}"
        failing = [entry for entry in campaign["failures"] if entry["origin"] != "search" and not entry["waived"]]
        if len(failing) > 1:  # with explore every replayed layout runs
            names = ", ".join(sorted({origin_name(entry["origin"]) for entry in failing}))
            replayed = f"{len(failing)} replayed layouts ({names}) still break the planner"
        if not campaign["scenarios"]:
            return f"{replayed}; the search did not run."
        return f"{replayed}; with explore the search ran as well: {searched(campaign)}"
    failures = campaign["failures"]
    waived = [reproduction for reproduction in campaign["reproductions"] if reproduction["waived"]]
    reported = [reproduction for reproduction in campaign["reproductions"] if not reproduction["waived"]]
    name = campaign_name(campaign["strategy"])
    if len(failures) == 1 or (not campaign["settings"]["explore"] and len(failures) == len(waived) + 1):
        earlier = f" ({plural(len(waived), 'earlier failure')} waived by min_fail_rate)" if waived else ""
        scenarios, iteration = campaign["scenarios"], failure["iteration"]
        single = campaign["settings"]["chains"] == 1  # chains number their scenarios each from 1
        within = (
            f" (the failure is scenario {iteration}; {_rest(iteration, scenarios)}, of the same batch, ran as well)"
            if single and iteration < scenarios
            else ""
        )
        return f"{name} falsified the planner after {plural(scenarios, 'scenario')}{earlier}{within}."
    # worse failures may have been waived before this one was shown (with explore: of its own kind)
    unwaived = " not waived by min_fail_rate" if waived else ""
    explore, single = campaign["settings"]["explore"], campaign["settings"]["chains"] == 1
    if len(reported) == 1:
        shown = f"the worst {failure['kind']} failure{unwaived} (iteration {failure['iteration']}) is shown"
    elif single:
        shown = f"the worst of each kind{unwaived}{'' if explore else ' in the batch that stopped it'} is shown"
    elif explore:
        shown = "the worst of each kind in each chain is shown"
    else:
        shown = "the worst of each kind in the batch that stopped each chain is shown"
    counts = kind_counts(campaign["failure_counts"])
    found = f"found {len(failures)} failing scenarios in {campaign['scenarios']} ({counts})"
    return f"{name} {found}; {shown}."


def _rest(iteration: int, scenarios: int) -> str:
    """The scenarios of a batch after its failure: ``scenario 2``, ``scenarios 5-8``."""
    return f"scenario {scenarios}" if scenarios == iteration + 1 else f"scenarios {iteration + 1}-{scenarios}"


def searched(campaign: Data) -> str:
    """What an ``explore`` search found beside a failing replayed layout."""
    found = [entry for entry in campaign["failures"] if entry["origin"] == "search"]
    scenarios = plural(campaign["scenarios"], "scenario")
    if not found:
        return f"it found no failure in {scenarios}."
    counts = kind_counts(dict(Counter(entry["kind"] for entry in found)))
    return (
        f"{len(found)} of its {scenarios} failed ({counts}); each failing replayed layout and the search's"
        " worst of each kind are shown."
    )


def failure_text(campaign: Data) -> str:
    """Why the campaign failed, from its plain data (its ``rerun`` says how to repeat it; without
    one, how to call :func:`pytest_drt.falsify` again)."""
    failure = campaign["failure"]
    if failure is None:
        return summary_text(campaign)
    settings = campaign["settings"]
    rerun = campaign["rerun"] or rerun_fallback(settings, campaign["seed"])
    parts = [headline(campaign)]
    reported = [reproduction for reproduction in campaign["reproductions"] if not reproduction["waived"]]
    if not reported:  # stopped before the failure was reproduced
        reported = [_unreproduced(failure)]
    for index, reproduction in enumerate(reported):
        if len(reported) > 1:
            parts.append(f"--- {index + 1} of {len(reported)}: {reproduction['kind']} ---")
        parts.append(describe_reproduction(reproduction, campaign, rerun))
    waived = [reproduction for reproduction in campaign["reproductions"] if reproduction["waived"]]
    parts += [waived_line(reproduction, settings["min_fail_rate"]) for reproduction in waived[:WAIVED_LINES]]
    if len(waived) > WAIVED_LINES:
        parts.append(f"waived: ... and {len(waived) - WAIVED_LINES} more layouts (in the report)")
    failures = campaign["failures"]
    if len(failures) > 1:
        listed = [
            f"  {where_brief(entry)}: {entry['kind']}"
            + (f" by {entry['depth']:.3g}" if entry.get("depth") is not None else "")
            + ", "
            + (f"length {entry['length']:.4f}" if entry["length"] is not None else "no length")
            + (
                f" ({ratio_number(entry['ratio'], settings['ratio'])} x optimum)"
                if entry.get("ratio") is not None
                else ""
            )
            + f", {plural(len(entry['obstacles']), 'obstacle')}"
            + (" (waived)" if entry["waived"] else "")
            for entry in failures[:FAILURE_LINES]
        ]
        if len(failures) > FAILURE_LINES:
            listed.append(f"  ... and {len(failures) - FAILURE_LINES} more")
        parts.append("failures:\n" + "\n".join(listed))
    if campaign["accepted_counts"]:
        parts.append(f"accepted (not in fail_on): {kind_counts(campaign['accepted_counts'], 'verdict')}")
    if campaign["stopped"]:
        parts.append(
            f"note: the campaign stopped at max_time={number(settings['max_time'])}s after "
            f"{plural(campaign['scenarios'], 'scenario')} of {settings['iterations']}; this is what it found by then"
        )
    return "\n".join(parts)


def _unreproduced(failure: Data) -> dict[str, Any]:
    """A failure that was neither shrunk nor confirmed, as a reproduction of its own layout."""
    return {
        "kind": failure["kind"],
        "failure": failure,
        "minimal": None,
        "screening": None,
        "confirmation": None,
        "obstacles": failure["obstacles"],
        "seed": failure["seed"],
        "regression": regression_line(failure["obstacles"], failure["seed"]),
        "waived": False,
        "lost_rate": False,
    }


def summary_text(campaign: Data) -> str:
    """One line on a campaign."""
    worst = campaign["worst"]
    name = campaign_name(campaign["strategy"])
    settings = campaign["settings"]
    if worst is None:
        return f"{name} ran no scenario."
    longest = longest_length(campaign)  # the summary table's: replayed layouts count
    worst_text = f"longest path {longest:.4f}" if longest is not None else f"worst verdict {worst['kind']}"
    waived = sum(reproduction["waived"] for reproduction in campaign["reproductions"])
    outcome = "no failure" if campaign["passed"] else f"{len(campaign['failures'])} failing"
    if waived:
        outcome += f", {plural(waived, 'waived layout')}"
    stopped = f" (stopped at max_time={number(settings['max_time'])}s)" if campaign["stopped"] else ""
    stopped += " (interrupted: what it had found by then)" if campaign["interrupted"] else ""
    scenarios = plural(campaign["scenarios"], "scenario")
    if campaign["replays"]:
        scenarios += f" and {plural(len(campaign['replays']), 'replayed layout')}"
    judged = f"{worst_text} (budget {number(settings['budget'])})"
    if settings.get("ratio") is not None and campaign["worst_ratio"] is not None:
        judged += f", worst ratio {campaign['worst_ratio']:.4f} x optimum (ratio {number(settings['ratio'])})"
    return f"{name}: {scenarios}{stopped}, {judged}, {outcome}."


def failure_message(result: Result, rerun: str | None = None) -> str:
    """Why the campaign failed. ``rerun`` says how to repeat it (the caller knows how it was run)."""
    from .outcome import campaign_data

    return failure_text(campaign_data(result, rerun=rerun))


def summary(result: Result) -> str:
    """One line on a campaign."""
    from .outcome import campaign_data

    return summary_text(campaign_data(result))
