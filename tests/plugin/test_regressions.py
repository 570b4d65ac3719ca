"""drt_example markers and the failure database, as a user meets them: through pytest."""

import json
import re

import pytest
from helpers import counted_source, failure_text, planner_calls

from pytest_drt.database import FailureDatabase

EMPTY_MAPS_ARE_MEANT = ("-W", "ignore::pytest_drt.settings.DrtVacuousWarning")
"""These runs use initial=0 (empty maps) on purpose: only the database warnings count."""

pytestmark = pytest.mark.usefixtures("shared_planners")  # the test files below import tests/planners.py

PLANNER = """
import pytest
from planners import below, pair_planner
"""

TEST = """
@pytest.mark.drt(budget=1000, iterations=500{settings})
def test_pair(drt_scenarios):
    drt_scenarios.check(pair_planner)
"""


def write(pytester, markers="", settings="", body=TEST):
    pytester.makepyfile(test_pair=PLANNER + markers + body.format(settings=settings))


def regression_line(result):
    text = result.stdout.str()
    return re.search(r"regression \(paste above the test\): (@pytest\.mark\.drt_example\(.*\))", text).group(1)


def database(pytester):
    return FailureDatabase(pytester.path / ".pytest_cache" / "d" / "pytest-drt")


def test_a_pasted_drt_example_reproduces_the_failure(pytester):
    write(pytester)
    found = pytester.runpytest("--drt-no-db")
    found.assert_outcomes(failed=1)
    line = regression_line(found)
    assert re.fullmatch(r"@pytest\.mark\.drt_example\(obstacles=\[\(4, 4\), \(4, 5\)\], seed=\d+\)", line)
    write(pytester, markers="\n" + line, settings=", initial=0.0")  # empty maps: the search alone finds nothing
    replayed = pytester.runpytest("--drt-no-db")
    replayed.assert_outcomes(failed=1)
    text = replayed.stdout.str()
    assert "A drt_example layout still breaks the planner; the search did not run." in text
    assert "verdict: no_path at drt_example #1 (replayed before the search)" in text
    assert "minimal: 2 -> 2 obstacles (1-minimal" in text
    assert f"regression (already above the test: the drt_example that failed): {line}" in text  # not pasted twice
    assert "paste above the test" not in text


def test_examples_run_as_written_before_the_search(pytester):
    markers = """
@pytest.mark.drt_example(obstacles=[(0, 0)], seed=1)
@pytest.mark.drt_example(obstacles=[(4, 4), (4, 5), (0, 1)], seed=2)
@pytest.mark.drt_example(obstacles=[(4, 4), (4, 5)], seed=3)
"""
    write(pytester, markers=markers)
    result = pytester.runpytest("--drt-no-db")
    result.assert_outcomes(failed=1)
    text = result.stdout.str()
    assert "verdict: no_path at drt_example #2" in text  # the first one passes, the second fails
    assert "seeds: campaign" in text and "scenario (planner) 2" in text
    assert "minimal: 3 -> 2 obstacles" in text
    assert "regression (paste above the test): @pytest.mark.drt_example(obstacles=[(4, 4), (4, 5)], seed=2)" in text


def test_passing_examples_let_the_search_run(pytester):
    body = """
@pytest.mark.drt_example(obstacles=[(1, 1)], seed=5)
@pytest.mark.drt_example(obstacles=[])
@pytest.mark.drt(budget=1000, iterations=7)
def test_pair(drt_scenarios):
    result = drt_scenarios.check(below)
    assert [r.origin for r in result.replays] == ["drt_example", "drt_example"]
    assert result.replays[0].seed == 5 and len(result.history) == 7
"""
    write(pytester, body=body)
    pytester.runpytest("--drt-no-db", "--strict-markers").assert_outcomes(passed=1)


@pytest.mark.parametrize(
    "marker, expected",
    [
        ("obstacles=[(9, 0)]", "cell (9, 0) lies outside the 9 x 9 grid (rows 0-8, cols 0-8)"),
        ("obstacles=[(4, 0, 1)]", "drt_example takes obstacles=[(row, col), ...]"),
        ("obstacles=(4, 4)", "drt_example takes obstacles=[(row, col), ...]"),
        ("obstacles=[('4', 4)]", "drt_example takes obstacles=[(row, col), ...]"),
        ("obstacles=[(4, 4)], seed=-2", "and optionally seed=N (N >= 0)"),
        ("obstacles=[(4, 4)], sede=3", "(obstacles=[(4, 4)], sede=3) is not allowed: sede is not a keyword of"),
        ("seed=3", "drt_example takes obstacles="),
        ("[(4, 3)]", "drt_example([(4, 3)]) is not allowed: drt_example takes keywords only, obstacles="),  # trial 19
    ],
)
def test_bad_examples_are_usage_errors_naming_the_test(pytester, marker, expected):
    write(pytester, markers=f"\n@pytest.mark.drt_example({marker})")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    error = result.stderr.str()
    assert "ERROR: test_pair.py::test_pair: @pytest.mark.drt_example(" in error and expected in error
    assert "Traceback" not in error


def test_an_example_cell_that_never_holds_an_obstacle_is_a_usage_error(pytester):
    write(pytester, markers="\n@pytest.mark.drt_example(obstacles=[(1, 1)])", settings=", grid=(3, 3), start=(50, 50)")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "cell (1, 1) never holds an obstacle: its circle would cover the start or the goal" in result.stderr.str()


def test_drt_example_needs_a_drt_marker(pytester):
    pytester.makepyfile(
        """
        import pytest

        @pytest.mark.drt_example(obstacles=[(1, 1)])
        def test_lonely():
            pass
        """
    )
    result = pytester.runpytest("--strict-markers")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "test_lonely: @pytest.mark.drt_example needs a @pytest.mark.drt(budget=...) marker" in result.stderr.str()


def test_the_database_replays_a_saved_failure_first_and_drops_it_once_it_passes(pytester, monkeypatch):
    write(pytester)
    first = pytester.runpytest()
    first.assert_outcomes(failed=1)
    saved = database(pytester).load("test_pair.py::test_pair")
    assert [(entry.obstacles, entry.kind) for entry in saved] == [(((4, 4), (4, 5)), "no_path")]
    assert str(saved[0].seed) in regression_line(first)

    second = pytester.runpytest()
    second.assert_outcomes(failed=1)
    text = second.stdout.str()
    assert "A saved failure layout still breaks the planner; the search did not run." in text
    assert "verdict: no_path at saved failure #1 (replayed before the search)" in text
    rerun = next(line for line in second.stdout.lines if line.startswith("rerun: "))
    hint = "(it replays this saved failure from the failure database; elsewhere the regression line does)"
    assert rerun.endswith(hint)
    assert database(pytester).load("test_pair.py::test_pair") == saved

    monkeypatch.setenv("FIXED", "1")
    pytester.runpytest().assert_outcomes(passed=1)
    assert database(pytester).load("test_pair.py::test_pair") == []
    assert not database(pytester).path("test_pair.py::test_pair").exists()


def test_a_replayed_saved_failure_of_a_seed_blind_planner_is_confirmed_with_3_fresh_seeds(pytester):
    write(pytester, body=counted_source("pair_planner") + TEST.replace("check(pair_planner)", "check(counted)"))

    confirmed = (
        "confirmation: fails in 3 of 3 fresh seeds (100 %, 95 % CI 29-100 %); the same verdict, no_path, on 4 seeds"
        " (its own and 3 fresh): confirmation stops there (with no path to compare, the planner may still depend on"
        " its seed)"
    )
    found = pytester.runpytest("-s")
    found.assert_outcomes(failed=1)
    assert confirmed in found.stdout.str()
    replayed = pytester.runpytest("-s")
    replayed.assert_outcomes(failed=1)
    assert "saved 1-minimal and failing the same way again with its seed: not shrunk again" in replayed.stdout.str()
    assert confirmed in replayed.stdout.str()  # its replay stands for its own seed: 3 fresh ones, not 20
    assert planner_calls(replayed) == 1 + 3


def test_examples_come_before_saved_failures(pytester):
    write(pytester)
    pytester.runpytest().assert_outcomes(failed=1)
    write(pytester, markers="\n@pytest.mark.drt_example(obstacles=[(4, 4), (4, 5)], seed=9)")
    result = pytester.runpytest()
    assert "verdict: no_path at drt_example #1" in result.stdout.str()
    assert len(database(pytester).load("test_pair.py::test_pair")) == 1  # not replayed: kept


def test_no_database_options(pytester):
    write(pytester)
    pytester.runpytest("-p", "no:cacheprovider").assert_outcomes(failed=1)
    assert not (pytester.path / ".pytest_cache").exists()
    pytester.runpytest("--drt-no-db").assert_outcomes(failed=1)
    assert (pytester.path / ".pytest_cache").exists() and not database(pytester).directory.exists()


@pytest.mark.parametrize(
    "content, reason",
    [
        ("{not json", "not JSON"),
        ('{"format": "something else", "version": 1}', "not a 'pytest-drt failures' file of version 1 or 2"),
        (
            json.dumps({"format": "pytest-drt failures", "version": 1, "nodeid": "other.py::test", "failures": []}),
            "holds failures of 'other.py::test'",
        ),
        (
            json.dumps(
                {"format": "pytest-drt failures", "version": 1, "nodeid": "test_pair.py::test_pair", "failures": [7]}
            ),
            "a failure entry is malformed",
        ),
        ("[1, 2, 3]", "not a 'pytest-drt failures' file"),
    ],
)
def test_a_corrupted_or_foreign_entry_warns_naming_the_file_and_is_ignored(pytester, content, reason):
    write(pytester, settings=", initial=0.0")  # no obstacles: the search passes
    path = database(pytester).path("test_pair.py::test_pair")
    path.parent.mkdir(parents=True)
    path.write_text(content)
    result = pytester.runpytest("-W", "always", *EMPTY_MAPS_ARE_MEANT)
    result.assert_outcomes(passed=1, warnings=1)
    text = result.stdout.str()
    assert "DrtDatabaseWarning: pytest-drt failure database: ignored: " in text
    assert str(path) in text and reason in text


def test_a_saved_failure_for_another_grid_is_dropped_with_a_warning(pytester):
    write(pytester, settings=", initial=0.0")
    db = database(pytester)
    db.directory.mkdir(parents=True)
    entry = {"obstacles": [[4, 4]], "seed": 3, "kind": "no_path", "grid": [5, 5]}
    data = {"format": "pytest-drt failures", "version": 1, "nodeid": "test_pair.py::test_pair", "failures": [entry]}
    db.path("test_pair.py::test_pair").write_text(json.dumps(data))
    result = pytester.runpytest("-W", "always", *EMPTY_MAPS_ARE_MEANT)
    result.assert_outcomes(passed=1, warnings=1)
    assert "saved for a (5, 5) grid, the test now has (9, 9)" in result.stdout.str()
    assert not db.path("test_pair.py::test_pair").exists()


def test_xdist_workers_write_their_own_tests_files(pytester):
    pytest.importorskip("xdist")
    body = "".join(
        TEST.replace("test_pair(", f"test_pair_{k}(").replace("iterations=500", f"iterations=500, seed={k}")
        for k in range(4)
    )
    write(pytester, body=body)
    result = pytester.runpytest_subprocess("-n", "2")
    result.assert_outcomes(failed=4)
    db = database(pytester)
    for k in range(4):
        saved = db.load(f"test_pair.py::test_pair_{k}")
        assert [entry.obstacles for entry in saved] == [((4, 4), (4, 5))]
    assert sorted(p.name for p in db.directory.iterdir()) == sorted(
        db.path(f"test_pair.py::test_pair_{k}").name for k in range(4)
    )


def test_shrink_settings_come_from_marker_and_ini(pytester):
    pytester.makeini(
        """
        [pytest]
        drt_shrink_calls = 2
        """
    )
    write(pytester)
    result = pytester.runpytest("--drt-no-db")
    assert "shrinking stopped at shrink_calls=2 after 2 planner calls" in result.stdout.str()
    write(pytester, settings=", shrink=False")
    result = pytester.runpytest("--drt-no-db")
    assert "shrinking is off" in result.stdout.str()


def test_the_minimal_reproduction_and_message_are_the_same_in_two_processes(pytester):
    write(pytester, settings=", explore=True")

    def message():
        return failure_text(pytester.runpytest_subprocess("-p", "no:cacheprovider"))

    first = message()
    assert "regression (paste above the test): @pytest.mark.drt_example(obstacles=[(4, 4), (4, 5)]" in first
    assert first == message()


def test_a_pasted_regression_line_that_passes_says_so_in_the_summary(pytester):
    pytester.makepyfile(
        test_fixed="""
        import pytest
        from planners import below

        @pytest.mark.drt_example(obstacles=[(4, 4), (4, 5)], seed=7)
        @pytest.mark.drt(budget=1000, iterations=3)
        def test_fixed(drt_scenarios):
            drt_scenarios.check(below)
        """
    )
    result = pytester.runpytest("--drt-no-db")
    result.assert_outcomes(passed=1)
    result.stdout.fnmatch_lines(["replayed: test_fixed.py::test_fixed: 1 layout (drt_example): passes"])
