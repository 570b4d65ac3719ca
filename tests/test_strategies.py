import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pytest_drt import make_settings
from pytest_drt.strategies import DynamicRandomTesting, RandomTesting, drt_update, make_strategy, sign


def test_update_by_hand_when_the_path_got_worse():
    # Q fell from 1/100 to 1/150: s = sgn(Q_prev - Q) = +1
    strategy = DynamicRandomTesting((2, 2), 0.5, 0.1, 0.05)
    strategy.observe(np.array([[1, 0], [0, 0]], dtype=bool), 1 / 100)
    assert strategy.profile.tolist() == [[0.5, 0.5], [0.5, 0.5]]  # first scenario: nothing to compare
    strategy.observe(np.array([[1, 1], [0, 0]], dtype=bool), 1 / 150)
    assert strategy.profile == pytest.approx(np.array([[0.6, 0.6], [0.45, 0.45]]))


def test_update_by_hand_when_the_path_got_better():
    strategy = DynamicRandomTesting((1, 3), 0.5, 0.1, 0.05)
    strategy.observe(np.array([[0, 0, 0]], dtype=bool), 1 / 150)
    strategy.observe(np.array([[1, 0, 1]], dtype=bool), 1 / 100)  # better: s = -1
    assert strategy.profile == pytest.approx(np.array([[0.4, 0.55, 0.4]]))
    strategy.observe(np.array([[0, 1, 0]], dtype=bool), 1 / 100)  # equal: s = 0
    assert strategy.profile == pytest.approx(np.array([[0.4, 0.55, 0.4]]))


def test_a_failure_has_quality_zero_and_pulls_towards_its_obstacles():
    strategy = DynamicRandomTesting((1, 2), 0.5, 0.1, 0.05)
    strategy.observe(np.array([[0, 0]], dtype=bool), 1 / 100)
    strategy.observe(np.array([[1, 0]], dtype=bool), 0.0)
    assert strategy.profile == pytest.approx(np.array([[0.6, 0.45]]))


def test_update_clips_to_the_unit_interval():
    profile = np.array([[0.95, 0.02]])
    matrix = np.array([[True, False]])
    assert drt_update(profile, matrix, +1, 0.1, 0.05).tolist() == [[1.0, 0.0]]
    assert drt_update(profile, matrix, -1, 0.1, 0.05) == pytest.approx(np.array([[0.85, 0.07]]))


def test_sign_handles_infinite_qualities():
    assert sign(math.inf - math.inf) == 0
    assert sign(0.0 - math.inf) == -1
    assert (sign(2.0), sign(-0.5), sign(0.0)) == (1, -1, 0)


@given(
    profile=arrays(float, (3, 4), elements=st.floats(0, 1)),
    matrix=arrays(bool, (3, 4)),
    sign_=st.sampled_from([-1, 0, 1]),
    delta=st.floats(0, 1),
    delta_prime=st.floats(0, 1),
)
def test_update_stays_a_probability(profile, matrix, sign_, delta, delta_prime):
    updated = drt_update(profile, matrix, sign_, delta, delta_prime)
    assert ((updated >= 0) & (updated <= 1)).all()
    if sign_ == 0:
        assert (updated == profile).all()


def test_random_testing_keeps_the_profile():
    strategy = RandomTesting((2, 2), 0.3)
    for quality in (0.01, 0.0, 0.02):
        strategy.observe(np.ones((2, 2), dtype=bool), quality)
    assert strategy.profile.tolist() == [[0.3, 0.3], [0.3, 0.3]]


def test_make_strategy_reads_the_settings():
    drt = make_strategy(make_settings(budget=1, grid=(2, 5), initial=0.25, delta=0.2, delta_prime=0.1))
    assert isinstance(drt, DynamicRandomTesting)
    assert drt.profile.shape == (2, 5) and (drt.profile == 0.25).all()
    assert (drt.delta, drt.delta_prime) == (0.2, 0.1)
    assert isinstance(make_strategy(make_settings(budget=1, strategy="random")), RandomTesting)
