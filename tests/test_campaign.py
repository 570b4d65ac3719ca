import json
import sys
from pathlib import Path

import numpy as np
import pytest
from planners import below, counted_detour, straight

from pytest_drt import SettingsError, failure_message, falsify
from pytest_drt.campaign import CampaignInterrupted
from pytest_drt.seeds import derive_seed, scenario_seed


def test_a_passing_campaign_runs_every_iteration():
    result = falsify(below, budget=250, iterations=25)
    assert result.passed and not result.failures
    assert [record.iteration for record in result.history] == list(range(1, 26))
    assert all(record.kind == "ok" and record.length == pytest.approx(200.0) for record in result.history)
    assert result.worst.iteration == 1  # all equal: the earliest
    assert result.seed == 0 and result.settings.budget == 250


def test_the_campaign_stops_at_the_first_failure():
    result = falsify(straight, budget=130, iterations=50)
    assert not result.passed
    assert len(result.history) == 1 and result.history[0].kind == "collision"
    assert result.first_failure is result.history[0]


def test_a_batch_with_several_failures_reproduces_its_worst():
    result = falsify(counted_detour, budget=1, iterations=40, strategy="random", batch=4, seed=5)
    assert len(result.history) == 4 and len(result.failures) == 4  # the first batch, every scenario failing
    longest = max(result.history, key=lambda record: record.length)
    assert longest.iteration != 1  # not the first of the batch: the test tells the two apart
    assert result.failure is longest and result.reproduction.failure is longest
    assert f"the worst budget failure (iteration {longest.iteration}) is shown" in failure_message(result)


def test_a_batch_whose_worst_failure_is_waived_reproduces_the_next_worst():
    first_seed = []

    def lost_once(
        scenario,
    ):  # no path for the first seed it sees (quality 0: the worst), else the detour
        first_seed.append(first_seed[0] if first_seed else scenario.seed)
        return None if scenario.seed == first_seed[0] else counted_detour(scenario)

    result = falsify(lost_once, budget=1, iterations=40, strategy="random", batch=4, seed=5, min_fail_rate=0.5)
    (waived,) = result.waived
    assert waived.failure.kind == "no_path" and waived.failure.iteration == 1
    longest = max((record for record in result.history if record.length is not None), key=lambda r: r.length)
    assert result.failure is longest and len(result.history) == 4
    message = failure_message(result)
    assert f"the worst budget failure not waived by min_fail_rate (iteration {longest.iteration}) is shown" in message


def test_a_batch_with_failures_of_two_kinds_reproduces_the_worst_of_each():
    first_seed = []

    def lost_once(scenario):  # no path for the first seed it sees, else a detour over budget
        first_seed.append(first_seed[0] if first_seed else scenario.seed)
        return None if scenario.seed == first_seed[0] else counted_detour(scenario)

    result = falsify(lost_once, budget=1, iterations=40, strategy="random", batch=4, seed=5, confirm=2)
    assert len(result.history) == 4  # the campaign still stops at the batch
    longest = max((record for record in result.history if record.length is not None), key=lambda r: r.length)
    assert [(r.kind, r.failure) for r in result.reproductions] == [("no_path", result.history[0]), ("budget", longest)]
    message = failure_message(result)
    assert "the worst of each kind in the batch that stopped it is shown." in message
    assert "--- 1 of 2: no_path ---" in message and "--- 2 of 2: budget ---" in message


def test_explore_runs_every_iteration_and_keeps_every_failure():
    result = falsify(straight, budget=130, iterations=30, explore=True)
    assert len(result.history) == 30
    assert len(result.failures) == sum(record.matrix[4].any() for record in result.history)
    assert result.failure_counts == {"collision": len(result.failures)}


def test_same_seed_same_campaign_other_seed_other_campaign():
    first = falsify(below, budget=250, iterations=20, seed=5)
    again = falsify(below, budget=250, iterations=20, seed=5)
    other = falsify(below, budget=250, iterations=20, seed=6)
    assert [r.matrix.tolist() for r in first.history] == [r.matrix.tolist() for r in again.history]
    assert [r.seed for r in first.history] == [r.seed for r in again.history]
    assert [r.matrix.tolist() for r in first.history] != [r.matrix.tolist() for r in other.history]


def test_scenario_seeds_derive_from_campaign_seed_and_iteration():
    seen = []
    falsify(lambda s: seen.append(s.seed) or below(s), budget=250, iterations=4, seed=9)
    assert seen == [scenario_seed(9, k) for k in range(1, 5)]
    assert len(set(seen)) == 4 and all(1 <= seed < 2**31 for seed in seen)


DERIVATIONS = (
    "from pytest_drt import seeds; "
    "print(seeds.campaign_seed(0, 'tests/test_x.py::test_voyage'), seeds.scenario_seed(0, 1), "
    "seeds.trial_seed(5, 1), seeds.example_seed(5, 1), seeds.comparison_seed(5), seeds.shrink_seed(5, 1), "
    "seeds.confirmation_seed(5, 1))"
)
PINNED = "1092118026 167660860 2018371130 880532799 1305702139 46498422 625372071"
"""Pinned: a change here changes every user's campaigns, minimal reproductions and saved failures."""


@pytest.mark.parametrize("hash_seed", ["0", "12345"])
def test_derived_seeds_are_stable_across_processes(hash_seed):
    import os
    import subprocess

    environment = {**os.environ, "PYTHONHASHSEED": hash_seed}
    printed = subprocess.run([sys.executable, "-c", DERIVATIONS], capture_output=True, text=True, env=environment)
    assert printed.stdout.split() == PINNED.split()


def test_named_derivations_differ_from_each_other_and_keep_seeds_in_range():
    from pytest_drt import seeds

    assert seeds.trial_seed(5, 0) == 5 and seeds.shrink_seed(5, 0) == 5  # index 0 is the seed itself
    derived = [
        seeds.campaign_seed(5, "x"),
        seeds.scenario_seed(5, 1),
        seeds.trial_seed(5, 1),
        seeds.example_seed(5, 1),
        seeds.comparison_seed(5),
        seeds.shrink_seed(5, 1),
        seeds.confirmation_seed(5, 1),
    ]
    assert len(set(derived)) == len(derived) and all(1 <= seed <= seeds.SEED_LIMIT for seed in derived)
    assert derive_seed(0, "a") != derive_seed(1, "a") != derive_seed(0, "b")


def test_history_records_the_profile_each_matrix_was_drawn_from():
    result = falsify(straight, budget=130, iterations=12, explore=True)
    profiles = [record.profile for record in result.history]
    assert (profiles[0] == 0.5).all() and (profiles[1] == 0.5).all()
    # replay eq. (1) over the recorded history and meet every recorded profile
    expected = profiles[0].copy()
    for previous, record, following in zip(result.history, result.history[1:], profiles[2:] + [result.profile]):
        s = np.sign(previous.quality - record.quality)
        expected = np.clip(expected + np.where(record.matrix, s * 0.1, -s * 0.05), 0, 1)
        assert following == pytest.approx(expected)


def test_random_strategy_keeps_the_initial_profile():
    result = falsify(straight, budget=130, iterations=10, explore=True, strategy="random", initial=0.2)
    assert all((record.profile == 0.2).all() for record in result.history)
    assert (result.profile == 0.2).all()


def around(scenario):
    """Straight when the way is clear, along the bottom edge otherwise."""
    return below(scenario) if scenario.matrix.any() else straight(scenario)


def test_drt_learns_that_the_obstacle_makes_paths_longer():
    result = falsify(around, budget=250, iterations=40, explore=True, grid=(1, 1))
    assert result.profile[0, 0] == 1.0
    assert [record.length for record in result.history[-5:]] == [200.0] * 5
    assert falsify(around, budget=250, iterations=40, strategy="random", grid=(1, 1)).profile[0, 0] == 0.5


def test_profile_extremes_give_empty_and_full_maps():
    empty = falsify(straight, budget=130, iterations=5, initial=0.0, strategy="random")
    assert empty.passed and all(not record.matrix.any() for record in empty.history)
    full = falsify(straight, budget=130, iterations=1, initial=1.0, grid=(3, 3))
    assert full.history[0].matrix.all()


def test_a_raising_planner_gets_an_error_verdict_with_its_traceback():
    def broken(scenario):
        return 1 / 0

    result = falsify(broken, budget=130, iterations=5)
    record = result.history[0]
    assert record.kind == "error" and record.quality == 0
    assert "ZeroDivisionError" in record.verdict.traceback
    assert "in broken" in record.verdict.traceback
    assert "call_planner" not in record.verdict.traceback  # the engine's own frame is dropped


def test_sys_exit_in_a_planner_is_a_verdict_not_an_exit():
    result = falsify(lambda s: sys.exit(3), budget=130, iterations=2)
    assert result.history[0].kind == "error" and "SystemExit" in result.history[0].verdict.traceback


def test_a_generator_planner_failing_midway_is_an_error():
    def generator(scenario):
        yield scenario.start
        raise RuntimeError("lost the map")

    assert falsify(generator, budget=130, iterations=1).history[0].kind == "error"


def test_a_planner_cannot_change_the_scenario():
    def vandal(scenario):
        scenario.matrix[0, 0] = True
        return below(scenario)

    assert falsify(vandal, budget=250, iterations=1).history[0].kind == "error"


def test_keyboard_interrupt_stops_the_campaign_and_keeps_what_it_found():
    calls = []

    def interrupted(scenario):
        calls.append(scenario)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return straight(scenario)

    with pytest.raises(KeyboardInterrupt) as caught:
        falsify(interrupted, budget=130, iterations=10, explore=True)
    assert isinstance(caught.value, CampaignInterrupted)
    partial = caught.value.result
    assert partial.interrupted and [record.iteration for record in partial.history] == [1, 2]
    assert [record.matrix.tolist() for record in partial.history] == [s.matrix.tolist() for s in calls[:2]]
    from pytest_drt.message import summary

    line = summary(partial)
    assert line.startswith("DRT campaign: 2 scenarios (interrupted: what it had found by then), longest path ")


@pytest.mark.parametrize("stop", [pytest.fail.Exception, KeyboardInterrupt], ids=["harness", "ctrl-c"])
def test_a_campaign_of_chains_stopped_in_a_later_chain_keeps_the_finished_chains(stop):
    calls = []

    def stopped_in_chain_1(scenario):  # 4 calls per chain: chain 0 whole, then 2 of chain 1
        calls.append(scenario)
        if len(calls) == 7:
            raise stop("stopped in chain 1")
        return below(scenario)

    kept = []
    with pytest.raises(stop) as caught:
        falsify(stopped_in_chain_1, budget=250, iterations=4, chains=3, shrink=False, confirm=0, on_stopped=kept.append)
    (partial,) = kept  # heard once, whatever stopped the campaign; the exception itself is left as it was
    assert not hasattr(caught.value, "drt_result")
    if stop is KeyboardInterrupt:
        assert caught.value.result is partial
    finished = [(0, iteration) for iteration in range(1, 5)]
    assert [(record.chain, record.iteration) for record in partial.history] == [*finished, (1, 1), (1, 2)]
    assert partial.interrupted and partial.settings.chains == 3
    assert [record.matrix.tolist() for record in partial.history] == [s.matrix.tolist() for s in calls[:6]]


def test_settings_are_validated():
    with pytest.raises(SettingsError, match="grid"):
        falsify(below, budget=130, grid=(0, 3))
    with pytest.raises(TypeError, match="planner must be a callable"):
        falsify("rrt", budget=130)


def test_to_dict_is_the_reports_campaign_format_with_every_scenario():
    import jsonschema

    from pytest_drt.outcome import campaign_data

    result = falsify(straight, budget=130, iterations=6, explore=True, grid=(4, 3))
    data = json.loads(json.dumps(result.to_dict()))
    schema = json.loads((Path(__file__).resolve().parent.parent / "pytest_drt" / "report" / "schema.json").read_text())
    campaign_schema = {"$schema": schema["$schema"], "$defs": schema["$defs"], "$ref": "#/$defs/campaign"}
    jsonschema.validate(data, campaign_schema, cls=jsonschema.Draft202012Validator)
    assert data["scenarios"] == 6 and data["seed"] == 0 and data["settings"]["grid"] == [4, 3]
    first = data["history"][0]
    assert first["kind"] in ("ok", "collision") and first["path"] == [[0.0, 50.0], [100.0, 50.0]]
    assert [r["iteration"] for r in data["failures"]] == [record.iteration for record in result.failures]
    assert np.array(data["profiles"][-1]["profile"]).shape == (4, 3)
    assert {key: value for key, value in data.items() if key != "history"} == json.loads(
        json.dumps(campaign_data(result))
    )


def round_4_4(scenario):
    """Straight, or along the bottom edge when cell (4, 4) holds an obstacle: the verdicts ok,
    collision (another obstacle in row 4) and budget (length 200 against a budget of 150)."""
    return below(scenario) if scenario.matrix[4, 4] else straight(scenario)


def campaign_and_message(seed):
    """A campaign of several failing kinds, what it found (timings aside), and its message."""
    result = falsify(round_4_4, budget=150, iterations=20, explore=True, initial=0.2, confirm=5, seed=seed)
    found = (
        [(r.iteration, r.seed, r.kind, r.length, r.matrix.tolist()) for r in result.history],
        [(r.kind, r.layout.cells, r.layout.seed, r.minimal.calls, r.confirmation.kinds) for r in result.reproductions],
    )
    return result, found, failure_message(result)


def test_the_same_seed_gives_the_same_campaign_and_message_and_another_seed_another():
    result, found, message = campaign_and_message(3)
    assert {"ok", "collision", "budget"} <= {record.kind for record in result.history}
    assert campaign_and_message(3)[1:] == (found, message)
    assert "falsify(planner, budget=150, seed=3, ...)" in message
    for reproduction in result.reproductions:  # the message is this campaign's, not a constant text
        cells, seed = list(reproduction.layout.cells), reproduction.layout.seed
        assert f"@pytest.mark.drt_example(obstacles={cells}, seed={seed})" in message
    _, other, other_message = campaign_and_message(4)
    assert [scenario[-1] for scenario in other[0]] != [scenario[-1] for scenario in found[0]]  # other matrices
    assert other_message != message
    assert "falsify(planner, budget=150, seed=4, ...)" in other_message


def test_every_failure_in_the_data_carries_its_path():
    result = falsify(straight, budget=130, iterations=8, explore=True, shrink=False, confirm=0, seed=2)
    data = result.to_dict()
    assert len(data["failures"]) == len(result.failures) > 1
    for entry, record in zip(data["failures"], result.failures):
        assert entry["path"] == record.path.tolist() == [[0.0, 50.0], [100.0, 50.0]] and entry["path_points"] == 2


def test_counts_by_kind_cannot_be_read_as_a_budget():
    result = falsify(below, budget=115, iterations=5, explore=True, shrink=False, confirm=0)
    message = failure_message(result)
    assert "found 5 failing scenarios in 5 (5 budget failures)" in message
    assert "(budget: 5)" not in message


def test_a_failure_early_in_its_batch_names_the_rest_of_the_batch():
    calls = []

    def first_only(scenario):  # the first call collides, the others go round
        calls.append(1)
        return straight(scenario) if len(calls) == 1 else below(scenario)

    result = falsify(first_only, budget=1000, strategy="random", batch=4, seed=3, confirm=0, shrink=False)
    assert result.failure.iteration == 1 and len(result.history) == 4
    headline = failure_message(result).splitlines()[0]
    assert headline.endswith("(the failure is scenario 1; scenarios 2-4, of the same batch, ran as well).")


def test_a_result_s_repr_is_one_line_that_says_how_it_ended():
    failed = falsify(below, budget=130, iterations=5, confirm=0)
    assert (
        repr(failed)
        == f"<Result drt seed=0: failed: budget at iteration 1; 1 scenario, 1 reproduced; {failed.seconds:.2f}s>"
    )
    passed = falsify(below, budget=250, iterations=500, seed=3, strategy="random")
    assert repr(passed).startswith("<Result random seed=3: passed; 500 scenarios; ") and len(repr(passed)) < 80
