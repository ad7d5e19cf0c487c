"""Images over time: the update policies (``auto``, ``once``, ``budget``) and
the reuse of plans must give, frame after frame, the image that re-capturing
every mirror every frame (``always``) gives, also after things move.

One level holds two facing recursive mirrors, an ``auto`` dynamic mirror that
sees them and a ``once`` mirror that sees nothing that moves. The camera stays
still; the crate moves at frame 5 and the ``auto`` mirror at frames 10 and 32. The
first frames differ while bounces build up; from frame 20 on every frame must
match the all-``always`` run of the same frame, with no odd/even flicker.
"""

from __future__ import annotations

import json
from pathlib import Path

import esper
import numpy as np
import pytest

from engine.app import Engine
from engine.components import Name, Transform
from engine.level.loader import load_level
from engine.math3d import rotation_ypr
from engine.paths import levels_dir
from tests.conftest import save_failure
from tests.helpers import frames_rgb, write_level

SIZE = (160, 90)
EYE, TARGET = (2.4, 1.5, 1.6), (-2.95, 1.3, -0.3)
MOVE_OBJECT, MOVE_MIRROR, FROM = 5, 10, 20
# ``auto`` keeps capturing 12 frames after a change (RenderSystem.settle_frames), so the
# mirror's move at frame 10 rides on the crate's; it moves again once all has settled.
MOVE_AGAIN, FRAMES = 32, 44


def level(pair: str, probe: str) -> dict:
    """The pair of recursive mirrors on ``pair``, the dynamic probe on ``probe``."""

    def mirror(name, position, yaw, reflection, update, size=(3.0, 2.5), **kw):
        return {"name": name, "position": list(position), "rotation": [yaw, 0, 0],
                "size": list(size), "reflection": reflection, "update": update,
                "resolution": 64, **kw}  # fmt: skip

    return {
        "ambient": 0.45,
        "lights": [{"kind": "directional", "direction": [0.3, 1, 0.4], "intensity": 0.6}],
        "room": {"min": [-3, 0, -3], "max": [3, 3, 6], "texture": "builtin:grid"},
        "player": {"position": [0, 0, 30], "model": None},
        "capture_budget_ms": 0.3,  # 64 px faces cost 0.08 ms on llvmpipe: 3 faces a frame
        "entities": [
            {"name": "crate", "mesh": "builtin:box", "position": [0, 0.8, -0.5],
             "color": [0.9, 0.5, 0.1]},
            {"name": "ball", "mesh": "builtin:sphere", "position": [-1.2, 1.2, 0.6],
             "color": [0.2, 0.5, 0.9], "scale": 0.6},
            # seen only by the once mirror: in front of it, out of the camera's view
            {"name": "post", "mesh": "builtin:box", "position": [-2.2, 0.5, 5.0],
             "color": [0.1, 0.8, 0.3], "scale": 0.8},
        ],
        "mirrors": [
            mirror("west", (-2.95, 1.5, 0.0), 90, "recursive", pair, reflectance=0.8,
                   parallax="room"),
            mirror("east", (2.95, 1.5, 0.0), -90, "recursive", pair, reflectance=0.8,
                   parallax="room"),
            mirror("probe", (1.2, 1.4, -2.4), 10, "dynamic", probe, size=(1.6, 1.4)),
            # faces the camera from in front of everything that moves: its cube never changes
            mirror("still", (-1.2, 0.6, 2.0), -60, "dynamic", "once", size=(1.2, 0.9)),
        ],
    }  # fmt: skip


def _entity(name: str) -> int:
    return next(e for e, n in esper.get_component(Name) if n.value == name)


def run(tmp_path: Path, backend, pair: str, probe: str, frames: int) -> list[np.ndarray]:
    path = write_level(tmp_path, level(pair, probe), f"{pair}-{probe}.json")
    engine = Engine(backend, size=SIZE)
    shots = []
    try:
        engine.load(load_level(path))
        engine.set_view(EYE, TARGET, 60.0)
        for k in range(frames):
            engine.world.activate()
            if k == MOVE_OBJECT:
                e = _entity("crate")
                tf = esper.component_for_entity(e, Transform)
                tf.position[:] = tf.position + np.float32([0.6, 0.3, 0.2])
                esper.add_component(e, tf)
            if k in (MOVE_MIRROR, MOVE_AGAIN):
                e = _entity("probe")
                tf = esper.component_for_entity(e, Transform)
                tf.position[:] = tf.position + np.float32([-0.5, 0.0, 0.1])
                tf.rotation[:] = rotation_ypr([-15, 0, 0]) @ tf.rotation
                # in place: mirrors are read every frame (a new component would be a
                # structure change, which marks every mirror out of date)
            engine.step()
            shots.append(backend.read_frame()[..., :3].astype(np.int16))
        return shots
    finally:
        engine.close()


def _mirror_pixels(frames: list[np.ndarray]) -> np.ndarray:
    """Where the mirrors are: pixels that change over the run of ``always``."""
    stack = np.stack(frames)
    return (stack.max(axis=0) - stack.min(axis=0)).max(axis=-1) > 0


def assert_same_from(name: str, got: list[np.ndarray], want: list[np.ndarray], start: int) -> None:
    for k in range(start, len(got)):
        diff = np.abs(got[k] - want[k]).max(axis=-1)
        if diff.max() > 2:
            save_failure(f"{name}-{k}", got=got[k], want=want[k], diff=np.clip(diff * 20, 0, 255))
        assert diff.max() <= 2, f"{name}: frame {k}: {np.mean(diff > 2):.4f} of pixels differ by > 2"
    for k in range(start, len(got) - 1):  # no odd/even flicker where the reference stands still
        if np.abs(want[k + 1] - want[k]).max() == 0:
            assert np.abs(got[k + 1] - got[k]).max() <= 2, f"{name}: frames {k} and {k + 1} differ"


def test_auto_and_once_match_always_frame_by_frame_after_things_move(tmp_path, gl_backends):
    frames = FRAMES
    always = run(tmp_path, gl_backends(), "always", "always", frames)
    auto = run(tmp_path, gl_backends(), "auto", "auto", frames)
    changes = _mirror_pixels(always)
    assert changes.mean() > 0.03  # the moves and the bounces show in the mirrors
    # the moves show in the picture: before and after each differ
    assert np.abs(always[MOVE_OBJECT + 1] - always[MOVE_OBJECT - 1]).max() > 20
    assert np.abs(always[MOVE_MIRROR + 1] - always[MOVE_MIRROR - 1]).max() > 20
    assert np.abs(always[MOVE_AGAIN + 1] - always[MOVE_AGAIN - 1]).max() > 20
    assert_same_from("auto", auto, always, FROM)


@pytest.mark.slow
def test_budget_mirrors_settle_on_what_always_renders_after_things_move(tmp_path, gl_backends):
    always = run(tmp_path, gl_backends(), "always", "always", FRAMES)
    budget = run(tmp_path, gl_backends(), "budget", "budget", 150)
    settled = always[-1]
    assert np.abs(always[-2] - settled).max() == 0  # always itself stands still by then
    assert np.abs(budget[MOVE_AGAIN + 2] - settled).max() > 2  # the budget was behind
    assert_same_from("budget", budget, [settled] * len(budget), len(budget) - 10)


def test_a_recursive_pair_swaps_every_frame_so_each_frame_adds_a_bounce(tmp_path):
    """On the null backend: each frame a recursive mirror captures into the
    buffer the camera did not see last frame, which becomes the front the next
    frame samples; the pools alternate strictly, ``always`` every frame and
    ``auto`` for every frame it is unsettled. A swap skipped every other frame
    (the images above cannot see it: the reference shares the swap) fails here."""
    from engine.render.null_backend import NullBackend
    from tests.helpers import engine_for

    for update in ("always", "auto"):
        data = level(update, "always")
        data["mirrors"] = data["mirrors"][:2]  # the facing pair
        engine = engine_for(tmp_path, data, NullBackend(), size=SIZE)
        try:
            engine.set_view(EYE, TARGET, 60.0)
            written = []
            for _ in range(engine.render.settle_frames + 1):
                engine.step()
                capture = next(p for p in engine.backend.last if p.name == "capture:recursive")
                assert "cube:west:front" in capture.reads and "cube:east:front" in capture.reads
                assert [p.name for p in engine.backend.last][-1] == "swap:recursive"
                written.append(capture.target)
                assert engine.render.front == capture.target.split(":")[1], update
            assert all(a != b for a, b in zip(written, written[1:])), (update, written)
        finally:
            engine.close()


def _rippling(tmp_path: Path, backend, update: str, frames: int) -> list[np.ndarray]:
    """levels/examples/funhouse_bump.json on ``update``, seen from where two
    of its mirrors show the others' moving ripples."""
    data = json.loads((levels_dir() / "examples" / "funhouse_bump.json").read_text())
    for m in data["mirrors"]:
        m["update"] = update
    data.pop("$schema", None)
    engine = Engine(backend, size=SIZE)
    try:
        engine.load(load_level(write_level(tmp_path, data, f"bump-{update}.json")))
        engine.set_view((3.5, 1.6, 1.5), (-4.9, 1.5, -0.5), 60.0)
        return frames_rgb(engine, frames)
    finally:
        engine.close()


def test_auto_mirrors_showing_moving_ripples_match_always(tmp_path, gl_backends):
    """Nothing moves in funhouse_bump but two mirrors' ripples, which the
    other mirrors show: ``auto`` must keep capturing them as ``always`` does."""
    always = _rippling(tmp_path, gl_backends(), "always", 24)
    auto = _rippling(tmp_path, gl_backends(), "auto", 24)
    assert np.abs(always[-1] - always[8]).max() > 20  # the ripples move
    assert_same_from("auto-ripples", auto, always, 16)


@pytest.mark.parametrize("name", ["recursive_pair", "one_mirror"])
def test_a_walking_cameras_held_windows_give_the_picture_of_exact_ones(gl_backends, name):
    # A moving camera keeps capture windows made near where it is (planner.py,
    # cones.WINDOW_HOLD); they must hold every texel its mirrors sample, so each
    # frame is the picture that windows made afresh every frame give.
    path = levels_dir() / "examples" / f"{name}.json"
    shots, anchors = {}, set()
    for hold in (True, False):
        engine = Engine(gl_backends(), size=SIZE)
        try:
            engine.load(load_level(path))
            if not hold:
                engine.render.planner.window_hold = 0.0
            start = np.float32(engine.level.level.player.position) + np.float32([0, 1.6, 0])
            frames = []
            for k in range(16):  # walking a 1 m circle, looking about
                a = 0.07 * k
                eye = start + np.float32([np.sin(a), 0.0, 1.0 - np.cos(a)]) * 0.8
                yaw = 0.8 * np.sin(0.3 * k)
                engine.set_view(eye, eye + np.float32([np.sin(yaw), -0.1, -np.cos(yaw)]))
                engine.step()
                frames.append(engine.backend.read_frame()[..., :3].astype(np.int16))
                if hold and engine.render.planner._anchor is not None:
                    anchors.add(engine.render.planner._anchor[1].tobytes())
            shots[hold] = frames
        finally:
            engine.close()
    assert 1 < len(anchors) < 8  # windows made anew now and then, not every frame
    for k, (held, exact) in enumerate(zip(shots[True], shots[False], strict=True)):
        diff = np.abs(held - exact).max(axis=-1)
        if diff.max():
            save_failure(f"held-{name}-{k}", got=held, want=exact, diff=np.clip(diff * 20, 0, 255))
        assert diff.max() == 0, f"{name}: frame {k}: {np.mean(diff > 0):.4f} of pixels differ"


def _mirror_in_windows(tmp_path: Path, backend, update: str, away: bool) -> tuple[list, list, list]:
    """A flat dynamic mirror facing +Z, seen from its left (which reflects its
    right) while a crate on its left moves once at frame 3; then, settled, from
    its right (which reflects the crate). ``away``: the camera looks away from
    frame 4 to 20, so the mirror is not needed while it settles. The frames
    from the right, how much of the faces each frame's capture drew, and
    whether the mirror counted as captured again next frame (its captures cut
    to what is sampled, its cube read at level 0 only: FrameScene.every_frame)."""
    data = {
        "ambient": 0.5,
        "lights": [{"kind": "directional", "direction": [0.3, 1, 0.4], "intensity": 0.6}],
        "room": {"min": [-4, 0, -2], "max": [4, 3, 6], "texture": "builtin:grid"},
        "player": {"position": [0, 0, 30], "model": None},
        "entities": [{"name": "crate", "mesh": "builtin:box", "position": [-1.6, 0.9, 1.4],
                      "color": [0.9, 0.5, 0.1], "scale": 0.7}],
        "mirrors": [{"name": "probe", "position": [0, 1.5, -1.9], "rotation": [0, 0, 0],
                     "size": [2.0, 1.6], "reflection": "dynamic", "update": update,
                     "resolution": 64}],
    }  # fmt: skip
    engine = Engine(backend, size=SIZE)
    left, right = ((-2.5, 1.6, 2.0), (0.6, 1.4, -1.9)), ((2.5, 1.6, 2.0), (-0.6, 1.4, -1.9))
    shots, drawn, again = [], [], []
    try:
        engine.load(load_level(write_level(tmp_path, data, f"windows-{update}-{away}.json")))
        for k in range(30):
            engine.world.activate()
            if k == 3:
                e = _entity("crate")
                tf = esper.component_for_entity(e, Transform)
                tf.position[:] = tf.position + np.float32([0.0, 0.4, 0.9])
                esper.add_component(e, tf)  # (a static entity: its tables are made anew)
            if k >= 24:
                engine.set_view(*right, 60.0)
            elif away and k >= 4:
                engine.set_view(left[0], (-2.5, 1.6, 8.0), 60.0)  # the mirror behind it
            else:
                engine.set_view(*left, 60.0)
            engine.step()
            again.append(bool(engine.render.every_frame[0]))
            views = [p.data.views for p in engine.render.report.passes if p.name.startswith("capture")]
            drawn.append(sum(float(((v.rect[:, 2] - v.rect[:, 0]) * (v.rect[:, 3] - v.rect[:, 1])).sum())
                             for v in views))  # fmt: skip
            if k >= 24:
                shots.append(backend.read_frame()[..., :3].astype(np.int16))
        return shots, drawn, again
    finally:
        engine.close()


@pytest.mark.parametrize("away", [False, True])
def test_a_settling_auto_mirror_is_captured_in_windows_then_whole(tmp_path, gl_backends, away):
    """While it settles an auto mirror is captured again every frame, so, as an
    always one, only in the windows that are sampled; then it must hold every
    direction again: seen after settling from where it reflects what moved, it
    shows what an always mirror shows. Its last frame of settling captures it
    whole, or, when nobody saw it then (``away``), its next capture does."""
    always, _, every = _mirror_in_windows(tmp_path, gl_backends(), "always", away)
    auto, drawn, again = _mirror_in_windows(tmp_path, gl_backends(), "auto", away)
    assert all(every)  # an always mirror: captured again every frame
    assert again[1:15] == [True] * 14 and not any(again[15:])  # auto: while it settles
    whole = drawn[0]  # the first capture: the whole front of the cube (3.5 faces)
    assert whole > 3.0
    assert 0 < max(drawn[1:4]) < 0.1 * whole  # settling, the camera still: its windows
    last = 24 if away else 15  # settled at frame 15 (a move at 3 + 12 frames)
    assert drawn[last] == pytest.approx(whole)  # then whole again
    assert max(drawn[16:24]) == 0  # settled, nothing moving: nothing captured
    for k, (got, want) in enumerate(zip(auto, always, strict=True)):
        diff = np.abs(got - want).max(axis=-1)
        if diff.max() > 2:
            save_failure(f"auto-windows-{away}-{k}", got=got, want=want, diff=np.clip(diff * 20, 0, 255))
        assert diff.max() <= 2, f"frame {24 + k}: {np.mean(diff > 2):.4f} of pixels differ"
