import json
import time
import traceback

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from planners import below

from pytest_drt import Example, failure_message, falsify
from pytest_drt.campaign import CampaignInterrupted
from pytest_drt.outcome import campaign_data
from pytest_drt.report.data import document, report_entry
from pytest_drt.report.html import render
from pytest_drt.shrink import ddmin, one_by_one, predicate_of


class Recording:
    """Wraps a rule ``matrix -> fails?`` as a planner and records every call."""

    def __init__(self, fails):
        self.fails = fails
        self.calls = []

    def __call__(self, scenario):
        self.calls.append((frozenset(scenario.cells), scenario.seed))
        return None if self.fails(scenario.matrix) else below(scenario)


def pair(matrix):
    return matrix[4, 4] and matrix[4, 5]


def test_a_two_cell_failure_shrinks_to_exactly_those_two():
    for seed in range(10):
        result = falsify(Recording(pair), budget=1000, iterations=500, seed=seed)
        assert result.minimal.cells == ((4, 4), (4, 5))
        assert result.minimal.one_minimal and result.minimal.record.kind == "no_path"


def test_a_failure_from_any_obstacle_in_row_4_shrinks_to_one_of_them():
    for seed in range(10):
        result = falsify(Recording(lambda m: m[4].any()), budget=1000, seed=seed)
        assert len(result.minimal.cells) == 1 and result.minimal.cells[0][0] == 4


def test_an_always_failing_planner_shrinks_to_no_obstacle():
    result = falsify(below, budget=150)
    assert result.failure.obstacle_count > 0
    assert result.minimal.cells == () and result.minimal.calls == 1
    assert result.minimal.record.kind == "budget" and result.minimal.record.length == 200.0


def test_shrinking_a_two_cell_failure_on_a_crowded_9x9_map_is_cheap():
    spent = []
    for seed in range(30):
        result = falsify(Recording(pair), budget=1000, iterations=500, seed=seed, initial=0.5)
        assert 30 <= result.minimal.original_obstacles <= 55
        spent.append(result.minimal.calls)
    assert max(spent) <= 120


def test_still_failing_means_same_kind_and_same_planner_seed():
    seeds = []

    def planner(scenario):
        seeds.append(scenario.seed)
        if scenario.matrix[4, 4]:
            return None  # no_path
        if scenario.matrix[2, 2]:
            return [scenario.start, (50.0, 200.0), scenario.goal]  # bounds
        return below(scenario)

    result = falsify(planner, budget=1000, iterations=1, initial=1.0, confirm=0)  # every cell holds an obstacle
    failure = result.failure
    assert failure.kind == "no_path" and failure.matrix[2, 2]
    # without (4, 4) the layout still fails, but as "bounds": that does not count
    assert result.minimal.cells == ((4, 4),) and result.minimal.record.kind == "no_path"
    assert set(seeds[1:]) == {failure.seed} and result.minimal.record.seed == failure.seed


def test_verdicts_are_cached_and_counted():
    planner = Recording(pair)
    result = falsify(planner, budget=1000, iterations=500, seed=4, confirm=0)
    shrink_calls = planner.calls[len(result.history) :]
    assert len(shrink_calls) == result.minimal.calls
    assert len({layout for layout, _ in shrink_calls}) == len(shrink_calls)  # no layout planned twice


def test_shrink_calls_bounds_shrinking_and_keeps_the_smallest_so_far():
    result = falsify(Recording(pair), budget=1000, iterations=500, seed=4, shrink_calls=3)
    minimal = result.minimal
    assert minimal.bound == "shrink_calls" and minimal.calls == 3 and not minimal.one_minimal
    assert "machine's speed" not in failure_message(result)  # shrink_calls is the same on every machine
    assert {(4, 4), (4, 5)} <= set(minimal.cells)
    assert minimal.record.obstacle_count <= minimal.original_obstacles
    message = failure_message(result)
    assert "shrinking stopped at shrink_calls=3 after 3 planner calls" in message
    assert "maybe not 1-minimal" in message


def test_shrink_time_bounds_shrinking():
    result = falsify(Recording(pair), budget=1000, iterations=500, seed=4, shrink_time=1e-9)
    assert result.minimal.bound == "shrink_time" and result.minimal.calls == 0
    assert result.minimal.record is result.failure
    message = failure_message(result)
    assert "shrinking stopped at shrink_time=1e-09s after 0 planner calls" in message
    assert "note: this layout depends on the machine's speed (shrink_time is a safety stop): to make it" in message
    assert "raise shrink_time (math.inf for no limit) and bound shrinking by shrink_calls" in message
    from pytest_drt.outcome import campaign_data
    from pytest_drt.wording import shrinking_brief

    data = campaign_data(result, "drt")
    assert data["minimal"]["bound"] == "shrink_time" and "depends on the machine's speed" in data["minimal"]["note"]
    assert "depends on the machine's speed" in "; ".join(shrinking_brief(data["reproductions"][0]))


def test_shrink_off():
    result = falsify(Recording(pair), budget=1000, iterations=500, seed=4, shrink=False)
    assert result.minimal is None
    cells = ", ".join(f"({i}, {j})" for i, j in zip(*np.nonzero(result.failure.matrix)))
    line = f"@pytest.mark.drt_example(obstacles=[{cells}], seed={result.failure.seed})"
    assert f"regression (paste above the test; shrinking is off): {line}" in failure_message(result)


def test_shrinking_past_shrink_time_says_how_long_it_took():
    def slow(scenario):  # every call 0.05 s: the call under way when shrink_time passes runs on
        time.sleep(0.05)
        return None if pair(scenario.matrix) else below(scenario)

    result = falsify(slow, budget=1000, iterations=500, seed=4, shrink_time=0.01, confirm=0)
    minimal = result.minimal
    assert minimal.bound == "shrink_time" and minimal.calls >= 1 and minimal.seconds >= 0.05
    took = f"shrinking stopped at shrink_time=0.01s ({minimal.seconds:.3g}s: a planner call under way when it passed"
    assert took in failure_message(result) and campaign_data(result)["minimal"]["seconds"] == minimal.seconds
    assert "s: a planner call under way" not in failure_message(falsify(Recording(pair), budget=1000, seed=4))


def test_the_message_shows_both_maps_counts_calls_verdict_and_regression_line():
    result = falsify(Recording(pair), budget=1000, iterations=500, seed=4)
    message = failure_message(result)
    minimal = result.minimal
    assert f"minimal: {minimal.original_obstacles} -> 2 obstacles (1-minimal" in message
    assert f"{minimal.calls} planner calls spent shrinking" in message
    best = minimal.record.verdict.optimum
    assert f"minimal verdict: no_path, the planner found no path, but one of length {best:.4f} exists" in message
    assert "note: an obstacle lies in the" not in message  # (4, 4) and (4, 5): neither end's cell
    assert campaign_data(result)["minimal"]["end_cell_note"] is None
    assert f"found: 9 x 9 cells, {minimal.original_obstacles} obstacles" in message
    assert "minimal: 9 x 9 cells, 2 obstacles" in message
    assert "S . . . # # . . G" in message  # the minimal map's row 4
    assert f"@pytest.mark.drt_example(obstacles=[(4, 4), (4, 5)], seed={result.failure.seed})" in message


def test_a_no_path_shrunk_to_an_obstacle_in_the_goals_cell_points_to_the_grid_rule():
    def coarse(scenario):  # gives up whenever the goal's cell holds an obstacle, as a too coarse grid does
        return None if scenario.matrix[4, 8] else below(scenario)

    result = falsify(coarse, budget=1000, iterations=50, seed=1, confirm=0)
    assert result.failure.kind == "no_path" and result.minimal.record.cells == ((4, 8),)
    room = 100 / 9 / 2 - (100 / 9 / 2 - 100 / 9 / 20)  # the goal on the cell's border: b from the circle
    note = f"note: an obstacle lies in the goal's own cell (4, 8), {room:.3g} from the goal: if the planner plans"
    blocked = " on a grid, the fine cell holding the goal is blocked when resolution + inflate >= b = 0.556; on a finer"
    assert note + blocked + " grid it is free and the cause lies elsewhere" in failure_message(result)
    data = campaign_data(result)
    assert data["minimal"]["end_cell_note"].startswith(note.removeprefix("note: "))  # the JSON, without the label
    assert data["reproductions"][0]["minimal"]["end_cell_note"] == data["minimal"]["end_cell_note"]
    page = render(document([report_entry("t.py::t", "failed", 1.0, [data])], 0, False))
    assert "an obstacle lies in the goal&#x27;s own cell (4, 8)" in page  # the report says it too
    best = result.minimal.record.verdict.optimum
    assert f"the planner found no path, but one of length {best:.4f} exists" in page


def test_an_error_shrunk_to_an_obstacle_in_the_starts_cell_gets_the_note_too():
    def strict(scenario):  # a grid library that raises for a blocked start cell, as RTB's planners do
        if scenario.matrix[4, 0]:
            raise ValueError("Point is inside obstacle")
        return below(scenario)

    result = falsify(strict, budget=1000, iterations=50, seed=1)
    assert result.failure.kind == "error" and result.minimal.record.cells == ((4, 0),)
    assert "note: an obstacle lies in the start's own cell (4, 0)" in failure_message(result)
    assert campaign_data(result)["minimal"]["end_cell_note"].startswith("an obstacle lies in the start's own cell")


def test_a_saved_1_minimal_no_path_replayed_keeps_its_end_cell_note():
    saved = Example(((4, 0),), 11, "database", minimal_for=("no_path", 1, 1))
    result = falsify(lambda s: None if s.matrix[4, 0] else below(s), budget=1000, examples=[saved])
    assert result.minimal.inherited and result.failure.origin == "database"
    message = failure_message(result)
    assert "minimal: 1 obstacle (saved 1-minimal and failing the same way again" in message
    assert "note: an obstacle lies in the start's own cell (4, 0)" in message


def test_a_layout_that_passed_on_some_seed_gets_the_gap_note_not_the_grid_note():
    def unlucky(scenario):  # gives up in the goal's cell on some seeds only: not a blocked grid cell
        return None if scenario.matrix[4, 8] and scenario.seed % 3 else below(scenario)

    result = falsify(unlucky, budget=1000, iterations=50, seed=1)
    confirmation = result.reproduction.confirmation
    assert result.minimal.record.cells == ((4, 8),) and 0 < confirmation.failures < confirmation.runs
    message = failure_message(result)
    assert "note: an obstacle lies in the goal's own cell" not in message  # not the grid's blocked cell
    gap = (  # but the gap a sampling planner must find, and how to test past it (user trial 16)
        "note: the goal's own cell (4, 8) holds an obstacle, 0.556 from the goal: a narrow gap, which a sampling "
        "planner may miss on some seeds; to test past it, clearance=0.6 keeps obstacles out of the cells by the "
        "start and the goal (docs: planners.md, Start and goal on the region's edge)"
    )
    assert gap in message and campaign_data(result)["minimal"]["end_cell_note"] == gap.removeprefix("note: ")
    passes = falsify(unlucky, budget=1000, iterations=50, seed=1, clearance=0.6)
    assert passes.passed and not any(record.matrix[4, 8] for record in passes.history)  # the cell stays free
    every = falsify(lambda s: None if s.matrix[4, 8] else below(s), budget=1000, iterations=50, seed=1)
    assert every.reproduction.confirmation.failures == every.reproduction.confirmation.runs
    assert "note: an obstacle lies in the goal's own cell" in failure_message(every)  # on every seed: the note


def test_the_minimal_layout_s_own_collision_is_named():
    def through_the_middle(scenario):  # across row 4, a little higher the more obstacles
        return [scenario.start, (50.0, 50.0 + 0.01 * len(scenario.cells)), scenario.goal]

    result = falsify(through_the_middle, budget=1000, seed=0)
    found, minimal = result.failure.verdict, result.minimal.record.verdict
    assert found.kind == minimal.kind == "collision" and found.detail != minimal.detail
    message = failure_message(result)
    assert f"why: {found.detail}" in message and f"minimal why: {minimal.detail}" in message
    plain = falsify(lambda scenario: [scenario.start, scenario.goal], budget=1000, seed=0)
    assert plain.failure.verdict.detail == plain.minimal.record.verdict.detail  # the same words: said once
    assert "minimal why: the same as above\n" in failure_message(plain)  # not left out unsaid
    lost = falsify(Recording(pair), budget=1000, iterations=500, seed=4)  # no_path: only the optimum differs
    assert lost.failure.verdict.detail != lost.minimal.record.verdict.detail
    assert "minimal why:" not in failure_message(lost)


def test_explore_shrinks_the_worst_failure():
    def planner(scenario):
        if scenario.matrix[4, 4]:
            return None
        return below(scenario)

    result = falsify(planner, budget=150, iterations=20, explore=True)
    assert result.failure.kind == "no_path"  # quality 0 is worse than any budget failure
    assert result.minimal.cells == ((4, 4),)


def test_ctrl_c_while_shrinking_keeps_the_smallest_failure_so_far():
    calls = []

    def planner(scenario):
        calls.append(1)
        if len(calls) == 8:
            raise KeyboardInterrupt
        return None if pair(scenario.matrix) else below(scenario)

    with pytest.raises(CampaignInterrupted) as caught:
        falsify(planner, budget=1000, iterations=500, seed=4)
    partial = caught.value.result
    assert partial.minimal is not None and partial.minimal.bound == "interrupted"
    assert {(4, 4), (4, 5)} <= set(partial.minimal.cells)


def test_minimal_is_plain_data():
    data = json.loads(json.dumps(falsify(Recording(pair), budget=1000, iterations=500, seed=4).to_dict()))
    assert data["minimal"]["obstacles"] == [[4, 4], [4, 5]] and data["minimal"]["one_minimal"]
    assert data["minimal"]["origin"] == "shrink"


CELL = st.tuples(st.integers(0, 8), st.integers(0, 8))
CULPRITS = st.lists(st.frozensets(CELL, min_size=1, max_size=3), min_size=1, max_size=4)


@st.composite
def failing_layouts(draw, culprits):
    """A layout that holds at least one culprit set, plus other cells, in a shuffled order."""
    held = draw(st.sampled_from(culprits))
    extra = draw(st.lists(CELL, max_size=40, unique=True))
    return tuple(draw(st.permutations(sorted(held | set(extra)))))


@given(data=st.data(), culprits=CULPRITS)
def test_ddmin_then_one_by_one_is_1_minimal_for_monotone_failures(data, culprits):
    def fails(cells):
        return any(culprit <= set(cells) for culprit in culprits)

    layout = data.draw(failing_layouts(culprits))
    first_failing = predicate_of(fails)
    minimal = one_by_one(ddmin(layout, first_failing), first_failing)
    assert set(minimal) <= set(layout) and fails(minimal)
    assert all(not fails(tuple(c for c in minimal if c != cell)) for cell in minimal)
    assert any(culprit == set(minimal) for culprit in culprits)  # monotone: 1-minimal is a whole culprit


@given(layout=st.lists(CELL, min_size=1, max_size=40, unique=True), modulus=st.integers(2, 5))
def test_one_by_one_is_1_minimal_even_for_odd_failures(layout, modulus):
    layout = tuple(layout)

    def fails(cells):  # not monotone: fails when the count hits a multiple of ``modulus``, or holds the first cell
        return len(cells) % modulus == 0 or layout[0] in cells

    first_failing = predicate_of(fails)
    minimal = one_by_one(ddmin(layout, first_failing), first_failing)
    assert fails(minimal)
    assert all(not fails(tuple(c for c in minimal if c != cell)) for cell in minimal)


def test_ddmin_on_a_20x20_grid():
    rng = np.random.default_rng(0)
    layout = tuple((int(i), int(j)) for i, j in zip(*np.nonzero(rng.random((20, 20)) < 0.5)))
    target = {layout[3], layout[150]}
    tried = []

    def fails(cells):
        tried.append(cells)
        return target <= set(cells)

    first_failing = predicate_of(fails)
    assert set(one_by_one(ddmin(layout, first_failing), first_failing)) == target
    assert len(tried) < 150


def test_a_failure_on_the_empty_map_says_so_without_a_1_minimality_claim():
    result = falsify(below, budget=150)
    message = failure_message(result)
    assert "it fails on the empty map: no obstacle is needed" in message
    assert "1-minimal: removing any one obstacle" not in message
    assert "minimal: 9 x 9 cells, 0 obstacles" in message  # the empty map, drawn once


def test_a_replayed_layout_is_drawn_once():
    from pytest_drt import Example

    layout = Example(((4, 4), (4, 5)), 5, "drt_example")
    message = failure_message(falsify(Recording(pair), budget=1000, examples=[layout]))
    assert message.count("cells, 2 obstacles") == 1 and "minimal: the layout as found (its map is above)" in message


def test_worst_means_lowest_quality_in_the_result_the_message_and_the_report():
    from pytest_drt.outcome import campaign_data

    def sometimes(scenario):  # long paths, and no path with (4, 4)
        if scenario.matrix[4, 4]:
            return None
        (x0, y0), (x1, y1) = scenario.start, scenario.goal
        return [(x0, y0), (x0, 0.0), (x1, 0.0), (x1, 100.0), (x1, y1)]

    result = falsify(sometimes, budget=1000, iterations=30, explore=True, seed=2)
    data = campaign_data(result)
    assert result.worst.kind == "no_path" and data["worst"]["iteration"] == result.worst.iteration
    assert data["longest"]["length"] == max(r.length for r in result.history if r.length is not None)
    assert f"the worst no_path failure (iteration {result.failure.iteration}) is shown" in failure_message(result)
    assert result.failure is result.worst  # the earliest of the lowest quality


def test_an_error_shrinks_to_a_layout_that_raises_it_from_the_same_place():
    def planner(scenario):
        if scenario.matrix[4, 8]:
            raise ValueError("goal location inside obstacle")
        if scenario.matrix[4, 0]:
            raise ValueError("point is inside obstacle")  # another line: another failure
        return below(scenario)

    found = Example(((4, 0), (4, 8), (0, 0), (8, 8)), 7, "drt_example")
    result = falsify(planner, budget=1000, iterations=5, confirm=0, examples=[found])
    failure, minimal = result.failure.verdict, result.minimal.record.verdict
    assert failure.kind == minimal.kind == "error" and "goal location" in failure.detail
    assert result.minimal.record.cells == ((4, 8),) and minimal.origin == failure.origin
    assert minimal.origin.startswith("ValueError at ") and minimal.origin.endswith(f":{LINE_OF_GOAL_ERROR}")
    other = falsify(
        planner, budget=1000, iterations=5, confirm=0, examples=[Example(((4, 0), (0, 0)), 7, "drt_example")]
    )
    assert other.minimal.record.cells == ((4, 0),) and other.minimal.record.verdict.origin != failure.origin


LINE_OF_GOAL_ERROR = test_an_error_shrinks_to_a_layout_that_raises_it_from_the_same_place.__code__.co_firstlineno + 3


def test_error_origin_reads_the_innermost_frame_and_the_last_exception():
    from pytest_drt.oracle import error_origin

    def inner():
        raise KeyError("goal")

    try:
        try:
            inner()
        except KeyError as error:
            raise RuntimeError("planning failed\nover two lines") from error
    except RuntimeError as error:
        text = "".join(traceback.format_exception(type(error), error, error.__traceback__))
        line = error.__traceback__.tb_lineno  # the raise of RuntimeError, not inner()'s KeyError
    assert error_origin(text) == f"RuntimeError at {__file__}:{line}"
    assert error_origin("the planner printed this") is None
