"""Curved mirrors (issue 12): the level format, what the capture needs, and pixels."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bench.curved_reference import COLORS, REFLECTANCE, level, measure, trace
from engine.errors import LevelError
from engine.level.loader import parse_level
from engine.render.cones import cone_eligible
from engine.render.face_windows import hemisphere_windows
from engine.render.frame import MirrorTable
from engine.render.visibility import mirror_sees, needed_faces, sample_reach
from engine.shapes import spread
from game.figures import render_frames
from tests.conftest import save_failure

SIZE = (320, 180)


def _level(mirror: dict) -> dict:
    return {"format": 1, "room": {"min": [-3, 0, -3], "max": [3, 3, 3]},
            "mirrors": [{"position": [0, 1.5, -2.5], "size": [2, 2], **mirror}]}  # fmt: skip


@pytest.mark.parametrize(
    ("mirror", "path", "words"),
    [
        ({"shape": "cylinder", "curvature": 1.5}, "mirrors[0].curvature", "smaller than half"),
        ({"shape": "sphere", "curvature": 0.8}, "mirrors[0].curvature", "at most 0.7071"),
        ({"shape": "ball", "reflection": "planar"}, "mirrors[0].reflection", "flat mirrors only"),
        ({"curvature": 0.3}, "mirrors[0].curvature", "only a 'cylinder' or 'sphere'"),
        ({"shape": "sphere", "axis": "horizontal"}, "mirrors[0].axis", "only a 'cylinder'"),
        ({"shape": "mesh"}, "mirrors[0].mesh", "required"),
        ({"scale": 2}, "mirrors[0].scale", "only a 'mesh'"),
        ({"shape": "bal"}, "mirrors[0].shape", "did you mean 'ball'"),
    ],
)
def test_bad_shapes_are_one_line_at_their_json_path(mirror, path, words):
    with pytest.raises(LevelError) as err:
        parse_level(json.dumps(_level(mirror)), "bad.json")
    lines = str(err.value).splitlines()
    assert len(lines) == 1 and f"bad.json: {path}: " in lines[0] and words in lines[0], lines


def test_curvature_zero_is_flat_and_may_be_planar():
    lv = parse_level(json.dumps(_level({"shape": "cylinder", "curvature": 0.0,
                                        "reflection": "planar"})), "ok.json")  # fmt: skip
    assert lv.mirrors[0].shape == "cylinder"


def _table(shapes: list[tuple[str, float]], normals=None, parallax=False) -> MirrorTable:
    """Mirrors 2x2 at the origin facing +z (or ``normals``) of the given shapes."""
    m = len(shapes)
    n = np.tile(np.float32([0, 0, 1]), (m, 1)) if normals is None else np.float32(normals)
    z = np.zeros((m, 3), np.float32)
    return MirrorTable(
        entity=np.arange(m), names=[f"m{i}" for i in range(m)], center=z.copy(),
        normal=n, right=np.tile(np.float32([1, 0, 0]), (m, 1)),
        up=np.tile(np.float32([0, 1, 0]), (m, 1)), half_size=np.ones((m, 2), np.float32),
        kind=np.ones(m, np.int32), slot=np.arange(m, dtype=np.int32),
        resolution=np.full(m, 256, np.int32), box_center=z.copy(),
        box_rotation=np.tile(np.eye(3, dtype=np.float32), (m, 1, 1)),
        box_half=np.ones((m, 3), np.float32), box_enabled=np.full(m, parallax),
        bump=np.zeros((m, 4), np.float32), tint=np.ones((m, 4), np.float32),
        update=["always"] * m,
        shape=np.array([0 if s == "flat" else 1 for s, _ in shapes], np.int32),
        spread=np.float32([spread(s, k, "vertical", (1.0, 1.0)) for s, k in shapes]),
    )  # fmt: skip


def test_face_needs_follow_the_normals():
    t = _table([("flat", 0.0), ("cylinder", 0.6), ("ball", 0.0)])
    reach = sample_reach(t)
    assert reach[0] < reach[1] < reach[2] and reach[2] > 1.0
    assert needed_faces(t)[2].all()  # a ball samples every direction
    assert not needed_faces(t)[0].all()  # a flat mirror never its back face
    # The capture windows of a convex cylinder hold more of its faces than a flat one's.
    faces = np.arange(6)

    def area(i: int) -> float:
        w = hemisphere_windows(np.tile(t.normal[i], (6, 1)), faces, np.full(6, reach[i]))
        w = np.nan_to_num(w, posinf=0.0, neginf=0.0)
        return float((np.clip(w[:, 1] - w[:, 0], 0, None) * np.clip(w[:, 3] - w[:, 2], 0, None)).sum())

    area = [area(i) for i in range(3)]
    assert area[0] < area[1] <= area[2]
    # Windows assume a flat rectangle: curved mirrors keep whole faces.
    assert cone_eligible(t).tolist() == [True, False, False]
    # Curved with a parallax box: every direction (the surface lies behind the capture point).
    assert needed_faces(_table([("cylinder", 0.3)], parallax=True)).all()


def test_a_ball_sees_mirrors_behind_its_centre():
    # Mirror 1 sits behind mirror 0's plane, facing it: a flat 0 cannot show it, a ball can.
    normals = [[0, 0, 1], [0, 0, 1]]
    for shape, expect in (("flat", False), ("ball", True)):
        t = _table([(shape, 0.0), ("flat", 0.0)], normals)
        t.center[1] = [0, 0, -4]
        assert bool(mirror_sees(t)[0, 1]) is expect


def _reflected(img: np.ndarray, face: int, tol: int = 6) -> int:
    """Pixels showing room face ``face``'s colour reflected once (x reflectance)."""
    want = np.rint(COLORS[face] * REFLECTANCE * 255)
    return int((np.abs(img[..., :3].astype(int) - want).max(axis=-1) <= tol).sum())


def _render(backend, mirror: dict, eye, target, fov=70.0, size=SIZE, frames=1):
    return render_frames(backend, level("test", 128, mirror), eye, target, fov, size, frames)


# A 1.2 x 0.9 mirror on the -z wall and an eye 0.8 m in front of it: inside the
# focal length (1 m) of the concave one.
SMALL = {"position": [0, 1.4, -2.9], "size": [1.2, 0.9]}
EYE, TARGET = (0.0, 1.4, -2.1), (0.0, 1.4, -3.0)


def test_convex_shows_more_of_the_side_walls_and_concave_less(gl_backend):
    sides = {}
    for name, extra in (("flat", {}), ("convex", {"shape": "cylinder", "curvature": 0.8}),
                        ("concave", {"shape": "cylinder", "curvature": -0.5})):  # fmt: skip
        img = _render(gl_backend, {**SMALL, **extra}, EYE, TARGET)[-1]
        sides[name] = _reflected(img, 0) + _reflected(img, 1)
        sides[name + "_img"] = img
    if not sides["convex"] > 1.3 * sides["flat"] > 1.3 * sides["concave"]:
        save_failure("curved-sides", **{k: v for k, v in sides.items() if k.endswith("img")})
    assert sides["convex"] > 1.3 * sides["flat"] > 1.3 * sides["concave"], sides


BALL = {"position": [0, 1.4, 0], "size": [1.2, 1.2], "shape": "ball"}


def test_a_ball_in_the_middle_shows_every_wall_the_floor_and_the_ceiling(gl_backend):
    img = _render(gl_backend, BALL, (1.6, 1.7, 2.0), (0.0, 1.4, 0.0), 40.0, (480, 270))[-1]
    counts = [_reflected(img, f) for f in range(6)]
    if min(counts) < 20:
        save_failure("curved-ball-faces", ball=img)
    assert min(counts) >= 20, counts  # -x, +x, floor, ceiling, -z, +z


def test_a_balls_silhouette_is_round(gl_backend):
    black = {**BALL, "reflection": "static", "reflectance": 0.0}
    img = _render(gl_backend, black, (0.0, 1.4, 2.5), (0.0, 1.4, 0.0), 40.0, (320, 320))[-1]
    mask = img[..., :3].max(axis=-1) < 8
    ys, xs = np.nonzero(mask)
    cy, cx = ys.mean(), xs.mean()
    r_area = np.sqrt(mask.sum() / np.pi)
    edge = mask & ~(np.roll(mask, 1, 0) & np.roll(mask, -1, 0) & np.roll(mask, 1, 1)
                    & np.roll(mask, -1, 1))  # fmt: skip
    ey, ex = np.nonzero(edge)
    dist = np.hypot(ey - cy, ex - cx)
    assert r_area > 40
    assert dist.max() - dist.min() < 2.5, (dist.min(), dist.max(), r_area)


@pytest.mark.gl  # renders through the GL backend itself (no gl_context fixture to mark it)
def test_engine_matches_the_ray_tracer():
    """Convex cylinder, concave cylinder and ball, parallax room, empty box room: the
    mirror's pixels against the analytic reflection (bench/curved_reference.py)."""
    rows = measure((320, 180), 256)
    worst = {name: min(r[2] for r in rows if r[0] == name) for name, *_ in rows}
    assert worst["cylinder"] >= 30 and worst["ball"] >= 30 and worst["concave"] >= 28, worst


def test_tracer_sees_the_mirror():
    _, hit = trace("ball", (0, 1.6, 2.2), (0, 1.4, -2.5), 60.0, (160, 90))
    assert 200 < hit.sum() < 160 * 90 / 2


def test_recursive_curved_mirrors_facing_each_other_converge(gl_backend):
    def pair(lv):
        data = lv.level.model_dump(by_alias=True, exclude_unset=True)
        a = {"position": [0, 1.4, -2.6], "size": [1.6, 1.2], "shape": "cylinder",
             "curvature": 0.5, "reflection": "recursive", "parallax": "room", "resolution": 64}
        b = dict(a, position=[0, 1.4, 2.6], rotation=[180, 0, 0], curvature=-0.4)
        data["mirrors"] = [dict(a, name="a"), dict(b, name="b")]
        return type(lv)(parse_level(json.dumps(data), "pair.json"), lv.path, lv.base_dir)

    frames = render_frames(gl_backend, level("x", 64, SMALL), (0.4, 1.5, 1.0), (0.0, 1.4, -2.6),
                           60.0, (160, 90), 24, every=True, edit=pair)  # fmt: skip
    steps = [np.abs(f.astype(int) - g.astype(int)).max() for f, g in zip(frames, frames[1:])]
    assert steps[0] > 0  # bounces arrive frame by frame...
    assert max(steps[-3:]) <= 2, steps  # ...and settle


def test_editor_cycles_the_shape_bends_it_and_saves_only_that(tmp_path):
    from engine.app import Engine
    from engine.level.loader import load_level
    from engine.render.null_backend import NullBackend
    from game.editor import Editor, editor_keys

    path = tmp_path / "level.json"
    mirrors = [{"name": "a", "position": [0, 1.5, -2.5], "size": [2, 2]},
               {"name": "b", "position": [1, 1.5, -2.5], "size": [1, 1], "reflection": "planar"}]
    text = json.dumps({**_level({}), "mirrors": mirrors}, indent=2)  # fmt: skip
    path.write_text(text, encoding="utf-8")
    engine = Engine(NullBackend(), size=(160, 90))
    engine.load(load_level(path))
    editor = Editor(engine)
    editor.select_next()
    assert "cylinder +0.30/m" in editor_keys(editor, "c", False)
    assert "cylinder +0.40/m" in editor_keys(editor, "period", False)
    assert "cylinder -0.10/m" in editor_keys(editor, "comma", True)
    for _ in range(20):  # held down: stops at the limit (radius half the width)
        editor_keys(editor, "comma", True)
    editor.select_next()
    assert "dynamic cylinder" in editor_keys(editor, "c", False)  # planar is flat only
    editor.save()
    saved = json.loads(path.read_text(encoding="utf-8"))
    a, b = saved["mirrors"]
    assert a["shape"] == "cylinder" and -1.0 <= a["curvature"] <= -0.99 and "axis" not in a
    assert b["shape"] == "cylinder" and b["reflection"] == "dynamic"
    assert saved["room"] == _level({})["room"]
    # C again and again: sphere, ball (no curvature saved), flat.
    editor.select_next(-1)
    editor_keys(editor, "c", False)
    editor_keys(editor, "c", False)
    editor.save()
    a = json.loads(path.read_text(encoding="utf-8"))["mirrors"][0]
    assert a["shape"] == "ball" and "curvature" not in a
    load_level(path)  # valid
    engine.close()


def test_a_mesh_mirror_reflects_the_room_all_round(gl_backend):
    # A capsule as a mirror in the middle of the room: like the ball, a convex
    # surface shows every side of the room, the wall behind the viewer included.
    capsule = {"position": [0, 1.4, 0], "size": [1.2, 1.2], "shape": "mesh",
               "mesh": "builtin:capsule", "scale": [1.2, 1.2, 1.2]}  # fmt: skip
    img = _render(gl_backend, capsule, (1.6, 1.7, 2.0), (0.0, 1.4, 0.0), 40.0, (480, 270))[-1]
    counts = [_reflected(img, f) for f in range(6)]
    if min(counts) < 10:
        save_failure("curved-mesh-faces", mesh=img)
    assert min(counts) >= 10, counts
