"""Where a finished campaign goes: the report, the failure database, JUnit and other plugins'
``pytest_drt_campaign_finished`` hooks, as listeners.

The ``drt_scenarios`` fixture runs a campaign through the engine and hands every result, with its
role (``"main"``: the test's own campaign; ``"comparison"``: the random-testing one beside it), to
each sink in turn, the way pytest-benchmark hands its fixture a results sink.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

from ..wording import longest_length, number

if TYPE_CHECKING:
    import pytest

    from ..result import Result
    from .saved import SavedFailures


class Sink(Protocol):
    def receive(self, result: Result, data: dict[str, Any], role: str) -> None:
        """Take one finished (or stopped) campaign: its result and its plain data (built once)."""
        ...


class ReportSink:
    """The campaigns as report data: carried to the session's reports on the test report."""

    def __init__(self, campaigns: list[dict[str, Any]]) -> None:
        self.campaigns = campaigns

    def receive(self, result: Result, data: dict[str, Any], role: str) -> None:
        self.campaigns.append(data)


class DatabaseSink:
    """The test's own campaigns update its saved failures."""

    def __init__(self, saved: SavedFailures) -> None:
        self.saved = saved

    def receive(self, result: Result, data: dict[str, Any], role: str) -> None:
        if role == "main":
            self.saved.record(result)


class JUnitSink:
    """The test's own campaigns as JUnit properties: scenarios, longest length, budget, verdict,
    and the ratio, the layouts replayed, the confirmed rate and waived layouts when they apply."""

    def __init__(self, properties: list[tuple[str, object]]) -> None:
        self.properties = properties

    def receive(self, result: Result, data: dict[str, Any], role: str) -> None:
        if role != "main":
            return
        longest, failure, budget = longest_length(data), data["failure"], data["settings"]["budget"]
        self.properties += [
            ("drt_scenarios", data["scenarios"]),
            ("drt_worst_length", "" if longest is None else f"{longest:.6g}"),  # the summary's "longest"
            ("drt_budget", number(budget)),
            ("drt_verdict", "ok" if failure is None else failure["kind"]),
        ]
        if data["settings"].get("ratio") is not None:
            self.properties.append(("drt_ratio", number(data["settings"]["ratio"])))
            if data["worst_ratio"] is not None:
                self.properties.append(("drt_worst_ratio", f"{data['worst_ratio']:.6g}"))
        if data["replays"]:  # drt_example layouts and saved failures, planned before the search
            self.properties.append(("drt_replayed", len(data["replays"])))
        reported = [reproduction for reproduction in data["reproductions"] if not reproduction["waived"]]
        confirmation = reported[0]["confirmation"] if reported else None
        if confirmation is not None:
            self.properties.append(("drt_confirmed", f"{confirmation['failures']}/{confirmation['runs']}"))
        waived = sum(reproduction["waived"] for reproduction in data["reproductions"])
        if waived:
            self.properties.append(("drt_waived", waived))


class HookSink:
    """The test's own campaigns to other plugins: ``pytest_drt_campaign_finished(item, result)``."""

    def __init__(self, item: pytest.Item) -> None:
        self.item = item

    def receive(self, result: Result, data: dict[str, Any], role: str) -> None:
        if role == "main":
            self.item.config.hook.pytest_drt_campaign_finished(item=self.item, result=result)
