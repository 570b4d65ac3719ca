"""Confirmation with fresh seeds: failure rates, flaky layouts, min_fail_rate waivers, shrink_seeds."""

import random
from collections import Counter

import pytest
from planners import below

from pytest_drt import Example, SettingsError, failure_message, falsify, make_settings
from pytest_drt.seeds import confirmation_seed
from pytest_drt.stats import clopper_pearson
from pytest_drt.wording import regression_line

LONG = [(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (100.0, 50.0)]
"""Along the region's edges, length 300: never collides, breaks a budget of 250."""


def thirty_percent(scenario):
    """Breaks the budget on about 30 % of seeds when cell (4, 4) holds an obstacle."""
    if scenario.matrix[4, 4] and random.random() < 0.3:
        return LONG
    return below(scenario)


def test_a_30_percent_failure_gets_a_confirmed_rate_whose_interval_holds_it():
    result = falsify(thirty_percent, budget=250, confirm=200)
    reproduction = result.reproduction
    assert reproduction.minimal.cells == ((4, 4),)
    confirmation = reproduction.confirmation
    low, high = confirmation.interval
    assert confirmation.runs == 200 and low < 0.3 < high and 0.2 < confirmation.rate < 0.4
    assert (low, high) == clopper_pearson(confirmation.failures, 200)
    assert not confirmation.flaky and confirmation.reproduced and not reproduction.waived
    line = f"confirmation: fails in {confirmation.failures} of 200 fresh seeds ({confirmation.rate * 100:.0f} %, "
    assert line + f"95 % CI {low * 100:.0f}-{high * 100:.0f} %)" in failure_message(result)


def test_confirmation_uses_fresh_seeds_and_replans_the_own_seed_once():
    seen = []

    def planner(scenario):
        seen.append(scenario.seed)
        return thirty_percent(scenario)

    result = falsify(planner, budget=250, confirm=7)
    layout = result.reproduction.layout
    fresh = [confirmation_seed(layout.seed, k) for k in range(1, 8)]
    assert seen[-8:] == [layout.seed, *fresh]
    assert result.reproduction.confirmation.seeds == tuple(fresh)
    assert not set(fresh) & {t.seed for r in result.history for t in r.trials}


def test_the_paper_example_rate_reads_as_the_issue_says():
    from pytest_drt.wording import rate_text

    assert rate_text(7, 20, "fresh seeds") == "7 of 20 fresh seeds (35 %, 95 % CI 15-59 %)"


def one_lucky_seed():
    """A planner that finds no path for exactly one seed: the first it is given."""
    lucky = []

    def planner(scenario):
        lucky.append(lucky[0] if lucky else scenario.seed)
        return None if scenario.seed == lucky[0] else below(scenario)

    return planner


def test_a_layout_that_fails_for_exactly_one_seed_is_flaky():
    result = falsify(one_lucky_seed(), budget=250)
    confirmation = result.reproduction.confirmation
    assert confirmation.failures == 0 and confirmation.flaky and confirmation.reproduced
    assert not result.passed  # min_fail_rate 0: any failure fails
    message = failure_message(result)
    assert (
        "confirmation: fails in 0 of 20 fresh seeds (0 %, 95 % CI 0-17 %): flaky, it failed with its own seed only"
        in (message)
    )
    assert "note: the planner failed here by the luck of one seed; to fail the test only on layouts" in message
    assert "set min_fail_rate (e.g. min_fail_rate=0.2" in message


def test_min_fail_rate_waives_the_flaky_layout_and_the_search_goes_on():
    result = falsify(one_lucky_seed(), budget=250, min_fail_rate=0.5)
    assert result.passed and result.failure is None and result.minimal is None
    assert len(result.history) == 200  # the search went on after the waived failure
    (waived,) = result.waived
    assert waived.screening.flaky and waived.failure is result.failures[0]
    assert waived.minimal is None and waived.confirmation is None  # screened as found: nothing spent shrinking
    assert "1 waived layout" in failure_message(result)


def test_min_fail_rate_keeps_failures_at_or_above_it():
    result = falsify(thirty_percent, budget=250, confirm=200, min_fail_rate=0.25)
    assert not result.passed and not result.waived and result.reproduction.confirmation.rate >= 0.25
    reproduction = result.reproduction
    assert reproduction.screening.rate >= 0.25 and reproduction.minimal.cells == ((4, 4),)
    assert "screening: as found, fails in " in failure_message(result)
    from pytest_drt.outcome import campaign_data
    from pytest_drt.wording import confirmation_brief

    screened, confirmed = confirmation_brief(campaign_data(result, "drt")["reproductions"][0])[:2]
    assert screened.startswith("as found, fails in ") and confirmed.startswith("minimal, fails in ")  # which is which
    waived = falsify(thirty_percent, budget=250, confirm=200, min_fail_rate=0.5, iterations=20)
    assert waived.passed and waived.waived and all(r.screening.rate < 0.5 for r in waived.waived)
    assert len(waived.waived) == len(waived.failures)  # each failure was screened and waived
    assert all(r.minimal is None for r in waived.waived)


def test_a_minimal_layout_that_lost_the_rate_is_noted():
    def pair_or_rare(scenario):  # (4, 4) with (4, 5): 90 % of seeds; (4, 4) alone: 10 %
        draw = random.random()
        both = scenario.matrix[4, 4] and scenario.matrix[4, 5]
        return LONG if (both and draw < 0.9) or (scenario.matrix[4, 4] and draw < 0.1) else below(scenario)

    seed = next(s for s in range(1, 10_000) if random.Random(s).random() < 0.1)
    example = Example(((4, 4), (4, 5)), seed, "drt_example")
    result = falsify(pair_or_rare, budget=250, examples=[example], confirm=50, min_fail_rate=0.5)
    reproduction = result.reproduction
    assert reproduction.screening.rate >= 0.5 and reproduction.minimal.cells == ((4, 4),)
    assert reproduction.confirmation.rate < 0.5 and not result.passed  # the layout as found decides
    assert reproduction.lost_rate and reproduction.layout is reproduction.failure
    message = failure_message(result)
    assert (
        "note: the minimal layout fails less often than min_fail_rate 50 %, so the regression line replays" in message
    )
    assert f"@pytest.mark.drt_example(obstacles=[(4, 4), (4, 5)], seed={seed})" in message


def test_a_failing_test_lists_the_layouts_it_waived():
    def planner(scenario):
        if scenario.matrix[2, 2] and random.random() < 0.05:  # rare: waived
            return None
        if scenario.matrix[6, 6] and scenario.matrix[6, 7]:  # always: fails the test
            return LONG
        return below(scenario)

    lucky = next(s for s in range(1, 10_000) if lucky_for_the_rare_cell(s))
    rare = Example(((2, 2),), lucky, "drt_example")
    result = falsify(planner, budget=250, min_fail_rate=0.5, seed=3, examples=[rare])
    assert not result.passed and result.waived[0].failure is result.replays[0]
    assert result.failure.kind == "budget" and result.failure.origin == "search"
    message = failure_message(result)
    waived = [line for line in message.splitlines() if line.startswith("waived: ")][0]
    assert waived.startswith("waived: no_path, 1 obstacle as found, fails in ")
    assert waived.endswith(
        f"below min_fail_rate 50 %: @pytest.mark.drt_example(obstacles=[(2, 2)], seed={result.waived[0].layout.seed})"
    )


LONGER = [(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0), (0.0, 0.0), (100.0, 0.0), (100.0, 50.0)]
"""Along the region's edges, once round and more, length 600: a worse budget failure than :data:`LONG`."""


def rare_worst_common_milder(scenario):
    """With (2, 2): the longest paths on 5 % of seeds (rare: waived); without it, :data:`LONG` on
    every seed with (6, 6) and (6, 7) (it fails the test)."""
    if scenario.matrix[2, 2]:
        return LONGER if random.random() < 0.05 else below(scenario)
    return LONG if scenario.matrix[6, 6] and scenario.matrix[6, 7] else below(scenario)


def test_explore_screens_the_next_worst_failure_of_a_kind_when_the_worst_is_waived():
    result = falsify(rare_worst_common_milder, budget=250, explore=True, min_fail_rate=0.5, seed=1, strategy="random")
    lengths = [r.length for r in result.history if r.kind == "budget"]
    assert lengths.count(600) >= 2 and lengths.count(300) >= 2
    assert not result.passed  # before: the worst of the kind was waived and the test passed
    assert result.waived and all(r.failure.length == 600 for r in result.waived)
    assert result.failure.length == 300 and result.reproduction.minimal.cells == ((6, 6), (6, 7))
    layouts = [r.failure.matrix.tobytes() for r in result.reproductions]
    assert len(layouts) == len(set(layouts))  # a layout waived once is not screened again


def test_a_passing_campaign_s_line_counts_its_replayed_layouts_and_their_lengths():
    from pytest_drt.outcome import campaign_data
    from pytest_drt.wording import longest_length

    def rare_long(scenario):  # LONG on 5 % of seeds with (2, 2): waived
        return LONG if scenario.matrix[2, 2] and random.random() < 0.05 else below(scenario)

    lucky = next(s for s in range(1, 10_000) if lucky_for_the_rare_cell(s))
    result = falsify(rare_long, budget=250, min_fail_rate=0.5, examples=[Example(((2, 2),), lucky)], iterations=5)
    assert result.passed and result.replays[0].length == 300 and max(r.length for r in result.history) == 200
    assert longest_length(campaign_data(result)) == 300
    line = failure_message(result)
    assert "5 scenarios and 1 replayed layout, longest path 300.0000 (budget 250), no failure, 1 waived" in line


def test_confirm_0_turns_confirmation_off():
    calls = []
    result = falsify(lambda s: calls.append(1) or thirty_percent(s), budget=250, confirm=0)
    assert result.reproduction.confirmation is None and "confirmation" not in failure_message(result)
    assert len(calls) == len(result.history) + result.minimal.calls


def test_min_fail_rate_needs_confirmation():
    with pytest.raises(SettingsError, match="min_fail_rate must be 0 when confirm=0"):
        falsify(below, budget=250, confirm=0, min_fail_rate=0.2)


def test_a_planner_that_does_not_repeat_itself_for_a_seed_is_named():
    calls = []

    def forgetful(scenario):  # finds no path on its very first call only, whatever the seed
        calls.append(1)
        return None if len(calls) == 1 else below(scenario)

    result = falsify(forgetful, budget=250)
    confirmation = result.reproduction.confirmation
    assert confirmation.own == "ok" and not confirmation.reproduced
    assert confirmation.failures == 0 and not confirmation.flaky  # not "failed with its own seed": it did not
    message = failure_message(result)
    assert "the planner draws from randomness its trial seed does not fix" in message and "flaky" not in message


def test_a_planner_whose_path_moves_for_the_same_seed_is_named():
    unseeded = random.Random(0)  # a generator the trial seed does not fix

    def drifting(scenario):  # over the budget past (4, 4), on a path that moves every call
        if scenario.matrix[4, 4]:
            return [(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 99.0 - unseeded.random()), (100.0, 50.0)]
        return below(scenario)

    result = falsify(drifting, budget=250, seed=1)
    confirmation = result.reproduction.confirmation
    assert confirmation.reproduced and confirmation.own_path_moved and not confirmation.deterministic
    message = failure_message(result)
    assert "the layout gave budget again, on another path: the planner draws from randomness its trial seed" in message
    assert message.splitlines()[-1].startswith("regression")
    assert "may replay another path and the minimal layout may not be minimal for it" in message
    steady = falsify(lambda s: LONG if s.matrix[4, 4] else below(s), budget=250, seed=1)
    assert not steady.reproduction.confirmation.own_path_moved and "another path" not in failure_message(steady)


def lucky_for_the_rare_cell(seed):
    return random.Random(seed).random() < 0.05


def rare_and_common(scenario):
    """No path on 5 % of seeds with (2, 2) and on 80 % of seeds with (4, 8)."""
    draw = random.random()
    if (scenario.matrix[2, 2] and draw < 0.05) or (scenario.matrix[4, 8] and draw < 0.8):
        return None
    return below(scenario)


def test_shrink_seeds_finds_the_layout_that_fails_on_most_seeds():
    seed = next(s for s in range(1, 10_000) if lucky_for_the_rare_cell(s))
    example = Example(((2, 2), (4, 7)), seed, "drt_example")
    one = falsify(rare_and_common, budget=250, examples=[example], confirm=50)
    assert one.minimal.cells == ((2, 2),)  # 1-minimal for its one seed: removing (2, 2) passes with it
    assert one.reproduction.confirmation.rate < 0.2
    example = Example(((2, 2), (4, 7), (4, 8)), seed, "drt_example")
    several = falsify(rare_and_common, budget=250, examples=[example], confirm=50, shrink_seeds=5, min_fail_rate=0.5)
    assert several.settings.shrink_needed == 3
    assert several.minimal.cells == ((4, 8),) and several.reproduction.confirmation.rate > 0.6
    assert len(several.minimal.record.trials) == 5 and several.minimal.record.trials[0].seed == seed
    message = failure_message(several)
    assert "1-minimal: removing any one obstacle makes it pass on enough of the 5 shrink seeds; " in message
    assert "1-minimal: removing any one obstacle makes it pass with its seed; " in failure_message(one)
    failing = several.minimal.record.failing_trials
    assert failing >= 3 and f"; no_path with {failing} of 5 shrink seeds (" in message


def long_on_half_the_seeds(scenario):
    """With (4, 3): the long way round on half of the seeds."""
    return LONG if scenario.matrix[4, 3] and random.random() < 0.5 else below(scenario)


def test_a_regression_line_replays_what_shrinking_saw_under_repeats_and_median():
    found = falsify(long_on_half_the_seeds, budget=250, repeats=3, aggregate="median", seed=2)
    layout = found.reproduction.layout
    assert found.failure.kind == "budget" and layout.cells == ((4, 3),)
    assert found.failure.trials[found.failure.lead].kind == "budget" and layout.seed == found.failure.lead_seed
    pasted = Example(layout.cells, layout.seed, "drt_example")
    replayed = falsify(long_on_half_the_seeds, budget=250, repeats=3, aggregate="median", seed=2, examples=[pasted])
    assert replayed.replays[0].failed and replayed.failure is replayed.replays[0]
    assert [trial.seed for trial in replayed.replays[0].trials] == [layout.seed]  # planned as shrinking planned it


def test_with_shrink_seeds_a_regression_line_is_a_fixpoint():
    options = dict(budget=250, shrink_seeds=5, min_fail_rate=0.5, confirm=30)
    seed = next(s for s in range(1, 10_000) if lucky_for_the_rare_cell(s))
    found = falsify(rare_and_common, examples=[Example(((2, 2), (4, 7), (4, 8)), seed, "drt_example")], **options)
    layout = found.reproduction.layout
    assert layout.cells == ((4, 8),) and layout.seed == seed
    again = falsify(rare_and_common, examples=[Example(layout.cells, layout.seed, "drt_example")], **options)
    assert again.reproduction.layout.cells == layout.cells and again.reproduction.layout.seed == layout.seed
    line = failure_message(found).splitlines()[-1]
    assert line == f"regression (paste above the test): {regression_line(layout.cells, layout.seed)}"
    assert failure_message(again).splitlines()[-1] == line.replace(  # the same line, pasted already
        "paste above the test", "already above the test: the drt_example that failed"
    )


def no_path_through_the_middle(scenario):
    """No path when cell (4, 4) holds an obstacle, whatever the seed."""
    return None if scenario.matrix[4, 4] else below(scenario)


def wobbling(scenario):
    """Breaks a budget of 250 when cell (4, 4) holds an obstacle, on a path drawn from ``random``."""
    if scenario.matrix[4, 4]:
        return [(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 99.0 - random.random()), (100.0, 50.0)]
    return below(scenario)


def test_a_planner_that_ignores_its_seed_is_confirmed_with_3_fresh_seeds():
    pathless = (
        "the same verdict, no_path, on 4 seeds (its own and 3 fresh): confirmation stops there (with no path to"
        " compare, the planner may still depend on its seed)"
    )
    same_path = "the same path on 4 seeds: the planner does not depend on its seed (its own and 3 fresh)"
    for planner, same in (
        (no_path_through_the_middle, pathless),  # no path to compare: the verdict, and no claim on the seed
        (lambda s: LONG if s.matrix[4, 4] else below(s), same_path),
    ):
        result = falsify(planner, budget=250)
        confirmation = result.reproduction.confirmation
        layout = result.minimal.record
        assert layout.cells == ((4, 4),) and confirmation.own == confirmation.kind
        assert confirmation.seeds == tuple(confirmation_seed(layout.seed, index) for index in (1, 2, 3))
        assert confirmation.failures == confirmation.runs == 3 and confirmation.deterministic
        assert confirmation.to_dict()["deterministic"] and not confirmation.flaky
        assert f"confirmation: fails in 3 of 3 fresh seeds (100 %, 95 % CI 29-100 %); {same}" in failure_message(result)


def test_a_long_confirmation_reports_progress_between_its_batches():
    from pytest_drt.campaign import make_runner, run_campaign

    settings = make_settings(budget=250)  # confirm=20: the own seed and 3 fresh ones, then 17 in batches of 8
    phases = []
    result = run_campaign(make_runner(wobbling, settings), settings, progress=lambda p: phases.append(p.phase))
    assert result.reproduction.confirmation.runs == 20 and not result.reproduction.confirmation.deterministic
    assert phases.count("confirm") == 1 + 3  # before it, and before each later batch (seeds 4, 12 and 20)


def test_a_planner_that_draws_from_random_is_confirmed_with_every_fresh_seed():
    result = falsify(wobbling, budget=250)
    confirmation = result.reproduction.confirmation
    assert confirmation.failures == confirmation.runs == 20 and not confirmation.deterministic
    message = failure_message(result)
    assert "confirmation: fails in 20 of 20 fresh seeds" in message and "the same path" not in message


def test_confirm_below_3_runs_every_fresh_seed():
    calls = []

    def planner(scenario):
        calls.append(scenario.seed)
        return no_path_through_the_middle(scenario)

    result = falsify(planner, budget=250, confirm=2)
    confirmation = result.reproduction.confirmation
    assert confirmation.runs == 2 and not confirmation.deterministic and calls[-2:] == list(confirmation.seeds)


def test_screening_runs_every_fresh_seed_even_for_a_planner_that_ignores_its_seed():
    result = falsify(no_path_through_the_middle, budget=250, min_fail_rate=0.5)
    reproduction = result.reproduction
    assert reproduction.screening.runs == 20 and not reproduction.screening.deterministic
    assert reproduction.confirmation.runs == 3 and reproduction.confirmation.deterministic


def test_explore_replays_every_example_and_searches_too():
    def planner(scenario):  # no path past (4, 4) or (4, 5); a long detour past (2, 2)
        if scenario.matrix[4, 4] or scenario.matrix[4, 5]:
            return None
        return below(scenario) if scenario.matrix[2, 2] else [scenario.start, scenario.goal]

    examples = [Example(((4, 4),), 5, "drt_example"), Example(((4, 5),), 6, "drt_example")]
    stopped = falsify(planner, budget=150, iterations=30, seed=2, confirm=3, examples=examples)
    assert len(stopped.replays) == 1 and not stopped.history  # without explore: the first failing replay stops it
    assert "the search did not run." in failure_message(stopped)
    result = falsify(planner, budget=150, iterations=30, seed=2, confirm=3, examples=examples, explore=True)
    assert [record.cells for record in result.replays] == [((4, 4),), ((4, 5),)] and len(result.history) == 30
    assert [r.failure.origin for r in result.reproductions][:2] == ["drt_example", "drt_example"]
    searched = [record for record in result.history if record.failed]
    kinds = {r.kind for r in result.reproductions if r.failure.origin == "search"}
    assert searched and kinds == {record.kind for record in searched}  # the search's worst of each kind too
    by_kind = Counter(record.kind for record in searched)  # the search's own, the replays counted apart
    counts = ", ".join(f"{n} {kind} failure" + "s" * (n > 1) for kind, n in sorted(by_kind.items()))
    headline = failure_message(result).splitlines()[0]
    assert headline.startswith("2 replayed layouts (drt_example) still break the planner; with explore the search ran")
    assert f"ran as well: {len(searched)} of its 30 scenarios failed ({counts}); each failing replayed" in headline
    lone = falsify(
        lambda s: None if s.cells == ((4, 4),) else below(s), budget=300, iterations=10, examples=examples, explore=True
    )
    assert len(lone.history) == 10 and [r.failure.origin for r in lone.reproductions] == ["drt_example"]
    assert (
        failure_message(lone)
        .splitlines()[0]
        .endswith("with explore the search ran as well: it found no failure in 10 scenarios.")
    )


def test_explore_does_not_show_a_search_failure_twice_when_it_shrinks_to_a_replayed_one():
    calls = Counter()

    def planner(scenario):
        calls[scenario.cells] += 1
        return None if scenario.matrix[4, 0] else below(scenario)

    first = falsify(planner, budget=1000, iterations=20, seed=3, explore=True, confirm=3)
    saved = [
        Example(r.layout.cells, r.layout.seed, "database", minimal_for=(r.kind, 1, 1)) for r in first.reproductions
    ]
    (found,) = first.reproductions
    assert found.minimal.calls > 0 and found.failure.cells != found.layout.cells == ((4, 0),)
    calls.clear()
    second = falsify(planner, budget=1000, iterations=20, seed=3, explore=True, confirm=3, examples=saved)
    assert [r.layout.cells for r in first.reproductions] == [((4, 0),)]
    assert [(r.failure.origin, r.layout.cells) for r in second.reproductions] == [("database", ((4, 0),))]
    assert "--- 1 of" not in failure_message(second)  # one failure, one block
    # the search met the layout the saved failure was shrunk from again, and did not shrink it again
    assert found.failure.cells in {record.cells for record in second.history}
    searched = Counter(record.cells for record in second.history)
    replayed = 1 + second.reproductions[0].confirmation.runs  # the replay, then its fresh seeds
    assert sum(calls.values()) == len(second.history) + replayed
    assert calls - searched == Counter({((4, 0),): replayed})


WRONG_ANSWER_NOTE = (
    "note: a wrong answer (collision) fails the test at any rate; min_fail_rate does not waive one: no seed of a "
    "correct planner gives it"
)
THROUGH = [(0.0, 50.0), (100.0, 50.0)]
"""The straight line: it collides when the middle row holds an obstacle."""


def rarely_wrong(wrong):
    """On about 10 % of seeds, when cell (4, 4) holds an obstacle: ``wrong``, else a path below it."""

    def planner(scenario):
        if scenario.matrix[4, 4] and random.random() < 0.1:
            return wrong
        return below(scenario)

    return planner


def test_min_fail_rate_waives_a_rare_long_path_but_never_a_rare_collision():
    """A seed may decide how long a path is, never whether it is valid (user trial 17: a rare
    collision of an edge-sampling planner was waived as seed luck)."""
    rare_long = falsify(rarely_wrong(LONG), budget=250, min_fail_rate=0.5, iterations=60)
    assert rare_long.passed and rare_long.waived and {r.kind for r in rare_long.waived} == {"budget"}
    rare_collision = falsify(rarely_wrong(THROUGH), budget=250, min_fail_rate=0.5, shrink_seeds=5)
    assert not rare_collision.passed and not rare_collision.waived
    reproduction = rare_collision.reproduction
    assert reproduction.kind == "collision" and reproduction.screening is None  # nothing to screen it against
    assert reproduction.minimal.cells == ((4, 4),)  # shrunk as a failure on 1 of the 5 shrink seeds
    assert reproduction.confirmation.rate < 0.5  # rare, as found
    assert WRONG_ANSWER_NOTE in failure_message(rare_collision)  # below min_fail_rate, and why it fails


def test_a_flaky_wrong_answer_is_not_told_to_set_min_fail_rate():
    result = falsify(one_lucky_seed_gives(THROUGH), budget=250)
    assert result.reproduction.kind == "collision" and result.reproduction.confirmation.flaky
    message = failure_message(result)
    assert "set min_fail_rate" not in message
    assert WRONG_ANSWER_NOTE in message
    assert not falsify(one_lucky_seed_gives(THROUGH), budget=250, min_fail_rate=0.5).passed


def one_lucky_seed_gives(wrong):
    """A planner that answers ``wrong`` for exactly one seed, the first it is given, when the
    middle row is not empty (so that the straight line collides)."""
    lucky = []

    def planner(scenario):
        lucky.append(lucky[0] if lucky else scenario.seed)
        return wrong if scenario.seed == lucky[0] and scenario.matrix[4].any() else below(scenario)

    return planner


def test_a_replayed_wrong_answer_fails_on_one_of_the_shrink_seeds():
    """A saved collision replayed with shrink_seeds=5 under min_fail_rate=0.5: one colliding seed
    of the five fails it (a long path would need three)."""
    seed = 12345
    for wrong, fails in ((THROUGH, True), (LONG, False)):

        def planner(scenario, wrong=wrong):
            return wrong if scenario.seed == seed else below(scenario)

        example = Example(((4, 4),), seed, "drt_example")
        result = falsify(planner, budget=250, examples=[example], min_fail_rate=0.5, shrink_seeds=5, iterations=5)
        [replay] = result.replays
        assert replay.failed is fails and [t.seed for t in replay.trials][0] == seed
        assert replay.kind == ("collision" if fails else "budget")  # 1 of 5 long paths: a verdict, not a failure


def test_with_seed_globals_off_the_unseeded_global_generators_are_named_first():
    """An RRT drawing from the global ``random`` (PythonRobotics') under seed_globals=False was told
    of np.random.default_rng(), the clock and threads, not of the generators left unseeded (user
    trial 16)."""

    def global_rrt_like(scenario):  # no path past (4, 4) for a third of the global generator's draws
        return None if scenario.matrix[4, 4] and random.random() < 0.3 else below(scenario)

    random.seed(7)
    seeded = failure_message(falsify(global_rrt_like, budget=250, confirm=5))
    assert "seed_globals=False" not in seeded  # seeded: its own seed fails again, nothing to warn of
    random.seed(7)
    result = falsify(global_rrt_like, budget=250, confirm=5, seed_globals=False, seed=3)
    assert not result.reproduction.confirmation.reproduced
    assert (
        "the planner draws from randomness its trial seed does not fix (with seed_globals=False, random and "
        "np.random are not seeded before a call; or an unseeded generator such as np.random.default_rng(), the "
        "clock, threads)" in failure_message(result)
    )


def test_a_layout_planned_with_shrink_seeds_names_the_seed_whose_path_failed():
    """The message named the base seed as the failing trial's, whose path passes; the failing path
    came from shrink seed 2 and no line named it (user trial 18)."""
    from pytest_drt.seeds import shrink_seed

    base = 1039209036
    culprit = shrink_seed(base, 2)

    def planner(scenario):  # over the budget with one seed only, on any layout
        return LONG if scenario.seed == culprit else below(scenario)

    example = Example((), base, "drt_example")
    result = falsify(planner, budget=250, examples=[example], shrink_seeds=3, iterations=3, confirm=3)
    [replay] = result.replays
    assert replay.failed and replay.lead_seed == culprit and replay.seed == base
    message = failure_message(result)
    assert f"failing trial (planner) {culprit}" in message and f"failing trial (planner) {base}" not in message
    assert f"budget with 1 of 3 shrink seeds (33 %, 95 % CI 1-91 %), this path with seed {culprit}" in message
    assert f"@pytest.mark.drt_example(obstacles=[], seed={base})" in message  # the line replays all three


def test_a_planner_that_says_what_its_seed_does_not_fix_is_named_first_in_the_warning():
    """OMPL's PRM was told of np.random.default_rng(), the clock and threads in general; the adapter
    knows its roadmap thread (user trials 14 and 18)."""

    class Threaded:
        drt_randomness = "its roadmap grows in a second thread"

        def __init__(self):
            self.calls = 0

        def __call__(self, scenario):  # no path on its first call only: its own seed then passes
            self.calls += 1
            return None if self.calls == 1 else below(scenario)

    result = falsify(Threaded(), budget=250, confirm=3)
    assert result.planner_randomness == "its roadmap grows in a second thread"
    assert not result.reproduction.confirmation.reproduced
    assert (
        "the planner draws from randomness its trial seed does not fix (its roadmap grows in a second thread; or an "
        "unseeded generator such as np.random.default_rng(), the clock, threads)" in failure_message(result)
    )
    from pytest_drt.outcome import campaign_data

    assert campaign_data(result)["planner_randomness"] == "its roadmap grows in a second thread"
