"""The capture budget (``update: "budget"``): a few faces a frame, the right ones,
and in the end the image every-frame capture gives."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from engine.app import Engine
from engine.errors import LevelError
from engine.level.loader import load_level
from engine.math3d import frustum_planes
from engine.paths import levels_dir
from engine.render.budget import (
    NEVER,
    CaptureBudget,
    bounces_to_settle,
    camera_face_share,
    screen_coverage,
)
from engine.render.frame import MirrorTable
from engine.render.null_backend import NullBackend
from tests.conftest import save_failure
from tests.helpers import frames_rgb

PAIR = levels_dir() / "examples" / "recursive_pair.json"
SHOWCASE = levels_dir() / "showcase.json"
SIZE = (160, 90)


def _level(tmp_path: Path, base: Path, update: str, budget_ms: float | None = None,
           still: bool = False) -> Path:  # fmt: skip
    """``base`` with every cube mirror on ``update`` (and nothing spinning if ``still``)."""
    level = json.loads(base.read_text())
    level.pop("$schema", None)
    for m in level["mirrors"]:
        if m.get("reflection", "dynamic") in ("dynamic", "recursive"):
            m["update"] = update
    if still:
        for e in level["entities"]:
            e.pop("spin", None)
    if budget_ms is not None:
        level["capture_budget_ms"] = budget_ms
    for key in ("sky",):  # paths stay relative to the shipped level's folder
        level.pop(key, None)
    out = tmp_path / f"{base.stem}-{update}.json"
    out.write_text(json.dumps(level))
    return out


def _null(path: Path) -> Engine:
    engine = Engine(NullBackend(SIZE), size=SIZE)
    engine.load(load_level(path))
    return engine


def test_budget_is_part_of_the_level_format(tmp_path):
    path = _level(tmp_path, PAIR, "budget", budget_ms=3.5)
    assert load_level(path).level.capture_budget_ms == 3.5
    bad = json.loads(path.read_text())
    bad["capture_budget_ms"] = 0
    path.write_text(json.dumps(bad))
    with pytest.raises(LevelError) as err:
        load_level(path)
    assert "capture_budget_ms" in str(err.value.problems[0])


def test_a_frame_renders_the_faces_the_budget_pays_for_at_least_one(tmp_path):
    engine = _null(_level(tmp_path, PAIR, "budget", budget_ms=0.1))
    engine.render.budget.ms_per_mpixel = 20.0  # a 256 px face costs 1.3 ms
    try:
        for _ in range(5):
            engine.step()
            report = engine.render.budget_report
            assert report.faces == 1  # the budget buys less than one: one all the same
            assert engine.backend.stats.faces == 1
    finally:
        engine.close()
    engine = _null(_level(tmp_path, PAIR, "budget", budget_ms=6.0))
    engine.render.budget.ms_per_mpixel = 20.0
    try:
        engine.step()
        assert engine.render.budget_report.faces == 4  # 4 x 1.31 ms <= 6 ms < 5 x 1.31
    finally:
        engine.close()


def test_all_budget_recursive_mirrors_commit_their_faces_and_never_flip(tmp_path):
    engine = _null(_level(tmp_path, PAIR, "budget", budget_ms=2.0))
    try:
        engine.step()
        names = engine.render.report.pass_names
        assert names == ["capture:recursive", "commit:recursive", "main"]
        assert engine.render.front == "rec0"
        commit = engine.backend.last[1]
        main = engine.backend.last[2]
        assert set(commit.writes) <= set(main.reads)  # main samples what was committed
    finally:
        engine.close()


def test_faces_up_to_date_are_not_rendered_again(tmp_path):
    engine = _null(_level(tmp_path, PAIR, "budget", budget_ms=1000.0, still=True))
    try:
        counts = []
        for _ in range(70):  # 12 frames settling, then 39 bounces (reflectance 0.85)
            engine.step()
            report = engine.render.budget_report
            counts.append(report.faces if report else 0)
        assert counts[0] == 10  # both mirrors' five front faces, all out of date
        assert counts[-1] == 0 and engine.render.report.pass_names == ["main"]
    finally:
        engine.close()


def test_the_face_the_camera_looks_into_comes_first(tmp_path):
    engine = _null(_level(tmp_path, PAIR, "budget", budget_ms=0.1))
    engine.render.budget.ms_per_mpixel = 20.0
    try:
        engine.set_view((0.0, 1.5, 0.0), (-3.9, 1.5, 0.0))  # straight at the west mirror
        engine.step()
        (layer,) = next(p for p in engine.backend.last if p.name == "capture:recursive").layers
        # +X: what the west mirror (facing +X) shows of the camera's view; the
        # east mirror (facing -X) never samples its +X face
        assert layer % 6 == 0
    finally:
        engine.close()


def test_worth_grows_with_age_so_every_stale_face_is_rendered_in_the_end():
    from engine.render.frame import MirrorTable

    def table(n: int) -> MirrorTable:
        z = np.zeros((n, 3), np.float32)
        return MirrorTable(
            entity=np.arange(n), names=[f"m{i}" for i in range(n)], center=z,
            normal=np.tile(np.float32([0, 0, 1]), (n, 1)), right=z, up=z,
            half_size=np.ones((n, 2), np.float32), kind=np.full(n, 2, np.int32),
            slot=np.arange(n, dtype=np.int32), resolution=np.full(n, 256, np.int32),
            box_center=z, box_rotation=np.tile(np.eye(3, dtype=np.float32), (n, 1, 1)),
            box_half=z, box_enabled=np.zeros(n, bool), bump=np.zeros((n, 4), np.float32),
            tint=np.ones((n, 4), np.float32), update=["budget"] * n,
        )  # fmt: skip

    m = table(2)
    budget = CaptureBudget(ms_per_mpixel=20.0)
    faces = np.ones((2, 6), bool)
    coverage = np.array([1.0, 0.01])  # the first mirror fills the screen, the second is tiny
    share = np.zeros((2, 6))
    renders = np.zeros((2, 6), int)
    for frame in range(400):
        chosen = budget.choose(m, frame, np.ones(2, bool), faces, np.ones(2, bool), coverage,
                               share, budget_ms=0.1)  # fmt: skip
        assert chosen.sum() == 1
        renders += chosen
        if frame == 5:  # never-rendered faces first, the big mirror's before the tiny one's
            assert renders[0].all() and not renders[1].any()
    assert renders[0].min() > 5 * renders[1].max()  # the big mirror is kept fresher ...
    assert renders[1].min() >= 2  # ... and the tiny one's faces come round again


def _frames(path: Path, backend, count: int) -> list[np.ndarray]:
    engine = Engine(backend, size=SIZE)
    try:
        engine.load(load_level(path))
        return frames_rgb(engine, count)
    finally:
        engine.close()


def test_a_budget_pair_settles_on_the_image_always_renders(tmp_path, gl_backends):
    always = _frames(_level(tmp_path, PAIR, "always", still=True), gl_backends(), 60)
    budget = _frames(_level(tmp_path, PAIR, "budget", 6.0, still=True), gl_backends(), 150)
    a, b = always[-1], budget[-1]
    diff = np.abs(a - b).max(axis=-1)
    if diff.max() > 2:
        save_failure("budget-vs-always", always=a, budget=b)
    assert diff.max() <= 2, f"{np.mean(diff > 2):.4f} of the pixels differ"
    assert np.abs(budget[-1] - budget[-2]).max() <= 1  # settled: no flicker
    assert np.abs(budget[0] - a).max() > 2  # it did start from an unfinished cube


# -- found by mutation testing (docs/testing.md): the budget's numbers --------


def _mirrors(centers, half, resolution=1024, box_half=None, spread=None) -> MirrorTable:
    """Flat recursive budget mirrors facing +z (right +x, up +y), entities 1.."""
    n = len(centers)
    c = np.float32(centers).reshape(n, 3)
    boxed = box_half is not None
    return MirrorTable(
        entity=np.arange(1, n + 1), names=[f"m{i}" for i in range(n)], center=c,
        normal=np.tile(np.float32([0, 0, 1]), (n, 1)), right=np.tile(np.float32([1, 0, 0]), (n, 1)),
        up=np.tile(np.float32([0, 1, 0]), (n, 1)), half_size=np.float32(half).reshape(n, 2),
        kind=np.full(n, 2, np.int32), slot=np.arange(n, dtype=np.int32),
        resolution=np.full(n, resolution, np.int32), box_center=c,
        box_rotation=np.tile(np.eye(3, dtype=np.float32), (n, 1, 1)),
        box_half=np.float32(box_half if boxed else np.zeros((n, 3))).reshape(n, 3),
        box_enabled=np.full(n, boxed), bump=np.zeros((n, 4), np.float32),
        tint=np.ones((n, 4), np.float32), update=["budget"] * n,
        spread=None if spread is None else np.float32(spread),
    )  # fmt: skip


def test_a_face_settles_after_its_bounces_light_is_under_half_a_level():
    # the n-th bounce just under half a level (0.5 / 255), the (n-1)-th just over: n renders
    n = np.arange(1, 65)
    r = (0.5 / 255.0) ** (1.0 / (n - 0.001))
    assert np.all(r**n < 0.5 / 255.0) and np.all(r ** (n - 1) > 0.5 / 255.0)
    assert bounces_to_settle(r).tolist() == n.tolist()
    assert bounces_to_settle(np.array([0.85, 0.5])).tolist() == [39, 9]
    # at most 64, at least 1, for every reflectance a level may give (0..1), quietly
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = bounces_to_settle(np.array([0.0, 1e-6, 0.95, 0.999, 1.0]))
    assert got.tolist() == [1, 1, 64, 64, 64]


def test_screen_coverage_is_the_foreshortened_area_over_the_squared_distance():
    eye = np.array([1.0, 2.48, 3.64])
    m = _mirrors(
        [[1, 2, 3], eye - [0, 0, 2], [5, 5, 5], [6, 6, 6], [7, 7, 7], [8, 8, 8]],
        [[0.5, 0.25], [2, 2], [1, 1], [1, 1], [1, 1], [1, 1]],
    )
    proj = np.diag([1.5, 2.0, 1.0, 1.0])
    direct = np.array([True, True, False, False, False, False])
    sees = np.zeros((6, 6), bool)  # sees[i, j]: mirror j appears in mirror i
    sees[0, 2] = True  # 2 is seen only inside 0, 3 only inside 2 (nested)
    sees[2, 3] = True
    sees[0, 4] = sees[1, 4] = True  # 4 inside both: the larger viewer counts
    cov = screen_coverage(m, proj, eye, direct, sees)  # 5: seen by no one
    # 0: area 0.5, 0.8 m away at cos 0.8: 0.5 * 0.8 * 1.5 * 2 / (4 * 0.64)
    # 1: area 16 at 2 m, 3 by the formula: the whole screen at most
    assert cov == pytest.approx([0.46875, 1.0, 0.1171875, 0.029296875, 0.25, 0.0], rel=1e-5)
    assert len(screen_coverage(_mirrors(np.zeros((0, 3)), np.zeros((0, 2))), proj, eye,
                               np.zeros(0, bool), np.zeros((0, 0), bool))) == 0  # fmt: skip


def test_a_mirror_seen_only_inside_a_tiny_one_still_gets_its_share():
    """Coverage spreads to a mirror seen inside another however small that one is
    on screen (a 1 cm mirror 60 m away: ~1e-8 of the screen), not only down to a
    tolerance: the budget then still ranks it, and its staleness is reported."""
    eye = np.zeros(3)
    m = _mirrors([[0, 0, -60], [5, 5, 5]], [[0.005, 0.005], [1, 1]])
    proj = np.diag([1.5, 2.0, 1.0, 1.0])
    direct = np.array([True, False])
    sees = np.array([[False, True], [False, False]])
    cov = screen_coverage(m, proj, eye, direct, sees)
    assert 0 < cov[0] < 1e-7
    assert cov[1] == pytest.approx(0.25 * cov[0], rel=1e-9)


def test_the_camera_samples_the_window_its_reflected_rays_reach_on_each_face():
    from engine.math3d import frustum_planes, look_at, perspective

    m = _mirrors([[1, 2, 3]], [[1, 1]])
    one = np.array([0])
    # 2 m in front: the mirrored eye's rays reach [-0.5, 0.5]^2 of the +Z face
    # (a quarter of it), widened by the filtering margin; no other face
    share = camera_face_share(m, one, np.array([1.0, 2.0, 5.0]), None)
    assert 0.25 < share[0, 4] < 0.28
    assert share[0, [0, 1, 2, 3, 5]].tolist() == [0.0] * 5
    # half a metre in front: the cone reaches past the face's edges, all of it
    assert camera_face_share(m, one, np.array([1.0, 2.0, 3.5]), None)[0, 4] == 1.0
    # behind the mirror or on its plane: nothing; no rows: nothing
    assert not camera_face_share(m, one, np.array([1.0, 2.0, 1.0]), None).any()
    assert not camera_face_share(m, one, np.array([1.0, 2.0, 3.0]), None).any()
    assert not camera_face_share(m, np.zeros(0, np.int64), np.array([1.0, 2.0, 5.0]), None).any()
    # a 30 degree camera sees the middle 1.07 m of the mirror: about (0.536 / 2)^2 of the face
    eye = np.array([1.0, 2.0, 5.0])
    planes = frustum_planes(perspective(30.0, 1.0, 0.1, 100.0) @ look_at(eye, [1, 2, 3]))[0]
    narrow = camera_face_share(m, one, eye, planes)
    assert 0.07 < narrow[0, 4] < 0.09
    wide = frustum_planes(perspective(120.0, 1.0, 0.1, 100.0) @ look_at(eye, [1, 2, 3]))[0]
    assert camera_face_share(m, one, eye, wide)[0, 4] == pytest.approx(share[0, 4], abs=1e-6)
    # a parallax box's faces each add their window: the share is still at most the face
    boxed = _mirrors([[1, 2, 3]], [[1, 1]], box_half=[[2, 2, 2]])
    assert camera_face_share(boxed, one, np.array([1.0, 2.0, 3.05]), None).max() == 1.0


def _choose(budget: CaptureBudget, m: MirrorTable, frame: int, *, faces=None, unsettled=False,
            coverage=1.0, share=0.0, budget_ms=1000.0, bounces=None) -> np.ndarray:  # fmt: skip
    n = len(m)
    return budget.choose(
        m, frame, np.ones(n, bool), np.ones((n, 6), bool) if faces is None else faces,
        np.full(n, unsettled), np.broadcast_to(np.float64(coverage), (n,)).copy(),
        np.broadcast_to(np.float64(share), (n, 6)).copy(), budget_ms, bounces,
    )  # fmt: skip


def test_a_face_is_rendered_as_many_times_as_its_bounces_after_each_change():
    m = _mirrors([[0, 0, 0]], [[1, 1]])
    budget = CaptureBudget(ms_per_mpixel=20.0)
    only_z = np.zeros((1, 6), bool)
    only_z[0, 4] = True
    counts = []
    for frame in range(12):
        changed = frame in (0, 6)
        counts.append(int(_choose(budget, m, frame, faces=only_z, unsettled=changed,
                                  bounces=np.array([3])).sum()))  # fmt: skip
    assert counts == [1, 1, 1, 0, 0, 0, 1, 1, 1, 0, 0, 0]
    assert budget.renders[1].tolist() == [0, 0, 0, 0, 3, 0]
    assert budget.ages(m.entity, 12).tolist() == [[12 - NEVER] * 4 + [4] + [12 - NEVER]]


def test_a_mirror_never_marked_changed_is_rendered_once_all_the_same():
    m = _mirrors([[0, 0, 0]], [[1, 1]])
    budget = CaptureBudget(ms_per_mpixel=20.0)
    assert _choose(budget, m, 5).all()  # no renders counted yet: every face is out of date
    assert not _choose(budget, m, 6).any()
    assert budget.renders[1].tolist() == [1] * 6
    assert budget.ages(np.array([1, 2]), 9).tolist() == [[4] * 6, [9 - NEVER] * 6]


def test_the_budget_buys_whole_faces_and_reports_their_cost():
    m = _mirrors(np.zeros((2, 3)), [[1, 1], [1, 1]], resolution=1000)
    budget = CaptureBudget(ms_per_mpixel=1.0)  # a 1000 px face: 1 ms exactly
    assert _choose(budget, m, 0, budget_ms=3.0).sum() == 3  # 3 ms buys 3 faces, not 2
    assert budget.spent_ms == 3.0
    assert _choose(budget, m, 1, budget_ms=3.5).sum() == 3
    assert _choose(budget, m, 2, budget_ms=100.0).sum() == 6  # the rest
    assert not _choose(budget, m, 3).any()
    assert budget.spent_ms == 0.0  # nothing out of date: nothing spent


def test_a_cheaper_face_of_the_same_worth_comes_first():
    m = _mirrors(np.zeros((2, 3)), [[1, 1], [1, 1]])
    m.resolution = np.array([512, 256], np.int32)  # faces cost 0.13 and 0.03 ms on a GPU
    budget = CaptureBudget(ms_per_mpixel=0.5)
    chosen = _choose(budget, m, 0, budget_ms=0.001)
    assert chosen.sum() == 1 and chosen[1].any()


@pytest.mark.parametrize(("age", "face"), [(32, 4), (33, 0)])
def test_an_unsampled_face_overtakes_the_cameras_once_it_is_old_enough(age, face):
    # the camera's face (share 0.95) rendered a frame ago is worth (0.05 + 0.95) * (1 + 1/8)^2
    # = 1.27; an unsampled face (the 0.05 floor) rendered 32 frames ago 0.05 * (1 + 32/8)^2 =
    # 1.25, 33 frames ago 1.31
    m = _mirrors([[0, 0, 0]], [[1, 1]])
    budget = CaptureBudget(ms_per_mpixel=20.0)
    frame = 100
    budget.rendered_at[1] = np.full(6, frame - 1, np.int64)
    budget.rendered_at[1][0] = frame - age
    budget.renders[1] = np.zeros(6, np.int64)
    faces = np.zeros((1, 6), bool)
    faces[0, [0, 4]] = True
    share = np.zeros((1, 6))
    share[0, 4] = 0.95
    chosen = budget.choose(m, frame, np.ones(1, bool), faces, np.zeros(1, bool), np.ones(1),
                           share, 0.1)  # fmt: skip
    assert np.flatnonzero(chosen[0]).tolist() == [face]


def test_the_cameras_shares_are_computed_again_once_it_moves_or_turns_past_the_tolerance():
    from engine.math3d import look_at, perspective
    from engine.render.budget import SHARE_MOVE_M, SHARE_TURN_DEG, CameraShare

    m = _mirrors([[1, 2, 3]], [[1, 1]])
    one = np.array([0])
    proj = perspective(60.0, 16 / 9, 0.1, 100.0)
    shares = CameraShare()

    def at(eye, yaw_deg):
        eye = np.array(eye, np.float64)
        yaw = np.radians(yaw_deg)
        view = look_at(eye, eye + [np.sin(yaw), 0.0, -np.cos(yaw)])
        return shares.get(m, one, eye, view, proj, b"mirrors"), view

    first, _ = at([1.0, 2.0, 5.0], 20.0)
    # within the tolerance: the first camera's shares, near what this one's are
    for eye, yaw in (([1.0, 2.0, 5.0], 20.0 + 0.9 * SHARE_TURN_DEG),
                     ([1.0 + 0.9 * SHARE_MOVE_M, 2.0, 5.0], 20.0)):  # fmt: skip
        kept, view = at(eye, yaw)
        assert kept is first and shares.computed == 1
        exact = camera_face_share(m, one, np.array(eye), frustum_planes(proj @ view)[0])
        assert np.abs(kept - exact).max() < 0.1
    # past it, turned or moved, or other mirrors: computed for where the camera is
    for eye, yaw, key in (([1.0, 2.0, 5.0], 20.0 + 1.1 * SHARE_TURN_DEG, b"mirrors"),
                          ([1.0 + 1.1 * SHARE_MOVE_M, 2.0, 5.0], 20.0, b"mirrors"),
                          ([1.0 + 1.1 * SHARE_MOVE_M, 2.0, 5.0], 20.0, b"moved")):  # fmt: skip
        before = shares.computed
        eye = np.array(eye, np.float64)
        yaw = np.radians(yaw)
        view = look_at(eye, eye + [np.sin(yaw), 0.0, -np.cos(yaw)])
        got = shares.get(m, one, eye, view, proj, key)
        assert shares.computed == before + 1
        assert np.array_equal(got, camera_face_share(m, one, eye, frustum_planes(proj @ view)[0]))


def test_the_budgets_faces_pack_their_views_as_packing_them_afresh(gl_backend):
    # The faces a frame renders are picked from a kept pass of every face; the
    # backend picks their views' bytes from what it packed for that pass.
    from engine.gl.packing import view_rows, views_bytes
    from engine.render.frame import ScenePassData

    engine = Engine(gl_backend, size=SIZE)
    engine.load(load_level(SHOWCASE))
    seen = []
    execute = gl_backend.execute

    def check(render_pass, scene):
        execute(render_pass, scene)
        data = render_pass.data
        if isinstance(data, ScenePassData) and data.views.picked_from is not None:
            packed, rows = gl_backend._views_packed(data.views)
            assert packed == views_bytes(data.views)
            assert np.array_equal(rows, view_rows(data.views))
            seen.append(render_pass.name)

    gl_backend.execute = check
    try:
        for _ in range(8):
            engine.step()
    finally:
        gl_backend.execute = execute
        engine.close()
    assert {"capture:dynamic", "capture:recursive"} <= set(seen)
