"""Hooks pytest-drt offers other plugins (added with ``pytest_addhooks``). Implement them in a
``conftest.py`` or a plugin of your own::

    def pytest_drt_campaign_finished(item, result):
        if not result.passed:
            upload(result.to_dict())
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pluggy
import pytest

if TYPE_CHECKING:
    from ..result import Result

hookspec = pluggy.HookspecMarker("pytest")


@hookspec
def pytest_drt_campaign_finished(item: pytest.Item, result: Result) -> None:
    """A drt test's campaign has ended: called once per ``drt_scenarios.check()`` (a test usually
    makes one), with the :class:`pytest_drt.Result`, whether the campaign passed, failed or was
    stopped early (``result.interrupted``), before the test's outcome is decided. The random-testing
    campaign of ``--drt-compare=random`` is not reported here. Runs in the process that ran the
    test (a pytest-xdist worker under ``-n``)."""
