"""The renderer's shader programs, built from files, with hot reload.

A broken edit never takes the running game down: the last good program stays
in use and the error (file:line: message) is kept for the HUD and console.
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import moderngl

from engine.errors import ShaderError
from engine.gl.shaders import ShaderSource, _rel, explain, load_source
from engine.paths import shaders_dir
from engine.render.frame import Source


def mirror_program(source: int) -> str:
    """The name of the mirror program that samples ``source`` (``mirror:dynamic``...)."""
    return f"mirror:{Source(source).name.lower()}"


# name -> (vertex file, fragment file, defines)
PROGRAMS: dict[str, tuple[str, str, dict[str, int]]] = {
    "scene": ("scene.vert", "scene.frag", {}),
    "sky": ("sky.vert", "sky.frag", {}),
    # One mirror program per source: a CPU rasteriser runs every branch of a
    # per-pixel `if` on the source, texture fetches included.
    **{mirror_program(s): ("mirror.vert", "mirror.frag", {"MIRROR_SOURCE": int(s)}) for s in Source},
    "clear": ("clear.vert", "clear.frag", {}),  # the windows of cube faces a capture renders
    "overlay": ("overlay.vert", "overlay.frag", {}),  # the window's HUD
}


# vertex file -> the inputs the GL backend's vertex arrays bind by name: an edit
# that compiles but drops one (or leaves it unused, so the compiler drops it)
# would fail when the arrays are made, mid-frame; it is a broken edit instead
BOUND_INPUTS: dict[str, tuple[str, ...]] = {
    "scene.vert": ("in_pos", "in_model0", "in_view_proj0"),
    "mirror.vert": ("in_corner", "in_inst"),
}
CURVED_INPUTS = ("in_pos", "in_normal", "in_inst")  # mirror.vert with MIRROR_CURVED


def build(
    ctx: moderngl.Context, vert: str, frag: str, folder: Path, defines: dict | None = None
) -> tuple[moderngl.Program, list[ShaderSource]]:
    stages = {
        "vertex_shader": load_source(vert, folder, defines),
        "fragment_shader": load_source(frag, folder, defines),
    }
    try:
        prog = ctx.program(
            vertex_shader=stages["vertex_shader"].text,
            fragment_shader=stages["fragment_shader"].text,
        )
    except moderngl.Error as exc:
        raise ShaderError(explain(str(exc), stages)) from None
    bound = BOUND_INPUTS.get(vert, ())
    if (defines or {}).get("MIRROR_CURVED"):  # a curved mirror's mesh, not the quad
        bound = CURVED_INPUTS
    if (defines or {}).get("ONE_VIEW"):  # one view: the view's attributes go unread
        bound = tuple(name for name in bound if not name.startswith("in_view"))
    missing = [name for name in bound if name not in prog]
    if missing:
        prog.release()
        where = _rel(stages["vertex_shader"].files[0]) if stages["vertex_shader"].files else vert
        raise ShaderError(
            f"{where}: no vertex input {missing[0]!r} (the engine binds it: declare and use it)"
        )
    return prog, list(stages.values())


@dataclass
class ProgramSet:
    ctx: moderngl.Context
    folder: Path = field(default_factory=shaders_dir)
    programs: dict[str, moderngl.Program] = field(default_factory=dict)
    sources: dict[str, list[ShaderSource]] = field(default_factory=dict)
    error: str | None = None
    generation: int = 0  # bumps when programs are replaced (VAOs must follow)
    # (name, defines) -> a program specialised by extra defines (see variant)
    variants: dict[tuple, moderngl.Program] = field(default_factory=dict)

    def load_all(self) -> None:
        """Build every program; raises ShaderError on the first broken one."""
        self.drop_variants()
        for name, (vert, frag, defines) in PROGRAMS.items():
            self.programs[name], self.sources[name] = build(
                self.ctx, vert, frag, self.folder, defines
            )
        self.generation += 1

    def __getitem__(self, name: str) -> moderngl.Program:
        return self.programs[name]

    def variant(self, name: str, defines: Mapping[str, int | str]) -> moderngl.Program:
        """``name`` built with ``defines`` added (cached until the files change):
        one program per scene setup, its loops and branches fixed at compile
        time. A variant that fails to build falls back to the plain program,
        with the error kept like a broken edit's."""
        key = (name, tuple(sorted(defines.items())))
        prog = self.variants.get(key)
        if prog is None:
            vert, frag, base = PROGRAMS[name]
            try:
                prog, _ = build(self.ctx, vert, frag, self.folder, {**base, **defines})
            except ShaderError as exc:
                self.error = str(exc)
                prog = self.programs[name]
            self.variants[key] = prog
        return prog

    def drop_variant(self, name: str, defines: Mapping[str, int | str]) -> None:
        """Release one variant (one no frame will ask for again)."""
        prog = self.variants.pop((name, tuple(sorted(defines.items()))), None)
        if prog is not None and prog not in self.programs.values():
            prog.release()

    def drop_variants(self) -> None:
        for prog in self.variants.values():
            if prog not in self.programs.values():
                prog.release()
        self.variants.clear()

    def changed(self) -> bool:
        for sources in self.sources.values():
            for s in sources:
                for path, mtime in s.mtimes.items():
                    try:
                        if path.stat().st_mtime != mtime:
                            return True
                    except OSError:
                        return True
        return False

    def reload_if_changed(self) -> bool:
        """Rebuild after a file changed; keep the old programs if the edit is broken."""
        if not self.changed():
            return False
        fresh: dict[str, moderngl.Program] = {}
        fresh_src: dict[str, list[ShaderSource]] = {}
        try:
            for name, (vert, frag, defines) in PROGRAMS.items():
                fresh[name], fresh_src[name] = build(self.ctx, vert, frag, self.folder, defines)
        except ShaderError as exc:
            for p in fresh.values():
                p.release()
            self.error = str(exc)
            # remember the broken files' times so we do not retry every frame
            for srcs in self.sources.values():
                for s in srcs:
                    for path in s.mtimes:
                        with contextlib.suppress(OSError):
                            s.mtimes[path] = path.stat().st_mtime
            return False
        self.drop_variants()
        for p in self.programs.values():
            p.release()
        self.programs, self.sources, self.error = fresh, fresh_src, None
        self.generation += 1
        return True


def uniform(prog: moderngl.Program, name: str) -> moderngl.Uniform:
    """``prog[name]`` as the uniform it is (moderngl types members as any kind)."""
    member = prog[name]
    assert isinstance(member, moderngl.Uniform), name
    return member


def set_uniform(prog: moderngl.Program, name: str, value) -> None:
    """Set a uniform the program has; an array (a tuple of rows) as long as the
    program keeps it (a compiler may shorten it to what is read)."""
    if name in prog:
        u = uniform(prog, name)
        if u.array_length > 1 and isinstance(value, tuple):
            value = value[: u.array_length]
        u.value = value
