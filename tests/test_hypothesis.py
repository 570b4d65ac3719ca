"""pytest_drt.hypothesis: the Hypothesis strategies and strategy="hypothesis"."""

import gc
import math
import os
import random
import re
import subprocess
import sys
import textwrap
import threading
import time

import hypothesis
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument, NoSuchExample
from planners import below, straight

import pytest_drt.hypothesis as drt_hypothesis
from pytest_drt import Scenario, SettingsError, Workspace, falsify, make_settings
from pytest_drt.hypothesis import THREAD_NAME, TargetedSearch, length_score, obstacle_matrices, scenarios

B = 100 / 9
"""Cell size of the default 9 x 9 grid on the default 100 x 100 region."""

FIND = settings(phases=[hypothesis.Phase.generate, hypothesis.Phase.shrink], database=None)
"""What these tests' ``hypothesis.find`` calls run: generation and shrinking, without the explain
phase, which only words a failing test's report (it doubled the time of a find on 81 cells)."""


def find(strategy, condition, **changes):
    """``hypothesis.find`` under :data:`FIND` (and ``changes`` to it)."""
    return hypothesis.find(strategy, condition, settings=settings(FIND, **changes))


def outcomes(matrices, qualities):
    """What observe() reads of a batch's scenario records: each layout and its quality."""
    from types import SimpleNamespace

    return [SimpleNamespace(matrix=matrix, quality=quality) for matrix, quality in zip(matrices, qualities)]


def through_the_middle(scenario):
    """Along cell edges (never closer than B/2 > r to a centre) except straight through cell (4, 4):
    collides exactly when (4, 4) holds an obstacle; length about 122."""
    return [
        scenario.start,
        (0.0, 4 * B),
        (4 * B, 4 * B),
        (4 * B, 50.0),
        (5 * B, 50.0),
        (5 * B, 4 * B),
        (100.0, 4 * B),
        scenario.goal,
    ]


def search_threads():
    return [thread for thread in threading.enumerate() if thread.name.startswith(THREAD_NAME)]


def wait_for_no_search_thread(seconds=10.0):
    """The Hypothesis threads still alive after ``seconds`` (collecting garbage meanwhile)."""
    deadline = time.monotonic() + seconds
    while search_threads() and time.monotonic() < deadline:
        gc.collect()
        time.sleep(0.01)
    return search_threads()


@pytest.fixture(autouse=True)
def no_search_thread_left():
    assert wait_for_no_search_thread() == []
    yield
    assert wait_for_no_search_thread() == []


WORKSPACES = [
    {},
    {"grid": (3, 5)},
    {"grid": (12, 7), "region": (0, 0, 120, 80)},
    {"grid": (9, 9), "start": (50.0, 50.0), "goal": (5.0, 5.0)},  # start and goal on cell centres
    {"grid": (4, 4), "region": (10, 20), "start": (1.0, 2.5), "goal": (9.0, 17.5)},
    {"grid": (1, 2), "start": (25.0, 50.0), "goal": (75.0, 50.0)},  # no cell can hold an obstacle
]


def workspace_of(options):
    return Workspace.from_settings(make_settings(budget=math.inf, **options))


# --- obstacle_matrices -----------------------------------------------------------------------------


@pytest.mark.parametrize("options", WORKSPACES, ids=[str(options) for options in WORKSPACES])
def test_obstacle_matrices_never_put_an_obstacle_where_the_workspace_cannot_hold_one(options):
    workspace = workspace_of(options)
    seen = np.zeros(workspace.grid, dtype=bool)

    @settings(max_examples=300, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
    @given(obstacle_matrices(**options))
    def check(matrix):
        assert isinstance(matrix, np.ndarray) and matrix.dtype == bool and matrix.shape == workspace.grid
        assert not (matrix & ~workspace.can_hold).any()
        seen[...] |= matrix

    check()
    assert (seen == workspace.can_hold).all()  # and every cell that can hold one does, sometimes


def test_start_and_goal_cells_are_the_ones_left_free():
    workspace = workspace_of(WORKSPACES[3])
    assert not workspace.can_hold[4, 4] and not workspace.can_hold[0, 0]
    assert workspace.can_hold.sum() == 81 - 2
    assert workspace_of(WORKSPACES[5]).can_hold.sum() == 0
    assert find(obstacle_matrices(**WORKSPACES[5]), lambda m: True).shape == (1, 2)


def test_the_minimal_layout_is_empty_and_shrinking_removes_obstacles():
    empty = find(obstacle_matrices(), lambda m: True)
    assert empty.shape == (9, 9) and empty.dtype == bool and not empty.any()
    three = find(obstacle_matrices(), lambda m: m.sum() >= 3)
    assert three.sum() == 3
    on_row = find(obstacle_matrices(grid=(6, 6)), lambda m: m[2].sum() >= 2)
    assert on_row.sum() == 2 and on_row[2].sum() == 2


def test_a_workspace_or_settings_can_stand_for_the_keywords():
    workspace = workspace_of({"grid": (5, 6), "region": (60, 50)})
    for strategy in (
        obstacle_matrices(workspace=workspace),
        obstacle_matrices(workspace=make_settings(budget=1, grid=(5, 6), region=(60, 50))),
    ):
        assert find(strategy, lambda m: m.sum() >= 2).shape == (5, 6)
    with pytest.raises(InvalidArgument, match="either workspace= or grid=, not both"):
        obstacle_matrices((5, 6), workspace=workspace)
    with pytest.raises(InvalidArgument, match="workspace must be"):
        obstacle_matrices(workspace=(5, 6))


def test_max_obstacles_caps_the_layout_and_still_shrinks():
    @settings(max_examples=200, derandomize=True, database=None)
    @given(obstacle_matrices(max_obstacles=4))
    def check(matrix):
        assert matrix.sum() <= 4

    check()
    assert find(obstacle_matrices(max_obstacles=4), lambda m: m.sum() >= 4).sum() == 4
    assert not find(obstacle_matrices(max_obstacles=4), lambda m: True).any()
    with pytest.raises(NoSuchExample):
        find(obstacle_matrices(max_obstacles=2), lambda m: m.sum() >= 3, max_examples=100)
    assert not find(obstacle_matrices(max_obstacles=0), lambda m: True).any()
    for bad in (-1, 2.5, True, "3"):
        with pytest.raises(InvalidArgument, match="max_obstacles must be a whole number >= 0"):
            obstacle_matrices(max_obstacles=bad)


@pytest.mark.parametrize(
    "options",
    [{"grid": (0, 9)}, {"grid": (9,)}, {"region": (0, 100)}, {"start": (150, 50)}, {"goal": (50, -1)}],
    ids=str,
)
def test_bad_workspace_values_raise_the_campaigns_settings_error(options):
    with pytest.raises(SettingsError) as campaign:
        make_settings(budget=100, **options)
    for strategy in (obstacle_matrices, scenarios):
        with pytest.raises(SettingsError) as ours:
            strategy(**options)
        assert str(ours.value) == str(campaign.value)


# --- scenarios -------------------------------------------------------------------------------------


def test_scenarios_are_pytest_drt_scenarios_on_the_campaigns_workspace():
    options = {"grid": (6, 8), "region": (0, 0, 80, 60), "start": (1.0, 30.0), "goal": (79.0, 31.0)}
    workspace = workspace_of(options)

    @settings(max_examples=100, derandomize=True, database=None)
    @given(scenarios(**options))
    def check(scenario):
        assert isinstance(scenario, Scenario)
        assert scenario.workspace == workspace
        assert 1 <= scenario.seed <= 2**31 - 1
        assert not (scenario.matrix & ~workspace.can_hold).any()

    check()


def test_scenarios_shrink_to_an_empty_layout_and_seed_one():
    minimal = find(scenarios(), lambda s: True)
    assert minimal.cells == () and minimal.seed == 1
    two = find(scenarios(), lambda s: len(s.cells) >= 2 and s.seed > 1000)
    assert len(two.cells) == 2 and two.seed == 1001
    assert find(scenarios(seeds=7), lambda s: True).seed == 7
    assert find(scenarios(seeds=st.integers(40, 50)), lambda s: True).seed == 40
    with pytest.raises(InvalidArgument, match="seeds must be"):
        scenarios(seeds="1")


def test_a_users_given_test_of_a_planner_runs_and_shrinks_to_a_small_layout(pytester, shared_planners):
    pytester.makepyfile(
        test_planner=textwrap.dedent(
            """
            from hypothesis import given, settings
            from planners import below, straight

            from pytest_drt import judge
            from pytest_drt.hypothesis import obstacle_matrices, scenarios


            @settings(max_examples=50, database=None)
            @given(scenarios(grid=(9, 9)))
            def test_below_meets_its_budget(scenario):
                assert judge(below(scenario), scenario, budget=250).kind == "ok"


            @settings(max_examples=30, database=None)
            @given(obstacle_matrices(grid=(5, 5)))
            def test_matrices_are_layouts(matrix):
                assert matrix.shape == (5, 5)


            @settings(max_examples=100, database=None)
            @given(scenarios())
            def test_straight_never_collides(scenario):
                verdict = judge(straight(scenario), scenario, budget=250)
                assert verdict.kind == "ok", verdict.kind
            """
        )
    )
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(passed=2, failed=1)
    text = result.stdout.str()
    assert "AssertionError: collision" in text
    assert re.search(r"(Falsifying example|Failing test case): test_straight_never_collides\(", text)
    # shrunk to one obstacle on the straight line (row 4) and the smallest seed
    layouts = re.findall(r"\.matrix\(\s*(?:E\s+)?\[([^\]]*)\]", text)  # pytest prefixes the lines with "E"
    assert layouts and all(re.fullmatch(r"\(4, \d\)", layout.strip().rstrip(",")) for layout in layouts)
    assert re.search(r"seed=1\b", text)


# --- TargetedSearch --------------------------------------------------------------------------------


def drive(search, quality=lambda matrix: 1 / (100 + matrix.sum())):
    """Run ``search`` as a campaign would, with qualities from ``quality``; the matrices proposed."""
    proposed = []
    while batch := search.propose():
        assert len(batch) == 1
        proposed.append(batch[0])
        search.observe(outcomes(batch, [quality(batch[0])]))
    return proposed


def targeted(**options):
    chosen = make_settings(budget=200, strategy="hypothesis", **options)
    return TargetedSearch(chosen, Workspace.from_settings(chosen))


def test_same_settings_and_qualities_propose_the_same_matrices():
    first = drive(targeted(iterations=60, seed=5))
    second = drive(targeted(iterations=60, seed=5))
    other = drive(targeted(iterations=60, seed=6))
    assert len(first) == len(second) == len(other) == 60
    assert all((a == b).all() for a, b in zip(first, second))
    assert sum((a == b).all() for a, b in zip(first, other)) < 10
    workspace = workspace_of({})
    assert all(m.dtype == bool and m.shape == (9, 9) and not (m & ~workspace.can_hold).any() for m in first)


def test_the_target_score_steers_towards_longer_paths():
    # quality 1/(100 + obstacles): more obstacles, a longer path; without signal Hypothesis only explores
    steered = drive(targeted(iterations=200, seed=0))
    blind = drive(targeted(iterations=200, seed=0), quality=lambda matrix: None)
    assert len(steered) == len(blind) == 200
    assert np.mean([m.sum() for m in steered[-50:]]) > np.mean([m.sum() for m in blind[-50:]]) + 5


def test_length_score_is_the_path_length_failures_highest():
    assert length_score(1 / 150) == pytest.approx(150)
    assert length_score(0.0) == sys.float_info.max > length_score(1e-300)
    assert length_score(math.inf) == 0.0
    assert length_score(5e-324) == sys.float_info.max  # 1/Q overflows: still finite
    assert length_score(None) is None and length_score(math.nan) is None


def test_the_search_ends_when_hypothesis_has_run_its_examples():
    search = targeted(iterations=12)
    assert search.profile is None and search.name == "hypothesis"
    assert search.thread is None  # no thread before the first propose
    assert len(drive(search)) == 12
    assert not search.thread.is_alive()  # the 12th observe waited for it
    assert search.propose() == [] and search.propose() == []


def test_a_search_stops_early_when_the_layouts_run_out():
    # one cell can hold an obstacle: two layouts, whatever iterations says
    search = targeted(iterations=50, grid=(1, 3), start=(100 / 6, 50.0), goal=(250 / 3, 50.0))
    proposed = drive(search)
    assert sorted(int(m.sum()) for m in proposed) == [0, 1]
    assert not search.thread.is_alive()


def test_close_ends_the_thread_at_once_and_is_idempotent():
    search = targeted(iterations=100)
    batch = search.propose()
    search.observe(outcomes(batch, [0.01]))
    search.propose()  # Hypothesis now waits for this one's quality
    thread = search.thread
    assert thread.is_alive()
    search.close()
    assert not thread.is_alive()
    assert search.propose() == []
    search.close()
    TargetedSearch(make_settings(budget=1, strategy="hypothesis")).close()  # never started
    with targeted(iterations=100) as search:
        search.propose()
    assert not search.thread.is_alive()


def test_a_forgotten_search_ends_its_thread_when_collected():
    search = targeted(iterations=100)
    search.propose()
    thread = search.thread
    del search
    gc.collect()
    thread.join(10)
    assert not thread.is_alive()


def test_a_proposal_never_observed_counts_as_no_signal():
    search = targeted(iterations=5)
    proposals = [search.propose() for _ in range(5)]
    assert all(len(batch) == 1 for batch in proposals)
    search.observe(outcomes(proposals[-1], [None]))
    assert not search.thread.is_alive()
    assert search.propose() == []


def test_an_exception_in_the_hypothesis_thread_is_raised_by_propose(monkeypatch):
    def broken(quality):
        raise RuntimeError("broken score")

    monkeypatch.setattr(drt_hypothesis, "length_score", broken)
    search = targeted(iterations=20)
    batch = search.propose()
    search.observe(outcomes(batch, [0.01]))
    with pytest.raises(RuntimeError, match="broken score"):
        search.propose()
    assert not search.thread.is_alive()
    assert search.propose() == []


def test_an_exception_in_hypothesis_itself_is_raised_by_propose():
    search = targeted(iterations=20)
    search._matrices = st.integers().map(lambda n: 1 / 0)  # a strategy that cannot draw
    with pytest.raises(ZeroDivisionError):
        search.propose()
    assert not search.thread.is_alive()


def test_hypothesis_never_touches_the_global_generators_the_planner_draws_from():
    draws = []

    def planner(scenario):
        draws.append((random.random(), float(np.random.random())))
        return below(scenario)

    random.seed(5)
    np.random.seed(5)
    result = falsify(planner, budget=250, strategy="hypothesis", iterations=12, seed_globals=False)
    assert len(result.history) == 12
    python, numpy = random.Random(5), np.random.RandomState(5)
    assert draws == [(python.random(), float(numpy.random_sample())) for _ in range(12)]
    assert random.getstate() == python.getstate()  # nothing rewound or reseeded afterwards either
    assert float(np.random.random()) == float(numpy.random_sample())


def test_close_keeps_the_global_generators_as_they_were():
    random.seed(8)
    search = targeted(iterations=50)
    search.observe(outcomes(search.propose(), [0.01]))
    search.propose()
    state = random.getstate()
    search.close()
    assert random.getstate() == state


def test_the_thread_prints_nothing(capfd):
    search = targeted(iterations=10)
    drive(search)
    search = targeted(iterations=10)
    search.propose()
    search.close()
    out, err = capfd.readouterr()
    assert out == "" and err == ""


# --- falsify(strategy="hypothesis") -----------------------------------------------------------------


def test_falsify_with_hypothesis_finds_the_collision_and_shrinks_it():
    result = falsify(through_the_middle, budget=150, strategy="hypothesis", iterations=30, seed=1)
    assert result.failure is not None and result.failure.kind == "collision"
    assert result.failure.matrix[4, 4]
    assert result.minimal.cells == ((4, 4),)
    assert result.profile is None and result.settings.strategy == "hypothesis"
    assert len(result.history) == result.failure.iteration < 30  # stopped at the first failure


def test_falsify_with_hypothesis_judges_every_scenario_of_a_passing_planner():
    result = falsify(below, budget=250, strategy="hypothesis", iterations=30, seed=2)
    assert result.passed and len(result.history) == 30
    assert all(record.kind == "ok" and record.length == pytest.approx(200) for record in result.history)
    assert search_threads() == []  # the last observe waited for the thread


def test_falsify_with_hypothesis_keeps_the_oracle_budget_and_fail_on():
    result = falsify(below, budget=150, strategy="hypothesis", iterations=10, seed=2, explore=True)
    assert result.failure_counts == {"budget": 10}
    result = falsify(lambda s: None, budget=150, strategy="hypothesis", iterations=10, fail_on="collision")
    assert result.passed and result.accepted_counts == {"no_path": 10}  # no signal: target() not called


def history(result):
    return [(record.matrix.tobytes(), record.kind, record.length, record.trials[0].seed) for record in result.history]


def test_the_same_seed_gives_the_same_campaign():
    runs = [
        falsify(through_the_middle, budget=150, strategy="hypothesis", iterations=40, seed=9, explore=True)
        for _ in range(2)
    ]
    assert len(runs[0].history) == 40
    assert {"ok", "collision"} <= {record.kind for record in runs[0].history}
    assert history(runs[0]) == history(runs[1])
    other = falsify(through_the_middle, budget=150, strategy="hypothesis", iterations=40, seed=10, explore=True)
    assert history(other) != history(runs[0])


CAMPAIGN_DIGEST = """
import hashlib
from pytest_drt import falsify
def planner(scenario):
    return [scenario.start, scenario.goal]
result = falsify(
    planner, budget=150, strategy="hypothesis", iterations=40, seed=3, explore=True, shrink=False, confirm=0
)
print(hashlib.sha256(b"".join(record.matrix.tobytes() for record in result.history)).hexdigest())
"""


def test_the_same_seed_gives_the_same_layouts_in_every_process():
    digests = set()
    for hash_seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        done = subprocess.run([sys.executable, "-c", CAMPAIGN_DIGEST], capture_output=True, text=True, env=env)
        assert done.returncode == 0, done.stderr
        digests.add(done.stdout.strip())
    assert len(digests) == 1


def test_a_campaign_that_stops_early_leaves_no_thread():
    before = threading.active_count()
    result = falsify(straight, budget=150, strategy="hypothesis", iterations=50, seed=4)
    assert result.failure is not None and len(result.history) < 50
    assert wait_for_no_search_thread() == []
    assert threading.active_count() <= before


def test_a_campaign_whose_hypothesis_thread_fails_raises(monkeypatch):
    def broken(quality):
        raise RuntimeError("broken score")

    monkeypatch.setattr(drt_hypothesis, "length_score", broken)
    with pytest.raises(RuntimeError, match="broken score"):
        falsify(below, budget=250, strategy="hypothesis", iterations=10)


# --- Hypothesis stays optional ---------------------------------------------------------------------

HYPOTHESIS_MISSING = (
    "strategy 'hypothesis' needs hypothesis, which is not installed: pip install \"pytest-drt[hypothesis]\""
)
WITHOUT_HYPOTHESIS = """
import sys
sys.modules["hypothesis"] = None  # import hypothesis now raises ImportError
import pytest_drt
def straight(scenario):
    return [scenario.start, scenario.goal]
result = pytest_drt.falsify(straight, budget=150, iterations=3)
print("drt ran", len(result.history))
for attempt in (
    lambda: __import__("pytest_drt.hypothesis"),
    lambda: pytest_drt.falsify(straight, budget=150, strategy="hypothesis", iterations=3),
):
    try:
        attempt()
    except (ImportError, pytest_drt.SettingsError) as error:
        print(f"{type(error).__name__}: {error}")
    else:
        print("no error")
"""


def test_without_hypothesis_its_strategy_and_module_say_how_to_install_it():
    done = subprocess.run([sys.executable, "-c", WITHOUT_HYPOTHESIS], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("drt ran ")  # the rest of the package works
    assert len(lines) == 3
    assert lines[1].startswith("ImportError: ") and 'pip install "pytest-drt[hypothesis]"' in lines[1]
    # the strategy is refused with the settings, before the campaign runs (user trial 13: a traceback)
    assert lines[2].startswith("SettingsError: strategy='hypothesis' is not allowed: ")
    assert lines[2].endswith(HYPOTHESIS_MISSING)


IMPORTS = """
import sys
import pytest_drt
import pytest_drt.campaign
import pytest_drt.plugin
import pytest_drt.strategies
from pytest_drt import falsify
def straight(scenario):
    return [scenario.start, scenario.goal]
for strategy in ("drt", "random", "cem"):
    falsify(straight, budget=150, iterations=3, strategy=strategy)
print("hypothesis" in sys.modules)
"""


def test_importing_pytest_drt_does_not_import_hypothesis():
    done = subprocess.run([sys.executable, "-c", IMPORTS], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"


@pytest.mark.parametrize("strategy", ["drt", "hypothesis"])
def test_a_pytest_run_imports_hypothesis_only_for_its_strategy(pytester, shared_planners, strategy):
    pytester.makeconftest(
        """
        import sys

        def pytest_sessionfinish(session):
            with open("modules.txt", "w") as out:
                out.write(str("hypothesis" in sys.modules))
        """
    )
    pytester.makepyfile(
        test_planner=f"""
        import pytest
        from planners import below

        @pytest.mark.drt(budget=250, iterations=8, strategy={strategy!r})
        def test_below(drt_scenarios):
            result = drt_scenarios.check(below)
            assert len(result.history) == 8
        """
    )
    result = pytester.runpytest_subprocess("-p", "no:hypothesispytest", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=1)
    assert (pytester.path / "modules.txt").read_text() == str(strategy == "hypothesis")


def test_a_test_asking_for_hypothesis_without_it_is_a_usage_error_at_collection(pytester):
    pytester.makeconftest("import sys\nsys.modules['hypothesis'] = None\n")  # Hypothesis not installed
    pytester.makepyfile(
        test_targeted="""
        import pytest

        @pytest.mark.drt(budget=130, strategy="hypothesis")
        def test_targeted(drt_scenarios):
            drt_scenarios.check(lambda scenario: [scenario.start, scenario.goal])
        """
    )
    result = pytester.runpytest_subprocess("-p", "no:hypothesispytest", "--drt-no-db")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    error = result.stderr.str()
    assert "ERROR: test_targeted.py::test_targeted: @pytest.mark.drt(strategy='hypothesis') is not allowed" in error
    assert HYPOTHESIS_MISSING in error and "Traceback" not in error + result.stdout.str()
