"""This test's saved failures: the glue between a drt test and the failure store (the
database), loaded when the fixture starts and updated after each campaign."""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import pytest

from ..settings import Settings
from .options import DrtConfig

if TYPE_CHECKING:
    from ..database import FailureStore, SavedFailure
    from ..result import Result
    from ..scenario import Example

DATABASE_DIRECTORY = "pytest-drt"
"""Name of the failure database's directory under pytest's cache (.pytest_cache/d/pytest-drt)."""


class DrtDatabaseWarning(pytest.PytestWarning):
    """A file of the failure database could not be used and was ignored."""


class SavedFailures:
    """This test's entries in the failure database (any :class:`pytest_drt.database.FailureStore`):
    loaded when the fixture starts, updated after each campaign (so an interrupted session keeps
    what it found). At most ``max_saved`` of them are replayed, the newest first, and at most
    ``max_saved`` are kept; a read-only store keeps them for this test alone."""

    def __init__(self, database: FailureStore, nodeid: str, settings: Settings) -> None:
        from ..database import DatabaseProblem
        from ..scenario import Workspace

        self.database = database
        self.nodeid = nodeid
        self.max_saved = settings.max_saved
        self.entries: list[SavedFailure] = []
        """Oldest first, as in the file."""
        try:
            loaded = database.load(nodeid)
        except DatabaseProblem as problem:
            _warn(f"ignored: {problem}")
            loaded = []
        workspace = Workspace.from_settings(settings)
        for entry in loaded:
            try:
                if entry.grid != settings.grid:
                    raise ValueError(f"saved for a {entry.grid} grid, the test now has {settings.grid}")
                workspace.matrix(entry.obstacles)
            except ValueError as error:
                _warn(f"dropped a saved failure of {nodeid} in {database.location(nodeid)}: {error}")
                continue
            self.entries.append(entry)
        if len(self.entries) != len(loaded):
            self.save(self.entries)

    def examples(self) -> list[Example]:
        """The saved failures to replay: the newest ``max_saved``, newest first."""
        from ..database import replayed

        return [entry.example() for entry in replayed(self.entries, self.max_saved)]

    def record(self, result: Result) -> None:
        from ..database import updated

        self.save(updated(self.entries, result))

    def save(self, entries: list[SavedFailure]) -> None:
        """Write ``entries`` (oldest first), the newest ``max_saved`` of them; warn if that fails."""
        from ..database import DatabaseProblem, newest

        entries = newest(entries, self.max_saved)
        try:
            self.database.save(self.nodeid, entries)
        except (OSError, DatabaseProblem) as error:
            _warn(f"could not save failures of {self.nodeid} in {self.database.location(self.nodeid)}: {error}")
            return
        self.entries = entries


def _warn(text: str) -> None:
    warnings.warn(DrtDatabaseWarning(f"pytest-drt failure database: {text}"), stacklevel=3)


def failure_store(drt: DrtConfig) -> FailureStore | None:
    """The failure database's store (None with --drt-no-db, or without pytest's cache and a directory)."""
    if drt.database is None and drt.cache is None:
        return None
    from ..database import DirectoryFailureStore, ReadOnlyFailureStore

    store = DirectoryFailureStore(drt.database if drt.database is not None else drt.cache.mkdir(DATABASE_DIRECTORY))
    return ReadOnlyFailureStore(store) if drt.database_readonly else store
