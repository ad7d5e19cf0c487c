"""Mirrors rendered for real: cube faces oriented right, reflections on the
right side, the player seen in mirrors, backs not reflective, recursion settling."""

from __future__ import annotations

import numpy as np
import pytest

from engine.gl import rawgl
from tests.conftest import save_failure
from tests.helpers import engine_for

UNLIT = {"ambient": 1.0, "lights": []}
NO_BODY = {"model": None}
C = np.array([0.0, 1.6, 0.0])
AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
MARKER_COLOURS = [[1, 0, 0], [0, 1, 1], [0, 1, 0], [1, 0, 1], [0, 0, 1], [1, 1, 0]]


def box(position, color, scale=1.0):
    return {
        "mesh": "builtin:box",
        "position": list(map(float, position)),
        "color": color,
        "scale": scale,
    }


def probe_level(method_faces_all: bool):
    entities = [box(C + 3 * a, col) for a, col in zip(AXES, MARKER_COLOURS)]
    entities.append(box(C + 3 * AXES[0] + [0, 1.0, 0], [1, 1, 1], 0.4))  # above the +X marker
    entities.append(box(C + 3 * AXES[4] + [1.0, 0, 0], [1, 1, 1], 0.4))  # toward +X beside +Z
    mirror = {
        "name": "probe",
        "position": list(C),
        "size": [0.5, 0.5],
        "reflection": "dynamic",
        "resolution": 64,
        "update": "auto",  # a kept cube: every face it can sample, whoever looks
    }
    return {
        **UNLIT,
        "player": {"position": [0, 0, 30], **NO_BODY},
        "entities": entities,
        "mirrors": [mirror],
    }


def texel_directions(size: int) -> np.ndarray:
    """(6, size, size, 3) world direction of each cube texel (GL spec, table 8.19)."""
    c = (np.arange(size) + 0.5) / size * 2 - 1
    tc, sc = np.meshgrid(c, c, indexing="ij")  # row -> t, column -> s
    one = np.ones_like(sc)
    faces = [
        (one, -tc, -sc),
        (-one, -tc, sc),
        (sc, one, tc),
        (sc, -one, -tc),
        (sc, -tc, one),
        (-sc, -tc, -one),
    ]
    d = np.stack([np.stack(f, axis=-1) for f in faces])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def captured_cube(tmp_path, backend, method):
    e = engine_for(tmp_path, probe_level(True), backend)
    e.render.planner.method = method
    e.set_view((0, 1.6, 1.0), (0, 1.6, 0))  # looking at the probe so it is captured
    e.step()
    faces = backend.read_cube("dynamic", 0).astype(float) / 255  # rows as GL samples them
    e.close()
    return faces


def test_cube_faces_show_the_marker_on_their_axis_right_way_up(tmp_path, gl_backend):
    faces = captured_cube(tmp_path, gl_backend, "naive")  # every face, nothing culled
    for f in range(6):
        centre = faces[f, 28:36, 28:36, :3].mean(axis=(0, 1))
        np.testing.assert_allclose(centre, MARKER_COLOURS[f], atol=0.02, err_msg=f"face {f}")
    # GL's cube convention: row 0 of a side face is +Y; on +Z, columns grow with +X.
    white = np.all(faces[..., :3] > 0.97, axis=-1)
    rows, _ = np.nonzero(white[0])
    assert len(rows) and rows.mean() < 24, "the marker above +X must be in the upper rows of +X"
    _, cols = np.nonzero(white[4])
    assert len(cols) and cols.mean() > 40, "the marker at +X beside +Z must be on the +X side"
    d = texel_directions(64)
    marker_dir = np.array([3.0, 1.0, 0.0]) / np.linalg.norm([3.0, 1.0, 0.0])
    assert (d[0][white[0]] @ marker_dir).mean() > 0.99  # and where its direction says


def test_default_capture_matches_the_naive_one_wherever_the_mirror_can_look(tmp_path, gl_backend):
    naive = captured_cube(tmp_path, gl_backend, "naive")
    fast = captured_cube(tmp_path, gl_backend, "default")
    front = texel_directions(64) @ np.array([0.0, 0.0, 1.0]) > 0.05  # the mirror faces +Z
    diff = np.abs(naive - fast)[..., :3].max(axis=-1)
    assert front.sum() > 5 * 64 * 64 // 2
    assert diff[front].mean() < 0.01 and np.percentile(diff[front], 99.9) < 0.2


def test_a_mirror_captured_every_frame_looks_the_same_with_a_fraction_of_the_cube(
    tmp_path, gl_backend
):
    # Captured every frame, a flat mirror renders only the window of its cube
    # that the camera samples (engine/render/cones.py); the picture is unchanged,
    # sky included.
    level = probe_level(True)
    level["mirrors"][0].update(update="always", size=[1.2, 0.9], rotation=[20, 0, 0])
    level["sky"] = {"cubemap": "builtin:default"}
    shots, cubes = {}, {}
    for method in ("naive", "default"):
        e = engine_for(tmp_path, level, gl_backend)
        e.render.planner.method = method
        e.set_view((0.8, 1.9, 2.5), (0, 1.6, 0), 50)
        e.step()
        if method == "default":  # mark the cube: what the capture leaves keeps the mark
            pool = gl_backend.pools["dynamic"]
            rawgl.bind_framebuffer(pool.fbo, *pool.size)
            rawgl.clear(0.2, 0.4, 0.6, 1.0)
            e.step()
        shots[method] = gl_backend.read_frame()[..., :3].astype(np.int16)
        cubes[method] = gl_backend.read_cube("dynamic", 0)[..., :3]
        e.close()
    diff = np.abs(shots["naive"] - shots["default"]).max(axis=-1)
    if (diff > 12).mean() > 0.001:
        save_failure("window-capture", naive=shots["naive"], default=shots["default"])
    assert (diff > 12).mean() <= 0.001 and diff.mean() < 0.3
    marked = np.all(cubes["default"] == (51, 102, 153), axis=-1)
    assert marked.mean() > 0.5, "most of the cube is left unrendered"
    assert not np.all(cubes["naive"] == (51, 102, 153), axis=-1).any()


@pytest.mark.parametrize("reflection", ["dynamic", "planar", "recursive"])
def test_reflection_of_what_is_on_the_left_is_on_the_left(tmp_path, gl_backend, reflection):
    # Behind the viewer: red on the left (-X), blue on the right (+X).
    entities = [box([-1.5, 1.6, 6], [1, 0, 0]), box([1.5, 1.6, 6], [0, 0, 1])]
    mirror = {"name": "m", "position": [0, 1.6, 0], "size": [4, 2], "reflection": reflection,
              "resolution": 128}  # fmt: skip
    data = {
        **UNLIT,
        "player": {"position": [0, 0, 3], **NO_BODY},
        "entities": entities,
        "mirrors": [mirror],
    }
    e = engine_for(tmp_path, data, gl_backend, size=(160, 90))
    img = (e.step() or gl_backend.read_frame()).astype(float) / 255
    red = (img[..., 0] > 0.8) & (img[..., 1] < 0.2) & (img[..., 2] < 0.2)
    blue = (img[..., 2] > 0.8) & (img[..., 0] < 0.2) & (img[..., 1] < 0.2)
    assert red.any() and blue.any()
    assert np.nonzero(red)[1].mean() < 80 < np.nonzero(blue)[1].mean()
    e.close()


def test_back_of_a_mirror_is_not_reflective(tmp_path, gl_backend):
    mirror = {
        "name": "m",
        "position": [0, 1.6, 0],
        "size": [4, 3],
        "reflection": "dynamic",
        "resolution": 32,
    }
    data = {**UNLIT, "sky": {"cubemap": "builtin:default"}, "player": {"position": [0, 0, -3], "yaw": 180, **NO_BODY},
            "mirrors": [mirror]}  # fmt: skip
    e = engine_for(tmp_path, data, gl_backend)
    e.step()
    img = gl_backend.read_frame().astype(float) / 255
    np.testing.assert_allclose(img[45, 80, :3], [0.25, 0.25, 0.25], atol=2 / 255)
    e.close()


@pytest.mark.parametrize("reflection", ["planar", "dynamic"])
def test_player_sees_themselves_in_a_mirror_but_not_in_their_own_view(
    tmp_path, gl_backend, reflection
):
    mirror = {"name": "m", "position": [0, 1.5, 0], "size": [2, 3], "reflection": reflection,
              "resolution": 128, "parallax": {"min": [-4, 0, 0], "max": [4, 4, 8]}}  # fmt: skip
    room = {"min": [-4, 0, -0.2], "max": [4, 4, 8]}
    images = {}
    for label, player in (
        ("body", {"position": [0, 0, 2]}),
        ("none", {"position": [0, 0, 2], **NO_BODY}),
    ):
        e = engine_for(tmp_path, {"room": room, "player": player, "mirrors": [mirror]}, gl_backend)
        e.step()
        e.step()
        images[label] = gl_backend.read_frame().astype(float) / 255
        e.close()
    diff = np.abs(images["body"] - images["none"])[..., :3].max(axis=-1)
    assert (diff > 0.1).mean() > 0.01, "the player's body must show in the mirror"
    ys, xs = np.nonzero(diff > 0.1)
    assert 50 < xs.mean() < 110  # inside the mirror, around its middle
    # Looking straight down at their own feet shows no body.
    for label, player in (("body", {"pitch": -89}), ("none", {"pitch": -89, **NO_BODY})):
        e = engine_for(
            tmp_path, {"room": room, "player": {"position": [0, 0, 2], **player}}, gl_backend
        )
        e.step()
        images[label] = gl_backend.read_frame().astype(float)
        e.close()
    assert np.abs(images["body"] - images["none"]).max() == 0


def test_two_facing_recursive_mirrors_gain_bounces_then_settle(tmp_path, gl_backend):
    room = {"min": [-3, 0, -3], "max": [3, 3, 3]}
    mirrors = [
        {"name": "a", "position": [-2.95, 1.5, 0], "rotation": [90, 0, 0], "size": [3, 2.5],
         "reflection": "recursive", "resolution": 64, "parallax": "room", "reflectance": 0.8},
        {"name": "b", "position": [2.95, 1.5, 0], "rotation": [-90, 0, 0], "size": [3, 2.5],
         "reflection": "recursive", "resolution": 64, "parallax": "room", "reflectance": 0.8},
    ]  # fmt: skip
    light = {"kind": "directional", "direction": [0.3, 1, 0.2], "intensity": 0.5}
    data = {"room": room, "mirrors": mirrors, "entities": [box([0, 1, 1], [0.9, 0.6, 0.1], 0.6)],
            "ambient": 0.5, "lights": [light], "player": {"position": [1.5, 0, 2], "yaw": 60}}  # fmt: skip
    e = engine_for(tmp_path, data, gl_backend)
    frames = []
    for _ in range(16):
        e.step()
        frames.append(gl_backend.read_frame().astype(float))
    changes = [np.abs(b - a).mean() for a, b in zip(frames, frames[1:])]
    # Each frame adds one bounce, each bounce damped by the reflectance: the
    # changes shrink frame after frame, then the image stands still.
    assert changes[0] > 0.2 and changes[1] > 0.05, changes
    assert all(b <= a + 1e-9 for a, b in zip(changes[:5], changes[1:6])), changes
    assert max(changes[-5:]) == 0.0, changes
    e.close()


def test_mirrors_of_different_kinds_in_one_pass_each_look_as_they_do_alone(tmp_path, gl_backend):
    # Each source (dynamic cube, recursive cubes, planar image, sky), bumped or
    # flat, parallax-corrected or not, has its own mirror program, drawn as its
    # own group of one indirect buffer: every group must draw its own mirrors,
    # whatever the others are.
    kinds = ["dynamic", "planar", "recursive", "static", "dynamic", "dynamic"]
    mirrors = [
        {"name": f"{k}{i}", "position": [-5 + 2 * i, 1.6, -4], "size": [1.6, 1.6],
         "reflection": k, "resolution": 64, "update": "always"}
        for i, k in enumerate(kinds)
    ]  # fmt: skip
    mirrors[4]["bump"] = {"amplitude": 0.05, "frequency": [6, 6]}
    mirrors[5]["parallax"] = {"min": [-8, 0, -8], "max": [8, 4, 8]}
    entities = [
        box([-5 + 2 * i, 1.6, 7], col) for i, col in enumerate(MARKER_COLOURS[:6])
    ]  # behind
    level = {**UNLIT, "player": {"position": [0, 0, 30], **NO_BODY}, "entities": entities,
             "sky": {"cubemap": "builtin:default"}}  # fmt: skip

    def shot(ms):
        e = engine_for(tmp_path, {**level, "mirrors": ms}, gl_backend)
        e.set_view((0, 1.6, 4), (0, 1.6, -4), 60)
        for _ in range(3):
            e.step()
        img = gl_backend.read_frame()[..., :3].astype(np.int16)
        e.close()
        return img

    together = shot(mirrors)
    for m in mirrors:
        alone = shot([m])
        empty = shot([])
        where = np.any(alone != empty, axis=-1)  # the pixels this mirror changes
        assert where.mean() > 0.01, m["name"]
        diff = np.abs(together - alone).max(axis=-1)[where]
        if np.mean(diff > 24) > 0.02:
            save_failure(f"kinds-{m['name']}", together=together, alone=alone)
        assert np.mean(diff > 24) <= 0.02, f"{m['name']}: {np.mean(diff > 24):.3f}"


# Off-centre markers, one per axis, each offset along both of its face's
# tangent axes: a face drawn upside down, mirrored or swapped with another
# puts its marker in the wrong quadrant (a centre colour cannot tell).
OFFSETS = np.array([[0, 0.45, -0.45], [0, -0.45, 0.45], [0.45, 0, 0.45], [-0.45, 0, 0.45],
                    [0.45, 0.45, 0], [0.45, -0.45, 0]])  # fmt: skip
ROOM_COLOURS = {"floor": [0.5, 0.5, 0.5], "ceiling": [0.6, 0.6, 0.6], "-x": [0.45, 0.45, 0.45],
                "+x": [0.55, 0.55, 0.55], "-z": [0.4, 0.4, 0.4], "+z": [0.65, 0.65, 0.65]}  # fmt: skip


def test_every_cube_face_puts_its_off_centre_marker_in_the_expected_quadrant(tmp_path, gl_backend):
    markers = C + 1.3 * AXES + OFFSETS
    entities = [box(p, col, 0.3) for p, col in zip(markers, MARKER_COLOURS)]
    mirror = {"name": "probe", "position": list(C), "size": [0.5, 0.5], "reflection": "dynamic",
              "resolution": 64, "update": "auto"}  # fmt: skip
    room = {"min": [-3, 0, -3], "max": [3, 3.2, 3], "colors": ROOM_COLOURS}
    data = {**UNLIT, "room": room, "player": {"position": [2.5, 0, 2.5], **NO_BODY},
            "entities": entities, "mirrors": [mirror]}  # fmt: skip
    e = engine_for(tmp_path, data, gl_backend)
    e.render.planner.method = "naive"  # every face, nothing culled
    e.set_view((0, 1.6, 1.0), (0, 1.6, 0))
    e.step()
    faces = gl_backend.read_cube("dynamic", 0)[..., :3].astype(float) / 255
    e.close()
    d = texel_directions(64)
    for f in range(6):
        to_marker = (markers[f] - C) / np.linalg.norm(markers[f] - C)
        want = np.unravel_index(np.argmax(d[f] @ to_marker), (64, 64))  # (row, column)
        hit = np.all(np.abs(faces[f] - MARKER_COLOURS[f]) < 0.05, axis=-1)
        assert hit.sum() > 20, f"face {f}: marker not seen"
        rows, cols = np.nonzero(hit)
        got = rows.mean(), cols.mean()
        assert [g < 32 for g in got] == [w < 32 for w in want], f"face {f}: {got} vs {want}"
        assert np.hypot(got[0] - want[0], got[1] - want[1]) < 4, f"face {f}: {got} vs {want}"
        for g in range(6):  # and no other face shows it
            if g != f:
                assert not np.all(np.abs(faces[g] - MARKER_COLOURS[f]) < 0.05, axis=-1).any()


def test_a_planar_mirror_does_not_reflect_what_is_behind_it(tmp_path, gl_backend):
    # The reflected view is clipped at the mirror's plane: a red box just
    # behind the mirror (hidden from the eye by the mirror itself) would
    # otherwise show in the reflection, mirrored to just in front of it.
    mirror = {"name": "m", "position": [0, 1.6, 0], "size": [4, 3], "reflection": "planar",
              "resolution": 128}  # fmt: skip
    wall = box([0, 1.6, -3], [0.2, 0.3, 0.8], [8, 6, 0.1])  # something behind, seen around it
    red = [1, 0, 0]

    def shot(*extra, mirrors=(mirror,)):
        data = {**UNLIT, "player": {"position": [0, 0, 30], **NO_BODY},
                "entities": [wall, *extra], "mirrors": list(mirrors)}  # fmt: skip
        e = engine_for(tmp_path, data, gl_backend)
        e.set_view((0.3, 1.7, 3), (0, 1.6, 0), 60)
        e.step()
        img = gl_backend.read_frame()[..., :3].astype(int)
        e.close()
        return img

    def redness(img):
        return int(((img[..., 0] > 200) & (img[..., 1] < 50)).sum())

    empty = shot()
    behind = shot(box([0.2, 1.5, -0.6], red, 0.6))
    # The control: the same box in front shows twice, itself and its reflection.
    front = box([1.2, 1.0, 1.0], red, 0.4)
    assert redness(shot(front)) > redness(shot(front, mirrors=())) + 40
    if not np.array_equal(behind, empty):
        save_failure("planar-clip", behind=behind, empty=empty)
    assert redness(behind) == 0, "the box behind the planar mirror shows in it"
    assert np.array_equal(behind, empty)


def test_a_planar_mirror_renders_its_mirrored_pass_only_inside_its_rect_on_screen(
    tmp_path, gl_backend, monkeypatch
):
    # A small planar mirror off to the side of a textured room: the mirrored
    # pass draws (and culls its objects to) the mirror's rectangle on screen,
    # padded, and the picture is the one the whole-screen pass gives.
    import engine.render.planner as planner

    data = {"room": {"min": [-6, 0, -6], "max": [6, 4, 6], "texture": "builtin:grid"},
            "player": {"position": [0, 0, 3], **NO_BODY},
            "entities": [box([-2, 0.5, 1], [0.9, 0.3, 0.2]), box([3, 0.5, 1], [0.2, 0.9, 0.3])],
            "mirrors": [{"name": "glass", "position": [-2.5, 1.6, -5.9], "size": [1.5, 1.2],
                         "reflection": "planar"}]}  # fmt: skip
    shots, passes = {}, {}
    windows, execute = planner.planar_windows, gl_backend.execute

    def recording(name):
        def run(render_pass, scene):
            if render_pass.name == "planar":
                passes[name] = render_pass.data
            execute(render_pass, scene)
        return run

    for name in ("windowed", "whole"):
        if name == "whole":  # the pass as it was: every pixel of the screen
            monkeypatch.setattr(planner, "planar_windows", lambda c, mvp, vp, size, w: windows(
                c, mvp, vp, size, np.ones(len(c), bool)))  # fmt: skip
        monkeypatch.setattr(gl_backend, "execute", recording(name))
        e = engine_for(tmp_path, data, gl_backend, size=(320, 180))
        e.step()
        shots[name] = gl_backend.read_frame()[..., :3].astype(int)
        e.close()
    x0, y0, x1, y1 = passes["windowed"].views.rect[0]
    assert 0 < x0 < x1 < 0.5 and 0.2 < y0 < y1 < 0.9  # left of centre, a fraction of it
    assert (x1 - x0) * (y1 - y0) < 0.1
    assert list(passes["whole"].views.rect[0]) == [0, 0, 1, 1]
    drawn = {k: len(p.draws.instances) for k, p in passes.items()}
    assert drawn["windowed"] < drawn["whole"]  # the green box is outside the rect
    diff = np.abs(shots["windowed"] - shots["whole"])
    if diff.max() > 1:
        save_failure("planar-window", windowed=shots["windowed"], whole=shots["whole"])
    assert shots["windowed"].std() > 10 and diff.max() <= 1
