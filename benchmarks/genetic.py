"""A genetic algorithm over obstacle layouts, in the style of AmbieGen and the SBFT UAV
test-generation competition's entries: a baseline for ``benchmarks/paper.py``, not a product
strategy.

Population 12, binary tournaments, uniform crossover with probability 0.9, bit-flip mutation with
probability 2/cells per cell, elitism 2: generation 0 is 12 layouts drawn at ``initial``; each
later generation plans 10 children and keeps the 2 best of the previous one without planning them
again. Fitness is -Q (a failure's 0 is the fittest; no signal, the least fit).

    from genetic import register
    register()   # strategy="ga"
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pytest_drt import register_strategy
from pytest_drt.scenario import Workspace
from pytest_drt.strategies import SearchStrategy

POPULATION = 12
ELITES = 2
CROSSOVER = 0.9
FLIPS = 2.0
"""Expected bits flipped per child: the per-cell probability is FLIPS / cells."""


class GeneticAlgorithm(SearchStrategy):
    def __init__(self, workspace: Workspace, initial: float, rng: np.random.Generator) -> None:
        self.workspace = workspace
        self.initial = initial
        self.rng = rng
        self.can_hold = workspace.can_hold
        self.population: list[tuple[float, np.ndarray]] = []
        self.pending: list[np.ndarray] = []

    @classmethod
    def from_settings(cls, settings, rng):
        return cls(Workspace.from_settings(settings), settings.initial, rng)

    def propose(self) -> list[np.ndarray]:
        if not self.population:
            self.pending = [
                (self.rng.random(self.workspace.grid) < self.initial) & self.can_hold for _ in range(POPULATION)
            ]
        else:
            self.pending = [self.child() for _ in range(POPULATION - ELITES)]
        return [matrix.copy() for matrix in self.pending]

    def observe(self, outcomes: Sequence) -> None:
        scored = [
            (-outcome.quality if outcome.quality is not None else -np.inf, outcome.matrix) for outcome in outcomes
        ]
        elites = sorted(self.population, key=lambda pair: -pair[0])[:ELITES]
        self.population = elites + scored

    def tournament(self) -> np.ndarray:
        first, second = self.rng.integers(0, len(self.population), size=2)
        a, b = self.population[first], self.population[second]
        return (a if a[0] >= b[0] else b)[1]

    def child(self) -> np.ndarray:
        mother, father = self.tournament(), self.tournament()
        if self.rng.random() < CROSSOVER:
            child = np.where(self.rng.random(mother.shape) < 0.5, mother, father)
        else:
            child = mother.copy()
        flips = self.rng.random(child.shape) < FLIPS / child.size
        return (child ^ flips) & self.can_hold


def register() -> None:
    register_strategy("ga", GeneticAlgorithm.from_settings, parameters=("initial",), title="GA")
