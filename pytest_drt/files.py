"""Files: what a path is when it is not a regular file, in the words messages use, and the one
way pytest-drt writes a file (whole or not at all)."""

from __future__ import annotations

import os
import secrets
import stat
from collections.abc import Callable
from pathlib import Path

FILE_TYPES = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISLNK, "a symbolic link"),
)
"""How messages name what is not a regular file (a symbolic link: one that loops, or appeared late)."""


def file_type(mode: int) -> str:
    """What a file of this ``st_mode`` is, for messages: ``"a character device"``, say."""
    return next((name for test, name in FILE_TYPES if test(mode)), "a special file")


def not_regular(path: Path, *, follow_links: bool = False) -> str | None:
    """What ``path`` is when it exists and is not a regular file, e.g. ``"a character device"``;
    None for a regular file or nothing. A symbolic link is followed only with ``follow_links``."""
    try:
        mode = (os.stat if follow_links else os.lstat)(path).st_mode
    except FileNotFoundError:
        return None
    return None if stat.S_ISREG(mode) else file_type(mode)


def write_atomically(target: Path, text: str, *, before_rename: Callable[[], None] | None = None) -> None:
    """Write ``text`` to ``target`` whole or not at all: into a new temporary file beside it
    (created exclusively, so nothing that already has its name is written through; with the mode a
    new file gets, 0o666 less the umask), then renamed over it. ``before_rename`` may raise to
    leave ``target`` as it is (a check made again at the last moment). Raises OSError; the
    temporary file does not outlive a failure."""
    temporary, descriptor = _temporary(target)
    try:
        with os.fdopen(descriptor, "w", encoding="utf-8") as stream:
            stream.write(text)
        if before_rename is not None:
            before_rename()
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def _temporary(target: Path) -> tuple[Path, int]:
    """A new empty file next to ``target``, open for writing: its name and descriptor."""
    for _ in range(10):
        temporary = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
        try:
            return temporary, os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name next to {target}")
