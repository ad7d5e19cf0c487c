"""The capture budget (``update: "budget"``): a few faces a frame, the right ones,
and in the end the image every-frame capture gives."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from engine.app import Engine
from engine.errors import LevelError
from engine.level.loader import load_level
from engine.paths import levels_dir
from engine.render.budget import CaptureBudget
from engine.render.null_backend import NullBackend
from tests.conftest import save_failure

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
        shots = []
        for _ in range(count):
            engine.step()
            shots.append(backend.read_frame()[..., :3].astype(np.int16))
        return shots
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
