"""Sampling planners through pytest: seeded global generators, pasted regressions, waivers, replays."""

import re
import textwrap

import pytest
from helpers import counted_source, failure_text, planner_calls

pytestmark = pytest.mark.usefixtures("shared_planners")  # the test files below import tests/planners.py

RANDOM_PLANNER = """
import random

import pytest
from planners import below


def wanders(scenario):
    # draws only from Python's global generator: breaks the budget on some seeds when (4, 4) is blocked
    if scenario.matrix[4, 4] and random.random() < 0.4:
        return [(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (100.0, 50.0)]
    return below(scenario)

"""


def write(pytester, marker, extra="", body="drt_scenarios.check(wanders)"):
    source = RANDOM_PLANNER + textwrap.dedent(
        f"""
        {extra}
        @pytest.mark.drt({marker})
        def test_wanders(drt_scenarios):
            {body}
        """
    )
    pytester.makepyfile(test_wanders=source)


def test_a_planner_drawing_from_random_gives_the_same_message_and_its_regression_reproduces(pytester):
    write(pytester, "budget=250")

    def message():
        result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
        result.assert_outcomes(failed=1)
        return failure_text(result)

    first = message()
    assert first == message()
    assert "confirmation: fails in " in first
    regression = re.search(r"^regression \(paste above the test\): (.*)$", first, re.M).group(1)
    write(pytester, "budget=250", extra=regression)
    for _ in range(3):
        replayed = pytester.runpytest_subprocess("-p", "no:cacheprovider")
        replayed.assert_outcomes(failed=1)
        assert failure_text(replayed).startswith("A drt_example layout still breaks the planner")


def test_a_flaky_layout_is_waived_by_min_fail_rate_and_listed_in_the_summary(pytester):
    pytester.makepyfile(
        test_lucky="""
        import pytest
        from planners import below

        LUCKY = []

        def lucky(scenario):  # no path for exactly one seed: the first it is given
            LUCKY.append(LUCKY[0] if LUCKY else scenario.seed)
            return None if scenario.seed == LUCKY[0] else below(scenario)

        @pytest.mark.drt(budget=250, min_fail_rate=0.5, iterations=30)
        def test_lucky(drt_scenarios):
            result = drt_scenarios.check(lucky)
            assert result.passed and len(result.waived) == 1
        """
    )
    result = pytester.runpytest("--drt-no-db", "--junitxml=junit.xml")
    result.assert_outcomes(passed=1)
    text = result.stdout.str()
    assert "ok (1 waived)" in text
    line = (
        "waived: test_lucky.py::test_lucky: no_path in 0 of 20 fresh seeds (0 %, 95 % CI 0-17 %) < min_fail_rate"
        " 50 %: @pytest.mark.drt_example(obstacles=[("
    )
    assert line in text
    assert 'name="drt_waived" value="1"' in (pytester.path / "junit.xml").read_text()


def test_a_replayed_1_minimal_saved_failure_costs_one_call_plus_confirmation(pytester):
    write(pytester, "budget=250, confirm=7", body="drt_scenarios.check(counted)")
    pytester.makeconftest("")
    source = (pytester.path / "test_wanders.py").read_text()
    counted = counted_source("wanders")
    (pytester.path / "test_wanders.py").write_text(source.replace("\n@pytest.mark.drt", counted + "\n@pytest.mark.drt"))

    found = pytester.runpytest("-s")
    found.assert_outcomes(failed=1)
    assert "minimal: " in found.stdout.str() and "1-minimal" in found.stdout.str()
    assert planner_calls(found) > 1 + 7
    replayed = pytester.runpytest("-s")
    replayed.assert_outcomes(failed=1)
    text = replayed.stdout.str()
    assert "saved 1-minimal and failing the same way again with its seed: not shrunk again" in text
    assert planner_calls(replayed) == 1 + 7


@pytest.mark.parametrize(
    "marker, expected",
    [
        ("repeats=0", "@pytest.mark.drt(repeats=0) is not allowed: repeats must be a whole number >= 1"),
        ("aggregate='worst'", "aggregate must be 'max', 'mean', 'median' or a quantile in (0, 1)"),
        ("aggregate=1.0", "aggregate must be 'max', 'mean', 'median' or a quantile in (0, 1)"),
        ("fail_on=('explode',)", "fail_on must be a verdict kind or a non-empty list of them, from 'crash', 'timeout'"),
        ("fail_on=()", "fail_on must be a verdict kind or a non-empty list of them"),
        ("fail_on=('ok',)", "fail_on must be a verdict kind or a non-empty list of them"),
        ("seed_globals='yes'", "seed_globals must be True or False"),
        ("shrink_seeds=0", "shrink_seeds must be a whole number >= 1"),
        ("confirm=-1", "confirm must be a whole number >= 0"),
        ("min_fail_rate=1.5", "min_fail_rate must be a number in [0, 1]"),
        ("min_fail_rate=0.5, confirm=0", "min_fail_rate must be 0 when confirm=0"),
    ],
)
def test_bad_new_settings_are_usage_errors_naming_the_test(pytester, marker, expected):
    write(pytester, f"budget=250, {marker}")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "ERROR: test_wanders.py::test_wanders: " in result.stderr.str() and expected in result.stderr.str()


def test_the_new_settings_have_ini_twins(pytester):
    pytester.makeini(
        """
        [pytest]
        drt_fail_on = collision, error
        drt_repeats = 3
        drt_aggregate = 0.9
        drt_seed_globals = false
        drt_shrink_seeds = 2
        drt_confirm = 5
        drt_min_fail_rate = 0.1
        """
    )
    write(
        pytester,
        "budget=250, iterations=2",
        body="s = drt_scenarios.settings\n"
        "            assert (s.fail_on, s.repeats, s.aggregate) == (('error', 'collision'), 3, 0.9)\n"
        "            assert (s.seed_globals, s.shrink_seeds, s.confirm, s.min_fail_rate) == (False, 2, 5, 0.1)\n"
        "            drt_scenarios.check(wanders)",
    )
    pytester.runpytest().assert_outcomes(passed=1)


@pytest.mark.parametrize(
    "line, expected",
    [
        ("drt_repeats = many", "ini option drt_repeats = 'many' is not allowed: repeats must be a whole number >= 1"),
        ("drt_fail_on = explode", "ini option drt_fail_on = 'explode' is not allowed: fail_on must be a verdict kind"),
        ("drt_aggregate = 2", "ini option drt_aggregate = '2' is not allowed: aggregate must be 'max'"),
        ("drt_seed_globals = maybe", "ini option drt_seed_globals = 'maybe' is not allowed: seed_globals must be"),
    ],
)
def test_bad_ini_values_of_the_new_settings_are_usage_errors(pytester, line, expected):
    pytester.makeini(f"[pytest]\n{line}\n")
    write(pytester, "budget=250")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR and expected in result.stderr.str()


def test_a_passing_test_with_accepted_verdicts_says_so_in_the_summary(pytester, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # the summary as one table, whether or not CI is set
    pytester.makepyfile(
        test_gives_up="""
        import pytest
        from planners import below

        def gives_up(scenario):
            return None if scenario.matrix.sum() > 30 else below(scenario)

        @pytest.mark.drt(budget=250, iterations=30, fail_on=("collision", "error", "invalid", "endpoints", "bounds"))
        def test_gives_up(drt_scenarios):
            assert drt_scenarios.check(gives_up).accepted
        """
    )
    result = pytester.runpytest("--drt-no-db")
    result.assert_outcomes(passed=1)
    assert re.search(r"test_gives_up +30 +200.0 / 250 +ok \(\d+ no_path accepted\)", result.stdout.str())
