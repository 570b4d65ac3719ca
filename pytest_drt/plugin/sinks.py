"""Where a finished campaign goes: the report, the failure database and JUnit, as listeners.

The ``drt_scenarios`` fixture runs a campaign through the engine and hands every result, with its
role (``"main"``: the test's own campaign; ``"comparison"``: the random-testing one beside it), to
each sink in turn, the way pytest-benchmark hands its fixture a results sink.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from ..result import Result
    from .fixture import SavedFailures


class Sink(Protocol):
    def receive(self, result: Result, role: str) -> None:
        """Take one finished (or stopped) campaign."""
        ...


class ReportSink:
    """The campaigns as report data: carried to the session's reports on the test report."""

    def __init__(self, campaigns: list[dict[str, Any]], rerun: str) -> None:
        self.campaigns = campaigns
        self.rerun = rerun

    def receive(self, result: Result, role: str) -> None:
        from ..report.data import campaign_data

        self.campaigns.append(campaign_data(result, role, rerun=self.rerun))


class DatabaseSink:
    """The test's own campaigns update its saved failures."""

    def __init__(self, saved: SavedFailures) -> None:
        self.saved = saved

    def receive(self, result: Result, role: str) -> None:
        if role == "main":
            self.saved.record(result)


class JUnitSink:
    """The test's own campaigns as JUnit properties: scenarios, longest length, budget, verdict,
    and the confirmed rate and waived layouts when they apply."""

    def __init__(self, properties: list[tuple[str, object]]) -> None:
        self.properties = properties

    def receive(self, result: Result, role: str) -> None:
        if role != "main":
            return
        from ..report.data import longest

        path = longest(result.history)
        failure = result.failure
        self.properties += [
            ("drt_scenarios", len(result.history)),
            ("drt_worst_length", "" if path is None else f"{path.length:.6g}"),
            ("drt_budget", f"{result.settings.budget:g}"),
            ("drt_verdict", "ok" if failure is None else failure.kind),
        ]
        reproduction = result.reproduction
        if reproduction is not None and reproduction.confirmation is not None:
            confirmation = reproduction.confirmation
            self.properties.append(("drt_confirmed", f"{confirmation.failures}/{confirmation.runs}"))
        if result.waived:
            self.properties.append(("drt_waived", len(result.waived)))
