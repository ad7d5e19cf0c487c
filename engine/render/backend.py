"""The backend protocol: what executes a compiled render graph.

Two implementations: :class:`engine.gl.backend.GLBackend` (moderngl, the only
module importing it) and :class:`engine.render.null_backend.NullBackend`, which
records what would be drawn so systems are tested without OpenGL.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from engine.render.frame import FrameScene
from engine.render.graph import RenderPass
from engine.render.quality import Quality
from engine.resources import Resources


@dataclass
class FrameStats:
    scene_passes: int = 0
    views: int = 0  # cameras rendered (a layered pass renders several)
    faces: int = 0  # cube faces (and planar layers) rendered into, the main view excluded
    draw_calls: int = 0
    instances: int = 0
    pass_gpu_ms: dict[str, float] = field(default_factory=dict)


class Backend(Protocol):
    name: str
    stats: FrameStats
    quality: Quality  # resolved for this renderer (filtering, cube sizes)

    def begin_frame(self, scene: FrameScene, resources: Resources) -> None: ...

    def execute(self, render_pass: RenderPass, scene: FrameScene) -> None: ...

    def end_frame(self) -> None: ...

    def read_frame(self) -> np.ndarray:
        """The last frame as (H, W, 4) uint8, top row first."""
        ...

    def memory_report(self) -> dict[str, int]:
        """Bytes of GPU memory per resource group (cube pools, planar, frame)."""
        ...

    def release(self) -> None: ...
