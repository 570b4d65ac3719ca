"""Search strategies: each proposes a batch of obstacle layouts and learns from their outcomes.

The interface (:class:`Strategy`) is four members: ``propose()`` (the next batch of obstacle
matrices C, cells that cannot hold an obstacle left free; an empty batch ends the search),
``observe(outcomes)`` (the batch's scenario records in order: matrix, quality Q (None is no
signal, see below), verdict, lead path, trials), ``profile`` (the current X, rows x cols in
[0, 1], or None for a strategy without one) and ``close()``, which the campaign calls when it
ends. :func:`make_strategy` builds one by the name ``settings.strategy`` gives, from the registry
(:mod:`pytest_drt.strategy_registry`: names, factories, the parameters each reads; the settings
check, the JSON schema and the docs read the same registry).

- ``drt``: the paper's eq. (1), as its text intends, one layout at a time, with C = 1 meaning
  *obstacle* (the paper's printed definition swaps 0 and 1 in one sentence; its update rule and
  figures use C = 1 for obstacle)::

      s = sgn(Q_{k-1} - Q_k)
      X[C = 1] += s * delta,   X[C = 0] -= s * delta_prime,   then clip to [0, 1].

  Printed literally, eq. (1) multiplies X (not the step) by the sign, so X would turn negative
  whenever a path got better; the text's "increase (decrease) the probability" is what is built.
- ``random``: the paper's baseline, X fixed at ``initial``.
- ``cem``: the cross-entropy method (Rubinstein and Kroese, *The Cross-Entropy Method*, 2004)
  over the Bernoulli profile: ``batch`` layouts drawn from X, the ``elite`` fraction of lowest
  quality kept (failures, quality 0, first), X <- smoothing * mean(elite C) + (1 - smoothing) * X,
  kept in [epsilon, 1 - epsilon]. VerifAI's cross-entropy sampler is the nearest peer.
- ``guided``: a local search that reads the path (:class:`GuidedSearch`): the layout of best
  shrunk score is planned again with a fresh seed (probability ``rerun``) or has the path of its
  best run blocked (1-4 obstacles on free cells of that path, 0-2 obstacles far from it cleared);
  a deterministic planner's stalled search draws a fresh layout.

A quality of None is no signal: a verdict that ``fail_on`` accepts and that has no length score
(``no_path`` for a planner allowed to give up, say) leaves DRT as it was and is left out of CEM's
ranking, so the search does not chase accepted outcomes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from .geometry import cell_indices
from .scenario import Workspace
from .settings import Settings
from .strategy_registry import strategy

if TYPE_CHECKING:
    from .records import ScenarioRecord


@runtime_checkable
class Strategy(Protocol):
    """What the campaign needs from a search strategy: every member is called, none is probed."""

    @property
    def profile(self) -> np.ndarray | None:
        """The current test profile X: probability of an obstacle per cell (None: no profile)."""
        ...

    def propose(self) -> list[np.ndarray]:
        """The next batch of obstacle matrices (bool, rows x cols); an empty list ends the search."""
        ...

    def observe(self, outcomes: Sequence[ScenarioRecord]) -> None:
        """Learn from the batch: each layout as planned, in order, with its quality, verdict,
        lead path and trials (:class:`pytest_drt.ScenarioRecord`)."""
        ...

    def close(self) -> None:
        """The campaign has ended (a strategy with a thread of its own stops it here)."""
        ...


class SearchStrategy:
    """A base for strategies: no profile, nothing to close. Subclass it and give ``propose`` and
    ``observe``; an object of another class with those two is completed by :class:`Completed`."""

    @property
    def profile(self) -> np.ndarray | None:
        return None

    def propose(self) -> list[np.ndarray]:
        raise NotImplementedError

    def observe(self, outcomes: Sequence[ScenarioRecord]) -> None:
        raise NotImplementedError

    def close(self) -> None:
        return None


class Completed(SearchStrategy):
    """A registered strategy's object that has only ``propose()`` and ``observe(outcomes)``, as a
    full :class:`Strategy` (no profile, nothing to close). Its matrices are read as bool, with the
    cells that cannot hold an obstacle (at the start and the goal) left free; anything but a list
    of rows x cols matrices of True/False (or 0/1) is an error naming the strategy."""

    def __init__(self, inner: Any, workspace: Workspace, name: str = "") -> None:
        self.inner = inner
        self.can_hold = workspace.can_hold
        self.name = name

    def propose(self) -> list[np.ndarray]:
        proposed = self.inner.propose()
        where = f"strategy {self.name!r}: propose() must return a list of obstacle matrices"
        if isinstance(proposed, np.ndarray) and proposed.ndim != 3 or isinstance(proposed, (str, bytes, dict)):
            raise TypeError(f"{where} (bool arrays of the grid's shape), got {_described(proposed)}")
        matrices = []
        for matrix in proposed:
            array = np.asarray(matrix)
            if array.shape != self.can_hold.shape:
                rows, cols = self.can_hold.shape
                raise ValueError(f"{where} of {rows} x {cols} cells, got one of shape {array.shape}")
            if array.dtype != bool and not np.isin(array, (0, 1)).all():
                raise ValueError(f"{where} of True/False (or 0/1) values, got {_described(array)}")
            matrices.append(array.astype(bool) & self.can_hold)
        return matrices

    def observe(self, outcomes: Sequence[ScenarioRecord]) -> None:
        self.inner.observe(outcomes)


def _described(value: Any) -> str:
    """A strategy's answer in a few words: its type, and an array's shape and dtype."""
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    return type(value).__name__


def sign(value: float) -> int:
    """sgn(value) for any float, including differences of infinities (equal means 0)."""
    return (value > 0) - (value < 0)


def drt_update(profile: np.ndarray, matrix: np.ndarray, sign_: int, delta: float, delta_prime: float) -> np.ndarray:
    """Eq. (1): X + s*delta where C = 1, X - s*delta_prime where C = 0, clipped to [0, 1]."""
    updated: np.ndarray = profile + np.where(matrix, sign_ * delta, -sign_ * delta_prime)
    np.maximum(updated, 0.0, out=updated)  # np.clip's numbers, at half its cost
    np.minimum(updated, 1.0, out=updated)
    return updated


def draw_layout(rng: np.random.Generator, probability: np.ndarray | float, can_hold: np.ndarray) -> np.ndarray:
    """C ~ Bernoulli(``probability``) per cell, from one ``rng.random(grid)`` draw; cells that cannot
    hold an obstacle free."""
    drawn: np.ndarray = (rng.random(can_hold.shape) < probability) & can_hold
    return drawn


class ProfileSampler(SearchStrategy):
    """A strategy's profile X and its draws: C ~ Bernoulli(X), cells that cannot hold an obstacle free."""

    batch = 1
    """Layouts :meth:`propose` draws at once (DRT: one, the paper's loop)."""

    def __init__(self, workspace: Workspace, initial: float, rng: np.random.Generator) -> None:
        self._profile = np.full(workspace.grid, initial, dtype=float)
        self._can_hold = workspace.can_hold
        self._rng = rng

    @property
    def profile(self) -> np.ndarray | None:
        return self._profile

    def sample(self, count: int = 1) -> list[np.ndarray]:
        """``count`` matrices, one ``rng.random(grid)`` draw each (the paper's loop draws one a scenario)."""
        return [draw_layout(self._rng, self._profile, self._can_hold) for _ in range(count)]

    def propose(self) -> list[np.ndarray]:
        """The next :attr:`batch` layouts, drawn from X."""
        return self.sample(self.batch)


class DynamicRandomTesting(ProfileSampler):
    """The paper's strategy: move X towards layouts that made the path worse than the previous one."""

    name = "drt"

    def __init__(
        self, workspace: Workspace, initial: float, delta: float, delta_prime: float, rng: np.random.Generator
    ) -> None:
        super().__init__(workspace, initial, rng)
        self._previous: float | None = None
        self.delta = delta
        self.delta_prime = delta_prime

    @classmethod
    def from_settings(cls, settings: Settings, rng: np.random.Generator) -> DynamicRandomTesting:
        return cls(Workspace.from_settings(settings), settings.initial, settings.delta, settings.delta_prime, rng)

    def observe(self, outcomes: Sequence[ScenarioRecord]) -> None:
        for outcome in outcomes:
            self.update(outcome.matrix, outcome.quality)

    def update(self, matrix: np.ndarray, quality: float | None) -> None:
        """Eq. (1) for one scenario after the previous one (None: no signal, X and Q_{k-1} stay)."""
        if quality is None:
            return
        if self._previous is not None:
            worse = sign(self._previous - quality)
            if worse:
                self._profile = drt_update(self._profile, matrix, worse, self.delta, self.delta_prime)
        self._previous = quality


class RandomTesting(ProfileSampler):
    """The paper's baseline: pure random testing, X stays at its initial value."""

    name = "random"

    def __init__(self, workspace: Workspace, initial: float, rng: np.random.Generator, batch: int = 1) -> None:
        super().__init__(workspace, initial, rng)
        self.batch = batch

    @classmethod
    def from_settings(cls, settings: Settings, rng: np.random.Generator) -> RandomTesting:
        return cls(Workspace.from_settings(settings), settings.initial, rng, settings.batch or 1)

    def observe(self, outcomes: Sequence[ScenarioRecord]) -> None:
        pass


class CrossEntropy(ProfileSampler):
    """The cross-entropy method over the Bernoulli profile (see the module docstring)."""

    name = "cem"

    def __init__(
        self,
        workspace: Workspace,
        initial: float,
        rng: np.random.Generator,
        batch: int,
        elite: float,
        smoothing: float,
        epsilon: float,
    ) -> None:
        super().__init__(workspace, initial, rng)
        self.batch = batch
        self.elite = elite
        self.smoothing = smoothing
        self.epsilon = epsilon
        self._profile = np.clip(self._profile, epsilon, 1.0 - epsilon)

    @classmethod
    def from_settings(cls, settings: Settings, rng: np.random.Generator) -> CrossEntropy:
        workspace = Workspace.from_settings(settings)
        return cls(
            workspace, settings.initial, rng, settings.batch or 20, settings.elite, settings.smoothing, settings.epsilon
        )

    def observe(self, outcomes: Sequence[ScenarioRecord]) -> None:
        scored = [(outcome.quality, index) for index, outcome in enumerate(outcomes) if outcome.quality is not None]
        if not scored:
            return
        scored.sort()  # lowest quality (longest path, failures at 0) first; ties by position
        keep = max(1, math.ceil(self.elite * len(scored)))
        elite = np.mean([outcomes[index].matrix for _, index in scored[:keep]], axis=0)
        updated = self.smoothing * elite + (1.0 - self.smoothing) * self._profile
        self._profile = np.clip(updated, self.epsilon, 1.0 - self.epsilon)


PATH_STEP = 0.5
"""``guided`` reads a path's cells from points this far apart along it (at most half a cell side
on grids whose cells are smaller than one unit)."""


PATH_SAMPLES = 2**16
"""At most about this many points sampled along a path besides its own: a longer path (a
planner's thousand laps, or a failure far outside the region) is read clipped to the region,
its points further apart."""


def cells_on_path(workspace: Workspace, path: np.ndarray, step: float = PATH_STEP) -> np.ndarray:
    """The cells (bool, rows x cols) that ``path`` (k, 2) passes through: those of points sampled
    every ``step`` along it (every point of the polyline included; see :data:`PATH_SAMPLES`)."""
    step = min(step, min(workspace.cell_size) / 2)
    with np.errstate(all="ignore"):  # a failing path's coordinates may be near float's limits
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    if not along[-1] <= step * PATH_SAMPLES:
        xmin, ymin, xmax, ymax = workspace.bounds
        path = np.clip(path, (xmin, ymin), (xmax, ymax))
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
        step = max(step, along[-1] / PATH_SAMPLES)
    distances = np.union1d(np.arange(0.0, along[-1], step), along)
    xs, ys = np.interp(distances, along, path[:, 0]), np.interp(distances, along, path[:, 1])
    rows, cols = workspace.grid
    xmin, ymin = workspace.bounds[:2]
    bx, by = workspace.cell_size
    mask = np.zeros(workspace.grid, dtype=bool)
    mask[cell_indices(ys, ymin, by, rows), cell_indices(xs, xmin, bx, cols)] = True
    return mask


def near(mask: np.ndarray) -> np.ndarray:
    """The cells within Chebyshev distance 1 of a cell of ``mask`` (``mask`` itself included)."""
    grown = mask.copy()
    grown[1:, :] |= mask[:-1, :]
    grown[:-1, :] |= mask[1:, :]
    wide = grown.copy()
    wide[:, 1:] |= grown[:, :-1]
    wide[:, :-1] |= grown[:, 1:]
    return wide


class ArchiveEntry:
    """A layout ``guided`` has planned: its scores so far and the path of its best run (the
    lowest score, the highest Q: the route the planner finds when it does best here)."""

    __slots__ = ("matrix", "total", "runs", "best", "path", "settled", "index")

    def __init__(self, matrix: np.ndarray) -> None:
        self.matrix = matrix
        self.total = 0.0
        self.runs = 0
        self.best = math.inf
        self.path: np.ndarray | None = None
        self.settled = False
        """A second run gave the same score and path: the planner does not depend on its seed
        here, and planning the layout again would only repeat it."""
        self.index = 0
        """Its position in the order the archive first planned its layouts."""

    def add(self, score: float, path: np.ndarray | None) -> None:
        if self.runs == 1 and score == self.best and _same_path(path, self.path):
            self.settled = True
        self.total += score
        self.runs += 1
        if score < self.best:  # the first of equal runs keeps its path
            self.best, self.path = score, path


def layout_key(matrix: np.ndarray) -> bytes:
    """A layout as a dictionary key (its cells packed to bits)."""
    return np.packbits(matrix).tobytes()


def _same_path(first: np.ndarray | None, second: np.ndarray | None) -> bool:
    if first is None or second is None:
        return first is second
    return first.shape == second.shape and bool((first == second).all())


class GuidedSearch(SearchStrategy):
    """A local search that reads the path: it keeps every layout it planned and, each step, takes
    the one of best shrunk score (the sum of its scores and the campaign's mean over its runs + 1;
    a score is -Q, so a failure's 0 is the worst a planner does) and either plans it again with a
    fresh seed (probability ``rerun``) or blocks the path it took: 1 to :attr:`OCCUPY` free cells
    the path of its best run passes through get an obstacle, and 0 to :attr:`CLEAR` obstacles at
    least 2 cells (Chebyshev) from every cell of that path are cleared. The best run's path is the
    route the planner takes when the layout costs it least: blocking it raises the layout's typical
    length, where blocking the worst run's detour often sends the planner back to the shortcut.
    It starts from 2 layouts drawn at ``initial``. A layout whose second run gave the same score
    and path is not planned again (a planner that does not depend on its seed would only repeat
    itself), and after :attr:`STALL` mutations in a row that found nothing it draws a fresh layout
    (a deterministic planner's local optimum, or mutants that meet only verdicts ``fail_on`` leaves
    out). The counts and ``rerun`` were tuned on seeds
    disjoint from the benchmark's (``benchmarks/tune_guided.py``)."""

    name = "guided"
    START = 2
    """Layouts drawn at ``initial`` before the search starts."""
    OCCUPY = 4
    """A mutation puts obstacles on 1 to this many free cells of the path (each count as likely;
    fewer when the path has fewer free cells)."""
    CLEAR = 2
    """A mutation clears 0 to this many obstacles far from the path (each count as likely)."""
    STALL = 3
    """After this many mutations in a row that found nothing (one that changed nothing, the same
    path as its parent and its score to 1e-9, since an optimum moves in its last bits when a far
    obstacle does; when its parent is settled, one that did not raise the score; or one whose
    verdict ``fail_on`` leaves out, an accepted crash with no length to learn from), the next
    layouts are drawn afresh at ``initial``. A planner that depends on its seed never repeats a
    path, so only a deterministic one's search, or one that keeps meeting accepted verdicts, is
    ever restarted."""

    def __init__(
        self, workspace: Workspace, initial: float, rng: np.random.Generator, rerun: float, batch: int = 1
    ) -> None:
        self.workspace = workspace
        self.initial = initial
        self.rerun = rerun
        self.batch = batch
        self._rng = rng
        self._can_hold = workspace.can_hold
        self.archive: dict[bytes, ArchiveEntry] = {}
        self._entries: list[ArchiveEntry] = []
        """The archive's entries in the order they were first planned."""
        self._totals = np.zeros(64)
        self._runs_of = np.zeros(64)
        """Each entry's sum of scores and runs, by position in ``_entries`` (for :meth:`elite`)."""
        self._drawn = 0
        self._total = 0.0
        self._runs = 0
        self._parents: dict[bytes, ArchiveEntry] = {}
        """The entry each pending mutation came from, by layout."""
        self._stuck = 0
        """Mutations in a row that found nothing (see :attr:`STALL`)."""

    @classmethod
    def from_settings(cls, settings: Settings, rng: np.random.Generator) -> GuidedSearch:
        return cls(Workspace.from_settings(settings), settings.initial, rng, settings.rerun, settings.batch or 1)

    def propose(self) -> list[np.ndarray]:
        if self._drawn < self.START or not self.archive:
            count = max(self.batch, self.START - self._drawn)
            self._drawn += count
            return self._fresh(count)
        if self._stuck >= self.STALL:  # a local optimum of a deterministic planner: look elsewhere
            self._stuck = 0
            return self._fresh(self.batch)
        elite = self.elite()
        proposals = []
        for _ in range(self.batch):
            if self._rng.random() < self.rerun and not elite.settled:
                proposals.append(elite.matrix.copy())
            else:
                child = self.mutate(elite)
                self._parents[layout_key(child)] = elite
                proposals.append(child)
        return proposals

    def _fresh(self, count: int) -> list[np.ndarray]:
        return [draw_layout(self._rng, self.initial, self._can_hold) for _ in range(count)]

    def observe(self, outcomes: Sequence[ScenarioRecord]) -> None:
        for outcome in outcomes:
            key = layout_key(outcome.matrix)
            parent = self._parents.pop(key, None)
            if outcome.quality is None:  # unsolvable, or a verdict fail_on leaves out: nothing to learn
                if parent is not None and outcome.accepted:  # the mutation found only what the test accepts
                    self._stuck += 1
                continue
            score = -outcome.quality
            if parent is not None:
                tied = math.isclose(score, parent.best, rel_tol=1e-9)
                unchanged = tied and _same_path(outcome.path, parent.path)
                stuck = unchanged or (parent.settled and (tied or score < parent.best))
                self._stuck = self._stuck + 1 if stuck else 0
            entry = self.archive.get(key)
            if entry is None:
                entry = self.archive[key] = ArchiveEntry(np.array(outcome.matrix, dtype=bool))
                entry.index = len(self._entries)
                self._entries.append(entry)
                if entry.index == len(self._totals):  # room for twice as many
                    self._totals = np.concatenate([self._totals, np.zeros(len(self._totals))])
                    self._runs_of = np.concatenate([self._runs_of, np.zeros(len(self._runs_of))])
            entry.add(score, outcome.path)
            self._totals[entry.index] = entry.total
            self._runs_of[entry.index] = entry.runs
            self._total += score
            self._runs += 1

    def elite(self) -> ArchiveEntry:
        """The entry of best shrunk score, (sum of its scores + m) / (runs + 1), m the mean score
        so far; the first planned wins a tie."""
        mean = self._total / self._runs
        count = len(self._entries)
        shrunk = (self._totals[:count] + mean) / (self._runs_of[:count] + 1)  # the same floats, all at once
        return self._entries[int(np.argmax(shrunk))]

    def mutate(self, entry: ArchiveEntry) -> np.ndarray:
        """The entry's layout with its best run's path blocked (see the class docstring). Without a
        path (a failure that returned none), 1 to :attr:`OCCUPY` free cells anywhere get an
        obstacle; with nothing to block or clear, one cell anywhere changes."""
        matrix = entry.matrix.copy()
        free = ~matrix & self._can_hold
        if entry.path is not None and len(entry.path) >= 2:
            on_path = cells_on_path(self.workspace, entry.path)
            targets = np.flatnonzero(free & on_path)
            far = np.flatnonzero(matrix & ~near(on_path))
        else:
            targets, far = np.flatnonzero(free), np.empty(0, dtype=np.intp)
        flat = matrix.reshape(-1)
        if len(targets):
            occupied = min(len(targets), int(self._rng.integers(1, self.OCCUPY + 1)))
            flat[self._rng.choice(targets, size=occupied, replace=False)] = True
        cleared = min(len(far), int(self._rng.integers(0, self.CLEAR + 1)))
        if cleared:
            flat[self._rng.choice(far, size=cleared, replace=False)] = False
        if not len(targets) and not cleared:  # nothing to block or clear: a cell anywhere changes
            cells = np.flatnonzero(self._can_hold)
            if len(cells):
                flat[self._rng.choice(cells)] ^= True
        return matrix


def make_strategy(settings: Settings) -> Strategy:
    """A fresh strategy for one campaign, from the registry's factory for ``settings.strategy``,
    drawing from ``numpy.random.default_rng(settings.seed)`` (the campaign seed). An object with
    only ``propose`` and ``observe`` is completed (:class:`Completed`); one without them is a
    TypeError naming the strategy."""
    rng = np.random.default_rng(settings.seed)
    built = strategy(settings.strategy).load()(settings, rng)
    if isinstance(built, Strategy):
        return built
    if not (callable(getattr(built, "propose", None)) and callable(getattr(built, "observe", None))):
        raise TypeError(
            f"the factory of strategy {settings.strategy!r} returned {built!r}, which has no propose() and "
            "observe(outcomes)"
        )
    return Completed(built, Workspace.from_settings(settings), settings.strategy)
