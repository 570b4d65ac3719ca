"""Where a long campaign is, in pytest's terminal: scenario k of n, failures, longest path, time.

Nothing shows for a campaign shorter than :data:`QUIET_SECONDS`, nor under ``-q``. On a terminal
the line is rewritten in place (at most every :data:`TERMINAL_SECONDS`); in a log (not a tty) a
new line appears at most every :data:`LOG_SECONDS`. The output bypasses pytest's capture, as
pytest's own live logging does.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from ..progress import Progress

QUIET_SECONDS = 2.0
"""A campaign shows its progress once it has run this long."""

TERMINAL_SECONDS = 0.5
LOG_SECONDS = 10.0


def progress_text(nodeid: str, progress: Progress) -> str:
    """One line on a running campaign."""
    parts = [f"scenario {progress.scenarios}/{progress.iterations}", f"{progress.failures} failing"]
    if progress.longest is not None:
        parts.append(f"longest {progress.longest:.1f}")
    if progress.phase in ("shrink", "confirm", "replay"):
        parts.append(
            {
                "shrink": f"shrinking ({progress.calls} call{'' if progress.calls == 1 else 's'})",
                "confirm": "confirming",
                "replay": "replaying",
            }[progress.phase]
        )
    parts.append(f"{progress.elapsed:.0f}s")
    if progress.remaining is not None:
        parts.append(f"{progress.remaining:.0f}s left of max_time")
    return f"drt {nodeid}: " + ", ".join(parts)


class ProgressDisplay:
    """A campaign's progress listener that writes to pytest's terminal."""

    def __init__(self, config: pytest.Config, nodeid: str) -> None:
        self.terminal: Any = config.pluginmanager.get_plugin("terminalreporter")
        self.capture: Any = config.pluginmanager.get_plugin("capturemanager")
        self.nodeid = nodeid
        self.quiet = config.get_verbosity() < 0 or self.terminal is None
        self.verbose = config.get_verbosity() > 0
        self.interactive = bool(getattr(self.terminal, "isatty", False))
        self.every = TERMINAL_SECONDS if self.interactive else LOG_SECONDS
        self.shown = 0.0
        self.written = False

    def __call__(self, progress: Progress) -> None:
        if self.quiet or progress.elapsed < QUIET_SECONDS:
            return
        now = time.monotonic()
        if self.written and now - self.shown < self.every:
            return
        self.shown = now
        text = progress_text(self.nodeid, progress)
        with self._uncaptured():
            if self.interactive and self.written:
                self.terminal.rewrite(text, erase=True)
            elif self.interactive:
                self.terminal.write_line(text)
            else:  # a log: a line each, one under another; finish() gives the letter its "file.py "
                self.terminal.ensure_newline()  # pytest's "file.py ..." line
                if self.terminal._tw.width_of_current_line:  # a progress line of ours, still open
                    self.terminal.write("\n")
                self.terminal.write(text)
        self.written = True

    def finish(self) -> None:
        """End the progress line, so that pytest's own output goes on below it (in a log, with
        pytest's "file.py " again, once, for the result letter; with -v pytest starts its line)."""
        if not self.written or self.quiet:
            return
        with self._uncaptured():
            if self.interactive:
                self.terminal.write("\n")
            elif not self.verbose:
                self.terminal.write_fspath_result(self.nodeid, "")

    def _uncaptured(self) -> Any:
        if self.capture is None:
            import contextlib

            return contextlib.nullcontext()
        return self.capture.global_and_fixture_disabled()
