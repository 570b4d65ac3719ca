import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from planners import below, counted_detour, straight

from pytest_drt import SettingsError, Workspace, falsify, make_settings
from pytest_drt.strategies import DynamicRandomTesting, RandomTesting, drt_update, make_strategy, sign


def outcomes(matrices, qualities):
    """What observe() reads of a batch's scenario records: each layout and its quality."""
    return [SimpleNamespace(matrix=matrix, quality=quality) for matrix, quality in zip(matrices, qualities)]


def workspace(shape):
    return Workspace.from_settings(make_settings(budget=1, grid=shape))


def drt(shape, initial, delta, delta_prime):
    return DynamicRandomTesting(workspace(shape), initial, delta, delta_prime, np.random.default_rng(0))


def test_update_by_hand_when_the_path_got_worse():
    # Q fell from 1/100 to 1/150: s = sgn(Q_prev - Q) = +1
    strategy = drt((2, 2), 0.5, 0.1, 0.05)
    strategy.observe(outcomes([np.array([[1, 0], [0, 0]], dtype=bool)], [1 / 100]))
    assert strategy.profile.tolist() == [[0.5, 0.5], [0.5, 0.5]]  # first scenario: nothing to compare
    strategy.observe(outcomes([np.array([[1, 1], [0, 0]], dtype=bool)], [1 / 150]))
    assert strategy.profile == pytest.approx(np.array([[0.6, 0.6], [0.45, 0.45]]))


def test_update_by_hand_when_the_path_got_better():
    strategy = drt((1, 3), 0.5, 0.1, 0.05)
    strategy.update(np.array([[0, 0, 0]], dtype=bool), 1 / 150)
    strategy.update(np.array([[1, 0, 1]], dtype=bool), 1 / 100)  # better: s = -1
    assert strategy.profile == pytest.approx(np.array([[0.4, 0.55, 0.4]]))
    strategy.update(np.array([[0, 1, 0]], dtype=bool), 1 / 100)  # equal: s = 0
    assert strategy.profile == pytest.approx(np.array([[0.4, 0.55, 0.4]]))


def test_a_failure_has_quality_zero_and_pulls_towards_its_obstacles():
    strategy = drt((1, 2), 0.5, 0.1, 0.05)
    strategy.update(np.array([[0, 0]], dtype=bool), 1 / 100)
    strategy.update(np.array([[1, 0]], dtype=bool), 0.0)
    assert strategy.profile == pytest.approx(np.array([[0.6, 0.45]]))


def test_update_clips_to_the_unit_interval():
    profile = np.array([[0.95, 0.02]])
    matrix = np.array([[True, False]])
    assert drt_update(profile, matrix, +1, 0.1, 0.05).tolist() == [[1.0, 0.0]]
    assert drt_update(profile, matrix, -1, 0.1, 0.05) == pytest.approx(np.array([[0.85, 0.07]]))


def test_sign_handles_infinite_qualities():
    assert sign(math.inf - math.inf) == 0
    assert sign(0.0 - math.inf) == -1
    assert (sign(2.0), sign(-0.5), sign(0.0)) == (1, -1, 0)


@given(
    profile=arrays(float, (3, 4), elements=st.floats(0, 1)),
    matrix=arrays(bool, (3, 4)),
    sign_=st.sampled_from([-1, 0, 1]),
    delta=st.floats(0, 1),
    delta_prime=st.floats(0, 1),
)
def test_update_stays_a_probability(profile, matrix, sign_, delta, delta_prime):
    updated = drt_update(profile, matrix, sign_, delta, delta_prime)
    assert ((updated >= 0) & (updated <= 1)).all()
    step = np.where(matrix, sign_ * delta, -sign_ * delta_prime)
    assert np.array_equal(updated, np.clip(profile + step, 0.0, 1.0))  # eq. (1), clipped, to the bit
    if sign_ == 0:
        assert (updated == profile).all()


def test_random_testing_keeps_the_profile():
    strategy = RandomTesting(workspace((2, 2)), 0.3, np.random.default_rng(0))
    for quality in (0.01, 0.0, 0.02):
        strategy.observe(outcomes([np.ones((2, 2), dtype=bool)], [quality]))
    assert strategy.profile.tolist() == [[0.3, 0.3], [0.3, 0.3]]


def test_make_strategy_reads_the_settings():
    drt = make_strategy(make_settings(budget=1, grid=(2, 5), initial=0.25, delta=0.2, delta_prime=0.1))
    assert isinstance(drt, DynamicRandomTesting)
    assert drt.profile.shape == (2, 5) and (drt.profile == 0.25).all()
    assert (drt.delta, drt.delta_prime) == (0.2, 0.1)
    assert isinstance(make_strategy(make_settings(budget=1, strategy="random")), RandomTesting)


def test_cem_learns_to_draw_longer_paths():
    from pytest_drt import falsify

    result = falsify(counted_detour, budget=math.inf, iterations=200, strategy="cem", explore=True, seed=1)
    lengths = [record.length for record in result.history]
    first, last = np.mean(lengths[:40]), np.mean(lengths[-40:])
    assert last > first + 30  # 15 more obstacles, on a grid of 9 x 9 (79 cells can hold one)
    random = falsify(counted_detour, budget=math.inf, iterations=200, strategy="random", explore=True, seed=1)
    assert np.mean([r.length for r in random.history][-40:]) < last - 20


def test_cem_update_by_hand():
    from pytest_drt.strategies import CrossEntropy

    strategy = CrossEntropy(workspace((1, 3)), 0.5, np.random.default_rng(0), 4, 0.5, 0.5, 0.1)
    layouts = [np.array([[1, 0, 0]], dtype=bool), np.array([[1, 1, 0]], dtype=bool)]
    layouts += [np.array([[0, 0, 0]], dtype=bool), np.array([[0, 0, 1]], dtype=bool)]
    strategy.observe(outcomes(layouts, [1 / 150, 0.0, 1 / 100, None]))  # elite: the failure (0) and 1/150
    # elite mean [1, 0.5, 0]; X = 0.5 * mean + 0.5 * 0.5, kept in [0.1, 0.9]
    assert strategy.profile == pytest.approx(np.array([[0.75, 0.5, 0.25]]))
    strategy.observe(outcomes(layouts[3:], [None]))  # no signal: X stays
    assert strategy.profile == pytest.approx(np.array([[0.75, 0.5, 0.25]]))
    assert len(strategy.propose()) == 4


def test_drt_with_batch_1_is_the_papers_loop_bit_for_bit():
    """The matrices of a DRT campaign are the draws of default_rng(campaign seed), one rng.random
    per scenario, from the profile eq. (1) gives after the previous scenario."""
    from pytest_drt import falsify

    result = falsify(counted_detour, budget=math.inf, iterations=30, explore=True, seed=7)
    space = workspace((9, 9))
    rng = np.random.default_rng(7)
    profile = np.full((9, 9), 0.5)
    previous = None
    for record in result.history:
        assert (record.matrix == ((rng.random((9, 9)) < profile) & space.can_hold)).all()
        if previous is not None:
            profile = drt_update(profile, record.matrix, sign(previous - record.quality), 0.1, 0.05)
        previous = record.quality
    assert (profile == result.profile).all()


def test_one_registry_of_strategies():
    import json
    from pathlib import Path

    from pytest_drt.settings import SETTINGS, STRATEGY_SETTINGS
    from pytest_drt.strategy_registry import BUILT_IN, strategies

    root = Path(__file__).resolve().parent.parent
    schema = json.loads((root / "pytest_drt" / "report" / "schema.json").read_text())
    names = [entry.name for entry in BUILT_IN]
    assert names == ["drt", "random", "cem", "guided", "hypothesis"] == list(strategies())[:5]
    assert schema["$defs"]["campaign"]["properties"]["label"]["examples"] == names
    assert all(set(entry.parameters) <= STRATEGY_SETTINGS for entry in strategies().values())
    assert STRATEGY_SETTINGS == {name for entry in strategies().values() for name in entry.parameters}
    assert all(SETTINGS[name].strategy_parameter for name in STRATEGY_SETTINGS)
    docs = (root / "docs" / "strategies.md").read_text()
    assert all(f'`strategy="{name}"`' in docs for name in names)


class Greedy:
    """A registered strategy of the simplest kind: fill the free cells one by one, row-major."""

    def __init__(self, settings, rng):
        self.can_hold = Workspace.from_settings(settings).can_hold
        self.matrix = np.zeros(settings.grid, dtype=bool)
        self.seen = []

    def propose(self):
        free = np.argwhere(self.can_hold & ~self.matrix)
        if len(free) == 0:
            return []
        self.matrix = self.matrix.copy()
        self.matrix[tuple(free[0])] = True
        return [self.matrix]

    def observe(self, outcomes):
        self.seen += [(int(outcome.matrix.sum()), outcome.kind, outcome.length) for outcome in outcomes]


@pytest.fixture
def greedy():
    from pytest_drt import register_strategy
    from pytest_drt.strategy_registry import unregister_strategy

    made = []

    def factory(settings, rng):
        made.append(Greedy(settings, rng))
        return made[-1]

    register_strategy("greedy", factory, parameters=("initial",), title="Greedy")
    yield made
    unregister_strategy("greedy")


def test_a_registered_strategy_runs_a_campaign_and_sees_outcomes(greedy):
    from pytest_drt import failure_message, falsify

    result = falsify(counted_detour, budget=205, grid=(3, 3), strategy="greedy", iterations=20)
    assert [record.obstacle_count for record in result.history] == list(range(1, len(result.history) + 1))
    (strategy,) = greedy
    assert strategy.seen == [(r.obstacle_count, r.kind, r.length) for r in result.history]
    assert result.failure is not None and result.failure.kind == "budget"  # 200 + 2 per obstacle: > 205 from 3 on
    assert failure_message(result).startswith("Greedy campaign falsified the planner after")
    assert result.profile is None
    with pytest.raises(SettingsError, match="delta must be given only with strategy='drt'"):
        make_settings(budget=1, strategy="greedy", delta=0.2)
    assert make_settings(budget=1, strategy="greedy", initial=0.2).initial == 0.2


def test_an_unknown_strategy_lists_the_registered_ones(greedy):
    with pytest.raises(
        SettingsError, match="strategy must be one of 'drt', 'random', 'cem', 'guided', 'hypothesis', 'greedy'"
    ):
        make_settings(budget=1, strategy="hill")


@pytest.mark.parametrize(
    "answer, error, message",
    [
        (lambda grid: [np.zeros((8, 8), dtype=bool)], ValueError, r"of 9 x 9 cells, got one of shape \(8, 8\)"),
        (lambda grid: [np.full(grid, 0.7)], ValueError, r"of True/False \(or 0/1\) values, got an array of shape"),
        (lambda grid: np.zeros(grid, dtype=bool), TypeError, r"got an array of shape \(9, 9\) and dtype bool"),
        (lambda grid: "matrix", TypeError, "got str"),
    ],
    ids=["shape", "probabilities", "one matrix, not a list", "a string"],
)
def test_a_registered_strategy_s_bad_proposals_are_errors_naming_it(answer, error, message):
    from pytest_drt import falsify, register_strategy
    from pytest_drt.strategy_registry import unregister_strategy

    class Proposes:
        def __init__(self, settings, rng):
            self.grid = settings.grid

        def propose(self):
            return answer(self.grid)

        def observe(self, outcomes):
            pass

    register_strategy("proposes", Proposes)
    try:
        with pytest.raises(error, match=r"strategy 'proposes': propose\(\) must return a list of obstacle matrices"):
            falsify(counted_detour, budget=1e9, strategy="proposes", iterations=2)
        with pytest.raises(error, match=message):
            falsify(counted_detour, budget=1e9, strategy="proposes", iterations=2)
    finally:
        unregister_strategy("proposes")


def test_a_registered_strategy_may_propose_0_1_integers_and_a_stack_of_matrices():
    from pytest_drt import falsify, register_strategy
    from pytest_drt.strategy_registry import unregister_strategy

    class Stacked:
        def __init__(self, settings, rng):
            self.grid = settings.grid

        def propose(self):
            stack = np.zeros((2, *self.grid), dtype=np.int64)
            stack[1, 4, 4] = 1
            return stack

        def observe(self, outcomes):
            pass

    register_strategy("stacked", Stacked)
    try:
        result = falsify(counted_detour, budget=1e9, strategy="stacked", iterations=4)
    finally:
        unregister_strategy("stacked")
    assert [record.obstacle_count for record in result.history] == [0, 1, 0, 1]


def test_register_strategy_refuses_bad_entries(greedy):
    from pytest_drt import register_strategy

    with pytest.raises(ValueError, match="'cem' is built in"):
        register_strategy("cem", Greedy)
    with pytest.raises(ValueError, match="'Hill Climb' is not allowed"):
        register_strategy("Hill Climb", Greedy)
    with pytest.raises(TypeError, match="must be callable"):
        register_strategy("hill", 3)
    register_strategy("bare", lambda settings, rng: object())
    try:
        with pytest.raises(TypeError, match="strategy 'bare' returned .* no propose"):
            from pytest_drt import falsify

            falsify(counted_detour, budget=1e9, strategy="bare", iterations=2)
    finally:
        from pytest_drt.strategy_registry import unregister_strategy

        unregister_strategy("bare")


def test_random_testing_gives_two_planners_the_same_scenarios_for_one_seed():
    """What reports.md tells a user comparing planners: strategy="random" and one seed."""
    from planners import below, straight

    from pytest_drt import falsify

    one, two = (
        falsify(p, budget=1e9, seed=5, iterations=30, strategy="random", explore=True) for p in (below, straight)
    )
    assert [r.matrix.tolist() for r in one.history] == [r.matrix.tolist() for r in two.history]
    assert [r.seed for r in one.history] == [r.seed for r in two.history]

    def by_count(scenario):  # along the lower edge, lower the more obstacles: a length DRT learns from
        y = max(0.0, 40.0 - len(scenario.cells))
        return [scenario.start, (0.0, y), (100.0, y), scenario.goal]

    drt = [falsify(p, budget=1e9, seed=5, iterations=30, strategy="drt", explore=True) for p in (below, by_count)]
    assert [r.matrix.tolist() for r in drt[0].history] != [r.matrix.tolist() for r in drt[1].history]


def test_random_testing_with_a_fixed_seed_puts_every_planner_on_the_same_layouts():
    """docs/reports.md's recipe for comparing planners (user trial 18)."""
    runs = [
        falsify(planner, budget=250, strategy="random", seed=7, iterations=30, explore=True, shrink=False, confirm=0)
        for planner in (below, straight)
    ]
    first, second = (result.history for result in runs)
    assert len(first) == len(second) == 30
    assert all(np.array_equal(a.matrix, b.matrix) for a, b in zip(first, second))
    assert [a.kind for a in first] != [b.kind for b in second]  # the planners differ; their layouts do not
