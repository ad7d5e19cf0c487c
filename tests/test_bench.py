"""The bench room (docs/bench-room.md) and ``funhouse bench``: the scene is the
spec's, the two methods do the passes they claim, and draw the same images."""

from __future__ import annotations

import json

import esper
import numpy as np
import pytest

from engine.app import Engine
from engine.bench.room import (
    MIRRORS,
    STATIC_OBJECTS,
    STATIC_TRIANGLES,
    box_color,
    build_bench_room,
    mirror_corners,
    mirror_frame,
    room_mesh,
    scene_counts,
    sphere_center,
)
from engine.components import Camera, Environment, Light, Material, Mesh, Mirror, Transform
from engine.math3d import look_at, perspective
from engine.render.face_windows import WINDOW_COST
from engine.render.null_backend import NullBackend
from engine.render.planner import FACE_NAMES, ViewCamera
from tests.conftest import save_failure

SMALL = (320, 180)


def null_engine(method: str, mirrors: int, **kw) -> tuple[Engine, NullBackend]:
    backend = NullBackend(SMALL)
    engine = Engine(backend, size=SMALL, method=method)
    build_bench_room(mirrors, resources=engine.resources, cube=64, **kw)
    return engine, backend


def scene_passes(backend: NullBackend):
    return [p for p in backend.last if p.kind == "scene"]


def triangles(engine: Engine, passes) -> int:
    """Triangles the passes submit (each instance: its mesh, or its clusters' run)."""
    total = 0
    for p in passes:
        for d in p.draws:
            whole = engine.resources.mesh(d.mesh).triangle_count
            total += len(d.entities) * (d.triangles if d.triangles >= 0 else whole)
    return total


# -- (c) the scene is the spec's ------------------------------------------------------


def test_room_mesh_is_298_triangles_facing_inward():
    m = room_mesh()
    assert m.triangle_count == 298 and len(m.positions) == 4 * 149
    tri = m.positions[m.indices]  # (T,3,3)
    n = m.normals[m.indices[:, 0]]
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", face_n, n) > 0), "front faces wind CCW about the normal"
    centre = tri.mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", np.float32([0, 2, 0]) - centre, n) > 0), "normals inward"
    assert m.positions.min(axis=0).tolist() == [-6, 0, -6]
    assert m.positions.max(axis=0).tolist() == [6, 4, 6]
    floor = m.normals[:, 1] > 0.5
    assert floor.sum() == 144 * 4
    # tile (i, j) = (0, 0) is light, (1, 0) dark
    light = np.all(m.colors[:4] == np.float32([0.75] * 3))
    dark = np.all(m.colors[4:8] == np.float32([0.35] * 3))
    assert light and dark
    walls = {tuple(np.round(n, 3)): tuple(np.round(c, 3)) for n, c in
             zip(m.normals[~floor], m.colors[~floor])}  # fmt: skip
    assert walls == {
        (0, -1, 0): (0.9, 0.9, 0.9),
        (0, 0, 1): (0.8, 0.3, 0.3),
        (0, 0, -1): (0.3, 0.8, 0.3),
        (1, 0, 0): (0.3, 0.3, 0.8),
        (-1, 0, 0): (0.8, 0.8, 0.3),
    }


def test_bench_room_counts_and_placement(world):
    from engine.resources import Resources

    res = Resources()
    room = build_bench_room(8, resources=res)
    assert scene_counts(res) == (STATIC_TRIANGLES, STATIC_OBJECTS) == (8746, 73)
    assert len(room.boxes) == 64 and len(room.spheres) == 8 and len(room.mirrors) == 8
    t = esper.component_for_entity(room.boxes[8 * 7 + 2], Transform)  # box (i=7, j=2)
    assert t.position.tolist() == [3.5, 0.5, -1.5] and t.scale.tolist() == [0.5] * 3
    mat = esper.component_for_entity(room.boxes[8 * 7 + 2], Material)
    np.testing.assert_allclose(mat.color, [0.8, 0.3, 0.2 + 0.6 * 2 / 7], atol=1e-6)
    np.testing.assert_allclose(box_color(0, 7), [0.2, 0.3, 0.8], atol=1e-6)
    np.testing.assert_allclose(sphere_center(0), [4.6194, 1.0, 1.9134], atol=1e-4)
    np.testing.assert_allclose(sphere_center(6), [1.9134, 1.0, -4.6194], atol=1e-4)
    for e in room.spheres:
        assert esper.component_for_entity(e, Mesh).ref == "builtin:sphere"
        assert esper.component_for_entity(e, Transform).scale.tolist() == [1, 1, 1]
    assert all(mat.specular == 0 for _, mat in esper.get_component(Material))
    env = next(e for _, e in esper.get_component(Environment))
    assert env.ambient == 0.4 and env.sky is None and env.clear_color.tolist() == [0, 0, 0]
    (light,) = [li for _, li in esper.get_component(Light)]
    np.testing.assert_allclose(light.vector, np.float32([0.4, 1, 0.3]) / np.sqrt(1.25), atol=1e-6)
    assert light.kind == "directional" and light.intensity == 0.6
    (cam,) = [c for _, c in esper.get_component(Camera)]
    assert (cam.fov_y, cam.near, cam.far) == (60.0, 0.1, 100.0)
    np.testing.assert_allclose(cam.position, [0, 1.7, 5])
    np.testing.assert_allclose(cam.target, [0, 1.7, 4])


def test_mirrors_follow_the_table(world):
    room = build_bench_room(8)
    for i, e in enumerate(room.mirrors):
        t = esper.component_for_entity(e, Transform)
        mir = esper.component_for_entity(e, Mirror)
        n = np.float32(MIRRORS[i][1]) / np.linalg.norm(MIRRORS[i][1])
        np.testing.assert_allclose(t.rotation[:, 2], n, atol=1e-6)
        np.testing.assert_allclose(t.rotation[:, 1], [0, 1, 0])
        np.testing.assert_allclose(t.rotation[:, 0], [n[2], 0, -n[0]], atol=1e-6)
        np.testing.assert_allclose(t.rotation.T @ t.rotation, np.eye(3), atol=1e-6)
        assert np.linalg.det(t.rotation) == pytest.approx(1.0)
        assert (mir.size, mir.reflection, mir.update) == ((2.0, 3.0), "recursive", "always")
        assert mir.reflectance == 1.0 and mir.tint.tolist() == [1, 1, 1]
        assert mir.parallax is None and mir.bump is None
    np.testing.assert_allclose(mirror_frame(MIRRORS[0][1])[:, 2], [0.85749, 0, 0.51450], atol=1e-5)
    c = mirror_corners(2)  # facing +Z: T = (1, 0, 0)
    np.testing.assert_allclose(c.min(axis=0), [-1, 0.1, -5.2], atol=1e-6)
    np.testing.assert_allclose(c.max(axis=0), [1, 3.1, -5.2], atol=1e-6)


def test_gl_render_draws_8746_triangles_in_73_objects(gl_backend, gl_context):
    """A top-down camera sees every object: the main pass emits the spec's triangles."""
    for mirrors in (0, 2):
        engine = Engine(gl_backend, size=SMALL)
        build_bench_room(mirrors, resources=engine.resources, cube=16)
        eye = np.float32([0, 25, 0.01])
        engine.render.camera_override = ViewCamera(
            look_at(eye, np.float32([0, 0, 0])), perspective(60, 16 / 9, 0.1, 100), eye
        )
        counted: dict[str, int] = {}
        execute = gl_backend.execute

        def counting(render_pass, scene, execute=execute, counted=counted):
            q = gl_context.query(primitives=True)
            with q:
                execute(render_pass, scene)
            counted[render_pass.name] = q.primitives

        gl_backend.execute = counting
        try:
            engine.step()
        finally:
            del gl_backend.execute
        assert counted["main"] == STATIC_TRIANGLES + 2 * mirrors
        assert gl_backend.stats.instances >= STATIC_OBJECTS  # main pass: all 73 (+ captures)
        main = [p for p in engine.render.report.passes if p.name == "main"][0]
        assert len(main.data.draws.instances) == STATIC_OBJECTS
        assert len(main.data.draws.mirrors) == mirrors
        engine.close()


# -- (a) the pass structure of each method (null backend) ----------------------------


def test_naive_runs_6m_plus_1_passes_one_draw_per_object():
    engine, backend = null_engine("naive", 2)
    engine.step()
    passes = scene_passes(backend)
    assert backend.stats.scene_passes == len(passes) == 6 * 2 + 1
    names = [p.name for p in passes]
    assert names[-1] == "main"
    assert sorted(names[:-1]) == sorted(
        f"capture:mirror{i}:{f}" for i in range(2) for f in FACE_NAMES
    )
    with_mirrors = 0
    for p in passes:
        assert len(p.layers) == 1  # one face (or the main view) per pass
        drawn = [e for d in p.draws for e in d.entities]
        assert len(drawn) == len(set(drawn)), "each object at most once per pass"
        assert len(drawn) < STATIC_OBJECTS or p.name == "main" or p.name.endswith(("y", "z"))
        with_mirrors += bool(p.mirrors)
        own = p.name.split(":")[1] if p.name.startswith("capture") else None
        assert own not in [m for m, _ in p.mirrors], "a face never draws its own mirror"
    # one draw call per object per pass, plus one for the mirrors of a pass
    assert backend.stats.draw_calls == backend.stats.instances + with_mirrors
    frustum_culled = sum(len([e for d in p.draws for e in d.entities]) for p in passes)
    assert frustum_culled < len(passes) * STATIC_OBJECTS, "face passes cull by frustum"
    engine.close()


def test_default_layers_the_captures_and_skips_faces_behind_the_mirrors():
    # Cubes kept for later frames ("auto") hold every face a mirror can sample.
    engine, backend = null_engine("default", 2, update="auto")
    engine.step()
    passes = scene_passes(backend)
    assert [p.name for p in passes] == ["capture:recursive", "main"]
    assert backend.stats.scene_passes == 2 < 6 * 2 + 1
    capture = passes[0]
    # mirror 0 faces +X (and +Z): its -X face can never be sampled; mirror 1 faces -X: +X
    skipped = {(0, "-x"), (1, "+x")}
    expected = [6 * i + f for i in range(2) for f in range(6) if (i, FACE_NAMES[f]) not in skipped]
    assert sorted(capture.layers) == expected
    assert backend.stats.faces == 10 and backend.stats.views == 10 + 1
    # one multi-draw of every mesh (room, box, sphere) + one for the mirrors, per
    # pass (the room, which encloses every capture point, last: front to back)
    assert [d.mesh for d in capture.draws][-1] == "bench:room"
    assert {d.mesh for d in capture.draws} == {"bench:room", "builtin:box", "builtin:sphere"}
    assert backend.stats.draw_calls == 2 * 2
    engine.close()


def test_captured_every_frame_only_the_windows_viewers_sample_are_rendered():
    engine, backend = null_engine("default", 2)  # update "always"
    engine.step()
    capture = scene_passes(backend)[0]
    full, fb = null_engine("default", 2, update="auto")
    full.step()
    whole = scene_passes(fb)[0]
    # Fewer faces, never one the mirror cannot sample ...
    assert set(capture.layers) < set(whole.layers)
    assert len(set(capture.layers)) == backend.stats.faces
    # ... each clipped to a window (four planes through the mirror's centre) ...
    planes = capture.cones
    assert planes.shape == (len(capture.layers), 4, 4)
    assert (np.abs(planes[:, :, :3]).sum(axis=(1, 2)) > 0).all()
    # ... that leaves objects out: less vertex work than whole faces.
    assert backend.stats.instances < fb.stats.instances
    engine.close()
    full.close()


def test_a_face_that_mirrors_far_apart_see_gets_a_window_for_each():
    def bench(cost):
        backend = NullBackend(SMALL)
        engine = Engine(backend, size=SMALL)
        build_bench_room(8, resources=engine.resources, cube=256)
        engine.render.planner.window_cost = cost
        return engine, backend

    engine, backend = bench(WINDOW_COST)
    engine.step()
    split = scene_passes(backend)[0]
    one, one_backend = bench(np.inf)  # one bounding window per face
    one.step()
    boxed = scene_passes(one_backend)[0]
    assert set(split.layers) == set(boxed.layers)
    assert len(boxed.layers) == len(set(boxed.layers))
    assert len(split.layers) > len(set(split.layers))  # several windows on some faces

    def area(rects):
        return float(((rects[:, 2] - rects[:, 0]) * (rects[:, 3] - rects[:, 1])).sum())

    # Eight mirrors see one another from all sides: one box per face would
    # cover far more of the cubes than the viewers' windows do.
    assert area(split.rects) < 0.6 * area(boxed.rects)
    engine.close()
    one.close()


def test_default_at_eight_mirrors_renders_40_faces():
    engine, backend = null_engine("default", 8, update="auto")
    engine.step()
    capture = scene_passes(backend)[0]
    skipped = {0: "-x", 1: "+x", 2: "-z", 3: "-x", 4: "+x", 5: "+z", 6: "+z", 7: "-z"}
    expected = [6 * i + f for i in range(8) for f in range(6) if FACE_NAMES[f] != skipped[i]]
    assert sorted(capture.layers) == expected
    assert backend.stats.faces == 40
    naive, nb = null_engine("naive", 8)
    naive.step()
    assert nb.stats.scene_passes == 49 and nb.stats.views == 49
    # behind-mirror and per-cluster culling too: less geometry than the naive passes
    captures = triangles(engine, scene_passes(backend)[:1])
    naive_captures = triangles(naive, scene_passes(nb)[:-1])
    assert captures < 0.75 * naive_captures
    always, ab = null_engine("default", 8)
    always.step()
    assert set(scene_passes(ab)[0].layers) <= set(expected)
    assert triangles(always, scene_passes(ab)[:1]) < min(captures, 0.6 * naive_captures)
    engine.close()
    naive.close()
    always.close()


def test_auto_mirrors_stop_capturing_when_nothing_moves():
    engine, backend = null_engine("default", 2, update="auto")
    for _ in range(engine.render.settle_frames + 2):
        engine.step()
    assert [p.name for p in scene_passes(backend)] == ["main"]
    engine.close()
    moving, mb = null_engine("default", 2, update="auto", moving=True)
    for _ in range(moving.render.settle_frames + 2):
        moving.step()
    assert [p.name for p in scene_passes(mb)] == ["capture:recursive", "main"]
    moving.close()


def test_cpu_scene_has_1000_objects(world):
    from engine.resources import Resources

    res = Resources()
    build_bench_room(8, resources=res, extra_boxes=1000 - 73)
    assert scene_counts(res)[1] == 1000


# -- (b) both methods draw the same images (GL) ---------------------------------------


def _render(
    method: str, mirrors: int, gl_context, frames: int = 3, layered: bool = True
) -> np.ndarray:
    from engine.gl.backend import GLBackend

    backend = GLBackend(gl_context)
    backend.layered = backend.layered and layered  # False: as without gl_Layer in vertex shaders
    engine = Engine(backend, size=SMALL, method=method)
    try:
        build_bench_room(mirrors, resources=engine.resources, cube=64)
        for _ in range(frames):
            engine.step()
        return backend.read_frame()[..., :3].astype(np.int16)
    finally:
        engine.close()
        backend.release()


@pytest.mark.parametrize("mirrors", [2, 8])
def test_naive_and_default_render_the_same_image(gl_context, mirrors):
    # "always": default captures only the windows the camera and the other mirrors sample
    gl_context.error  # noqa: B018 - clear what an earlier test left
    naive = _render("naive", mirrors, gl_context)
    default = _render("default", mirrors, gl_context)
    empty = _render("default", 0, gl_context)
    assert gl_context.error == "GL_NO_ERROR"
    mirror = np.any(default != empty, axis=-1)  # where the two mirrors (or their images) are
    diff = np.abs(naive - default)
    # The same pixels: windows too small by a texel or two show up as seams here
    # (llvmpipe renders both methods identically; 2 levels allow a rounding).
    if not (mirror.sum() > 0.04 * mirror.size and diff.max() <= 2):
        save_failure(
            f"bench-methods-{mirrors}", naive=naive, default=default, diff=np.minimum(diff * 8, 255)
        )
    assert mirror.sum() > 0.04 * mirror.size, "the two mirrors must be visible"
    assert diff.max() <= 2, f"max |naive - default| = {diff.max()}, mean {diff.mean():.3f}"


# -- the command ------------------------------------------------------------------------


def test_bench_command_prints_one_json_line_per_method_and_count(capsys):
    from game.cli import main

    code = main(["bench", "--cpu", "--mirrors", "0,2", "--frames", "3", "--warmup", "1"])
    assert code == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [(r["method"], r["mirrors"]) for r in lines] == [
        ("naive", 0), ("default", 0), ("naive", 2), ("default", 2)
    ]  # fmt: skip
    for r in lines:
        assert r["ms_p10"] <= r["ms_median"] <= r["ms_p90"]
        assert {"scene_passes", "draw_calls", "cpu_ms_median", "renderer"} <= r.keys()
    assert lines[2]["scene_passes"] == 13 and lines[3]["scene_passes"] == 2


@pytest.mark.gl  # opens its own context (no gl_context fixture to mark it)
def test_bench_gl_line_has_the_contract_fields(capsys):
    from engine.errors import GLUnavailableError
    from game.cli import main

    try:
        from engine.gl.context import headless_context

        headless_context().release()
    except GLUnavailableError as exc:  # pragma: no cover
        pytest.skip(str(exc))
    args = ["bench", "--mirrors", "1", "--method", "default", "--frames", "2", "--warmup", "1",
            "--size", "64x36", "--cube", "16", "--passes", "--quality", "medium,high"]  # fmt: skip
    assert main(args) == 0
    medium, line = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert (medium["quality"], line["quality"]) == ("medium", "high")
    assert medium["gpu_memory_bytes"] == 2 * 6 * 16 * 16 * 8 and medium["mip_memory_bytes"] == 0
    for key in ("method", "mirrors", "ms_median", "ms_p10", "ms_p90", "scene_passes",
                "draw_calls", "faces", "cpu_ms_median", "renderer", "gpu_memory_bytes",
                "frames", "update"):  # fmt: skip
        assert key in line, key
    assert 1 <= line["faces"] <= 5 and line["scene_passes"] == 2  # faces: what the camera sees
    mips = (8 * 8 + 4 * 4 + 2 * 2 + 1) * 4  # high: the colour's mip chain below 16 x 16
    assert line["gpu_memory_bytes"] == 2 * 6 * (16 * 16 * 8 + mips)  # rec0 + rec1, RGBA8 + depth
    assert line["mip_memory_bytes"] == 2 * 6 * mips
    assert line["distance_memory_bytes"] == 0  # depth parallax reads the capture's depth buffer
    assert set(line["pass_gpu_ms"]) >= {"capture", "main", "total"}


@pytest.mark.parametrize(
    "args",
    [["--mirrors", "33"], ["--method", "fast"], ["--frames", "0"], ["--mirrors", "a"],
     ["--plot", "x.txt"]],
)  # fmt: skip
def test_bench_bad_input_is_one_line(args, capsys):
    from game.cli import main

    try:
        code = main(["bench", "--cpu", *args])
    except SystemExit as exc:  # argparse's own usage error
        code = exc.code
    assert code != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "Traceback" not in "\n".join(err)


def test_sway_turns_the_camera_every_frame_the_same_way_for_every_method():
    from engine.bench.runner import BenchOptions, _new_run, sway_camera
    from engine.render.null_backend import NullBackend

    opts = BenchOptions(mirrors=(2,), sway=True)
    runs = [_new_run(m, 2, opts, NullBackend()) for m in ("naive", "default")]
    seen = []
    try:
        for run in runs:
            views = []
            for _ in range(3):
                sway_camera(run)
                run.engine.step()
                main = next(p for p in run.backend.last if p.name == "main")
                views.append(main.view_proj[0].copy())
            seen.append(views)
    finally:
        for run in runs:
            run.engine.close()
    for views in seen:  # a different view each frame ...
        assert not np.allclose(views[0], views[1]) and not np.allclose(views[1], views[2])
    assert all(np.allclose(a, b) for a, b in zip(*seen))  # ... the same for both methods


def _render_moving(method: str, mirrors: int, gl_context, frames: int = 10) -> list[np.ndarray]:
    """Frames of the bench room while the camera walks and turns fast."""
    import esper

    from engine.components import Camera
    from engine.gl.backend import GLBackend

    backend = GLBackend(gl_context)
    engine = Engine(backend, size=SMALL, method=method)
    shots = []
    try:
        room = build_bench_room(mirrors, resources=engine.resources, cube=64)
        for f in range(frames):
            engine.world.activate()
            cam = esper.component_for_entity(room.camera, Camera)
            yaw = np.radians(25) * np.sin(f * 0.9)
            cam.position = np.float32([1.5 * np.sin(f * 0.7), 1.7, 4.0 - 0.25 * f])
            cam.target = cam.position + np.float32([np.sin(yaw), -0.1, -np.cos(yaw)])
            engine.step()
            shots.append(backend.read_frame()[..., :3].astype(np.int16))
        return shots
    finally:
        engine.close()
        backend.release()


@pytest.mark.parametrize("mirrors", [4, 8])
def test_default_matches_naive_while_the_camera_moves_fast(gl_context, mirrors):
    # A recursive mirror's capture reads the other mirrors' cubes of the frame
    # before: those must hold what it reads now, wherever the camera went since.
    naive = _render_moving("naive", mirrors, gl_context)
    default = _render_moving("default", mirrors, gl_context)
    for f, (a, b) in enumerate(zip(naive, default)):
        diff = np.abs(a - b).max(axis=-1)
        if diff.max() > 2:
            save_failure(f"bench-moving-{mirrors}-{f}", naive=a, default=b)
        assert diff.max() <= 2, f"frame {f}: {np.mean(diff > 2):.4f} of the pixels differ"


def test_without_layered_capture_faces_are_drawn_one_by_one_with_the_same_image(gl_context):
    # The fallback for drivers without gl_Layer in vertex shaders: one face at a
    # time, each scissored to its window's rectangle.
    layered = _render("default", 8, gl_context)
    one_by_one = _render("default", 8, gl_context, layered=False)
    naive = _render("naive", 8, gl_context)
    assert np.abs(one_by_one - naive).max() <= 2
    assert np.abs(one_by_one - layered).max() <= 2
