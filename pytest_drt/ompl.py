"""OMPL's geometric planners as pytest-drt planners (needs ``pip install "pytest-drt[ompl]"``).

``planner("RRT", time_limit=1.0, simplify=False, range=5.0)`` returns a callable
``scenario -> path | None``. Each call seeds OMPL from ``scenario.seed`` before building the
problem, so the same scenario gives the same path (for planners that stop at their first
solution: RRT, RRTConnect, the KPIECE family, FMT, BFMT. PRM grows its roadmap in a second
thread and anytime planners such as RRTstar or BITstar use their whole ``time_limit``: their paths
vary from run to run). Planner parameters map to OMPL's setters: ``range`` -> ``setRange``,
``goal_bias`` -> ``setGoalBias``.

States are checked in O(1) (a point can only lie in the circle of its own cell) and motions are
checked exactly, segment against circle, by a motion validator: OMPL's default validator
samples motions at a resolution and could let a segment clip a circle between two samples.
"""

from __future__ import annotations

import atexit
import math
import os
import sys
from typing import TYPE_CHECKING, Any

from . import geometry

if TYPE_CHECKING:
    from .scenario import Scenario

INSTALL_HINT = 'pip install "pytest-drt[ompl]"'

CLEARANCE = 1e-9
"""Extra distance (x the region's size) the motion validator keeps from every circle, so that
floating-point rounding can never make the oracle see a collision the planner did not."""

REFUSED = {
    "AORRTC": "in the ompl 2.0.1 bindings it reports 'Invalid goal' for a valid goal, returns a path made of the "
    "goal twice, and crashes the interpreter (segmentation fault) with a Python motion validator",
    "SORRTstar": "in the ompl 2.0.1 bindings its solve never returns, whatever the time limit, once the straight "
    "line from start to goal is free",
}
"""Planners this adapter will not run, and why (measured; tests re-check that they still misbehave)."""

_loaded: dict[str, Any] = {}
_exit_report_hidden = False


def _ompl() -> Any:
    """Import the bindings once, silence their log, and hide their exit-time leak report."""
    if not _loaded:
        try:
            from ompl import base, geometric, util
        except ImportError as exc:
            raise ImportError(f"pytest_drt.ompl needs the OMPL Python bindings: {INSTALL_HINT} ({exc})") from exc
        util.setLogLevel(util.LogLevel.LOG_NONE)
        hide_exit_report()
        _loaded.update(base=base, geometric=geometric, util=util, validator=_validator_class(base))
    return _loaded


def hide_exit_report() -> None:
    """Hide the "nanobind: leaked ..." lines the bindings print as the interpreter shuts down.

    They appear when OMPL objects outlive the program (a solved planner kept in a global, say).
    At exit, after pytest has written everything, stderr goes to /dev/null. Idempotent.
    """
    global _exit_report_hidden
    if not _exit_report_hidden:
        atexit.register(_silence_exit_report)
        _exit_report_hidden = True


def _silence_exit_report() -> None:
    try:
        sys.stderr.flush()
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
    except OSError:  # pragma: no cover - nothing left to protect
        pass


def planner_names() -> list[str]:
    """Names of the OMPL geometric planners these bindings offer."""
    modules = _ompl()
    base, geometric = modules["base"], modules["geometric"]
    return sorted(
        name
        for name in dir(geometric)
        if isinstance(getattr(geometric, name), type)
        and issubclass(getattr(geometric, name), base.Planner)
        and name not in REFUSED
    )


def _setter(name: str) -> str:
    return "set" + "".join(part[:1].upper() + part[1:] for part in name.split("_"))


THREADED_PLANNERS = frozenset({"PRM", "PRMstar"})
"""OMPL planners that grow a roadmap in a thread of their own while solving: their paths vary run to run."""
ANYTIME_PLANNERS = frozenset({"RRTstar", "InformedRRTstar", "BITstar", "PRMstar"})
"""OMPL planners that improve their path for their whole time limit: how far they get depends on the machine."""


class OmplPlanner:
    """A planner callable around one OMPL geometric planner; holds only plain settings (picklable)."""

    def __init__(self, name: str, time_limit: float, simplify: bool, params: dict[str, Any]) -> None:
        self.name = name
        self.time_limit = time_limit
        self.simplify = simplify
        self.params = dict(params)

    @property
    def drt_randomness(self) -> str | None:
        """What this planner's seed does not fix, for a not-reproduced warning: PRM's roadmap thread,
        an anytime planner's wall-clock ``time_limit``; None for the planners the seed fixes."""
        causes = []
        if self.name in THREADED_PLANNERS:
            causes.append(f"OMPL's {self.name} grows its roadmap in a second thread")
        if self.name in ANYTIME_PLANNERS:
            causes.append(f"OMPL's {self.name} improves its path until time_limit={self.time_limit:g} s of wall time")
        return "; ".join(causes) or None

    def __repr__(self) -> str:
        extra = "".join(f", {key}={value!r}" for key, value in self.params.items())
        return f"ompl.planner({self.name!r}, time_limit={self.time_limit!r}, simplify={self.simplify!r}{extra})"

    def _build(self, space_information: Any) -> Any:
        planner = getattr(_ompl()["geometric"], self.name)(space_information)
        for key, value in self.params.items():
            getattr(planner, _setter(key))(value)
        return planner

    def __call__(self, scenario: Scenario) -> list[tuple[float, float]] | None:
        modules = _ompl()
        base, geometric, util = modules["base"], modules["geometric"], modules["util"]
        util.RNG.setSeed(scenario.seed)  # before anything is built: seeds every RNG built after
        xmin, ymin, xmax, ymax = scenario.bounds
        space = base.RealVectorStateSpace(2)
        bounds = base.RealVectorBounds(2)
        bounds.setLow(0, xmin)
        bounds.setLow(1, ymin)
        bounds.setHigh(0, xmax)
        bounds.setHigh(1, ymax)
        space.setBounds(bounds)
        setup = geometric.SimpleSetup(space)
        layout = scenario.layout
        robot = scenario.robot_radius
        if robot == 0:  # a point robot: is_free, O(1)
            reach2, point_is_free = geometry.reach2(scenario.radius), geometry.point_is_free
            setup.setStateValidityChecker(lambda state: point_is_free(state[0], state[1], layout, reach2))
        else:  # a disc robot: its centre keeps r + robot_radius from every centre, near cells included
            reach2, segment_is_free = geometry.reach2(scenario.radius, robot), geometry.segment_is_free
            setup.setStateValidityChecker(
                lambda state: segment_is_free(state[0], state[1], state[0], state[1], layout, reach2)
            )
        information = setup.getSpaceInformation()
        information.setMotionValidator(modules["validator"](information, scenario))
        start, goal = space.allocState(), space.allocState()
        start[0], start[1] = scenario.start
        goal[0], goal[1] = scenario.goal
        setup.setStartAndGoalStates(start, goal)
        setup.setPlanner(self._build(information))
        setup.solve(self.time_limit)
        if not setup.haveExactSolutionPath():
            return None
        if self.simplify:
            setup.simplifySolution()
        path = setup.getSolutionPath()
        states = [path.getState(k) for k in range(path.getStateCount())]
        return [(state[0], state[1]) for state in states]


def _validator_class(base: Any) -> type:
    segment_is_free = geometry.segment_is_free

    class ExactMotionValidator(base.MotionValidator):  # type: ignore[misc]
        """Checks a motion exactly: the segment against every circle it could reach."""

        def __init__(self, information: Any, scenario: Scenario) -> None:
            super().__init__(information)
            clearance = CLEARANCE * max(scenario.workspace.width, scenario.workspace.height) + scenario.robot_radius
            self._layout = scenario.layout
            self._reach2 = geometry.reach2(scenario.radius, clearance)

        def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802 - OMPL's name
            # scenario.segment_is_free(..., clearance), its reach computed once per solve
            return segment_is_free(s1[0], s1[1], s2[0], s2[1], self._layout, self._reach2)

    return ExactMotionValidator


def planner(name: str = "RRT", *, time_limit: float = 1.0, simplify: bool = False, **params: Any) -> OmplPlanner:
    """A pytest-drt planner running OMPL's geometric planner ``name`` (RRT, RRTConnect, PRM, ...).

    ``time_limit`` is the seconds per solve; ``simplify`` runs OMPL's path simplifier on the
    solution; ``params`` go to the planner's setters (``range=5.0`` calls ``setRange(5.0)``).
    Raises ImportError without OMPL, ValueError for an unknown planner, parameter or bad limit.
    """
    if name in REFUSED:
        raise ValueError(f"OMPL planner {name!r} is not supported: {REFUSED[name]}")
    names = planner_names()
    if name not in names:
        raise ValueError(f"unknown OMPL planner {name!r}: the geometric planners are {', '.join(names)}")
    if (
        isinstance(time_limit, bool)
        or not isinstance(time_limit, (int, float))
        or not (math.isfinite(time_limit) and time_limit > 0)
    ):
        raise ValueError(f"time_limit={time_limit!r} is not allowed: time_limit must be a number of seconds > 0")
    if not isinstance(simplify, bool):
        raise ValueError(f"simplify={simplify!r} is not allowed: simplify must be True or False")
    chosen = OmplPlanner(name, float(time_limit), simplify, params)
    planner_class = getattr(_ompl()["geometric"], name)
    for key in params:
        setter = _setter(key)
        if key in ADAPTER_SETS:
            raise ValueError(f"{name}'s {key} is not a parameter: the adapter sets it ({ADAPTER_SETS[key]})")
        if not hasattr(planner_class, setter):
            known = sorted(
                param
                for attr in dir(planner_class)
                if attr[:3] == "set" and attr[3:4].isupper() and (param := _param_name(attr)) not in ADAPTER_SETS
            )
            raise ValueError(f"{name} has no parameter {key!r} (no {setter}); its setters take: {', '.join(known)}")
    _check_params(chosen)
    return chosen


ADAPTER_SETS = {
    "problem_definition": "the start, the goal and the space of each scenario",
    "name": "the planner's name, from the first argument",
}
"""Setters every planner has that the adapter calls itself: not parameters a test may give."""


def _param_name(setter: str) -> str:
    body = setter[3:]
    return "".join("_" + ch.lower() if ch.isupper() else ch for ch in body).lstrip("_")


def _check_params(chosen: OmplPlanner) -> None:
    """Apply the parameters once to a throwaway planner, so that a bad value fails here, not per scenario."""
    base = _ompl()["base"]
    space = base.RealVectorStateSpace(2)
    bounds = base.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    information = base.SpaceInformation(space)
    try:
        chosen._build(information)
    except (TypeError, ValueError, RuntimeError) as exc:
        raise ValueError(f"bad parameter for OMPL planner {chosen.name}: {exc}") from exc
