"""The planner runner: the one seam through which the engine calls a planner.

The campaign, the shrinker and confirmation hand a runner a batch of :class:`Call` (a scenario
and a trial seed) and get one :class:`Trial` back per call, in order. :class:`InProcessRunner`
loops over the batch in this process; a runner that isolates the planner in a worker process,
or spreads a batch over a pool or a cluster, implements the same two members (``run`` and the
context manager that brackets a campaign) and nothing else in the engine changes.
"""

from __future__ import annotations

import random
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Literal, Protocol

import numpy as np

from .scenario import Scenario
from .seeds import global_seed

Planner = Callable[[Scenario], Any]
"""Any callable: scenario -> list of (x, y) points, or None when it finds no path."""

Status = Literal["returned", "raised"]
"""How a call ended: the planner returned an answer, or raised (the traceback is kept)."""


@dataclass(frozen=True)
class Call:
    """One planner call to make: plan ``scenario`` with trial seed ``seed`` (``scenario.seed`` then
    is ``seed``)."""

    scenario: Scenario
    seed: int


@dataclass(frozen=True)
class Trial:
    """What one planner call gave."""

    seed: int
    """The trial seed the planner saw as ``scenario.seed`` (and the global generators were seeded from)."""
    answer: Any
    """The planner's return value (a generator is consumed into a list); None when it raised."""
    status: Status
    seconds: float
    """Wall time inside the planner."""
    traceback: str | None = None
    """The planner's traceback when ``status == "raised"``, without the runner's own frame."""


class Runner(Protocol):
    """What the engine needs from a runner. Use it as a context manager around a campaign:
    entering prepares (saves global generator states, starts workers), leaving restores."""

    def run(self, calls: Sequence[Call]) -> list[Trial]:
        """Make every call of the batch; one trial per call, in the order of ``calls``."""
        ...

    def __enter__(self) -> Runner: ...

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None: ...


def call_planner(planner: Planner, scenario: Scenario) -> Trial:
    """Call ``planner`` once on ``scenario``, in this process, and say how it went.

    An exception (or ``sys.exit``) inside the planner becomes a traceback, never a crash; a
    generator answer is consumed here, so that its exceptions count as the planner's.
    KeyboardInterrupt passes through: it stops the campaign.
    """
    started = time.perf_counter()
    try:
        answer = planner(scenario)
        if isinstance(answer, Iterator):
            answer = list(answer)
    except (Exception, SystemExit) as exc:
        lines = traceback.format_exception(type(exc), exc, exc.__traceback__.tb_next if exc.__traceback__ else None)
        return Trial(scenario.seed, None, "raised", time.perf_counter() - started, "".join(lines))
    return Trial(scenario.seed, answer, "returned", time.perf_counter() - started)


class InProcessRunner:
    """Calls the planner in this process, one call after the other.

    With ``seed_globals`` (the default), Python's ``random`` and numpy's legacy global generator
    (``np.random``) are seeded from the trial seed before every call, so planners that draw from
    them are reproducible; the states they had when the runner was entered come back when it is
    left (saving and restoring numpy's state costs about 80 us, so it happens once per campaign).
    """

    def __init__(self, planner: Planner, *, seed_globals: bool = True) -> None:
        if not callable(planner):
            raise TypeError(f"planner must be a callable taking a Scenario, got {planner!r}")
        self.planner = planner
        self.seed_globals = seed_globals
        self._saved: list[tuple[Any, Any]] = []

    def __repr__(self) -> str:
        return f"InProcessRunner({self.planner!r}, seed_globals={self.seed_globals})"

    def __enter__(self) -> InProcessRunner:
        if self.seed_globals:
            self._saved.append((random.getstate(), np.random.get_state()))
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        if self.seed_globals and self._saved:
            python_state, numpy_state = self._saved.pop()
            random.setstate(python_state)
            np.random.set_state(numpy_state)

    def run(self, calls: Sequence[Call]) -> list[Trial]:
        trials = []
        for call in calls:
            scenario = call.scenario if call.scenario.seed == call.seed else call.scenario.with_seed(call.seed)
            if self.seed_globals:
                seed = global_seed(call.seed)
                random.seed(seed)
                np.random.seed(seed)
            trials.append(call_planner(self.planner, scenario))
        return trials
