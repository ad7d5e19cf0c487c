"""Shader files: loading with ``#include``, and errors that name file and line.

Each included file gets its own GLSL source-string number through ``#line``,
so the driver's ``0:12(5): error`` becomes ``shaders/mirror.frag:12: error``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from engine.errors import ShaderError
from engine.paths import shaders_dir

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error ..."; AMD/Intel: "ERROR: 0:12: ..."
_LOCATIONS = [
    re.compile(r"(?P<src>\d+):(?P<line>\d+)\(\d+\):\s*(?P<msg>.*)"),
    re.compile(r"(?P<src>\d+)\((?P<line>\d+)\)\s*:\s*(?P<msg>.*)"),
    re.compile(r"ERROR:\s*(?P<src>\d+):(?P<line>\d+):\s*(?P<msg>.*)"),
]


@dataclass
class ShaderSource:
    """Expanded GLSL text plus the file behind each source-string number."""

    text: str
    files: list[Path] = field(default_factory=list)
    mtimes: dict[Path, float] = field(default_factory=dict)


def load_source(name: str, folder: Path | None = None) -> ShaderSource:
    """Read ``folder/name`` and expand ``#include "file"`` (once per file)."""
    folder = folder or shaders_dir()
    src = ShaderSource("")
    src.text = _expand(folder / name, folder, src, set())
    return src


def _expand(path: Path, folder: Path, src: ShaderSource, seen: set[Path]) -> str:
    try:
        text = path.read_text(encoding="utf-8")
        src.mtimes[path] = path.stat().st_mtime
    except (OSError, UnicodeDecodeError) as exc:
        raise ShaderError(f"{_rel(path)}: cannot read shader: {exc}") from None
    number = len(src.files)
    src.files.append(path)
    out: list[str] = []
    lines = text.splitlines()
    for i, line in enumerate(lines, start=1):
        m = _INCLUDE.match(line)
        if not m:
            out.append(line)
            if line.lstrip().startswith("#version"):
                out.append(f"#line {i + 1} {number}")
            continue
        inc = (folder / m.group(1)).resolve()
        if inc in seen:
            out.append(f"#line {i + 1} {number}")
            continue
        seen.add(inc)
        if not inc.is_file():
            raise ShaderError(f"{_rel(path)}:{i}: included file not found: {m.group(1)}")
        out.append(_expand(inc, folder, src, seen))
        out.append(f"#line {i + 1} {number}")
    return "\n".join(out) + "\n"


def _rel(path: Path) -> str:
    try:
        return str(path.relative_to(shaders_dir().parent))
    except ValueError:
        return str(path)


def explain(log: str, stages: dict[str, ShaderSource]) -> str:
    """The first error of a moderngl compile/link log, located in its file.

    moderngl names the failing stage (``fragment_shader``) above the driver's
    log; link errors have no line, so they name every file of the program.
    """
    stage = next((s for s in stages if f"\n{s}\n" in f"\n{log}"), None)
    source = stages.get(stage) if stage else None
    for raw in log.splitlines():
        for pattern in _LOCATIONS:
            m = pattern.search(raw)
            if m and source is not None:
                n = int(m.group("src"))
                where = source.files[n] if n < len(source.files) else source.files[0]
                return f"{_rel(where)}:{m.group('line')}: {m.group('msg').strip()}"
    detail = next(
        (s.strip() for s in log.splitlines() if "error" in s.lower() and "failed" not in s.lower()),
        log.strip().splitlines()[0] if log.strip() else "unknown error",
    )
    names = ", ".join(_rel(s.files[0]) for s in stages.values() if s.files)
    return f"{names}: {detail}"
