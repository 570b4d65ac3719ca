import pytest

from pytest_drt.stats import vargha_delaney_a12


def test_a12_by_hand():
    assert vargha_delaney_a12([3, 4], [1, 2]) == 1.0
    assert vargha_delaney_a12([1, 2], [3, 4]) == 0.0
    assert vargha_delaney_a12([1, 2, 3], [1, 2, 3]) == 0.5
    # pairs: (2>1) (2=2) (2<3) -> (1 + 0.5 + 0) / 3
    assert vargha_delaney_a12([2], [1, 2, 3]) == pytest.approx(0.5)
    assert vargha_delaney_a12([5, 1], [3]) == 0.5


def test_a12_needs_values():
    with pytest.raises(ValueError):
        vargha_delaney_a12([], [1])
