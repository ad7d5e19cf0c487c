"""Real renders on the headless GL context, checked pixel by pixel."""

from __future__ import annotations

from pathlib import Path

import esper
import numpy as np
import pytest
from PIL import Image

from engine.app import Engine
from engine.components import Light
from engine.gl.lights import SETTLE_FRAMES, LightBaker
from engine.level.loader import load_level
from engine.paths import levels_dir
from tests.conftest import save_failure
from tests.helpers import engine_for, pixel

GOLDEN = Path(__file__).parent / "golden"
UNLIT = {"ambient": 1.0, "lights": [], "player": {"model": None}}  # colour = albedo exactly
CLEAR = np.array([0.05, 0.05, 0.08])


def frame(engine: Engine, steps: int = 1) -> np.ndarray:
    for _ in range(steps):
        engine.step()
    return engine.backend.read_frame()


def test_primitive_in_front_has_its_colour_and_corners_show_background(tmp_path, gl_backend):
    data = {
        **UNLIT,
        "entities": [{"mesh": "builtin:box", "position": [0, 1.7, 0], "color": [1, 0, 0]}],
    }
    e = engine_for(tmp_path, data, gl_backend, size=(160, 90))
    e.set_view((0, 1.7, 3), (0, 1.7, 0))
    img = frame(e)
    np.testing.assert_allclose(pixel(img, 0.5, 0.5), [1, 0, 0], atol=2 / 255)
    for x, y in ((0, 0), (0.99, 0), (0, 0.99), (0.99, 0.99)):
        np.testing.assert_allclose(pixel(img, x, y), CLEAR, atol=2 / 255)
    e.close()


def test_a_backend_builds_from_the_shader_folder_it_is_given(tmp_path, gl_context):
    """``GLBackend(shaders=...)`` (what bench/ab_shaders.py times against the
    shipped folder): an edited copy draws what the edit says, the shipped one
    what it did."""
    import shutil

    from engine.gl.backend import GLBackend
    from engine.paths import shaders_dir

    variant = tmp_path / "shaders"
    shutil.copytree(shaders_dir(), variant)
    frag = variant / "scene.frag"
    edit = "void main() {\n    f_color = vec4(0.0, 1.0, 0.0, 1.0);\n    return;"
    frag.write_text(frag.read_text().replace("void main() {", edit, 1))
    data = {**UNLIT, "entities": [{"mesh": "builtin:box", "position": [0, 1.7, 0], "color": [1, 0, 0]}]}
    centre = {}
    for name, folder in (("shipped", None), ("variant", variant)):
        backend = GLBackend(gl_context, shaders=folder)
        e = engine_for(tmp_path, data, backend, size=(160, 90))
        e.set_view((0, 1.7, 3), (0, 1.7, 0))
        centre[name] = pixel(frame(e), 0.5, 0.5)
        e.close()
        backend.release()
    np.testing.assert_allclose(centre["shipped"], [1, 0, 0], atol=2 / 255)
    np.testing.assert_allclose(centre["variant"], [0, 1, 0], atol=2 / 255)
    assert gl_context.error == "GL_NO_ERROR"


def test_lighting_follows_the_normal(tmp_path, gl_backend):
    # Directional light from +Y: the top of a box is lit fully, its front only by ambient.
    data = {"ambient": 0.25, "lights": [{"kind": "directional", "direction": [0, 1, 0], "intensity": 0.75}],
            "entities": [{"mesh": "builtin:box", "position": [0, 0, 0], "color": [1, 1, 1], "specular": 0}]}  # fmt: skip
    e = engine_for(tmp_path, data, gl_backend, size=(160, 160))
    e.set_view((0, 1.2, 1.2), (0, 0, 0))
    img = frame(e)
    top, front = pixel(img, 0.5, 0.4), pixel(img, 0.5, 0.62)
    np.testing.assert_allclose(top, [1, 1, 1], atol=3 / 255)
    np.testing.assert_allclose(front, [0.25] * 3, atol=3 / 255)
    e.close()


FACES = [  # direction, colour of builtin:axes' face (see tools/make_sky.py)
    ((1, 0, 0), (1, 0, 0)), ((-1, 0, 0), (0, 1, 1)), ((0, 1, 0), (0, 1, 0)),
    ((0, -1, 0), (1, 0, 1)), ((0, 0, 1), (0, 0, 1)), ((0, 0, -1), (1, 1, 0)),
]  # fmt: skip


@pytest.mark.parametrize(("direction", "colour"), FACES)
def test_each_sky_face_shows_its_image_the_right_way_up(tmp_path, gl_backend, direction, colour):
    data = {"sky": {"cubemap": "builtin:axes"}, "player": {"model": None}}
    e = engine_for(tmp_path, data, gl_backend, size=(64, 64))
    e.set_view((0, 0, 0), direction, fov_y=90.0)
    img = frame(e).astype(float) / 255
    hue = img[20:44, 4:12, :3].mean(axis=(0, 1))  # away from the centre disc
    assert np.argmax(hue) in np.flatnonzero(np.array(colour) == 1)
    assert all((hue > 0.3) == (np.array(colour) == 1)), hue
    # Top quarter of each face image is brighter: it must be at the top of the view.
    assert img[4:12, 24:40].mean() > img[52:60, 24:40].mean() + 0.03
    # The marker square in the image's top-left corner: seen from inside the
    # cube (GL's cube-map convention), image-left is screen-right.
    assert img[5:10, 53:58, :3].mean() > 0.9 and img[5:10, 6:11, :3].mean() < 0.9
    e.close()


def test_showcase_matches_golden_image(gl_backend):
    e = Engine(gl_backend, size=(320, 180))
    e.load(load_level(levels_dir() / "showcase.json"))
    img = frame(e, steps=3)[..., :3]
    e.close()
    assert_matches_golden("showcase", img)


def assert_matches_golden(name: str, img: np.ndarray) -> None:
    """``img`` against the golden image ``name`` in tests/golden (written, and the test skipped, if
    missing). Measured: 0 against itself on llvmpipe run after run; the bounds sit
    just above, so a bump 40 % too strong or a stale golden fails."""
    golden_path = GOLDEN / f"{name}.png"
    if not golden_path.exists():  # pragma: no cover - first run writes it, to be reviewed
        Image.fromarray(img).save(golden_path)
        pytest.skip("golden image written; look at it and commit it")
    golden = np.asarray(Image.open(golden_path).convert("RGB"))
    diff = np.abs(img.astype(int) - golden.astype(int))
    if diff.mean() > 0.05 or np.percentile(diff, 99.5) > 2:
        save_failure(name, actual=img, golden=golden, diff=np.clip(diff * 4, 0, 255))
        pytest.fail(f"{name} differs from golden: mean {diff.mean():.3f}, see tests/_failures/")


def test_the_scenes_program_variant_renders_what_the_generic_program_does(gl_backend):
    # The showcase has a directional and a point light, shiny and textured
    # objects: its variant unrolls both light loops and keeps every feature.
    level = load_level(levels_dir() / "showcase.json")
    shots = {}
    for name in ("variant", "generic"):
        e = Engine(gl_backend, size=(320, 180))
        if name == "generic":
            gl_backend._scene_variant = lambda scene, point, baked=None: gl_backend.programs["scene"]
            gl_backend.scene_programs.one_view = False  # (the one-view variant would be one too)
        e.load(level)
        shots[name] = frame(e, steps=3)[..., :3].astype(int)
        e.close()
    del gl_backend._scene_variant
    gl_backend.scene_programs.one_view = True
    assert shots["variant"].std() > 10  # a real picture
    diff = np.abs(shots["variant"] - shots["generic"])
    if diff.max() > 1:
        save_failure("variant", variant=shots["variant"], generic=shots["generic"])
    assert diff.max() <= 1


def test_baked_lights_render_what_the_light_uniforms_do(gl_backend):
    # The showcase (a directional and a point light, shiny and textured objects)
    # with its lights compiled in as constants and read from uniforms: the
    # same pixels, and the baked program really has no light uniforms left.
    level = load_level(levels_dir() / "showcase.json")
    shots = {}
    for bake in (True, False):
        gl_backend.scene_programs.light_baker = LightBaker(enabled=bake)
        e = Engine(gl_backend, size=(320, 180))
        e.load(level)
        shots[bake] = frame(e, steps=3)[..., :3].astype(int)
        prog = gl_backend.scene_programs.program
        assert gl_backend.scene_programs.light_baker.baked is bake
        assert ("u_light_col" in prog) is not bake and ("u_ambient" in prog) is not bake
        e.close()
    gl_backend.scene_programs.light_baker = LightBaker()
    assert shots[True].std() > 10  # a real picture
    diff = np.abs(shots[True] - shots[False])
    if diff.max() > 0:
        save_failure("baked", baked=shots[True], uniforms=shots[False])
    assert diff.max() == 0


def test_the_frame_reads_top_row_first_with_or_without_the_drivers_row_inversion(
    tmp_path, gl_backend
):
    # GL_MESA_pack_invert hands the rows over top first; without it the backend
    # flips them itself. Either way: the same picture (the sky's brighter top
    # quarter at the top), a new array each read, and the cubes still read in
    # GL's own row order afterwards (the inversion is switched off again).
    data = {"sky": {"cubemap": "builtin:axes"}, "player": {"model": None},
            "mirrors": [{"position": [0, 0, -3], "size": [2, 2], "reflection": "dynamic",
                         "resolution": 32}]}  # fmt: skip
    e = engine_for(tmp_path, data, gl_backend, size=(64, 48))
    e.set_view((0, 0, 0), (1, 0, 0), fov_y=90.0)
    e.step()
    assert gl_backend.pack_invert  # Mesa has it: the branch the tests run on
    cube_before = gl_backend.read_cube("dynamic", 0)
    shots = {}
    for invert in (True, False):
        gl_backend.pack_invert = invert
        shots[invert] = gl_backend.read_frame()
    gl_backend.pack_invert = True
    again = gl_backend.read_frame()
    assert again is not shots[True] and not np.shares_memory(again, shots[True])
    np.testing.assert_array_equal(shots[True], shots[False])
    img = shots[True].astype(float)
    assert img[:12].mean() > img[-12:].mean() + 5  # the sky face's top at the top
    np.testing.assert_array_equal(gl_backend.read_cube("dynamic", 0), cube_before)
    e.close()


def test_a_pass_of_one_view_draws_with_the_one_view_program_and_the_same_pixels(gl_backend):
    # The showcase: its main view is a pass of one view (read at a constant index),
    # its captures many (at each instance's); the one-view program changes no pixel.
    level = load_level(levels_dir() / "showcase.json")
    shots, used = {}, {}
    draw = gl_backend._draw

    def recording(data, *args, **kw):
        used.setdefault(len(data.views) == 1, set()).add(gl_backend.scene_programs.one_view)
        return draw(data, *args, **kw)

    gl_backend._draw = recording
    for one in (True, False):
        gl_backend.scene_programs.one_view = one
        e = Engine(gl_backend, size=(320, 180))
        e.load(level)
        shots[one] = frame(e, steps=3)[..., :3].astype(int)
        if one:
            prog = gl_backend.scene_programs.program_one
            assert prog is not gl_backend.scene_programs.program and prog is not gl_backend.programs["scene"]
            assert "in_view_proj0" not in prog and "in_view_proj0" in gl_backend.scene_programs.program
        e.close()
    del gl_backend._draw
    gl_backend.scene_programs.one_view = True
    assert used[True] == {True, False} and used[False] == {True, False}  # both kinds of pass ran
    assert shots[True].std() > 10
    diff = np.abs(shots[True] - shots[False])
    if diff.max() > 0:
        save_failure("one-view", one=shots[True], general=shots[False])
    assert diff.max() == 0


# Directional lights only, nothing shines (a room and the player's model do:
# neither here): flat meshes (the boxes) are lit per vertex, round ones (the
# sphere) per pixel, and the mirror's captures draw both.
FLAT_LIT = {
    "sky": {"cubemap": "builtin:default"},
    "ambient": 0.3,
    "lights": [{"kind": "directional", "direction": [0.3, 1, 0.5], "intensity": 0.5},
               {"kind": "directional", "direction": [-0.6, 0.4, -0.2], "intensity": 0.3}],
    "player": {"position": [0, 0, 2.5], "model": None},
    "entities": [
        {"mesh": "builtin:box", "position": [0, -0.05, 0], "scale": [8, 0.1, 8],
         "texture": "builtin:grid", "color": [0.8, 0.8, 0.8], "specular": 0},
        {"mesh": "builtin:box", "position": [-1, 0.5, -1], "rotation": [35, 10, 0],
         "scale": [1, 0.6, 1.5], "color": [0.9, 0.5, 0.2], "specular": 0},
        {"mesh": "builtin:sphere", "position": [1, 0.8, -1.5], "color": [0.2, 0.6, 0.9],
         "specular": 0},
    ],
    "mirrors": [{"position": [0, 1.1, -3.95], "size": [3.5, 2.2], "reflection": "dynamic",
                 "resolution": 128}],
}  # fmt: skip


@pytest.mark.parametrize("level", ["flat_lit", "showcase"])
def test_flat_meshes_lit_per_vertex_have_the_pixels_of_per_pixel_lighting(
    tmp_path, gl_backend, level
):
    # The showcase has a point light and shiny objects: no mesh is lit per vertex
    # there (a point light's or a highlight's light varies across a flat triangle).
    if level == "showcase":
        data = load_level(levels_dir() / "showcase.json")
    else:
        from tests.helpers import write_level

        data = load_level(write_level(tmp_path, FLAT_LIT))
    shots, lit = {}, {}
    for on in (True, False):
        gl_backend.scene_programs.vertex_lit = on
        e = Engine(gl_backend, size=(320, 180))
        e.load(data)
        e.set_view((0.4, 1.6, 2.5), (0.0, 1.2, -4.0))
        shots[on] = frame(e, steps=3)[..., :3].astype(int)
        lit[on] = gl_backend.scene_programs.lit_program is not None
        e.close()
    gl_backend.scene_programs.vertex_lit = True
    assert lit == {True: level == "flat_lit", False: False}
    assert shots[True].std() > 10  # a real picture
    diff = np.abs(shots[True] - shots[False])
    if diff.max() > 1:
        save_failure(f"vertex-lit-{level}", vertex=shots[True], pixel=shots[False])
    assert diff.max() <= 1 and (diff > 0).mean() < 0.001


def test_draws_in_which_nothing_shines_use_the_matte_program_and_keep_their_pixels(gl_backend):
    # The showcase: its room is matte at this quality (its 0.05 sheen is below
    # Quality.min_specular), the ball and the pill shine. The room's draw takes the
    # program without highlight code; the picture is the scene program's.
    assert gl_backend.quality.min_specular > 0.05  # medium, what auto is on llvmpipe
    level = load_level(levels_dir() / "showcase.json")
    shots, used = {}, {}
    for on in (True, False):
        gl_backend.scene_programs.matte = on
        e = Engine(gl_backend, size=(320, 180))
        e.load(level)
        shots[on] = frame(e, steps=3)[..., :3].astype(int)
        used[on] = gl_backend.scene_programs.matte_program is not gl_backend.scene_programs.program
        e.close()
    gl_backend.scene_programs.matte = True
    assert used == {True: True, False: False}
    assert shots[True].std() > 10
    diff = np.abs(shots[True] - shots[False])
    if diff.max() > 1:
        save_failure("matte", matte=shots[True], scene=shots[False])
    assert diff.max() <= 1 and (diff > 0).mean() < 0.001


def test_a_highlight_fainter_than_the_qualitys_floor_is_not_drawn_and_others_are(
    tmp_path, gl_backend
):
    # A room (its sheen: specular 0.05) lit by a point light over the floor, and a
    # shiny ball (0.5). With no floor the room's highlight brightens the floor
    # below the light; at medium it is gone, and the ball's stays as it was.
    from dataclasses import replace

    data = {"room": {"min": [-3, 0, -3], "max": [3, 3, 3]}, "ambient": 0.2,
            "lights": [{"kind": "point", "position": [0, 2.5, -1], "intensity": 1.0, "range": 8}],
            "player": {"model": None},
            "entities": [{"mesh": "builtin:sphere", "position": [1.2, 0.6, -1.5],
                          "color": [0.2, 0.3, 0.8], "specular": 0.5, "shininess": 24}]}  # fmt: skip
    medium = gl_backend.quality
    shots = {}
    for floor in (0.0, medium.min_specular):
        gl_backend.quality = replace(medium, min_specular=floor)
        e = engine_for(tmp_path, data, gl_backend, size=(160, 120))
        e.set_view((0, 1.6, 2.5), (0, 0.3, -1.0))
        shots[floor] = frame(e, steps=2)[..., :3].astype(int)
        e.close()
    gl_backend.quality = medium
    sheen = shots[0.0] - shots[medium.min_specular]
    assert sheen.min() >= -1  # nothing darker
    assert sheen.max() >= 6  # the floor's highlight, drawn only without the floor
    ball = sheen[:, 100:, :]  # the right side of the view: the ball and the wall behind
    ball_px = shots[0.0][:, 100:, 2] > shots[0.0][:, 100:, 0] + 40  # blue: the ball
    assert ball_px.sum() > 50 and np.abs(ball[ball_px]).max() <= 1


def test_a_light_that_changes_every_frame_is_drawn_as_it_is_without_a_program_a_frame(
    tmp_path, gl_backend
):
    # A game animating its light: every frame must show the light's colour of
    # that frame, and after the first change the lights come from uniforms (no
    # program compiled per frame); once they hold still they are baked again.
    data = {"ambient": 0.0, "lights": [{"kind": "directional", "direction": [0, 0, 1], "intensity": 1.0}],
            "player": {"model": None},
            "entities": [{"mesh": "builtin:box", "position": [0, 1.7, 0], "color": [1, 1, 1],
                          "specular": 0}]}  # fmt: skip
    e = engine_for(tmp_path, data, gl_backend, size=(64, 36))
    e.set_view((0, 1.7, 3), (0, 1.7, 0))
    frame(e, steps=SETTLE_FRAMES)  # the level's lights, held still: baked
    assert gl_backend.scene_programs.light_baker.baked
    e.world.activate()
    light = next(c for _, c in esper.get_component(Light))
    programs = set()
    for k, level in enumerate((0.2, 0.5, 0.8, 0.3)):
        light.intensity = level
        img = frame(e)
        np.testing.assert_allclose(pixel(img, 0.5, 0.5), [level] * 3, atol=2 / 255)
        programs.add(id(gl_backend.scene_programs.program))
        assert gl_backend.scene_programs.light_baker.baked is (k == 0)  # the first change is baked at once
    assert len(programs) == 2  # one baked program, then the uniforms' one
    for _ in range(SETTLE_FRAMES):
        img = frame(e)
    assert gl_backend.scene_programs.light_baker.baked
    np.testing.assert_allclose(pixel(img, 0.5, 0.5), [0.3] * 3, atol=2 / 255)
    e.close()


def test_a_scene_without_lights_or_textures_gets_a_program_without_them(tmp_path, gl_backend):
    e = engine_for(tmp_path, {**UNLIT, "entities": [{"mesh": "builtin:box", "position": [0, 1.7, -3],
                                            "color": [0.2, 0.6, 0.4]}]}, gl_backend)  # fmt: skip
    img = frame(e)
    prog = gl_backend.scene_programs.program
    assert prog is not gl_backend.programs["scene"]
    assert "u_light_vec" not in prog and "u_textures" not in prog  # compiled away
    assert np.allclose(pixel(img, 0.5, 0.5), [0.2, 0.6, 0.4], atol=0.01)
    e.close()


# One golden image per mirror kind: a lit, textured room, its mirror facing the
# camera (a recursive one faces a second across the room; 12 frames let it settle).
KIND_ROOM = {
    "room": {"min": [-4, 0, -4], "max": [4, 3, 4], "texture": "builtin:grid"},
    "sky": {"cubemap": "builtin:default"},
    "ambient": 0.35,
    "lights": [{"kind": "directional", "direction": [0.3, 1, 0.5], "intensity": 0.6},
               {"kind": "point", "position": [1, 2.6, 1], "intensity": 0.8, "range": 10}],
    "player": {"position": [0, 0, 3], "model": None},
    "entities": [
        {"mesh": "builtin:sphere", "position": [-1.5, 0.6, 2.2], "color": [0.9, 0.2, 0.2]},
        {"mesh": "builtin:box", "position": [1.5, 0.5, 2.4], "rotation": [30, 0, 0],
         "color": [0.9, 0.9, 0.9], "texture": "builtin:checker"},
        {"mesh": "builtin:cylinder", "position": [2.8, 0.8, -1.5], "scale": [0.5, 1.6, 0.5],
         "color": [0.2, 0.4, 0.9]},
    ],
}  # fmt: skip


def kind_level(kind: str) -> dict:
    mirror = {"name": kind, "position": [0, 1.5, -3.9], "size": [4.4, 2.4], "reflection": kind,
              "resolution": 128}  # fmt: skip
    if kind in ("dynamic", "recursive"):
        mirror["parallax"] = "room"
    mirrors = [mirror]
    if kind == "recursive":
        mirrors.append(
            {**mirror, "name": "back", "position": [0, 1.5, 3.9], "rotation": [180, 0, 0]}
        )
    return {**KIND_ROOM, "mirrors": mirrors}


@pytest.mark.parametrize("kind", ["static", "dynamic", "recursive", "planar"])
def test_each_mirror_kind_matches_its_golden_image(tmp_path, gl_backend, kind):
    e = engine_for(tmp_path, kind_level(kind), gl_backend, size=(240, 135))
    e.set_view((0.5, 1.6, 1.0), (0, 1.4, -3.9), 60)
    img = frame(e, steps=12)[..., :3]
    e.close()
    assert_matches_golden(f"mirror_{kind}", img)
