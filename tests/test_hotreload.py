"""Editing shaders and the level while the game runs: reload, or keep the last good one."""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest

from engine.app import Engine
from engine.errors import ShaderError
from engine.gl.backend import GLBackend
from engine.gl.programs import ProgramSet
from engine.hotreload import HotReload
from engine.level.loader import load_level
from engine.paths import shaders_dir
from tests.helpers import write_level

LEVEL = {"ambient": 1.0, "player": {"model": None},
         "entities": [{"mesh": "builtin:box", "position": [0, 1.7, 0], "color": [1, 0, 0]}]}  # fmt: skip


def bump_mtime(path):
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10_000_000))


@pytest.fixture
def shader_copy(tmp_path):
    folder = tmp_path / "shaders"
    shutil.copytree(shaders_dir(), folder)
    return folder


def centre(engine) -> np.ndarray:
    engine.step()
    img = engine.backend.read_frame()
    return img[img.shape[0] // 2, img.shape[1] // 2, :3]


def test_level_edit_reloads_and_a_broken_edit_keeps_the_last_good(tmp_path, gl_backend):
    path = write_level(tmp_path, LEVEL)
    e = Engine(gl_backend, size=(64, 36))
    e.load(load_level(path))
    e.set_view((0, 1.7, 3), (0, 1.7, 0))
    hot = HotReload(e)
    assert tuple(centre(e)) == (255, 0, 0)

    data = json.loads(path.read_text())
    data["entities"][0]["color"] = [0, 1, 0]
    path.write_text(json.dumps(data))
    bump_mtime(path)
    assert hot.poll(force=True) == "level reloaded: level.json"
    assert tuple(centre(e)) == (0, 255, 0)

    data["entities"][0]["colour"] = [0, 0, 1]  # a typo
    path.write_text(json.dumps(data))
    bump_mtime(path)
    message = hot.poll(force=True)
    assert "the last good one keeps running" in message
    assert "entities[0].colour: unknown key (did you mean 'color'?)" in message
    assert hot.error == message
    assert tuple(centre(e)) == (0, 255, 0)  # still running the good version
    e.close()


def test_player_keeps_its_place_across_a_reload(tmp_path, gl_backend):
    path = write_level(tmp_path, LEVEL)
    e = Engine(gl_backend, size=(32, 18))
    e.load(load_level(path))
    e.player_transform().position[:] = (1.0, 0.0, 2.0)
    e.reload(load_level(path))
    np.testing.assert_allclose(e.player_transform().position, (1, 0, 2))
    e.close()


def test_shader_error_names_file_and_line(gl_context, shader_copy):
    frag = shader_copy / "scene.frag"
    lines = frag.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if "f_color = vec4(c, 1.0);" in line)
    lines[at] = "    f_color = vec3(c);"
    frag.write_text("\n".join(lines) + "\n")
    with pytest.raises(ShaderError) as info:
        ProgramSet(gl_context, folder=shader_copy).load_all()
    message = str(info.value)
    assert f"scene.frag:{at + 1}:" in message and "vec3" in message
    gl_context.error  # noqa: B018 - compile failures leave no GL error behind


def test_error_in_a_program_variant_names_the_file_line(gl_context, shader_copy):
    # mirror.frag is built once per source with a #define put after #version;
    # the error still points at the line of the file.
    frag = shader_copy / "mirror.frag"
    lines = frag.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if "f_color = vec4(c * v_tint, 1.0);" in line)
    lines[at] = "    f_color = vec3(c);"
    frag.write_text("\n".join(lines) + "\n")
    with pytest.raises(ShaderError, match=rf"mirror.frag:{at + 1}:"):
        ProgramSet(gl_context, folder=shader_copy).load_all()


def test_error_in_an_included_file_names_that_file(gl_context, shader_copy):
    inc = shader_copy / "parallax.glsl"
    text = inc.read_text()
    old = "vec3 dir = p + d * t - capture;"
    assert old in text
    inc.write_text(text.replace(old, "vec3 dir = p + d * t - capture_point;"))
    line = next(i for i, s in enumerate(inc.read_text().splitlines(), 1) if "capture_point" in s)
    with pytest.raises(ShaderError, match=rf"parallax.glsl:{line}:"):
        ProgramSet(gl_context, folder=shader_copy).load_all()


def test_broken_shader_edit_keeps_the_last_good_programs(gl_context, shader_copy):
    backend = GLBackend(gl_context)
    backend.programs = ProgramSet(gl_context, folder=shader_copy)
    backend.programs.load_all()
    good = dict(backend.programs.programs)
    frag = shader_copy / "mirror.frag"
    frag.write_text(frag.read_text().replace("void main() {", "void main() { oops;", 1))
    bump_mtime(frag)
    changed, error = backend.reload_shaders()
    assert not changed and "mirror.frag:" in error and "oops" in error
    assert backend.programs.programs == good  # still the old ones
    assert backend.reload_shaders() == (False, None)  # not retried until the file changes again
    frag.write_text(frag.read_text().replace("void main() { oops;", "void main() {", 1))
    bump_mtime(frag)
    assert backend.reload_shaders() == (True, None)
    backend.release()
    assert gl_context.error == "GL_NO_ERROR"


def test_a_variant_that_fails_to_build_falls_back_to_the_plain_program(gl_context, shader_copy):
    # An error only the unrolled light loop compiles (the plain program loops
    # over u_light_count instead): the scene still draws, the error is kept.
    inc = shader_copy / "lighting.glsl"
    text = inc.read_text()
    marker = "    for (int i = 0; i < DIRECTIONAL_LIGHTS; ++i) {"
    assert marker in text
    inc.write_text(text.replace(marker, marker + " oops;", 1))
    line = next(i for i, s in enumerate(inc.read_text().splitlines(), 1) if " oops;" in s)
    programs = ProgramSet(gl_context, folder=shader_copy)
    programs.load_all()  # the plain programs build
    assert programs.error is None
    prog = programs.variant("scene", {"DIRECTIONAL_LIGHTS": 1, "POINT_LIGHTS": 0})
    assert prog is programs["scene"]
    assert f"lighting.glsl:{line}:" in programs.error and "oops" in programs.error
    programs.drop_variants()
    for p in programs.programs.values():
        p.release()


def test_an_edit_that_breaks_only_the_scenes_variant_is_reported_at_reload(
    tmp_path, gl_context, shader_copy
):
    backend = GLBackend(gl_context)
    backend.programs = ProgramSet(gl_context, folder=shader_copy)
    backend.programs.load_all()
    lit = {**LEVEL, "ambient": 0.2,
           "lights": [{"kind": "directional", "direction": [0, 0, 1], "intensity": 0.5}]}  # fmt: skip
    engine = Engine(backend, size=(64, 36))
    engine.load(load_level(write_level(tmp_path, lit)))
    engine.set_view((0, 1.7, 3), (0, 1.7, 0))
    before = centre(engine).astype(int)
    assert before[0] > before[1] + 100 and before[0] > 0.2 * 255 + 20  # the red box, lit
    inc = shader_copy / "lighting.glsl"
    marker = "    for (int i = 0; i < DIRECTIONAL_LIGHTS; ++i) {"
    inc.write_text(inc.read_text().replace(marker, marker + " oops;", 1))
    bump_mtime(inc)
    changed, error = backend.reload_shaders()
    assert changed and "lighting.glsl:" in error and "oops" in error
    assert np.abs(centre(engine).astype(int) - before).max() <= 1  # the plain program draws it
    engine.close()


# -- hostile edits while playing (issue 14, item 21) --------------------------------
HOSTILE_EDITS = {
    "a lone surrogate name": '{"format": 1, "name": "\\ud800", "mirrors": '
    '[{"name": "\\udfff", "position": [0, 1, -2], "size": [1, 1]}]}',
    "a 10 MB key": '{"format": 1, "' + "k" * 10_000_000 + '": 1}',
    "huge numbers": '{"format": 1, "player": {"speed": 1e39}, "entities": '
    '[{"mesh": "builtin:box", "position": [0, 0, 0], "scale": 1e-300}]}',
}


@pytest.mark.parametrize("edit", list(HOSTILE_EDITS))
def test_a_hostile_level_edit_keeps_the_last_good_level(tmp_path, edit):
    from engine.render.null_backend import NullBackend

    path = write_level(tmp_path, LEVEL)
    e = Engine(NullBackend(), size=(32, 18))
    e.load(load_level(path))
    hot = HotReload(e)
    path.write_text(HOSTILE_EDITS[edit], encoding="utf-8", errors="surrogatepass")
    bump_mtime(path)
    message = hot.poll(force=True)
    assert message.startswith("level not reloaded, the last good one keeps running: ")
    assert len(message) < 400 and "\n" not in message and message.isprintable()
    assert hot.level_problems and all(len(line) < 400 for line in hot.level_problems)
    assert e.level.level.entities[0].color == (1, 0, 0)  # the good level runs on
    e.step()
    e.close()


def test_a_level_that_fails_to_build_brings_the_last_good_one_back(tmp_path, monkeypatch):
    from engine.level import builder
    from engine.render.null_backend import NullBackend

    path = write_level(tmp_path, LEVEL)
    e = Engine(NullBackend(), size=(32, 18))
    e.load(load_level(path))
    hot = HotReload(e)
    data = json.loads(path.read_text())
    data["ambient"] = 0.5
    path.write_text(json.dumps(data))
    bump_mtime(path)
    real = builder.build_level

    def broken(loaded, resources):
        if loaded.level.ambient == 0.5:
            raise RuntimeError("out of something")
        return real(loaded, resources)

    monkeypatch.setattr("engine.app.build_level", broken)
    message = hot.poll(force=True)
    assert "last good one keeps running" in message and "RuntimeError: out of something" in message
    assert e.level.level.ambient == 1.0
    e.step()  # the world is whole
    assert e.render.report.pass_names
    e.close()


def test_a_shader_edit_dropping_a_bound_input_keeps_the_last_good_programs(gl_context, shader_copy):
    backend = GLBackend(gl_context)
    backend.programs = ProgramSet(gl_context, folder=shader_copy)
    backend.programs.load_all()
    good = dict(backend.programs.programs)
    vert = shader_copy / "scene.vert"
    text = vert.read_text()
    assert "in vec3 in_pos;" in text
    vert.write_text(text.replace("in vec3 in_pos;", "const vec3 in_pos = vec3(0.0);"))
    bump_mtime(vert)
    changed, error = backend.reload_shaders()  # it compiles; the engine binds in_pos
    assert not changed and "scene.vert: no vertex input 'in_pos'" in error
    assert backend.programs.programs == good
    backend.release()


def test_the_window_polls_through_hot_reload():
    """One watcher: the window has no file polling of its own."""
    import inspect

    from engine.platform import window

    source = inspect.getsource(window.GameWindow)
    assert "HotReload(" in source and "load_level(" not in source and "st_mtime" not in source
