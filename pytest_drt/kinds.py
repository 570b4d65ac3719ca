"""The verdict kinds: one registry that the oracle, the settings, the messages, the report, the
schema and the docs read. A new kind is one entry here plus the check that gives it.

Pure Python (no numpy), so that settings validation at collection time stays light.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class VerdictKind:
    """One verdict kind: what it means and how the rest of the package treats it."""

    name: str
    meaning: str
    """What happened, a phrase for the docs and the reference."""
    scored: bool = False
    """Its quality is 1/length (``ok``, ``budget``); any other verdict's is 0, or none when accepted."""
    has_length: bool = True
    """Its verdict can carry a path length (``error`` never does): the report's length plot draws
    the kinds without one on a strip of their own."""
    kept_points: tuple[int, ...] = ()
    """Offsets from the point index its verdict names (``Verdict.segment`` or ``Verdict.point``)
    of the points kept when a long path is thinned for drawing."""
    needs_isolation: bool = False
    """Only a planner call in a worker process can end this way (``isolate`` or ``workers`` > 1)."""
    failing: bool = True
    """A failure unless ``fail_on`` leaves it out; ``ok`` and ``unsolvable`` never are."""
    rated: bool = False
    """``min_fail_rate`` may waive it: a sampling planner's seed rightly decides how good its answer
    is (``budget``, ``suboptimal``) or whether one came in time (``no_path``, ``timeout``). The
    others are wrong answers (a collision, a crash, a malformed path), which fail at any rate."""
    joins_ends: bool = True
    """Its path runs from the start to the goal, so its length is a length the budget can judge
    (``endpoints``'s is not: a message gives it without the budget)."""
    locates: bool = False
    """Its words say where or how the answer failed (a segment and cell, a point, an exception):
    a minimal layout that fails in other words gets a line of its own (``minimal why:``). The
    others' words give lengths, which the minimal verdict's line gives already."""


KINDS: tuple[VerdictKind, ...] = (
    VerdictKind(
        "crash",
        "with `isolate=True` or `workers` > 1: the planner took its worker process down (segfault, abort, "
        "`os._exit`, SIGKILL); the signal or exit code and the worker's last output lines are kept",
        has_length=False,
        needs_isolation=True,
        locates=True,
    ),
    VerdictKind("timeout", "the call ran past `timeout` seconds", has_length=False, rated=True),
    VerdictKind(
        "error",
        "the planner raised anything but KeyboardInterrupt (`SystemExit`, `MemoryError`, `GeneratorExit` "
        "included; the traceback is kept, cut to 20 kB)",
        has_length=False,
        locates=True,
    ),
    VerdictKind(
        "unsolvable",
        "it returned `None` or an empty path, and rightly: no path exists for the robot (its disc cannot get "
        "from start to goal); not a failure",
        has_length=False,
        failing=False,
    ),
    VerdictKind(
        "no_path",
        "it returned `None` or an empty path where a path exists (the message gives its length)",
        has_length=False,
        rated=True,
    ),
    VerdictKind("invalid", "not a finite k x 2 array of numbers with k >= 2", has_length=False, locates=True),
    VerdictKind(
        "endpoints",
        "first or last point further than 1e-6 x max(width, height) from start or goal",
        joins_ends=False,
        locates=True,
    ),
    VerdictKind(
        "bounds",
        "a point outside the region (same tolerance; for a disc robot, its centre: the disc may overhang the edge)",
        kept_points=(0,),
        locates=True,
    ),
    VerdictKind(
        "collision",
        "a segment passes strictly closer than r + `robot_radius` to a circle's centre (beyond the touching "
        "tolerance): exact segment-to-point distance, not sampled",
        kept_points=(0, 1),
        locates=True,
    ),
    VerdictKind("budget", "polyline length > budget", scored=True, rated=True),
    VerdictKind(
        "suboptimal",
        "with `ratio=k`: polyline length > k x the layout's shortest path for the robot",
        scored=True,
        rated=True,
    ),
    VerdictKind("ok", "none of the above", scored=True, failing=False),
)
"""Every verdict kind, in the order they are checked: how the call ended (``crash``, ``timeout``,
``error``), then the oracle's checks of the answer."""

KIND = {kind.name: kind for kind in KINDS}
"""The kinds by name."""

VERDICT_KINDS: tuple[str, ...] = tuple(kind.name for kind in KINDS)
"""Every verdict kind's name, in the order they are checked."""

FAILING_KINDS: tuple[str, ...] = tuple(kind.name for kind in KINDS if kind.failing)
"""Every kind but ``ok`` and ``unsolvable``: the kinds ``fail_on`` chooses from (all of them by default)."""

SCORED_KINDS = frozenset(kind.name for kind in KINDS if kind.scored)
"""Verdicts whose quality is 1/length; every other verdict has quality 0 (or, when accepted, none)."""

RATED_KINDS = frozenset(kind.name for kind in KINDS if kind.rated)
"""Verdicts ``min_fail_rate`` may waive; any other failure fails the test on one seed."""

LENGTHLESS_KINDS: tuple[str, ...] = tuple(kind.name for kind in KINDS if not kind.has_length)
"""Verdicts that never carry a path length, in the oracle's order."""
