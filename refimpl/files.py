"""The files refimpl reads and writes: only regular files are read, and no writer loses a file of the user's.

- :func:`open_regular` opens a file for reading only if it is a regular file: it opens without waiting
  (``O_NONBLOCK``: a FIFO or a device does not block the ``open``), then asks the opened file what it is
  (``fstat``), so a name swapped between a check and the ``open`` cannot slip past (A-260).
- :func:`write_file` is the one writer of every file refimpl writes (policy-set files, vectors, reports,
  figures, network files): the bytes go into a new file beside the target, created exclusively (so never
  through a link, whatever the name points to), flushed to the disk, and renamed into place. An existing
  entry at the target is replaced only when the caller's ``replace`` rule allows it, and a link is
  replaced as a name, never written through (A-261).
- A PNG that refimpl writes carries a mark (a ``tEXt`` chunk, :func:`marked_png`), so the command line
  can tell its own figures from the user's files (:func:`is_marked_png`, A-155).
"""

from __future__ import annotations

import contextlib
import io
import os
import secrets
import stat
import struct
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, BinaryIO

__all__ = [
    "PNG_MARK",
    "always",
    "is_marked_png",
    "marked_png",
    "open_regular",
    "printable",
    "write_figure",
    "write_file",
]

PNG_MARK = b"Comment\x00written by refimpl reproduce"  # the mark since A-155: kept, old figures stay ours
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_AFTER_IHDR = 8 + 25  # the signature, then IHDR: length, type, 13 bytes of data, CRC
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_KINDS = {
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
}


def printable(text: object) -> str:
    """``text`` for one line of the terminal: as it is when printable, else with its control characters
    (newlines, ESC, …) escaped as Python would show them."""
    shown = os.fspath(text) if isinstance(text, os.PathLike) else str(text)
    return shown if shown.isprintable() else repr(shown)[1:-1]


@contextlib.contextmanager
def open_regular(
    path: str | os.PathLike[str], *, name: str = "path", dir_fd: int | None = None
) -> Iterator[BinaryIO]:
    """``path`` opened for reading in binary, refused unless it is a regular file (A-260).

    A directory is ``IsADirectoryError`` and a missing file ``FileNotFoundError`` (they stay the OS errors
    they are); a FIFO, device or socket is a ``ValueError`` naming ``name`` and the path, raised at once,
    without reading. ``dir_fd`` opens ``path`` relative to an open folder (as ``os.open`` does).
    """
    shown = os.fspath(path)
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0), dir_fd=dir_fd)
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(21, "Is a directory", shown)
        if not stat.S_ISREG(mode):
            kind = _KINDS.get(stat.S_IFMT(mode), "not a regular file")
            raise ValueError(
                f"{name}={shown!r}: is {kind}, not a regular file; refimpl reads only regular files"
            )
        os.set_blocking(fd, True)
        handle = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    with handle:
        yield handle


def _never(path: Path) -> bool:
    return False


def write_file(
    path: str | os.PathLike[str],
    data: bytes,
    *,
    replace: Callable[[Path], bool] = _never,
    fsync: bool = True,
) -> Path:
    """Write ``data`` as the file ``path`` without ever writing through a link or over a file it may not
    replace (A-261); returns ``path`` as a :class:`~pathlib.Path`.

    The bytes go into a new file beside ``path`` (a random name, created exclusively and without following
    links), are flushed to the disk (``fsync``), and the file is then renamed to ``path``: an interrupted
    write leaves the old entry whole and no partial file. An entry already at ``path`` is replaced only if
    ``replace(path)`` is true (default: never, and then the file is linked into place, which fails if an
    entry appeared meanwhile); a link there is replaced as a name, its target untouched.
    """
    target = Path(path)
    temporary = target.with_name(f".{target.name}.{secrets.token_hex(6)}.tmp")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(temporary, flags, 0o644)
    try:
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            if fsync:
                os.fsync(fd)
        finally:
            os.close(fd)
        if os.path.lexists(target):
            if not replace(target):
                raise ValueError(f"path={str(target)!r}: exists and refimpl may not replace it")
            os.replace(temporary, target)
        else:
            os.link(temporary, target, follow_symlinks=False)  # no entry may appear in between
            os.unlink(temporary)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
    return target


def always(path: Path) -> bool:
    """A ``replace`` rule for library writers given one path to write: the entry there is replaced (a
    link as a name, never through it)."""
    return True


def write_figure(figure: Any, path: str | os.PathLike[str], **options: Any) -> Path:
    """Draw a matplotlib ``figure`` (``savefig`` ``options``) and write it as the file ``path`` with
    :func:`write_file`, replacing what is there as a name, never through a link; a PNG carries refimpl's
    mark (A-155, A-261)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, **options)
    data = buffer.getvalue()
    if options.get("format", "png") == "png":
        data = marked_png(data)
    return write_file(path, data, replace=always)


def marked_png(png: bytes) -> bytes:
    """``png`` with refimpl's ``tEXt`` chunk inserted after IHDR (the image itself is unchanged)."""
    if not png.startswith(_PNG_SIGNATURE) or png[12:16] != b"IHDR":
        raise ValueError("a figure is not a PNG file")
    chunk = struct.pack(">I", len(PNG_MARK)) + b"tEXt" + PNG_MARK
    chunk += struct.pack(">I", zlib.crc32(b"tEXt" + PNG_MARK))
    return png[:_AFTER_IHDR] + chunk + png[_AFTER_IHDR:]


def is_marked_png(path: Path) -> bool:
    """Whether ``path`` is a regular file (not a link) that refimpl wrote as a marked PNG."""
    if path.is_symlink() or not path.is_file():
        return False
    try:
        with open_regular(path) as handle:
            head = handle.read(_AFTER_IHDR + 12 + len(PNG_MARK))
    except (OSError, ValueError):
        return False
    return head.startswith(_PNG_SIGNATURE) and PNG_MARK in head
