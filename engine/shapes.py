"""Mirror shapes: the one place that knows what each shape is.

A mirror's surface lies in its local frame (x right, y up, z its front normal) and
passes through the origin, the mirror's ``position``, which is also where its cube is
captured. ``size`` is the rectangle the surface covers seen from the front (the chord,
not the arc), so a cylinder or a cap of radius ``R`` covers at most ``2R``: the limit
on ``curvature`` (:func:`curvature_limit`). Shapes:

- ``flat``: the rectangle (drawn as a quad; everything else is a mesh);
- ``cylinder``: bent about its vertical (left-right) or horizontal axis,
  ``z = (sqrt(1 - k² u²) - 1) / k`` with the normal ``(k u, 0, 1 + k z)``: ``k > 0``
  bulges toward the front (convex), ``k < 0`` curves in (concave);
- ``sphere``: a spherical cap over the rectangle, the same in both directions;
- ``ball``: a whole sphere of diameter ``size[0]`` centred on the position;
- ``mesh``: any mesh (scaled), its vertex normals reflecting.

This module is GL-free: the schema takes its names and limits, the tables its bounds
(how far a surface reaches, how far its normals tilt), the GL backend its meshes.
"""

from __future__ import annotations

import math

import numpy as np

SHAPES = ("flat", "cylinder", "sphere", "ball", "mesh")
"""Shape names, in the order of their codes (``SHAPE_CODES``)."""
SHAPE_CODES = {name: i for i, name in enumerate(SHAPES)}
CURVED_SHAPES = ("cylinder", "sphere")
"""Shapes that take a ``curvature``."""
AXES = ("vertical", "horizontal")
"""A cylinder's axis: vertical bends it left-right, horizontal top-bottom."""
EDITOR_SHAPES = ("flat", "cylinder", "sphere", "ball")
"""Shapes the editor cycles through (a mesh needs a file)."""
ALL_DIRECTIONS = math.pi
"""The normal spread of a shape whose normals point every way (a ball, a mesh)."""
BENT_SEGMENTS = 48  # facets across a bent direction: normals are interpolated per pixel
BALL_SEGMENTS, BALL_RINGS = 64, 32  # a round silhouette at any size on screen


def effective(shape: str, curvature: float) -> str:
    """The shape as drawn: a cylinder or a cap of curvature 0 is flat."""
    return "flat" if shape in CURVED_SHAPES and curvature == 0 else shape


def bent_half(shape: str, axis: str, half_size: tuple[float, float]) -> float:
    """The half extent a curvature bends: a cylinder's across its axis, a cap's diagonal."""
    hw, hh = half_size
    if shape == "sphere":
        return math.hypot(hw, hh)
    return hw if axis == "vertical" else hh


def curvature_limit(shape: str, axis: str, size: tuple[float, float]) -> float:
    """The largest ``|curvature|``: a radius no smaller than half the bent extent."""
    return 1.0 / bent_half(shape, axis, (size[0] / 2, size[1] / 2))


def spread(shape: str, curvature: float, axis: str, half_size: tuple[float, float]) -> float:
    """The largest angle (radians) between the surface's normals and the front
    normal: how far behind its plane a mirror of this shape can reflect."""
    shape = effective(shape, curvature)
    if shape in ("ball", "mesh"):
        return ALL_DIRECTIONS
    if shape == "flat":
        return 0.0
    s = abs(curvature) * bent_half(shape, axis, half_size)
    return math.asin(min(s, 1.0))


def sagitta(shape: str, curvature: float, axis: str, half_size: tuple[float, float]) -> float:
    """How far the surface's edge leaves the front plane (a bound on the bulge)."""
    if effective(shape, curvature) not in CURVED_SHAPES:
        return 0.0
    k = abs(curvature)
    s = min(k * bent_half(shape, axis, half_size), 1.0)
    return (1.0 - math.sqrt(1.0 - s * s)) / k


def geometry_key(
    shape: str, curvature: float, axis: str, half_size: tuple[float, float],
    mesh: str | None = None, scale: tuple[float, float, float] = (1.0, 1.0, 1.0),
) -> str:  # fmt: skip
    """What a mirror's mesh is made from, as text ("" for flat: the quad): mirrors
    with the same key share one mesh on the GPU."""
    shape = effective(shape, curvature)
    hw, hh = (round(float(v), 6) for v in half_size)
    if shape == "flat":
        return ""
    if shape == "ball":
        return f"ball:{hw}"
    if shape == "mesh":
        return f"mesh:{','.join(str(round(float(v), 6)) for v in scale)}:{mesh}"
    return f"{shape}:{axis}:{round(float(curvature), 6)}:{hw}:{hh}"


def _grid(hw: float, hh: float, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """(V,2) points of an ``nx`` by ``ny`` grid over the rectangle, and its triangles."""
    x, y = np.meshgrid(np.linspace(-hw, hw, nx + 1), np.linspace(-hh, hh, ny + 1))
    uv = np.stack([x.ravel(), y.ravel()], axis=1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    a = (j * (nx + 1) + i).ravel()
    b, c, d = a + 1, a + nx + 2, a + nx + 1
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return uv, tris


def tessellate(key: str, load_mesh=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions (V,3), normals (V,3), triangles (T,3)) of a geometry key, in the
    mirror's local frame, every triangle wound counter-clockwise seen from the side
    its normals face (the mirror's front). ``load_mesh(ref)``: a MeshData, for meshes."""
    kind, rest = key.split(":", 1)
    if kind == "ball":
        r = float(rest)
        lon = np.linspace(0.0, 2 * np.pi, BALL_SEGMENTS + 1)
        lat = np.linspace(-np.pi / 2, np.pi / 2, BALL_RINGS + 1)
        lo, la = (g.ravel() for g in np.meshgrid(lon, lat))
        n = np.stack([np.cos(la) * np.sin(lo), np.sin(la), np.cos(la) * np.cos(lo)], axis=1)
        _, tris = _grid(1.0, 1.0, BALL_SEGMENTS, BALL_RINGS)
        pos = n * r
    elif kind == "mesh":
        scale_text, ref = rest.split(":", 1)
        scale = np.array([float(v) for v in scale_text.split(",")])
        mesh = load_mesh(ref)
        pos = mesh.positions * scale
        n = mesh.normals / scale  # normals take the inverse scale
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        tris = mesh.indices.astype(np.int64)
    else:
        axis, k_text, hw_text, hh_text = rest.split(":")
        k, hw, hh = float(k_text), float(hw_text), float(hh_text)
        bend_x = kind == "sphere" or axis == "vertical"
        bend_y = kind == "sphere" or axis == "horizontal"
        nx, ny = (BENT_SEGMENTS if bend_x else 1), (BENT_SEGMENTS if bend_y else 1)
        uv, tris = _grid(hw, hh, nx, ny)
        u = uv[:, 0] * bend_x
        v = uv[:, 1] * bend_y
        s2 = np.minimum((k * k) * (u * u + v * v), 1.0)
        z = (np.sqrt(1.0 - s2) - 1.0) / k
        pos = np.stack([uv[:, 0], uv[:, 1], z], axis=1)
        n = np.stack([k * u, k * v, 1.0 + k * z], axis=1)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
    pos, n = pos.astype(np.float32), n.astype(np.float32)
    tris = _wind_outward(pos, n, tris)
    return pos, n, tris.astype(np.uint32)


def _wind_outward(pos: np.ndarray, n: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Triangles turned where needed so each is counter-clockwise seen from its
    normals' side (the shader's ``gl_FrontFacing`` tells the front from the back);
    degenerate ones (a ball's poles) are dropped."""
    p = pos[tris]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    keep = np.linalg.norm(face, axis=1) > 1e-12
    tris, face = tris[keep], face[keep]
    flip = np.einsum("tj,tj->t", face, n[tris].sum(axis=1)) < 0
    tris = tris.copy()
    tris[flip] = tris[flip][:, [0, 2, 1]]
    return tris


def mesh_extent(positions: np.ndarray, scale) -> tuple[np.ndarray, float]:
    """A scaled mesh's half extents along x, y (the mirror's size) and its
    bounding radius about the origin (the capture point)."""
    p = np.asarray(positions, np.float64) * np.asarray(scale, np.float64)
    half = np.abs(p[:, :2]).max(axis=0) if len(p) else np.zeros(2)
    return half.astype(np.float32), float(np.linalg.norm(p, axis=1).max()) if len(p) else 0.0
