"""ECS components: plain dataclasses holding data only (no GL handles, no logic).

Systems read and write these; the render system turns them into numpy tables
once a frame. Angles are degrees and rotations are 3x3 matrices so that spins
about any axis accumulate without Euler-angle drift.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from engine.level.schema import DEFAULT_CAPTURE_BUDGET_MS

VIEW_NEAR, VIEW_FAR = 0.05, 100.0
"""The clip planes of a view camera (the player's, a fixed camera, --eye); the
captures' own are ``engine.render.frame.CAPTURE_NEAR`` and ``CAPTURE_FAR``."""


def _vec(*v: float) -> np.ndarray:
    return np.array(v, dtype=np.float32)


@dataclass
class Name:
    value: str


@dataclass
class Transform:
    position: np.ndarray = field(default_factory=lambda: _vec(0, 0, 0))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3, dtype=np.float32))
    scale: np.ndarray = field(default_factory=lambda: _vec(1, 1, 1))


@dataclass
class Mesh:
    """Which mesh to draw: a ``builtin:NAME`` or a resolved model file path."""

    ref: str


@dataclass
class Material:
    color: np.ndarray = field(default_factory=lambda: _vec(0.8, 0.8, 0.8))
    texture: str | None = None  # builtin:NAME or a resolved image path
    specular: float = 0.2
    shininess: float = 32.0
    uv_scale: float = 1.0


@dataclass
class Player:
    """The walking player: look angles and movement tuning."""

    yaw: float = 0.0
    pitch: float = 0.0
    eye_height: float = 1.7
    speed: float = 3.0
    run_multiplier: float = 2.0
    radius: float = 0.3
    look_sensitivity: float = 0.15  # degrees per mouse count


@dataclass
class Intent:
    """What the player wants this frame, produced by the input system.

    ``move`` is (strafe right, forward) in [-1, 1]; ``look`` is (yaw, pitch)
    degrees to add; movement consumes and clears it.
    """

    move: np.ndarray = field(default_factory=lambda: _vec(0, 0))
    look: np.ndarray = field(default_factory=lambda: _vec(0, 0))
    run: bool = False


@dataclass
class Camera:
    """A camera; with ``follow`` set it sits at that player's eyes."""

    fov_y: float = 60.0
    near: float = VIEW_NEAR
    far: float = VIEW_FAR
    follow: int | None = None
    position: np.ndarray = field(default_factory=lambda: _vec(0, 1.7, 0))
    target: np.ndarray | None = None  # look-at target (render --eye/--target)


@dataclass
class PlayerModel:
    """Marks the body of a player: drawn everywhere but in that player's own view."""

    player: int


@dataclass
class ParallaxBox:
    """An oriented box for parallax correction (an AABB has identity rotation)."""

    center: np.ndarray
    half_size: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3, dtype=np.float32))


@dataclass
class Bump:
    amplitude: float = 0.0
    frequency: tuple[float, float] = (0.0, 0.0)
    speed: float = 0.0


Reflection = Literal["static", "dynamic", "recursive", "planar"]
UpdateMode = Literal["always", "once", "auto", "budget"]  # engine.render.frame.Update (a test checks)
REFLECTIONS: tuple[Reflection, ...] = ("static", "dynamic", "recursive", "planar")


@dataclass
class Mirror:
    """A mirror: its surface (``shape``) covers ``size`` in its local XY plane and
    faces +Z; the cube is captured at the local origin."""

    size: tuple[float, float] = (2.0, 3.0)
    reflection: Reflection = "dynamic"
    resolution: int = 256
    parallax: ParallaxBox | None = None
    # "none", "room", "box" or "depth" (the room box, refined by the capture's
    # depths: dynamic and recursive mirrors only); kept for saving / toggling
    parallax_mode: str = "none"
    bump: Bump | None = None
    bump_enabled: bool = True
    update: UpdateMode = "always"
    tint: np.ndarray = field(default_factory=lambda: _vec(1, 1, 1))
    reflectance: float = 0.9
    # The surface (engine/shapes.py): "flat", "cylinder", "sphere", "ball" or "mesh";
    # curvature (1/m, > 0 convex) and axis bend cylinders and spheres.
    shape: str = "flat"
    curvature: float = 0.0
    axis: str = "vertical"
    mesh: str | None = None  # a mesh mirror's builtin:NAME or resolved model path
    mesh_scale: np.ndarray = field(default_factory=lambda: _vec(1, 1, 1))
    # A mesh mirror's half extents (x, y) and bounding radius, read from the mesh at load
    mesh_extent: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class Collider:
    """Axis-aligned solid box (world half extents about the Transform position)."""

    half_extents: np.ndarray = field(default_factory=lambda: _vec(0.5, 0.5, 0.5))
    offset: np.ndarray = field(default_factory=lambda: _vec(0, 0, 0))


@dataclass
class Spin:
    axis: np.ndarray = field(default_factory=lambda: _vec(0, 1, 0))
    speed: float = 45.0  # degrees per second


@dataclass
class RoomBounds:
    """The room box, seen from inside; solid to the player."""

    min: np.ndarray
    max: np.ndarray
    # The walls' plain colours when the entity's mesh is the level's room box
    # (engine/assets/primitives.py room_box), (6, 3) in room_faces() order: then
    # a depth mirror shades the wall where its capture did not see it (the
    # fill, shaders/room.glsl). None: some other mesh; the fill guesses.
    colors: np.ndarray | None = None
    ceiling: bool = True  # False: open to the sky above


@dataclass
class Light:
    kind: Literal["directional", "point"]
    vector: np.ndarray  # direction toward the light, or position
    color: np.ndarray = field(default_factory=lambda: _vec(1, 1, 1))
    intensity: float = 1.0
    range: float = 20.0


@dataclass
class Environment:
    """Scene-wide settings (one per world)."""

    ambient: float = 0.3
    sky: str | None = None  # builtin:NAME or a resolved folder
    clear_color: np.ndarray = field(default_factory=lambda: _vec(0.05, 0.05, 0.08))
    time: float = 0.0
    base_dir: str = "."
    capture_budget_ms: float = DEFAULT_CAPTURE_BUDGET_MS  # a frame's, for "budget" mirrors


@dataclass
class Moving:
    """Marker: this entity's Transform changes every frame (re-read it)."""
