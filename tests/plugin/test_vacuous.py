"""Campaigns that cannot find anything say so, and the new settings reject bad values clearly."""

import math
from dataclasses import replace
from pathlib import Path

import pytest
from planners import below, straight

from pytest_drt import DrtVacuousWarning, falsify, make_settings
from pytest_drt.settings import vacuous_reasons


@pytest.mark.parametrize(
    "settings, reason",
    [
        ({"initial": 0.0}, "initial=0: every map starts empty"),
        ({"start": (50, 50), "goal": (50, 50)}, "start == goal == (50.0, 50.0): every path is a point"),
        ({"budget": 80}, "budget=80 is below the straight-line distance 100 from start to goal"),
        ({"delta": 0.0, "delta_prime": 0.0}, "delta = delta_prime = 0: the DRT profile never moves"),
        ({"fail_on": ("crash", "collision")}, "fail_on names crash, which only a planner call in a worker process"),
        (
            {"grid": (2, 2)},
            "no layout can block the straight line from start (0.0, 50.0) to goal (100.0, 50.0): it stays clear of "
            "every circle even with every cell occupied",
        ),
    ],
)
def test_a_vacuous_campaign_warns_why(settings, reason):
    options = {"budget": 250, "iterations": 3, **settings}
    prefix = "" if reason.startswith("no layout") else "this campaign tests nothing useful: "  # it may find others
    with pytest.warns(
        DrtVacuousWarning, match="pytest-drt: " + prefix + reason.replace("(", r"\(").replace(")", r"\)")
    ) as caught:
        falsify(below, **options)
    assert {warning.filename for warning in caught} == {__file__}  # the line that called falsify


def test_a_sound_campaign_does_not_warn(recwarn):
    falsify(below, budget=250, iterations=3)
    falsify(below, budget=80, iterations=3, fail_on=("collision",))  # the budget is not judged
    falsify(below, budget=250, iterations=3, fail_on=("crash", "collision"), isolate=True)  # crash can happen
    assert not [w for w in recwarn if issubclass(w.category, DrtVacuousWarning)]
    # zero steps are DRT's only (as in a random comparison beside a zero-step DRT campaign)
    assert not vacuous_reasons(replace(make_settings(budget=250, delta=0.0, delta_prime=0.0), strategy="random"))


def test_a_vacuous_pytest_test_warns_in_the_session(pytester, shared_planners):
    pytester.makepyfile(
        test_empty="""
        import pytest
        from planners import below

        @pytest.mark.drt(budget=250, iterations=3, initial=0.0)
        def test_empty(drt_scenarios):
            drt_scenarios.check(below)
        """
    )
    result = pytester.runpytest_subprocess("--drt-no-db")  # inline runs share this session's filters
    result.assert_outcomes(passed=1, warnings=1)
    assert "DrtVacuousWarning: pytest-drt: this campaign tests nothing useful: initial=0" in result.stdout.str()
    result.stdout.fnmatch_lines(["*test_empty.py:4: DrtVacuousWarning*"])  # the test's line, not the plugin's


def test_a_memory_error_in_the_planner_is_an_error():
    def greedy(scenario):
        raise MemoryError("the planner's own")

    assert falsify(greedy, budget=250, iterations=2).failure.kind == "error"


def test_a_memory_error_judging_an_answer_names_the_scenario(monkeypatch):
    from pytest_drt import verdicts

    def exhausted(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(verdicts, "examine", exhausted)
    with pytest.raises(MemoryError, match=r"pytest-drt ran out of memory judging the answer to Scenario\(9x9 grid, "):
        falsify(straight, budget=250, iterations=2)


@pytest.mark.parametrize(
    "marker, expected",
    [
        ("isolate=1", "@pytest.mark.drt(isolate=1) is not allowed: isolate must be True or False"),
        ("timeout=0", "timeout must be a number of seconds > 0 (per planner call: past it, the verdict is timeout"),
        ("timeout='5'", "timeout must be a number of seconds > 0"),
        ("max_time=-1", "max_time must be a number of seconds > 0 (per campaign"),
        ("max_saved=2.5", "max_saved must be a whole number >= 0 (saved failures replayed per test, newest first)"),
    ],
)
def test_bad_isolation_settings_are_usage_errors_naming_the_test(pytester, marker, expected):
    pytester.makepyfile(
        test_bad=f"""
        import pytest

        @pytest.mark.drt(budget=250, {marker})
        def test_bad(drt_scenarios):
            drt_scenarios.check(lambda s: None)
        """
    )
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "ERROR: test_bad.py::test_bad: " in result.stderr.str() and expected in result.stderr.str()


@pytest.mark.parametrize(
    "args, expected",
    [
        (["--drt-timeout=0"], "--drt-timeout=0 is not allowed: timeout must be a number of seconds > 0"),
        (["--drt-timeout=soon"], "--drt-timeout=soon is not allowed: timeout must be a number of seconds > 0"),
        (["--drt-max-time=0"], "--drt-max-time=0 is not allowed: max_time must be a number of seconds > 0"),
        (["--drt-workers=0"], "--drt-workers=0 is not allowed: workers must be a whole number >= 1 or 'auto'"),
    ],
)
def test_bad_command_line_values_are_errors(pytester, args, expected):
    result = pytester.runpytest(*args)
    assert result.ret == pytest.ExitCode.USAGE_ERROR and expected in result.stderr.str()


def test_the_base_seed_has_an_ini_twin(pytester):
    pytester.makeini("[pytest]\ndrt_seed = 17\n")
    pytester.makepyfile(test_nothing="def test_nothing(): pass")
    result = pytester.runpytest()
    result.stdout.fnmatch_lines(["drt: base seed 17 (ini drt_seed = 17)"])  # not as if given on the command line
    assert "drt: base seed 3 (--drt-seed=3)" in pytester.runpytest("--drt-seed=3").stdout.str()  # the command line wins
    pytester.makeini("[pytest]\ndrt_seed = -2\n")
    bad = pytester.runpytest()
    assert bad.ret == pytest.ExitCode.USAGE_ERROR
    assert "ini option drt_seed = '-2' is not allowed: the base seed must be a whole number >= 0" in bad.stderr.str()


def test_the_isolation_settings_have_ini_twins(pytester, shared_planners):
    pytester.makeini("[pytest]\ndrt_isolate = true\ndrt_timeout = 2.5\ndrt_max_time = 60\ndrt_max_saved = 3\n")
    pytester.makepyfile(
        test_ini="""
        import pytest
        from planners import below

        @pytest.mark.drt(budget=250, iterations=2)
        def test_ini(drt_scenarios):
            s = drt_scenarios.settings
            assert (s.isolate, s.timeout, s.max_time, s.max_saved) == (True, 2.5, 60.0, 3)
            drt_scenarios.check(below)
        """
    )
    pytester.runpytest().assert_outcomes(passed=1)
    assert math.isinf(falsify(below, budget=250, iterations=1).settings.timeout)


def test_the_ini_example_in_settings_md_is_valid_and_not_vacuous(pytester, shared_planners):
    text = (Path(__file__).resolve().parents[2] / "docs" / "settings.md").read_text()
    block = text.split("```ini\n", 1)[1].split("```", 1)[0]
    pytester.makeini(block)
    pytester.makepyfile(
        test_ini="""
        import pytest
        from planners import straight

        @pytest.mark.drt()
        def test_straight(drt_scenarios):
            drt_scenarios.check(straight)
        """
    )
    result = pytester.runpytest_subprocess("--drt-no-db", "--drt-iterations=2", "-p", "no:cacheprovider")
    result.assert_outcomes(failed=1, warnings=0)  # the straight line collides: the layouts can block it
    assert "collision" in result.stdout.str() and "DrtVacuousWarning" not in result.stdout.str()
