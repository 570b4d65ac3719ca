import math

import numpy as np
import pytest

from pytest_drt import Verdict, Workspace, judge, make_settings
from pytest_drt.oracle import VERDICT_KINDS, path_length

SPACE = Workspace.from_settings(make_settings(budget=1000, grid=(3, 3)))
R = SPACE.radius  # 100/3/2 - 100/3/20 = 15.0
EMPTY = SPACE.scenario(np.zeros((3, 3), dtype=bool), 1)
MIDDLE = SPACE.scenario(np.array([[0, 0, 0], [0, 1, 0], [0, 0, 0]], dtype=bool), 1)
STRAIGHT = [(0.0, 50.0), (100.0, 50.0)]
BELOW = [(0.0, 50.0), (0.0, 10.0), (100.0, 10.0), (100.0, 50.0)]


def verdict(path, scenario=EMPTY, budget=130.0):
    return judge(path, scenario, budget)


def test_radius_of_the_fixture_grid():
    assert R == pytest.approx(15.0)


def test_ok_and_budget_carry_length_and_quality():
    ok = verdict(STRAIGHT)
    assert (ok.kind, ok.length, ok.quality) == ("ok", 100.0, 0.01)
    assert not ok.failed
    over = verdict(BELOW, budget=150)
    assert over.kind == "budget" and over.length == pytest.approx(180.0)
    assert over.quality == pytest.approx(1 / 180) and over.failed
    assert "180.0000 > budget 150" in over.detail


def test_length_equal_to_budget_is_ok():
    assert verdict(STRAIGHT, budget=100.0).kind == "ok"


def test_error_keeps_the_traceback_and_scores_zero():
    result = judge(None, EMPTY, 130, traceback="Traceback ...\nZeroDivisionError: division by zero\n")
    assert result.kind == "error" and result.quality == 0.0
    assert "ZeroDivisionError" in result.detail and "Traceback" in result.traceback


@pytest.mark.parametrize("path", [None, [], (), np.zeros((0, 2))])
def test_no_path(path):
    assert verdict(path).kind == "no_path"
    assert verdict(path).quality == 0.0


@pytest.mark.parametrize(
    "path, reason",
    [
        ([(0, 50)], "at least 2 points"),
        ([(0, 50, 1), (100, 50, 1)], "k x 2"),
        ([(0, 50), (100,)], "not an array of points"),
        ([(0, 50), (math.nan, 50), (100, 50)], "point 1 is not finite"),
        ([(0, 50), (math.inf, 50)], "not finite"),
        ([("0", "50"), ("100", "50")], "numbers"),
        ([(True, False), (True, True)], "numbers"),
        (42, "expected a sequence"),
        ("not a path", "numbers"),
        ([(0, 50), (object(), 50)], "numbers"),
    ],
)
def test_invalid(path, reason):
    result = verdict(path)
    assert result.kind == "invalid" and result.quality == 0.0
    assert reason in result.detail
    assert result.length is None


def test_numpy_and_integer_points_are_fine():
    assert verdict(np.array(STRAIGHT)).kind == "ok"
    assert verdict([[0, 50], [100, 50]]).kind == "ok"
    assert verdict(iter(STRAIGHT)).kind == "ok"


def test_endpoints_within_tolerance():
    tolerance = 1e-6 * 100
    assert verdict([(0.0, 50.0 + 0.9 * tolerance), (100.0, 50.0)]).kind == "ok"
    far = verdict([(0.0, 50.0 + 2 * tolerance), (100.0, 50.0)])
    assert far.kind == "endpoints" and "first point" in far.detail
    assert verdict([(0.0, 50.0), (99.0, 50.0)]).kind == "endpoints"
    assert verdict(list(reversed(STRAIGHT))).kind == "endpoints"


def test_bounds():
    result = verdict([(0.0, 50.0), (50.0, 100.5), (100.0, 50.0)])
    assert result.kind == "bounds" and "point 1" in result.detail
    assert verdict([(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 50.0)], budget=200).kind == "ok"


def test_collision_is_exact_not_sampled():
    # the chord's ends are far outside the circle; only its middle dips 1e-6 inside
    y = 50.0 + R - 1e-6
    dipping = [(0.0, 50.0), (0.0, y), (100.0, y), (100.0, 50.0)]
    result = verdict(dipping, MIDDLE, budget=1000)
    assert result.kind == "collision"
    assert "cell (1, 1)" in result.detail and "segment 1" in result.detail
    grazing = [(0.0, 50.0), (0.0, 50.0 + R + 1e-9), (100.0, 50.0 + R + 1e-9), (100.0, 50.0)]
    assert verdict(grazing, MIDDLE, budget=1000).kind == "ok"


def test_collision_of_a_zero_length_segment_inside_a_circle():
    path = [(0.0, 50.0), (50.0, 50.0), (50.0, 50.0), (100.0, 50.0)]
    assert verdict(path, MIDDLE, budget=1000).kind == "collision"


def test_verdicts_are_checked_in_the_documented_order():
    assert VERDICT_KINDS == ("error", "no_path", "invalid", "endpoints", "bounds", "collision", "budget", "ok")
    # out of bounds *and* colliding *and* over budget: bounds comes first
    path = [(0.0, 50.0), (50.0, 50.0), (50.0, 200.0), (100.0, 50.0)]
    assert verdict(path, MIDDLE, budget=10).kind == "bounds"
    # colliding and over budget: collision
    assert verdict(STRAIGHT, MIDDLE, budget=10).kind == "collision"
    # wrong end and colliding: endpoints
    assert verdict([(0.0, 50.0), (90.0, 50.0)], MIDDLE, budget=10).kind == "endpoints"


def test_path_length():
    assert path_length(np.array([(0.0, 0.0), (3.0, 4.0), (3.0, 5.0)])) == 6.0


def test_quality_of_a_zero_length_path():
    assert Verdict("ok", 0.0).quality == math.inf
    assert Verdict("collision", 10.0).quality == 0.0
