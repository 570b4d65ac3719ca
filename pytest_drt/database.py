"""The failure database: minimal failures saved per test node id, replayed first next time.

A :class:`FailureStore` (after Hypothesis' ``ExampleDatabase``) keeps each test's failures:
:class:`DirectoryFailureStore` (also :data:`FailureDatabase`) as JSON files, one per test,
:class:`ReadOnlyFailureStore` reads another store and never writes, :class:`InMemoryFailureStore`
keeps them in a dict.

The directory store writes plain JSON only (nothing is unpickled or evaluated); every write goes
to a temporary file in the same directory and is renamed into place, so a reader never sees half a
file. One file per test node id means two processes (pytest-xdist workers) never write the same
file. A file is read only when it is a regular file of at most :data:`MAX_BYTES` bytes of UTF-8
JSON; anything else is a :class:`DatabaseProblem`, never an error of the test. Entries are kept
oldest first: a new failure is appended, and the newest ``max_saved`` are replayed, newest first
(:func:`replayed`).
"""

from __future__ import annotations

import abc
import contextlib
import hashlib
import json
import math
import os
import reprlib
import stat
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from .files import file_type, not_regular, write_atomically
from .kinds import FAILING_KINDS
from .records import Reproduction
from .result import Result
from .scenario import Cell, Example
from .settings import Settings

FORMAT = "pytest-drt failures"
VERSION = 2
"""Version 2 adds ``one_minimal``, ``shrink_seeds`` and ``needed``; version 1 files are still read."""
READABLE_VERSIONS = (1, 2)
MAX_BYTES = 1 << 20
"""The largest database file read (1 MiB, some thousands of entries); a larger one is a DatabaseProblem."""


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
    length: float | None = None
    """The failing answer's path length (None without one): a replay on another path says the
    planner draws from randomness its seed does not fix."""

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
            "length": self.length,
        }

    def example(self) -> Example:
        minimal_for = (self.kind, self.shrink_seeds, self.needed) if self.one_minimal else None
        return Example(self.obstacles, self.seed, "database", minimal_for, self.kind, self.length)


class DatabaseProblem(Exception):
    """An entry of the failure database that cannot be used; the message names its file and why."""


class FailureStore(abc.ABC):
    """Where saved failures live, by test node id, oldest first (after Hypothesis' ExampleDatabase).

    :meth:`load` raises DatabaseProblem for an entry it cannot use, and :meth:`save` raises OSError
    or DatabaseProblem when it cannot write; the plugin warns about either and goes on.
    """

    @abc.abstractmethod
    def load(self, nodeid: str) -> list[SavedFailure]:
        """The saved failures of ``nodeid``, oldest first (none when there are none)."""

    @abc.abstractmethod
    def save(self, nodeid: str, failures: list[SavedFailure]) -> None:
        """Replace the saved failures of ``nodeid`` (oldest first); no failures removes its entry."""

    @abc.abstractmethod
    def location(self, nodeid: str) -> str:
        """Where the entry of ``nodeid`` lives, for messages (``failures of NODEID in LOCATION``)."""


class DirectoryFailureStore(FailureStore):
    """Saved failures under ``directory``, one JSON file per test node id; the directory is
    created on the first save."""

    def __init__(self, directory: Path) -> None:
        self.directory = Path(directory)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({str(self.directory)!r})"

    def path(self, nodeid: str) -> Path:
        """The file of ``nodeid``: a blake2b digest of it, so any node id makes a short, safe name."""
        digest = hashlib.blake2b(nodeid.encode("utf-8"), digest_size=12).hexdigest()
        return self.directory / f"{digest}.json"

    def location(self, nodeid: str) -> str:
        return str(self.path(nodeid))

    def load(self, nodeid: str) -> list[SavedFailure]:
        """The saved failures of ``nodeid``, oldest first (none when there is no file).

        Raises DatabaseProblem, naming the file and why, for anything but a regular file of at most
        :data:`MAX_BYTES` bytes of UTF-8 JSON in this format (a directory, FIFO, device or socket is
        neither read from nor waited on); the caller warns and goes on.
        """
        path = self.path(nodeid)
        raw = _read(path)
        if raw is None:
            return []
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise DatabaseProblem(f"{path}: not UTF-8 ({exc.reason} at byte {exc.start})") from None
        try:
            data = json.loads(text)
        except RecursionError:
            raise DatabaseProblem(f"{path}: not usable JSON (nested too deeply)") from None
        except ValueError as exc:
            raise DatabaseProblem(f"{path}: not JSON ({exc})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") not in READABLE_VERSIONS:
            versions = " or ".join(map(str, READABLE_VERSIONS))
            raise DatabaseProblem(f"{path}: not a {FORMAT!r} file of version {versions}")
        if data.get("nodeid") != nodeid:
            raise DatabaseProblem(f"{path}: holds failures of {_brief(data.get('nodeid'))}, not of {nodeid!r}")
        failures = data.get("failures")
        if not isinstance(failures, list):
            raise DatabaseProblem(f"{path}: 'failures' is not a list")
        return [_parse(entry, path) for entry in failures]

    def save(self, nodeid: str, failures: list[SavedFailure]) -> None:
        """Replace the saved failures of ``nodeid`` atomically; no failures removes the file.

        Raises OSError, naming it, when the file's place holds something other than a regular file
        (a directory, FIFO, device or socket, or a symbolic link to one): that is left as it is.
        """
        path = self.path(nodeid)
        _check_replaceable(path)
        if not failures:
            path.unlink(missing_ok=True)
            return
        data = {"format": FORMAT, "version": VERSION, "nodeid": nodeid, "failures": [f.to_dict() for f in failures]}
        self.directory.mkdir(parents=True, exist_ok=True)
        write_atomically(path, json.dumps(data, indent=1))


FailureDatabase = DirectoryFailureStore
"""The directory store's first name, kept so that code written against it goes on working."""


class ReadOnlyFailureStore(FailureStore):
    """Loads from ``store`` and never writes to it: :meth:`save` does nothing (a pull-request job
    replays a shared database without changing it)."""

    def __init__(self, store: FailureStore) -> None:
        if not isinstance(store, FailureStore):
            raise TypeError(f"ReadOnlyFailureStore wraps a FailureStore, got {store!r}")
        self.store = store

    def __repr__(self) -> str:
        return f"ReadOnlyFailureStore({self.store!r})"

    def load(self, nodeid: str) -> list[SavedFailure]:
        return self.store.load(nodeid)

    def save(self, nodeid: str, failures: list[SavedFailure]) -> None:
        pass

    def location(self, nodeid: str) -> str:
        return self.store.location(nodeid)


class InMemoryFailureStore(FailureStore):
    """Saved failures in a dict, ``entries`` (node id -> failures, oldest first), gone with the
    process: for tests, and for engine users who keep failures their own way."""

    def __init__(self) -> None:
        self.entries: dict[str, list[SavedFailure]] = {}

    def __repr__(self) -> str:
        return f"InMemoryFailureStore({len(self.entries)} tests)"

    def load(self, nodeid: str) -> list[SavedFailure]:
        return list(self.entries.get(nodeid, ()))

    def save(self, nodeid: str, failures: list[SavedFailure]) -> None:
        if failures:
            self.entries[nodeid] = list(failures)
        else:
            self.entries.pop(nodeid, None)

    def location(self, nodeid: str) -> str:
        return "an in-memory store"


def _read(path: Path) -> bytes | None:
    """The bytes of ``path`` (None when it does not exist), at most MAX_BYTES + 1 of them.

    Opened non-blocking so that a FIFO does not block the open; whatever is not a regular file
    is refused before a byte is read.
    """
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        return None
    except OSError as exc:  # a socket cannot be opened, say; say what it is
        with contextlib.suppress(OSError):
            mode = os.stat(path).st_mode
            if not stat.S_ISREG(mode):
                raise _not_regular(path, mode) from None
        raise DatabaseProblem(f"{path}: cannot be opened ({exc.strerror or exc})") from None
    try:
        info = os.fstat(descriptor)
        if not stat.S_ISREG(info.st_mode):
            raise _not_regular(path, info.st_mode)
        if info.st_size > MAX_BYTES:
            raise DatabaseProblem(f"{path}: is {info.st_size} bytes, larger than the {MAX_BYTES} read; not read")
        chunks: list[bytes] = []
        left = MAX_BYTES + 1
        while left > 0:
            chunk = os.read(descriptor, left)
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    except OSError as exc:
        raise DatabaseProblem(f"{path}: cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(descriptor)
    raw = b"".join(chunks)
    if len(raw) > MAX_BYTES:  # it grew after fstat
        raise DatabaseProblem(f"{path}: is larger than the {MAX_BYTES} bytes read; not read")
    return raw


def _not_regular(path: Path, mode: int) -> DatabaseProblem:
    return DatabaseProblem(f"{path}: is {file_type(mode)}, not a regular file; not read")


def _check_replaceable(path: Path) -> None:
    """Raise OSError naming ``path`` when it exists and is not a regular file (links are followed)."""
    what = not_regular(path, follow_links=True)
    if what is not None:
        raise OSError(f"{path} is {what}, not a regular file; it was left as it is")


_BRIEF = reprlib.Repr()
_BRIEF.maxstring = _BRIEF.maxother = 80


def _brief(value: Any) -> str:
    """``repr(value)`` cut short: the part of a file a message quotes."""
    return _BRIEF.repr(value)


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _parse(entry: Any, path: Path) -> SavedFailure:
    problem = DatabaseProblem(f"{path}: a failure entry is malformed: {_brief(entry)}")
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
    length = entry.get("length")  # written since 0.1.0's trials' re-check; older entries have none
    measured = length is None or (type(length) in (int, float) and math.isfinite(length) and length >= 0)
    if not (
        pairs and sized and seeded and kind in FAILING_KINDS and isinstance(one_minimal, bool) and counts and measured
    ):
        raise problem
    assert isinstance(obstacles, list) and isinstance(grid, list) and isinstance(seed, int)
    cells = tuple((cell[0], cell[1]) for cell in obstacles)
    saved_length = None if length is None else float(length)
    return SavedFailure(cells, seed, str(kind), (grid[0], grid[1]), one_minimal, shrink_seeds, needed, saved_length)


NEW_IN_2 = {
    field.name: field.default
    for field in fields(SavedFailure)
    if field.name in ("one_minimal", "shrink_seeds", "needed")
}
"""Fields version 2 added, with their defaults: what a version 1 entry stands for."""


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
        settings.needed(reproduction.kind),
        layout.length if layout.length is not None and math.isfinite(layout.length) else None,  # JSON: finite
    )


def replayed(saved: list[SavedFailure], limit: int) -> list[SavedFailure]:
    """The entries of ``saved`` (oldest first, as in the file) that are replayed: the newest
    ``limit`` (``max_saved``), newest first."""
    return [saved[index] for index in _replay_order(len(saved), limit)]


def _replay_order(count: int, limit: int) -> range:
    """The indices of the entries :func:`replayed` picks, in their replay order."""
    return range(count - 1, max(count - limit, 0) - 1, -1)


def newest(saved: list[SavedFailure], limit: int) -> list[SavedFailure]:
    """The newest ``limit`` entries of ``saved``, oldest first: what the file keeps."""
    return saved[max(len(saved) - limit, 0) :]


def updated(saved: list[SavedFailure], result: Result) -> list[SavedFailure]:
    """The saved failures after ``result``, oldest first.

    ``saved`` is the file's list, oldest first; the replays of ``result`` with origin "database"
    were ``replayed(saved, result.settings.max_saved)`` (newest first), in that order, and are
    matched to those entries by position. A saved failure that replayed and passed, or whose
    confirmed rate ``min_fail_rate`` waived, is dropped; one that failed is replaced, in its place,
    by its reproduction (minimal when shrinking ran); one not reached, or not replayed because of
    ``max_saved``, stays. The failures of the search that fail the test are added at the end (the
    newest). The caller caps the list with :func:`newest`.
    """
    records = [record for record in result.replays if record.origin == "database"]
    reproduction_of = {id(reproduction.failure): reproduction for reproduction in result.reproductions}
    settings = result.settings
    outcome: dict[int, SavedFailure | None] = {}  # by index in saved; None: dropped
    for index, record in zip(_replay_order(len(saved), settings.max_saved), records):
        reproduction = reproduction_of.get(id(record))
        if not record.failed or (reproduction is not None and reproduction.waived):
            outcome[index] = None
        else:
            outcome[index] = saved[index] if reproduction is None else saved_from(reproduction, settings)
    kept: list[SavedFailure] = []
    for index, entry in enumerate(saved):
        now = outcome.get(index, entry)
        if now is not None:
            kept.append(now)
    for reproduction in result.reproductions:
        if reproduction.failure.origin == "search" and not reproduction.waived:
            kept.append(saved_from(reproduction, settings))
    unique: dict[tuple[tuple[Cell, ...], int], SavedFailure] = {}
    for entry in kept:
        unique.setdefault((entry.obstacles, entry.seed), entry)
    return list(unique.values())
