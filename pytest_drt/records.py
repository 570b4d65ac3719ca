"""What a campaign found, scenario by scenario, as plain data.

A :class:`TrialRecord` is one planner call judged by the oracle; a :class:`ScenarioRecord` is one
obstacle layout with its trials and the verdict aggregated over them; a :class:`Minimal` is a
failure shrunk to a 1-minimal layout; a :class:`Confirmation` is a layout replayed with fresh
seeds to measure its failure rate; a :class:`Reproduction` ties a failure to its minimal layout
and its confirmation, and says whether ``min_fail_rate`` waives it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .kinds import SCORED_KINDS
from .oracle import Verdict
from .scenario import Cell, cells_of
from .stats import clopper_pearson


def rate_dict(failures: int, runs: int) -> dict[str, Any]:
    """A failure rate as plain data: counts, the rate, and its Clopper-Pearson 95 % interval."""
    low, high = clopper_pearson(failures, runs)
    return {"failures": failures, "runs": runs, "rate": failures / runs, "interval": [low, high]}


@dataclass(slots=True)
class TrialRecord:
    """One planner call on a layout with one trial seed, and the oracle's verdict on its answer.

    Read-only by convention, not frozen: the engine builds one per planner call (with a
    :class:`ScenarioRecord`, a :class:`~pytest_drt.Verdict` and a trial), and a frozen dataclass's
    ``__init__`` costs about 1 us more each."""

    seed: int
    status: str
    """``"returned"`` or ``"raised"``, as the runner saw it."""
    seconds: float
    verdict: Verdict
    path: np.ndarray | None
    """The answer as a float array (k, 2), when it was a well-formed path."""
    output: str = ""
    """The last lines the call printed."""

    @property
    def kind(self) -> str:
        return self.verdict.kind

    @property
    def length(self) -> float | None:
        return self.verdict.length


@dataclass(slots=True)
class ScenarioRecord:
    """One scenario (an obstacle layout) of a campaign, its trials and its verdict."""

    iteration: int
    """1-based position in the campaign (for replays: in the list of replayed layouts)."""
    matrix: np.ndarray
    """Obstacle matrix C (bool, rows x cols), True = obstacle, row 0 at the lowest y."""
    profile: np.ndarray | None
    """The profile X the matrix was drawn from (None for replayed and shrunk layouts)."""
    trials: tuple[TrialRecord, ...]
    """Every planner call on this layout, in the order of their seeds."""
    verdict: Verdict
    """The scenario's verdict, aggregated over its trials (see :mod:`pytest_drt.verdicts`)."""
    failed: bool
    """True when the verdict counts as a failure (its kind is in ``fail_on``)."""
    lead: int = 0
    """Index of the trial that stands for the scenario: its path is drawn, its verdict is the scenario's."""
    origin: str = "search"
    """``"search"``, ``"drt_example"``, ``"database"`` or ``"shrink"``."""
    accepted: bool = False
    """A failing verdict whose kind ``fail_on`` leaves out: recorded, not a failure."""
    base_seed: int | None = None
    """For layouts planned with the shrink seeds (shrink candidates, replays): the seed they derive
    from, which replays the layout the same way. None for search scenarios."""
    chain: int = 0
    """With ``chains``: the chain (0-based) whose campaign planned this scenario."""
    by_ratio: bool = False
    """``quality="ratio"``: Q = optimum/length instead of 1/length."""
    saved_kind: str | None = None
    """For a saved failure replayed: the verdict kind it was saved with (it may fail another way now)."""

    @property
    def kind(self) -> str:
        return self.verdict.kind

    @property
    def length(self) -> float | None:
        return self.verdict.length

    @property
    def ratio(self) -> float | None:
        """The path's length over the layout's shortest path for the robot, when the verdict carries
        that optimum (``ratio`` or ``quality="ratio"``) and the path has a length; else None."""
        optimum, length = self.verdict.optimum, self.length
        return length / optimum if optimum and length else None

    @property
    def quality(self) -> float | None:
        """What the strategy learns from: Q = 1/length for ``ok``, ``budget`` and ``suboptimal``
        (optimum/length with ``quality="ratio"``: the verdict then carries the optimum), 0 for a
        failure, None (no signal: the profile stays put) for an accepted verdict without a length
        score and for ``unsolvable``."""
        if self.kind == "unsolvable" or (self.accepted and self.kind not in SCORED_KINDS):
            return None
        verdict = self.verdict
        if self.by_ratio and verdict.optimum is not None and verdict.kind in SCORED_KINDS and verdict.length:
            return verdict.optimum / verdict.length
        return verdict.quality

    @property
    def deepest_depth(self) -> float | None:
        """For a collision, how far its deepest segment goes into a circle (grown by the robot's
        radius: :attr:`~pytest_drt.oracle.Verdict.deepest`); None for any other verdict."""
        verdict = self.verdict
        if self.kind != "collision":
            return None
        return verdict.deepest[2] if verdict.deepest is not None else verdict.depth

    @property
    def badness(self) -> tuple[float, float, int]:
        """How bad the scenario is, lowest first, for "worst" everywhere: its quality (none counts
        last), then a collision's deepest depth (the deeper first: of failures that score alike, the
        one whose path goes furthest into a circle), then its iteration (the earlier first)."""
        quality = self.quality
        deep = self.deepest_depth or 0.0
        return (math.inf if quality is None else quality, -deep, self.iteration)

    @property
    def seed(self) -> int:
        """The planner seed that replays this layout's verdict (the regression line's): the base seed
        of a layout planned with the shrink seeds, else the lead trial's."""
        return self.trials[self.lead].seed if self.base_seed is None else self.base_seed

    @property
    def lead_seed(self) -> int:
        """The seed of the trial that stands for the scenario."""
        return self.trials[self.lead].seed

    @property
    def scenario_seed(self) -> int:
        """The scenario's seed: its first trial's."""
        return self.trials[0].seed

    @property
    def path(self) -> np.ndarray | None:
        """The lead trial's path."""
        return self.trials[self.lead].path

    @property
    def planner_seconds(self) -> float:
        return sum(trial.seconds for trial in self.trials)

    @property
    def failing_trials(self) -> int:
        """How many trials gave this scenario's (failing) verdict kind; 0 when it did not fail."""
        if not self.verdict.failed:
            return 0
        return sum(trial.kind == self.kind for trial in self.trials)

    @property
    def cells(self) -> tuple[Cell, ...]:
        """(row, col) of every obstacle, row-major."""
        return cells_of(self.matrix)

    @property
    def obstacle_count(self) -> int:
        return int(self.matrix.sum())


@dataclass(frozen=True)
class Minimal:
    """The shrunk reproduction of a failure."""

    record: ScenarioRecord
    """The minimal layout, its shrink trials and the verdict it kept."""
    original_obstacles: int
    calls: int
    """Planner calls spent shrinking (cache hits not counted)."""
    seconds: float
    planner_seconds: float
    """Time spent inside the planner while shrinking."""
    bound: str | None
    """``"shrink_calls"``, ``"shrink_time"``, ``"max_time"`` or ``"interrupted"`` when shrinking stopped
    early, else None."""
    inherited: bool = False
    """True for a saved failure that was 1-minimal when saved and failed the same way again: not shrunk again."""

    @property
    def one_minimal(self) -> bool:
        """True when shrinking finished: removing any single obstacle makes the scenario pass."""
        return self.bound is None

    @property
    def cells(self) -> tuple[Cell, ...]:
        return self.record.cells


@dataclass(frozen=True)
class Confirmation:
    """A layout replayed with fresh seeds: how often it fails the same way."""

    kind: str
    """The verdict kind being confirmed."""
    seeds: tuple[int, ...]
    """The fresh seeds (see :func:`pytest_drt.seeds.confirmation_seed`)."""
    kinds: tuple[str, ...]
    """The verdict kind with each fresh seed."""
    own: str | None
    """The verdict with the layout's lead trial seed, planned once more (for a saved failure that
    was not shrunk again: its replay); None when it was not replanned."""
    seconds: float
    """Time inside the planner."""
    own_seed: int | None = None
    """The seed ``own`` was planned with."""
    deterministic: bool = False
    """True when confirmation stopped after its first batch (the own seed, replanned, and 3 fresh
    ones) because every trial gave the same path and the failure's verdict: the planner does not
    depend on its seed, and ``seeds`` holds the fresh seeds actually run. Never without the own
    seed (a saved failure's replay counts as it)."""

    own_path_moved: bool = False
    """True when the own seed, planned once more, failed the same way on another path: the planner
    draws from randomness the trial seed does not fix (a regression line may replay another path)."""

    @property
    def runs(self) -> int:
        return len(self.seeds)

    @property
    def failures(self) -> int:
        """Fresh seeds that failed the same way."""
        return sum(kind == self.kind for kind in self.kinds)

    @property
    def rate(self) -> float:
        return self.failures / self.runs

    @property
    def interval(self) -> tuple[float, float]:
        """Clopper-Pearson 95 % interval of the rate."""
        return clopper_pearson(self.failures, self.runs)

    @property
    def flaky(self) -> bool:
        """Failed for its own seed (again, when replanned), in none of the fresh ones."""
        return self.failures == 0 and self.reproduced

    @property
    def reproduced(self) -> bool:
        """False when the own seed, planned once more, did not fail the same way: the planner draws
        from a source of randomness that the trial seed does not fix."""
        return self.own is None or self.own == self.kind

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            **rate_dict(self.failures, self.runs),
            "seeds": list(self.seeds),
            "kinds": list(self.kinds),
            "own": self.own,
            "own_seed": self.own_seed,
            "reproduced": self.reproduced,
            "own_path_moved": self.own_path_moved,
            "flaky": self.flaky,
            "deterministic": self.deterministic,
            "seconds": self.seconds,
        }


@dataclass(frozen=True)
class Reproduction:
    """A failure, the layout that reproduces it (minimal when shrinking ran), and its confirmed rate.

    With ``min_fail_rate`` > 0 the layout as found is screened first (confirmed before shrinking):
    one whose rate is below ``min_fail_rate`` is waived without spending anything on shrinking.
    """

    failure: ScenarioRecord
    minimal: Minimal | None
    confirmation: Confirmation | None
    min_fail_rate: float = 0.0
    screening: Confirmation | None = None
    """The layout as found, confirmed before shrinking (only with ``min_fail_rate`` > 0 and shrinking on)."""

    @property
    def lost_rate(self) -> bool:
        """True when the layout as found passed the screening but its minimal layout fails less often
        than ``min_fail_rate``: the layout as found is then the one to replay."""
        return (
            self.screening is not None and self.confirmation is not None and self.confirmation.rate < self.min_fail_rate
        )

    @property
    def layout(self) -> ScenarioRecord:
        """The layout to replay: the minimal one when shrinking ran (unless it lost the rate the
        screening measured), else the failure's."""
        if self.minimal is None or self.lost_rate:
            return self.failure
        return self.minimal.record

    @property
    def kind(self) -> str:
        return self.failure.kind

    @property
    def layout_confirmation(self) -> Confirmation | None:
        """The confirmation of :attr:`layout`: the screening when the layout as found is replayed."""
        if self.lost_rate or (self.minimal is None and self.screening is not None):
            return self.screening
        return self.confirmation

    @property
    def decisive(self) -> Confirmation | None:
        """The confirmation ``min_fail_rate`` is compared with: the screening when there was one,
        else the layout's."""
        return self.screening if self.screening is not None else self.confirmation

    @property
    def waived(self) -> bool:
        """True when the decisive confirmed rate is below ``min_fail_rate``: listed, not a failure of the test."""
        decisive = self.decisive
        return decisive is not None and decisive.rate < self.min_fail_rate
