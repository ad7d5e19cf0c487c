"""Builtin meshes, built with numpy so they need no files and no GPU.

Every mesh follows :class:`MeshData`'s rules: counter-clockwise front faces,
unit normals, white colours unless a part is coloured. UVs use the OpenGL/OBJ
convention (v = 0 at the bottom of the image).
"""

from __future__ import annotations

import builtins
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .data import MeshData

WHITE = (1.0, 1.0, 1.0)
SEGMENTS = 32  # longitude segments of round meshes
RINGS = 16  # latitude rings of the sphere


def _mesh(name: str, parts: Sequence[tuple]) -> MeshData:
    """Merge ``(positions, normals, uvs, colors, indices)`` parts into one mesh."""
    offset, idx = 0, []
    for p in parts:
        idx.append(np.asarray(p[4], dtype=np.int64) + offset)
        offset += len(p[0])
    return MeshData(
        name=name,
        positions=np.concatenate([p[0] for p in parts]),
        normals=np.concatenate([p[1] for p in parts]),
        uvs=np.concatenate([p[2] for p in parts]),
        colors=np.concatenate([p[3] for p in parts]),
        indices=np.concatenate(idx),
    )


def _part(mesh: MeshData) -> tuple:
    return (mesh.positions, mesh.normals, mesh.uvs, mesh.colors, mesh.indices)


def _patch(
    corner: ArrayLike,
    edge_u: ArrayLike,
    edge_v: ArrayLike,
    nu: int = 1,
    nv: int = 1,
    color: Sequence[float] = WHITE,
    uv_scale: tuple[float, float] = (1.0, 1.0),
    uv_offset: tuple[float, float] = (0.0, 0.0),
) -> tuple:
    """A flat ``nu`` x ``nv`` grid from ``corner`` spanning ``edge_u`` and ``edge_v``.

    Its front (normal ``edge_u x edge_v``) sees the grid counter-clockwise.
    """
    corner, eu, ev = (np.asarray(a, dtype=np.float64) for a in (corner, edge_u, edge_v))
    normal = np.cross(eu, ev)
    normal /= np.linalg.norm(normal)
    grid_u, grid_v = np.meshgrid(np.linspace(0, 1, nu + 1), np.linspace(0, 1, nv + 1))
    fu, fv = grid_u.ravel(), grid_v.ravel()
    pos = corner + fu[:, None] * eu + fv[:, None] * ev
    uv = np.stack([fu * uv_scale[0] + uv_offset[0], fv * uv_scale[1] + uv_offset[1]], axis=1)
    j, i = np.meshgrid(np.arange(nv), np.arange(nu), indexing="ij")
    a = (j * (nu + 1) + i).ravel()
    b, c, d = a + 1, a + nu + 2, a + nu + 1
    idx = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    n = len(pos)
    return pos, np.tile(normal, (n, 1)), uv, np.tile(color, (n, 1)), idx


def _lathe(radius, height, n_radial, n_axial, segments: int = SEGMENTS) -> tuple:
    """A surface of revolution about +Y from a profile listed top to bottom.

    Rows with radius 0 are poles: their band emits one triangle per segment.
    Bands between two identical rows (hard edges) emit nothing.
    """
    r, y = np.asarray(radius, float), np.asarray(height, float)
    nr, ny = np.asarray(n_radial, float), np.asarray(n_axial, float)
    rows = len(r)
    phi = np.linspace(0.0, 2 * np.pi, segments + 1)
    cos, sin = np.cos(phi)[None, :], -np.sin(phi)[None, :]  # phi turns +X toward -Z
    pos = np.stack([r[:, None] * cos, np.repeat(y[:, None], segments + 1, 1), r[:, None] * sin], -1)
    nrm = np.stack(
        [nr[:, None] * cos, np.repeat(ny[:, None], segments + 1, 1), nr[:, None] * sin], -1
    )
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    # arc length along the profile gives v (1 at the top, 0 at the bottom)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(r), np.diff(y)))])
    v = 1.0 - arc / arc[-1]
    u = np.repeat((np.arange(segments + 1) / segments)[None, :], rows, 0)
    pole = r == 0
    u[pole] += 0.5 / segments  # centre a pole vertex over its triangle
    uv = np.stack([u, np.repeat(v[:, None], segments + 1, 1)], -1)
    tris = []
    i = np.arange(segments)
    for j in range(rows - 1):
        if r[j] == r[j + 1] and y[j] == y[j + 1]:
            continue
        a, b = j * (segments + 1) + i, j * (segments + 1) + i + 1
        d, c = a + segments + 1, b + segments + 1
        if not pole[j]:
            tris.append(np.stack([a, c, b], 1))
        if not pole[j + 1]:
            tris.append(np.stack([a, d, c], 1))
    n = rows * (segments + 1)
    colors = np.ones((n, 3))
    return pos.reshape(n, 3), nrm.reshape(n, 3), uv.reshape(n, 2), colors, np.concatenate(tris)


def _transform(
    part: tuple,
    scale=(1, 1, 1),
    translate=(0, 0, 0),
    rotate_z: float = 0.0,
    color: Sequence[float] | None = None,
) -> tuple:
    """Scale, then rotate about Z (degrees), then translate one part."""
    pos, nrm, uv, col, idx = part
    s = np.asarray(scale, float)
    a = np.radians(rotate_z)
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    pos = (pos * s) @ rot.T + np.asarray(translate, float)
    nrm = (nrm / s) @ rot.T  # inverse transpose of a scale is 1/scale
    nrm = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    if color is not None:
        col = np.tile(np.asarray(color, float), (len(pos), 1))
    if np.prod(s) < 0:  # a mirroring scale flips the winding
        idx = idx[:, ::-1]
    return pos, nrm, uv, col, idx


def box() -> MeshData:
    """Unit cube centred at the origin: 6 flat faces, 24 vertices, 12 triangles."""
    faces = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            # u, v chosen so u x v = n (a right-handed frame on each face)
            u = np.zeros(3)
            u[(axis + 1) % 3] = sign
            v = np.cross(n, u)
            faces.append(_patch(0.5 * (n - u - v), u, v))
    return _mesh("box", faces)


def sphere(radius: float = 0.5, segments: int = SEGMENTS, rings: int = RINGS) -> MeshData:
    """UV sphere with smooth normals; the pole rings are triangle fans."""
    theta = np.linspace(0.0, np.pi, rings + 1)
    s, c = np.sin(theta), np.cos(theta)
    s[[0, -1]] = 0.0  # exact poles
    return _mesh("sphere", [_lathe(radius * s, radius * c, s, c, segments)])


def plane() -> MeshData:
    """1 x 1 square in XZ at y = 0, facing +Y."""
    return _mesh("plane", [_patch((-0.5, 0, 0.5), (1, 0, 0), (0, 0, -1))])


def quad() -> MeshData:
    """1 x 1 square in XY centred at the origin, facing +Z (a mirror's surface)."""
    return _mesh("quad", [_patch((-0.5, -0.5, 0), (1, 0, 0), (0, 1, 0))])


def cylinder(radius: float = 0.5, height: float = 1.0, segments: int = SEGMENTS) -> MeshData:
    """Capped cylinder about Y, centred at the origin, with hard cap edges."""
    h = height / 2
    r = [0, radius, radius, radius, radius, 0]
    y = [h, h, h, -h, -h, -h]
    nr = [0, 0, 1, 1, 0, 0]
    ny = [1, 1, 0, 0, -1, -1]
    return _mesh("cylinder", [_lathe(r, y, nr, ny, segments)])


def capsule(
    radius: float = 0.25, height: float = 1.0, segments: int = SEGMENTS, rings: int = RINGS
) -> MeshData:
    """Cylinder with hemispherical ends about Y; ``height`` is the total height."""
    half = rings // 2
    theta = np.linspace(0.0, np.pi / 2, half + 1)
    s, c = np.sin(theta), np.cos(theta)
    s[0] = 0.0
    offset = height / 2 - radius
    top_y = offset + radius * c
    # top hemisphere, then the bottom one mirrored (equator row repeated)
    r = np.concatenate([radius * s, radius * s[::-1]])
    y = np.concatenate([top_y, -top_y[::-1]])
    nr = np.concatenate([s, s[::-1]])
    ny = np.concatenate([c, -c[::-1]])
    return _mesh("capsule", [_lathe(r, y, nr, ny, segments)])


SKIN = (0.87, 0.64, 0.50)
SHIRT = (0.15, 0.40, 0.75)
TROUSERS = (0.20, 0.22, 0.28)
SHOES = (0.35, 0.20, 0.10)
HAIR = (0.25, 0.15, 0.08)
VISOR = (0.05, 0.05, 0.05)


# The player's parts, tessellated for their size. The figure is only ever seen
# in mirrors, mostly in 256 px cube faces where it stands 60-120 px tall, and a
# CPU rasteriser runs the vertex work of every capture face that sees it on the
# thread that runs the game: the primitives' full 32 x 16 made it 10,096
# triangles (a hand, 20 px in a close planar mirror, had 960 of them), now 2,184
# (docs/performance.md).
LIMB = (16, 8)  # segments, rings: legs, torso, arms, head
SMALL = (12, 6)  # hands, nose, neck


def player() -> MeshData:
    """A 1.8 m figure standing on y = 0 and facing -Z (nose and visor at -Z)."""
    sph, cap, bx = _part(sphere(0.5, *LIMB)), _part(capsule(0.25, 1.0, *LIMB)), _part(box())
    small_sph, small_cyl = _part(sphere(0.5, *SMALL)), _part(cylinder(0.5, 1.0, SMALL[0]))
    t = _transform
    parts = [
        t(bx, (0.12, 0.08, 0.27), (-0.10, 0.04, -0.04), color=SHOES),
        t(bx, (0.12, 0.08, 0.27), (0.10, 0.04, -0.04), color=SHOES),
        t(cap, (0.28, 0.90, 0.28), (-0.10, 0.50, 0.0), color=TROUSERS),
        t(cap, (0.28, 0.90, 0.28), (0.10, 0.50, 0.0), color=TROUSERS),
        t(bx, (0.36, 0.16, 0.22), (0.0, 0.92, 0.0), color=TROUSERS),
        t(cap, (0.84, 0.66, 0.50), (0.0, 1.20, 0.0), color=SHIRT),
        t(cap, (0.24, 0.62, 0.24), (-0.27, 1.16, 0.0), rotate_z=-6, color=SHIRT),
        t(cap, (0.24, 0.62, 0.24), (0.27, 1.16, 0.0), rotate_z=6, color=SHIRT),
        t(small_sph, (0.11, 0.11, 0.11), (-0.30, 0.84, 0.0), color=SKIN),
        t(small_sph, (0.11, 0.11, 0.11), (0.30, 0.84, 0.0), color=SKIN),
        t(small_cyl, (0.10, 0.10, 0.10), (0.0, 1.55, 0.0), color=SKIN),
        t(sph, (0.22, 0.25, 0.24), (0.0, 1.675, 0.0), color=SKIN),
        t(sph, (0.23, 0.12, 0.24), (0.0, 1.75, 0.012), color=HAIR),
        t(bx, (0.16, 0.04, 0.03), (0.0, 1.70, -0.108), color=VISOR),
        t(small_sph, (0.04, 0.05, 0.06), (0.0, 1.655, -0.118), color=SKIN),
    ]
    return _mesh("player", parts)


_ROOM_FACES = {
    # key: (corner, edge_u, edge_v) as fractions of the box; u x v points inward
    "floor": ((0, 0, 1), (1, 0, 0), (0, 0, -1)),
    "ceiling": ((0, 1, 0), (1, 0, 0), (0, 0, 1)),
    "-x": ((0, 0, 1), (0, 0, -1), (0, 1, 0)),
    "+x": ((1, 0, 0), (0, 0, 1), (0, 1, 0)),
    "-z": ((0, 0, 0), (1, 0, 0), (0, 1, 0)),
    "+z": ((1, 0, 1), (-1, 0, 0), (0, 1, 0)),
}


def room_faces() -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """The room's faces by the wall a point is on, ``2 * axis + (1 on the max side)``
    (-x, +x, floor, ceiling, -z, +z): their keys and the unit axes their texture
    coordinates run along (uv = (p . u, p . v) in metres, as :func:`room_box`
    lays them), (6, 3) each. What the depth mirrors' fill shades (shaders/room.glsl)."""
    keys, us, vs = [""] * 6, np.zeros((6, 3)), np.zeros((6, 3))
    for key, (corner, fu, fv) in _ROOM_FACES.items():
        axis = int(np.flatnonzero(np.cross(fu, fv))[0])
        at = 2 * axis + int(corner[axis])  # the face's own coordinate: 0 min, 1 max
        keys[at], us[at], vs[at] = key, np.sign(fu), np.sign(fv)
    return tuple(keys), us, vs


def room_box(
    min: Sequence[float],
    max: Sequence[float],
    colors: Mapping[str, Sequence[float]],
    ceiling_on: bool = True,
    tiles: bool = False,
) -> MeshData:
    """A box seen from inside: normals point inward, CCW seen from inside.

    UVs are world metres along each face, so a texture repeats every metre.
    ``tiles`` splits faces into about 1 m cells (finer per-vertex lighting).
    Keys of ``colors``: floor, ceiling, -x, +x, -z, +z (missing ones are white).
    """
    lo, hi = np.asarray(min, float), np.asarray(max, float)
    size = hi - lo
    parts = []
    for key, (corner, fu, fv) in _ROOM_FACES.items():
        if key == "ceiling" and not ceiling_on:
            continue
        c = lo + np.asarray(corner) * size
        eu, ev = np.asarray(fu) * size, np.asarray(fv) * size
        lu, lv = float(np.linalg.norm(eu)), float(np.linalg.norm(ev))
        nu = builtins.max(1, round(lu)) if tiles else 1
        nv = builtins.max(1, round(lv)) if tiles else 1
        # world coordinate along each edge, so tiling lines up with the metre grid
        off = (float(c @ eu) / lu, float(c @ ev) / lv)
        color = colors.get(key, WHITE)
        parts.append(_patch(c, eu, ev, nu, nv, color, (lu, lv), off))
    return _mesh("room", parts)


BUILTIN_MESHES: dict[str, Callable[[], MeshData]] = {
    "box": box,
    "sphere": sphere,
    "plane": plane,
    "cylinder": cylinder,
    "capsule": capsule,
    "player": player,
    "quad": quad,
}
