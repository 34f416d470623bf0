"""Reading a file the harness was pointed at: a regular file only, and never more than a limit.

The size a ``stat`` reports says nothing about a device (``/dev/zero`` reports 0 and never ends) or a
FIFO (opening one for reading waits for a writer), and a file can grow between the ``stat`` and the read.
:func:`read_bytes` opens without blocking, refuses anything ``fstat`` does not call a regular file, and
reads at most ``limit + 1`` bytes, so every file the harness reads (vector files, skip and xfail
patterns) costs at most its limit.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

__all__ = ["read_bytes", "read_text"]


def read_bytes(path: Path, limit: int) -> bytes:
    """The bytes of the regular file ``path``; ``OSError`` (with ``filename``) if it is not one or is
    larger than ``limit`` bytes."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    fd = os.open(path, flags)
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = "a directory" if stat.S_ISDIR(mode) else "a device, FIFO or socket"
            raise OSError(errno.EINVAL, f"is {kind}, not a regular file", str(path))
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(limit + 1 - size, 2**20))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > limit:
        raise OSError(errno.EFBIG, f"is larger than the limit of {limit} bytes", str(path))
    return b"".join(chunks)


def read_text(path: Path, limit: int) -> str:
    """The UTF-8 text of the regular file ``path`` (see :func:`read_bytes`); ``ValueError`` if not UTF-8."""
    data = read_bytes(path, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
