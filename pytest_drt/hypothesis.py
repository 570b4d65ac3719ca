"""Hypothesis strategies for obstacle layouts and scenarios, and the ``hypothesis`` search strategy.

Needs Hypothesis (``pip install "pytest-drt[hypothesis]"``); nothing else in pytest_drt imports
this module before it is asked for.

- :func:`obstacle_matrices` draws bool obstacle matrices (rows x cols, True = obstacle) on the
  workspace a campaign with the same ``grid``, ``region``, ``start`` and ``goal`` would use, never
  with an obstacle in a cell that cannot hold one; it shrinks towards fewer obstacles, the empty
  layout being the minimal example.
- :func:`scenarios` draws :class:`pytest_drt.Scenario` objects from those matrices and a planner
  seed, for your own ``@given`` tests of a planner.
- :class:`TargetedSearch` is ``strategy="hypothesis"``: Hypothesis' targeted property-based
  testing as a further baseline beside DRT, random testing and CEM.
"""

from __future__ import annotations

import contextlib
import math
import queue
import random
import sys
import threading
import weakref
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .scenario import Cell, Scenario, Workspace, cells_of
from .settings import Settings, make_settings
from .strategies import SearchStrategy

if TYPE_CHECKING:
    from .records import ScenarioRecord

INSTALL_HINT = (
    'pytest_drt.hypothesis and strategy="hypothesis" need Hypothesis, an optional dependency: '
    'pip install "pytest-drt[hypothesis]"'
)

try:
    import hypothesis
    from hypothesis import HealthCheck, Phase, Verbosity
    from hypothesis import strategies as st
    from hypothesis.errors import InvalidArgument
except ImportError as error:  # pragma: no cover - exercised in a subprocess without Hypothesis
    raise ImportError(INSTALL_HINT, name=error.name) from error

__all__ = ["TargetedSearch", "length_score", "obstacle_matrices", "scenarios"]

SEEDS = st.integers(min_value=1, max_value=2**31 - 1)
"""Planner seeds as campaigns derive them, in [1, 2^31 - 1]; they shrink towards 1."""

THREAD_NAME = "pytest-drt hypothesis search"
"""The Hypothesis threads' names start with this."""

JOIN_SECONDS = 10.0
"""How long :meth:`TargetedSearch.close` waits for the Hypothesis thread to end."""


def _workspace(
    workspace: Workspace | Settings | None,
    grid: Any,
    region: Any,
    start: Any,
    goal: Any,
) -> Workspace:
    """The workspace given, or the one a campaign with these settings would use (SettingsError for a
    bad value, the campaigns' message)."""
    chosen = {
        name: value
        for name, value in (("grid", grid), ("region", region), ("start", start), ("goal", goal))
        if value is not None
    }
    if workspace is None:
        return Workspace.from_settings(make_settings(budget=math.inf, **chosen))
    if chosen:
        names = ", ".join(f"{name}=" for name in chosen)
        raise InvalidArgument(f"pass either workspace= or {names}, not both")
    if isinstance(workspace, Settings):
        return Workspace.from_settings(workspace)
    if isinstance(workspace, Workspace):
        return workspace
    raise InvalidArgument(f"workspace must be a pytest_drt.Workspace or Settings, got {workspace!r}")


def _max_obstacles(value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InvalidArgument(f"max_obstacles must be a whole number >= 0 or None, got {value!r}")
    return value


@st.composite
def _cells(draw: st.DrawFn, allowed: tuple[Cell, ...], max_obstacles: int | None) -> list[Cell]:
    """Obstacle cells, row-major: a coin per cell that can hold one (each shrinks to "free"), then,
    past ``max_obstacles``, a uniform choice of that many of them."""
    coins = draw(st.lists(st.booleans(), min_size=len(allowed), max_size=len(allowed)))
    cells = [cell for cell, coin in zip(allowed, coins) if coin]
    if max_obstacles is not None and len(cells) > max_obstacles:
        kept = draw(st.lists(st.sampled_from(cells), min_size=max_obstacles, max_size=max_obstacles, unique=True))
        cells = sorted(kept)
    return cells


def _cell_strategy(workspace: Workspace, max_obstacles: int | None) -> st.SearchStrategy[list[Cell]]:
    return _cells(cells_of(workspace.can_hold), max_obstacles)


def obstacle_matrices(
    grid: tuple[int, int] | None = None,
    *,
    region: tuple[float, float] | tuple[float, float, float, float] | None = None,
    start: tuple[float, float] | None = None,
    goal: tuple[float, float] | None = None,
    workspace: Workspace | Settings | None = None,
    max_obstacles: int | None = None,
) -> st.SearchStrategy[np.ndarray]:
    """A Hypothesis strategy of obstacle matrices: bool numpy arrays (rows, cols), True = obstacle,
    row 0 at the lowest y, the layouts a campaign plans.

    ``grid`` (default ``(9, 9)``), ``region`` (default ``(100, 100)``, or ``(xmin, ymin, xmax,
    ymax)``), ``start`` and ``goal`` mean what they mean in ``@pytest.mark.drt`` and raise the same
    :class:`pytest_drt.SettingsError` for a bad value; or pass ``workspace=`` (a
    :class:`pytest_drt.Workspace` or :class:`pytest_drt.Settings`) instead of them. A cell whose
    circle would cover the start or the goal never holds an obstacle.

    Each cell that can hold an obstacle gets one with probability 1/2 (the campaigns' ``initial``);
    with ``max_obstacles``, a layout with more keeps that many of them, chosen uniformly. Every
    cell shrinks towards "free": the minimal example is the empty layout, and a failing layout
    shrinks to one with fewer obstacles. A matrix prints as the call that builds it,
    ``Workspace(...).matrix([(row, col), ...])``.
    """
    chosen = _workspace(workspace, grid, region, start, goal)
    return _cell_strategy(chosen, _max_obstacles(max_obstacles)).map(chosen.matrix)


def scenarios(
    grid: tuple[int, int] | None = None,
    *,
    region: tuple[float, float] | tuple[float, float, float, float] | None = None,
    start: tuple[float, float] | None = None,
    goal: tuple[float, float] | None = None,
    workspace: Workspace | Settings | None = None,
    max_obstacles: int | None = None,
    seeds: st.SearchStrategy[int] | int | None = None,
) -> st.SearchStrategy[Scenario]:
    """A Hypothesis strategy of :class:`pytest_drt.Scenario` objects, what a planner gets in a
    campaign: an obstacle layout from :func:`obstacle_matrices` (same arguments) and a planner seed
    ``scenario.seed`` from ``seeds`` (default: integers in [1, 2^31 - 1], shrinking towards 1; an
    int fixes the seed).

    The verdicts are yours to check in the test body, e.g. with :func:`pytest_drt.judge`.
    """
    chosen = _workspace(workspace, grid, region, start, goal)
    if seeds is None:
        seed_strategy = SEEDS
    elif isinstance(seeds, st.SearchStrategy):
        seed_strategy = seeds
    elif isinstance(seeds, int) and not isinstance(seeds, bool):
        seed_strategy = st.just(seeds)
    else:
        raise InvalidArgument(f"seeds must be a strategy of integers, an int or None, got {seeds!r}")
    matrices = obstacle_matrices(workspace=chosen, max_obstacles=max_obstacles)
    return st.builds(chosen.scenario, matrix=matrices, seed=seed_strategy)


def length_score(quality: float | None) -> float | None:
    """The score :class:`TargetedSearch` asks Hypothesis to maximise for a scenario of quality Q:
    the path length 1/Q for ``ok`` and ``budget`` verdicts, the largest finite float for a failure
    (Q = 0: worse than any path), None (no ``target()`` call) for an accepted verdict without a
    length score."""
    if quality is None or math.isnan(quality):
        return None
    if quality <= 0:
        return sys.float_info.max
    score = 1.0 / quality
    return score if math.isfinite(score) else sys.float_info.max


class _Stopped(BaseException):
    """Raised in the Hypothesis thread to end its run: not an Exception, so Hypothesis does not take
    it for a failure of the property, and lets it through at once."""


class _Failed(BaseException):
    """Carries an exception of the property's body out of Hypothesis at once (an Exception would
    be replayed as a failing example first)."""

    def __init__(self, error: Exception) -> None:
        super().__init__(error)
        self.error = error


_STOP = object()
_START = object()

PrngStates = tuple[Any, Any]


def _prng_states() -> PrngStates:
    return random.getstate(), np.random.get_state()


def _set_prng_states(states: PrngStates) -> None:
    random.setstate(states[0])
    np.random.set_state(states[1])


@contextlib.contextmanager
def _prngs_kept() -> Iterator[None]:
    """Undo on exit what happened meanwhile to the global ``random`` and ``numpy.random`` states:
    Hypothesis seeds them at each example and restores them at the end of its run, in its own
    thread, and the campaign's planner (with ``seed_globals=False``) and the test around it must
    not see that."""
    states = _prng_states()
    try:
        yield
    finally:
        _set_prng_states(states)


class _Channel:
    """What the campaign's thread and the Hypothesis thread share (never the strategy itself, so
    that the strategy can be garbage-collected while the thread waits)."""

    def __init__(self) -> None:
        self.to_campaign: queue.SimpleQueue[tuple[str, Any]] = queue.SimpleQueue()
        """("matrix", matrix), then ("done", None) or ("error", exception)."""
        self.to_search: queue.SimpleQueue[object] = queue.SimpleQueue()
        """A quality (float or None) per matrix, or _STOP."""
        self.stopped = False
        self.kept: PrngStates | None = None
        """The global random states when the run was told to stop, put back once Hypothesis has
        restored its own."""

    def exchange(self, matrix: np.ndarray) -> float | None:
        """In the Hypothesis thread: hand ``matrix`` to the campaign and wait for its quality."""
        if self.stopped:
            raise _Stopped
        self.to_campaign.put(("matrix", matrix))
        reply = self.to_search.get()
        if reply is _STOP:
            self.stopped = True
            self.kept = _prng_states()
            raise _Stopped
        return reply  # type: ignore[return-value]

    def stop(self) -> None:
        """End the Hypothesis run at its next exchange. Safe from a finalizer or a garbage
        collection in any thread: ``SimpleQueue.put`` is reentrant and never blocks."""
        self.to_search.put(_STOP)


def _property(channel: _Channel, matrices: st.SearchStrategy[np.ndarray], settings: Settings) -> Callable[[], None]:
    """The Hypothesis property the search runs: each example hands its matrix to the campaign and
    targets the length score of the quality it gets back."""

    @hypothesis.settings(
        hypothesis.settings.get_profile("default"),  # not the user's profile: the same layouts everywhere
        max_examples=settings.iterations,
        database=None,
        derandomize=False,  # the seed below decides
        deadline=None,
        phases=(Phase.generate, Phase.target),
        suppress_health_check=list(HealthCheck),
        report_multiple_bugs=False,
        verbosity=Verbosity.quiet,
        print_blob=False,
    )
    @hypothesis.seed(settings.seed)
    @hypothesis.given(matrices)
    def search(matrix: np.ndarray) -> None:
        quality = channel.exchange(matrix)
        try:
            score = length_score(quality)
            if score is not None:
                hypothesis.target(score, label="path length")
        except Exception as error:  # not a failure to replay: end the run, propose() raises it
            raise _Failed(error) from error

    return search


def _run(channel: _Channel, matrices: st.SearchStrategy[np.ndarray], settings: Settings) -> None:
    """The Hypothesis thread: run the property; always end with a message to the campaign."""
    try:
        _property(channel, matrices, settings)()
    except _Stopped:
        if channel.kept is not None:
            _set_prng_states(channel.kept)
    except _Failed as failed:
        channel.to_campaign.put(("error", failed.error))
        return
    except BaseException as error:  # re-raised in the campaign's thread by propose()
        channel.to_campaign.put(("error", error))
        return
    channel.to_campaign.put(("done", None))


class TargetedSearch(SearchStrategy):
    """``strategy="hypothesis"``: Hypothesis' targeted property-based testing as a search strategy.

    A daemon thread runs a Hypothesis property over :func:`obstacle_matrices` of the campaign's
    workspace (``max_examples=iterations``, no database, no shrinking: phases generate and
    target, seeded with the campaign seed). Each example hands its matrix to the campaign
    (:meth:`propose` returns it alone) and waits for :meth:`observe` to give back its quality;
    it then calls ``hypothesis.target()`` with :func:`length_score` (label ``"path length"``), so
    Hypothesis climbs towards longer paths and failures. The same settings and the same qualities
    give the same matrices. When Hypothesis has run its examples (or has seen every layout there
    is), :meth:`propose` returns ``[]``; an exception in the thread is re-raised by :meth:`propose`
    (or by :meth:`observe` of the last example, or :meth:`close`).

    The two threads take turns: the Hypothesis thread runs only while :meth:`propose`,
    :meth:`observe` or :meth:`close` wait for it (:meth:`observe` waits until the next example is
    ready), never while the campaign plans or shrinks, and what Hypothesis does meanwhile to the
    global ``random`` and ``numpy.random`` states is undone when they return.

    The thread starts at the first :meth:`propose` and ends when Hypothesis is done (after the
    ``iterations``-th quality :meth:`observe` waits for it); at :meth:`close` (waited for); or,
    for a campaign that stopped early without calling :meth:`close`, soon after the strategy is
    garbage-collected, or at the interpreter's exit. There is no profile X.
    """

    name = "hypothesis"

    def __init__(self, settings: Settings, workspace: Workspace | None = None) -> None:
        self.settings = settings
        self.workspace = Workspace.from_settings(settings) if workspace is None else workspace
        self._matrices = obstacle_matrices(workspace=self.workspace)
        self._channel = _Channel()
        self._thread: threading.Thread | None = None
        self._next: tuple[str, Any] | None = None
        """The Hypothesis thread's last message, not yet acted on."""
        self._proposed = 0
        self._waiting = False
        """A matrix was proposed and its quality is not back yet."""
        self._finished = False
        self._finalizer = weakref.finalize(self, self._channel.stop)

    @property
    def profile(self) -> np.ndarray | None:
        """None: Hypothesis keeps no test profile."""
        return None

    @property
    def thread(self) -> threading.Thread | None:
        """The Hypothesis thread (None before the first :meth:`propose`)."""
        return self._thread

    def propose(self) -> list[np.ndarray]:
        """The next example's matrix, alone; ``[]`` once Hypothesis is done. Re-raises what went
        wrong in the Hypothesis thread."""
        if self._finished:
            return []
        if self._waiting:  # the last matrix was never observed: it gave no signal
            self._answer(None)
        if self._next is None:  # the first call
            self._answer(_START)
        assert self._next is not None
        kind, payload = self._next
        self._next = None
        if kind == "matrix":
            self._waiting = True
            self._proposed += 1
            return [payload]
        self._finished = True
        self._finalizer.detach()
        if self._thread is not None:
            self._thread.join()  # it has sent its last message: nothing left but returning
        if kind == "error":
            raise payload
        return []

    @classmethod
    def from_settings(cls, settings: Settings, rng: np.random.Generator) -> TargetedSearch:
        """The registry's factory: Hypothesis is derandomised from the campaign seed, not ``rng``."""
        return cls(settings)

    def observe(self, outcomes: Sequence[ScenarioRecord]) -> None:
        """Give the proposed matrix's quality back to its Hypothesis example (None: no signal) and
        wait for the next example. After the ``iterations``-th, the campaign is done: end the
        thread (:meth:`close`)."""
        if not self._waiting:
            return
        quality = outcomes[0].quality if len(outcomes) else None
        self._answer(None if quality is None else float(quality))
        if self._proposed >= self.settings.iterations:
            self.close()

    def _answer(self, reply: object) -> None:
        """Hand ``reply`` (a quality, or _START: start the thread) to the Hypothesis thread and wait
        for its next message."""
        self._waiting = False
        with _prngs_kept():
            if reply is not _START:
                self._channel.to_search.put(reply)
            elif self._thread is None:
                self._thread = threading.Thread(
                    target=_run,
                    args=(self._channel, self._matrices, self.settings),
                    name=f"{THREAD_NAME} (seed {self.settings.seed})",
                    daemon=True,
                )
                self._thread.start()
            self._next = self._channel.to_campaign.get()

    def close(self) -> None:
        """End the Hypothesis thread and wait for it (up to :data:`JOIN_SECONDS`); later
        :meth:`propose` calls return ``[]``. Re-raises an exception the thread ended with that
        :meth:`propose` has not raised. Safe to call more than once, or before any :meth:`propose`."""
        self._finished = True
        self._waiting = False
        messages = [] if self._next is None else [self._next]
        self._next = None
        thread = self._thread
        with _prngs_kept():
            if self._finalizer.detach() is not None:
                self._channel.stop()
            if thread is not None and thread is not threading.current_thread():
                thread.join(JOIN_SECONDS)
        while True:
            try:
                messages.append(self._channel.to_campaign.get_nowait())
            except queue.Empty:
                break
        for kind, payload in messages:
            if kind == "error":
                raise payload

    def __enter__(self) -> TargetedSearch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
