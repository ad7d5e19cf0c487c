"""Reading untrusted files: the one place that opens a file a level names.

A level, and every file it leads to (textures, models, sky faces, a model's
buffers and materials), may be hostile: a FIFO or a device would block a read
forever, a symlink may lead out of the level's folder, a huge file would be read
whole. :func:`confine` and :func:`read_regular` own those rules; every reader goes
through them.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Sequence
from pathlib import Path

from .errors import AssetError
from .text import shown


class ReadRefused(AssetError):
    """A file was not read; ``reason`` says why without the path (callers add theirs)."""

    def __init__(self, path: Path | str, reason: str, size: int | None = None):
        self.path = Path(path)
        self.reason = reason
        self.size = size
        """The file's size when it was refused for being too large."""
        super().__init__(f"{shown(str(path))}: {reason}")


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


def _not_regular(mode: int) -> str:
    kind = _kind(mode)
    return kind if kind.startswith("not") else f"not a regular file ({kind})"


def read_regular(path: Path | str, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; :class:`ReadRefused` else.

    Stats first (a FIFO or device is never opened), then opens non-blocking and
    checks the opened file again (it may have been swapped in between), and
    checks the size before reading anything.
    """
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise ReadRefused(path, _not_regular(st.st_mode))
        if st.st_size > limit:
            raise ReadRefused(path, _too_large(st.st_size, limit), st.st_size)
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    except OSError as exc:
        raise ReadRefused(path, f"cannot read: {exc.strerror or exc}") from None
    except ValueError as exc:  # a NUL byte in the name
        raise ReadRefused(path, f"cannot read: {exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ReadRefused(path, _not_regular(st.st_mode))
        with os.fdopen(fd, "rb") as f:
            fd = -1
            data = f.read(limit + 1)  # stat can lie (/proc files say 0)
    except OSError as exc:
        raise ReadRefused(path, f"cannot read: {exc.strerror or exc}") from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > limit:
        raise ReadRefused(path, _too_large(len(data), limit), len(data))
    return data


def _too_large(size: int, limit: int) -> str:
    return f"file too large ({_mib(size)}; at most {_mib(limit)})"


def _mib(n: int) -> str:
    return f"{n / 1024**2:.1f} MiB" if n % 1024**2 else f"{n // 1024**2} MiB"


def confine(path: Path | str, roots: Sequence[Path], what: str = "file") -> Path:
    """The real path of ``path`` (symlinks resolved) if it lies in one of ``roots``.

    Raises :class:`ReadRefused` when it leads out of every root (e.g. a symlink
    in the level's folder to ``/etc/passwd``).
    """
    try:
        real = Path(path).resolve()
        folders = [Path(r).resolve() for r in roots]
    except (OSError, ValueError, RuntimeError) as exc:  # NUL bytes, symlink loops
        raise ReadRefused(path, f"invalid {what} path ({exc})") from None
    if not any(real.is_relative_to(root) for root in folders):
        where = shown(str(folders[0])) if folders else "?"
        raise ReadRefused(path, f"{what} path leaves the level folder {where} (refused)")
    return real
