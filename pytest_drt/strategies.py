"""Search strategies: each owns the test profile X and learns from every scenario's quality.

The interface is two members: ``profile`` (the current X, rows x cols in [0, 1], read before each
scenario is drawn) and ``observe(matrix, quality)`` (called after each scenario is judged). A
quality of None is no signal: a verdict that ``fail_on`` accepts and that has no length score
(``no_path`` for a planner allowed to give up, say) leaves the strategy as it was, so the search
does not chase accepted outcomes.

The paper's eq. (1), as its text intends, with C = 1 meaning *obstacle* (the paper's printed
definition swaps 0 and 1 in one sentence; its update rule and figures use C = 1 for obstacle):

    s = sgn(Q_{k-1} - Q_k)
    X[C = 1] += s * delta,   X[C = 0] -= s * delta_prime,   then clip to [0, 1].

Printed literally, eq. (1) multiplies X (not the step) by the sign, so X would turn negative
whenever a path got better; the text's "increase (decrease) the probability" is what is built.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from .settings import Settings


class Strategy(Protocol):
    """What the campaign needs from a search strategy."""

    @property
    def profile(self) -> np.ndarray:
        """The current test profile X: probability of an obstacle per cell."""
        ...

    def observe(self, matrix: np.ndarray, quality: float | None) -> None:
        """Learn from one scenario: its obstacle matrix C and its quality Q (None: no signal)."""
        ...


def sign(value: float) -> int:
    """sgn(value) for any float, including differences of infinities (equal means 0)."""
    return (value > 0) - (value < 0)


def drt_update(profile: np.ndarray, matrix: np.ndarray, sign_: int, delta: float, delta_prime: float) -> np.ndarray:
    """Eq. (1): X + s*delta where C = 1, X - s*delta_prime where C = 0, clipped to [0, 1]."""
    step = np.where(matrix, sign_ * delta, -sign_ * delta_prime)
    updated: np.ndarray = np.clip(profile + step, 0.0, 1.0)
    return updated


class DynamicRandomTesting:
    """The paper's strategy: move X towards layouts that made the path worse than the previous one."""

    name = "drt"

    def __init__(self, shape: tuple[int, int], initial: float, delta: float, delta_prime: float) -> None:
        self._profile = np.full(shape, initial, dtype=float)
        self._previous: float | None = None
        self.delta = delta
        self.delta_prime = delta_prime

    @property
    def profile(self) -> np.ndarray:
        return self._profile

    def observe(self, matrix: np.ndarray, quality: float | None) -> None:
        if quality is None:  # no signal: X and Q_{k-1} stay
            return
        if self._previous is not None:
            worse = sign(self._previous - quality)
            self._profile = drt_update(self._profile, matrix, worse, self.delta, self.delta_prime)
        self._previous = quality


class RandomTesting:
    """The paper's baseline: pure random testing, X stays at its initial value."""

    name = "random"

    def __init__(self, shape: tuple[int, int], initial: float) -> None:
        self._profile = np.full(shape, initial, dtype=float)

    @property
    def profile(self) -> np.ndarray:
        return self._profile

    def observe(self, matrix: np.ndarray, quality: float | None) -> None:
        pass


STRATEGIES: dict[str, Callable[[Settings], Strategy]] = {
    "drt": lambda s: DynamicRandomTesting(s.grid, s.initial, s.delta, s.delta_prime),
    "random": lambda s: RandomTesting(s.grid, s.initial),
}
"""Strategy factories by the name ``settings.strategy`` gives."""


def make_strategy(settings: Settings) -> Strategy:
    """A fresh strategy for one campaign."""
    return STRATEGIES[settings.strategy](settings)
