"""pytest-drt: falsify robot path planners with Dynamic Random Testing.

``falsify(planner, budget=130)`` runs a campaign without pytest; the pytest plugin offers the
same through ``@pytest.mark.drt(budget=130)`` and the ``drt_scenarios`` fixture.

Attributes load lazily, so that importing the plugin does not import numpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS = {
    "falsify": "campaign",
    "run_campaign": "campaign",
    "compare_with_random": "campaign",
    "CampaignInterrupted": "campaign",
    "call_planner": "runner",
    "Call": "runner",
    "Trial": "runner",
    "Runner": "runner",
    "InProcessRunner": "runner",
    "Settings": "settings",
    "SettingsError": "settings",
    "DrtVacuousWarning": "settings",
    "DrtStoppedWarning": "result",
    "Progress": "campaign",
    "WorkerRunner": "worker",
    "PlannerNotPicklable": "worker",
    "make_settings": "settings",
    "Scenario": "scenario",
    "Workspace": "scenario",
    "Occupancy": "scenario",
    "Circle": "scenario",
    "Example": "scenario",
    "Minimal": "records",
    "Confirmation": "records",
    "Reproduction": "records",
    "TrialRecord": "records",
    "ScenarioRecord": "records",
    "Verdict": "oracle",
    "judge": "oracle",
    "Result": "result",
    "failure_message": "message",
    "register_strategy": "strategy_registry",
    "Strategy": "strategies",
    "SearchStrategy": "strategies",
}

_SUBMODULES = ("ompl",)

__all__ = [
    "Call",
    "CampaignInterrupted",
    "Circle",
    "DrtVacuousWarning",
    "DrtStoppedWarning",
    "Confirmation",
    "Example",
    "InProcessRunner",
    "Minimal",
    "Occupancy",
    "PlannerNotPicklable",
    "Progress",
    "Reproduction",
    "Result",
    "Runner",
    "Scenario",
    "ScenarioRecord",
    "SearchStrategy",
    "Settings",
    "SettingsError",
    "Strategy",
    "Trial",
    "TrialRecord",
    "Verdict",
    "WorkerRunner",
    "Workspace",
    "call_planner",
    "compare_with_random",
    "failure_message",
    "falsify",
    "judge",
    "make_settings",
    "register_strategy",
    "run_campaign",
]

if TYPE_CHECKING:
    from .campaign import CampaignInterrupted, Progress, compare_with_random, falsify, run_campaign
    from .message import failure_message
    from .oracle import Verdict, judge
    from .records import Confirmation, Minimal, Reproduction, ScenarioRecord, TrialRecord
    from .result import DrtStoppedWarning, Result
    from .runner import Call, InProcessRunner, Runner, Trial, call_planner
    from .scenario import Circle, Example, Occupancy, Scenario, Workspace
    from .settings import DrtVacuousWarning, Settings, SettingsError, make_settings
    from .strategies import SearchStrategy, Strategy
    from .strategy_registry import register_strategy
    from .worker import PlannerNotPicklable, WorkerRunner


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        if name in _SUBMODULES:
            return importlib.import_module(f".{name}", __name__)
        raise AttributeError(f"module 'pytest_drt' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
