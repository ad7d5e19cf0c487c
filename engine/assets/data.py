"""CPU-side asset data: what loaders produce and backends upload.

These hold numpy arrays only (no GL handles), so they can be built, cached and
tested without a GPU.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.assets.clusters import MeshClusters, cluster_mesh


@dataclass(eq=False)
class MeshData:
    """A triangle mesh in the engine's vertex layout.

    Front faces wind counter-clockwise seen from the side their normal points
    to. ``colors`` is white where the source had no vertex colours, so the
    entity's colour multiplies it.
    """

    name: str
    positions: np.ndarray  # (N, 3) float32
    normals: np.ndarray  # (N, 3) float32, unit length
    uvs: np.ndarray  # (N, 2) float32
    colors: np.ndarray  # (N, 3) float32, linear RGB
    indices: np.ndarray  # (M, 3) uint32
    _clusters: MeshClusters | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float32).reshape(-1, 3)
        n = len(self.positions)
        self.normals = np.ascontiguousarray(self.normals, dtype=np.float32).reshape(n, 3)
        self.uvs = np.ascontiguousarray(self.uvs, dtype=np.float32).reshape(n, 2)
        self.colors = np.ascontiguousarray(self.colors, dtype=np.float32).reshape(n, 3)
        self.indices = np.ascontiguousarray(self.indices, dtype=np.uint32).reshape(-1, 3)

    @property
    def triangle_count(self) -> int:
        return len(self.indices)

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """Centre and radius in mesh space (box centre, farthest vertex)."""
        lo, hi = self.positions.min(axis=0), self.positions.max(axis=0)
        centre = (lo + hi) / 2
        radius = float(np.linalg.norm(self.positions - centre, axis=1).max())
        return centre.astype(np.float32), radius

    @property
    def flat_shaded(self) -> bool:
        """Whether every triangle's three corners share one normal (a box, a room;
        not a sphere). Then lighting that depends only on the normal is the same
        at every point of a triangle, and lighting its corners lights its pixels
        (the scene program's VERTEX_LIT variant, shaders/scene.vert)."""
        n = self.normals[self.indices]  # (M, 3 corners, 3)
        return bool(np.all(n == n[:, :1]))

    def clusters(self) -> MeshClusters:
        """The triangles in cullable clusters (computed once; see clusters.py).
        Backends upload ``clusters().indices`` so the clusters' ranges hold."""
        if self._clusters is None:
            self._clusters = cluster_mesh(self.positions, self.indices)
        return self._clusters

    def interleaved(self) -> np.ndarray:
        """Vertices as one (N, 11) float32 array: position, normal, uv, colour."""
        return np.hstack([self.positions, self.normals, self.uvs, self.colors]).astype(np.float32)


@dataclass(eq=False)
class ImageData:
    """An RGBA8 image, first row at the top (as image files store it)."""

    name: str
    pixels: np.ndarray  # (H, W, 4) uint8

    @property
    def size(self) -> tuple[int, int]:
        return int(self.pixels.shape[1]), int(self.pixels.shape[0])


@dataclass(eq=False)
class SkyData:
    """Six square faces in GL order +X, -X, +Y, -Y, +Z, -Z, first row at the top."""

    name: str
    faces: list[ImageData] = field(default_factory=list)

    @property
    def size(self) -> int:
        return self.faces[0].size[0]
