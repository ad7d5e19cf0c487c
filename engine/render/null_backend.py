"""A backend that draws nothing and records everything it was asked to draw."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.render.backend import FrameStats
from engine.render.frame import FrameScene, ScenePassData
from engine.render.graph import RenderPass
from engine.render.quality import choose as choose_quality
from engine.resources import Resources


@dataclass
class DrawRecord:
    mesh: str
    entities: np.ndarray  # entity ids, one per instance
    views: np.ndarray  # the view of each instance
    triangles: int = -1  # triangles per instance: a run of the mesh's clusters; -1: all


@dataclass
class PassRecord:
    name: str
    kind: str
    target: str
    reads: tuple[str, ...]
    writes: tuple[str, ...]
    view_proj: np.ndarray | None = None
    layers: list[int] = field(default_factory=list)
    cones: np.ndarray | None = None  # (V,4,4) each view's window planes (planner.py)
    rects: np.ndarray | None = None  # (V,4) the same windows as rectangles of the target
    draws: list[DrawRecord] = field(default_factory=list)
    mirrors: list[tuple[str, int]] = field(default_factory=list)  # (mirror name, view)


class NullBackend:
    name = "null"

    def __init__(self, size: tuple[int, int] = (320, 180), quality: str = "auto") -> None:
        self.size = size
        self.quality = choose_quality(quality, "")  # no renderer: auto is high
        self.frames: list[list[PassRecord]] = []
        self.stats = FrameStats()

    @property
    def last(self) -> list[PassRecord]:
        return self.frames[-1] if self.frames else []

    def begin_frame(self, scene: FrameScene, resources: Resources) -> None:
        self.frames.append([])
        self.frames = self.frames[-8:]  # keep memory flat on long runs
        self.stats = FrameStats()

    def execute(self, render_pass: RenderPass, scene: FrameScene) -> None:
        rec = PassRecord(
            render_pass.name, render_pass.kind, "", render_pass.reads, render_pass.writes
        )
        data = render_pass.data
        if isinstance(data, ScenePassData):
            t = data.target
            rec.target = t.kind if t.kind != "cubes" else f"cubes:{t.pool}"
            rec.view_proj = data.views.view_proj
            rec.layers = data.views.layer.tolist()
            rec.cones = data.views.cone
            rec.rects = data.views.rect
            inst, start = data.draws.instances, 0
            for mesh_id, count, _, indices in data.draws.commands:
                part = inst[start : start + count]
                start += count
                entities = scene.objects.entity[part[:, 0]]
                triangles = int(indices) // 3 if indices >= 0 else -1
                rec.draws.append(DrawRecord(scene.meshes[mesh_id], entities, part[:, 1], triangles))
            rec.mirrors = [(scene.mirrors.names[m], v) for m, v, _ in data.draws.mirrors]
            self.stats.scene_passes += 1
            self.stats.views += len(data.views)
            if t.kind != "frame":
                self.stats.faces += len(np.unique(data.views.layer))
            # As the GL backend: one draw per instance (naive) or one multi-draw.
            n_draws = len(inst) if data.per_object_draws else int(len(data.draws.commands) > 0)
            self.stats.draw_calls += n_draws + (1 if len(data.draws.mirrors) else 0)
            self.stats.instances += len(inst)
        self.frames[-1].append(rec)

    def end_frame(self) -> None:
        pass

    def read_frame(self) -> np.ndarray:
        w, h = self.size
        return np.zeros((h, w, 4), np.uint8)

    def memory_report(self) -> dict[str, int]:
        return {}

    def release(self) -> None:
        self.frames.clear()
