"""All meshes of a frame in one vertex and one index buffer.

One buffer pair lets a pass draw every mesh with a single multi-draw-indirect
call: each mesh is a command (index range + base vertex), each command's
instances are (object, view) pairs.
"""

from __future__ import annotations

import moderngl
import numpy as np

from engine.resources import Resources


class MeshBuffers:
    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self.refs: list[str] = []
        self.vbo: moderngl.Buffer | None = None
        self.ibo: moderngl.Buffer | None = None
        self.ranges = np.zeros((0, 3), np.int64)  # per mesh: first index, index count, base vertex
        self.flat = np.zeros(0, bool)  # per mesh: flat-shaded (MeshData.flat_shaded)
        self.version = 0

    def ensure(self, refs: list[str], resources: Resources) -> bool:
        """Upload when the mesh list changed; True if buffers were replaced."""
        if refs == self.refs and self.vbo is not None:
            return False
        meshes = [resources.mesh(r) for r in refs]
        verts = [m.interleaved() for m in meshes] or [np.zeros((1, 11), np.float32)]
        # In cluster order: a pass may draw a cluster's range alone (clusters.py).
        idx = [m.clusters().indices.ravel() for m in meshes] or [np.zeros(3, np.uint32)]
        counts_v = np.array([len(v) for v in verts])
        counts_i = np.array([len(i) for i in idx])
        base_v = np.concatenate([[0], np.cumsum(counts_v)[:-1]])
        first_i = np.concatenate([[0], np.cumsum(counts_i)[:-1]])
        self.release()
        self.vbo = self.ctx.buffer(np.concatenate(verts).astype(np.float32).tobytes())
        self.ibo = self.ctx.buffer(np.concatenate(idx).astype(np.uint32).tobytes())
        self.ranges = np.stack([first_i, counts_i, base_v], axis=1)[: len(refs)]
        self.flat = np.array([m.flat_shaded for m in meshes], bool)
        self.refs = list(refs)
        self.version += 1
        return True

    def release(self) -> None:
        for b in (self.vbo, self.ibo):
            if b is not None:
                b.release()
        self.vbo = self.ibo = None


class GrowingBuffer:
    """A dynamic buffer rewritten each pass; grows by doubling (rarely reallocates)."""

    def __init__(self, ctx: moderngl.Context, initial: int = 1 << 12) -> None:
        self.ctx = ctx
        self.buffer = ctx.buffer(reserve=initial, dynamic=True)
        self.version = 0

    def write(self, data: bytes) -> bool:
        """Write ``data`` at offset 0; True if the buffer object was replaced."""
        replaced = False
        if len(data) > self.buffer.size:
            size = self.buffer.size
            while size < len(data):
                size *= 2
            self.buffer.release()
            self.buffer = self.ctx.buffer(reserve=size, dynamic=True)
            self.version += 1
            replaced = True
        elif data:
            # Fresh storage before rewriting: draws still queued may read the old
            # contents (llvmpipe shades fragments later and does not wait for them
            # on glBufferSubData into a storage buffer, so passes raced).
            self.buffer.orphan()
        if data:
            self.buffer.write(data)
        return replaced

    def release(self) -> None:
        self.buffer.release()
