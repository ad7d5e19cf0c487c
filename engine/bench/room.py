"""The bench room of docs/bench-room.md, built in code into esper's current world.

One generated room mesh (144 checkerboard floor tiles with their own vertices,
one quad per wall and the ceiling, vertex colours, normals inward), 64 boxes,
8 spheres, one directional light, a fixed camera and mirrors 0..M-1 of the
doc's table (recursive cubemaps, re-rendered every frame), and past eight a
band of smaller mirrors under the ceiling (:func:`mirror_placement`). Static total:
8746 triangles in 73 objects, plus 2 triangles per mirror.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import esper
import numpy as np

from engine import components as c
from engine.assets import MeshData
from engine.math3d import normalize
from engine.resources import Resources
from engine.shapes import CURVED_SHAPES, curvature_limit

F32 = np.float32
ROOM_REF = "bench:room"
ROOM_MIN, ROOM_MAX = (-6.0, 0.0, -6.0), (6.0, 4.0, 6.0)
TILE_LIGHT, TILE_DARK = (0.75, 0.75, 0.75), (0.35, 0.35, 0.35)
# key: (colour, corner, edge u, edge v); u x v is the inward normal
ROOM_QUADS = {
    "ceiling": ((0.90, 0.90, 0.90), (-6, 4, -6), (12, 0, 0), (0, 0, 12)),
    "back": ((0.80, 0.30, 0.30), (-6, 0, -6), (12, 0, 0), (0, 4, 0)),
    "front": ((0.30, 0.80, 0.30), (6, 0, 6), (-12, 0, 0), (0, 4, 0)),
    "left": ((0.30, 0.30, 0.80), (-6, 0, 6), (0, 0, -12), (0, 4, 0)),
    "right": ((0.80, 0.80, 0.30), (6, 0, -6), (0, 0, 12), (0, 4, 0)),
}
BOX_EDGE = 0.5
SPHERE_COLORS = (
    (0.90, 0.20, 0.20), (0.20, 0.90, 0.20), (0.20, 0.20, 0.90), (0.90, 0.90, 0.20),
    (0.90, 0.20, 0.90), (0.20, 0.90, 0.90), (0.95, 0.60, 0.20), (0.60, 0.30, 0.90),
)  # fmt: skip
MIRRORS = (  # centre, front normal
    ((-4.8, 1.6, -3.0), (1.0, 0.0, 0.6)),
    ((4.8, 1.6, -3.0), (-1.0, 0.0, 0.6)),
    ((0.0, 1.6, -5.2), (0.0, 0.0, 1.0)),
    ((-5.4, 1.6, 0.0), (1.0, 0.0, 0.0)),
    ((5.4, 1.6, 0.0), (-1.0, 0.0, 0.0)),
    ((-3.5, 1.6, 5.4), (0.0, 0.0, -1.0)),
    ((3.5, 1.6, 5.4), (0.0, 0.0, -1.0)),
    ((0.0, 2.4, 0.0), (np.sin(np.radians(30.0)), 0.0, np.cos(np.radians(30.0)))),
)
MIRROR_SIZE = (2.0, 3.0)
# Past the table's eight (for --mirrors 16 or 32), mirrors stand in a band
# under the ceiling: six per wall, in the order back (-Z), right (+X), front
# (+Z), left (-X), each EXTRA_SIZE, EXTRA_DEPTH from the centre, at height
# EXTRA_Y, centred at -5, -3, ..., 5 along its wall, facing into the room.
EXTRA_PER_WALL, EXTRA_WALLS = 6, ((0.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0))
EXTRA_SIZE, EXTRA_DEPTH, EXTRA_Y = (1.6, 0.8), 5.85, 3.5
MAX_MIRRORS = len(MIRRORS) + EXTRA_PER_WALL * len(EXTRA_WALLS)
LIGHT_DIR = (0.4, 1.0, 0.3)
EYE, FOV_Y, NEAR, FAR = (0.0, 1.7, 5.0), 60.0, 0.1, 100.0
STATIC_TRIANGLES, STATIC_OBJECTS = 8746, 73
MOVING_SPIN = 45.0  # degrees per second, boxes about +Y, with ``moving``
EXTRA_EDGE, EXTRA_GRID, EXTRA_HEIGHTS = 0.15, 18, (2.7, 3.1, 3.5)


@dataclass
class BenchRoom:
    """Entity ids of one built bench room."""

    room: int = -1
    boxes: list[int] = field(default_factory=list)
    spheres: list[int] = field(default_factory=list)
    mirrors: list[int] = field(default_factory=list)
    extra: list[int] = field(default_factory=list)
    light: int = -1
    camera: int = -1
    environment: int = -1


def _quad(color, corner, eu, ev) -> tuple:
    """One flat quad, counter-clockwise seen from the side ``eu x ev`` points to."""
    corner, eu, ev = (np.asarray(a, np.float64) for a in (corner, eu, ev))
    pos = np.stack([corner, corner + eu, corner + eu + ev, corner + ev])
    n = np.cross(eu, ev)
    n /= np.linalg.norm(n)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64)
    return pos, np.tile(n, (4, 1)), uv, np.tile(color, (4, 1)), np.array([[0, 1, 2], [0, 2, 3]])


def room_mesh() -> MeshData:
    """The bench room: 144 floor tiles + 5 quads = 298 triangles, 596 vertices."""
    quads = []
    for i in range(12):
        for j in range(12):
            color = TILE_LIGHT if (i + j) % 2 == 0 else TILE_DARK
            quads.append(_quad(color, (-6 + i, 0, -5 + j), (1, 0, 0), (0, 0, -1)))
    quads += [_quad(*q) for q in ROOM_QUADS.values()]
    idx = [q[4] + 4 * k for k, q in enumerate(quads)]
    return MeshData(
        name="bench-room",
        positions=np.concatenate([q[0] for q in quads]),
        normals=np.concatenate([q[1] for q in quads]),
        uvs=np.concatenate([q[2] for q in quads]),
        colors=np.concatenate([q[3] for q in quads]),
        indices=np.concatenate(idx),
    )


def box_color(i: int, j: int) -> np.ndarray:
    return np.array([0.2 + 0.6 * i / 7, 0.3, 0.2 + 0.6 * j / 7], F32)


def sphere_center(k: int) -> np.ndarray:
    a = np.radians(22.5 + 45.0 * k)
    return np.array([5 * np.cos(a), 1.0, 5 * np.sin(a)], F32)


def mirror_frame(normal) -> np.ndarray:
    """Rotation with columns +X = T = (n_z, 0, -n_x), +Y = up, +Z = the normal."""
    n = normalize(F32(normal))
    t = np.array([n[2], 0.0, -n[0]], F32)
    return np.stack([t, np.array([0, 1, 0], F32), n], axis=1).astype(F32)


BENCH_CURVATURE = 0.3  # 1/m: the bench room's curved mirrors (``--shape cylinder``)


def _curvature(shape: str, size: tuple[float, float]) -> float:
    if shape not in CURVED_SHAPES:
        return 0.0
    return min(BENCH_CURVATURE, 0.999 * curvature_limit(shape, "vertical", size))


def mirror_placement(i: int) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    """Centre, front normal and size of mirror ``i``: the table's, then the band's."""
    if i < len(MIRRORS):
        at, facing = MIRRORS[i]
        return np.array(at, F32), np.array(facing, F32), MIRROR_SIZE
    wall, j = divmod(i - len(MIRRORS), EXTRA_PER_WALL)
    normal = np.array(EXTRA_WALLS[wall], F32)
    along = np.array([normal[2], 0.0, -normal[0]], F32)  # the wall's own +T (mirror_frame)
    centre = -EXTRA_DEPTH * normal + (2.0 * j - 5.0) * along + np.array([0, EXTRA_Y, 0], F32)
    return centre.astype(F32), normal, EXTRA_SIZE


def mirror_corners(i: int) -> np.ndarray:
    """(4, 3) corners C +- (w/2)*T +- (h/2)*Y of mirror ``i`` (for checks)."""
    centre, normal, size = mirror_placement(i)
    r = mirror_frame(normal)
    t, up = r[:, 0], r[:, 1]
    hw, hh = size[0] / 2, size[1] / 2
    return np.stack([F32(centre) + sx * hw * t + sy * hh * up for sx, sy in
                     ((-1, -1), (1, -1), (1, 1), (-1, 1))])  # fmt: skip


def build_bench_room(
    mirrors: int,
    moving: bool = False,
    resources: Resources | None = None,
    cube: int = 256,
    update: c.UpdateMode = "always",
    extra_boxes: int = 0,
    parallax: str = "none",
    shape: str = "flat",
) -> BenchRoom:
    """Spawn the bench room with mirrors 0..``mirrors``-1 into esper's current world.

    ``resources`` receives the generated room mesh (an engine's own
    ``engine.resources``; a fresh one when omitted). ``moving`` spins the 64
    boxes about +Y (so ``auto`` mirrors have something to re-capture).
    ``cube`` is each mirror's cubemap size and ``update`` its update policy.
    ``extra_boxes`` adds small grey boxes under the ceiling (not part of the
    spec's scene: the ``--cpu`` target's 1000 objects). ``parallax`` is the
    mirrors' mode (none, room or depth: against the room's box); ``shape``
    "cylinder" bends every mirror into a convex vertical cylinder of curvature
    ``BENCH_CURVATURE`` (or its limit, for the band's wider mirrors).
    """
    if not 0 <= mirrors <= MAX_MIRRORS:
        raise ValueError(f"the bench room has 0..{MAX_MIRRORS} mirrors, not {mirrors}")
    resources = resources if resources is not None else Resources()
    ref = resources.register_mesh(ROOM_REF, room_mesh())
    out = BenchRoom()
    out.environment = esper.create_entity(
        c.Environment(ambient=0.4, sky=None, clear_color=np.array([0, 0, 0], F32))
    )
    out.light = esper.create_entity(
        c.Light(
            "directional",
            normalize(np.array(LIGHT_DIR, F32)),
            np.array([1, 1, 1], F32),
            intensity=0.6,
        )
    )
    out.room = esper.create_entity(
        c.Name("room"),
        c.Transform(),
        c.Mesh(ref),
        c.Material(np.array([1, 1, 1], F32), specular=0.0),
        c.RoomBounds(np.array(ROOM_MIN, F32), np.array(ROOM_MAX, F32)),
    )
    for i in range(8):
        for j in range(8):
            comps = [
                c.Name(f"box{i}{j}"),
                c.Transform(
                    np.array([-3.5 + i, 0.5, -3.5 + j], F32), scale=np.array([BOX_EDGE] * 3, F32)
                ),
                c.Mesh("builtin:box"),
                c.Material(box_color(i, j), specular=0.0),
            ]
            if moving:
                comps.append(c.Spin(np.array([0, 1, 0], F32), MOVING_SPIN))
            out.boxes.append(esper.create_entity(*comps))
    for k, color in enumerate(SPHERE_COLORS):
        out.spheres.append(
            esper.create_entity(
                c.Name(f"sphere{k}"),
                c.Transform(sphere_center(k)),
                c.Mesh("builtin:sphere"),
                c.Material(np.array(color, F32), specular=0.0),
            )
        )
    for i in range(mirrors):
        centre, normal, size = mirror_placement(i)
        out.mirrors.append(
            esper.create_entity(
                c.Name(f"mirror{i}"),
                c.Transform(centre, mirror_frame(normal), np.array([1, 1, 1], F32)),
                c.Mirror(
                    size=size,
                    reflection="recursive",
                    resolution=cube,
                    parallax_mode=parallax,
                    update=update,
                    tint=np.array([1, 1, 1], F32),
                    reflectance=1.0,
                    shape=shape,
                    curvature=_curvature(shape, size),
                ),
            )
        )
    for k, pos in enumerate(extra_box_positions(extra_boxes)):
        comps = [
            c.Name(f"extra{k}"),
            c.Transform(pos, scale=np.array([EXTRA_EDGE] * 3, F32)),
            c.Mesh("builtin:box"),
            c.Material(np.array([0.5, 0.5, 0.5], F32), specular=0.0),
        ]
        if moving:
            comps.append(c.Spin(np.array([0, 1, 0], F32), MOVING_SPIN))
        out.extra.append(esper.create_entity(*comps))
    eye = np.array(EYE, F32)
    out.camera = esper.create_entity(
        c.Camera(
            fov_y=FOV_Y, near=NEAR, far=FAR, position=eye, target=eye + np.array([0, 0, -1], F32)
        )
    )
    return out


def extra_box_positions(n: int) -> np.ndarray:
    """(n, 3) centres of the extra boxes: 18 x 18 grids at three heights under the ceiling."""
    if n > EXTRA_GRID * EXTRA_GRID * len(EXTRA_HEIGHTS):
        raise ValueError(f"at most {EXTRA_GRID**2 * len(EXTRA_HEIGHTS)} extra boxes")
    s = np.linspace(-5.5, 5.5, EXTRA_GRID)
    y, x, z = np.meshgrid(EXTRA_HEIGHTS, s, s, indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1).astype(F32)[:n]


def scene_counts(resources: Resources, world=None) -> tuple[int, int]:
    """(triangles, objects) of every drawable entity (mirrors excluded) of ``world``
    (an :class:`engine.ecs.world.World`) or of esper's current world."""
    if world is not None:
        world.activate()
    tris = objects = 0
    for _, (_, mesh, _) in esper.get_components(c.Transform, c.Mesh, c.Material):
        tris += resources.mesh(mesh.ref).triangle_count
        objects += 1
    return tris, objects
