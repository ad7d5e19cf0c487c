"""Writing a level file atomically, keeping the previous version as ``.bak``.

A crash or a full disk mid-save must never leave a half-written level: the
new text goes to a temporary file in the same folder, is flushed to disk, and
only then replaces the old file in one ``os.replace``. A level that is a
symbolic link is written where the link points (the link stays a link).
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
from pathlib import Path
from typing import Any

from engine.errors import FunhouseError
from engine.level.schema import Level
from engine.text import shown


def level_text(level: Level) -> str:
    """The file text: by alias, only the keys that were set (authors' files stay small)."""
    data = level.model_dump(mode="json", by_alias=True, exclude_unset=True)
    if "$schema" in data:  # editors look for it first
        data = {"$schema": data.pop("$schema"), **data}
    return dump_json(data, 0) + "\n"


def dump_json(value: Any, depth: int) -> str:
    """JSON with 2-space indents, short lists of scalars (vectors, colours) on one line."""
    pad, inner = "  " * depth, "  " * (depth + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {dump_json(v, depth + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list):
        if all(not isinstance(v, (dict, list)) for v in value):
            flat = "[" + ", ".join(dump_json(v, depth + 1) for v in value) + "]"
            if len(flat) <= 80:
                return flat
        if not value:
            return "[]"
        items = [inner + dump_json(v, depth + 1) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))  # 4 rather than 4.0: files stay as authors write them
    return json.dumps(value, ensure_ascii=False, allow_nan=False)


def _temp_name(path: Path, tag: str) -> Path:
    return path.with_name(f".{path.name}.{tag}-{secrets.token_hex(4)}.tmp")


def _write_synced(path: Path, data: bytes, mode_from: Path | None) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # umask applies
    with os.fdopen(fd, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    if mode_from is not None:
        shutil.copymode(mode_from, path)


def _sync_dir(folder: Path) -> None:
    """Make the rename itself durable (POSIX; a no-op where folders cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(fd)
    finally:
        os.close(fd)


def save_level(level: Level, path: str | Path) -> None:
    """Save atomically; an existing file is kept as ``NAME.json.bak``.

    Raises :class:`FunhouseError` (one line) when the file cannot be written.
    """
    save_text(level_text(level), path)


def save_text(text: str, path: str | Path, backup: bool = True) -> None:
    """Write ``text`` atomically (through a symbolic link, to its target); with
    ``backup`` an existing file is kept as ``NAME.json.bak`` beside it.

    Raises :class:`FunhouseError` (one line) when the file cannot be written;
    the old file is then as it was and no temporary file is left.
    """
    named = Path(path)
    data = text.encode("utf-8")
    temps: list[Path] = []
    try:
        path = named.resolve() if named.is_symlink() else named
        existed = path.is_file()
        new = _temp_name(path, "new")
        temps.append(new)
        _write_synced(new, data, path if existed else None)
        if existed and backup:
            bak_tmp = _temp_name(path, "bak")
            temps.append(bak_tmp)
            _write_synced(bak_tmp, path.read_bytes(), path)
            os.replace(bak_tmp, path.with_name(path.name + ".bak"))
        os.replace(new, path)
        temps.clear()
        _sync_dir(path.parent)
    except (OSError, RuntimeError) as exc:  # RuntimeError: a symlink loop
        reason = getattr(exc, "strerror", None) or exc
        raise FunhouseError(f"{shown(str(named), None)}: cannot save: {reason}") from None
    finally:
        for temp in temps:
            with contextlib.suppress(OSError):
                temp.unlink()
