"""strategy="guided": the path-guided local search."""

import math

import numpy as np
import pytest

from pytest_drt import Workspace, falsify, make_settings
from pytest_drt.oracle import judge
from pytest_drt.strategies import GuidedSearch, cells_on_path, near
from pytest_drt.strategy_registry import strategy

SPACE = Workspace.from_settings(make_settings(budget=1))
ROW = 4
"""The start's and the goal's row on the default 9 x 9 grid (y = 50)."""


def along_the_middle_row(scenario):
    """Straight along y = 50 (row 4), stepping down to the free border line under the row around
    every obstacle of that row: one cell side longer per obstacle on its own path, blind to every
    other cell."""
    (x0, y), (x1, _) = scenario.start, scenario.goal
    side = scenario.workspace.cell_size[0]
    border = scenario.workspace.bounds[1] + ROW * scenario.workspace.cell_size[1]
    path = [(x0, y)]
    for col in range(scenario.grid[1]):
        if scenario.matrix[ROW, col]:
            left, right = x0 + col * side, x0 + (col + 1) * side
            path += [(left, y), (left, border), (right, border), (right, y)]
    return path + [(x1, y)]


def seed_dependent(scenario):
    """along_the_middle_row with a back-and-forth before the goal as long as the seed's last digit."""
    path = along_the_middle_row(scenario)
    (x1, y) = path[-1]
    return [*path[:-1], (x1 - scenario.seed % 10, y), (x1, y)]


def blocked_at(result):
    """The 1-based call at which the whole middle row first holds obstacles (None: never)."""
    holdable = SPACE.can_hold[ROW]
    for record in result.history:
        if record.matrix[ROW][holdable].all():
            return record.iteration
    return None


def test_the_test_planner_is_longer_only_for_obstacles_on_its_path():
    empty, blocked = np.zeros((9, 9), dtype=bool), np.zeros((9, 9), dtype=bool)
    blocked[ROW, 3] = True
    elsewhere = empty.copy()
    elsewhere[2, 2] = True
    verdicts = [
        judge(along_the_middle_row(SPACE.scenario(m, 1)), SPACE.scenario(m, 1), math.inf)
        for m in (empty, blocked, elsewhere)
    ]
    assert [verdict.kind for verdict in verdicts] == ["ok"] * 3
    side = SPACE.cell_size[0]
    assert [verdict.length for verdict in verdicts] == pytest.approx([100, 100 + side, 100])


def test_guided_blocks_the_path_far_sooner_than_random_testing():
    """The whole middle row (its 9 cells can all hold an obstacle) blocked: random testing at 0.5
    draws that once in 512 layouts; guided, which reads the path, gets there within a few dozen calls."""
    calls = []
    for seed in range(5):
        result = falsify(
            along_the_middle_row, budget=math.inf, iterations=120, strategy="guided", explore=True, seed=seed
        )
        calls.append(blocked_at(result))
    assert all(call is not None for call in calls), calls
    assert np.median(calls) <= 15, calls
    random = [
        blocked_at(
            falsify(along_the_middle_row, budget=math.inf, iterations=120, strategy="random", explore=True, seed=s)
        )
        for s in range(5)
    ]
    assert sum(call is not None for call in random) <= 3, random


def test_guided_with_cells_at_random_is_what_the_path_beats():
    """The same search blind to the path (its mutations pick free cells anywhere) is slower: the
    path is what helps."""

    class Blind(GuidedSearch):
        def mutate(self, entry):
            blind = type(entry)(entry.matrix)
            return super().mutate(blind)  # no path: free cells anywhere

    from pytest_drt import register_strategy
    from pytest_drt.strategy_registry import unregister_strategy

    register_strategy("blind", lambda settings, rng: Blind(SPACE, 0.5, rng, 0.2), parameters=())
    try:
        guided, blind = [], []
        for seed in range(5):
            for name, found in (("guided", guided), ("blind", blind)):
                result = falsify(
                    along_the_middle_row, budget=math.inf, iterations=120, strategy=name, explore=True, seed=seed
                )
                found.append(blocked_at(result) or 121)
    finally:
        unregister_strategy("blind")
    assert 4 * np.median(guided) < np.median(blind), (guided, blind)


def cell_mask(*cells):
    mask = np.zeros((9, 9), dtype=bool)
    for cell in cells:
        mask[cell] = True
    return mask


def test_cells_on_path_are_those_a_path_passes_through():
    side = SPACE.cell_size[0]
    path = np.array([[0.0, 50.0], [100.0, 50.0]])
    assert (cells_on_path(SPACE, path) == cell_mask(*[(ROW, col) for col in range(9)])).all()
    # a diagonal through the corner region of two cells visits them, sampled finer than a cell
    diagonal = np.array([[0.5 * side, 0.5 * side], [1.5 * side, 1.5 * side]])
    assert cells_on_path(SPACE, diagonal)[:2, :2].sum() >= 2
    assert cells_on_path(SPACE, diagonal)[0, 0] and cells_on_path(SPACE, diagonal)[1, 1]


def test_cells_on_path_read_a_path_far_outside_or_very_long_clipped_and_in_bounded_memory():
    import tracemalloc

    far = np.array([[0.0, 50.0], [0.0, 1e308], [100.0, -1e308], [100.0, 50.0]])
    cells = cells_on_path(SPACE, far)  # as (0, 50) -> (0, 100) -> (100, 0) -> (100, 50), no overflow warning
    assert cells[4:, 0].all() and cells[:5, 8].all() and cells[4, 4] and cells[8, 0] and cells[0, 8]
    assert not cells[0, 0] and not cells[8, 8]
    laps = np.vstack([[(0.0, 50.0)], np.tile([(1.0, 1.0), (99.0, 1.0)], (50_000, 1)), [(100.0, 50.0)]])
    tracemalloc.start()
    try:
        cells = cells_on_path(SPACE, laps)  # 9.8 million units long: 20 million points at half a unit
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50 * 2**20
    assert cells[0].all() and cells[4, 0] and cells[4, 8] and not cells[5:].any()  # sampled further apart


def test_a_guided_campaign_on_paths_far_outside_gives_bounds_verdicts():
    def far(scenario):
        (x0, y0), (x1, y1) = scenario.start, scenario.goal
        return [(x0, y0), (x0, 1e308), (x1, -1e308), (x1, y1)]

    import json

    from pytest_drt.outcome import campaign_data

    result = falsify(far, budget=250, iterations=12, strategy="guided", explore=True)
    assert {record.kind for record in result.history} == {"bounds"}
    json.dumps(campaign_data(result), allow_nan=False)  # the report's JSON: no infinite length


def test_near_is_chebyshev_distance_one():
    assert (near(cell_mask((4, 4))) == cell_mask(*[(i, j) for i in (3, 4, 5) for j in (3, 4, 5)])).all()
    assert (near(cell_mask((0, 0))) == cell_mask((0, 0), (0, 1), (1, 0), (1, 1))).all()


class Outcome:
    def __init__(self, matrix, quality, path=None, accepted=False):
        self.matrix, self.quality, self.path, self.accepted = matrix, quality, path, accepted


def test_the_elite_is_the_best_shrunk_score():
    """(sum of -Q + m) / (runs + 1): a layout seen once with a long path does not beat one
    confirmed long many times."""
    search = GuidedSearch(SPACE, 0.5, np.random.default_rng(0), 0.45)
    confirmed, lucky = cell_mask((2, 2)), cell_mask((3, 3))
    search.observe([Outcome(confirmed, 1 / 150) for _ in range(6)] + [Outcome(lucky, 1 / 160)])
    search.observe([Outcome(cell_mask((5, 5)), 1 / 100) for _ in range(3)])
    mean = -(6 / 150 + 1 / 160 + 3 / 100) / 10
    assert search.elite().matrix[2, 2]
    assert search.elite().runs == 6
    assert (search.elite().total + mean) / 7 > (-1 / 160 + mean) / 2
    search.observe([Outcome(lucky, 0.0)])  # a failure: Q = 0 is the worst a planner does
    assert search.elite().matrix[3, 3]
    search.observe([Outcome(cell_mask((6, 6)), None)])  # no signal: not in the archive
    assert len(search.archive) == 3


def test_a_mutation_blocks_the_best_run_s_path_and_clears_only_far_obstacles():
    path = np.array([[0.0, 50.0], [100.0, 50.0]])
    on_row = [(ROW, col) for col in range(9)]
    close = [(ROW - 1, 2), (ROW + 1, 5)]  # one cell from the path: never cleared
    far = [(0, 0 + 3), (8, 7)]  # at least 2 cells away: may be cleared
    matrix = cell_mask(*on_row[:3], *close, *far)
    search = GuidedSearch(SPACE, 0.5, np.random.default_rng(3), 0.45)
    search.observe([Outcome(matrix, 1 / 130, path)])
    entry = search.elite()
    added_counts, cleared_counts = set(), set()
    for _ in range(200):
        child = search.mutate(entry)
        added, cleared = child & ~matrix, matrix & ~child
        assert set(zip(*np.nonzero(added))) <= set(on_row[3:])
        assert set(zip(*np.nonzero(cleared))) <= set(far)
        added_counts.add(int(added.sum()))
        cleared_counts.add(int(cleared.sum()))
    assert added_counts == set(range(1, GuidedSearch.OCCUPY + 1)) and cleared_counts == set(
        range(GuidedSearch.CLEAR + 1)
    )
    assert GuidedSearch.OCCUPY < 6 and GuidedSearch.CLEAR <= 2  # the test's path has 6 free cells, 2 far obstacles


def test_the_path_blocked_is_the_best_run_s():
    """A layout planned twice, short along the middle row and long along row 1: its mutations
    occupy cells of the short route (the one the planner falls back on), never of the detour."""
    short = np.array([[0.0, 50.0], [100.0, 50.0]])
    detour = np.array([[0.0, 50.0], [0.0, 16.0], [100.0, 16.0], [100.0, 50.0]])
    for runs in ([(1 / 130, short), (1 / 200, detour)], [(1 / 200, detour), (1 / 130, short)]):
        search = GuidedSearch(SPACE, 0.5, np.random.default_rng(4), 0.45)
        search.observe([Outcome(cell_mask((0, 8)), quality, path) for quality, path in runs])
        entry = search.elite()
        assert entry.runs == 2 and entry.path is short
        for _ in range(50):
            added = search.mutate(entry) & ~entry.matrix
            assert added.any() and added[ROW].sum() == added.sum()


def test_guided_reruns_its_elite_with_fresh_seeds():
    """A re-run is a scenario of its own: the same layout planned again with another seed. With
    rerun=1 every call after the 2 starting layouts plans the best of those 2 again."""
    always = falsify(seed_dependent, budget=math.inf, iterations=30, strategy="guided", explore=True, rerun=1)
    layouts = [record.matrix.tobytes() for record in always.history]
    best = max(always.history[:2], key=lambda record: record.length)
    assert set(layouts[2:]) == {best.matrix.tobytes()}
    assert len({record.seed for record in always.history}) == 30
    default = falsify(seed_dependent, budget=math.inf, iterations=60, strategy="guided", explore=True, seed=2)
    again = 1 - len({record.matrix.tobytes() for record in default.history}) / 60
    assert 0.1 < again < 0.85  # rerun = 0.2, and mutations that change nothing once the row is blocked


def test_guided_is_deterministic_and_reads_its_settings():
    first = falsify(seed_dependent, budget=math.inf, iterations=40, strategy="guided", explore=True, seed=9)
    again = falsify(seed_dependent, budget=math.inf, iterations=40, strategy="guided", explore=True, seed=9)
    assert [r.matrix.tobytes() for r in first.history] == [r.matrix.tobytes() for r in again.history]
    never = falsify(seed_dependent, budget=math.inf, iterations=40, strategy="guided", explore=True, seed=9, rerun=0)
    assert len({r.matrix.tobytes() for r in never.history}) > len({r.matrix.tobytes() for r in first.history})
    batched = falsify(seed_dependent, budget=math.inf, iterations=40, strategy="guided", explore=True, batch=4)
    assert len(batched.history) == 40


def test_guided_finds_a_failure_and_works_with_repeats_and_ratio():
    result = falsify(along_the_middle_row, budget=150, iterations=200, strategy="guided", seed=1, repeats=2)
    assert not result.passed and result.minimal is not None
    assert result.failure.kind == "budget" and len(result.failure.trials) == 2
    ratio = falsify(
        along_the_middle_row, budget=math.inf, ratio=1.5, quality="ratio", iterations=100, strategy="guided", seed=1
    )
    assert ratio.history


def test_rerun_is_a_guided_parameter_only():
    from pytest_drt import SettingsError

    with pytest.raises(SettingsError, match="rerun"):
        make_settings(budget=1, strategy="drt", rerun=0.5)
    with pytest.raises(SettingsError, match="rerun"):
        make_settings(budget=1, strategy="guided", rerun=1.5)


def test_guided_does_not_rerun_a_layout_a_seed_does_not_change():
    """along_the_middle_row ignores its seed: once a layout's second run repeats its first, guided
    stops planning it again, so rerun=1 still moves on."""
    result = falsify(along_the_middle_row, budget=math.inf, iterations=30, strategy="guided", explore=True, rerun=1)
    layouts = [record.matrix.tobytes() for record in result.history]
    assert len(set(layouts)) > 10
    assert max(layouts.count(layout) for layout in set(layouts)) <= 3  # a mutation may come back to one
    assert not any(a == b == c for a, b, c in zip(layouts, layouts[1:], layouts[2:]))  # never 3 in a row


def test_the_registry_text_gives_the_mutation_s_counts():
    """The strategy's one description (docs and --drt-help are built from it) says what mutate does."""
    text = strategy("guided").summary
    assert f"1-{GuidedSearch.OCCUPY} free cells" in text and f"clears 0-{GuidedSearch.CLEAR} obstacles" in text
    assert f"after {GuidedSearch.STALL} mutations in a row" in text


def steps_until_a_fresh_layout(score_of, path_of, steps=60):
    """Drive a search whose every layout scores ``score_of(matrix)`` with ``path_of(matrix)``;
    the number of proposals until one is not a rerun or a mutation of the elite (more cells
    changed than a mutation changes), or None."""
    search = GuidedSearch(SPACE, 0.5, np.random.default_rng(5), 0.2)
    search.observe([Outcome(m, score_of(m), path_of(m)) for m in search.propose()])
    for step in range(1, steps + 1):
        elite = search.elite().matrix
        (matrix,) = search.propose()
        if (matrix != elite).sum() > GuidedSearch.OCCUPY + GuidedSearch.CLEAR:
            return step
        search.observe([Outcome(matrix, score_of(matrix), path_of(matrix))])
    return None


STRAIGHT = np.array([[0.0, 50.0], [100.0, 50.0]])


def test_a_deterministic_planner_stuck_on_a_layout_gets_fresh_layouts():
    """The same path and Q whatever the layout (a deterministic planner no mutation moves): after
    STALL mutations that changed nothing, the search draws afresh instead of mutating again."""
    step = steps_until_a_fresh_layout(lambda m: 0.01, lambda m: STRAIGHT)
    assert step is not None and step <= 2 * GuidedSearch.STALL + 2  # reruns settle the elite on the way


def test_a_deterministic_local_optimum_gets_fresh_layouts():
    """A settled elite whose mutations all plan worse (a higher Q) is a local optimum: fresh layouts follow."""
    step = steps_until_a_fresh_layout(lambda m: 0.01 + 1e-4 * abs(int(m.sum()) - 40), lambda m: STRAIGHT + m.sum())
    assert step is not None


def test_mutations_that_meet_only_accepted_verdicts_get_fresh_layouts():
    """A planner that crashes on every mutant, the crash left out of fail_on (no length to learn
    from): the search does not mutate the same elite forever."""
    search = GuidedSearch(SPACE, 0.5, np.random.default_rng(5), 0.2)
    first = search.propose()
    search.observe([Outcome(m, 0.01, STRAIGHT) for m in first])
    fresh = None
    for step in range(1, 40):
        elite = search.elite().matrix
        (matrix,) = search.propose()
        if (matrix != elite).sum() > GuidedSearch.OCCUPY + GuidedSearch.CLEAR:
            fresh = step
            break
        seen = any((matrix == m).all() for m in first)
        search.observe([Outcome(matrix, 0.01 if seen else None, STRAIGHT if seen else None, accepted=not seen)])
    assert fresh is not None and fresh <= 2 * GuidedSearch.STALL + 2  # reruns of the elite on the way do not count


def test_a_planner_that_depends_on_its_seed_is_never_restarted():
    """Every run a different path (a sampling planner): mutations never count as stuck."""
    rng = np.random.default_rng(0)
    step = steps_until_a_fresh_layout(lambda m: float(rng.uniform(0.005, 0.01)), lambda m: STRAIGHT + rng.random())
    assert step is None


def test_a_failure_in_the_first_batch_says_which_scenario_it_was():
    from pytest_drt import failure_message

    calls = []

    def first_only(scenario):  # the first layout's straight line collides; every later one goes round
        calls.append(1)
        return [scenario.start, scenario.goal] if len(calls) == 1 else [(0, 50), (0, 0), (100, 0), (100, 50)]

    result = falsify(first_only, budget=1000, seed=0, strategy="guided", confirm=0, shrink=False)
    assert result.failure.iteration == 1 and len(result.history) == 2  # guided starts with 2 layouts
    headline = failure_message(result).splitlines()[0]
    assert (
        headline
        == "Guided campaign falsified the planner after 2 scenarios (the failure is scenario 1; scenario 2, of the same"
        " batch, ran as well)."
    )
