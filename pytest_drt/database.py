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

from .kinds import FAILING_KINDS
from .records import Reproduction
from .result import Result
from .scenario import Cell, Example
from .settings import Settings

FORMAT = "pytest-drt failures"
VERSION = 2
"""Version 2 adds ``one_minimal``, ``shrink_seeds`` and ``needed``; version 1 files are still read."""
READABLE_VERSIONS = (1, 2)


@dataclass(frozen=True)
class SavedFailure:
    """One saved minimal failure: the layout, its planner seed, what it did, and whether it was
    1-minimal for the shrink predicate (kind, ``shrink_seeds``, ``needed``) it was shrunk with."""

    obstacles: tuple[Cell, ...]
    seed: int
    kind: str
    grid: tuple[int, int]
    one_minimal: bool = False
    shrink_seeds: int = 1
    needed: int = 1

    def to_dict(self) -> dict[str, Any]:
        obstacles = [list(cell) for cell in self.obstacles]
        return {
            "obstacles": obstacles,
            "seed": self.seed,
            "kind": self.kind,
            "grid": list(self.grid),
            "one_minimal": self.one_minimal,
            "shrink_seeds": self.shrink_seeds,
            "needed": self.needed,
        }

    def example(self) -> Example:
        minimal_for = (self.kind, self.shrink_seeds, self.needed) if self.one_minimal else None
        return Example(self.obstacles, self.seed, "database", minimal_for)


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
        if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") not in READABLE_VERSIONS:
            versions = " or ".join(map(str, READABLE_VERSIONS))
            raise DatabaseProblem(f"{path}: not a {FORMAT!r} file of version {versions}")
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
    one_minimal, shrink_seeds, needed = (entry.get(key, default) for key, default in NEW_IN_2.items())
    counts = _whole(shrink_seeds) and _whole(needed) and 1 <= int(needed) <= int(shrink_seeds)
    if not (pairs and sized and seeded and kind in FAILING_KINDS and isinstance(one_minimal, bool) and counts):
        raise problem
    assert isinstance(obstacles, list) and isinstance(grid, list) and isinstance(seed, int)
    cells = tuple((cell[0], cell[1]) for cell in obstacles)
    return SavedFailure(cells, seed, str(kind), (grid[0], grid[1]), one_minimal, shrink_seeds, needed)


NEW_IN_2 = {"one_minimal": False, "shrink_seeds": 1, "needed": 1}
"""Fields version 2 added, with the value a version 1 entry stands for."""


def saved_from(reproduction: Reproduction, settings: Settings) -> SavedFailure:
    layout, minimal = reproduction.layout, reproduction.minimal
    one_minimal = minimal is not None and layout is minimal.record and minimal.one_minimal
    return SavedFailure(
        layout.cells,
        layout.seed,
        reproduction.kind,
        settings.grid,
        one_minimal,
        settings.shrink_seeds,
        settings.shrink_needed,
    )


def updated(saved: list[SavedFailure], result: Result) -> list[SavedFailure]:
    """The saved failures after ``result``, whose replays began with ``saved`` (after any drt_example).

    A saved failure that replayed and passed, or whose confirmed rate ``min_fail_rate`` waived, is
    dropped; one that failed is replaced by its reproduction (minimal when shrinking ran); one not
    reached stays. The failures of the search that fail the test are added.
    """
    replayed = [record for record in result.replays if record.origin == "database"]
    reproduction_of = {id(reproduction.failure): reproduction for reproduction in result.reproductions}
    settings = result.settings
    kept: list[SavedFailure] = []
    for index, entry in enumerate(saved):
        if index >= len(replayed):
            kept.append(entry)
            continue
        record = replayed[index]
        reproduction = reproduction_of.get(id(record))
        if not record.failed or (reproduction is not None and reproduction.waived):
            continue
        kept.append(entry if reproduction is None else saved_from(reproduction, settings))
    for reproduction in result.reproductions:
        if reproduction.failure.origin == "search" and not reproduction.waived:
            kept.append(saved_from(reproduction, settings))
    unique: dict[tuple[tuple[Cell, ...], int], SavedFailure] = {}
    for entry in kept:
        unique.setdefault((entry.obstacles, entry.seed), entry)
    return list(unique.values())
