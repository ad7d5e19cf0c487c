"""The render-graph system on the null backend: which passes a frame runs, what
each reads and writes and draws, without OpenGL."""

from __future__ import annotations

import numpy as np
import pytest

from engine.render.null_backend import NullBackend
from tests.helpers import engine_for

ROOM = {"min": [-6, 0, -6], "max": [6, 4, 6]}
PLAYER = {"position": [0, 0, 3], "yaw": 0}


def mirror(name, position, yaw, reflection="recursive", **kw):
    return {"name": name, "position": position, "rotation": [yaw, 0, 0], "size": [2, 2],
            "reflection": reflection, **kw}  # fmt: skip


WEST = mirror("west", [-5.9, 1.6, -2], 90)
EAST = mirror("east", [5.9, 1.6, -2], -90)


@pytest.fixture
def make(tmp_path):
    engines = []

    def build(mirrors, entities=(), method="default", player=PLAYER):
        backend = NullBackend()
        data = {
            "room": ROOM,
            "player": player,
            "mirrors": list(mirrors),
            "entities": list(entities),
        }
        e = engine_for(tmp_path, data, backend)
        e.render.planner.method = method
        engines.append(e)
        return e, backend

    yield build
    for e in engines:
        e.close()


def by_name(backend):
    return {p.name: p for p in backend.last}


def test_static_mirror_schedules_no_capture(make):
    e, backend = make([mirror("window", [0, 1.6, -5.9], 0, "static")])
    e.step()
    assert [p.name for p in backend.last] == ["main"]
    assert by_name(backend)["main"].mirrors == [("window", 0)]


def test_recursive_pair_captures_into_back_reads_front_then_swaps(make):
    e, backend = make([WEST, EAST])
    e.step()
    names = [p.name for p in backend.last]
    assert names == ["capture:recursive", "main", "swap:recursive"]
    cap, swap = by_name(backend)["capture:recursive"], by_name(backend)["swap:recursive"]
    assert set(cap.writes) == {"cube:west:back", "cube:east:back"}
    assert {"cube:west:front", "cube:east:front"} <= set(cap.reads)
    assert set(swap.writes) == {"cube:west:front", "cube:east:front"}
    assert "cube:west:back" in by_name(backend)["main"].reads


def test_naive_recursive_pair_one_pass_per_face_and_swap_after_all(make):
    e, backend = make([WEST, EAST], method="naive")
    e.step()
    names = [p.name for p in backend.last]
    captures = [n for n in names if n.startswith("capture:")]
    assert len(captures) == 12 and len(names) == 14
    assert names.index("swap:recursive") > max(names.index(c) for c in captures)
    west_px = by_name(backend)["capture:west:+x"]
    assert west_px.writes == ("cube:west:back#+x",)
    assert "cube:east:front#-x" in west_px.reads  # it sees the other's last frame
    assert not any(r.startswith("cube:west") for r in west_px.reads)  # never itself


def test_naive_draws_each_object_separately(make):
    e, backend = make(
        [WEST], entities=[{"mesh": "builtin:box", "position": [0, 0.5, -2]}], method="naive"
    )
    e.step()
    assert backend.stats.scene_passes == 7
    assert backend.stats.draw_calls >= backend.stats.instances


def test_player_body_is_in_mirrors_but_not_in_own_view(make):
    # In front of the west mirror, looking at it: they see themselves.
    e, backend = make([WEST], player={"position": [-3, 0, -2], "yaw": 90})
    e.step()
    player = e.spawned.player
    main = by_name(backend)["main"]
    assert all(player not in d.entities for d in main.draws)
    cap = by_name(backend)["capture:recursive"]
    assert any(player in d.entities for d in cap.draws)


def test_a_mirror_captured_every_frame_draws_only_what_its_viewers_can_see(make):
    # Looking past the west mirror at a grazing angle, the player's body cannot
    # appear in it; the capture is clipped to the reflected view and leaves it out.
    e, backend = make([{**WEST, "update": "always"}])
    e.step()
    cap = by_name(backend)["capture:recursive"]
    drawn = {ent for d in cap.draws for ent in d.entities}
    assert e.spawned.player not in drawn
    # Standing in front of it, the body is in the capture again.
    e2, backend2 = make([{**WEST, "update": "always"}], player={"position": [-3, 0, -2], "yaw": 90})
    e2.step()
    cap2 = by_name(backend2)["capture:recursive"]
    assert e2.spawned.player in {ent for d in cap2.draws for ent in d.entities}


def test_mirror_nobody_can_see_is_not_captured(make):
    # Behind the player, facing away from the view, and no other mirror to show it.
    e, backend = make([mirror("behind", [0, 1.6, 5.9], 180, "dynamic")])
    e.step()
    assert [p.name for p in backend.last] == ["main"]
    assert e.render.report.captured == []


def test_mirror_seen_only_through_another_mirror_is_captured(make):
    front = mirror("front", [0, 1.6, -5.9], 0, "recursive")
    behind = mirror("behind", [0, 1.6, 5.9], 180, "recursive")
    e, backend = make([front, behind])
    e.step()
    assert set(e.render.report.captured) == {"front", "behind"}


def test_capture_skips_the_face_behind_a_flat_mirror_and_itself(make):
    # "auto": the cube is kept for later frames, so it holds every face it can sample
    e, backend = make([mirror("north", [0, 1.6, -5.9], 0, "dynamic", update="auto")])
    e.step()
    cap = by_name(backend)["capture:dynamic"]
    faces = sorted(layer % 6 for layer in cap.layers)
    assert faces == [0, 1, 2, 3, 4]  # -Z (layer 5) looks into the wall behind it
    assert all(name != "north" for name, _ in cap.mirrors)


def test_bumped_mirror_keeps_objects_behind_its_plane(make):
    box_behind = {"mesh": "builtin:box", "position": [1.5, 1, -5.95], "scale": 0.05}
    flat = mirror("north", [0, 1.6, -5.8], 0, "dynamic")
    e, backend = make([flat], entities=[box_behind])
    e.step()
    drawn = {ent for d in by_name(backend)["capture:dynamic"].draws for ent in d.entities}
    box = e.spawned.entities[0]
    assert box not in drawn
    bumped = dict(flat, bump={"amplitude": 0.1, "frequency": [6, 6]})
    e2, backend2 = make([bumped], entities=[box_behind])
    e2.step()
    drawn2 = {ent for d in by_name(backend2)["capture:dynamic"].draws for ent in d.entities}
    assert e2.spawned.entities[0] in drawn2


def test_update_once_captures_only_the_first_frame(make):
    e, backend = make([dict(WEST, reflection="dynamic", update="once")])
    captured = []
    for _ in range(4):
        e.step()
        captured.append(any(p.name.startswith("capture") for p in backend.last))
    assert captured == [True, False, False, False]


def test_update_auto_stops_when_still_and_resumes_when_something_moves(make):
    spinning = {
        "mesh": "builtin:box",
        "position": [-3, 0.5, -2],
        "spin": {"axis": [0, 1, 0], "speed": 0},
    }
    e, backend = make([dict(WEST, reflection="dynamic", update="auto")], entities=[spinning])
    history = []
    for _ in range(30):
        e.step()
        history.append(bool(e.render.report.captured))
    assert history[0] and not any(history[20:])
    import esper

    from engine.components import Spin

    e.world.activate()
    esper.component_for_entity(e.spawned.entities[0], Spin).speed = 90.0
    e.step()
    e.step()
    assert e.render.report.captured == ["west"]


def test_planar_mirror_renders_a_mirrored_pass_before_main(make):
    e, backend = make([mirror("glass", [0, 1.6, -5.9], 0, "planar")])
    e.step()
    assert [p.name for p in backend.last] == ["planar", "main"]
    assert "planar:glass" in by_name(backend)["main"].reads


def test_a_planar_mirror_seen_only_through_a_cube_mirror_renders_no_planar_pass(make):
    # Behind the player: the cube mirror in front shows it, but a capture draws
    # planar mirrors as the sky, so the full-screen mirrored pass is for nobody.
    front = mirror("front", [0, 1.6, -5.9], 0, "dynamic")
    glass = mirror("glass", [0, 1.6, 5.9], 180, "planar")
    e, backend = make([front, glass])
    e.step()
    assert [p.name for p in backend.last] == ["capture:dynamic", "main"]
    assert not any(r.startswith("planar:") for p in backend.last for r in p.reads)
    e.set_view((0, 1.7, 0), (0, 1.7, 5))  # turned round to face it: drawn again
    e.step()
    assert "planar" in by_name(backend) and "planar:glass" in by_name(backend)["main"].reads


def test_main_pass_draws_near_objects_first_and_the_enclosing_room_last(make):
    """Front to back, so the depth test rejects hidden pixels before shading."""
    far_box = {"mesh": "builtin:box", "position": [0, 0.5, -4]}
    near_box = {"mesh": "builtin:box", "position": [0, 0.5, 1]}
    mid_sphere = {"mesh": "builtin:sphere", "position": [0.5, 0.5, -1]}
    e, backend = make([], entities=[far_box, mid_sphere, near_box])
    e.step()
    main = by_name(backend)["main"]
    meshes = [d.mesh for d in main.draws]
    assert meshes.index("builtin:box") < meshes.index("builtin:sphere")  # nearest instance
    boxes = next(d for d in main.draws if d.mesh == "builtin:box").entities
    ids = e.spawned.entities
    assert boxes.tolist() == [ids[2], ids[0]]  # the near box, then the far one
    room_draws = [i for i, d in enumerate(main.draws) if d.mesh.startswith("room")]
    assert room_draws and room_draws[-1] == len(main.draws) - 1


def test_capture_plan_is_reused_only_while_nothing_it_depends_on_changes(make):
    """The planner reuses last frame's capture passes while the mirrors, their
    windows and the objects stay the same; a moved object or camera replans them."""
    import esper

    from engine.components import Transform

    # outside the reflected view; a (still) spinning entity may move (tables.py)
    box = {"mesh": "builtin:box", "position": [3, 1.6, 4], "spin": {"axis": [0, 1, 0], "speed": 0}}
    e, backend = make([{**WEST, "update": "always"}], entities=[box])
    e.set_view((-2, 1.6, -2), (-5.9, 1.6, -2), 60)
    ent = e.spawned.entities[0]

    def capture():
        e.step()
        cap = by_name(backend)["capture:recursive"]
        return cap, {int(x) for d in cap.draws for x in d.entities}

    first, drawn = capture()
    assert ent not in drawn
    again, drawn = capture()
    assert ent not in drawn and np.array_equal(again.cones, first.cones)
    e.world.activate()
    esper.component_for_entity(ent, Transform).position = np.float32([3, 1.6, -2])
    _, drawn = capture()
    assert ent in drawn  # now behind the camera, right where the mirror looks
    still = [capture()[0] for _ in range(2)]  # (both recursive buffers planned again)
    e.set_view((-2, 1.6, 0.5), (-5.9, 1.6, -2), 60)
    moved = [capture()[0] for _ in range(2)]
    assert all(not np.array_equal(a.cones, b.cones) for a, b in zip(moved, still))


def test_main_pass_follows_the_camera_and_the_objects_while_its_plan_is_reused(make):
    """Unchanged frames reuse the main pass's views and draws (planner.py); a
    moved object or camera must still show up in the very next frame."""
    import esper

    from engine.components import Transform

    box = {"mesh": "builtin:box", "position": [0, 1.6, 4], "spin": {"axis": [0, 1, 0], "speed": 0}}
    e, backend = make([{**WEST, "update": "always"}], entities=[box])
    e.set_view((0, 1.6, 2), (0, 1.6, -5), 60)
    ent = e.spawned.entities[0]

    def main():
        e.step()
        return by_name(backend)["main"]

    def drawn(p):
        return {int(x) for d in p.draws for x in d.entities}

    frames = [main() for _ in range(3)]  # behind the camera: never drawn
    assert all(ent not in drawn(p) for p in frames)
    e.world.activate()
    esper.component_for_entity(ent, Transform).position = np.float32([0, 1.6, -2])
    assert all(ent in drawn(main()) for _ in range(3))  # in front now, every frame
    before = main().view_proj
    e.set_view((1, 1.6, 2), (0, 1.6, -5), 60)
    after = [main().view_proj for _ in range(2)]
    assert all(not np.allclose(a, before) for a in after)


def test_update_modes_have_one_owner():
    """The level's and the components' ``update`` spellings are frame.Update's."""
    from typing import get_args

    from engine.components import UpdateMode
    from engine.level.schema import MirrorSpec
    from engine.render.frame import UPDATE_MODES

    assert set(get_args(UpdateMode)) == set(UPDATE_MODES)
    assert set(get_args(MirrorSpec.model_fields["update"].annotation)) == set(UPDATE_MODES)


class _Keeping(NullBackend):
    """The null backend, keeping each pass as the planner made it."""

    def __init__(self) -> None:
        super().__init__()
        self.passes: list = []

    def begin_frame(self, scene, resources) -> None:
        super().begin_frame(scene, resources)
        self.passes = []

    def execute(self, render_pass, scene) -> None:
        super().execute(render_pass, scene)
        self.passes.append(render_pass)


@pytest.mark.parametrize("method", ["default", "naive"])
def test_a_planar_mirrors_pass_is_the_camera_mirrored_in_its_plane(tmp_path, method):
    from engine.render.frame import Source
    from engine.render.planar_windows import planar_windows

    backend = _Keeping()
    glass = mirror("glass", [0, 1.6, -5.9], 0, "planar")  # facing +z, 2 x 2 m
    back = mirror("back", [0, 1.6, 5.9], 180, "dynamic")  # behind the player, facing it
    level = {"room": ROOM, "player": PLAYER, "mirrors": [glass, back], "entities": []}
    if method == "default":
        level["sky"] = {"cubemap": "builtin:default"}  # (the naive run: without one)
    e = engine_for(tmp_path, level, backend)
    e.render.planner.method = method
    try:
        e.step()
        p = next(p for p in backend.passes if p.name == "planar")
        d = p.data
        assert (p.kind, p.writes) == ("scene", ("planar:glass",))
        assert (d.target.kind, d.target.pool, d.target.size) == ("planar", "planar", (160, 90))
        assert d.mirrored and d.draw_sky == (method == "default")
        assert d.per_object_draws == (method == "naive")
        v = d.views
        # the eye (0, 1.7, 3) mirrored in the plane z = -5.9; that plane clips
        assert np.allclose(v.eye, [[0, 1.7, -14.8]], atol=1e-5)
        assert np.allclose(v.clip, [[0, 0, 1, 5.9]], atol=1e-6)
        assert v.layer.tolist() == [0] and v.exclude_mirror.tolist() == [0]  # glass: row 0
        assert v.hide_for.tolist() == [-1]
        cam = e.render.main_camera()
        refl = np.diag([1.0, 1.0, -1.0, 1.0])
        refl[2, 3] = -11.8  # z -> -11.8 - z
        assert np.allclose(v.view[0], cam.view @ refl, atol=1e-5) and np.allclose(
            v.proj[0], cam.proj
        )
        corners = np.float32([[[-1, 0.6, -5.9], [1, 0.6, -5.9], [1, 2.6, -5.9], [-1, 2.6, -5.9]]])
        cone, rect = planar_windows(corners, cam.proj @ cam.view, (cam.proj @ cam.view @ refl)[None],
                                    (160, 90), [False])  # fmt: skip
        assert np.allclose(v.rect, rect, atol=1e-5) and np.allclose(v.cone, cone, atol=1e-4)
        assert 0.3 < rect[0, 0] < rect[0, 2] < 0.7  # the mirror's middle of the screen
        # the dynamic mirror behind the player shows in it, with its cube
        assert d.draws.mirrors.tolist() == [[1, 0, int(Source.DYNAMIC)]]
    finally:
        e.close()


@pytest.mark.parametrize("method", ["default", "naive"])
def test_budget_faces_are_committed_and_the_other_mirrors_layers_carried_over_the_swap(
    tmp_path, method
):
    backend = _Keeping()
    level = {"room": ROOM, "player": PLAYER, "entities": [], "capture_budget_ms": 2.0,
             "mirrors": [WEST, {**EAST, "update": "budget"}]}  # fmt: skip
    e = engine_for(tmp_path, level, backend)
    e.render.planner.method = method
    e.render.budget.ms_per_mpixel = 20.0  # a 256 px face: 1.3 ms, so 2 ms buys one
    try:
        e.step()
        by = {p.name: p for p in backend.passes}
        m = e.render.build_scene().mirrors
        west, east = (int(m.slot[m.names.index(n)]) for n in ("west", "east"))
        captured = sorted({int(x) for p in backend.passes if p.name.startswith("capture:")
                           for x in p.data.views.layer})  # fmt: skip
        east_faces = [x for x in captured if x // 6 == east]
        assert len(east_faces) == 1 and [x for x in captured if x // 6 == west]
        commit, swap = by["commit:recursive"], by["swap:recursive"]
        # east's faces rendered into the back buffer are copied to the front one ...
        assert commit.kind == "commit" and (commit.data.src, commit.data.dst) == ("rec1", "rec0")
        assert sorted(commit.data.layers) == east_faces
        # ... and, west flipping, all six of east's layers are carried into the new front
        assert swap.kind == "swap" and swap.data.new_front == "rec1"
        assert sorted(swap.data.carry) == [6 * east + f for f in range(6)]
        back = [r for r in swap.reads if r.startswith("cube:west:back")]
        front = [r for r in swap.writes if r.startswith("cube:west:front")]
        assert len(back) == len(front) == (6 if method == "naive" else 1)
        assert "commit:east" in swap.reads and commit.writes == ("commit:east",)
    finally:
        e.close()


def test_capture_views_are_square_90_degree_cube_faces_from_the_mirror_and_main_is_the_camera(
    tmp_path,
):
    from engine.math3d import cube_face_views, perspective
    from engine.render.frame import CAPTURE_FAR, CAPTURE_NEAR, FULL_RECT, NO_PLANE
    from engine.render.planner import Planner

    backend = _Keeping()
    level = {"room": ROOM, "player": PLAYER, "entities": [], "sky": {"cubemap": "builtin:default"},
             "mirrors": [mirror("west", [-5.9, 1.6, -2], 90, "dynamic")]}  # fmt: skip
    e = engine_for(tmp_path, level, backend)
    try:
        e.step()
        by = {p.name: p for p in backend.passes}
        cap = by["capture:dynamic"].data
        v = cap.views
        faces = v.layer % 6
        assert np.allclose(v.proj, perspective(90.0, 1.0, CAPTURE_NEAR, CAPTURE_FAR), atol=1e-6)
        assert np.allclose(v.view, cube_face_views(np.float32([-5.9, 1.6, -2]))[faces], atol=1e-5)
        assert np.allclose(v.eye, [[-5.9, 1.6, -2]] * len(v), atol=1e-5)
        assert (cap.target.kind, cap.target.pool, cap.target.size) == (
            "cubes",
            "dynamic",
            (256, 256),
        )
        assert 1 not in faces  # the face behind the west wall's mirror (-X)
        assert not cap.draw_sky  # (a closed room hides it: engine/render/sky.py)
        main = by["main"]
        mv, cam = main.data.views, e.render.main_camera()
        assert np.allclose(mv.view, cam.view[None]) and np.allclose(mv.proj, cam.proj[None])
        assert mv.layer.tolist() == [0] and mv.exclude_mirror.tolist() == [-1]
        assert np.array_equal(mv.rect, FULL_RECT[None]) and np.array_equal(
            mv.cone, np.tile(NO_PLANE, (1, 4, 1))
        )
        assert np.array_equal(mv.clip, NO_PLANE[None])
        assert (main.data.target.kind, main.data.target.size) == (
            "frame",
            (160, 90),
        ) and not main.data.draw_sky
        assert main.reads[0] == "sky" and "cube:west" in main.reads and main.writes == ("frame",)
    finally:
        e.close()
    assert Planner().method == "default"
    with pytest.raises(ValueError) as err:
        Planner("fancy")
    assert str(err.value) == "unknown render method 'fancy'"


def test_a_turned_planar_mirrors_window_is_its_own_quad_and_a_bumped_one_keeps_the_screen(tmp_path):
    from engine.render.frame import FULL_RECT
    from engine.render.planar_windows import planar_windows

    backend = _Keeping()
    turned = {**mirror("turned", [-2, 1.6, -5], 25, "planar"), "size": [3, 1.2]}
    bumped = {**mirror("bumped", [2.5, 1.6, -5], -20, "planar"),
              "bump": {"amplitude": 0.05, "frequency": [6, 6], "speed": 1.0}}  # fmt: skip
    e = engine_for(tmp_path, {"room": ROOM, "player": PLAYER, "mirrors": [turned, bumped],
                              "entities": []}, backend)  # fmt: skip
    try:
        e.step()
        v = next(p for p in backend.passes if p.name == "planar").data.views
        m, cam = e.render.build_scene().mirrors, e.render.main_camera()
        c, n = m.center[0].astype(np.float64), m.normal[0].astype(np.float64)
        assert np.allclose(v.eye[0], cam.eye - 2 * np.dot(cam.eye - c, n) * n, atol=1e-5)
        assert np.allclose(v.clip[0], [*n, -np.dot(n, c)], atol=1e-5)
        r, u = m.right[0] * 1.5, m.up[0] * 0.6  # half of 3 x 1.2
        corners = np.float32([[c - r - u, c + r - u, c + r + u, c - r + u]])
        mirrored = (cam.proj @ v.view[0])[None]
        _, rect = planar_windows(corners, cam.proj @ cam.view, mirrored, (160, 90), [False])
        assert np.allclose(v.rect[0], rect[0], atol=1e-5) and not np.array_equal(
            v.rect[0], FULL_RECT
        )
        assert np.array_equal(v.rect[1], FULL_RECT)  # bumped: it samples beside its pixels
    finally:
        e.close()


def test_switching_the_method_between_frames_plans_again(make):
    # the bench interleaves methods frame by frame: a kept plan is the method's own
    e, backend = make([WEST, EAST])
    e.step()
    e.step()
    e.render.planner.method = "naive"
    e.step()
    assert "capture:west:+x" in [p.name for p in backend.last]
    e.render.planner.method = "default"
    e.step()
    assert "capture:recursive" in [p.name for p in backend.last]
