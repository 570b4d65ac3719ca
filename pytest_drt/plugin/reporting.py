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

from ..files import not_regular, write_atomically

REPORT_ATTRIBUTE = "drt_json"
"""Name of the test report attribute carrying a drt test's campaigns as a JSON string."""

INSTALL_REPORT = 'pip install "pytest-drt[report]"'
CI_VARIABLES = ("CI", "BUILD_NUMBER")
"""Set on a CI machine, as pytest reads it: its log is not a terminal of 80 columns, so the summary
table is printed whole there (pytest does not cut its short summary lines there either)."""


def running_on_ci() -> bool:
    """True when one of :data:`CI_VARIABLES` is set, pytest's own test."""
    return any(name in os.environ for name in CI_VARIABLES)


class NotRegularFile(OSError):
    """The report path is something other than a regular file: it is left as it is."""


def report_target(path: Path) -> Path:
    """Where the report at ``path`` (absolute) is written: ``path`` with every symbolic link
    followed. A symlink is written through to its target (created when missing); the link stays."""
    return Path(os.path.realpath(path))


def check_writable(option: str, given: str, path: Path) -> None:
    """Raise a UsageError now, at session start, if ``path`` (``given`` on the command line, then
    made absolute) cannot be written after the run: its directory cannot be made (a missing one is
    made now, as ``--junitxml`` makes its own) or is read-only, or it exists and is not a regular
    file (a directory, a device such as /dev/null, a FIFO, a socket), which a report never
    replaces. A symbolic link is followed (:func:`report_target`): the report is written to its
    target, which must be a regular file or not exist yet; the link itself is left as it is."""
    target = report_target(path)
    if not target.parent.is_dir():
        shown = target.parent if path.is_symlink() else Path(given).parent
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
        except OSError as error:  # a file in the way, no permission
            blocked = isinstance(error, (FileExistsError, NotADirectoryError))
            why = "a file is in the way" if blocked else _reason(error)
            raise pytest.UsageError(f"{option}={given}: cannot make the directory {shown} ({why})") from None
    try:
        what = not_regular(target)
    except OSError as error:  # cannot even look at it (a directory that may not be searched, say)
        raise pytest.UsageError(f"{option}={given}: cannot write there ({_reason(error)})") from None
    if what is not None:
        via = f" (the symbolic link's target {target})" if path.is_symlink() else ""
        raise pytest.UsageError(
            f"{option}={given}: that is {what}{via}, not a regular file: give the name of a file to write"
        )
    if (target.exists() and not os.access(target, os.W_OK)) or not os.access(target.parent, os.W_OK):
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
        self.unwritten: list[tuple[Path, OSError]] = []
        """Reports that could not be written at the end, and why: said after the summary."""
        self.interrupted = False
        self._spool: Path | None = None
        self._document: dict[str, Any] | None = None
        """The document the reports were written from (built once, at session finish)."""

    def spool(self) -> Path:
        """The directory where pytest-xdist workers leave a stopped test's campaigns (made on demand)."""
        if self._spool is None:
            import tempfile

            self._spool = Path(tempfile.mkdtemp(prefix="pytest-drt-spool-"))
        return self._spool

    def pytest_keyboard_interrupt(self, excinfo: Any) -> None:
        """Ctrl-C or SIGTERM, however many: the report says the run was interrupted."""
        self.interrupted = True

    def _collect_spool(self) -> None:
        if self._spool is None:
            return
        import shutil

        from .stopping import read_spool

        for entry in read_spool(self._spool):
            self.add_unfinished(str(entry["nodeid"]), entry.get("campaigns") or [])
        shutil.rmtree(self._spool, ignore_errors=True)
        self._spool = None

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        carried = getattr(report, REPORT_ATTRIBUTE, None)
        if report.when != "call" or not carried:
            return
        from ..report.data import report_entry

        campaigns = json.loads(carried)
        self.tests.append(report_entry(report.nodeid, report.outcome, report.duration, campaigns))
        self._document = None

    def document(self) -> dict[str, Any]:
        """The whole report, with its session-wide comparison (an A12 bootstrap: built once and
        kept until another test comes in)."""
        from ..report.data import document

        if self._document is None or self._document["interrupted"] != self.interrupted:
            self._document = document(self.tests, self.base_seed, self.interrupted)
        return self._document

    def summary_document(self) -> dict[str, Any]:
        """What the terminal summary reads (``tests``, in node id order): the report's document
        when one was built or a test was compared with random testing, else the tests alone,
        without the session-wide comparison."""
        compared = any(c["role"] == "comparison" for test in self.tests for c in test["campaigns"])
        if self._document is not None or compared:
            return self.document()
        from ..report.data import ordered_tests

        return {"tests": ordered_tests(self.tests)}

    def add_unfinished(self, nodeid: str, campaigns: list[dict[str, Any]]) -> None:
        """A test Ctrl-C stopped: no report was made for it, but what its campaigns found is kept."""
        from ..report.data import report_entry

        if campaigns and all(test["nodeid"] != nodeid for test in self.tests):
            self.tests.append(report_entry(nodeid, "interrupted", 0.0, campaigns))
            self._document = None

    @pytest.hookimpl(trylast=True)
    def pytest_sessionfinish(self, session: pytest.Session, exitstatus: int) -> None:
        from .stopping import signals_held

        self.interrupted = self.interrupted or exitstatus == pytest.ExitCode.INTERRUPTED
        with signals_held():  # a second Ctrl-C waits until the reports are whole
            self._collect_spool()
            if self.json_path is None and self.html is None:
                return
            document = self.document()
            if self.json_path is not None:
                self._save(self.json_path, json.dumps(document, indent=1, allow_nan=False) + "\n")
            if self.html is not None:
                from ..report.html import render

                self._save(self.html, render(document))

    def _save(self, path: Path, text: str) -> None:
        """Write one report; a failure (the directory went away, the disk is full, the path is no
        longer a regular file) is kept for the terminal summary and does not change the exit code."""
        try:
            _write(path, text)
        except OSError as error:
            self.unwritten.append((path, error))
        else:
            self.written.append(path)

    def pytest_terminal_summary(self, terminalreporter: Any) -> None:
        if not self.tests and not self.written and not self.unwritten:
            return
        if self.tests:
            from ..report.summary import comparison_lines, replay_lines, summary_lines, waived_lines

            document = self.summary_document()
            terminalreporter.write_sep("-", "drt summary")
            width = None if running_on_ci() else getattr(getattr(terminalreporter, "_tw", None), "fullwidth", None)
            lines = summary_lines(document, width) + waived_lines(document) + replay_lines(document)
            for line in lines + comparison_lines(document):
                terminalreporter.write_line(line)
        for path in self.written:
            terminalreporter.write_line(f"drt report: {path}")
        for path, error in self.unwritten:
            terminalreporter.write_line(f"drt report: could not write {path}: {_reason(error)}", red=True)


def _reason(error: OSError) -> str:
    """``[Errno 2] No such file or directory``: without the file name, which may be the temporary one."""
    return f"[Errno {error.errno}] {error.strerror}" if error.errno and error.strerror else str(error)


def _write(path: Path, text: str) -> None:
    """Write ``text`` to the report at ``path`` whole or not at all: into a new temporary file
    beside it (created exclusively, so nothing that already has its name is written through), then
    renamed over it. A symbolic link is followed (:func:`report_target`); the target is checked
    again just before the rename and never replaced when it is not a regular file
    (:class:`NotRegularFile`). Raises OSError; the temporary file does not outlive a failure."""
    target = report_target(path)
    _refuse_not_regular(target)
    write_atomically(target, text, before_rename=lambda: _refuse_not_regular(target))


def _refuse_not_regular(target: Path) -> None:
    what = not_regular(target)
    if what is not None:
        raise NotRegularFile(f"{target} is {what}, not a regular file: left as it is")
