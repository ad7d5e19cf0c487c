"""The null backend: what every test without OpenGL reads (each pass's target,
draws, views, mirrors and the frame's counts), recorded as the GL backend
would execute it."""

from __future__ import annotations

import numpy as np

from engine.render.backend import FrameStats
from engine.render.frame import (
    DrawList,
    FrameScene,
    LightTable,
    MirrorTable,
    ObjectTable,
    ScenePassData,
    Source,
    SwapData,
    Target,
    Views,
)
from engine.render.graph import RenderPass
from engine.render.null_backend import NullBackend
from engine.resources import Resources


def _scene() -> FrameScene:
    objects = ObjectTable.empty()
    objects.entity = np.array([11, 12, 13], np.int64)
    z = np.zeros((1, 3), np.float32)
    mirrors = MirrorTable(
        entity=np.array([21]), names=["west"], center=z, normal=z, right=z, up=z,
        half_size=np.ones((1, 2), np.float32), kind=np.full(1, 2, np.int32),
        slot=np.zeros(1, np.int32), resolution=np.full(1, 256, np.int32), box_center=z,
        box_rotation=np.eye(3, dtype=np.float32)[None], box_half=z,
        box_enabled=np.zeros(1, bool), bump=np.zeros((1, 4), np.float32),
        tint=np.ones((1, 4), np.float32), update=["always"],
    )  # fmt: skip
    return FrameScene(objects, mirrors, LightTable(), ["cube", "sphere"], [], None, ".",
                      np.zeros(4, np.float32), 0.0, (7, 5))  # fmt: skip


def _views(layers: list[int]) -> Views:
    n = len(layers)
    eye4 = np.tile(np.eye(4, dtype=np.float32), (n, 1, 1))
    return Views(eye4, eye4 * 2, np.zeros((n, 3), np.float32), np.array(layers, np.int32),
                 np.full(n, -1, np.int32), np.full(n, -1, np.int64), np.zeros((n, 4), np.float32))  # fmt: skip


def _pass(name: str, target: Target, layers: list[int], instances, commands, mirrors=(),
          per_object: bool = False) -> RenderPass:  # fmt: skip
    draws = DrawList(np.array(instances, np.int32).reshape(-1, 2),
                     np.array(commands, np.int32).reshape(-1, 4),
                     np.array(mirrors, np.int32).reshape(-1, 3))  # fmt: skip
    data = ScenePassData(target, _views(layers), draws, per_object_draws=per_object)
    return RenderPass(name, "scene", ("a",), ("b",), data)


def test_each_pass_is_recorded_with_its_target_draws_and_mirrors():
    backend, scene = NullBackend((7, 5)), _scene()
    backend.begin_frame(scene, Resources())
    # rows 0 and 1 of "cube" (whole), row 2 of "sphere": 12 indices of its clusters
    backend.execute(_pass("capture", Target("cubes", "rec0"), [3, 9], [[0, 0], [1, 1], [2, 0]],
                          [[0, 2, 0, -1], [1, 1, 30, 12]], [[0, 1, Source.REC1]]), scene)  # fmt: skip
    backend.execute(_pass("planar", Target("planar"), [0], [[2, 0]], [[1, 1, 0, 0]]), scene)
    backend.execute(_pass("main", Target("frame"), [0], [], []), scene)
    backend.execute(RenderPass("swap", "swap", (), ("rec0",), SwapData("rec1")), scene)
    capture, planar, main, swap = backend.last
    assert [r.target for r in backend.last] == ["cubes:rec0", "planar", "frame", ""]
    assert (capture.name, capture.kind) == ("capture", "scene")
    assert (capture.reads, capture.writes) == (("a",), ("b",))
    assert capture.layers == [3, 9] and capture.mirrors == [("west", 1)]
    assert [d.mesh for d in capture.draws] == ["cube", "sphere"]
    assert [d.entities.tolist() for d in capture.draws] == [[11, 12], [13]]
    assert [d.views.tolist() for d in capture.draws] == [[0, 1], [0]]
    got = [d.triangles for d in capture.draws + planar.draws]
    assert got == [-1, 4, 0] and all(type(t) is int for t in got)  # -1: the whole mesh
    assert np.array_equal(capture.view_proj, np.tile(np.eye(4) * 2, (2, 1, 1)))
    assert main.draws == [] and swap.draws == [] and swap.view_proj is None
    # 2 cube faces and a planar layer (the main view is no face); one multi-draw a
    # pass that has draws, one more for its mirrors
    assert backend.stats == FrameStats(scene_passes=3, views=4, faces=3, draw_calls=3, instances=4)


def test_one_draw_per_object_for_the_naive_method_and_counts_start_each_frame():
    backend, scene = NullBackend((7, 5)), _scene()
    assert backend.stats == FrameStats() and backend.last == []  # before any frame
    backend.begin_frame(scene, Resources())
    backend.execute(_pass("naive", Target("cubes", "dynamic", face=2), [2],
                          [[0, 0], [1, 0], [2, 0]], [[0, 2, 0, -1], [1, 1, 0, -1]], per_object=True),
                    scene)  # fmt: skip
    assert backend.last[0].target == "cubes:dynamic"
    assert backend.stats == FrameStats(scene_passes=1, views=1, faces=1, draw_calls=3, instances=3)
    backend.begin_frame(scene, Resources())
    assert backend.stats == FrameStats() and backend.last == []


def test_the_last_8_frames_are_kept_and_the_frame_read_is_black():
    backend, scene = NullBackend((7, 5)), _scene()
    for i in range(20):
        backend.begin_frame(scene, Resources())
        backend.execute(RenderPass(f"p{i}", "swap"), scene)
    assert [f[0].name for f in backend.frames] == [f"p{i}" for i in range(12, 20)]
    frame = backend.read_frame()
    assert frame.shape == (5, 7, 4) and frame.dtype == np.uint8 and not frame.any()
    assert (backend.quality.name, backend.quality.renderer) == ("high", "")  # auto: no renderer
    backend.release()
    assert backend.last == []
