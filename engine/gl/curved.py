"""Curved mirrors' meshes (engine/shapes.py) in one vertex and one index buffer.

Mirrors with the same geometry key share one mesh; every curved mirror of a pass
is drawn by one multi-draw-indirect per program, each record a run of mirror
instances of one mesh (the instance attribute is the mirror row, as for the quads).
"""

from __future__ import annotations

import moderngl
import numpy as np

from engine.resources import Resources
from engine.shapes import tessellate


class CurvedMeshes:
    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self.keys: list[str] = []
        self.vbo: moderngl.Buffer | None = None  # (local position, local normal) per vertex
        self.ibo: moderngl.Buffer | None = None
        self.ranges: dict[str, tuple[int, int, int]] = {}  # first index, count, base vertex
        self.version = 0

    def ensure(self, keys: list[str], resources: Resources) -> None:
        """Upload when a mirror asks for a mesh not held yet (shapes are few)."""
        wanted = sorted({k for k in keys if k} | set(self.keys))
        if wanted == self.keys and self.vbo is not None:
            return
        verts, idx, ranges = [], [], {}
        first = base = 0
        for key in wanted:
            pos, nrm, tris = tessellate(key, resources.mesh)
            verts.append(np.hstack([pos, nrm]).astype(np.float32))
            idx.append(tris.ravel())
            ranges[key] = (first, tris.size, base)
            first, base = first + tris.size, base + len(pos)
        self.release()
        data_v = np.concatenate(verts) if verts else np.zeros((1, 6), np.float32)
        data_i = np.concatenate(idx) if idx else np.zeros(3, np.uint32)
        self.vbo = self.ctx.buffer(data_v.astype(np.float32).tobytes())
        self.ibo = self.ctx.buffer(data_i.astype(np.uint32).tobytes())
        self.keys, self.ranges = wanted, ranges
        self.version += 1

    def ids(self, keys: list[str]) -> np.ndarray:
        """(M,) each mirror's mesh index in ``keys`` order, -1 for the flat quad."""
        pos = {k: i for i, k in enumerate(self.keys)}
        return np.array([pos.get(k, -1) if k else -1 for k in keys], np.int64)

    def records(self, mesh_ids: np.ndarray, counts: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """glDrawElementsIndirect records (count, instances, first index, base
        vertex, base instance) for runs of instances of one mesh each."""
        r = np.array([self.ranges[self.keys[i]] for i in mesh_ids.tolist()], np.int64).reshape(-1, 3)
        out = np.stack([r[:, 1], counts, r[:, 0], r[:, 2], starts], axis=1)
        return out.astype(np.uint32)

    def release(self) -> None:
        for b in (self.vbo, self.ibo):
            if b is not None:
                b.release()
        self.vbo = self.ibo = None
