"""The engine's numbers are written once, in Python: the shaders get them as #defines."""

from __future__ import annotations

import re

from engine.gl.programs import PROGRAMS, mirror_program
from engine.gl.shaders import ENGINE_DEFINES, load_source
from engine.level.schema import MAX_LIGHTS
from engine.paths import shaders_dir
from engine.render.frame import CAPTURE_FAR, CAPTURE_NEAR, MirrorKind, Source


def test_every_shader_gets_the_engine_defines():
    text = load_source("mirror.frag").text
    for s in Source:
        assert f"#define SOURCE_{s.name} {int(s)}" in text
    for k in MirrorKind:
        assert f"#define KIND_{k.name} {int(k)}" in text
    assert f"#define MAX_LIGHTS {MAX_LIGHTS}" in load_source("scene.frag").text
    assert ENGINE_DEFINES["CAPTURE_NEAR"] == f"{CAPTURE_NEAR:.6f}"
    assert ENGINE_DEFINES["CAPTURE_FAR"] == f"{CAPTURE_FAR:.6f}"


def test_no_shader_repeats_them():
    """No source compared with a bare number, no light limit or near/far of its own."""
    for path in shaders_dir().iterdir():
        code = "\n".join(line.split("//")[0] for line in path.read_text().splitlines())
        assert not re.search(r"source\s*==\s*\d", code, re.I), path.name
        assert not re.search(r"#define\s+(MAX_LIGHTS|CAPTURE_NEAR|CAPTURE_FAR)\b", code), path.name


def test_one_mirror_program_per_source():
    names = {n for n in PROGRAMS if n.startswith("mirror:")}
    assert names == {mirror_program(s) for s in Source}
    assert mirror_program(Source.REC0) == "mirror:rec0"
    assert all(PROGRAMS[mirror_program(s)][2]["MIRROR_SOURCE"] == s for s in Source)


def test_no_shader_writes_a_binding_number():
    """Texture units and storage bindings come from engine/gl/bindings.py."""
    for path in shaders_dir().iterdir():
        code = "\n".join(line.split("//")[0] for line in path.read_text().splitlines())
        assert not re.search(r"binding\s*=\s*\d", code), path.name


def test_programs_sample_at_the_units_the_backend_binds(gl_context):
    """Every sampler and storage block of every program (and of the depth-mirror
    variant, which reads the depths and the room's textures) sits where the
    backend binds the image or buffer it is named for."""
    import ctypes

    import moderngl

    from engine.gl import rawgl
    from engine.gl.bindings import UNITS, Storage
    from engine.gl.programs import ProgramSet
    from engine.parallax import DEPTH_SHADER_DEFINES

    programs = ProgramSet(gl_context)
    programs.load_all()
    depth = {"MIRROR_PARALLAX": 2, "ROOM_FILL": 1, **DEPTH_SHADER_DEFINES}
    built = {**programs.programs}
    for s in (Source.DYNAMIC, Source.REC0, Source.REC1):
        built[f"{mirror_program(s)} (depth)"] = programs.variant(mirror_program(s), depth)
    named = {"u_image": "overlay"}  # the window's image
    seen: set[str] = set()
    try:
        for label, prog in built.items():
            for name in prog:
                member = prog[name]
                if isinstance(member, moderngl.Uniform) and member.gl_type in SAMPLER_TYPES:
                    unit = named.get(name, name.removeprefix("u_"))
                    # (moderngl misreads cube-map-array samplers: ask GL)
                    value = ctypes.c_int(-1)
                    rawgl._fn("glGetUniformiv", rawgl._U, rawgl._I, ctypes.POINTER(ctypes.c_int))(
                        prog.glo, member.location, ctypes.byref(value)
                    )
                    assert value.value == UNITS[unit], (label, name)
                    seen.add(unit)
                elif isinstance(member, moderngl.StorageBlock):
                    assert member.binding == Storage[name.upper()], (label, name)
    finally:
        programs.drop_variants()
        for prog in programs.programs.values():
            prog.release()
    assert seen == set(UNITS)  # every unit is some program's


# GL_SAMPLER_CUBE, GL_SAMPLER_2D, GL_SAMPLER_2D_ARRAY, GL_SAMPLER_CUBE_MAP_ARRAY
SAMPLER_TYPES = {0x8B60, 0x8B5E, 0x8DC1, 0x900C}
