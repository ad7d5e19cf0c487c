"""Reading a level file: bytes -> JSON -> :class:`Level`, then its asset files.

A level is untrusted input. Every mistake becomes a :class:`Problem` naming the
file and JSON path, all of them are reported at once in one :class:`LevelError`,
and no other exception type escapes :func:`load_level` for any file content.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, Literal

from pydantic import ValidationError

from engine.errors import AssetError, LevelError, Problem
from engine.files import ReadRefused, read_regular
from engine.level.jsonschema import level_json_schema
from engine.level.messages import capped, convert, join_key, short
from engine.level.save import save_level
from engine.level.schema import MAX_FILE_BYTES, Level
from engine.text import shown

__all__ = [
    "LoadedLevel",
    "check_assets",
    "level_json_schema",
    "load_level",
    "parse_level",
    "save_level",
]


@dataclass(frozen=True)
class LoadedLevel:
    """A validated level and where it came from (asset paths are relative to ``base_dir``)."""

    level: Level
    path: Path
    base_dir: Path
    # the file's text as read (a leading BOM kept): saves splice edits into it and
    # compare it with the file to tell an outside edit from our own save
    text: str | None = field(default=None, compare=False, repr=False)


class _Fail(Exception):
    """Internal: stops loading with these problems."""

    def __init__(self, problems: list[Problem]):
        self.problems = problems


class _Obj(dict):
    """A JSON object that remembers keys given more than once."""

    duplicates: list[str]


def _pairs(pairs: list[tuple[str, Any]]) -> _Obj:
    obj = _Obj()
    obj.duplicates = []
    for key, value in pairs:
        if key in obj and key not in obj.duplicates:
            obj.duplicates.append(key)
        obj[key] = value
    return obj


def _duplicates(root: Any) -> Iterator[tuple[str, str]]:
    """(path, key) for every duplicated key, walking iteratively (files may nest deeply)."""
    stack: list[tuple[str, Any]] = [("", root)]
    while stack:
        path, node = stack.pop()
        if isinstance(node, _Obj):
            for key in node.duplicates:
                yield join_key(path, key), key
            stack.extend((join_key(path, k), v) for k, v in node.items())
        elif isinstance(node, list):
            stack.extend((f"{path}[{i}]", v) for i, v in enumerate(node))


def _read_text(path: Path, file: str) -> str:
    if not file:
        raise _Fail([Problem(file, "", "empty path (expected a level file name)")])
    try:
        data = read_regular(path, MAX_FILE_BYTES)
    except ReadRefused as exc:
        reason = exc.reason if exc.reason.startswith("cannot") else f"cannot read: {exc.reason}"
        if exc.size is not None:
            reason = _too_large(exc.size)
        raise _Fail([Problem(file, "", reason)]) from None
    try:
        return data.decode("utf-8")  # a BOM stays: saving writes the file back as it was
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        where = f"line {line} column {column}"
        bad = data[exc.start : exc.start + 1].hex()
        raise _Fail([Problem(file, where, f"not UTF-8 text (byte 0x{bad})")]) from None


def _too_large(size: int) -> str:
    mib = MAX_FILE_BYTES // (1024 * 1024)
    return f"file too large ({size / 1024**2:.1f} MiB; a level may be at most {mib} MiB)"


def _parse_json(text: str, file: str) -> Any:
    if not text.strip():
        raise _Fail([Problem(file, "", "empty file (expected a JSON object)")])
    try:
        return json.loads(text, object_pairs_hook=_pairs)
    except json.JSONDecodeError as exc:
        where = f"line {exc.lineno} column {exc.colno}"
        raise _Fail([Problem(file, where, f"invalid JSON: {exc.msg}")]) from None
    except RecursionError:
        raise _Fail([Problem(file, "", "invalid JSON: nested too deeply")]) from None
    except ValueError as exc:  # e.g. an integer with more than 4300 digits
        raise _Fail([Problem(file, "", f"invalid JSON: {exc}")]) from None


def _kind(value: Any) -> str:
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if value is None:
        return "null"
    return short(value)


def parse_level(text: str, file: str = "<level>") -> Level:
    """Validate JSON text as a level; raises :class:`LevelError` with every problem."""
    try:
        return _parse(text, file)
    except _Fail as fail:
        raise LevelError(_final(fail.problems)) from None


def _parse(text: str, file: str) -> Level:
    data = _parse_json(text, file)
    if not isinstance(data, dict):
        raise _Fail([Problem(file, "", f"expected a JSON object at the top, got {_kind(data)}")])
    problems = [
        Problem(file, p, f"duplicate key {k!r} (each key may appear once)")
        for p, k in _duplicates(data)
    ]
    try:
        level = Level.model_validate(data, by_alias=True, by_name=False)
    except ValidationError as exc:
        problems += convert(file, exc.errors(include_url=False))
        level = None
    except RecursionError:
        problems.append(Problem(file, "", "nested too deeply"))
        level = None
    if problems or level is None:
        raise _Fail(problems)
    return level


def check_assets(loaded: LoadedLevel) -> list[Problem]:
    """Resolve and load every asset a level names; one problem per bad reference.

    Files are loaded (not only found) so that a file that is not what its
    extension says is reported now, at its JSON path, and not mid-game.
    """
    return _check_assets(loaded, str(loaded.path))


def _check_assets(loaded: LoadedLevel, file: str) -> list[Problem]:
    from engine.assets.models import load_model
    from engine.assets.resolve import resolve_ref
    from engine.assets.sky import load_sky_folder, sky_folder, sky_roots
    from engine.assets.textures import load_image
    from engine.paths import assets_dir

    roots = [assets_dir()]
    level = loaded.level
    problems: list[Problem] = []
    seen: dict[tuple[str, str], str | None] = {}  # (kind, file) -> its problem, if any

    def check(json_path: str, ref: str | None, kind: Literal["mesh", "texture", "sky"]) -> None:
        if ref is None:
            return
        try:
            if kind == "sky":
                folder = sky_folder(ref, loaded.base_dir, roots)
                try:
                    load_sky_folder(folder, sky_roots(ref, loaded.base_dir, roots))
                except AssetError as exc:  # name the face as the level does
                    message, named = str(exc), shown(str(folder))
                    if not ref.startswith("builtin:") and message.startswith(named):
                        message = shown(ref.rstrip("/")) + message[len(named) :]
                    problems.append(Problem(file, json_path, message))
                return
            resolved = resolve_ref(ref, loaded.base_dir, roots, kind=kind)
            if isinstance(resolved, str):
                return  # a builtin that exists
            key = (kind, str(resolved))
            if key not in seen:  # many entities may share one file: load it once
                loader = load_model if kind == "mesh" else load_image
                seen[key] = _try_load(partial(loader, roots=[loaded.base_dir, *roots]), resolved)
            problem = seen[key]
            if problem is not None:
                named = shown(str(resolved))
                if problem.startswith(named):  # name the file as the level does
                    problem = shown(ref) + problem[len(named) :]
                problems.append(Problem(file, json_path, problem))
        except AssetError as exc:
            problems.append(Problem(file, json_path, str(exc)))
        except Exception as exc:  # a loader bug must not hide behind a traceback
            problems.append(
                Problem(file, json_path, f"cannot load {shown(repr(ref))}: {_describe(exc)}")
            )

    refused = _texture_budget(loaded, file, roots)
    problems += refused
    skip_textures = bool(refused)  # decoding them is what takes minutes
    if level.room is not None and not skip_textures:
        check("room.texture", level.room.texture, "texture")
    if level.sky is not None:
        check("sky.cubemap", level.sky.cubemap, "sky")
    check("player.model", level.player.model, "mesh")
    for i, entity in enumerate(level.entities):
        check(f"entities[{i}].mesh", entity.mesh, "mesh")
        if not skip_textures:
            check(f"entities[{i}].texture", entity.texture, "texture")
    for i, mirror in enumerate(level.mirrors):
        check(f"mirrors[{i}].mesh", mirror.mesh, "mesh")
    return [Problem(p.file, p.path, _clean(p.message)) for p in problems]


def _texture_budget(loaded: LoadedLevel, file: str, roots: list[Path]) -> list[Problem]:
    """Texture layers and decoded bytes against engine/gpu_memory.py's limits,
    from the files' headers, before any image is decoded."""
    from engine.assets.resolve import resolve_ref
    from engine.assets.textures import image_size
    from engine.gpu_memory import (
        MAX_TEXTURE_LAYERS,
        TEXTURE_SIZE,
        TEXTURE_SOURCE_BUDGET_BYTES,
    )

    level = loaded.level
    refs = {e.texture for e in level.entities if e.texture is not None}
    if level.room is not None and level.room.texture is not None:
        refs.add(level.room.texture)
    if len(refs) > MAX_TEXTURE_LAYERS:
        return [
            Problem(
                file,
                "entities",
                f"{len(refs)} distinct textures, at most {MAX_TEXTURE_LAYERS} (the GPU's "
                "texture array layers): share textures between entities",
            )
        ]
    total = 0
    for ref in sorted(refs):
        try:
            resolved = resolve_ref(ref, loaded.base_dir, roots, kind="texture")
        except AssetError:
            continue  # reported where it is named
        if isinstance(resolved, str):
            total += TEXTURE_SIZE * TEXTURE_SIZE * 4
            continue
        size = image_size(resolved, [loaded.base_dir, *roots])
        if size is not None:
            total += size[0] * size[1] * 4
    if total > TEXTURE_SOURCE_BUDGET_BYTES:
        mib = TEXTURE_SOURCE_BUDGET_BYTES // 2**20
        return [
            Problem(
                file,
                "entities",
                f"the textures take {total / 2**20:.0f} MiB decoded, over the {mib} MiB "
                "budget: use smaller images (each is resampled to "
                f"{TEXTURE_SIZE}x{TEXTURE_SIZE} anyway)",
            )
        ]
    return []


def _try_load(loader: Callable[[Path], object], path: Path) -> str | None:
    """Load a file and drop the result; its problem as text, or None."""
    try:
        loader(path)
    except AssetError as exc:
        return str(exc)
    except Exception as exc:  # a loader bug must not hide behind a traceback
        return f"cannot load {shown(repr(path.name))}: {_describe(exc)}"
    return None


def _final(problems: list[Problem]) -> list[Problem]:
    """Capped, one line each and printable (a reference may hold a newline or a lone surrogate)."""
    return [Problem(p.file, _clean(p.path), _clean(p.message)) for p in capped(problems)]


def _clean(text: str) -> str:
    return shown(" ".join(text.splitlines()), None)


def _describe(exc: BaseException) -> str:
    text = shown(str(exc).splitlines()[0], 200) if str(exc).strip() else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def load_level(path: str | Path, check_files: bool = True) -> LoadedLevel:
    """Read, validate and (with ``check_files``) check the assets of a level file.

    Raises :class:`LevelError` listing every problem found; never anything else.
    """
    file = str(path)
    try:
        p = Path(path)
        text = _read_text(p, file)
        level = _parse(text.removeprefix("\ufeff"), file)
        loaded = LoadedLevel(level, p, p.resolve().parent, text)
        if check_files:
            problems = _check_assets(loaded, file)
            if problems:
                raise _Fail(problems)
        return loaded
    except _Fail as fail:
        raise LevelError(_final(fail.problems)) from None
    except LevelError:
        raise
    except (MemoryError, RecursionError) as exc:
        raise LevelError(
            [Problem(file, "", f"level too complex to load ({_describe(exc)})")]
        ) from None
    except Exception as exc:  # never a traceback for a user's file
        raise LevelError([Problem(file, "", f"cannot load: {_describe(exc)}")]) from None
