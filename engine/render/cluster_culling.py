"""Per-view culling of mesh clusters (made by engine/assets/clusters.py).

After whole objects are culled, each (object, view) instance of a clustered
mesh is split into its clusters that the view can show: inside the view's
planes (frustum, capture window, the mirror's plane) and not wholly turned
away from its eye. Consecutive clusters visible to the same instances share
one draw record, so a mesh costs a few records per pass, not one per cluster.
What is dropped is never rasterised: a triangle outside a view's planes is
clipped away, one facing away is culled, so the image is the same.
"""

from __future__ import annotations

import numpy as np

from engine.assets.clusters import MeshClusters
from engine.math3d import frustum_planes
from engine.render.frame import ObjectTable, Views

WHOLE = -1  # a command's index count: the whole mesh


def view_planes(views: Views, behind_plane: np.ndarray | None = None) -> np.ndarray:
    """(V,L,4) unit planes a view's clusters must be inside: its frustum, its
    window (Views.cone) and, for a capture, its mirror's plane."""
    parts = [frustum_planes(views.view_proj), views.cone.astype(np.float32)]
    if behind_plane is not None:
        parts.append(np.asarray(behind_plane, np.float32)[:, None, :])
    planes = np.concatenate(parts, axis=1)
    norm = np.linalg.norm(planes[..., :3], axis=-1, keepdims=True)
    return np.where(norm > 0, planes / np.maximum(norm, 1e-12), planes)


def cluster_visible(
    objects: ObjectTable, views: Views, planes: np.ndarray, n: np.ndarray, v: np.ndarray,
    clusters: MeshClusters,
) -> np.ndarray:  # fmt: skip
    """(I,C) which clusters of instances (object ``n``, view ``v``) can show."""
    model = objects.model[n]  # (I,4,4)
    lin = model[:, :3, :3]
    centre = (lin @ clusters.sphere[:, :3].T).transpose(0, 2, 1) + model[:, None, :3, 3]
    scale = np.linalg.norm(lin, axis=1)  # (I,3) each axis's stretch
    stretch = scale.max(axis=1)
    radius = clusters.sphere[None, :, 3] * stretch[:, None]  # (I,C)
    p = planes[v]  # (I,L,4)
    dist = centre @ p[..., :3].transpose(0, 2, 1) + p[:, None, :, 3]  # (I,C,L)
    inside = (dist >= -radius[..., None]).all(axis=-1)
    # Facing away: every face normal n within the cone's angle t of its axis a,
    # every point within the sphere: n . (p - eye) >= |w| cos(phi + t) - r > 0
    # for w = centre - eye at angle phi from a. A stretched mesh bends its
    # normals out of the cone, so only rotated and evenly scaled ones qualify.
    even = np.ptp(scale, axis=1) <= 1e-4 * stretch
    flip = np.sign(np.linalg.det(lin))  # a mirrored transform swaps the winding
    axis = (objects.normal[n] @ clusters.cone[:, :3].T).transpose(0, 2, 1)
    axis *= flip[:, None, None]
    axis /= np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-12)
    w = centre - views.eye[v][:, None, :]
    along = (axis * w).sum(axis=-1)
    across = np.linalg.norm(np.cross(axis, w), axis=-1)
    cos = clusters.cone[:, 3]
    sin = np.sqrt(np.maximum(1.0 - cos * cos, 0.0))
    away = (along * cos - across * sin >= radius) & (cos > 0)[None, :] & even[:, None]
    return inside & ~away


class ClusterCache:
    """:func:`cluster_visible`'s answers, kept while what they depend on stays the
    same: the instances' transforms and their views' planes and eyes, compared
    by their bytes (so a kept answer is the one it would compute). A static mesh
    in a frame where another object moves, or a cube face the capture budget
    renders again, is not culled again. Answers unused for ``keep`` frames go."""

    def __init__(self, keep: int = 8) -> None:
        self.keep = keep
        self._frame = 0
        self._kept: dict[bytes, tuple[MeshClusters, np.ndarray, int]] = {}
        self.hits = 0  # answers reused (what the cache saved, for tests and profiles)

    def next_frame(self) -> None:
        self._frame += 1
        old = [k for k, (_, _, used) in self._kept.items() if used < self._frame - self.keep]
        for k in old:
            del self._kept[k]

    def visible(
        self, objects: ObjectTable, views: Views, planes: np.ndarray, n: np.ndarray,
        v: np.ndarray, clusters: MeshClusters,
    ) -> np.ndarray:  # fmt: skip
        key = b"".join((objects.model[n].tobytes(), objects.normal[n].tobytes(),
                        planes[v].tobytes(), views.eye[v].tobytes()))  # fmt: skip
        hit = self._kept.get(key)
        if hit is not None and hit[0] is clusters:  # (the same mesh: held, so not another)
            vis = hit[1]
            self.hits += 1
        else:
            vis = cluster_visible(objects, views, planes, n, v, clusters)
        self._kept[key] = (clusters, vis, self._frame)
        return vis


def cluster_commands(
    objects: ObjectTable, views: Views, planes: np.ndarray, n_idx: np.ndarray,
    v_idx: np.ndarray, mesh_ids: np.ndarray, counts: np.ndarray,
    clusters: list[MeshClusters | None], cache: ClusterCache | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Instances (K,2) and commands (C,4: mesh, instances, first index, index
    count or WHOLE) from instances grouped by mesh (``mesh_ids``, ``counts``),
    each instance of a clustered mesh drawn as the clusters its view can show
    (answers kept in ``cache`` are reused)."""
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    inst_parts, cmd_parts = [], []
    for mesh, start, count in zip(mesh_ids.tolist(), starts.tolist(), counts.tolist()):
        n, v = n_idx[start : start + count], v_idx[start : start + count]
        cl = clusters[mesh] if mesh < len(clusters) else None
        if cl is None or len(cl) < 2:
            inst_parts.append(np.stack([n, v], axis=1))
            cmd_parts.append(np.array([[mesh, count, 0, WHOLE]]))
            continue
        if cache is not None:
            vis = cache.visible(objects, views, planes, n, v, cl)  # (I,C)
        else:
            vis = cluster_visible(objects, views, planes, n, v, cl)
        same = np.concatenate(([False], (vis[:, 1:] == vis[:, :-1]).all(axis=0)))
        first = np.flatnonzero(~same)  # runs of clusters seen by the same instances
        last = np.concatenate((first[1:], [len(cl)])) - 1
        run_vis = vis[:, first]  # (I,R)
        run, inst = np.nonzero(run_vis.T)  # run-major, instances in their order
        inst_parts.append(np.stack([n[inst], v[inst]], axis=1))
        k = run_vis.sum(axis=0)
        lo = cl.first[first]
        cmds = np.stack([np.full(len(first), mesh), k, lo, cl.first[last] + cl.count[last] - lo], 1)
        cmd_parts.append(cmds[k > 0])
    if not cmd_parts:
        return np.zeros((0, 2), np.int32), np.zeros((0, 4), np.int32)
    return (
        np.concatenate(inst_parts).astype(np.int32).reshape(-1, 2),
        np.concatenate(cmd_parts).astype(np.int32).reshape(-1, 4),
    )
