"""Where a running campaign is, and what stops it: progress events for a display, the campaign's
time limit (``max_time``), a request to stop from another thread, and the interruption that
carries what was found so far.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from .result import Result


@dataclass(frozen=True)
class Progress:
    """Where a running campaign is, for a progress display (the plugin's, or your own)."""

    phase: str
    """``"replay"``, ``"search"``, ``"shrink"`` or ``"confirm"``."""
    scenarios: int
    """Search scenarios judged so far."""
    iterations: int
    failures: int
    """Failing scenarios so far (replays included)."""
    longest: float | None
    """The longest path so far."""
    elapsed: float
    remaining: float | None
    """Seconds left of ``max_time``; None without a limit."""
    calls: int = 0
    """Planner calls spent shrinking so far."""


ProgressListener = Callable[[Progress], None]
"""Hears a :class:`Progress` after every batch of scenarios and every shrinking step."""

StopListener = Callable[[Result], None]
"""Hears what a campaign had found when something stopped it early (Ctrl-C, SIGTERM, a test
harness such as pytest-timeout), before the exception goes on."""


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during a campaign: still a KeyboardInterrupt, carrying the result found so far."""

    __module__ = "builtins"  # pytest's banner then reads "CampaignInterrupted: ...", not a module path

    def __init__(self, result: Result) -> None:
        scenarios = len(result.history)
        super().__init__(
            f"the drt campaign was stopped after {scenarios} scenario{'' if scenarios == 1 else 's'}; "
            "what it had found is kept (in this exception's result, and in the reports and failure database the run "
            "has on)"
        )
        self.result = result


class StopControl:
    """A campaign's clock and brakes: ``max_time`` from its start, and ``stop``, an event another
    thread sets to stop it as Ctrl-C would (chains side by side)."""

    def __init__(self, max_time: float, stop: threading.Event | None = None) -> None:
        self.max_time = max_time
        self.started = time.perf_counter()
        self.deadline = self.started + max_time
        """perf_counter() time at which ``max_time`` is spent."""
        self.stop = stop
        self.stopped: str | None = None
        """``"max_time"`` once the time limit ended the campaign early."""

    def check(self) -> None:
        """KeyboardInterrupt once another thread asked the campaign to stop."""
        if self.stop is not None and self.stop.is_set():
            raise KeyboardInterrupt("stopped with the other chains")

    def out_of_time(self) -> bool:
        """True (and the campaign marked stopped) once ``max_time`` is spent; KeyboardInterrupt
        once another thread asked the campaign to stop."""
        self.check()
        if self.stopped is None and time.perf_counter() >= self.deadline:
            self.stopped = "max_time"
        return self.stopped is not None

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    @property
    def remaining(self) -> float | None:
        """Seconds left of ``max_time``; None without a limit."""
        if math.isinf(self.max_time):
            return None
        return max(self.deadline - time.perf_counter(), 0.0)
