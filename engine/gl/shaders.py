"""Shader files: loading with ``#include``, and errors that name file and line.

Each included file gets its own GLSL source-string number through ``#line``,
so the driver's ``0:12(5): error`` becomes ``shaders/mirror.frag:12: error``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from engine.assets import room_faces
from engine.errors import ShaderError
from engine.gl.bindings import binding_defines
from engine.gl.packing import glsl_structs, instance_glsl
from engine.level.schema import MAX_LIGHTS
from engine.paths import shaders_dir
from engine.render.frame import CAPTURE_FAR, CAPTURE_NEAR, MirrorKind, Source

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
# ``#include <name>``: text the engine generates, written once in Python
_GENERATED_INCLUDE = re.compile(r"^\s*#include\s+<([^>]+)>\s*$")


def room_faces_glsl() -> str:
    """The room box's texture axes per face (engine/assets/primitives.py, whose
    mesh lays them), as ``#include <room_faces>`` declares them for room.glsl."""
    _, us, vs = room_faces()

    def rows(a) -> str:
        return ", ".join("vec3(" + ", ".join(f"{v:.1f}" for v in r) + ")" for r in a)

    return (
        f"const vec3 k_room_u[6] = vec3[6]({rows(us)});\n"
        f"const vec3 k_room_v[6] = vec3[6]({rows(vs)});\n"
    )


GENERATED = {  # text written once in Python
    "std430": glsl_structs,  # the storage buffers' structs (engine/gl/packing.py)
    "instance": instance_glsl,  # the scene program's per-instance vertex attributes
    "room_faces": room_faces_glsl,  # the room mesh's texture axes (the depth fill)
}
# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error ..."; AMD/Intel: "ERROR: 0:12: ..."
_LOCATIONS = [
    re.compile(r"(?P<src>\d+):(?P<line>\d+)\(\d+\):\s*(?P<msg>.*)"),
    re.compile(r"(?P<src>\d+)\((?P<line>\d+)\)\s*:\s*(?P<msg>.*)"),
    re.compile(r"ERROR:\s*(?P<src>\d+):(?P<line>\d+):\s*(?P<msg>.*)"),
]


def engine_defines() -> dict[str, int | str]:
    """The engine's numbers every shader sees as ``#define``s, so the GLSL never
    repeats them: mirror kinds (``KIND_*``) and sources (``SOURCE_*``), the
    light limit, the captures' near and far planes, the texture units and
    storage-buffer bindings (``UNIT_*``, ``SSBO_*``: engine/gl/bindings.py)."""
    return {
        **binding_defines(),
        **{f"KIND_{k.name}": int(k) for k in MirrorKind},
        **{f"SOURCE_{s.name}": int(s) for s in Source},
        "MAX_LIGHTS": MAX_LIGHTS,
        "CAPTURE_NEAR": f"{CAPTURE_NEAR:.6f}",
        "CAPTURE_FAR": f"{CAPTURE_FAR:.6f}",
    }


ENGINE_DEFINES = engine_defines()


@dataclass
class ShaderSource:
    """Expanded GLSL text, and for each of its lines the file and line it came from.

    (Drivers number lines in the text they were given; Mesa ignores ``#line``'s
    source-string number, so the map is kept here instead.)
    """

    text: str
    files: list[Path] = field(default_factory=list)
    mtimes: dict[Path, float] = field(default_factory=dict)
    origin: list[tuple[Path, int]] = field(default_factory=list)

    def locate(self, line: int) -> tuple[Path, int]:
        if 1 <= line <= len(self.origin):
            return self.origin[line - 1]
        return (self.files[0] if self.files else Path("?"), line)


def load_source(name: str, folder: Path | None = None, defines: dict | None = None) -> ShaderSource:
    """Read ``folder/name`` and expand ``#include "file"`` (once per file).

    :data:`ENGINE_DEFINES`, then ``defines`` (a program variant), become
    ``#define NAME VALUE`` lines right after ``#version``; the line map keeps
    errors pointing at the file.
    """
    folder = folder or shaders_dir()
    src = ShaderSource("")
    lines: list[str] = []
    _expand(folder / name, folder, src, set(), lines)
    defines = {**ENGINE_DEFINES, **(defines or {})}
    if defines:
        at = next((i + 1 for i, t in enumerate(lines) if t.lstrip().startswith("#version")), 0)
        extra = [f"#define {k} {v}" for k, v in defines.items()]
        lines[at:at] = extra
        src.origin[at:at] = [src.origin[at - 1] if at else (folder / name, 0)] * len(extra)
    src.text = "\n".join(lines) + "\n"
    return src


def _expand(path: Path, folder: Path, src: ShaderSource, seen: set[Path], out: list[str]) -> None:
    try:
        text = path.read_text(encoding="utf-8")
        src.mtimes[path] = path.stat().st_mtime
    except (OSError, UnicodeDecodeError) as exc:
        raise ShaderError(f"{_rel(path)}: cannot read shader: {exc}") from None
    src.files.append(path)
    for i, line in enumerate(text.splitlines(), start=1):
        g = _GENERATED_INCLUDE.match(line)
        if g:
            if g.group(1) not in GENERATED:
                raise ShaderError(f"{_rel(path)}:{i}: no generated text <{g.group(1)}>")
            key = Path(f"<{g.group(1)}>")  # once per program, like a file
            if key not in seen:
                seen.add(key)
                generated = GENERATED[g.group(1)]().splitlines()
                out.extend(generated)
                src.origin.extend([(path, i)] * len(generated))  # errors name the #include
            continue
        m = _INCLUDE.match(line)
        if not m:
            out.append(line)
            src.origin.append((path, i))
            continue
        inc = (folder / m.group(1)).resolve()
        if inc in seen:
            continue
        seen.add(inc)
        if not inc.is_file():
            raise ShaderError(f"{_rel(path)}:{i}: included file not found: {m.group(1)}")
        _expand(inc, folder, src, seen, out)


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
                where, line = source.locate(int(m.group("line")))
                return f"{_rel(where)}:{line}: {m.group('msg').strip()}"
    detail = next(
        (s.strip() for s in log.splitlines() if "error" in s.lower() and "failed" not in s.lower()),
        log.strip().splitlines()[0] if log.strip() else "unknown error",
    )
    names = ", ".join(_rel(s.files[0]) for s in stages.values() if s.files)
    return f"{names}: {detail}"
