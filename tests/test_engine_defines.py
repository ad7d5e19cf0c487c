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
