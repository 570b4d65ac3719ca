"""Every way of stopping keeps what was found: SIGTERM, a second Ctrl-C, and pytest-xdist workers.

- SIGTERM (what CI sends on cancel or timeout) is turned into KeyboardInterrupt, so a stopped run
  goes the way Ctrl-C goes: the stopped test's partial campaign is kept, the failure database
  saved, the report written, the summary printed, exit code 2.
- A Ctrl-C (or SIGTERM) within :data:`GRACE_SECONDS` of the first is ignored, so that a second
  one cannot cut short the saving of what the first one stopped; later ones interrupt as usual.
- While the reports are written, SIGINT and SIGTERM are held off (:func:`signals_held`).

The handlers are installed only over Python's defaults (a user's own handlers are left alone),
and only in the main thread.
- A pytest-xdist worker that is stopped leaves the stopped test's campaigns as JSON in the
  controller's spool directory, which the controller's reporter reads before it writes.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import Any

import pytest

SPOOL = "drt_spool"
"""workerinput key: the directory where pytest-xdist workers leave an interrupted test's campaigns."""

HANDLERS_KEY = pytest.StashKey[dict[int, Any]]()

GRACE_SECONDS = 1.0
"""After a Ctrl-C or SIGTERM, further ones are ignored this long (the first is being handled)."""


class Interrupts:
    """The SIGINT and SIGTERM handler: KeyboardInterrupt, once per :data:`GRACE_SECONDS`."""

    def __init__(self) -> None:
        self.last: float | None = None

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        now = time.monotonic()
        if self.last is not None and now - self.last < GRACE_SECONDS:
            return
        self.last = now
        raise KeyboardInterrupt(TERMINATED if signum == signal.SIGTERM else "")


TERMINATED = (
    "SIGTERM: pytest-drt stops the session as Ctrl-C does; the tests' findings are kept (report, failure database)"
)
"""What a SIGTERM says where no campaign was running to catch it (pytest-xdist's controller, between tests)."""


DEFAULTS: dict[int, tuple[Any, ...]] = {
    signal.SIGINT: (signal.default_int_handler,),
    signal.SIGTERM: (signal.SIG_DFL, None),
}
"""The handlers Python starts with: only those are replaced."""


def install_signals(config: pytest.Config) -> None:
    """Make SIGTERM stop the session like Ctrl-C, and a quick second Ctrl-C wait for the first."""
    if threading.current_thread() is not threading.main_thread():
        return
    handler = Interrupts()
    previous: dict[int, Any] = {}
    for number, defaults in DEFAULTS.items():
        if signal.getsignal(number) in defaults:
            previous[number] = signal.signal(number, handler)
    config.stash[HANDLERS_KEY] = previous


def restore_signals(config: pytest.Config) -> None:
    previous = config.stash.get(HANDLERS_KEY, None)
    if previous is None or threading.current_thread() is not threading.main_thread():
        return
    for number, handler in previous.items():
        signal.signal(number, handler)
    del config.stash[HANDLERS_KEY]


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Ignore SIGINT and SIGTERM for the length of the block (the reports being written)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {number: signal.signal(number, signal.SIG_IGN) for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def spool_unfinished(config: pytest.Config, unfinished: list[tuple[str, list[dict[str, Any]]]]) -> None:
    """In a pytest-xdist worker: leave the stopped tests' campaigns for the controller."""
    directory = getattr(config, "workerinput", {}).get(SPOOL)
    if not directory:
        return
    from ..files import write_atomically

    path = Path(directory) / f"worker-{os.getpid()}.json"
    entries = [{"nodeid": nodeid, "campaigns": campaigns} for nodeid, campaigns in unfinished]
    with contextlib.suppress(OSError):
        write_atomically(path, json.dumps(entries, allow_nan=False))


def read_spool(directory: Path) -> list[dict[str, Any]]:
    """The entries pytest-xdist workers left in ``directory`` (bad files are skipped)."""
    entries: list[dict[str, Any]] = []
    for path in sorted(directory.glob("worker-*.json")):
        try:
            loaded = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        entries += [entry for entry in loaded if isinstance(entry, dict) and "nodeid" in entry]
    return entries
