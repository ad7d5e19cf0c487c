"""The engine's top level: a world built from a level, its systems, one step.

Used alike by the window, the headless ``render`` command, the figures and
the tests, so they all show the same image for the same camera.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import esper
import numpy as np

from engine.components import VIEW_FAR, VIEW_NEAR, Camera, Player, Transform
from engine.ecs.world import World
from engine.input import InputState
from engine.level.builder import Spawned, build_level
from engine.level.loader import LoadedLevel
from engine.math3d import look_at, perspective
from engine.render.backend import Backend
from engine.render.planner import ViewCamera
from engine.resources import Resources
from engine.systems.animation import AnimationSystem
from engine.systems.input import InputSystem
from engine.systems.movement import MovementSystem
from engine.systems.render import RenderSystem

STEP = 1.0 / 60.0


@dataclass
class Engine:
    """A running level: world, systems and backend."""

    backend: Backend
    size: tuple[int, int] = (1280, 720)
    method: str = "default"
    world: World = field(default_factory=World)
    input: InputState = field(default_factory=InputState)
    level: LoadedLevel | None = None
    spawned: Spawned = field(default_factory=Spawned)

    def __post_init__(self) -> None:
        self.resources = Resources()
        self.render = RenderSystem(self.backend, self.resources, self.size, self.method)
        self.world.activate()
        esper.add_processor(InputSystem(self.input), priority=40)
        esper.add_processor(MovementSystem(), priority=30)
        esper.add_processor(AnimationSystem(), priority=20)
        esper.add_processor(self.render, priority=0)

    def load(self, loaded: LoadedLevel) -> None:
        """Replace the world's contents with a level."""
        self.world.activate()
        esper.clear_database()
        self.resources.base_dir = loaded.base_dir
        self.level = loaded
        self.spawned = build_level(loaded, self.resources)

    def reload(self, loaded: LoadedLevel) -> None:
        """Load a new version of the level, keeping where the player stands and looks.

        A version that fails to build brings the last one back before the error
        goes up: a hot reload must never leave a half-built world running.
        """
        self.world.activate()
        keep = None
        for _, (p, t) in esper.get_components(Player, Transform):
            keep = (t.position.copy(), p.yaw, p.pitch)
        self.resources.cache.clear()
        old = self.level
        try:
            self.load(loaded)
        except Exception:
            if old is None:
                raise
            self.resources.cache.clear()
            self.load(old)  # it was built before: it builds again
            raise
        finally:
            self.world.activate()
            if keep is not None:
                for _, (p, t) in esper.get_components(Player, Transform):
                    t.position[:], p.yaw, p.pitch = keep

    def step(self, dt: float = STEP) -> None:
        """One frame: input, movement, animation, render."""
        self.world.activate()
        esper.process(dt)
        self.input.end_frame()

    def set_view(self, eye, target, fov_y: float = 60.0) -> None:
        """Render from a fixed camera instead of the player's eyes."""
        w, h = self.size
        eye = np.float32(eye)
        self.render.camera_override = ViewCamera(
            look_at(eye, np.float32(target)), perspective(fov_y, w / h, VIEW_NEAR, VIEW_FAR), eye
        )

    def set_fov(self, fov_y: float) -> None:
        self.world.activate()
        for _, cam in esper.get_component(Camera):
            cam.fov_y = fov_y

    def resize(self, size: tuple[int, int]) -> None:
        self.size = size
        self.render.size = size

    def player_transform(self) -> Transform | None:
        self.world.activate()
        for _, (_, t) in esper.get_components(Player, Transform):
            return t
        return None

    def close(self) -> None:
        self.world.close()
