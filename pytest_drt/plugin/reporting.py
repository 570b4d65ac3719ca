"""Session-level reporting for the plugin: collects every drt test's campaigns from the test reports
(where pytest-xdist workers put them, as a JSON string), prints the terminal table, and writes the
HTML and JSON reports. Only the controlling process (or a plain session) reports.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

REPORT_ATTRIBUTE = "drt_json"
"""Name of the test report attribute carrying a drt test's campaigns as a JSON string."""

INSTALL_REPORT = 'pip install "pytest-drt[report]"'


def check_writable(option: str, given: str, path: Path) -> None:
    """Raise a UsageError now, at session start, if ``path`` (``given`` on the command line, then
    resolved) cannot be written after the run."""
    if not path.parent.is_dir():
        raise pytest.UsageError(f"{option}={given}: the directory {Path(given).parent} does not exist")
    if path.is_dir():
        raise pytest.UsageError(f"{option}={given}: that is a directory, give a file name")
    if (path.exists() and not os.access(path, os.W_OK)) or not os.access(path.parent, os.W_OK):
        raise pytest.UsageError(f"{option}={given}: cannot write there (permission denied)")


def check_matplotlib(option: str) -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise pytest.UsageError(
            f"{option} draws its plots with matplotlib, which is not installed: {INSTALL_REPORT}"
        ) from None


class DrtReporter:
    """Registered once per session in the controlling process."""

    def __init__(self, base_seed: int, html: Path | None, json_path: Path | None) -> None:
        self.base_seed = base_seed
        self.html = html
        self.json_path = json_path
        self.tests: list[dict[str, Any]] = []
        self.written: list[Path] = []
        self.interrupted = False

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        carried = getattr(report, REPORT_ATTRIBUTE, None)
        if report.when != "call" or not carried:
            return
        from ..report.data import report_entry

        campaigns = json.loads(carried)
        self.tests.append(report_entry(report.nodeid, report.outcome, report.duration, campaigns))

    def document(self) -> dict[str, Any]:
        from ..report.data import document

        return document(self.tests, self.base_seed, self.interrupted)

    def add_unfinished(self, nodeid: str, campaigns: list[dict[str, Any]]) -> None:
        """A test Ctrl-C stopped: no report was made for it, but what its campaigns found is kept."""
        from ..report.data import report_entry

        if campaigns and all(test["nodeid"] != nodeid for test in self.tests):
            self.tests.append(report_entry(nodeid, "interrupted", 0.0, campaigns))

    @pytest.hookimpl(trylast=True)
    def pytest_sessionfinish(self, session: pytest.Session, exitstatus: int) -> None:
        self.interrupted = exitstatus == pytest.ExitCode.INTERRUPTED
        if self.json_path is None and self.html is None:
            return
        document = self.document()
        if self.json_path is not None:
            _write(self.json_path, json.dumps(document, indent=1, allow_nan=False) + "\n")
            self.written.append(self.json_path)
        if self.html is not None:
            from ..report.html import render

            _write(self.html, render(document))
            self.written.append(self.html)

    def pytest_terminal_summary(self, terminalreporter: Any) -> None:
        if not self.tests and not self.written:
            return
        if self.tests:
            from ..report.summary import summary_lines, waived_lines

            document = self.document()
            terminalreporter.write_sep("-", "drt summary")
            for line in summary_lines(document) + waived_lines(document):
                terminalreporter.write_line(line)
        for path in self.written:
            terminalreporter.write_line(f"drt report: {path}")


def _write(path: Path, text: str) -> None:
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(text, encoding="utf-8")
    os.replace(temporary, path)
