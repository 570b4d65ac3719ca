"""What a path is when it is not a regular file, in the words messages use."""

from __future__ import annotations

import os
import stat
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
