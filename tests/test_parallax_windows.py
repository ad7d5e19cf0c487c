"""Box-parallax mirrors re-captured every frame render only what their viewers sample.

The windows come from where the viewers' reflected rays leave the parallax box
(engine/render/cones.py, ``box_face_cones``); the image must be the one the
naive method (every face whole) renders, frame after frame, while the camera
walks and turns.
"""

from __future__ import annotations

import numpy as np
import pytest

from engine.app import Engine
from engine.level.loader import load_level
from engine.paths import levels_dir
from engine.render.null_backend import NullBackend
from tests.conftest import save_failure

SHOWCASE = levels_dir() / "showcase.json"
FUNHOUSE = levels_dir() / "examples" / "funhouse_bump.json"
SIZE = (240, 135)


def _walk(f: int) -> tuple[np.ndarray, np.ndarray]:
    """A camera walking across the showcase room and turning (frame ``f``)."""
    yaw = np.radians(70) * np.sin(f * 0.8)
    eye = np.float32([2.5 * np.sin(f * 0.6), 1.6, 3.5 - 0.5 * f])
    return eye, eye + np.float32([np.sin(yaw), -0.05, -np.cos(yaw)])


def _room_parallax(loaded):
    """The showcase with every depth mirror on the room box (what is windowed)."""
    from dataclasses import replace

    mirrors = [m.model_copy(update={"parallax": "room"}) if m.parallax == "depth" else m
               for m in loaded.level.mirrors]  # fmt: skip
    return replace(loaded, level=loaded.level.model_copy(update={"mirrors": mirrors}))


def test_box_parallax_mirrors_render_fewer_faces_than_whole_hemispheres():
    engine = Engine(NullBackend(SIZE), size=SIZE)
    try:
        engine.load(_room_parallax(load_level(SHOWCASE)))
        engine.step()
        capture = [p for p in engine.backend.last if p.name == "capture:recursive"]
        # The two recursive room-parallax mirrors: windows, not whole front faces.
        assert capture and capture[0].cones is not None
        windows = capture[0].rects
        area = np.prod(np.clip(windows[:, 2:] - windows[:, :2], 0, 1), axis=1).sum()
        assert area < 2 * 5 - 0.5  # five whole front faces each, without windows
    finally:
        engine.close()


@pytest.mark.parametrize("level", ["showcase", "funhouse_bump"])  # (bumped: hemispheres)
def test_box_parallax_windows_render_what_naive_renders_while_the_camera_moves(gl_context, level):
    frames = 8
    from engine.gl.backend import GLBackend

    shots = {}
    for method in ("naive", "default"):
        backend = GLBackend(gl_context)
        engine = Engine(backend, size=SIZE, method=method)
        try:
            engine.load(_room_parallax(load_level(SHOWCASE)) if level == "showcase" else load_level(FUNHOUSE))
            shots[method] = []
            for f in range(frames):
                engine.set_view(*_walk(f))
                engine.step()
                shots[method].append(backend.read_frame()[..., :3].astype(np.int16))
        finally:
            engine.close()
            backend.release()
    for f, (a, b) in enumerate(zip(shots["naive"], shots["default"])):
        diff = np.abs(a - b).max(axis=-1)
        if diff.max() > 2:
            save_failure(f"box-windows-{level}-{f}", naive=a, default=b)
        assert diff.max() <= 2, f"frame {f}: {np.mean(diff > 2):.4f} of the pixels differ"
