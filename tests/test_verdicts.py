"""Trials inside scenarios: repeats, aggregates, failure counts, and chosen verdicts (fail_on)."""

import math
import random
import statistics

import numpy as np
import pytest
from planners import below, straight

from pytest_drt import failure_message, falsify
from pytest_drt.seeds import scenario_seed, trial_seed

INCOMPLETE = ("collision", "error", "invalid", "endpoints", "bounds")
"""fail_on for a planner whose giving up (no_path) and long paths are accepted."""


def detour(scenario):
    """Down by a depth the global generator picks, across, and up: on an empty map, lengths vary with the seed."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    depth = 50 * random.random()
    return [(x0, y0), (x0, y0 - depth), (x1, y1 - depth), (x1, y1)]


def test_repeats_1_is_the_campaign_without_trials():
    one = falsify(below, budget=250, iterations=10, seed=4)
    three = falsify(below, budget=250, iterations=10, seed=4, repeats=3)
    assert [r.matrix.tolist() for r in one.history] == [r.matrix.tolist() for r in three.history]
    assert [r.seed for r in one.history] == [scenario_seed(4, k) for k in range(1, 11)]
    assert [len(r.trials) for r in one.history] == [1] * 10
    for record in three.history:
        assert [t.seed for t in record.trials] == [trial_seed(record.scenario_seed, k) for k in range(3)]
        assert record.scenario_seed == scenario_seed(4, record.iteration)


@pytest.mark.parametrize(
    "aggregate, combine",
    [
        ("max", max),
        ("mean", statistics.fmean),
        ("median", statistics.median),
        (0.25, lambda values: float(np.quantile(values, 0.25))),
    ],
)
def test_the_aggregate_of_the_trial_lengths_is_judged(aggregate, combine):
    result = falsify(
        detour, budget=math.inf, iterations=5, repeats=4, aggregate=aggregate, initial=0.0, strategy="random"
    )
    for record in result.history:
        lengths = [trial.length for trial in record.trials]
        assert len(set(lengths)) == 4  # the seeds differ, so do the detours
        assert record.length == pytest.approx(combine(lengths))
        assert record.path is record.trials[record.lead].path
        nearest = min(range(4), key=lambda k: (abs(lengths[k] - record.length), k))
        assert record.lead == nearest


def test_a_budget_break_of_the_aggregate_names_the_aggregate_and_counts_failing_trials():
    result = falsify(detour, budget=160, iterations=50, repeats=5, aggregate="median", initial=0.0, strategy="random")
    failure = result.failure
    lengths = sorted(trial.length for trial in failure.trials)
    assert failure.kind == "budget" and lengths[2] > 160
    assert failure.verdict.detail == f"the median of 5 trials' path lengths, {lengths[2]:.4f} > budget 160"
    assert failure.failing_trials == sum(length > 160 for length in lengths) >= 3
    assert failure.trials[failure.lead].kind == "budget"  # the lead trial reproduces the verdict alone
    message = failure_message(result)
    assert f"trials: budget in {failure.failing_trials} of 5 trial seeds (" in message
    assert f"failing trial (planner) {failure.seed}" in message


def test_any_other_failure_in_any_trial_is_the_scenario_failure():
    def sometimes_raises(scenario):
        if random.random() < 0.3:
            raise RuntimeError("lost")
        return below(scenario)

    result = falsify(sometimes_raises, budget=250, iterations=20, repeats=4, shrink=False, confirm=0)
    failure = result.failure
    first = next(k for k, trial in enumerate(failure.trials) if trial.kind == "error")
    assert failure.kind == "error" and failure.lead == first and "RuntimeError: lost" in failure.verdict.traceback
    assert all(r.kind == "ok" for r in result.history[:-1])


def gives_up_or_collides(scenario):
    """No path on crowded maps; straight through (4, 4) and (3, 3) when both hold an obstacle."""
    if scenario.matrix[4, 4] and scenario.matrix[3, 3]:
        return straight(scenario)
    if scenario.matrix.sum() > 35:
        return None
    return below(scenario)


def test_fail_on_without_no_path_fails_with_the_collision_and_accepts_the_rest():
    result = falsify(gives_up_or_collides, budget=250, fail_on=INCOMPLETE, seed=1)
    assert result.failure.kind == "collision" and result.minimal.cells == ((3, 3), (4, 4))
    accepted = result.accepted
    assert accepted and all(r.kind == "no_path" and not r.failed for r in accepted)
    assert result.failures == (result.failure,) and result.accepted_counts == {"no_path": len(accepted)}
    assert [reproduction.kind for reproduction in result.reproductions] == ["collision"]  # accepted: not shrunk
    count = len(accepted)
    assert f"accepted (not in fail_on): {count} no_path verdict{'' if count == 1 else 's'}" in failure_message(result)
    default = falsify(gives_up_or_collides, budget=250, seed=1)
    assert default.failure.kind == "no_path"  # without fail_on, giving up fires first and hides the collision


def test_accepted_verdicts_give_the_strategy_no_signal():
    def crowded_gives_up(scenario):
        return None if scenario.matrix.sum() > 40 else below(scenario)

    result = falsify(crowded_gives_up, budget=1000, iterations=30, explore=True, fail_on=INCOMPLETE, seed=5)
    history = result.history
    accepted = [k for k, r in enumerate(history) if r.accepted]
    assert accepted and all(history[k].quality is None for k in accepted)
    for k in accepted:  # the profile after an accepted scenario is the one before it
        following = history[k + 1].profile if k + 1 < len(history) else result.profile
        assert (following == history[k].profile).all()


def test_fail_on_budget_alone_accepts_collisions():
    result = falsify(straight, budget=50, iterations=30, explore=True, fail_on="budget", initial=0.1)
    assert result.settings.fail_on == ("budget",)
    assert {r.kind for r in result.failures} == {"budget"} and {r.kind for r in result.accepted} == {"collision"}
    assert len(result.failures) + len(result.accepted) == 30


def test_explore_shrinks_one_failure_per_kind_within_shrink_calls():
    result = falsify(gives_up_or_collides, budget=250, explore=True, seed=1, shrink_calls=200)
    kinds = [reproduction.kind for reproduction in result.reproductions]
    assert kinds == ["no_path", "collision"]
    assert sum(reproduction.minimal.calls for reproduction in result.reproductions) <= 200
    collision = result.reproductions[1]
    assert collision.minimal.cells == ((3, 3), (4, 4)) and collision.minimal.one_minimal
    worst_no_path = min((r for r in result.failures if r.kind == "no_path"), key=lambda r: r.iteration)
    assert result.reproductions[0].failure is worst_no_path
    message = failure_message(result)
    assert "--- 1 of 2: no_path ---" in message and "--- 2 of 2: collision ---" in message
    assert message.count("regression (paste above the test): ") == 2
    assert "@pytest.mark.drt_example(obstacles=[(3, 3), (4, 4)], seed=" in message


def test_explore_with_fail_on_shrinks_only_the_kinds_that_fail():
    result = falsify(gives_up_or_collides, budget=250, explore=True, seed=1, fail_on=INCOMPLETE)
    assert [r.kind for r in result.reproductions] == ["collision"]
    assert result.failure_counts.keys() == {"collision"} and result.accepted_counts["no_path"] > 50


@pytest.mark.parametrize("fail_on", [None, INCOMPLETE, ("budget",)])
def test_a_scenario_of_one_trial_is_its_trial_s_verdict_as_the_aggregation_gives_it(fail_on):
    """One trial (``repeats=1``) is taken at once: its verdict, as the aggregation's rules give it."""
    from pytest_drt import Workspace, make_settings
    from pytest_drt.runner import Trial
    from pytest_drt.verdicts import Judge

    options = {} if fail_on is None else {"fail_on": fail_on}
    settings = make_settings(budget=150, **options)
    judge = Judge(settings)
    space = Workspace.from_settings(settings)
    middle = space.scenario(space.matrix([(4, 4)]), 3)
    answers = [straight(middle), below(middle), None, [(0.0, 50.0)], [(0.0, 50.0), (50.0, 200.0), (100.0, 50.0)]]
    trials = [Trial(3, answer, "returned", 0.0) for answer in answers]
    raised = Trial(3, None, "raised", 0.0, "Traceback ...\nValueError: no")
    trials += [raised, Trial(3, None, "timeout", 0.0, detail="t")]
    kinds = set()
    for trial in trials:
        record = judge.scenario(middle, [trial], 1, None)
        verdict, lead = judge.aggregated(record.trials)
        assert (record.verdict, record.lead) == (verdict, lead) == (record.trials[0].verdict, 0)
        assert (record.failed, record.accepted) == (judge.counts(verdict), verdict.failed and not judge.counts(verdict))
        kinds.add(record.kind)
    assert kinds == {"collision", "budget", "no_path", "invalid", "bounds", "error", "timeout"}


def test_a_ratio_is_written_with_the_decimals_that_tell_it_from_its_bound():
    from pytest_drt.wording import ratio_number

    assert ratio_number(1.040312, 1.04) == "1.0403" and ratio_number(1.0412, 1.04) == "1.041"
    assert ratio_number(1.04000004, 1.04) == "1.040000" and ratio_number(1.04, 1.04) == "1.040"
    assert ratio_number(1.0403, None) == "1.040"


def test_an_endpoints_failure_gives_its_length_without_the_budget():
    def cells(scenario):  # grid cells returned as points: the path starts and ends elsewhere
        return [(100, 0), (100, 199)]

    result = falsify(cells, budget=130, iterations=3, confirm=0)
    assert result.failure.kind == "endpoints" and result.failure.length == 199
    lines = failure_message(result).splitlines()
    said = "path length 199.0000, not judged: the path does not run from the start to the goal"
    assert said in lines and "minimal verdict: endpoints, " + said in lines
    assert not any("budget 130" in line for line in lines)
    within = failure_message(falsify(cells, budget=300, iterations=3, confirm=0))
    assert "path length 199.0000, not judged" in within and "budget 300" not in within  # below the budget too


def test_a_budget_failure_says_the_layout_s_shortest_path_and_whether_any_path_meets_the_budget():
    from pytest_drt import Workspace

    def shortest(result):
        return Workspace.from_settings(result.settings).scenario(result.failure.matrix, 1).shortest_path().length

    result = falsify(below, budget=130, iterations=3, confirm=0, shrink=False)
    optimum = shortest(result)
    lines = failure_message(result).splitlines()
    said = f"path length 200.0000 > budget 130 (the shortest path for the robot here is {optimum:.4f}, this one "
    assert any(line.startswith(said) and line.endswith(f" {200 / optimum:.3f} x it)") for line in lines)
    tight = falsify(below, budget=101, iterations=3, confirm=0, initial=1.0, shrink=False)
    assert shortest(tight) > 101  # every cell held: no path meets 101
    assert "> budget 101 (the shortest path for the robot here is " in failure_message(tight)
    assert ": no path meets the budget)" in failure_message(tight)
    ratio = failure_message(falsify(below, ratio=1.5, iterations=3, confirm=0))
    assert "shortest path for the robot here" not in ratio  # a ratio bound names the optimum already


def test_an_error_says_whether_the_robot_has_a_path_where_the_planner_gave_none():
    """ "no path, so no length" read as "no path exists" on a planner that raised on an unsolvable
    layout; the message now says which it is (user trial 16: PythonRobotics' Dijkstra)."""
    from pytest_drt import Workspace, make_settings

    def raises_where_blocked(scenario):
        if scenario.shortest_path() is None:
            raise ValueError("min() arg is an empty sequence")
        return scenario.shortest_path().points

    said = "minimal verdict: error, no path, so no length (budget 250); "
    unsolvable = failure_message(falsify(raises_where_blocked, budget=250, robot_radius=1.5))
    assert f"{said}no path exists here for a robot of radius 1.5\n" in unsolvable

    def raises_at_the_centre(scenario):
        if scenario.matrix[4, 4]:
            raise ValueError("centre")
        return below(scenario)

    result = falsify(raises_at_the_centre, budget=250)
    assert result.minimal.cells == ((4, 4),)
    workspace = Workspace.from_settings(make_settings(budget=250))
    optimum = workspace.scenario(matrix=workspace.matrix([(4, 4)]), seed=1).shortest_path().length
    assert f"{said}a path exists: the shortest for the robot here is {optimum:.4f}\n" in failure_message(result)


def test_a_collision_where_no_path_exists_says_so():
    """A grid A* that planned as a point collided where the disc robot has no path; the message did
    not say that None was the right answer (user trial 19)."""
    from pytest_drt import Workspace

    def straight_through(scenario):
        return [scenario.start, scenario.goal]

    said = "no path exists here for a robot of radius 2: the planner should have returned None"
    for initial, blocked in ((0.8, True), (0.5, False)):  # crowded maps block the disc; the defaults' do not
        result = falsify(straight_through, budget=1000, robot_radius=2.0, initial=initial, shrink=False, confirm=0)
        failure = result.failure
        scenario = Workspace.from_settings(result.settings).scenario(failure.matrix, failure.seed)
        assert failure.kind == "collision" and (scenario.shortest_path() is None) is blocked
        length_line = failure_message(result).splitlines()[2]
        assert (said in length_line) is blocked and "a path exists" not in length_line
