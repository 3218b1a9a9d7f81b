"""Reading and writing the files a user names, the one way every command and the store do it.

Reading: only a regular file is read, opened without waiting (a FIFO's open would wait for a
writer forever, a device may never end), checked on the open file (not on its name, which may
change in between) and read at most to a bound. Writing: a file is replaced atomically (a
temporary file beside it, then `os.replace`), so that readers see the old or the new content,
never a part, and a symbolic link in the file's place is replaced itself: what it points to is
never written.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path
from typing import BinaryIO


#: The process's umask, read once when it starts (reading it means setting it, which threads
#: running later must not see half-done).
_UMASK = os.umask(0o022)
os.umask(_UMASK)


class NotARegularFile(OSError):
    """What stands at the path is a FIFO, a device, a socket or a directory."""


class FileTooLarge(OSError):
    """The file holds more than the bytes it may have (`limit`)."""

    def __init__(self, message: str, limit: int):
        super().__init__(message)
        self.limit = limit


def open_regular_file(path: str | Path) -> BinaryIO:
    """`path` opened for reading, when it is a regular file (after symbolic links); else
    NotARegularFile, without having waited for anything. FileNotFoundError as `open` raises it."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0))
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise NotARegularFile(f"{os.fspath(path)} is {_kind(mode)}, not a regular file")
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def _kind(mode: int) -> str:
    for test, kind in ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a device"),
                       (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a file"


def read_regular_file(path: str | Path, limit: int) -> bytes:
    """The bytes of the regular file at `path` (see open_regular_file); FileTooLarge when it
    holds more than `limit` bytes, told by its size before it is read, or while it is read (a
    file that grows)."""
    with open_regular_file(path) as f:
        size = os.fstat(f.fileno()).st_size
        if size > limit:
            raise FileTooLarge(f"a file of {size} bytes, more than the {limit} allowed", limit)
        data = f.read(limit + 1)
    if len(data) > limit:
        raise FileTooLarge(f"a file of more than the {limit} bytes allowed", limit)
    return data


def atomic_write(path: str | Path, data: bytes, mode: int | None = None) -> None:
    """Write `data` to `path` so that readers see the old or the new content, never a part: a
    new file beside it (made with O_EXCL, so never through a link), then renamed over what was
    there. A symbolic link at `path` is replaced by the file; its target is left as it was. The
    file gets `mode`, by default that of the regular file it replaces, else what `open` gives a
    new file (0o666 less the umask)."""
    path = Path(path)
    if mode is None:
        try:
            st = os.lstat(path)
            mode = stat.S_IMODE(st.st_mode) if stat.S_ISREG(st.st_mode) else None
        except FileNotFoundError:
            pass
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~_UMASK if mode is None else mode)
        with os.fdopen(fd, "wb") as out:
            out.write(data)
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
