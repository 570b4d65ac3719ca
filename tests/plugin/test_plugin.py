import subprocess
import sys
import textwrap

import pytest
from helpers import failure_text, share_planners

PLANNERS = """
import pytest
from planners import below, straight
"""


def write(pytester: pytest.Pytester, body: str, name: str = "test_planner") -> None:
    share_planners(pytester)
    pytester.makepyfile(**{name: PLANNERS + textwrap.dedent(body)})


def test_a_passing_planner_passes(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=250, iterations=15)
        def test_below(drt_scenarios):
            result = drt_scenarios.check(below)
            assert len(result.history) == 15 and result.passed
        """,
    )
    pytester.runpytest().assert_outcomes(passed=1)


def test_the_rerun_line_runs_from_where_pytest_was_run(pytester, monkeypatch):
    share_planners(pytester)
    pytester.makeini("[pytest]\n")  # the rootdir, above the tests' folder
    sub = pytester.mkpydir("sub")
    (sub / "test_voyage.py").write_text(
        PLANNERS
        + textwrap.dedent(
            """
        @pytest.mark.drt(budget=130)
        def test_straight(drt_scenarios):
            drt_scenarios.check(straight)
        """
        )
    )
    monkeypatch.chdir(sub)
    monkeypatch.syspath_prepend(pytester.path)  # planners.py, beside the ini
    text = pytester.runpytest("test_voyage.py").stdout.str()
    assert "rerun: pytest 'test_voyage.py::test_straight' --drt-seed=0" in text  # as pytest's FAILED line says it
    assert "FAILED test_voyage.py::test_straight" in text


def test_a_falsified_planner_fails_with_a_readable_message(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=130)
        def test_straight(drt_scenarios):
            drt_scenarios.check(straight)
        """,
    )
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    text = result.stdout.str()
    assert "verdict: collision at iteration 1 of 200" in text
    assert "path length 100.0000 <= budget 130" in text
    assert "rerun: pytest 'test_planner.py::test_straight' --drt-seed=0" in text
    assert "seeds: campaign " in text
    lines = result.stdout.lines
    top = next(i for i, line in enumerate(lines) if line.startswith("found: 9 x 9 cells"))
    rows = lines[top + 1 : top + 10]
    assert all(len(row.split(" ")) == 9 and set(row.split(" ")) <= set("#.SG") for row in rows)
    assert "Traceback" not in text and "plugin.py" not in text


def test_header_shows_the_base_seed(pytester):
    write(pytester, "def test_nothing(): pass")
    result = pytester.runpytest("--drt-seed=17")
    result.stdout.fnmatch_lines(["drt: base seed 17 (--drt-seed=17)"])


def campaign_seed(pytester, *args):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=250, iterations=2)
        def test_seed(drt_scenarios):
            print("SEED", drt_scenarios.check(below).seed)
        """,
    )
    result = pytester.runpytest("-s", *args)
    result.assert_outcomes(passed=1)
    return next(line.split("SEED ")[1].split()[0] for line in result.stdout.lines if "SEED" in line)


def test_campaign_seed_derives_from_base_seed_and_node_id(pytester):
    from pytest_drt.seeds import derive_seed

    assert campaign_seed(pytester) == str(derive_seed(0, "test_planner.py::test_seed"))
    assert campaign_seed(pytester, "--drt-seed=1") == str(derive_seed(1, "test_planner.py::test_seed"))


def test_a_marker_seed_is_used_as_given(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=250, iterations=2, seed=42)
        def test_seed(drt_scenarios):
            assert drt_scenarios.check(below).seed == 42
        """,
    )
    pytester.runpytest("--drt-seed=5").assert_outcomes(passed=1)


def test_the_failure_message_is_the_same_in_two_processes(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=130, explore=True, iterations=30)
        def test_straight(drt_scenarios):
            drt_scenarios.check(straight)
        """,
    )

    def message():
        return failure_text(pytester.runpytest_subprocess("-p", "no:cacheprovider"))

    first = message()
    assert "failing scenarios in 30" in first
    assert first == message()


@pytest.mark.parametrize(
    "marker, expected",
    [
        ("budget=0", "@pytest.mark.drt(budget=0) is not allowed: budget must be a number > 0"),
        ("budget=float('nan')", "@pytest.mark.drt(budget=nan) is not allowed: budget must be a number > 0"),
        ("budget='130'", "@pytest.mark.drt(budget='130') is not allowed: budget must be a number > 0"),
        ("budget=130, grid=(9, 0)", "@pytest.mark.drt(grid=(9, 0)) is not allowed: grid must be (rows, cols)"),
        ("budget=130, start=(-5, 50)", "start must be a point (x, y) inside the region [0, 100] x [0, 100]"),
        ("budget=130, initial=1.5", "@pytest.mark.drt(initial=1.5) is not allowed: initial must be a number in [0, 1]"),
        ("budget=130, iterations=0", "iterations must be a whole number >= 1"),
        ("budget=130, strategy='hill'", "strategy must be one of 'drt', 'random'"),
        ("budget=130, explore=1", "explore must be True or False"),
        (
            "budget=130, elite=0.1",
            "@pytest.mark.drt(elite=0.1) is not allowed: elite must be given only with strategy='cem'",
        ),
        ("budget=130, budgt=1", "@pytest.mark.drt(budgt=1) is not a setting: did you mean 'budget'?"),
        ("iterations=5", "@pytest.mark.drt needs budget=<the longest acceptable path length>"),
        ("130", "@pytest.mark.drt takes keywords only (e.g. budget=130), got (130,)"),
    ],
)
def test_bad_marker_input_is_a_usage_error_naming_the_test(pytester, marker, expected):
    write(
        pytester,
        f"""
        @pytest.mark.drt({marker})
        def test_bad(drt_scenarios):
            drt_scenarios.check(below)
        """,
    )
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    error = result.stderr.str()
    assert "ERROR: test_planner.py::test_bad: " in error and expected in error
    assert "Traceback" not in error + result.stdout.str()
    assert "INTERNALERROR" not in error + result.stdout.str()


def test_every_bad_test_is_reported_at_once(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=-1)
        def test_one(drt_scenarios):
            pass

        def test_two(drt_scenarios):
            pass
        """,
    )
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    error = result.stderr.str()
    assert "ERROR: test_planner.py::test_one: @pytest.mark.drt(budget=-1) is not allowed" in error
    assert (
        "ERROR: test_planner.py::test_two: the drt_scenarios fixture needs a @pytest.mark.drt(budget=...) marker"
        in error
    )  # each on its own ERROR: line


def test_a_deselected_bad_test_does_not_stop_the_selected_ones(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=-1)
        def test_bad(drt_scenarios):
            pass

        @pytest.mark.drt(budget=250, iterations=3)
        def test_good(drt_scenarios):
            drt_scenarios.check(below)
        """,
    )
    pytester.runpytest("-k", "good").assert_outcomes(passed=1)
    pytester.runpytest("-k", "good", "-n", "2").assert_outcomes(passed=1)
    result = pytester.runpytest("-n", "2")
    assert result.ret == pytest.ExitCode.USAGE_ERROR and "test_bad: @pytest.mark.drt(budget=-1)" in str(result.stderr)


def test_the_fixture_without_marker_is_a_clear_error_even_when_requested_late(pytester):
    write(
        pytester,
        """
        def test_late(request):
            request.getfixturevalue("drt_scenarios")
        """,
    )
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*test_late: the drt_scenarios fixture needs a @pytest.mark.drt(budget=...) marker*"])


def test_check_needs_a_callable(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=130)
        def test_wrong(drt_scenarios):
            drt_scenarios.check("RRT")
        """,
    )
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*drt_scenarios.check() needs a planner callable (scenario -> path), got 'RRT'*"])


def test_the_marker_is_registered_for_strict_markers(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=250, iterations=2)
        def test_below(drt_scenarios):
            drt_scenarios.check(below)
        """,
    )
    pytester.runpytest("--strict-markers").assert_outcomes(passed=1)
    result = pytester.runpytest("--markers")
    result.stdout.fnmatch_lines(["@pytest.mark.drt(budget=*"])


def test_help_lists_one_drt_group(pytester):
    result = pytester.runpytest("--help")
    result.stdout.fnmatch_lines(
        [
            "pytest-drt: Dynamic Random Testing of path planners:",
            "  --drt-seed=N*",
            "  --drt-iterations=N*",
        ]
    )
    text = result.stdout.str()
    for name in ("budget", "iterations", "grid", "region", "start", "goal", "strategy", "explore"):
        assert f"drt_{name} (string)" in text


def test_ini_gives_defaults_and_the_marker_wins(pytester):
    pytester.makeini(
        """
        [pytest]
        drt_budget = 250
        drt_iterations = 7
        drt_grid = 5x6
        """
    )
    write(
        pytester,
        """
        def test_from_ini(drt_scenarios):
            pass

        @pytest.mark.drt()
        def test_ini(drt_scenarios):
            result = drt_scenarios.check(below)
            assert (len(result.history), result.settings.grid, result.settings.budget) == (7, (5, 6), 250)

        @pytest.mark.drt(iterations=3, grid=(2, 2))
        def test_marker(drt_scenarios):
            result = drt_scenarios.check(below)
            assert (len(result.history), result.settings.grid) == (3, (2, 2))
        """,
    )
    result = pytester.runpytest()
    # test_from_ini has no marker: a usage error, ini defaults do not make a test a drt test
    assert result.ret == pytest.ExitCode.USAGE_ERROR and "test_from_ini: the drt_scenarios fixture needs" in str(
        result.stderr
    )
    result = pytester.runpytest("test_planner.py::test_ini", "test_planner.py::test_marker")
    result.assert_outcomes(passed=2)


def test_an_ini_strategy_parameter_applies_to_the_tests_whose_strategy_reads_it(pytester):
    pytester.makeini(
        """
        [pytest]
        drt_budget = 250
        drt_iterations = 3
        drt_batch = 4
        drt_delta = 0.2
        """
    )
    write(
        pytester,
        """
        @pytest.mark.drt()
        def test_drt(drt_scenarios):
            settings = drt_scenarios.check(below).settings
            assert (settings.batch, settings.delta) == (None, 0.2)

        @pytest.mark.drt(strategy="cem")
        def test_cem(drt_scenarios):
            settings = drt_scenarios.check(below).settings
            assert (settings.batch, settings.delta) == (4, 0.1)
        """,
    )
    pytester.runpytest().assert_outcomes(passed=2)
    write(
        pytester,
        """
        @pytest.mark.drt(strategy="cem", delta=0.3)
        def test_marked(drt_scenarios):
            drt_scenarios.check(below)
        """,
    )
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "@pytest.mark.drt(delta=0.3) is not allowed: delta must be given only with strategy='drt'" in str(
        result.stderr
    )


def test_a_bad_ini_value_names_the_ini_option(pytester):
    pytester.makeini(
        """
        [pytest]
        drt_grid = 9y9
        """
    )
    write(pytester, "def test_nothing(): pass")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "ini option drt_grid = '9y9' is not allowed: grid must be (rows, cols)" in result.stderr.str()


def test_drt_iterations_overrides_marker_and_ini(pytester):
    pytester.makeini(
        """
        [pytest]
        drt_iterations = 50
        """
    )
    write(
        pytester,
        """
        @pytest.mark.drt(budget=250, iterations=40)
        def test_below(drt_scenarios):
            assert len(drt_scenarios.check(below).history) == 4
        """,
    )
    pytester.runpytest("--drt-iterations=4").assert_outcomes(passed=1)


def test_bad_shrink_marker_and_ini_values_are_usage_errors(pytester):
    write(pytester, "@pytest.mark.drt(budget=250, shrink_calls=-3)\ndef test_bad(drt_scenarios):\n    pass\n")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "test_bad: @pytest.mark.drt(shrink_calls=-3) is not allowed: shrink_calls must be a whole number >= 0" in (
        result.stderr.str()
    )
    pytester.makeini("[pytest]\ndrt_shrink = maybe\n")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "ini option drt_shrink = 'maybe' is not allowed: shrink must be True or False" in result.stderr.str()


def test_an_unknown_comparison_is_a_usage_error(pytester):
    write(pytester, "def test_nothing(): pass")
    result = pytester.runpytest("--drt-compare=cem")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "argument --drt-compare: invalid choice: 'cem' (choose from 'random')" in result.stderr.str()


@pytest.mark.parametrize("option", ["--drt-seed=-1", "--drt-seed=x", "--drt-iterations=0"])
def test_bad_command_line_values(pytester, option):
    write(pytester, "def test_nothing(): pass")
    result = pytester.runpytest(option)
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    name = option.split("=")[0]
    assert f"{name} must be a whole number" in result.stderr.str()


def test_module_and_function_markers_merge(pytester):
    write(
        pytester,
        """
        pytestmark = pytest.mark.drt(grid=(3, 4), iterations=2)

        @pytest.mark.drt(budget=250, iterations=3)
        def test_merged(drt_scenarios):
            result = drt_scenarios.check(below)
            assert result.settings.grid == (3, 4) and len(result.history) == 3
        """,
    )
    pytester.runpytest().assert_outcomes(passed=1)


def test_a_parametrized_case_s_drt_marker_is_the_closest_of_all(pytester):
    write(
        pytester,
        """
        pytestmark = pytest.mark.drt(grid=(3, 4), iterations=2)
        CASES = [pytest.param(5, marks=pytest.mark.drt(iterations=5, seed=7), id="five"), pytest.param(3, id="three")]

        @pytest.mark.parametrize("wanted", CASES)
        @pytest.mark.drt(budget=250, iterations=3)
        def test_below(drt_scenarios, wanted):
            result = drt_scenarios.check(below)
            assert result.settings.grid == (3, 4) and len(result.history) == wanted

        @pytest.mark.drt(budget=250, iterations=3)
        @pytest.mark.parametrize("wanted", CASES)
        def test_above(drt_scenarios, wanted):
            result = drt_scenarios.check(below)
            assert len(result.history) == wanted and (result.settings.seed == 7) == (wanted == 5)
        """,
    )
    pytester.runpytest("--drt-no-db").assert_outcomes(passed=4)  # above or below parametrize, as pytest's marks go


def test_plugin_load_imports_no_numpy():
    code = "import sys, pytest_drt.plugin; print(sorted(m for m in ('numpy', 'shapely', 'ompl') if m in sys.modules))"
    output = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert output.strip() == "[]"


def test_ctrl_c_in_a_campaign_interrupts_pytest_and_says_how_far_it_got(pytester):
    write(
        pytester,
        """
        calls = []

        def interrupted(scenario):
            calls.append(1)
            if len(calls) == 3:
                raise KeyboardInterrupt
            return below(scenario)

        @pytest.mark.drt(budget=250)
        def test_interrupted(drt_scenarios):
            drt_scenarios.check(interrupted)
        """,
    )
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.INTERRUPTED
    result.stdout.fnmatch_lines(
        [  # not "(report, failure database)": a run may have neither on (user trial 17)
            "*CampaignInterrupted: the drt campaign was stopped after 2 scenarios; what it had found is kept (in this "
            "exception's result, and in the reports and failure database the run has on)*"
        ]
    )


def test_a_test_that_never_calls_check_fails_clearly(pytester):
    write(
        pytester,
        """
        @pytest.mark.drt(budget=250)
        def test_forgot(drt_scenarios):
            assert drt_scenarios.settings.budget == 250
        """,
    )
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    forgot = "test_planner.py::test_forgot requests the drt_scenarios fixture but never calls drt_scenarios.check"
    result.stdout.fnmatch_lines([f"*{forgot}(planner)*"])


def test_a_second_check_in_one_test_fails_clearly(pytester):
    """Two campaigns in one test shared its seed and saved failures: a failure of the second planner
    was replayed against the first on the next run, passed there and was dropped (user trial 17)."""
    write(
        pytester,
        """
        @pytest.mark.drt(budget=250, iterations=5)
        def test_two(drt_scenarios):
            drt_scenarios.check(below)
            drt_scenarios.check(below)
        """,
    )
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    text = result.stdout.str()
    assert (
        "test_planner.py::test_two: drt_scenarios.check() was already called in this test: a test runs one "
        "campaign (its seed, its saved failures and its summary row are the test's); check several planners "
        "with @pytest.mark.parametrize('planner', [...]) and one check(planner) each\n" in text
    )
    assert "Traceback" not in text
    assert "ok (the test failed outside the campaign)" in text  # its summary row: not a bare "ok" (user trial 18)
