"""What a campaign found, as plain data: per-scenario records and the campaign result."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .oracle import Verdict
from .scenario import cells_of
from .settings import Settings

if TYPE_CHECKING:
    from .shrink import Minimal


@dataclass(frozen=True)
class ScenarioRecord:
    """One scenario of a campaign and what the oracle said of the planner's answer."""

    iteration: int
    """1-based position in the campaign (for replays: in the list of replayed layouts)."""
    seed: int
    """The planner seed the scenario carried."""
    matrix: np.ndarray
    """Obstacle matrix C (bool, rows x cols), True = obstacle, row 0 at the lowest y."""
    profile: np.ndarray | None
    """The profile X the matrix was drawn from (None for replayed and shrunk layouts)."""
    verdict: Verdict
    path: np.ndarray | None
    """The planner's path as a float array (k, 2), when it was a well-formed one."""
    planner_seconds: float
    origin: str = "search"
    """``"search"``, ``"drt_example"``, ``"database"`` or ``"shrink"``."""

    @property
    def kind(self) -> str:
        return self.verdict.kind

    @property
    def length(self) -> float | None:
        return self.verdict.length

    @property
    def quality(self) -> float:
        return self.verdict.quality

    @property
    def failed(self) -> bool:
        return self.verdict.failed

    @property
    def cells(self) -> tuple[tuple[int, int], ...]:
        """(row, col) of every obstacle, row-major."""
        return cells_of(self.matrix)

    @property
    def obstacle_count(self) -> int:
        return int(self.matrix.sum())

    def to_dict(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "seed": self.seed,
            "matrix": self.matrix.astype(int).tolist(),
            "profile": None if self.profile is None else self.profile.tolist(),
            "verdict": self.verdict.to_dict(),
            "path": None if self.path is None else self.path.tolist(),
            "planner_seconds": self.planner_seconds,
            "origin": self.origin,
        }


@dataclass(frozen=True)
class Result:
    """A whole campaign: its settings, every scenario in order, the final profile and timings."""

    settings: Settings
    history: tuple[ScenarioRecord, ...]
    profile: np.ndarray
    """The final test profile X."""
    seconds: float
    """Wall time of the campaign."""
    planner_seconds: float = field(default=0.0)
    """Time spent inside the planner, shrinking included."""
    interrupted: bool = False
    """True when Ctrl-C stopped the campaign early (see ``CampaignInterrupted``)."""
    replays: tuple[ScenarioRecord, ...] = ()
    """Layouts replayed before the search (``drt_example`` markers, saved failures), in order."""
    minimal: Minimal | None = None
    """The shrunk reproduction of :attr:`failure`, unless shrinking was off."""

    @property
    def seed(self) -> int:
        """The campaign seed."""
        return self.settings.seed

    @property
    def failures(self) -> tuple[ScenarioRecord, ...]:
        """Failing replays and failing search scenarios, in the order they ran."""
        return tuple(record for record in self.replays + self.history if record.failed)

    @property
    def passed(self) -> bool:
        return not self.failures

    @property
    def first_failure(self) -> ScenarioRecord | None:
        return next(iter(self.failures), None)

    @property
    def failure(self) -> ScenarioRecord | None:
        """The failure this result reports and shrinks: a failing replay, else the first failing
        scenario, or with ``explore`` the worst one."""
        failures = self.failures
        if not failures:
            return None
        if failures[0].origin != "search" or not self.settings.explore:
            return failures[0]
        return min(failures, key=lambda record: (record.quality, record.iteration))

    @property
    def worst(self) -> ScenarioRecord | None:
        """The scenario of lowest quality (longest path; a failure other than ``budget`` counts as
        quality 0); the earliest among equals."""
        if not self.history:
            return None
        return min(self.history, key=lambda record: (record.quality, record.iteration))

    @property
    def failure_counts(self) -> dict[str, int]:
        """Failures by verdict kind."""
        return dict(Counter(record.kind for record in self.failures))

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-ready plain data."""
        worst = self.worst
        return {
            "settings": self.settings.to_dict(),
            "seed": self.seed,
            "passed": self.passed,
            "scenarios": len(self.history),
            "failure_counts": self.failure_counts,
            "worst_iteration": None if worst is None else worst.iteration,
            "failure_iterations": [record.iteration for record in self.failures if record.origin == "search"],
            "profile": self.profile.tolist(),
            "seconds": self.seconds,
            "planner_seconds": self.planner_seconds,
            "interrupted": self.interrupted,
            "replays": [record.to_dict() for record in self.replays],
            "history": [record.to_dict() for record in self.history],
            "minimal": None if self.minimal is None else self.minimal.to_dict(),
        }
