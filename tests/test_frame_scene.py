"""What the render system hands a backend each frame, on the null backend: the
lights, sky, clear colour, clock and pools of ``FrameScene`` (a GL backend
draws exactly these), and which mirrors it captures frame after frame."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from engine.components import Environment, Transform
from engine.render.frame import KIND_CODES, FrameScene
from engine.render.null_backend import NullBackend
from tests.helpers import engine_for

ROOM = {"min": [-6, 0, -4], "max": [6, 4, 8], "texture": "builtin:checker"}


class SceneBackend(NullBackend):
    """The null backend, keeping the scene of each frame it was handed."""

    def __init__(self) -> None:
        super().__init__()
        self.scenes: list[FrameScene] = []

    def begin_frame(self, scene, resources) -> None:
        assert resources is not None
        self.scenes.append(scene)
        super().begin_frame(scene, resources)


def mirror(name, position, yaw, reflection, **kw):
    return {"name": name, "position": position, "rotation": [yaw, 0, 0], "size": [2, 2],
            "reflection": reflection, **kw}  # fmt: skip


@pytest.fixture
def make(tmp_path):
    engines = []

    def build(data):
        backend = SceneBackend()
        e = engine_for(tmp_path, {"room": ROOM, "player": {"position": [0, 0, 3]}, **data}, backend)
        engines.append(e)
        return e, backend

    yield build
    for e in engines:
        e.close()


LIGHTS = [
    {"kind": "directional", "direction": [0, 3, 4], "color": [1, 0.5, 0.25], "intensity": 2},
    {"kind": "point", "position": [1, 2, -3], "color": [0.2, 0.4, 1], "intensity": 0.5,
     "range": 7},
]  # fmt: skip


def test_the_levels_lights_ambient_and_sky_reach_the_backend(make, tmp_path):
    e, backend = make({"lights": LIGHTS, "ambient": 0.45, "sky": {"cubemap": "builtin:default"}})
    e.step()
    scene = backend.scenes[-1]
    assert scene.lights.ambient == pytest.approx(0.45)
    # a directional light: the unit direction toward it, w 0; a point light: where it is, w 1
    np.testing.assert_allclose(scene.lights.vectors, [[0, 0.6, 0.8, 0], [1, 2, -3, 1]], atol=1e-6)
    # colour times intensity, then the range over which a point light fades (20 by default)
    np.testing.assert_allclose(
        scene.lights.colors, [[2, 1, 0.5, 20], [0.1, 0.2, 0.5, 7]], atol=1e-6
    )
    assert scene.sky == "builtin:default"
    assert scene.base_dir == str(tmp_path)  # where the level's relative files are
    assert scene.size == (160, 90)
    assert "builtin:checker" in scene.textures  # the room's texture


def test_a_level_without_lights_hands_an_empty_light_table(make):
    e, backend = make({})
    e.step()
    lights = backend.scenes[-1].lights
    assert lights.vectors.shape == (0, 4) and lights.colors.shape == (0, 4)
    assert lights.ambient == pytest.approx(0.3)  # the documented default
    assert backend.scenes[-1].sky is None


def test_the_clear_colour_and_the_clock_are_the_environments(make):
    e, backend = make({})
    e.world.activate()
    env = next(x for _, x in esper.get_component(Environment))
    env.clear_color = np.float32([0.2, 0.3, 0.4])
    for _ in range(3):
        e.step()
    scene = backend.scenes[-1]
    np.testing.assert_allclose(scene.clear_color, [0.2, 0.3, 0.4])
    assert scene.time == pytest.approx(3 / 60)  # three fixed steps: the bumps' phase


def test_a_world_without_an_environment_renders_with_the_defaults(make):
    budget = mirror("a", [0, 1.6, -3.9], 0, "dynamic", update="budget", resolution=64)
    e, backend = make({"ambient": 0.9, "mirrors": [budget], "capture_budget_ms": 50})
    e.world.activate()
    for ent, _ in list(esper.get_component(Environment)):
        esper.delete_entity(ent, immediate=True)
    e.render.render_frame()
    scene = backend.scenes[-1]
    assert scene.lights.ambient == pytest.approx(0.3) and scene.sky is None
    np.testing.assert_allclose(scene.clear_color, [0.05, 0.05, 0.08])
    assert e.render.budget_report.faces == 5  # the default budget: its five faces (not the wall)


def test_a_room_parallax_mirror_is_handed_the_rooms_box(make):
    e, backend = make({"mirrors": [mirror("west", [-5.9, 1.6, 0], 90, "dynamic", parallax="room")]})
    e.step()
    m = backend.scenes[-1].mirrors
    np.testing.assert_allclose(m.box_center[0], [0, 2, 2])  # the room's centre
    np.testing.assert_allclose(m.box_half[0], [6, 2, 6])  # and half its size


def test_each_cube_pool_is_sized_by_its_largest_mirror_and_counts_its_mirrors(make):
    e, backend = make({"mirrors": [
        mirror("d1", [-5.9, 1.6, 0], 90, "dynamic", resolution=64),
        mirror("d2", [5.9, 1.6, 0], -90, "dynamic", resolution=128),
        mirror("r1", [0, 1.6, -3.9], 0, "recursive", resolution=32),
        mirror("r2", [0, 1.6, 7.9], 180, "recursive", resolution=32),
        mirror("r3", [-3, 1.6, -3.9], 0, "recursive", resolution=32),
        mirror("glass", [3, 1.6, -3.9], 0, "planar"),
        mirror("window", [-5.9, 1.6, 4], 90, "static"),
    ]})  # fmt: skip
    e.step()
    scene = backend.scenes[-1]
    res, cap = scene.pool_resolution, scene.pool_capacity
    assert res == {"dynamic": 128, "rec0": 32, "rec1": 32, "planar": 0}
    assert cap["dynamic"] == 2 and cap["rec0"] == cap["rec1"] == 3 and cap["planar"] >= 1
    m = scene.mirrors
    slot = dict(zip(m.names, m.slot.tolist()))
    assert sorted(slot[n] for n in ("d1", "d2")) == [0, 1]  # one layer each in its pool
    assert sorted(slot[n] for n in ("r1", "r2", "r3")) == [0, 1, 2]
    assert slot["window"] == -1  # no cube of its own
    assert m.kind[m.names.index("window")] == KIND_CODES["static"]


def test_each_mesh_is_handed_its_clusters_also_after_the_tables_change(make):
    e, backend = make({"entities": [{"mesh": "builtin:sphere", "position": [0, 1, 0]}]})
    e.step()
    scene = backend.scenes[-1]
    assert len(scene.clusters) == len(scene.meshes) >= 2  # the room and the sphere
    sphere = scene.meshes.index("builtin:sphere")
    assert len(scene.clusters[sphere]) > 1  # a sphere is cut into clusters to cull
    e.world.activate()
    from engine.components import Material, Mesh

    esper.create_entity(Transform(np.float32([1, 1, 0])), Mesh("builtin:box"),
                        Material(np.float32([1, 0, 0])))  # fmt: skip
    e.step()
    scene = backend.scenes[-1]
    assert "builtin:box" in scene.meshes
    assert len(scene.clusters) == len(scene.meshes)
    for ref, clusters in zip(scene.meshes, scene.clusters):  # each its own mesh's
        assert len(clusters) == len(e.resources.mesh(ref).clusters()), ref


# -- which mirrors are captured, frame after frame -------------------------------

STILL_BALL = {
    "mesh": "builtin:sphere",
    "position": [-3, 1.6, 3],
    "spin": {"axis": [0, 1, 0], "speed": 0},
}  # fmt: skip  (re-read every frame)


def captures(e, frames: int) -> list[list[str]]:
    out = []
    for _ in range(frames):
        e.step()
        out.append(sorted(e.render.report.captured))
    return out


def move(e, entity: int, position) -> None:
    e.world.activate()
    esper.component_for_entity(entity, Transform).position[:] = np.float32(position)


@pytest.mark.parametrize("settle", [12, 5])
def test_auto_captures_on_the_change_and_settle_frames_after_it_then_stops(make, settle):
    """docs/testing.md: ``auto`` keeps capturing ``settle_frames`` frames after any change."""
    e, _ = make({"mirrors": [mirror("a", [0, 1.6, -3.9], 0, "dynamic", update="auto")],
                 "entities": [STILL_BALL]})  # fmt: skip
    e.render.settle_frames = settle
    seen = captures(e, settle + 5)
    assert [bool(c) for c in seen] == [True] * (settle + 1) + [False] * 4  # frame 0 is a change
    move(e, e.spawned.entities[0], [-2, 1.6, 0])  # in front of it
    seen = captures(e, settle + 5)
    assert [bool(c) for c in seen] == [True] * (settle + 1) + [False] * 4


def _spread_level():
    # "a" in the middle of the room, facing +X: the room's -X half is behind it.
    # "b" on the +X wall faces it: each sees the other.
    return {
        "mirrors": [mirror("a", [0, 1.6, 0], 90, "dynamic", update="auto"),
                    mirror("b", [5.9, 1.6, 0], -90, "dynamic", update="auto")],
        "entities": [STILL_BALL],
        "player": {"position": [3, 0, 4], "yaw": 30},
    }  # fmt: skip


def test_a_change_seen_only_by_another_mirror_spreads_to_the_mirror_showing_it(make):
    e, _ = make(_spread_level())
    assert captures(e, 14)[-1] == []  # all settled
    # behind "a" (it cannot show it), in front of "b": "b" changes, and "a" shows "b"
    move(e, e.spawned.entities[0], [-3, 1.6, 2])
    after = captures(e, 14)
    assert after[:13] == [["a", "b"]] * 13 and after[13] == []


def test_a_change_behind_a_mirror_leaves_it_settled_one_poking_through_does_not(make):
    data = _spread_level()
    data["mirrors"] = data["mirrors"][:1]  # "a" alone
    e, _ = make(data)
    assert captures(e, 14)[-1] == []
    ball = e.spawned.entities[0]
    move(e, ball, [-1.5, 1.6, 1])  # the whole ball (radius 0.5) behind its plane
    assert captures(e, 2) == [[], []]
    move(e, ball, [-0.3, 1.6, 1])  # its centre behind, its front through the plane
    assert captures(e, 1) == [["a"]]
    assert captures(e, 13)[-1] == []
    # the mirror moved in place while the ball moves behind it, in the same frame
    move(e, ball, [-1.5, 1.6, 1])
    move(e, next(ent for ent, _ in _mirrors(e) if _name(ent) == "a"), [0, 1.7, 0])
    assert captures(e, 1) == [["a"]]


def test_a_mirror_moved_in_place_is_captured_again_with_the_mirrors_that_show_it(make):
    e, _ = make(_spread_level())
    assert captures(e, 14)[-1] == []
    b = next(ent for ent, _ in _mirrors(e) if _name(ent) == "b")
    move(e, b, [5.9, 1.8, 0.5])  # in place: no structure change, no object change
    after = captures(e, 14)
    assert after[:13] == [["a", "b"]] * 13 and after[13] == []
    # the same mirror moved while an object also changes elsewhere (behind both)
    a = next(ent for ent, _ in _mirrors(e) if _name(ent) == "a")
    move(e, a, [0, 1.6, 0.3])
    move(e, e.spawned.entities[0], [-3, 1.6, -3])  # behind "a"; "b" shows "a" anyway
    assert captures(e, 1) == [["a", "b"]]


def _mirrors(e):
    from engine.components import Mirror

    e.world.activate()
    return list(esper.get_component(Mirror))


def _name(ent: int) -> str:
    from engine.components import Name

    return esper.component_for_entity(ent, Name).value


def test_a_once_mirror_is_captured_again_when_its_pool_is_reallocated(make):
    """A pool that changes size loses its images: its ``once`` mirrors must be
    captured again, and only the mirrors of that pool."""
    e, _ = make({"mirrors": [
        mirror("once", [0, 1.6, -3.9], 0, "dynamic", update="once", resolution=64),
        mirror("rec", [-5.9, 1.6, 0], 90, "recursive", update="once", resolution=64),
    ]})  # fmt: skip
    assert captures(e, 3) == [["once", "rec"], [], []]
    # a bigger dynamic mirror joins: the dynamic pool grows to 128 px faces
    from engine.components import Mirror, Name

    e.world.activate()
    spec = esper.component_for_entity(
        next(ent for ent, _ in _mirrors(e) if _name(ent) == "once"), Mirror
    )
    from dataclasses import replace

    esper.create_entity(Name("big"), Transform(np.float32([5.9, 1.6, 0]), rotation=np.float32(
        [[0, 0, -1], [0, 1, 0], [1, 0, 0]])), replace(spec, resolution=128))  # fmt: skip
    assert captures(e, 3) == [["big", "once"], [], []]  # "rec" keeps its cube


# -- the capture budget's choice and its report -----------------------------------


def _budget_run(make, mirrors: list[dict], frames: int):
    """Renders per (pass, layer) over ``frames`` still frames, checking each
    frame's report: the faces chosen, their estimated cost, their ages."""
    e, backend = make({"mirrors": mirrors, "capture_budget_ms": 1000.0,
                       "player": {"position": [0, 0, 6], "yaw": 0}})  # fmt: skip
    e.render.budget.ms_per_mpixel = 20.0
    per_face = 20.0 * 64**2 / 1e6  # ms: the llvmpipe-rated cost of a 64 px face
    renders: dict[tuple[str, int], int] = {}
    report = None
    for k in range(frames):
        e.step()
        report = e.render.budget_report
        layers = [(p.name, layer) for p in backend.last if p.name.startswith("capture")
                  for layer in p.layers]  # fmt: skip
        if report is not None:
            assert report.faces == len(layers)
            assert report.spent_ms == pytest.approx(report.faces * per_face)
            if k <= 12:  # unsettled: every seen face rendered this very frame
                assert report.staleness == (0.0, 0)
        for key in layers:
            renders[key] = renders.get(key, 0) + 1
    return renders, report


def test_each_budget_face_is_rendered_through_the_settling_then_for_its_bounces(make):
    """After a change a budget mirror is unsettled for ``settle_frames`` (12):
    each of its faces is rendered every frame; then each face of a mirror that
    shows a live cube gets ``bounces_to_settle(reflectance)`` more renders (one
    light bounce a render); a face of a mirror showing no cube, one."""
    from engine.render.budget import bounces_to_settle

    def m(name, position, yaw, kind):
        return mirror(name, position, yaw, kind, update="budget", reflectance=0.5, resolution=64)

    need = int(bounces_to_settle(np.array([0.5]))[0])
    assert need > 1
    alone, report = _budget_run(make, [m("north", [0, 1.6, -3.9], 0, "dynamic")], 40)
    # a mirror showing only a dynamic cube shows a live cube; one showing a static, not
    facing, _ = _budget_run(make, [m("n", [0, 1.6, -3.9], 0, "dynamic"),
                                   m("s", [0, 1.6, 7.9], 180, "dynamic")], 40)  # fmt: skip
    assert len(facing) == 10 and set(facing.values()) == {12 + need}, facing
    window, _ = _budget_run(make, [m("n", [0, 1.6, -3.9], 0, "dynamic"),
                                   mirror("s", [0, 1.6, 7.9], 180, "static")], 40)  # fmt: skip
    assert len(window) == 5 and set(window.values()) == {12 + 1}, window
    assert len(alone) == 5 and set(alone.values()) == {12 + 1}  # 5 faces (not the wall's)
    assert report.faces == 0 and report.staleness == (27.0, 27)  # last rendered at frame 12
    pair, _ = _budget_run(make, [m("west", [-5.9, 1.6, 0], 90, "recursive"),
                              m("east", [5.9, 1.6, 0], -90, "recursive"),
                              m("north", [0, 1.6, -3.9], 0, "dynamic")], 40)  # fmt: skip
    assert len(pair) == 15 and set(pair.values()) == {12 + need}, pair


def test_a_pool_resized_in_place_recaptures_its_settled_auto_mirrors(make):
    """A cube pool that changes size (a mirror's resolution, or the quality's cube
    sizes, changed at run time) loses its images: every ``auto`` mirror in it
    must be captured again, though none moved."""
    from engine.components import Mirror

    e, _ = make({"mirrors": [
        mirror("a", [0, 1.6, -3.9], 0, "dynamic", update="auto", resolution=64),
        mirror("b", [-5.9, 1.6, 0], 90, "dynamic", update="auto", resolution=64),
    ]})  # fmt: skip
    assert captures(e, 14)[-1] == []
    b = next(ent for ent, _ in _mirrors(e) if _name(ent) == "b")
    esper.component_for_entity(b, Mirror).resolution = 128
    assert captures(e, 1) == [["a", "b"]]


def test_an_auto_mirrors_animated_bump_is_not_a_change(make):
    """The bump's phase moves every frame, but the cube is captured flat: an
    ``auto`` bumped mirror settles like a flat one."""
    bumped = mirror("a", [0, 1.6, -3.9], 0, "dynamic", update="auto",
                    bump={"amplitude": 0.05, "frequency": [4, 4], "speed": 2.0})  # fmt: skip
    e, backend = make({"mirrors": [bumped]})
    seen = captures(e, 16)
    assert backend.scenes[-1].mirrors.bump[0, 3] != backend.scenes[-2].mirrors.bump[0, 3]
    assert [bool(c) for c in seen] == [True] * 13 + [False] * 3


@pytest.mark.parametrize("speed", [2.0, 0.0])
def test_a_mirror_showing_a_rippling_one_keeps_capturing_a_still_bump_settles(make, speed):
    """What a mirror shows of another depends on that one's ripples: "a" sees
    "b", whose bump moves every frame, so "a" (and "b", which shows "a") never
    settle; with the bump still both do, as flat mirrors would."""
    level = _spread_level()
    level["mirrors"][1]["bump"] = {"amplitude": 0.05, "frequency": [4, 4], "speed": speed}
    e, _ = make(level)
    seen = captures(e, 30)
    assert seen[20:] == ([["a", "b"]] * 10 if speed else [[]] * 10)


def test_the_budget_report_is_none_without_budget_mirrors_and_empty_before_a_frame(make):
    e, _ = make({"mirrors": [mirror("a", [0, 1.6, -3.9], 0, "dynamic")]})
    assert e.render.budget_report is None and e.render.report.pass_names == []
    e.step()
    assert e.render.budget_report is None and e.render.report.captured == ["a"]


def test_a_face_never_rendered_counts_as_old_as_the_run(make):
    """With a budget too small for every face, the report's worst staleness of
    a face not rendered yet is the frames run so far (not a sentinel)."""
    e, _ = make({"mirrors": [mirror("a", [0, 1.6, -3.9], 0, "dynamic", update="budget",
                                    resolution=64)],
                 "capture_budget_ms": 0.1})  # fmt: skip
    e.render.budget.ms_per_mpixel = 20.0 * 64  # one 64 px face costs 5 ms: one a frame
    for k in range(3):
        e.step()
        assert e.render.budget_report.faces == 1
        assert e.render.budget_report.staleness[1] == k + 1


@pytest.mark.parametrize("renderer, kind", [("llvmpipe (LLVM 17.0.6, 256 bits)", "software"),
                                            ("NVIDIA H100/PCIe/SSE2", "gpu")])  # fmt: skip
def test_the_budget_rates_faces_at_the_renderers_speed(tmp_path, renderer, kind):
    from engine.render.budget import MS_PER_MPIXEL
    from engine.render.quality import choose
    from engine.resources import Resources
    from engine.systems.render import RenderSystem

    backend = NullBackend()
    backend.quality = choose("auto", renderer)
    system = RenderSystem(backend, Resources(tmp_path))
    assert system.budget.ms_per_mpixel == MS_PER_MPIXEL[kind]
    assert MS_PER_MPIXEL["software"] > 10 * MS_PER_MPIXEL["gpu"]  # llvmpipe: far slower


def test_a_ball_mirror_is_touched_by_a_change_behind_its_centre(make):
    """A ball reflects all around: an object moving 2 m behind its centre's
    plane still shows in it (a flat mirror there is left settled, above)."""
    ball = mirror("ball", [0, 1.6, 0], 0, "dynamic", update="auto", shape="ball",
                  size=[1, 1])  # fmt: skip
    e, _ = make({"mirrors": [ball], "entities": [STILL_BALL]})
    assert captures(e, 14)[-1] == []
    move(e, e.spawned.entities[0], [0, 1.6, -2.0])
    assert captures(e, 1) == [["ball"]]


def test_the_report_lists_the_mirrors_seen_directly_or_through_another(make):
    """``report.visible`` (what the editor and the shipped-level check read): a
    mirror in view, one seen only in it, and not one nobody can see."""
    e, _ = make({"mirrors": [
        mirror("ahead", [0, 1.6, -3.9], 0, "recursive"),
        mirror("behind", [0, 1.6, 7.9], 180, "recursive"),  # behind the camera, in "ahead"
        mirror("away", [-5.9, 1.6, 6], -90, "dynamic"),  # faces the wall: nobody sees it
    ]})  # fmt: skip
    e.step()
    assert sorted(e.render.report.visible) == ["ahead", "behind"]


def test_a_change_marks_only_the_mirrors_that_can_show_it(make):
    """Three ``auto`` mirrors: ``c`` on the far wall sees ``r`` (recursive);
    ``r`` and ``a`` stand back to back, so ``a`` sees neither and neither sees
    it. A change that ``a`` cannot show leaves ``a`` settled."""
    from engine.render.visibility import MirrorFacts

    e, _ = make({
        "mirrors": [mirror("a", [0, 1.6, 6], 0, "dynamic", update="auto", resolution=64),
                    mirror("r", [0, 1.6, 3.5], 180, "recursive", update="auto", resolution=64),
                    mirror("c", [0, 1.6, -3.9], 0, "dynamic", update="auto", resolution=64)],
        "entities": [STILL_BALL],
    })  # fmt: skip
    e.set_view((3, 1.6, 7.8), (0, 1.6, 2))
    assert captures(e, 14)[-1] == []
    scene = e.render.build_scene()
    camera = e.render.main_camera()
    facts = MirrorFacts.of(scene.mirrors, camera.proj @ camera.view, camera.eye)
    names = scene.mirrors.names
    sees = {(names[i], names[j]) for i, j in zip(*np.nonzero(facts.sees))}
    assert sees == {("c", "r"), ("r", "c")} and facts.needed.all()  # the set-up
    ball = e.spawned.entities[0]
    move(e, ball, [1, 1.6, 2])  # in front of r and c, behind a
    assert captures(e, 1) == [["c", "r"]]
    assert captures(e, 13)[-1] == []
    r = next(ent for ent, _ in _mirrors(e) if _name(ent) == "r")
    move(e, r, [0, 1.7, 3.5])  # r moves in place: c shows it, a does not
    assert captures(e, 1) == [["c", "r"]]
    assert captures(e, 13)[-1] == []
    # both cube pools resized in the same frame (a dynamic mirror's and a recursive
    # one's resolution): every mirror in either pool lost its image
    for ent, mir in _mirrors(e):
        if _name(ent) in ("a", "r"):
            mir.resolution = 128
    assert captures(e, 1) == [["a", "c", "r"]]


def test_under_a_tight_budget_the_mirror_in_view_is_served_before_one_seen_only_in_it(make):
    """A mirror seen only inside another is worth a share (``INDIRECT``) of what
    its viewer covers, however large it would be on screen: the small mirror
    ahead gets its face first, not the big one just behind the camera."""
    e, backend = make({
        "mirrors": [mirror("behind", [0, 1.6, 6], 180, "dynamic", update="budget",
                           resolution=64, size=[4, 3]),
                    mirror("ahead", [0, 1.6, -3.9], 0, "dynamic", update="budget",
                           resolution=64, size=[1, 1])],
        "capture_budget_ms": 0.1,
    })  # fmt: skip
    e.render.budget.ms_per_mpixel = 20.0 * 64  # one 64 px face costs 5 ms: one a frame
    e.set_view((0, 1.6, 0), (0, 1.6, -5))
    e.step()
    assert sorted(e.render.report.visible) == ["ahead", "behind"]
    m = backend.scenes[-1].mirrors
    (layer,) = next(p for p in backend.last if p.name == "capture:dynamic").layers
    assert layer // 6 == m.slot[m.names.index("ahead")]


def test_under_a_tight_budget_the_face_the_camera_now_samples_comes_next(make):
    """The camera's share of each face is worked out for where the camera is:
    looking at the mirror head-on, its +Z face first; moved off to the +X side,
    whence the mirror reflects toward -X, the -X face next (of those not yet
    rendered), not the next in face order."""
    e, backend = make({
        "mirrors": [mirror("ahead", [0, 1.6, -3.9], 0, "dynamic", update="budget",
                           resolution=64)],
        "capture_budget_ms": 0.1,
    })  # fmt: skip
    e.render.budget.ms_per_mpixel = 20.0 * 64  # one 64 px face costs 5 ms: one a frame

    def face() -> int:
        e.step()
        (layer,) = next(p for p in backend.last if p.name == "capture:dynamic").layers
        return layer % 6

    e.set_view((0, 1.6, 0), (0, 1.6, -3.9))
    assert face() == 4  # +Z
    e.set_view((3, 1.6, -2), (0, 1.6, -3.9))
    assert face() == 1  # -X


# -- found by mutation testing (docs/testing.md, engine/systems) ---------------------


def test_a_curved_mirrors_slack_is_its_own_distance_to_each_object_not_to_all(make):
    """A vertical cylinder 2 m wide of curvature 0.5 has normals up to
    asin(0.5 x 1) = 30 degrees from its front, so it shows what lies up to
    about 30 degrees behind its plane (``facing_slack`` 0.5 times the distance
    to the object), not what lies straight behind it; a second mirror far off
    does not widen that reach (each mirror's slack is its own distance)."""
    curved = mirror("a", [0, 1.6, 0], 90, "dynamic", update="auto", shape="cylinder",
                    curvature=0.5)  # fmt: skip
    # facing the -Z wall, 0.5 m from it: whatever moves below lies behind it
    far = mirror("b", [5, 1.6, -3.5], 180, "dynamic", update="auto")
    e, _ = make({"mirrors": [curved, far], "entities": [STILL_BALL],
                 "player": {"position": [3, 0, 4], "yaw": 30}})  # fmt: skip
    scene = e.render.build_scene()
    assert scene.mirrors.facing_slack[scene.mirrors.names.index("a")] == pytest.approx(0.5)
    assert captures(e, 14)[-1] == []
    ball = e.spawned.entities[0]
    # 3 m straight behind "a" (its front 2.5 m behind the plane, slack 0.5 x 3 = 1.5 m)
    move(e, ball, [-3, 1.6, 0])
    assert captures(e, 2) == [[], []]
    # wholly behind its plane (0.6 m, radius 0.5) but 17 degrees off it, 2.1 m away:
    # within the 30 degrees (slack 1.04 m), so the cylinder can show it
    move(e, ball, [-0.6, 1.6, 2])
    assert captures(e, 1) == [["a"]]


def test_the_budget_report_counts_a_mirror_seen_only_inside_another(make):
    """A budget mirror behind the camera, shown by a mirror ahead, is on screen
    (a quarter of that one's coverage): the report's ages hold its 5 faces (not
    the one toward the wall behind it)."""
    e, _ = make({"mirrors": [
        mirror("ahead", [0, 1.6, -3.9], 0, "recursive"),
        mirror("behind", [0, 1.6, 7.9], 180, "dynamic", update="budget", resolution=64),
    ], "capture_budget_ms": 1000.0})  # fmt: skip
    e.step()
    assert sorted(e.render.report.visible) == ["ahead", "behind"]
    report = e.render.budget_report
    assert report.faces == 5 and report.ages.tolist() == [0] * 5


def _first_budget_faces(e, frames: int, name: str) -> list[int]:
    """The face each frame renders of mirror ``name``, on a budget that buys one a frame."""
    e.render.budget.ms_per_mpixel = 20.0 * 64  # a 64 px face: 5 ms, over the 0.1 ms budget
    m = e.render.build_scene().mirrors
    slot = int(m.slot[m.names.index(name)])
    out = []
    for _ in range(frames):
        e.step()
        assert e.render.budget_report.faces == 1
        (layer,) = (layer for p in e.backend.last if p.name.startswith("capture")
                    for layer in p.layers if layer // 6 == slot)  # fmt: skip
        out.append(layer % 6)
    return out


def test_the_budget_weighs_faces_by_what_the_camera_samples_on_screen(make):
    """Looking past the west mirror at a grazing angle, the camera sees its part
    whose reflections reach -Z most (its window there the larger); the whole
    mirror's reflections would reach +X most. The first face rendered is the
    one the camera samples most of what is on screen."""
    from engine.math3d import frustum_planes
    from engine.render.budget import camera_face_share

    e, _ = make({"mirrors": [mirror("w", [-5.9, 1.6, 0], 90, "dynamic", update="budget",
                                    resolution=64)],
                 "capture_budget_ms": 0.1})  # fmt: skip
    e.set_view((-4.9, 1.6, 1.5), (-5.9, 1.6, 0.2), 20)
    cam, m = e.render.main_camera(), e.render.build_scene().mirrors
    planes = frustum_planes(cam.proj @ cam.view)[0]
    on_screen = camera_face_share(m, np.array([0]), cam.eye, planes)[0]
    whole = camera_face_share(m, np.array([0]), cam.eye, None)[0]
    assert on_screen.argmax() == 5 and whole.argmax() == 0
    assert _first_budget_faces(e, 1, "w") == [5]


def test_a_budget_mirror_seen_only_inside_another_gets_no_share_of_the_camera(make):
    """Mirror "b" lies beyond the camera's far plane (3 m), inside its four sides, seen only
    in "a": the camera samples none of its faces directly, however it is turned,
    so turning the camera until "b" lies beside its sides too changes nothing of
    the order its faces are rendered in (seen directly, "b" would get the camera's
    share on -X and +Z)."""
    from engine.math3d import frustum_planes, look_at, perspective
    from engine.render.budget import camera_face_share
    from engine.render.planner import ViewCamera
    from engine.render.visibility import MirrorFacts

    orders = []
    for target, inside in (((2, 1.6, -1), True), ((2, 1.6, 0.73), False)):
        e, _ = make({"mirrors": [
            mirror("a", [2.2, 1.6, 0.3], 186, "dynamic", update="always"),
            mirror("b", [3.5, 1.6, -3.5], -45, "dynamic", update="budget", resolution=64),
        ], "capture_budget_ms": 0.1})  # fmt: skip
        eye = np.float32([0, 1.6, 0])
        cam = ViewCamera(look_at(eye, np.float32(target)), perspective(60, 16 / 9, 0.05, 3.0), eye)
        e.render.camera_override = cam
        m = e.render.build_scene().mirrors
        vp = cam.proj @ cam.view
        facts = MirrorFacts.of(m, vp, cam.eye)
        assert facts.in_view.tolist() == [True, False] and facts.needed.all()
        share = camera_face_share(m, np.array([1]), cam.eye, frustum_planes(vp)[0])[1]
        assert (share[[1, 4]] > 0.1).all() if inside else not share.any()
        orders.append(_first_budget_faces(e, 6, "b"))
    assert sorted(orders[0]) == list(range(6))
    assert orders[0] == orders[1]
