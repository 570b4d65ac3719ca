"""The planner runner: one seam for every planner call, trials, and seeded global generators."""

import pickle
import random
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from planners import below, straight

from pytest_drt import Call, Example, InProcessRunner, Workspace, compare_with_random, falsify, make_settings
from pytest_drt.campaign import CampaignInterrupted, run_campaign
from pytest_drt.runner import call_planner

WORKSPACE = Workspace.from_settings(make_settings(budget=100))


def scenario(seed=7, cells=((4, 4),)):
    return WORKSPACE.scenario(WORKSPACE.matrix(cells), seed)


class Counting:
    """A runner around another that counts the calls it is handed."""

    def __init__(self, inner):
        self.inner = inner
        self.parallelism = inner.parallelism
        self.calls = []

    def __enter__(self):
        self.inner.__enter__()
        return self

    def __exit__(self, *exc):
        self.inner.__exit__(*exc)

    def run(self, calls):
        self.calls.extend(calls)
        return self.inner.run(calls)


def test_every_planner_call_of_the_engine_goes_through_the_runner():
    made = []

    def planner(s):
        made.append(s.seed)
        return None if s.matrix[4, 4] else below(s)

    runner = Counting(InProcessRunner(planner))
    settings = make_settings(budget=1000, repeats=2, confirm=5, seed=3)
    examples = [Example(((0, 3),), 11, "drt_example")]  # passes: the search runs after it
    result = run_campaign(runner, settings, examples)
    compare_with_random(runner, result)
    confirmation = result.reproduction.confirmation  # the planner ignores its seed: 3 fresh seeds of 5
    assert result.minimal.calls > 0 and confirmation.runs == 3 and confirmation.deterministic
    assert len(made) == len(runner.calls) > 2 * (1 + len(result.history)) + result.minimal.calls + 3
    assert made == [call.seed for call in runner.calls]


def test_a_batch_gives_one_trial_per_call_in_order():
    def planner(s):
        if s.seed == 2:
            raise ValueError("two")
        return straight(s)

    trials = InProcessRunner(planner).run([Call(scenario(), seed) for seed in (3, 2, 1)])
    assert [trial.seed for trial in trials] == [3, 2, 1]
    assert [trial.status for trial in trials] == ["returned", "raised", "returned"]
    assert trials[0].answer == [(0.0, 50.0), (100.0, 50.0)] and trials[0].traceback is None
    assert "ValueError: two" in trials[1].traceback and trials[1].answer is None
    assert "call_planner" not in trials[1].traceback  # the runner's own frame is dropped
    assert all(trial.seconds >= 0 for trial in trials)


def test_the_planner_sees_the_trial_seed_on_the_same_layout():
    seen = []
    InProcessRunner(lambda s: seen.append((s.seed, s.cells))).run([Call(scenario(7), 7), Call(scenario(7), 9)])
    assert seen == [(7, ((4, 4),)), (9, ((4, 4),))]


def draws(s):
    """A planner that records what the global generators give it."""
    return (random.random(), float(np.random.random()))


def test_seed_globals_seeds_random_and_numpy_from_each_trial_seed():
    trials = InProcessRunner(draws).run([Call(scenario(), seed) for seed in (5, 6, 5)])
    random.seed(5)
    np.random.seed(5)
    expected = (random.random(), float(np.random.random()))
    assert trials[0].answer == trials[2].answer == expected != trials[1].answer


def test_the_user_gets_the_global_states_back_after_a_campaign():
    random.seed(99)
    np.random.seed(99)
    expected = (random.random(), float(np.random.random()))
    random.seed(99)
    np.random.seed(99)
    falsify(lambda s: draws(s) and below(s), budget=1000, iterations=5)
    assert (random.random(), float(np.random.random())) == expected


def test_the_global_states_come_back_after_ctrl_c_too():
    random.seed(4)
    expected = random.random()
    random.seed(4)

    def interrupted(s):
        random.random()
        raise KeyboardInterrupt

    with pytest.raises(CampaignInterrupted):
        falsify(interrupted, budget=1000)
    assert random.random() == expected


def test_seed_globals_off_leaves_the_generators_alone():
    random.seed(1)
    trials = InProcessRunner(draws, seed_globals=False).run([Call(scenario(), 5), Call(scenario(), 5)])
    random.seed(1)
    assert trials[0].answer[0] == random.random() != trials[1].answer[0]


class ThreadRunner:
    """Not an in-process loop: the batch runs on a thread pool. The engine must not notice."""

    parallelism = 4

    def __init__(self, planner):
        self.planner = planner

    def __enter__(self):
        self.pool = ThreadPoolExecutor(4)
        return self

    def __exit__(self, *exc):
        self.pool.shutdown()

    def run(self, calls):
        scenarios = [c.scenario.with_seed(c.seed) for c in calls]
        return list(self.pool.map(lambda s: call_planner(self.planner, s), scenarios))


def test_another_runner_plugs_in_without_touching_the_engine():
    def planner(s):  # deterministic, thread-safe
        return None if s.matrix[4, 4] and s.seed % 3 else below(s)

    settings = dict(budget=1000, iterations=60, explore=True, repeats=3, shrink_seeds=2, confirm=6, seed=2)
    serial = falsify(planner, **settings)
    threaded = falsify(planner, runner=ThreadRunner(planner), **settings)
    assert [r.verdict for r in serial.history] == [r.verdict for r in threaded.history]
    assert [r.seed for r in serial.history] == [r.seed for r in threaded.history]
    assert serial.minimal.cells == threaded.minimal.cells and serial.minimal.calls == threaded.minimal.calls
    assert serial.reproduction.confirmation.kinds == threaded.reproduction.confirmation.kinds


def test_a_scenario_with_another_seed_shares_its_layout_and_pickles():
    original = scenario(7)
    twin = original.with_seed(8)
    assert twin.seed == 8 and original.seed == 7 and twin.matrix is original.matrix
    assert twin.is_free(50, 50) == original.is_free(50, 50) is False
    copy = pickle.loads(pickle.dumps(twin))
    assert copy.seed == 8 and copy.cells == ((4, 4),) and copy.workspace == WORKSPACE


def test_a_planner_that_is_not_callable_is_refused():
    with pytest.raises(TypeError, match="planner must be a callable taking a Scenario, got 'rrt'"):
        InProcessRunner("rrt")


def test_a_runner_without_the_protocols_members_is_a_type_error():
    class NoParallelism:
        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return None

        def run(self, calls):
            return []

    with pytest.raises(
        TypeError, match=r"runner must have run\(calls\), parallelism, __enter__ and __exit__"
    ) as lacking:
        run_campaign(NoParallelism(), make_settings(budget=130, iterations=1))
    assert str(lacking.value).endswith(" lacks parallelism")  # what it lacks, not the list again (user trial 19)


def test_each_call_keeps_its_own_output_and_a_call_inside_a_call_too():
    """The runner reuses one output buffer per thread: a call sees only what it printed, and a
    planner that itself calls call_planner (a planner comparing planners) keeps both apart."""
    space = Workspace.from_settings(make_settings(budget=250))
    scenario = space.scenario(space.matrix([]), 1)

    def chatty(scenario):
        print(f"call {scenario.seed}")
        return straight(scenario)

    def nesting(scenario):
        print("outer before")
        inner = call_planner(chatty, scenario.with_seed(99))
        print(f"outer after, inner said {inner.output!r}")
        return straight(scenario)

    first, second = call_planner(chatty, scenario.with_seed(1)), call_planner(chatty, scenario.with_seed(2))
    assert (first.output, second.output) == ("call 1", "call 2")
    assert call_planner(straight, scenario).output == ""
    outer = call_planner(nesting, scenario)
    assert outer.output == "outer before\nouter after, inner said 'call 99'"
    assert call_planner(chatty, scenario.with_seed(3)).output == "call 3"
    assert [trial.output for trial in InProcessRunner(chatty).run([Call(scenario, 4), Call(scenario, 5)])] == [
        "call 4",
        "call 5",
    ]


def test_a_stream_the_planner_kept_from_an_earlier_call_still_lands_in_the_call_that_writes():
    """A planner that sets up logging on its first call keeps that call's ``sys.stderr``: with one
    buffer per thread, what it logs later is captured with the call that logs it."""
    import logging

    space = Workspace.from_settings(make_settings(budget=250))
    scenario = space.scenario(space.matrix([]), 1)
    logger = logging.getLogger("pytest_drt_test_kept_stream")
    logger.propagate = False
    logger.setLevel(logging.INFO)

    def logs(scenario):
        if not logger.handlers:
            logger.addHandler(logging.StreamHandler())  # sys.stderr as it is now: the call's buffer
        logger.info("planning with seed %d", scenario.seed)
        return straight(scenario)

    try:
        outputs = [call_planner(logs, scenario.with_seed(seed)).output for seed in (1, 2, 3)]
    finally:
        logger.handlers.clear()
    assert outputs == ["planning with seed 1", "planning with seed 2", "planning with seed 3"]
