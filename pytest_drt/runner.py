"""The planner runner: the one seam through which the engine calls a planner.

The campaign, the shrinker and confirmation hand a runner a batch of :class:`Call` (a scenario
and a trial seed) and get one :class:`Trial` back per call, in order. :class:`InProcessRunner`
loops over the batch in this process; :class:`pytest_drt.worker.WorkerRunner` makes the calls in
a worker process that survives crashes and hangs. A runner that spreads a batch over a pool or a
cluster implements the same two members (``run`` and the context manager that brackets a
campaign) and nothing else in the engine changes.
"""

from __future__ import annotations

import contextlib
import io
import math
import random
import signal
import sys
import threading
import time
import traceback
import warnings
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from types import FrameType, TracebackType
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from .scenario import Scenario
from .seeds import global_seed

Planner = Callable[[Scenario], Any]
"""Any callable: scenario -> list of (x, y) points, or None when it finds no path."""

Status = Literal["returned", "raised", "timeout", "crashed"]
"""How a call ended: the planner returned an answer, raised (the traceback is kept), ran past
``timeout``, or took its worker process down (isolation only)."""

OUTPUT_LINES = 20
"""Lines of a call's printed output kept with its trial (the last ones)."""

LINE_CHARACTERS = 500
"""Characters kept of each of those lines."""

TEXT_CHARACTERS = 20_000
"""Characters kept of a traceback or any other text from the planner (its head and its tail)."""

TRACEBACK_LINE = 2_000
"""Characters kept of each line of a traceback (an exception's message can be megabytes long)."""


@dataclass(slots=True)
class Call:
    """One planner call to make: plan ``scenario`` with trial seed ``seed`` (``scenario.seed`` then
    is ``seed``)."""

    scenario: Scenario
    seed: int


@dataclass(slots=True)
class Trial:
    """What one planner call gave (read-only by convention: see
    :class:`~pytest_drt.records.TrialRecord`)."""

    seed: int
    """The trial seed the planner saw as ``scenario.seed`` (and the global generators were seeded from)."""
    answer: Any
    """The planner's return value (a generator is consumed into a list); None when it did not return."""
    status: Status
    seconds: float
    """Wall time inside the planner."""
    traceback: str | None = None
    """The planner's traceback when ``status == "raised"``, without the runner's own frame (capped)."""
    output: str = ""
    """The last lines the call printed (stdout and stderr as written; see :data:`OUTPUT_LINES`)."""
    detail: str = ""
    """For ``timeout`` and ``crashed``: what happened (the limit, the signal or exit code)."""


@dataclass(frozen=True)
class Unpicklable:
    """Stands in for a planner answer that a worker process could not send back; judged ``invalid``."""

    text: str


@runtime_checkable
class Runner(Protocol):
    """What the engine needs from a runner. Use it as a context manager around a campaign:
    entering prepares (saves global generator states, starts workers), leaving restores and stops
    everything it started."""

    parallelism: int
    """How many calls it makes at once (1: one after the other); batches are planned this wide."""

    def run(self, calls: Sequence[Call]) -> list[Trial]:
        """Make every call of the batch; one trial per call, in the order of ``calls``."""
        ...

    def __enter__(self) -> Runner: ...

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None: ...


def check_planner(planner: Any) -> None:
    """TypeError unless ``planner`` is callable (every runner checks it when built)."""
    if not callable(planner):
        raise TypeError(f"planner must be a callable taking a Scenario, got {planner!r}")


def unsendable(trial: Trial, error: Exception) -> Trial:
    """``trial`` with its answer, which could not be pickled (``error``), replaced by what a worker
    process sends back instead: the points the oracle reads of it (an iterable of points that holds
    a lock, say, is judged as in process), else an :class:`Unpicklable` saying why not."""
    from .oracle import as_points

    with np.errstate(all="ignore"):  # as the oracle reads it: huge numbers overflow without a warning
        points, _ = as_points(trial.answer)
    if points is not None:
        return replace(trial, answer=points)
    text = f"an answer of type {type(trial.answer).__name__} that cannot be sent back ({error})"
    return replace(trial, answer=Unpicklable(text))


def cap_text(text: str, limit: int = TEXT_CHARACTERS) -> str:
    """``text`` itself when it has at most ``limit`` characters; else its head and its tail (about
    ``limit`` characters together) with ``"\n... [N characters cut] ...\n"`` between them."""
    if len(text) <= limit:
        return text
    head = limit // 2
    tail = limit - head
    return f"{text[:head]}\n... [{len(text) - head - tail} characters cut] ...\n{text[len(text) - tail :]}"


def cap_traceback(text: str) -> str:
    """A traceback with every line cut to :data:`TRACEBACK_LINE` characters (so its last line still
    starts with the exception's type), then the whole cut to :data:`TEXT_CHARACTERS`."""
    return cap_text("\n".join(cut_line(line, TRACEBACK_LINE) for line in text.split("\n")))


def cut_line(line: str, limit: int) -> str:
    """``line`` cut to ``limit`` characters, saying how many were cut."""
    if len(line) <= limit:
        return line
    return f"{line[:limit]} ... [{len(line) - limit} characters cut]"


class TailBuffer(io.TextIOBase):
    """A text stream that keeps only the last :data:`OUTPUT_LINES` lines written to it, each cut
    to :data:`LINE_CHARACTERS`: a planner printing thousands of lines costs no memory."""

    def __init__(self) -> None:
        self.lines: deque[str] = deque(maxlen=OUTPUT_LINES)
        self.partial = ""
        self.total = 0

    def clear(self) -> None:
        """Forget everything written so far."""
        if self.total:
            self.lines.clear()
            self.partial = ""
            self.total = 0

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self.total += len(text)
        parts = (self.partial + text).split("\n")
        self.partial = parts.pop()[-LINE_CHARACTERS:]
        self.lines.extend(part[:LINE_CHARACTERS] for part in parts[-OUTPUT_LINES:])
        return len(text)

    def text(self) -> str:
        if not self.total:
            return ""
        lines = [*self.lines, self.partial] if self.partial else list(self.lines)
        return "\n".join(lines[-OUTPUT_LINES:])


_SPARE = threading.local()
"""Each thread's spare :class:`TailBuffer`: a call borrows it (or makes one) and gives it back, so
the usual call makes no new stream (1.4 us each)."""


def _borrow_buffer() -> TailBuffer:
    """This thread's spare buffer, emptied (a new one when a call already holds it)."""
    buffer: TailBuffer | None = _SPARE.__dict__.pop("buffer", None)
    if buffer is None:
        return TailBuffer()
    buffer.clear()
    return buffer


def tail_lines(text: str) -> str:
    """The last :data:`OUTPUT_LINES` lines of ``text``, each cut to :data:`LINE_CHARACTERS`."""
    buffer = TailBuffer()
    buffer.write(text)
    return buffer.text()


HARNESS_MODULE = "_pytest.outcomes"
"""Where pytest's outcome exceptions live (their base class does; pytest names the classes
themselves ``builtins``): raised inside a planner call (pytest-timeout's signal method,
``pytest.skip``) they end the test, they are not the planner's error."""


class PlannerTimeout(BaseException):
    """Raised inside a planner that ran past its timeout (in-process runs)."""


def call_planner(planner: Planner, scenario: Scenario, timeout: float = math.inf, *, capture: bool = True) -> Trial:
    """Call ``planner`` once on ``scenario``, in this process, and say how it went.

    Any exception (``SystemExit``, ``GeneratorExit`` and other BaseExceptions included) inside the
    planner becomes a traceback, never a crash; a generator answer is consumed here, so that its
    exceptions count as the planner's. With ``capture``, what the call prints through Python's
    ``sys.stdout`` and ``sys.stderr`` is kept, its last lines only (a worker process captures its
    file descriptors instead). KeyboardInterrupt passes through: it stops the
    campaign, like Ctrl-C. With a finite ``timeout`` (seconds) the call is interrupted by SIGALRM
    when it runs longer (see :class:`Alarm` for what that can and cannot stop).
    """
    if not capture:
        return _call(planner, scenario, timeout, None)
    output = _borrow_buffer()
    trial = _call(planner, scenario, timeout, output)
    _SPARE.buffer = output  # not given back when the call raised past us: the next call makes one
    return trial


def _call(planner: Planner, scenario: Scenario, timeout: float, output: TailBuffer | None) -> Trial:
    """:func:`call_planner`, with ``sys.stdout`` and ``sys.stderr`` going to ``output`` (None: left alone)."""
    started = time.perf_counter()
    streams = sys.stdout, sys.stderr
    try:
        if output is not None:
            sys.stdout = sys.stderr = output
        with Alarm(timeout) if math.isfinite(timeout) else NO_ALARM:
            answer = planner(scenario)
            if type(answer) not in _PLAIN_ANSWERS and isinstance(answer, Iterator):
                answer = list(answer)
    except PlannerTimeout:
        sys.stdout, sys.stderr = streams
        detail = f"the planner call ran past timeout={timeout:g}s and was interrupted"
        return Trial(scenario.seed, None, "timeout", time.perf_counter() - started, None, _text(output), detail)
    except KeyboardInterrupt:
        sys.stdout, sys.stderr = streams
        raise
    except BaseException as exc:  # noqa: B036 - a planner's SystemExit or GeneratorExit is its failure
        sys.stdout, sys.stderr = streams
        if any(base.__module__ == HARNESS_MODULE for base in type(exc).__mro__):  # pytest-timeout, pytest.skip
            raise
        lines = traceback.format_exception(type(exc), exc, exc.__traceback__.tb_next if exc.__traceback__ else None)
        seconds = time.perf_counter() - started
        return Trial(scenario.seed, None, "raised", seconds, cap_traceback("".join(lines)), _text(output))
    sys.stdout, sys.stderr = streams
    return Trial(scenario.seed, answer, "returned", time.perf_counter() - started, None, _text(output))


def _text(output: TailBuffer | None) -> str:
    return "" if output is None else output.text()


NO_ALARM = contextlib.nullcontext()
_PLAIN_ANSWERS = frozenset({list, tuple, np.ndarray, type(None)})
"""Answer types that are no iterator: the ABC check is skipped for them."""


class Alarm:
    """A per-call timeout in this process: SIGALRM interrupts the planner with PlannerTimeout.

    It works only in the main thread, stops Python code and blocking calls that return on a signal
    (``time.sleep``, I/O), and cannot stop a C extension that never returns to the interpreter.
    When SIGALRM already belongs to someone else (pytest-timeout's signal method) the call runs
    without a timeout and a warning says so once: use ``isolate=True`` for a timeout that always holds.
    """

    warned = False

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.armed = False
        self.previous: Any = None

    def __enter__(self) -> Alarm:
        if not math.isfinite(self.timeout):
            return self
        if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
            return self._decline("the planner runs outside the main thread")
        previous = signal.getsignal(signal.SIGALRM)
        if previous not in (signal.SIG_DFL, signal.SIG_IGN, None) or signal.getitimer(signal.ITIMER_REAL)[0] > 0:
            return self._decline("SIGALRM is in use (pytest-timeout's signal method?)")
        self.previous = previous
        signal.signal(signal.SIGALRM, self._expire)
        self.armed = True
        signal.setitimer(signal.ITIMER_REAL, self.timeout)
        return self

    def _expire(self, signum: int, frame: FrameType | None) -> None:
        if self.armed:
            self.armed = False
            raise PlannerTimeout

    def __exit__(self, *exc: object) -> None:
        if self.previous is None:
            return
        self.armed = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, self.previous)
        self.previous = None

    def _decline(self, why: str) -> Alarm:
        if not Alarm.warned:
            Alarm.warned = True
            warnings.warn(
                f"pytest-drt: timeout={self.timeout:g}s cannot be enforced in this process ({why}); "
                "use isolate=True for a timeout that always holds",
                RuntimeWarning,
                stacklevel=4,
            )
        return self


class InProcessRunner:
    """Calls the planner in this process, one call after the other.

    With ``seed_globals`` (the default), Python's ``random`` and numpy's legacy global generator
    (``np.random``) are seeded from the trial seed before every call, so planners that draw from
    them are reproducible; the states they had when the runner was entered come back when it is
    left (saving and restoring numpy's state costs about 80 us, so it happens once per campaign).
    ``timeout`` (seconds) interrupts a call that runs longer, as far as :class:`Alarm` can.
    """

    parallelism = 1

    def __init__(self, planner: Planner, *, seed_globals: bool = True, timeout: float = math.inf) -> None:
        check_planner(planner)
        self.planner = planner
        self.seed_globals = seed_globals
        self.timeout = timeout
        self._saved: list[tuple[Any, Any]] = []

    def __repr__(self) -> str:
        return f"InProcessRunner({self.planner!r}, seed_globals={self.seed_globals}, timeout={self.timeout:g})"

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
                seed_generators(call.seed)
            trials.append(call_planner(self.planner, scenario, self.timeout))
        return trials


def seed_generators(seed: int) -> None:
    """Seed Python's ``random`` and numpy's legacy global generator for a trial."""
    value = global_seed(seed)
    random.seed(value)
    np.random.seed(value % 2**32)  # numpy takes 32 bits; a drt_example seed may be larger
