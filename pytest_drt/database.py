"""The failure database: minimal failures saved as JSON, one file per test, replayed first next time.

Plain JSON only (nothing is unpickled or evaluated); every write goes to a temporary file in the
same directory and is renamed into place, so a reader never sees half a file. One file per test
node id means two processes (pytest-xdist workers) never write the same file.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .oracle import VERDICT_KINDS
from .result import Result, ScenarioRecord
from .scenario import Cell, Example

FORMAT = "pytest-drt failures"
VERSION = 1


@dataclass(frozen=True)
class SavedFailure:
    """One saved minimal failure: the layout, its planner seed, and what it did."""

    obstacles: tuple[Cell, ...]
    seed: int
    kind: str
    grid: tuple[int, int]

    def to_dict(self) -> dict[str, Any]:
        obstacles = [list(cell) for cell in self.obstacles]
        return {"obstacles": obstacles, "seed": self.seed, "kind": self.kind, "grid": list(self.grid)}

    def example(self) -> Example:
        return Example(self.obstacles, self.seed, "database")


class DatabaseProblem(Exception):
    """A file of the database that cannot be used; the message names the file and why."""


class FailureDatabase:
    """Saved failures under ``directory``, one JSON file per test node id."""

    def __init__(self, directory: Path) -> None:
        self.directory = Path(directory)

    def path(self, nodeid: str) -> Path:
        digest = hashlib.blake2b(nodeid.encode("utf-8"), digest_size=12).hexdigest()
        return self.directory / f"{digest}.json"

    def load(self, nodeid: str) -> list[SavedFailure]:
        """The saved failures of ``nodeid`` (none when there is no file).

        Raises DatabaseProblem for a corrupted or foreign file; the caller warns and goes on.
        """
        path = self.path(nodeid)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return []
        except OSError as exc:
            raise DatabaseProblem(f"{path}: cannot be read ({exc})") from None
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise DatabaseProblem(f"{path}: not JSON ({exc})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") != VERSION:
            raise DatabaseProblem(f"{path}: not a {FORMAT!r} file of version {VERSION}")
        if data.get("nodeid") != nodeid:
            raise DatabaseProblem(f"{path}: holds failures of {data.get('nodeid')!r}, not of {nodeid!r}")
        failures = data.get("failures")
        if not isinstance(failures, list):
            raise DatabaseProblem(f"{path}: 'failures' is not a list")
        return [_parse(entry, path) for entry in failures]

    def save(self, nodeid: str, failures: list[SavedFailure]) -> None:
        """Replace the saved failures of ``nodeid`` atomically; no failures removes the file."""
        path = self.path(nodeid)
        if not failures:
            path.unlink(missing_ok=True)
            return
        data = {"format": FORMAT, "version": VERSION, "nodeid": nodeid, "failures": [f.to_dict() for f in failures]}
        self.directory.mkdir(parents=True, exist_ok=True)
        descriptor, temporary = tempfile.mkstemp(dir=self.directory, prefix=".", suffix=".tmp")
        try:
            with os.fdopen(descriptor, "w", encoding="utf-8") as handle:
                json.dump(data, handle, indent=1)
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _parse(entry: Any, path: Path) -> SavedFailure:
    problem = DatabaseProblem(f"{path}: a failure entry is malformed: {entry!r}")
    if not isinstance(entry, dict):
        raise problem
    obstacles, seed, kind, grid = (entry.get(key) for key in ("obstacles", "seed", "kind", "grid"))
    pairs = isinstance(obstacles, list) and all(
        isinstance(cell, list) and len(cell) == 2 and all(_whole(v) for v in cell) for cell in obstacles
    )
    sized = isinstance(grid, list) and len(grid) == 2 and all(_whole(v) and v >= 1 for v in grid)
    seeded = isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0
    if not (pairs and sized and seeded and kind in VERDICT_KINDS and kind != "ok"):
        raise problem
    assert isinstance(obstacles, list) and isinstance(grid, list) and isinstance(seed, int)
    return SavedFailure(tuple((cell[0], cell[1]) for cell in obstacles), seed, str(kind), (grid[0], grid[1]))


def saved_from(record: ScenarioRecord, grid: tuple[int, int]) -> SavedFailure:
    return SavedFailure(record.cells, record.seed, record.kind, grid)


def updated(saved: list[SavedFailure], result: Result) -> list[SavedFailure]:
    """The saved failures after ``result``, whose replays began with ``saved`` (after any drt_example).

    A saved failure that replayed and passed is dropped; one that failed is replaced by its new
    minimal reproduction; one not reached stays. A new failure of the search is added (minimal
    when shrinking ran).
    """
    replayed = [record for record in result.replays if record.origin == "database"]
    failure = result.failure
    newest = result.minimal.record if result.minimal is not None else failure
    grid = result.settings.grid
    kept: list[SavedFailure] = []
    for index, entry in enumerate(saved):
        if index >= len(replayed):
            kept.append(entry)
        elif replayed[index].failed:
            kept.append(saved_from(newest, grid) if replayed[index] is failure and newest is not None else entry)
    if failure is not None and failure.origin == "search" and newest is not None:
        kept.append(saved_from(newest, grid))
    unique: dict[tuple[tuple[Cell, ...], int], SavedFailure] = {}
    for entry in kept:
        unique.setdefault((entry.obstacles, entry.seed), entry)
    return list(unique.values())
