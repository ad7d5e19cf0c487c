"""What one frame draws, as numpy tables: the contract between planner and backends.

The render system fills a :class:`FrameScene` from the ECS; the planner adds
:class:`ScenePassData` per pass; a backend executes them. Nothing here knows
about OpenGL, so the null backend and the tests use the same data.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum, IntEnum
from functools import cached_property
from typing import Any

import numpy as np


class MirrorKind(IntEnum):
    """A mirror's ``reflection`` as the tables and shaders code it (``MirrorTable.kind``)."""

    STATIC = 0
    DYNAMIC = 1
    RECURSIVE = 2
    PLANAR = 3


class Source(IntEnum):
    """What a mirror samples in a pass: one mirror program each (shaders get
    ``SOURCE_*`` #defines from here, engine/gl/shaders.py)."""

    SKY = 0
    DYNAMIC = 1
    REC0 = 2
    REC1 = 3
    PLANAR = 4


class Update(str, Enum):
    """A mirror's ``update`` policy (``MirrorTable.update``, a level's ``update``):
    the one owner of the modes. Which mirrors a frame captures is decided by
    ``RenderSystem.capture_mask`` with the predicates below."""

    ALWAYS = "always"  # captured every frame someone sees it
    ONCE = "once"  # captured once, at load (again only if its pool is reallocated)
    AUTO = "auto"  # captured while what it shows moves or settles
    BUDGET = "budget"  # a candidate every frame; its faces chosen by the capture budget


UPDATE_MODES = tuple(u.value for u in Update)  # as a level spells them


def update_is(mirrors: MirrorTable, mode: Update) -> np.ndarray:
    """(M,) bool: the mirrors whose ``update`` is ``mode``."""
    return np.array([u == mode for u in mirrors.update], bool)


def captures_every_frame(mirrors: MirrorTable) -> np.ndarray:
    """(M,) bool: ``update: "always"``, whole cubes re-captured every frame
    someone sees them (so a capture may be clipped to this frame's viewers)."""
    return update_is(mirrors, Update.ALWAYS)


def on_budget(mirrors: MirrorTable) -> np.ndarray:
    """(M,) bool: ``update: "budget"``, whose faces the capture budget chooses."""
    return update_is(mirrors, Update.BUDGET)


KIND_CODES = {k.name.lower(): k for k in MirrorKind}  # a level's ``reflection`` -> its code
CUBE_KINDS = (MirrorKind.DYNAMIC, MirrorKind.RECURSIVE)  # the kinds captured into cubes
CUBE_KIND_NAMES = tuple(k.name.lower() for k in CUBE_KINDS)
POOL_SOURCE = {"dynamic": Source.DYNAMIC, "rec0": Source.REC0, "rec1": Source.REC1}
# Every capture's projection (the depth march turns its depths back into metres with these).
CAPTURE_NEAR, CAPTURE_FAR = 0.05, 100.0
NO_PLANE = np.array([0, 0, 0, 1], np.float32)  # a clip plane every point passes
FULL_RECT = np.array([0, 0, 1, 1], np.float32)  # a view's whole target


@dataclass(eq=False)
class ObjectTable:
    """Every drawable entity; row order is stable while the world's structure is."""

    entity: np.ndarray  # (N,) int64
    mesh: np.ndarray  # (N,) int32 index into the frame's mesh list
    model: np.ndarray  # (N,4,4) float32
    normal: np.ndarray  # (N,3,3) float32
    color: np.ndarray  # (N,4) float32
    material: np.ndarray  # (N,4) float32: specular, shininess, texture layer (-1 none), uv scale
    sphere: np.ndarray  # (N,4) float32 world bounding sphere
    hidden_for: np.ndarray  # (N,) int64: player entity whose own view omits it, or -1

    def __len__(self) -> int:
        return len(self.entity)

    @staticmethod
    def empty() -> ObjectTable:
        z = np.zeros
        return ObjectTable(
            z(0, np.int64), z(0, np.int32), z((0, 4, 4), np.float32), z((0, 3, 3), np.float32),
            z((0, 4), np.float32), z((0, 4), np.float32), z((0, 4), np.float32), z(0, np.int64),
        )  # fmt: skip


_FILLED: Any = None  # a field default that __post_init__ fills in


@dataclass(eq=False)
class MirrorTable:
    """Every mirror, one row each (vectorised visibility and shader upload)."""

    entity: np.ndarray  # (M,) int64
    names: list[str]
    center: np.ndarray  # (M,3)
    normal: np.ndarray  # (M,3) front-face normal
    right: np.ndarray  # (M,3) unit, along the width
    up: np.ndarray  # (M,3) unit, along the height
    half_size: np.ndarray  # (M,2)
    kind: np.ndarray  # (M,) int32 MirrorKind
    slot: np.ndarray  # (M,) int32 layer in its cube pool (or planar layer), -1 none
    resolution: np.ndarray  # (M,) int32
    box_center: np.ndarray  # (M,3)
    box_rotation: np.ndarray  # (M,3,3) box axes as columns
    box_half: np.ndarray  # (M,3)
    box_enabled: np.ndarray  # (M,) bool
    bump: np.ndarray  # (M,4): amplitude, freq x, freq y, phase (radians)
    tint: np.ndarray  # (M,4): rgb tint, reflectance
    update: list[str]
    # These default to None, which __post_init__ replaces with per-row defaults; so
    # they are typed as what every reader sees (_FILLED: an untyped None default).
    # (M,) bool: depth parallax (march the capture's depths; the box is the fallback)
    depth: np.ndarray = _FILLED
    # The surface (engine/shapes.py): (M,) int32 SHAPE_CODES as drawn (0 flat);
    # (M,) float32 the largest angle of its normals from ``normal`` (radians; pi:
    # every way); (M,) float32 a radius about ``center`` holding the surface; and
    # per mirror the key of its mesh ("" for the flat quad).
    shape: np.ndarray = _FILLED
    spread: np.ndarray = _FILLED
    bound: np.ndarray = _FILLED
    geometry: list[str] = _FILLED

    def __post_init__(self) -> None:
        m = len(self.entity)
        if self.depth is None:
            self.depth = np.zeros(m, bool)
        if self.shape is None:
            self.shape = np.zeros(m, np.int32)
        if self.spread is None:
            self.spread = np.zeros(m, np.float32)
        if self.bound is None:
            self.bound = np.zeros(m, np.float32)
        if self.geometry is None:
            self.geometry = [""] * m

    def __len__(self) -> int:
        return len(self.entity)

    def row(self, entity: int) -> int:
        return int(np.flatnonzero(self.entity == entity)[0])

    def plan_key(self) -> bytes:
        """Everything about the mirrors a frame's plan depends on, as bytes: the
        planner's, the mirror facts' and the backend's programs' key.

        Not a bump's phase (``bump[:, 3]``, animated every frame) nor the tint:
        the mirror shader reads them from the table, which is packed afresh each
        frame, and no pass's views or draws depend on them."""
        arrays = (self.center, self.normal, self.right, self.up, self.half_size, self.kind,
                  self.slot, self.resolution, self.bump[:, :3], self.box_enabled,
                  self.box_center, self.box_half, self.box_rotation, self.entity, self.depth,
                  self.shape, self.spread, self.bound)  # fmt: skip
        text = "|".join(self.update) + "|" + "|".join(self.names) + "|" + "|".join(self.geometry)
        return b"".join(np.ascontiguousarray(a).tobytes() for a in arrays) + text.encode()

    @property
    def sphere_radius(self) -> np.ndarray:
        """(M,) a bounding radius about the centre (the rectangle's, or the curved
        surface's, which may leave its plane)."""
        return np.maximum(np.linalg.norm(self.half_size, axis=1), self.bound)

    @property
    def facing_slack(self) -> np.ndarray:
        """(M,) sine of how far behind its plane a direction may be and still meet
        the surface's front (0 flat, 1 a ball): the facing tests' slack."""
        return np.sin(np.minimum(self.spread, np.pi / 2)).astype(np.float32)


@dataclass
class LightTable:
    ambient: float = 0.3
    # (L,4) rows: xyz = direction toward the light or position, w = 0 directional / 1 point
    vectors: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))
    colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))  # rgb*I, range


@dataclass(eq=False)
class RoomShade:
    """The level's room box as the scene draws it, for the depth mirrors' fill:
    where a capture did not see the wall a reflected ray meets, the mirror
    shades that wall itself (shaders/room.glsl) instead of guessing from texels."""

    min: np.ndarray  # (3,)
    max: np.ndarray  # (3,)
    colors: np.ndarray  # (6,3) the walls' colours times the room's, room_faces() order
    material: np.ndarray  # (4,) specular, shininess, texture layer (-1 none), uv scale
    ceiling: bool = True  # False: rays out of its top see the sky


@dataclass(eq=False)
class FrameScene:
    """Everything a backend needs for one frame, besides the passes."""

    objects: ObjectTable
    mirrors: MirrorTable
    lights: LightTable
    meshes: list[str]  # mesh refs, indexed by ObjectTable.mesh
    textures: list[str]  # texture refs, indexed by the material's layer
    sky: str | None
    base_dir: str
    clear_color: np.ndarray
    time: float
    size: tuple[int, int]
    # Cube pools: "dynamic" (one cube per mirror), "rec0" and "rec1" (the two
    # buffers of recursive mirrors; which is front flips at each swap), and the
    # "planar" 2-D array. Resolution and capacity (layers) per pool.
    pool_resolution: dict[str, int] = field(default_factory=dict)
    pool_capacity: dict[str, int] = field(default_factory=dict)
    objects_changed: bool = True  # False: same table as last frame, no row moved
    # Per mesh (indexed like ``meshes``): its triangle clusters (assets/clusters.py),
    # culled per view by the default method; empty: whole meshes only.
    clusters: list = field(default_factory=list)
    room: RoomShade | None = None  # the level's room box, if it has one (the fill)
    # (M,) the mirrors captured again next frame (RenderSystem.capture_mask: "always"
    # ones, "auto" ones still settling); None: the "always" ones. Their captures are
    # cut to what is sampled now, and they read only level 0 of their cubes
    # (cones.cone_eligible).
    every_frame: np.ndarray | None = None

    @cached_property
    def mirrors_key(self) -> bytes:
        """``mirrors.plan_key()``, once a frame: the planner, the mirror facts
        and the backend's programs each key on it."""
        return self.mirrors.plan_key()


@dataclass(eq=False)
class Views:
    """The cameras of one pass: one per layer it renders."""

    view: np.ndarray  # (V,4,4)
    proj: np.ndarray  # (V,4,4)
    eye: np.ndarray  # (V,3)
    layer: np.ndarray  # (V,) int32: gl_Layer of the target
    exclude_mirror: np.ndarray  # (V,) int32 mirror row not drawn (its own capture), -1
    hide_for: np.ndarray  # (V,) int64 player whose body is omitted, -1
    clip: np.ndarray  # (V,4) plane; points with dot(p, xyz) + w < 0 are clipped
    # (V,4,4) four planes through the eye bounding what the view may draw (the
    # part of a cube face someone samples, cones.py), for culling on the CPU;
    # (0, 0, 0, 1) planes cut nothing. The GPU cuts by ``rect``, the same
    # window: give both, or neither.
    cone: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 4), np.float32))
    # (V,4) x0, y0, x1, y1 in 0..1 of the target: the rectangle the view renders
    # (a scissor, or in a layered pass clip distances, on the GPU: the window
    # of ``cone`` in the view's clip space); the rest of its layer keeps what it held.
    rect: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))
    # The views these were picked from and which (planner.subset), if so: a
    # backend packs them by picking from what it packed for those.
    picked_from: tuple[Views, np.ndarray] | None = None

    def __post_init__(self) -> None:
        if len(self.cone) != len(self.eye):
            self.cone = np.tile(NO_PLANE, (len(self.eye), 4, 1))
        if len(self.rect) != len(self.eye):
            self.rect = np.tile(FULL_RECT, (len(self.eye), 1))

    def __len__(self) -> int:
        return len(self.eye)

    @property
    def view_proj(self) -> np.ndarray:
        return self.proj @ self.view


@dataclass(eq=False)
class DrawList:
    """Instances a pass draws: (object row, view) pairs grouped by mesh."""

    instances: np.ndarray  # (K,2) int32 sorted by mesh
    # (C,4) int32 in instance order: mesh index, instance count, and the index
    # range drawn: first index in the mesh, index count (-1: the whole mesh)
    commands: np.ndarray
    mirrors: np.ndarray  # (L,3) int32 (mirror row, view, Source it samples)


@dataclass(eq=False)
class Target:
    """Where a pass renders: ``frame``, a cube pool buffer, or the planar array."""

    kind: str  # "frame" | "cubes" | "planar"
    pool: str = ""  # "dynamic" | "rec0" | "rec1"
    size: tuple[int, int] = (0, 0)
    face: int = -1  # for one-face passes: the layer this pass writes (naive method)


@dataclass(eq=False)
class ScenePassData:
    target: Target
    views: Views
    draws: DrawList
    draw_sky: bool = True
    per_object_draws: bool = False  # the report's method: one draw call per object
    mirrored: bool = False  # a reflected camera: front faces wind the other way
    # the capture budget's cut of a kept pass: comes back some frames later, as
    # the budget takes its faces in rounds (its batches are kept that long)
    kept_part: bool = False


@dataclass(eq=False)
class SwapData:
    """Flip front and back of the recursive pool.

    ``carry`` lists cube layers (``6 * slot + face``) not captured this frame:
    their image is copied (on the GPU) into the buffer that becomes front, so
    it survives the flip (whole mirrors not captured, and the faces the capture
    budget left out).
    """

    new_front: str  # "rec0" | "rec1"
    carry: list[int] = field(default_factory=list)


@dataclass
class CommitData:
    """Copy cube layers (``6 * slot + face``) from one recursive buffer to the
    other: the faces a capture budget rendered into back, into front."""

    src: str  # "rec0" | "rec1"
    dst: str
    layers: list[int] = field(default_factory=list)
