import importlib.metadata
import pickle
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("ompl")

from pytest_drt import Workspace, falsify, judge, make_settings  # noqa: E402
from pytest_drt import ompl as drt_ompl  # noqa: E402

SPACE = Workspace.from_settings(make_settings(budget=1000))


def random_scenario(seed, density=0.5):
    return SPACE.scenario(np.random.default_rng(seed).random(SPACE.grid) < density, seed + 1)


def square_space():
    """OMPL's 2-D state space over the default region [0, 100] x [0, 100]."""
    from ompl import base

    space = base.RealVectorStateSpace(2)
    bounds = base.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(100.0)
    space.setBounds(bounds)
    return space


def test_the_bindings_are_ompl_2_0():
    assert importlib.metadata.version("ompl").startswith("2.0.")


def test_a_validity_checker_must_return_a_python_bool():
    """Why the adapter's checker returns bool: the bindings reject numpy.bool_ inside solve."""
    from ompl import geometric

    space = square_space()
    setup = geometric.SimpleSetup(space)
    setup.setStateValidityChecker(lambda state: np.bool_(True))
    start, goal = space.allocState(), space.allocState()
    start[0], start[1], goal[0], goal[1] = 0.0, 50.0, 100.0, 50.0
    setup.setStartAndGoalStates(start, goal)
    with pytest.raises(RuntimeError, match="bad_cast"):
        setup.solve(0.1)
    assert type(random_scenario(0).is_free(50.0, 50.0)) is bool


@pytest.mark.parametrize("name", ["RRT", "RRTConnect", "KPIECE1", "BKPIECE1", "LBKPIECE1", "FMT", "BFMT"])
def test_the_same_scenario_gives_the_same_path(name):
    planner = drt_ompl.planner(name)
    scenario = random_scenario(3)
    first = planner(scenario)
    assert first is not None and judge(first, scenario, 1000).kind == "ok"
    assert all(planner(scenario) == first for _ in range(3))
    other_seed = SPACE.scenario(scenario.matrix, scenario.seed + 1)
    assert planner(other_seed) != first


def test_no_exact_solution_gives_none():
    full = SPACE.scenario(np.ones(SPACE.grid, dtype=bool), 5)
    assert drt_ompl.planner("RRT", time_limit=1e-5)(full) is None


def test_parameters_reach_the_planner():
    scenario = random_scenario(4, density=0.0)
    steps = np.diff(np.array(drt_ompl.planner("RRT", range=2.0)(scenario)), axis=0)
    assert np.hypot(*steps.T).max() <= 2.0 + 1e-9 and len(steps) >= 50
    # goal_bias=1 always samples the goal: on an empty map the first extension reaches it
    assert drt_ompl.planner("RRT", range=200.0, goal_bias=1.0)(scenario) == [(0.0, 50.0), (100.0, 50.0)]


def test_simplify_shortens_the_same_raw_path():
    for seed in range(5):
        scenario = random_scenario(seed)
        raw = judge(drt_ompl.planner("RRT")(scenario), scenario, 1000)
        simplified = judge(drt_ompl.planner("RRT", simplify=True)(scenario), scenario, 1000)
        assert simplified.kind == "ok" and simplified.length <= raw.length + 1e-9


def test_the_planner_pickles_and_reads_well():
    planner = drt_ompl.planner("RRTConnect", time_limit=0.5, simplify=True, range=5.0)
    assert repr(planner) == "ompl.planner('RRTConnect', time_limit=0.5, simplify=True, range=5.0)"
    scenario = random_scenario(8)
    assert pickle.loads(pickle.dumps(planner))(scenario) == planner(scenario)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: drt_ompl.planner("RRTT"), "unknown OMPL planner 'RRTT': the geometric planners are BFMT, BITstar"),
        (
            lambda: drt_ompl.planner("RRT", rang=3.0),
            "RRT has no parameter 'rang' (no setRang); its setters take: goal_bias",
        ),
        (lambda: drt_ompl.planner("RRT", range="far"), "bad parameter for OMPL planner RRT"),
        (
            lambda: drt_ompl.planner("RRT", rnage=5.0),
            "RRT has no parameter 'rnage' (no setRnage); its setters take: goal_bias, intermediate_states, range",
        ),  # the adapter's own setters (name, problem_definition) are not offered
        (
            lambda: drt_ompl.planner("RRT", problem_definition=None),
            "RRT's problem_definition is not a parameter: the adapter sets it (the start, the goal and the space",
        ),
        (lambda: drt_ompl.planner("RRT", time_limit=0), "time_limit must be a number of seconds > 0"),
        (lambda: drt_ompl.planner("RRT", simplify="yes"), "simplify must be True or False"),
    ],
)
def test_bad_arguments_fail_in_planner_itself(call, message):
    with pytest.raises(ValueError) as caught:
        call()
    assert message in str(caught.value)


def test_every_listed_planner_is_an_ompl_planner():
    names = drt_ompl.planner_names()
    assert {"RRT", "RRTConnect", "RRTstar", "PRM", "BITstar"} <= set(names)


def test_missing_ompl_gives_the_install_command(monkeypatch):
    monkeypatch.setitem(sys.modules, "ompl", None)
    monkeypatch.setattr(drt_ompl, "_loaded", {})
    with pytest.raises(ImportError, match=r'pip install "pytest-drt\[ompl\]"'):
        drt_ompl.planner("RRT")


@pytest.mark.parametrize(
    "name, options, maps",
    [
        ("RRT", {}, 300),
        ("RRTConnect", {}, 150),
        ("PRM", {}, 100),
        ("KPIECE1", {}, 100),
        ("RRT", {"simplify": True}, 100),
    ],
)
def test_the_adapter_never_earns_a_false_collision(name, options, maps):
    """OMPL's default motion validator samples motions; on these maps it lets about 1 in 15 paths
    clip a circle. The adapter's exact validator must give none."""
    result = falsify(drt_ompl.planner(name, **options), budget=float("inf"), iterations=maps, explore=True, initial=0.6)
    assert len(result.history) == maps
    assert result.failure_counts == {}


def test_other_grids_and_regions_stay_exact():
    planner = drt_ompl.planner("RRT")
    for grid, region in (((4, 7), (0, 0, 70, 40)), ((15, 15), (100, 100)), ((6, 3), (-10, -10, 20, 50))):
        result = falsify(planner, budget=float("inf"), iterations=40, explore=True, grid=grid, region=region)
        assert result.failure_counts == {}, (grid, region)


LEAKY = """
from ompl import base, geometric

def solved_planner():
    space = base.RealVectorStateSpace(2)
    bounds = base.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    setup = geometric.SimpleSetup(space)
    setup.setStateValidityChecker(lambda state: True)
    start, goal = space.allocState(), space.allocState()
    start[0], start[1], goal[0], goal[1] = 0.0, 0.0, 1.0, 1.0
    setup.setStartAndGoalStates(start, goal)
    planner = geometric.RRT(setup.getSpaceInformation())
    setup.setPlanner(planner)
    setup.solve(0.1)
    return planner

KEPT = solved_planner()  # alive at exit: nanobind reports it and its types as leaked
"""


@pytest.mark.parametrize(
    "extra, leaks", [("", True), ("import pytest_drt.ompl\npytest_drt.ompl.planner('RRT')", False)]
)
def test_the_adapter_hides_the_leak_report(tmp_path, extra, leaks):
    script = tmp_path / "leaky.py"
    script.write_text(LEAKY + extra)
    stderr = subprocess.run([sys.executable, str(script)], capture_output=True, text=True).stderr
    assert ("nanobind: leaked" in stderr) is leaks


@pytest.mark.parametrize("plugin, leaks", [((), False), (("-p", "no:drt"), True)])
def test_pytest_users_never_see_the_leak_report(pytester, plugin, leaks):
    """Even from a user's own OMPL planner: the plugin hides the report whenever OMPL was loaded."""
    pytester.makepyfile(
        own_planner=LEAKY, test_own_planner="from own_planner import KEPT\n\ndef test_kept():\n    assert KEPT\n"
    )
    result = pytester.runpytest_subprocess(*plugin)
    result.assert_outcomes(passed=1)
    assert ("nanobind: leaked" in result.stderr.str()) is leaks


def test_a_pytest_run_with_the_adapter_prints_no_leak_report(pytester):
    pytester.makepyfile(
        """
        import pytest
        from pytest_drt import ompl
        RRT = ompl.planner("RRT")

        @pytest.mark.drt(budget=1000, iterations=5)
        def test_rrt(drt_scenarios):
            drt_scenarios.check(RRT)
        """
    )
    result = pytester.runpytest_subprocess()
    result.assert_outcomes(passed=1)
    assert "nanobind" not in result.stderr.str() + result.stdout.str()


RAW_SOLVE = """
import sys
import numpy as np
from pytest_drt import Workspace, make_settings
from pytest_drt import ompl as drt_ompl
drt_ompl.REFUSED.clear()
space = Workspace.from_settings(make_settings(budget=1000))
chosen = drt_ompl.OmplPlanner(sys.argv[1], 0.2, False, {})
print(chosen(space.scenario(np.zeros(space.grid, dtype=bool), 1)), flush=True)
"""


MISBEHAVIOUR = {
    "AORRTC": "killed by a signal, or a path from the goal to the goal",
    "SORRTstar": "never returns",
}


@pytest.mark.parametrize("name", sorted(drt_ompl.REFUSED))
def test_refused_planners_are_refused_and_still_misbehave(tmp_path, name):
    """If this starts failing, OMPL fixed the planner: lift the refusal."""
    assert set(MISBEHAVIOUR) == set(drt_ompl.REFUSED)
    with pytest.raises(ValueError, match=f"OMPL planner '{name}' is not supported: in the ompl 2.0.1 bindings"):
        drt_ompl.planner(name)
    assert name not in drt_ompl.planner_names()
    script = tmp_path / "raw.py"
    script.write_text(RAW_SOLVE)
    try:
        done = subprocess.run([sys.executable, str(script), name], capture_output=True, text=True, timeout=5)
    except subprocess.TimeoutExpired:
        assert MISBEHAVIOUR[name] == "never returns", f"{name} hung: not the misbehaviour it is refused for"
        return
    assert MISBEHAVIOUR[name] != "never returns", f"{name} returned ({done.returncode}, {done.stdout!r}): lift it"
    assert done.returncode < 0 or done.stdout.startswith("[(100.0, 50.0), (100.0, 50.0)]")


def test_the_docs_list_every_planner_the_adapter_accepts():
    from pathlib import Path

    docs = " ".join((Path(__file__).resolve().parent.parent / "docs" / "planners.md").read_text().split())
    names = drt_ompl.planner_names()
    assert f"any of the {len(names)} geometric planners these bindings offer ({', '.join(names[:2])}," in docs
    assert all(name in docs for name in names)


def test_the_docs_recipe_for_an_exact_motion_validator_of_ones_own_works():
    import re
    from pathlib import Path

    from ompl import base, geometric

    text = (Path(__file__).resolve().parent.parent / "docs" / "planners.md").read_text()
    recipe = next(block for block in re.findall(r"```python\n(.*?)```", text, re.S) if "class ExactMotion" in block)
    namespace: dict = {}
    exec(recipe.split("# after setup")[0], namespace)  # the class; the lines after it need a setup
    space = square_space()
    setup = geometric.SimpleSetup(space)
    scenario = random_scenario(7, density=0.7)
    information = setup.getSpaceInformation()
    validator = namespace["ExactMotion"](information, scenario)
    information.setMotionValidator(validator)  # the recipe's last line
    s1, s2 = space.allocState(), space.allocState()
    for x1, y1, x2, y2 in (np.random.default_rng(7).random((500, 4)) * 100).tolist():
        s1[0], s1[1], s2[0], s2[1] = x1, y1, x2, y2
        assert validator.checkMotion(s1, s2) == scenario.segment_is_free(x1, y1, x2, y2)
    assert information.getMotionValidator() is not None and base.MotionValidator in type(validator).__mro__


def test_the_motion_validator_answers_as_segment_is_free_with_its_clearance():
    from ompl import base

    space = square_space()
    information = base.SpaceInformation(space)
    scenario = random_scenario(5, density=0.7)
    validator = drt_ompl._ompl()["validator"](information, scenario)
    clearance = drt_ompl.CLEARANCE * 100
    r = SPACE.radius
    rng = np.random.default_rng(5)
    segments = rng.random((2000, 4)) * 100
    segments[1000:, 2:] = segments[1000:, :2] + rng.normal(size=(1000, 2)) * 5
    i, j = scenario.cells[0]
    cx, cy = SPACE.centre(i, j)
    segments[:3] = [
        (cx - 3, cy + r + clearance / 2, cx + 3, cy + r + clearance / 2),  # touches within the clearance
        (cx - 3, cy + r + 2 * clearance, cx + 3, cy + r + 2 * clearance),  # clears it
        (cx, cy + r, cx, cy + r),  # on the circle
    ]
    s1, s2 = space.allocState(), space.allocState()
    for x1, y1, x2, y2 in segments.tolist():
        s1[0], s1[1], s2[0], s2[1] = x1, y1, x2, y2
        assert validator.checkMotion(s1, s2) == scenario.segment_is_free(x1, y1, x2, y2, clearance)
    assert scenario.segment_is_free(*segments[0]) and not scenario.segment_is_free(*segments[0], clearance)
    assert scenario.segment_is_free(*segments[1], clearance)


def test_the_adapter_says_what_the_seed_does_not_fix_for_prm_and_the_anytime_planners():
    from pytest_drt.ompl import planner

    assert planner("RRT").drt_randomness is None and planner("RRTConnect").drt_randomness is None
    assert planner("PRM").drt_randomness == "OMPL's PRM grows its roadmap in a second thread"
    assert planner("RRTstar", time_limit=0.1).drt_randomness == (
        "OMPL's RRTstar improves its path until time_limit=0.1 s of wall time"
    )
    assert "second thread; OMPL's PRMstar improves" in planner("PRMstar").drt_randomness
