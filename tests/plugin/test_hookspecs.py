"""What pytest-drt offers other plugins: the pytest_drt_campaign_finished hook, strategies
registered in a conftest or through the pytest_drt.strategies entry point group, and the
command-line, ini and marker texts generated from the settings registry."""

import sys
import textwrap

import pytest

from pytest_drt.settings import INI_SETTINGS, SETTINGS
from pytest_drt.strategy_registry import unregister_strategy


def test_campaign_finished_is_called_once_per_drt_test_with_its_result(shared_planners):
    shared_planners.makeconftest(
        """
        SEEN = []

        def pytest_drt_campaign_finished(item, result):
            SEEN.append((item.name, result.passed, len(result.history), result.failure and result.failure.kind))

        def pytest_sessionfinish(session):
            print("SEEN", sorted(SEEN))
        """
    )
    shared_planners.makepyfile(
        """
        import pytest
        from planners import below, straight

        @pytest.mark.drt(budget=250, iterations=5)
        def test_passes(drt_scenarios):
            drt_scenarios.check(below)

        @pytest.mark.drt(budget=150, iterations=30, confirm=0)
        def test_fails(drt_scenarios):
            drt_scenarios.check(below)

        def test_plain():
            pass
        """
    )
    result = shared_planners.runpytest("-s", "--drt-no-db", "--drt-compare=random")
    result.assert_outcomes(passed=2, failed=1)
    # one call each (the comparison campaign is not the test's), with the campaign's own result
    result.stdout.fnmatch_lines(["*SEEN [[]('test_fails', False, 1, 'budget'), ('test_passes', True, 5, None)[]]"])


def test_a_strategy_registered_in_a_conftest_is_a_marker_strategy(shared_planners):
    shared_planners.makeconftest(
        """
        import numpy as np
        from pytest_drt import register_strategy

        class Empty:
            '''Proposes the empty map, then stops.'''

            def __init__(self, settings, rng):
                self.grid = settings.grid
                self.done = False

            def propose(self):
                if self.done:
                    return []
                self.done = True
                return [np.zeros(self.grid, dtype=bool)]

            def observe(self, outcomes):
                print("OBSERVED", [(outcome.kind, round(outcome.length)) for outcome in outcomes])

        register_strategy("empty", Empty, title="Empty-map")
        """
    )
    shared_planners.makepyfile(
        test_empty="""
        import pytest
        from planners import below

        @pytest.mark.drt(budget=150, strategy="empty")
        def test_empty(drt_scenarios):
            drt_scenarios.check(below)
        """,
        test_typo="""
        import pytest
        from planners import below

        @pytest.mark.drt(budget=150, strategy="emty")
        def test_typo(drt_scenarios):
            drt_scenarios.check(below)
        """,
    )
    result = shared_planners.runpytest("--drt-no-db", "test_typo.py")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert (
        "test_typo.py::test_typo: @pytest.mark.drt(strategy='emty') is not allowed: did you mean 'empty'? "
        "strategy must be one of 'drt', 'random', 'cem', 'guided', 'hypothesis', 'empty'"
    ) in result.stderr.str()
    result = shared_planners.runpytest("-s", "--drt-no-db", "test_empty.py")
    result.assert_outcomes(failed=1)
    unregister_strategy("empty")  # registered in this process by the in-process run's conftest
    result.stdout.fnmatch_lines(
        ["*OBSERVED [[]('budget', 200)[]]*", "*Empty-map campaign falsified the planner after 1*"]
    )


def test_a_strategy_from_the_entry_point_group(pytester):
    """A package that declares ``[project.entry-points."pytest_drt.strategies"]`` makes its
    strategy known by name, without any import in the tests."""
    (pytester.path / "fullmap.py").write_text(
        textwrap.dedent(
            """
            import numpy as np

            class Full:
                parameters = ("initial",)
                title = "Full-map"

                def __init__(self, settings, rng):
                    self.grid, self.left = settings.grid, 2

                def propose(self):
                    self.left -= 1
                    return [np.ones(self.grid, dtype=bool)] if self.left >= 0 else []

                def observe(self, outcomes):
                    pass
            """
        )
    )
    info = pytester.path / "fullmap-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fullmap\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[pytest_drt.strategies]\nfull = fullmap:Full\n")
    pytester.makepyfile(
        """
        import pytest

        @pytest.mark.drt(budget=1000, strategy="full", initial=0.9, iterations=5, clearance=10)
        def test_full(drt_scenarios):
            result = drt_scenarios.check(lambda s: [s.start, (s.start[0], 0), (s.goal[0], 0), s.goal])
            # two full maps, less the cells whose circles would come within 10 of the start or the goal
            assert [r.obstacle_count for r in result.history] == [75, 75]
        """
    )
    result = pytester.runpytest_subprocess("--drt-no-db", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=1)


def test_help_lists_every_settings_twin_with_the_registrys_words(pytester):
    text = " ".join(pytester.runpytest("--help").stdout.str().split())  # argparse wraps the lines
    for entry in SETTINGS.values():
        if entry.option:
            assert f"{entry.option}" in text and entry.help.split(";")[0] in text, entry.name
    for name in INI_SETTINGS:
        assert f"drt_{name} (string):" in text or f"drt_{name} (string)" in text, name
    assert "default 'drt'" in text  # ini drt_strategy's help carries its default


def test_markers_name_every_drt_keyword(pytester):
    text = pytester.runpytest("--markers").stdout.str()
    line = next(line for line in text.splitlines() if line.startswith("@pytest.mark.drt("))
    for name in SETTINGS:
        assert f"{name}=" in line, name


def test_the_plugin_leaves_nothing_heavy_imported(pytester):
    """pytest --help in a repository without drt tests stays fast: the plugin loads no numpy."""
    code = "import sys, pytest_drt.plugin; print(sorted(m for m in ('numpy', 'shapely', 'ompl') if m in sys.modules))"
    import subprocess

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_robot_radius_and_ratio_from_the_command_line_and_ini(shared_planners):
    shared_planners.makeini("[pytest]\ndrt_ratio = 1.5\n")
    shared_planners.makepyfile(
        """
        import pytest
        from planners import below

        @pytest.mark.drt(iterations=3, confirm=0)
        def test_below(drt_scenarios):
            drt_scenarios.check(below)
        """
    )
    result = shared_planners.runpytest("--drt-no-db", "--drt-robot-radius=0.5")
    result.assert_outcomes(failed=1)  # 200 against an optimum of about 101: suboptimal under ratio 1.5
    text = result.stdout.str()
    assert "verdict: suboptimal at iteration 1" in text and "> 1.5 x optimum" in text
    assert "--drt-robot-radius=0.5" in text  # the rerun command repeats it
    bad = shared_planners.runpytest("--drt-no-db", "--drt-robot-radius=-1")
    assert "--drt-robot-radius=-1 is not allowed: robot_radius must be a number >= 0" in bad.stderr.str()
