"""Split a mesh's triangles into small clusters that can be culled per view.

A capture renders each cube face only inside a window a few tens of degrees
wide, and a software rasteriser pays for every vertex it shades and every
triangle it clips, wherever it lands. Culling whole objects leaves the room,
around every capture point, drawn in full for every window, and a sphere with
its hidden back half. So meshes are cut into clusters (the "meshlets" of
current engines): triangles grouped by facing (the six axis directions) and
then split at the median along the longest extent until each holds at most
``MAX_TRIANGLES``. Each cluster keeps a bounding sphere (culled against a
view's planes) and a cone holding its faces' normals (culled when every face
is turned away from the eye). The index list is reordered so each cluster is
one contiguous range: one indirect draw record. Each view draws only the
clusters it can show (engine/render/cluster_culling.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_TRIANGLES = 32


@dataclass(eq=False)
class MeshClusters:
    """A mesh's triangles in clusters; ``indices`` is the mesh's reordered index list."""

    indices: np.ndarray  # (T,3) uint32, each cluster's triangles contiguous
    first: np.ndarray  # (C,) int64 first index (not triangle) of each cluster
    count: np.ndarray  # (C,) int64 index count
    sphere: np.ndarray  # (C,4) float32 mesh-space centre, radius
    cone: np.ndarray  # (C,4) float32 unit axis, cosine of the half-angle (<= 0: no cone)

    def __len__(self) -> int:
        return len(self.first)


def cluster_mesh(
    positions: np.ndarray, indices: np.ndarray, max_triangles: int = MAX_TRIANGLES
) -> MeshClusters:
    """Clusters of at most ``max_triangles`` (one cluster for smaller meshes)."""
    tri = positions[indices]  # (T,3,3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(cross, axis=1)
    normal = cross / np.maximum(length, 1e-20)[:, None]  # the winding's normal
    centroid = tri.mean(axis=1)
    if len(indices) <= max_triangles:
        groups = [np.arange(len(indices))]
    else:
        axis = np.abs(normal).argmax(axis=1)
        facing = 2 * axis + (normal[np.arange(len(normal)), axis] < 0)
        todo = [np.flatnonzero(facing == f) for f in range(6)]
        groups = []
        while todo:
            g = todo.pop()
            if len(g) <= max_triangles:
                if len(g):
                    groups.append(g)
                continue
            pts = centroid[g]
            split = int(np.ptp(pts, axis=0).argmax())
            order = g[np.argsort(pts[:, split], kind="stable")]
            half = len(order) // 2
            todo += [order[half:], order[:half]]
        groups.sort(key=lambda g: int(g.min()))  # keep the source's order where it can
    sizes = np.array([len(g) for g in groups], np.int64)
    spheres = np.zeros((len(groups), 4), np.float32)
    cones = np.zeros((len(groups), 4), np.float32)
    for k, g in enumerate(groups):
        pts = tri[g].reshape(-1, 3)
        centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
        spheres[k] = [*centre, np.linalg.norm(pts - centre, axis=1).max()]
        real = normal[g][length[g] > 0]  # degenerate triangles are never rasterised
        mean = real.sum(axis=0) if len(real) else np.zeros(3)
        size = np.linalg.norm(mean)
        if size > 1e-6:
            axis_k = mean / size
            cones[k] = [*axis_k, (real @ axis_k).min()]
        else:
            cones[k] = [0, 0, 1, -1]
    order = np.concatenate(groups)
    first = 3 * np.concatenate([[0], np.cumsum(sizes)[:-1]])
    return MeshClusters(
        indices=np.ascontiguousarray(indices[order], np.uint32),
        first=first.astype(np.int64),
        count=3 * sizes,
        sphere=spheres,
        cone=cones,
    )
